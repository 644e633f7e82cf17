"""Figures of a parameter sweep (``fic sweep``)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt

# units of the scenario keys a sweep usually varies (SI, as the scenario files hold them)
PARAM_UNITS = {
    "surface.stiffness": "N/m", "surface.damping": "N s/m", "surface.z0": "m",
    "surface.incline": "-", "surface.hump_height": "m", "surface.hump_width": "m",
    "surface.hump_center": "m", "surface.friction": "-",
    "gains.KF": "1/s", "gains.alpha": "-", "gains.Md": "kg", "gains.Bd": "N s/m",
    "gains.Kd": "N/m", "rates.plant_dt": "s", "rates.inner_dt": "s",
    "rates.controller_dt": "s", "duration": "s", "seed": "-",
}  # fmt: skip
# a metric's unit is its name's suffix (studies.metrics: _N, _mm, _pct, _s)
SUFFIX_UNITS = {"_N": "N", "_mm": "mm", "_pct": "%", "_s": "s", "_rad_s": "rad/s"}
LOG_DECADES = 1.0  # a positive axis spanning at least this many decades is logarithmic


def unit_of(name: str) -> str | None:
    """The unit of a swept key or a metric, from :data:`PARAM_UNITS` or the metric's suffix.

    Parameters
    ----------
    name : str
        A dotted scenario key or a metric name.

    Returns
    -------
    str or None
        The unit (``"-"``: a pure number), None when unknown.
    """
    if name in PARAM_UNITS:
        return PARAM_UNITS[name]
    for suffix in sorted(SUFFIX_UNITS, key=len, reverse=True):
        if name.endswith(suffix):
            return SUFFIX_UNITS[suffix]
    return None


def _label(name: str) -> str:
    unit = unit_of(name)
    return name if unit is None else f"{name} [{unit}]"


def _log_scale(values) -> bool:
    vals = [v for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    return bool(vals) and min(vals) > 0 and math.log10(max(vals) / min(vals)) >= LOG_DECADES


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def metric_figure(rows: list[dict], first: str, metric: str):
    """One summary figure: ``metric``'s worst (largest) value over the other parameters
    against ``first``, every run as a dot, runs with unstable contact as red crosses; axes
    labelled with units (:func:`unit_of`), logarithmic where the values are positive and
    span a decade or more.

    Parameters
    ----------
    rows : list of dict
        Successful rows holding numbers for ``first`` and ``metric``.
    first : str
        The swept key on the abscissa.
    metric : str
        The metric on the ordinate.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (the caller saves and closes it).
    """
    worst = {}
    for r in rows:
        worst[r[first]] = max(worst.get(r[first], -math.inf), r[metric])
    xs = sorted(worst)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(xs, [worst[x] for x in xs], "o-", label="worst over the other parameters")
    ax.scatter([r[first] for r in rows], [r[metric] for r in rows], s=8, alpha=0.4,
               label="every run")  # fmt: skip
    bad = [r for r in rows if r.get("contact_status", "ok") != "ok"]
    if bad:
        ax.scatter([r[first] for r in bad], [r[metric] for r in bad], marker="x", color="red",
                   s=40, zorder=3, label="unstable contact (contact_status)")  # fmt: skip
    ax.set_xlabel(_label(first))
    ax.set_ylabel(_label(metric))
    if _log_scale(xs):
        ax.set_xscale("log")
    if _log_scale([r[metric] for r in rows]):
        ax.set_yscale("log")
    ax.set_title(f"worst {metric} over the other parameters")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def summary_plots(rows: list[dict], names: list[str], out: Path, limit: int = 4) -> list[Path]:
    """For each numeric metric (up to ``limit``) a :func:`metric_figure` against the first
    parameter.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`forceimpedance.studies.sweep.run_sweep` (failed rows are skipped).
    names : list of str
        The swept parameters; the first is the abscissa.
    out : Path
        Existing folder; the files are ``sweep_<metric>.png``.
    limit : int
        Largest number of metrics plotted (in name order).

    Returns
    -------
    list of Path
        The files written (none when no run succeeded).
    """
    ok = [r for r in rows if r["status"] == "ok" and _number(r.get(names[0]))]
    if not ok:
        return []
    skip = (*names, "point", "status")
    metric_names = sorted(k for k in ok[0] if k not in skip and _number(ok[0][k]))[:limit]
    paths = []
    for m in metric_names:
        fig = metric_figure([r for r in ok if _number(r.get(m))], names[0], m)
        path = out / f"sweep_{m}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths

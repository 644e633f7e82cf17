"""Figures of a parameter sweep (``fic sweep``)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt

from forceimpedance.studies import metric_registry, schema

LOG_DECADES = 1.0  # a positive axis spanning at least this many decades is logarithmic


def unit_of(name: str) -> str | None:
    """The unit of a swept key (the scenario schema's) or of a metric (the metrics
    registry's).

    Parameters
    ----------
    name : str
        A dotted scenario key (``surface.stiffness``), a top-level one (``duration``) or a
        metric name.

    Returns
    -------
    str or None
        The unit (``"-"``: a pure number), None when unknown.
    """
    section, _, key = name.rpartition(".")
    table = schema.SCENARIO_SECTIONS.get(section) if section else schema.SCENARIO_TOP
    if table is not None and key in table.names():
        return table.key(key).unit
    metric = metric_registry.find(name)
    if metric is not None:
        return metric.unit or "-"
    return None


def _label(name: str) -> str:
    unit = unit_of(name)
    return name if unit is None else f"{name} [{unit}]"


def _log_scale(values) -> bool:
    vals = [v for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    return bool(vals) and min(vals) > 0 and math.log10(max(vals) / min(vals)) >= LOG_DECADES


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


#: How a summary figure reads a metric's worst value, by which way is better (the
#: registry's ``better``): (the worst of two values, its name); a metric that is not a
#: score (``fd``, ``none``, unregistered) shows its largest value.
_WORST = {
    "lower": (max, "worst (largest)"),
    "higher": (min, "worst (smallest)"),
    "zero": (lambda a, b: a if abs(a) >= abs(b) else b, "worst (farthest from 0)"),
}
_LARGEST = (max, "largest")


def metric_figure(rows: list[dict], first: str, metric: str):
    """One summary figure: ``metric``'s worst value over the other parameters against
    ``first`` (the largest of a metric where lower is better, the smallest where higher is,
    the farthest from 0 of a signed error; the largest of a quantity that is not a score:
    the metrics registry's ``better``), every run as a dot, runs with unstable contact as
    red crosses; axes labelled with units (:func:`unit_of`), logarithmic where the values
    are positive and span a decade or more.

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
    known = metric_registry.find(metric)
    pick, what = _WORST.get(known.better, _LARGEST) if known else _LARGEST
    worst = {}
    for r in rows:
        worst[r[first]] = pick(worst[r[first]], r[metric]) if r[first] in worst else r[metric]
    xs = sorted(worst)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(xs, [worst[x] for x in xs], "o-", label=f"{what} over the other parameters")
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
    ax.set_title(f"{what} {metric} over the other parameters")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def summary_plots(rows: list[dict], names: list[str], out: Path, limit: int = 4) -> list[Path]:
    """For each numeric metric (up to ``limit``) a :func:`metric_figure` against the first
    parameter: the scores first (a metric with a better direction), in the metrics
    registry's order, then the other quantities.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`forceimpedance.studies.sweep.run_sweep` (failed rows are skipped).
    names : list of str
        The swept parameters; the first is the abscissa.
    out : Path
        Existing folder; the files are ``sweep_<metric>.png``.
    limit : int
        Largest number of metrics plotted.

    Returns
    -------
    list of Path
        The files written (none when no run succeeded).
    """
    ok = [r for r in rows if r["status"] == "ok" and _number(r.get(names[0]))]
    if not ok:
        return []
    skip = (*names, "point", "status")
    numeric = [k for k in metric_registry.order(ok[0]) if k not in skip and _number(ok[0][k])]
    scores = [k for k in numeric if getattr(metric_registry.find(k), "better", "none") != "none"]
    metric_names = (scores + [k for k in numeric if k not in scores])[:limit]
    paths = []
    for m in metric_names:
        fig = metric_figure([r for r in ok if _number(r.get(m))], names[0], m)
        path = out / f"sweep_{m}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths

"""Figures of a parameter sweep (``fic sweep``)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt


def summary_plots(rows: list[dict], names: list[str], out: Path, limit: int = 4) -> list[Path]:
    """For each metric (up to ``limit``): its worst (largest) value over the other
    parameters against the first parameter.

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
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        return []
    first = names[0]
    metric_names = sorted(k for k in ok[0] if k not in (*names, "point", "status"))[:limit]
    paths = []
    for m in metric_names:
        worst = {}
        for r in ok:
            worst[r[first]] = max(worst.get(r[first], -math.inf), r[m])
        xs = sorted(worst)
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(xs, [worst[x] for x in xs], "o-")
        ax.scatter([r[first] for r in ok], [r[m] for r in ok], s=8, alpha=0.4)
        ax.set_xlabel(first)
        ax.set_ylabel(m)
        if all(x > 0 for x in xs) and max(xs) / min(xs) > 50:
            ax.set_xscale("log")
        ax.set_title(f"worst {m} over the other parameters")
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        path = out / f"sweep_{m}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths

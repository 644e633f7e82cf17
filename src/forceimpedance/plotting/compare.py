"""Figures of the controller comparison (``fic compare``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt


def plot_compare(rows: list[dict], out: Path) -> list[Path]:
    """Bar charts of the impact peak and the largest force per case and controller, and a
    force trace per case.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`forceimpedance.studies.compare.run_suite` (metrics in N, traces
        ``(t [s], fe [N], fd [N])``).
    out : Path
        Existing folder the PNG files are written into.

    Returns
    -------
    list of Path
        The files written.
    """
    made = []
    cases = list(dict.fromkeys(r["case"] for r in rows))
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    for metric, label in (("impact_peak_N", "impact peak [N]"), ("force_max_N", "max force [N]")):
        fig, ax = plt.subplots(figsize=(max(6.0, 0.6 * len(cases) * len(ctrls) / 3), 4))
        width = 0.8 / len(ctrls)
        for j, c in enumerate(ctrls):
            vals = [next((r[metric] for r in rows if r["case"] == k and r["controller"] == c),
                         None) for k in cases]  # fmt: skip
            xs = [i + j * width for i, v in enumerate(vals) if v is not None]
            ax.bar(xs, [v for v in vals if v is not None], width, label=c)
        ax.set_xticks([i + 0.4 - width / 2 for i in range(len(cases))])
        ax.set_xticklabels(cases, rotation=60, ha="right", fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = out / f"{metric}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made.append(path)
    for k in cases:
        traced = [r for r in rows if r["case"] == k and r["_trace"] is not None]
        if not traced:
            continue
        fig, ax = plt.subplots(figsize=(6, 3.5))
        for r in traced:
            t, fe, fd = r["_trace"]
            ax.plot(t, fe, lw=0.8, label=r["controller"])
        t, _, fd = traced[0]["_trace"]
        ax.plot(t, fd, "k--", lw=0.8, label="fd")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("contact force [N]")
        ax.set_title(k)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = out / f"force_{k}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made.append(path)
    return made

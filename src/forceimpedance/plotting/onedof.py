"""Figures of a 1-dof run (matplotlib); mm and N at the edge, SI inside."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from forceimpedance.sim.result import SimulationResult


def plot_1dof(result: SimulationResult, path: str | Path, title: str = "") -> Path:
    """Positions, contact force and controller states of a 1-dof run; references dashed.

    Positions and states are drawn in mm, forces in N.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`forceimpedance.sim.onedof.simulate_1dof`.
    path : str or Path
        The image file (format from its suffix).
    title : str
        Figure title (default: none).

    Returns
    -------
    Path
        ``path``.
    """
    r = result
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(r.t, r.xd * 1e3, "k--", lw=1, label="desired $x_d$")
    ax[0].plot(r.t, r.x_ref * 1e3, color="tab:green", lw=1, label="compliant reference")
    ax[0].plot(r.t, r.x * 1e3, color="tab:blue", label="position $x$")
    ax[0].plot(r.t, r.xe * 1e3, color="tab:brown", lw=2, alpha=0.6, label="surface $x_e$")
    ax[0].set_ylabel("position (mm)")
    ax[0].legend(loc="lower right", fontsize=8)
    if "fd" in r.signals:
        ax[1].plot(r.t, r.fd, "k--", lw=1, label="force limit $f_d$")
    ax[1].plot(r.t, r.fe, color="tab:red", label="contact force $f_e$")
    ax[1].set_ylabel("force (N)")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].plot(r.t, r.u_push * 1e3, label="$u_{push}$")
    ax[2].plot(r.t, r.u_pull * 1e3, label="$u_{pull}$")
    ax[2].plot(r.t, r.x_delta * 1e3, label=r"$x_\Delta$")
    ax[2].set_ylabel("controller state (mm)")
    ax[2].set_xlabel("time (s)")
    ax[2].legend(loc="lower right", fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

"""The six panels of the paper's Fig. 6 from RCID results (mm and N at the edge)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from forceimpedance.sim.result import SimulationResult
from forceimpedance.studies.metrics import tracking_error


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig6_panels(r: SimulationResult, out: Path, letters: str, case_title: str) -> list[Path]:
    """Three panels against the position along the surface: (1) surface and reference
    height, (2) position error norm, (3) contact force and reference (limit) force.

    Heights are plotted upward, away from the surface (``-z`` of the surface frame), so the
    hump rises as in the paper; references are dashed. Positions in mm, forces in N.

    Parameters
    ----------
    r : SimulationResult
        An RCID run (:func:`forceimpedance.sim.rcid.simulate_rcid`).
    out : Path
        Existing folder; the files are ``fig6<letter>.png``.
    letters : str
        The three panel letters (``"abc"`` for case 1, ``"def"`` for case 2).
    case_title : str
        Title of the panels.

    Returns
    -------
    list of Path
        The three files written.
    """
    out = Path(out)
    x = r.tip_x * 1e3
    paths = []
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(x, -r.surface_z * 1e3, color="tab:brown", lw=2, label="environment (surface)")
    ax.plot(r.xd_x * 1e3, -r.xd_z * 1e3, "k--", lw=1, label="reference $x_d$")
    ax.plot(x, -r.tip_z * 1e3, color="tab:blue", lw=1, label="tool tip")
    ax.set_xlabel("Position (x-axis) (mm)")
    ax.set_ylabel("Environment / Reference Position (z-axis) (mm)")
    ax.set_title(f"({letters[0]}) {case_title}")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    paths.append(_save(fig, out / f"fig6{letters[0]}.png"))

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(x, tracking_error(r) * 1e3, color="tab:blue")
    ax.set_xlabel("Position (x-axis) (mm)")
    ax.set_ylabel("Position error (mm)")
    ax.set_title(f"({letters[1]}) {case_title}")
    ax.grid(True, alpha=0.3)
    paths.append(_save(fig, out / f"fig6{letters[1]}.png"))

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(x, r.fd, "k--", lw=1, label="reference force $f_d$")
    ax.plot(x, r.fe_z, color="tab:red", lw=1, label="contact force")
    ax.set_xlabel("Position (x-axis) (mm)")
    ax.set_ylabel("Contact force / Reference force (N)")
    ax.set_title(f"({letters[2]}) {case_title}")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    paths.append(_save(fig, out / f"fig6{letters[2]}.png"))
    return paths


def time_panels(r: SimulationResult, path: Path, title: str) -> Path:
    """Normal position, force and integrator against time (a run's overview).

    Parameters
    ----------
    r : SimulationResult
        An RCID run.
    path : Path
        The image file.
    title : str
        Figure title.

    Returns
    -------
    Path
        ``path``.
    """
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(r.t, -r.surface_z * 1e3, color="tab:brown", lw=2, label="surface")
    ax[0].plot(r.t, -r.xd_z * 1e3, "k--", lw=1, label="reference")
    ax[0].plot(r.t, -r.tip_z * 1e3, color="tab:blue", lw=1, label="tool tip")
    ax[0].set_ylabel("height (mm)")
    ax[0].legend(fontsize=8)
    ax[1].plot(r.t, r.fd, "k--", lw=1, label="$f_d$")
    ax[1].plot(r.t, r.fe_z, color="tab:red", lw=1, label="contact force")
    ax[1].set_ylabel("force (N)")
    ax[1].legend(fontsize=8)
    ax[2].plot(r.t, r.u_push_z * 1e3, label="$u_{push}$ (z)")
    ax[2].plot(r.t, r.x_delta_z * 1e3, label=r"$x_\Delta$ (z)")
    ax[2].set_ylabel("controller state (mm)")
    ax[2].set_xlabel("time (s)")
    ax[2].legend(fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(title)
    return _save(fig, Path(path))

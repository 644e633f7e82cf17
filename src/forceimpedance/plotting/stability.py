"""Stability maps (PNG) from :mod:`forceimpedance.analysis.design`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np

from forceimpedance.analysis.continuous import kf_max
from forceimpedance.analysis.design import free_space_variant, spectral_radius_map
from forceimpedance.analysis.discrete import kf_max_discrete

if TYPE_CHECKING:
    from forceimpedance.controllers.gains import Impedance
    from forceimpedance.plants.onedof.inner_loop import InnerLoop


def _shade(ax, x, y, rho, xlabel):
    levels = [0.0, 0.9, 0.99, 1.0, 1.05, 2.0]
    cs = ax.contourf(
        x,
        y,
        np.clip(rho, 0.0, 2.0),
        levels=levels,
        colors=["#2b8cbe", "#7bccc4", "#ccebc5", "#fdbb84", "#e34a33"],
    )
    ax.contour(x, y, rho, levels=[1.0], colors="k", linewidths=1.5)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("force-loop gain KF (1/s)")
    return cs


def map_ke_kf(
    free: Impedance,
    contact: Impedance,
    ke_range: tuple[float, float],
    rates: tuple[float, float],
    inner_loop: InnerLoop | None,
    delay: bool,
    design_kf: float | None,
    path: str | Path,
) -> Path:
    """Stability map of the sampled loop over (Ke, KF), with the continuous bound.

    Shades the spectral radius of the sampled closed loop
    (:func:`forceimpedance.analysis.design.spectral_radius_map`) on 40 x 40 log-spaced
    points, KF from 0.5 to 500 1/s, and draws the continuous-time bound of the ideal inner
    loop (:func:`forceimpedance.analysis.continuous.kf_max`).

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    ke_range : tuple of 2 float
        Smallest and largest Ke [N/m].
    rates : tuple of 2 float
        Controller and inner-loop periods [s].
    inner_loop : InnerLoop or None
        The inner-loop model (None: ideal).
    delay : bool
        True: one controller period of computation delay.
    design_kf : float or None
        A designed KF [1/s] to mark (None: no mark).
    path : str or Path
        The PNG file.

    Returns
    -------
    Path
        ``path``.
    """
    ke = np.geomspace(*ke_range, 40)
    kf = np.geomspace(0.5, 500.0, 40)
    rho = spectral_radius_map(free, contact, ke, kf, rates[0], rates[1], inner_loop, delay)
    fig, ax = plt.subplots(figsize=(7, 5))
    cs = _shade(ax, ke, kf, rho, "surface stiffness Ke (N/m)")
    cont = [kf_max(free, contact, k, 0, None) for k in ke]
    ax.plot(ke, cont, "w--", lw=1.5, label="continuous bound, ideal inner loop")
    if design_kf:
        ax.axhline(design_kf, color="m", lw=1.5, label=f"design KF = {design_kf:.3g} 1/s")
    ax.set_ylim(kf[0], kf[-1])
    ax.legend(fontsize=8, loc="lower left")
    fig.colorbar(cs, ax=ax, label="spectral radius (stable < 1)")
    ax.set_title("stability map over (Ke, KF), sampled loop")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def map_ratio_kf(
    free: Impedance,
    contact: Impedance,
    ke: float,
    rates: tuple[float, float],
    inner_loop: InnerLoop | None,
    delay: bool,
    path: str | Path,
) -> Path:
    """Stability map of the sampled loop over (Kx/Kf, KF) at one stiffness.

    The free-space stiffness is scaled from 0.1 to 10 times the contact's, Mx and the
    damping ratio kept (:func:`forceimpedance.analysis.design.free_space_variant`); dots
    mark the sampled bound (:func:`forceimpedance.analysis.discrete.kf_max_discrete`).

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    ke : float
        Surface stiffness [N/m].
    rates : tuple of 2 float
        Controller and inner-loop periods [s].
    inner_loop : InnerLoop or None
        The inner-loop model (None: ideal).
    delay : bool
        True: one controller period of computation delay.
    path : str or Path
        The PNG file.

    Returns
    -------
    Path
        ``path``.
    """
    ratios = np.geomspace(0.1, 10.0, 30)
    kf = np.geomspace(0.5, 500.0, 40)
    rho = np.empty((kf.size, ratios.size))
    bound = []
    for j, ratio in enumerate(ratios):
        fr = free_space_variant(free, contact, ratio)
        rho[:, j] = spectral_radius_map(
            fr, contact, [ke], kf, rates[0], rates[1], inner_loop, delay
        )[:, 0]
        bound.append(kf_max_discrete(fr, contact, ke, rates[0], rates[1], inner_loop, delay))
    fig, ax = plt.subplots(figsize=(7, 5))
    cs = _shade(ax, ratios, kf, rho, "free-space / contact stiffness Kx/Kf")
    ax.plot(ratios, np.maximum(bound, kf[0]), "k.", ms=3)
    ax.set_ylim(kf[0], kf[-1])
    fig.colorbar(cs, ax=ax, label="spectral radius (stable < 1)")
    ax.set_title(f"stability map over (Kx/Kf, KF), Ke = {ke:g} N/m, Mx and damping kept")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_kf_bound_vs_ke(
    ke: Sequence[float], curves: dict, kf_mark: float, path: str | Path
) -> Path:
    """Largest stable KF [1/s] against Ke [N/m]: per inner-loop model (``curves[name] =
    (continuous, sampled)``, one value per ``ke``), the continuous bound dashed and the
    sampled one solid (a bound of 0, no stable KF, drawn at 1e-2); a line at ``kf_mark``.

    Parameters
    ----------
    ke : sequence of float
        Stiffnesses [N/m].
    curves : dict of str to (sequence of float, sequence of float)
        Inner-loop model name to (continuous, sampled) bounds [1/s], one per ``ke``.
    kf_mark : float
        A gain to mark [1/s] (the paper's KF).
    path : str or Path
        The image file.

    Returns
    -------
    Path
        ``path``.
    """
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, (cont, samp) in curves.items():
        ax.plot(ke, cont, "--", label=f"{name}, continuous")
        ax.plot(ke, [max(b, 1e-2) for b in samp], label=f"{name}, 500 Hz")
    ax.axhline(kf_mark, color="k", lw=0.8)
    ax.text(1.2e4, 1.08 * kf_mark, f"paper KF = {kf_mark:g}", fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(1.0, 3e3)
    ax.set_xlabel("Ke (N/m)")
    ax.set_ylabel("largest stable KF (1/s)")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

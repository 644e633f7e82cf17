"""Gain design against an uncertain surface stiffness: the largest force-loop gain with a
margin over a stiffness range, at the real rates, with stability maps."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.discrete import (
    _parts,
    discrete_loop,
    has_stable_gain,
    kf_max_discrete,
)
from forceimpedance.analysis.rcid_axis import kf_max_rcid, period_map
from forceimpedance.analysis.stability import kf_max
from forceimpedance.analysis.symbolic import kf_bound_ke_infinity
from forceimpedance.controllers.gains import Impedance
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.plants.rcid.params import RCIDParams


@dataclass(frozen=True)
class Design:
    """A force-loop gain designed against a stiffness range (:func:`design_kf`).

    Parameters
    ----------
    KF : float
        The designed gain, the worst-case bound divided by the margin [1/s] (0: none).
    gain_margin : float
        The requested factor [-] between the worst-case bound and KF.
    kf_worst, ke_worst : float
        The smallest sampled-loop bound over the range [1/s] and where it occurs [N/m].
    kf_continuous_worst : float
        The continuous-time bound at the largest stiffness [1/s].
    kf_ke_infinity : float
        The continuous-time Ke-independent bound, ideal inner loop [1/s].
    ke, kf_bound : arrays
        The stiffness grid [N/m] and the sampled-loop bound on it [1/s].
    pole_freq, pole_damping : arrays
        The least damped closed-loop pole at the designed KF on the grid: natural
        frequency [rad/s] and damping ratio.
    """

    KF: float  # designed gain [1/s]
    gain_margin: float  # requested factor between the worst-case bound and KF
    kf_worst: float  # smallest discrete-time bound over the range [1/s]
    ke_worst: float  # where it occurs [N/m]
    kf_continuous_worst: float  # continuous-time bound at Ke_max [1/s]
    kf_ke_infinity: float  # continuous-time Ke-independent bound (ideal inner loop) [1/s]
    ke: np.ndarray  # the stiffness grid [N/m]
    kf_bound: np.ndarray  # discrete bound on the grid [1/s]
    pole_freq: np.ndarray  # least damped closed-loop pole at the designed KF [rad/s]
    pole_damping: np.ndarray  # its damping ratio

    def as_dict(self) -> dict:
        """The design as JSON-ready data (undefined numbers as None); keys ``KF``,
        ``gain_margin``, ``kf_max_worst``, ``ke_worst``, ``kf_max_continuous_at_ke_max``,
        ``kf_max_ke_infinity_continuous`` and ``range`` (one entry per grid stiffness)."""

        def num(x):
            return None if not math.isfinite(x) else float(x)

        return {
            "KF": num(self.KF),
            "gain_margin": self.gain_margin,
            "kf_max_worst": num(self.kf_worst),
            "ke_worst": self.ke_worst,
            "kf_max_continuous_at_ke_max": num(self.kf_continuous_worst),
            "kf_max_ke_infinity_continuous": num(self.kf_ke_infinity),
            "range": [
                {"Ke": float(k), "kf_max": num(b), "pole_rad_s": num(w), "damping": num(z)}
                for k, b, w, z in zip(
                    self.ke, self.kf_bound, self.pole_freq, self.pole_damping, strict=True
                )
            ],
        }


def least_damped(poles_z: np.ndarray, period: float) -> tuple[float, float]:
    """Natural frequency and damping ratio of the least damped pole (z -> s).

    Parameters
    ----------
    poles_z : array of complex
        Discrete-time poles [-]; those at the origin (pure delays) are left out.
    period : float
        Sampling period [s].

    Returns
    -------
    (float, float)
        Natural frequency [rad/s] and damping ratio [-].
    """
    poles_z = poles_z[np.abs(poles_z) > 1e-12]
    s = np.log(poles_z.astype(complex)) / period
    wn = np.abs(s)
    zeta = np.where(wn > 0, -s.real / np.maximum(wn, 1e-300), 1.0)
    i = int(np.argmin(zeta))
    return float(wn[i]), float(zeta[i])


def design_kf(
    free: Impedance,
    contact: Impedance,
    ke_min: float,
    ke_max: float,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    gain_margin: float = 2.0,
    n: int = 13,
    model: str = "gaa",
    rcid_params=None,
) -> Design:
    """Largest KF = (worst-case discrete bound over [ke_min, ke_max]) / gain_margin.

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    ke_min, ke_max : float
        Stiffness range [N/m], ``0 < ke_min <= ke_max``.
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s] (``controller_dt`` a whole multiple).
    inner_loop : InnerLoop, optional
        Model of ``Gaa(s)`` (default: ideal; ``model="gaa"`` only).
    delay : bool
        One inner period of computation delay (``model="gaa"`` only).
    gain_margin : float
        Factor [-] between the worst-case bound and the designed KF, in [1, 1e6].
    n : int
        Log-spaced stiffness points, 2..400.
    model : {"gaa", "rcid"}
        ``"gaa"``: the inner loop as ``Gaa(s)`` (:mod:`.discrete`); ``"rcid"``: the RCID
        axis with its actuators, force feedforward and observer (:mod:`.rcid_axis`; the
        inner-loop arguments are then taken from ``rcid_params``).
    rcid_params : RCIDParams, optional
        The RCID's parameters (default ones).

    Returns
    -------
    Design
        The designed KF [1/s], the bounds on the grid [1/s] and the least damped pole
        [rad/s] and its damping ratio [-] at the designed KF.
    """
    if model not in ("gaa", "rcid"):
        raise v.ParameterError(f"model must be 'gaa' or 'rcid', got {model!r}")
    ke_min = v.positive("Ke_min", ke_min)
    ke_max = v.positive("Ke_max", ke_max)
    if ke_max < ke_min:
        raise v.ParameterError(f"Ke_max ({ke_max:g}) must be >= Ke_min ({ke_min:g})")
    gain_margin = v.in_range("gain_margin", gain_margin, 1.0, 1e6)
    if not 2 <= int(n) <= 400:
        raise v.ParameterError(f"n must be in 2..400, got {n!r}")
    inner = inner_loop or InnerLoop("ideal")
    ke = np.geomspace(ke_min, ke_max, int(n))
    if model == "gaa":
        bounds = np.array(
            [kf_max_discrete(free, contact, k, controller_dt, inner_dt, inner, delay) for k in ke]
        )
    else:
        bounds = np.array(
            [kf_max_rcid(free, contact, k, rcid_params, controller_dt, inner_dt) for k in ke]
        )
    i = int(np.argmin(bounds))
    gain = bounds[i] / gain_margin
    freq = np.full(ke.size, np.nan)  # undefined when no positive KF is stable
    damp = np.full(ke.size, np.nan)
    for j, k in enumerate(ke):
        if gain > 0:
            if model == "gaa":
                z = discrete_loop(
                    free, contact, gain, k, controller_dt, inner_dt, inner, delay
                ).poles()
            else:
                mat = period_map(free, contact, gain, k, rcid_params or RCIDParams(), controller_dt,
                                 inner_dt)  # fmt: skip
                z = np.linalg.eigvals(mat)
            freq[j], damp[j] = least_damped(z, controller_dt)
    return Design(
        KF=float(gain),
        gain_margin=gain_margin,
        kf_worst=float(bounds[i]),
        ke_worst=float(ke[i]),
        kf_continuous_worst=kf_max(free, contact, ke_max, 0, inner),
        kf_ke_infinity=kf_bound_ke_infinity(free, contact),
        ke=ke,
        kf_bound=bounds,
        pole_freq=freq,
        pole_damping=damp,
    )


def stable_dynamics_window(
    mass: float,
    zeta: float,
    ke_min: float,
    ke_max: float,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    n_ke: int = 9,
    n_w: int = 61,
) -> tuple[float, float]:
    """Slowest and fastest natural frequency of equal free-space and contact dynamics for
    which a positive stable KF exists at every Ke of the range.

    The dynamics are ``M = mass``, ``B = 2 zeta M w``, ``K = M w^2`` (the sampled loop,
    :mod:`.discrete`), on a log grid of w from 1 to 3000 rad/s. Too slow: the contact mode
    is underdamped and the sampling destabilises it on stiff surfaces; too fast: the inner
    loop and the sampling do.

    Parameters
    ----------
    mass : float
        Inertia M [kg], > 0.
    zeta : float
        Damping ratio [-], > 0.
    ke_min, ke_max : float
        Stiffness range [N/m] (``n_ke`` log-spaced points).
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s].
    inner_loop : InnerLoop, optional
        Model of ``Gaa(s)`` (default: ideal).
    delay : bool
        One inner period of computation delay.
    n_ke, n_w : int
        Points of the stiffness and frequency grids.

    Returns
    -------
    (float, float)
        Slowest and fastest stable w [rad/s]; ``(nan, nan)`` when no w of the grid is
        stable.
    """
    mass = v.positive("mass", mass)
    zeta = v.positive("zeta", zeta)
    grid = np.geomspace(v.positive("Ke_min", ke_min), v.positive("Ke_max", ke_max), int(n_ke))
    ws = np.geomspace(1.0, 3000.0, int(n_w))
    ok = []
    for w in ws:
        imp = Impedance(mass, 2.0 * zeta * mass * w, mass * w * w)
        # kf_max_discrete(...) > 0 at every Ke, without searching each bound
        ok.append(
            all(
                has_stable_gain(imp, imp, k, controller_dt, inner_dt, inner_loop, delay)
                for k in grid
            )
        )
    good = ws[np.array(ok)]
    if good.size == 0:
        return math.nan, math.nan
    return float(good.min()), float(good.max())


def spectral_radius_map(free, contact, ke, gains, controller_dt, inner_dt, inner_loop, delay):
    """Spectral radius of the discrete closed loop on a grid of stiffness and gain.

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    ke : sequence of float
        Surface stiffnesses [N/m].
    gains : sequence of float
        Force-loop gains KF [1/s], > 0.
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s].
    inner_loop : InnerLoop or None
        Model of ``Gaa(s)`` (None: ideal).
    delay : bool
        One inner period of computation delay.

    Returns
    -------
    (len(gains), len(ke)) array
        Largest closed-loop eigenvalue modulus [-] (stable: < 1).
    """
    gains = np.array([v.positive("KF", g) for g in gains], dtype=float)
    out = np.empty((len(gains), len(ke)))
    for j, k in enumerate(ke):
        parts = _parts(free, contact, k, controller_dt, inner_dt, inner_loop, delay, 0)
        out[:, j] = parts.radii(gains)
    return out


def free_space_variant(free: Impedance, contact: Impedance, ratio: float) -> Impedance:
    """Free-space dynamics with Kx = ratio * Kf, the same Mx and the same damping ratio.

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m] (axis 0 used).
    ratio : float
        Kx / Kf [-].

    Returns
    -------
    Impedance
        One axis: Mx [kg], Bx [N s/m], Kx [N/m].
    """
    mx = float(free.M[0])
    zeta = float(free.damping_ratio()[0])
    kx = ratio * float(contact.K[0])
    return Impedance(mx, 2.0 * zeta * math.sqrt(kx * mx), kx, "x")

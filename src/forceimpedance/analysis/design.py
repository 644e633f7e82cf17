"""Gain design against an uncertain surface stiffness: the largest force-loop gain with a
margin over a stiffness range, at the real rates, with stability maps."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis._contact_search import infeasible_bands, worst_bound
from forceimpedance.analysis.continuous import kf_max
from forceimpedance.analysis.discrete import _parts, kf_max_discrete_grid, largest_stable_gains
from forceimpedance.analysis.loop_model import LoopModel, _problems
from forceimpedance.analysis.symbolic import kf_bound_ke_infinity
from forceimpedance.controllers.gains import GAIN_RANGES, Impedance
from forceimpedance.plants.onedof.inner_loop import InnerLoop

if TYPE_CHECKING:  # the RCID's model (scipy.spatial, 0.6 s) is imported by the RCID model's
    # branches: the 1-dof analysis does not load it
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
        Stiffness range [N/m], ``1 <= ke_min <= ke_max <= 1e12``.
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
    ke_min = v.stiffness("Ke_min", ke_min)
    ke_max = v.stiffness("Ke_max", ke_max)
    if ke_max < ke_min:
        raise v.ParameterError(f"Ke_max ({ke_max:g}) must be >= Ke_min ({ke_min:g})")
    gain_margin = v.in_range("gain_margin", gain_margin, 1.0, 1e6)
    if not 2 <= int(n) <= 400:
        raise v.ParameterError(f"n must be in 2..400, got {n!r}")
    inner = inner_loop or InnerLoop("ideal")
    ke = np.geomspace(ke_min, ke_max, int(n))
    # every stiffness's search side by side (the bounds of kf_max_discrete, axis 0, and of
    # kf_max_rcid, its default axis, bit for bit)
    if model == "gaa":
        bounds = kf_max_discrete_grid(free, contact, ke, controller_dt, inner_dt, inner, delay)
    else:
        from forceimpedance.analysis.rcid_axis import gain_problem

        bounds = largest_stable_gains([gain_problem(free, contact, k, rcid_params, controller_dt,
                                                    inner_dt) for k in ke], 1e-5)  # fmt: skip
    i = int(np.argmin(bounds))
    gain = bounds[i] / gain_margin
    freq = np.full(ke.size, np.nan)  # undefined when no positive KF is stable
    damp = np.full(ke.size, np.nan)
    if gain > 0:
        poles = _closed_loop_poles(free, contact, gain, ke, controller_dt, inner_dt, inner,
                                   delay, model, rcid_params)  # fmt: skip
        for j, z in enumerate(poles):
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


def _closed_loop_poles(free, contact, KF, ke, controller_dt, inner_dt, inner, delay, model,
                       rcid_params) -> np.ndarray:  # fmt: skip
    """The closed-loop poles [-] at ``KF`` [1/s] on the stiffness grid ``ke`` [N/m], one
    row per stiffness (one batched eigenvalue call): the 1-dof model's ordered as
    :meth:`.discrete.DiscreteLoop.poles` orders them (largest modulus first), the RCID
    model's as ``eigvals(period_map(...))`` gives them."""
    KF = v.positive("KF", KF)
    if model == "gaa":
        mats = np.stack([_parts(free, contact, k, controller_dt, inner_dt, inner, delay,
                                0).closed(KF) for k in ke])  # fmt: skip
        z = np.linalg.eigvals(mats)
        order = np.argsort(-np.abs(z), axis=-1, kind="stable")
        return np.take_along_axis(z, order, axis=-1)
    from forceimpedance.analysis.rcid_axis import period_map
    from forceimpedance.plants.rcid.params import RCIDParams

    params = rcid_params or RCIDParams()
    mats = np.stack([period_map(free, contact, KF, k, params, controller_dt, inner_dt)
                     for k in ke])  # fmt: skip
    return np.linalg.eigvals(mats)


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
    model: str = "gaa",
    rcid_params: RCIDParams | None = None,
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
    model : {"gaa", "rcid"}
        The 1-dof ``Gaa(s)`` loop (default) or the RCID axis model (:mod:`.rcid_axis`;
        ``inner_loop`` and ``delay`` then unused).
    rcid_params : RCIDParams, optional
        The RCID's parameters (``model="rcid"``).

    Returns
    -------
    (float, float)
        Slowest and fastest stable w [rad/s]; ``(nan, nan)`` when no w of the grid is
        stable.
    """
    if model not in ("gaa", "rcid"):
        raise v.ParameterError(f"model must be 'gaa' or 'rcid', got {model!r}")
    mass = v.positive("mass", mass)
    zeta = v.positive("zeta", zeta)
    grid = np.geomspace(v.stiffness("Ke_min", ke_min), v.stiffness("Ke_max", ke_max), int(n_ke))
    ws = np.geomspace(1.0, 3000.0, int(n_w))
    # only the frequencies whose gains lie in the physical ranges (GAIN_RANGES)
    top = GAIN_RANGES["translational"]
    ws = ws[(mass * ws**2 <= top["K"][1]) & (2.0 * zeta * mass * ws <= top["B"][1])]
    # kf_max_discrete(...) > 0 at every Ke, without searching each bound: every (w, Ke)
    # pair's search side by side, each stopped at its first stable gain
    loop = LoopModel(controller_dt, inner_dt, inner_loop or InnerLoop("ideal"),
                     bool(delay) and model == "gaa", model, rcid_params)  # fmt: skip
    problems, rtol = [], 1e-6
    for w in ws:
        imp = Impedance(mass, 2.0 * zeta * mass * w, mass * w * w)
        found, rtol = _problems(imp, imp, grid, loop, 0)
        problems += found
    has = largest_stable_gains(problems, rtol, stop_at_stable=True) > 0.0
    ok = has.reshape(ws.size, grid.size).all(axis=1) if ws.size else np.zeros(0, dtype=bool)
    good = ws[ok]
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


# Contact-dynamics candidates of design_contact: the contact inertia as a multiple of the
# given one, and the damping ratio of the contact mode sqrt((Kf + Ke_max) / Mf) on the
# stiffest surface; Kf is kept (the static force-displacement relation of Fig. 3 and the
# force of the impedance regime stay those asked for).
MASS_FACTORS = (1.0, 2.0)
DAMPING_RATIOS = (0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.6, 1.0)


@dataclass(frozen=True)
class ContactDesign:
    """Contact dynamics and a force-loop gain proposed for a stiffness range
    (:func:`design_contact`).

    Parameters
    ----------
    contact : Impedance or None
        The proposed contact dynamics Mf [kg], Bf [N s/m], Kf [N/m] (one axis); None when
        no candidate has a stable KF over the whole range.
    design : Design or None
        The KF design with ``contact`` (:func:`design_kf` over the range widened by
        ``ke_margin``): KF [1/s], the bounds and poles on the grid.
    given : Design
        The same KF design with the contact dynamics asked about (KF 0: none stable).
    loop : LoopModel
        The rates and model designed for.
    ke_min, ke_max : float
        The requested range [N/m].
    ke_margin : float
        The range was checked up to ``ke_max * ke_margin`` [-].
    infeasible : tuple of (float, float)
        Bands of stiffness [N/m] in which no candidate has a stable KF (edges bisected to
        2 %; empty when a design exists).
    candidates : int
        How many contact dynamics were tried.
    alternative : ContactDesign or None
        When no design exists at these rates: the design at the first faster rates that
        have one (inner loop x2, controller x2, both x2, inner loop x4), else None.
    """

    contact: Impedance | None
    design: Design | None
    given: Design
    loop: LoopModel
    ke_min: float
    ke_max: float
    ke_margin: float
    infeasible: tuple
    candidates: int
    alternative: ContactDesign | None = None

    @property
    def feasible(self) -> bool:
        """Whether contact dynamics with a stable KF over the range were found."""
        return self.contact is not None

    def as_dict(self) -> dict:
        """JSON-ready: ``feasible``, ``contact`` (``Mf``, ``Bf``, ``Kf``, ``wn``,
        ``zeta_at_ke_max``), ``KF``, ``design`` and ``given`` (:meth:`Design.as_dict`),
        ``loop``, the range, ``infeasible_Ke`` and ``candidates``."""
        out = {
            "feasible": self.feasible,
            "loop": self.loop.as_dict(),
            "ke_min": self.ke_min,
            "ke_max": self.ke_max,
            "ke_margin": self.ke_margin,
            "candidates": self.candidates,
            "infeasible_Ke": [[float(a), float(b)] for a, b in self.infeasible],
            "alternative": None if self.alternative is None else self.alternative.as_dict(),
            "given": self.given.as_dict(),
            "contact": None,
            "KF": None,
            "design": None,
        }
        if self.contact is not None:
            c = self.contact
            mf, bf, kf = float(c.M[0]), float(c.B[0]), float(c.K[0])
            out["contact"] = {
                "Mf": mf,
                "Bf": bf,
                "Kf": kf,
                "zeta_at_ke_max": bf / (2.0 * math.sqrt(mf * (kf + self.ke_max))),
            }
            out["KF"] = self.design.KF
            out["design"] = self.design.as_dict()
        return out


def design_contact(
    free: Impedance,
    contact: Impedance,
    ke_min: float,
    ke_max: float,
    loop: LoopModel | None = None,
    gain_margin: float = 2.0,
    ke_margin: float = 1.25,
    n: int | None = None,
    suggest: bool = True,
) -> ContactDesign:
    """Contact dynamics (Mf, Bf, Kf) and KF stable with a margin over a stiffness range.

    The candidates are the given contact dynamics and ``Mf = f M0`` (``f`` in
    :data:`MASS_FACTORS`), ``Bf = 2 zeta sqrt(Mf (Kf + ke_max))`` (``zeta`` in
    :data:`DAMPING_RATIOS`: the damping ratio of the contact mode on the stiffest surface),
    ``Kf`` kept. Each is scored by its worst sampled-loop bound over ``n`` log-spaced
    stiffnesses of ``[ke_min, ke_max * ke_margin]``; the one with the largest worst bound is
    proposed (ties: the given dynamics first), with ``KF = worst / gain_margin``
    (:func:`design_kf`). The stiffness margin covers the models' errors (the RCID axis
    model's bound lies ~4 % below the simulated one, its unstable bands move with the
    platform's mass); the gain margin the rest.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics Mx, Bx, Kx [kg, N s/m, N/m] (kept; axis 0).
    contact : Impedance
        The contact dynamics asked about, Mf, Bf, Kf [kg, N s/m, N/m] (axis 0).
    ke_min, ke_max : float
        Stiffness range [N/m], ``0 < ke_min <= ke_max``.
    loop : LoopModel, optional
        Rates and model (default: the 1-dof plant at 500 Hz / 1 kHz, ideal inner loop).
    gain_margin : float
        Factor [-] between the worst bound and KF, in [1, 1e6].
    ke_margin : float
        The range is checked up to ``ke_max * ke_margin`` [-], in [1, 100] (less when
        that would pass the largest stiffness, 1e12 N/m: the range then ends there).
    n : int, optional
        Stiffness points, 2..400 (default: 8 per decade, at least 13).
    suggest : bool
        When nothing is stable at these rates, look for faster rates that have a design
        (:attr:`ContactDesign.alternative`).

    Returns
    -------
    ContactDesign
        The proposal (or the stiffnesses where no candidate is stable).

    Raises
    ------
    ParameterError
        If a value is out of range.

    Examples
    --------
    The paper's contact dynamics have no stable KF at 2e7 N/m on the 1-dof plant at
    500 Hz; more contact damping has:

    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis.design import design_contact
    >>> imp = fi.paper_impedance(1)
    >>> d = design_contact(imp, imp, 1e5, 2e7, n=7)
    >>> d.given.KF, d.feasible, float(d.contact.B[0]) > 1.2e4
    (0.0, True, True)
    """
    loop = loop or LoopModel()
    ke_min, ke_max, gain_margin, ke_margin, n = _checked_range(
        ke_min, ke_max, gain_margin, ke_margin, n
    )
    free1 = Impedance(free.M[0], free.B[0], free.K[0], "x")
    given = Impedance(contact.M[0], contact.B[0], contact.K[0], "f")
    top = ke_max * ke_margin
    grid = np.geomspace(ke_min, top, int(n))
    candidates = _candidates(given, top)

    def kf_design(c):
        return design_kf(free1, c, ke_min, top, loop.controller_dt, loop.inner_dt,
                         loop.inner_loop, loop.delay, gain_margin, n, loop.model,
                         loop.rcid_params)  # fmt: skip

    # the given dynamics' design first: its worst bound over the same grid is the first
    # candidate's score (best_candidate's, bit for bit), not searched twice
    given_design = kf_design(given)
    first = given_design.kf_worst if given_design.kf_worst > 0.0 else 0.0
    best, floor = (given, first) if first > 0.0 else (None, 0.0)
    for cand in candidates[1:]:  # best_candidate's search, from the given one's score
        worst = worst_bound(free1, cand, grid, loop, floor)
        if worst > floor:
            best, floor = cand, worst
    infeasible, alternative = (), None
    if best is None:
        infeasible = infeasible_bands(free1, candidates, grid, loop)
        if suggest:
            alternative = _faster(free, contact, ke_min, ke_max, loop, gain_margin, ke_margin)
    design = kf_design(best) if best is not None else None
    if design is not None and best is given:
        design = given_design
    return ContactDesign(best, design, given_design, loop, ke_min, ke_max, ke_margin,
                         infeasible, len(candidates), alternative)  # fmt: skip


def _checked_range(ke_min, ke_max, gain_margin, ke_margin, n):
    """:func:`design_contact`'s range [N/m], margins [-] and number of stiffnesses checked;
    ``ke_margin`` shrunk where the range would pass the stiffest surface a model takes, ``n``
    by default 8 per decade (at least 13)."""
    ke_min = v.stiffness("Ke_min", ke_min)
    ke_max = v.stiffness("Ke_max", ke_max)
    if ke_max < ke_min:
        raise v.ParameterError(f"Ke_max ({ke_max:g}) must be >= Ke_min ({ke_min:g})")
    gain_margin = v.in_range("gain_margin", gain_margin, 1.0, 1e6)
    ke_margin = v.in_range("ke_margin", ke_margin, 1.0, 100.0)
    # the checked range ends at the stiffest surface a model takes (v.STIFFNESS_RANGE): the
    # margin shrinks there instead of naming a stiffness nobody gave (1.25e12 for 1e12)
    ke_margin = min(ke_margin, v.STIFFNESS_RANGE[1] / ke_max)
    if n is None:
        n = min(400, max(13, math.ceil(8 * math.log10(ke_max * ke_margin / ke_min)) + 1))
    if not 2 <= int(n) <= 400:
        raise v.ParameterError(f"n must be in 2..400, got {n!r}")
    return ke_min, ke_max, gain_margin, ke_margin, n


def _candidates(given: Impedance, top: float) -> list[Impedance]:
    """The contact dynamics :func:`design_contact` tries: the given ones, then
    ``Mf = f M0`` for ``f`` in :data:`MASS_FACTORS` with each damping ratio of
    :data:`DAMPING_RATIOS` on the stiffest surface ``top`` [N/m], ``Kf`` kept."""
    m0, kf = float(given.M[0]), float(given.K[0])
    candidates = [given]
    for f in MASS_FACTORS:
        mf = f * m0
        for zeta in DAMPING_RATIOS:
            candidates.append(Impedance(mf, 2.0 * zeta * math.sqrt(mf * (kf + top)), kf, "f"))
    return candidates


def _faster(free, contact, ke_min, ke_max, loop, gain_margin, ke_margin):
    """The design at the first faster rates that have one, else None."""
    tc, ti = loop.controller_dt, loop.inner_dt
    for c, i in ((tc, ti / 2), (tc / 2, min(ti, tc / 2)), (tc / 2, ti / 2), (tc, ti / 4)):
        try:
            faster = loop.with_rates(c, i)
        except v.ParameterError:
            continue
        d = design_contact(free, contact, ke_min, ke_max, faster, gain_margin, ke_margin,
                           suggest=False)  # fmt: skip
        if d.feasible:
            return d
    return None


# The free-space sizing rule of design_free_space (docs/sizing.md, "The recipe", step 2):
# the loop's speed limit w_lim [rad/s] is the inner loop's bandwidth and the controller's
# Nyquist frequency pi / Tc in series, 1 / (1 / w_ii + Tc / pi) (pi / Tc alone for an ideal
# inner loop or the RCID model); the free-space natural frequency is FREE_FRACTION w_lim
# (the paper's 30 rad/s with its 400 rad/s, 1 kHz inner loop and 500 Hz controller:
# w_lim = 319 rad/s), critically damped; Md puts the contact mode sqrt((Kd + Ke) / Md) at
# CONTACT_FRACTION w_lim on the stiffest surface checked (the paper's: 104 rad/s at 2e6
# N/m, 0.33 w_lim). Md is then doubled (up to FREE_TRIES times) until a positive stable KF
# exists at every Ke at w / ROOM (room from the window's slow edge, where the largest stable
# KF falls to 0); w is slowed when the window's top over ROOM is below it.
FREE_FRACTION = 0.1
CONTACT_FRACTION = 0.25
FREE_ZETA = 1.0
ROOM = 1.5
FREE_TRIES = 6
#: the window's frequency range [rad/s] and the resolution of its edges [-], those of
#: stable_dynamics_window's grid (61 points from 1 to 3000 rad/s)
W_RANGE = (1.0, 3000.0)
W_STEP = 3000.0 ** (1.0 / 60.0)


def _round_up(x: float) -> float:
    """``x`` > 0 rounded up to two significant digits."""
    e = math.floor(math.log10(x)) - 1
    return math.ceil(round(x / 10.0**e, 9)) * 10.0**e


def _round(x: float) -> float:
    """``x`` > 0 rounded to two significant digits."""
    return float(f"{x:.2g}")


@dataclass(frozen=True)
class FreeSpaceDesign:
    """Free-space dynamics sized for a stiffness range, rates and an inner loop
    (:func:`design_free_space`).

    Parameters
    ----------
    free : Impedance or None
        The proposed Md (Mx) [kg], Bd (Bx) [N s/m], Kd (Kx) [N/m], one axis; None when no
        inertia tried has a stable KF at every Ke of the range.
    wn : float
        The free-space natural frequency sqrt(Kd / Md) [rad/s] (nan: none).
    zeta : float
        Its damping ratio Bd / (2 sqrt(Md Kd)) [-].
    mass : float
        Md [kg] (the last one tried when ``free`` is None).
    w_target : float
        The rule's natural frequency, ``FREE_FRACTION w_limit`` to two digits [rad/s].
    w_limit : float
        The loop's speed limit [rad/s]: the inner loop's bandwidth and ``pi / Tc`` in
        series (``pi / Tc`` alone with an ideal inner loop or the RCID model).
    inner_bandwidth : float or None
        The inner loop's bandwidth [rad/s] (None: ideal, or the RCID model).
    nyquist : float
        The controller's Nyquist frequency ``pi / Tc`` [rad/s].
    contact_mode : float
        ``sqrt((Kd + ke_top) / Md)`` [rad/s], the contact mode of equal dynamics on the
        stiffest surface checked.
    window : (float, float)
        Slowest and fastest w [rad/s] around ``wn`` for which a positive stable KF exists
        at every Ke of 9 log-spaced points of ``[ke_min, ke_top]`` with this Md and
        ``zeta`` (:func:`stable_dynamics_window`'s grid; edges bisected to
        :data:`W_STEP` in [1, 3000] rad/s; nan: none).
    tried : tuple of float
        Every inertia tried [kg], in order.
    moved : str
        ``""`` when ``wn`` is ``w_target``; ``"slower"`` when the window's top over
        :data:`ROOM` is below it (``wn`` is then that, rounded down to two digits);
        ``"middle"`` when the window is too narrow for the room on both sides (``wn`` its
        geometric middle).
    ke_min, ke_max, ke_top : float
        The requested range [N/m] and the stiffest surface checked, ``ke_max ke_margin``.
    ke : np.ndarray
        The stiffness grid checked [N/m] (:func:`design_contact`'s).
    loop : LoopModel
        The rates and model.
    """

    free: Impedance | None
    wn: float
    zeta: float
    mass: float
    w_target: float
    w_limit: float
    inner_bandwidth: float | None
    nyquist: float
    contact_mode: float
    window: tuple
    tried: tuple
    moved: str
    ke_min: float
    ke_max: float
    ke_top: float
    ke: np.ndarray
    loop: LoopModel

    @property
    def feasible(self) -> bool:
        """Whether free-space dynamics were found."""
        return self.free is not None

    def as_dict(self) -> dict:
        """JSON-ready (undefined numbers as None): ``feasible``, ``Md`` [kg], ``Bd`` [N
        s/m], ``Kd`` [N/m], ``wn_rad_s``, ``zeta``, ``w_target_rad_s``, ``w_limit_rad_s``,
        ``inner_bandwidth_rad_s``, ``nyquist_rad_s``, ``contact_mode_rad_s``,
        ``window_rad_s``, ``tried_Md``, ``moved``, the range [N/m] and the rule's
        constants."""

        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        f = self.free
        return {
            "feasible": self.feasible,
            "Md": None if f is None else float(f.M[0]),
            "Bd": None if f is None else float(f.B[0]),
            "Kd": None if f is None else float(f.K[0]),
            "wn_rad_s": num(self.wn),
            "zeta": self.zeta,
            "w_target_rad_s": self.w_target,
            "w_limit_rad_s": self.w_limit,
            "inner_bandwidth_rad_s": self.inner_bandwidth,
            "nyquist_rad_s": self.nyquist,
            "contact_mode_rad_s": num(self.contact_mode),
            "window_rad_s": [num(self.window[0]), num(self.window[1])],
            "tried_Md": list(self.tried),
            "moved": self.moved,
            "ke_min": self.ke_min,
            "ke_max": self.ke_max,
            "ke_top": self.ke_top,
            "rule": {
                "free_fraction": FREE_FRACTION,
                "contact_fraction": CONTACT_FRACTION,
                "room": ROOM,
            },  # fmt: skip
        }


def _all_stable(mass: float, zeta: float, checks, loop: LoopModel) -> np.ndarray:
    """For each ``(w, grid)`` of ``checks`` (a natural frequency [rad/s] and stiffnesses
    [N/m]): whether equal dynamics ``M = mass``, ``B = 2 zeta M w``, ``K = M w^2`` have a
    positive stable KF at every Ke of the grid (every pair's search side by side, each
    stopped at its first stable gain, as :func:`stable_dynamics_window` asks)."""
    problems, rtol, sizes = [], 1e-6, []
    for w, grid in checks:
        imp = Impedance(mass, 2.0 * zeta * mass * w, mass * w * w)
        found, rtol = _problems(imp, imp, grid, loop, 0)
        problems += found
        sizes.append(len(found))
    if not problems:
        return np.zeros(0, dtype=bool)
    has = largest_stable_gains(problems, rtol, stop_at_stable=True) > 0.0
    return np.array([bool(part.all()) for part in np.split(has, np.cumsum(sizes)[:-1])])


def _window_edges(mass, zeta, w, grid, loop, w_cap) -> tuple[float, float]:
    """The window of stable w [rad/s] around ``w`` (stable) for ``mass`` [kg]: both edges
    bisected in log together to :data:`W_STEP`, within [W_RANGE[0], w_cap] (the ends
    themselves taken as unstable: an edge within W_STEP of an end may be beyond it)."""
    lo_in, lo_out, hi_in, hi_out = w, W_RANGE[0], w, w_cap
    while True:
        probes = []
        if lo_in / lo_out > W_STEP:
            probes.append(("lo", math.sqrt(lo_in * lo_out)))
        if hi_out / hi_in > W_STEP:
            probes.append(("hi", math.sqrt(hi_in * hi_out)))
        if not probes:
            return lo_in, hi_in
        ok = _all_stable(mass, zeta, [(p, grid) for _, p in probes], loop)
        for (side, p), good in zip(probes, ok, strict=True):
            if side == "lo":
                lo_in, lo_out = (p, lo_out) if good else (lo_in, p)
            else:
                hi_in, hi_out = (p, hi_out) if good else (hi_in, p)


def design_free_space(
    ke_min: float,
    ke_max: float,
    loop: LoopModel | None = None,
    ke_margin: float = 1.25,
    n: int | None = None,
    zeta: float = FREE_ZETA,
) -> FreeSpaceDesign:
    """Free-space dynamics Md, Bd, Kd for a stiffness range, the rates and the inner loop.

    The recipe of docs/sizing.md (step 2), as a rule: the natural frequency ``w =
    FREE_FRACTION w_lim`` with ``w_lim = 1 / (1 / w_ii + Tc / pi)`` (the inner loop's
    bandwidth ``w_ii`` and the controller's Nyquist frequency in series; ``pi / Tc`` with
    an ideal inner loop or the RCID model), to two digits; ``Md`` puts the contact mode
    ``sqrt((Kd + Ke) / Md)`` at ``CONTACT_FRACTION w_lim`` on the stiffest surface checked,
    ``Ke = ke_max ke_margin`` (rounded up to two digits); ``Kd = Md w^2``, ``Bd = 2 zeta Md
    w``. The choice is checked on the sampled loop at the real rates: a positive stable KF
    must exist at every Ke (9 log-spaced points of the checked range, as
    :func:`stable_dynamics_window`) at ``w / ROOM``, room from the window's slow edge where
    the largest stable KF falls to 0; if not, ``Md`` is doubled (a heavier Md lowers the
    contact mode and widens the window at the slow end), at most :data:`FREE_TRIES` times
    and up to 1e6 kg. The window around ``w`` is then bisected on the same grid; when its
    top over ``ROOM`` is below ``w`` (the inner loop and the sampling limit it, not Md),
    ``w`` is slowed to that, rounded down to two digits. The contact dynamics and KF are
    designed on these dynamics (:func:`design_contact`, on its whole grid).

    Parameters
    ----------
    ke_min, ke_max : float
        Stiffness range [N/m], ``1 <= ke_min <= ke_max <= 1e12``.
    loop : LoopModel, optional
        Rates, inner loop and model (default: the 1-dof plant at 500 Hz / 1 kHz, ideal
        inner loop).
    ke_margin : float
        The range is checked up to ``ke_max * ke_margin`` [-], in [1, 100] (as
        :func:`design_contact`).
    n : int, optional
        Stiffness points, 2..400 (default: 8 per decade, at least 13; as
        :func:`design_contact`).
    zeta : float
        Damping ratio of the free-space dynamics [-], in [0.1, 10] (default 1: critical).

    Returns
    -------
    FreeSpaceDesign
        The dynamics [kg, N s/m, N/m], the natural frequency and the window [rad/s], the
        contact mode against the loop's limits [rad/s].

    Raises
    ------
    ParameterError
        If a value is out of range.

    Examples
    --------
    >>> from forceimpedance.analysis.design import design_free_space
    >>> from forceimpedance.analysis.loop_model import LoopModel
    >>> from forceimpedance.plants.onedof.inner_loop import InnerLoop
    >>> d = design_free_space(1e4, 1e7, LoopModel(inner_loop=InnerLoop("second_order")))
    >>> d.wn, float(d.free.M[0])  # the paper's 30 rad/s; a heavier Md than its 200 kg
    (32.0, 2400.0)
    """
    loop = loop or LoopModel()
    ke_min, ke_max, _, ke_margin, n = _checked_range(ke_min, ke_max, 1.0, ke_margin, n)
    zeta = v.in_range("zeta", zeta, 0.1, 10.0)
    top = ke_max * ke_margin
    grid = np.geomspace(ke_min, top, int(n))
    nyquist = math.pi / loop.controller_dt
    il = loop.inner_loop
    bw = float(il.bandwidth) if loop.model == "gaa" and il.kind != "ideal" else None
    w_lim = nyquist if bw is None else 1.0 / (1.0 / bw + 1.0 / nyquist)
    w_target = _round(FREE_FRACTION * w_lim)
    m_top = GAIN_RANGES["translational"]["M"][1]
    mass = min(m_top, _round_up(top / ((CONTACT_FRACTION * w_lim) ** 2 - w_target**2)))
    # the window's edges on stable_dynamics_window's grid of 9 stiffnesses (it is the
    # explanation; the design on these dynamics checks the whole grid, whose loops at w are
    # built here for it)
    coarse = np.geomspace(ke_min, top, 9)
    tried, ok = [], False
    for attempt in range(FREE_TRIES + 1):
        tried.append(mass)
        # room at the slow end: a stable KF at w / ROOM (the fast end is the loop's, which
        # a heavier Md does not move: w is slowed there instead)
        ok = bool(_all_stable(mass, zeta, [(w_target / ROOM, coarse), (w_target, grid)],
                              loop)[0])  # fmt: skip
        if ok or attempt == FREE_TRIES or 2.0 * mass > m_top:
            break
        mass *= 2.0
    if not ok:
        return FreeSpaceDesign(None, math.nan, zeta, mass, w_target, w_lim, bw, nyquist,
                               math.nan, (math.nan, math.nan), tuple(tried), "", ke_min,
                               ke_max, top, grid, loop)  # fmt: skip
    top_k, top_b = GAIN_RANGES["translational"]["K"][1], GAIN_RANGES["translational"]["B"][1]
    w_cap = min(W_RANGE[1], math.sqrt(top_k / mass), top_b / (2.0 * zeta * mass))
    window = _window_edges(mass, zeta, w_target / ROOM, coarse, loop, w_cap)
    w, moved = w_target, ""
    if w * ROOM > window[1]:  # slowed to the fastest stable w with room, two digits down
        e = math.floor(math.log10(window[1] / ROOM)) - 1
        w = math.floor(round(window[1] / ROOM / 10.0**e, 9)) * 10.0**e
        moved = "slower"
        if w < window[0] * ROOM:  # a window too narrow for the room: its middle
            w, moved = _round(math.sqrt(window[0] * window[1])), "middle"
    free = Impedance(mass, 2.0 * zeta * mass * w, mass * w * w, "x")
    mode = math.sqrt((mass * w * w + top) / mass)
    return FreeSpaceDesign(free, float(w), zeta, mass, w_target, w_lim, bw, nyquist, mode,
                           window, tuple(tried), moved, ke_min, ke_max, top, grid,
                           loop)  # fmt: skip

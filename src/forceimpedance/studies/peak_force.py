"""The largest approach speed that keeps the whole contact transient under a hard limit.

The force-impedance controller caps the *steady* contact force at fd; the transient can
exceed it. Two parts of it grow with the speed at which the reference meets the surface:

* the impact: before the force passes fd the force loop is inactive, and the first peak is
  the impedance's (:mod:`forceimpedance.analysis.impact`); on a stiff surface it grows about
  as ``v sqrt(Ke Mx)``;
* the ramp error: while the reference keeps pressing in at speed ``v`` the limited
  integrator (eq. 8) trails it, and the force settles at ``fd + Kf v / KF`` above the limit
  (the integrator's input ``(KF / Kf) (fd - fe)`` must equal ``-v`` to follow the
  reference).

:func:`max_approach_speed` finds, by simulation of the 1-dof plant at the user's rates and
inner loop, the largest speed ``v`` at which an approach at constant speed, through the
surface to a depth where the static force would be twice fd on the softest surface of the
range, never exceeds ``f_max`` on any stiffness of the range; then checks the answer on a
finer grid of stiffnesses: at ``v`` every run stays under ``f_max`` and at ``1.2 v`` one of
them exceeds it (the boundary is where it is claimed to be). The search bisects ``log v``
per stiffness; it assumes that the peak grows with the speed, which the check tests. The
check runs each stiffness at :data:`PHASES` phases of the reference against the controller's
samples (the peak where a reference stops on a stiff part moves with that phase) and lowers
the speed until the worst phase stays under ``f_max``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.stability import check_controller_stability
from forceimpedance.controllers.gains import DEFAULT_ALPHA, Impedance, paper_impedance
from forceimpedance.errors import ParameterError, StabilityWarning
from forceimpedance.laws import ForceImpedanceController
from forceimpedance.plants.onedof import ElasticSurface, InnerLoop
from forceimpedance.sim import Rates, Waypoints, simulate_1dof
from forceimpedance.sim.rates import MAX_PLANT_STEPS

#: Time the reference runs at full speed before it reaches the surface [s]: the free-space
#: impedance's tracking lag has settled by then (the paper's gains: a double pole at
#: 30 rad/s, 1e-5 of the lag left after 0.5 s).
RUN_UP = 0.5
#: Hold at the final depth after the approach [s], and the blends of the reference [s].
HOLD, BLEND = 0.5, 0.02
#: Bracket of the search [m/s] and its relative resolution.
SPEED_RANGE = (1e-4, 1.0)
RESOLUTION = 0.01
#: Stiffnesses between the search's grid that the check may add to the search.
REFINE = 3
#: The check's faster run, as a factor of the answer.
FASTER = 1.2
#: Phases of the reference against the controller's samples that the check runs: the whole
#: reference shifted by ``k / PHASES`` controller periods. The peak where the reference
#: stops on a stiff part moves with the sampling phase of the stop (the task of the gallery
#: example, 5e6 N/m: 29.90 .. 30.36 N over 8 phases at one speed); 4 phases came within
#: 0.01 N of 8 there.
PHASES = 4


@dataclass(frozen=True)
class ApproachLimit:
    """What :func:`max_approach_speed` found.

    Parameters
    ----------
    speed : float
        The largest approach speed [m/s] that keeps every run of the range under
        ``f_max`` (0 when even the slowest of the search exceeds it).
    fd : float
        The force limit of the controller [N].
    f_max : float
        The hard limit [N].
    depth : float
        Where the reference stops, past the surface [m].
    ke_worst : float
        The stiffness that sets ``speed`` [N/m].
    stiffnesses : np.ndarray
        The check's stiffnesses [N/m].
    peaks : np.ndarray
        The largest force of each at ``speed`` [N], the worst of :data:`PHASES` sampling
        phases of the reference.
    peaks_faster : np.ndarray
        The same at ``FASTER * speed`` [N].
    ramp_bound : float
        ``KF (f_max - fd) / Kf`` [m/s]: the speed whose ramp error alone reaches
        ``f_max`` (an upper bound of ``speed``).
    """

    speed: float
    fd: float
    f_max: float
    depth: float
    ke_worst: float
    stiffnesses: np.ndarray
    peaks: np.ndarray
    peaks_faster: np.ndarray
    ramp_bound: float

    @property
    def checked(self) -> bool:
        """Whether the check holds: under ``f_max`` everywhere at ``speed``, over it
        somewhere at ``FASTER * speed``."""
        return bool(np.all(self.peaks <= self.f_max) and np.any(self.peaks_faster > self.f_max))


def approach_reference(speed: float, depth: float, lag: float) -> tuple[Waypoints, float]:
    """The approach: at rest, then at ``speed`` from ``RUN_UP`` s (plus the tool's
    tracking ``lag``) before the surface at 0 to ``depth`` past it, then held.

    Parameters
    ----------
    speed : float
        Approach speed [m/s], > 0.
    depth : float
        Where the reference stops, past the surface [m].
    lag : float
        The free-space tracking lag at that speed, ``Bx speed / Kx`` [m]: the reference
        starts that much earlier so that the tool itself runs up for ``RUN_UP``.

    Returns
    -------
    Waypoints
        The desired position [m].
    float
        The run's duration [s].
    """
    start = -(speed * RUN_UP + lag)
    t1 = BLEND
    t2 = (depth - start) / speed
    t3 = t2 + BLEND
    xd = Waypoints((0.0, t1, t2, t3), (start, start + 0.5 * speed * BLEND,
                                       depth - 0.5 * speed * BLEND, depth),
                   (0.0, speed, speed, 0.0))  # fmt: skip
    return xd, t3 + HOLD


def _peak(free, contact, KF, alpha, fd, ke, speed, depth, rates, inner_loop,
          phase: float = 0.0) -> float:  # fmt: skip
    """The run's largest force [N]; ``phase`` shifts the reference's start back by that
    fraction of a controller period (contact and stop that much later against the
    samples)."""
    lag = float(free.B[0]) * speed / float(free.K[0])  # the free-space tracking lag
    xd, duration = approach_reference(speed, depth, lag + phase * speed * rates.controller_dt)
    r = _approach(free, contact, KF, alpha, fd, ke, 0.0, xd, duration, rates, inner_loop)
    return float(r.fe.max())


def _approach(free, contact, KF, alpha, fd, ke, surface_at, xd, duration, rates, inner_loop):
    """The 1-dof run of reference ``xd`` onto a surface of ``ke`` [N/m] at ``surface_at``
    [m], fresh controller; a run over the limit is a result here, not a warning."""
    ctrl = ForceImpedanceController(rates.controller_dt, free, contact, KF=KF, alpha=alpha)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)
        return simulate_1dof(ctrl, ElasticSurface(ke, surface_at), xd, fd=fd, duration=duration,
                             rates=rates, inner_loop=inner_loop)  # fmt: skip


def _fastest(peak, f_max: float, below: float | None = None) -> float:
    """The search for one stiffness: the largest speed of ``SPEED_RANGE`` [m/s] whose
    ``peak(speed)`` [N] stays under ``f_max`` [N], by bisection of ``log(speed)`` to
    ``RESOLUTION`` (0 when even the slowest exceeds it, the fastest when even that stays under).
    ``below``: a speed known to exceed ``f_max``; the search starts in ``[below / 2, below]``
    (the whole range when ``below / 2`` exceeds it too)."""
    a, b = SPEED_RANGE
    if below is not None and below / 2.0 > a and peak(below / 2.0) <= f_max:
        a, b = below / 2.0, below
        while b / a > 1.0 + RESOLUTION:
            m = math.sqrt(a * b)
            a, b = (m, b) if peak(m) <= f_max else (a, m)
        return a
    if peak(a) > f_max:
        return 0.0
    if peak(b) <= f_max:
        return b
    while b / a > 1.0 + RESOLUTION:
        m = math.sqrt(a * b)
        a, b = (m, b) if peak(m) <= f_max else (a, m)
    return a


def max_approach_speed(
    f_max: float,
    fd: float,
    stiffness: tuple[float, float],
    free: Impedance | None = None,
    contact: Impedance | None = None,
    KF: float = 40.0,
    alpha: float = DEFAULT_ALPHA,
    rates: Rates | None = None,
    inner_loop: InnerLoop | None = None,
    n: int = 9,
) -> ApproachLimit:
    """The largest approach speed that keeps the contact force under ``f_max``.

    Parameters
    ----------
    f_max : float
        Hard limit of the contact force [N], > fd.
    fd : float
        The controller's force limit [N], > 0.
    stiffness : (float, float)
        The range of surface stiffnesses ``(ke_min, ke_max)`` [N/m].
    free, contact : Impedance, optional
        Free-space and contact dynamics, one axis (default: the paper's; contact: ``free``).
    KF : float
        Force-loop gain [1/s], inside the sampled loop's bound over the range.
    alpha : float
        Pulling limit factor [-].
    rates : Rates, optional
        Plant step, inner-loop and controller periods [s] (default 0.1 / 1 / 2 ms).
    inner_loop : InnerLoop, optional
        The inner loop ``Gaa(s)`` (default: ideal, as the command line's).
    n : int
        Stiffnesses of the search, log-spaced over the range (the check uses ``2 n - 1``:
        those and the geometric midpoints), 2 .. 50.

    Returns
    -------
    ApproachLimit

    Raises
    ------
    ParameterError
        If ``f_max <= fd``, a value is out of range or the range is inverted.
    StabilityError
        If ``KF`` is at or beyond the sampled loop's bound somewhere in the range.
    """
    f_max = v.positive("f_max", f_max)
    fd = v.positive("fd", fd)
    if not f_max > fd:
        raise ParameterError(f"f_max ({f_max:g} N) must be > fd ({fd:g} N): the steady force "
                             "is fd, the transient adds to it")  # fmt: skip
    if not 2 <= int(n) <= 50:
        raise ParameterError(f"n must be in 2..50, got {n!r}")
    free = free or paper_impedance(1)
    contact = contact or free
    rates = rates or Rates()
    inner_loop = inner_loop or InnerLoop("ideal")
    lo, hi = v.stiffness("ke_min", stiffness[0]), v.stiffness("ke_max", stiffness[1])
    if hi < lo:
        raise ParameterError(f"ke_max ({hi:g}) must be >= ke_min ({lo:g})")
    ctrl = ForceImpedanceController(rates.controller_dt, free, contact, KF=KF, alpha=alpha)
    check_controller_stability(ctrl, (lo, hi), inner_loop, inner_dt=rates.inner_dt,
                               on_unstable="raise")  # fmt: skip
    kx = float(free.K[0])
    depth = 2.0 * fd * (1.0 / kx + 1.0 / lo)  # the static force would reach 2 fd on ke_min
    slowest = SPEED_RANGE[0]  # the search's longest run, at its slowest speed [s]
    # approach_reference's duration at that speed (computed, not built: a huge fd overflows)
    longest = (depth + slowest * RUN_UP + float(free.B[0]) * slowest / kx) / slowest + BLEND + HOLD
    if not longest / rates.plant_dt <= MAX_PLANT_STEPS:
        raise ParameterError(
            f"fd ({fd:g} N) puts the approach's end {depth * 1e3:.4g} mm past the surface (2 fd "
            f"(1/Kx + 1/ke_min), ke_min {lo:g} N/m): at the search's slowest speed "
            f"({slowest * 1e3:g} mm/s) a run of {longest:.4g} s, over the simulator's budget "
            f"of {MAX_PLANT_STEPS:.3g} plant steps of {rates.plant_dt:g} s; a smaller fd or "
            "a stiffer ke_min"
        )
    grid = np.geomspace(lo, hi, int(n)) if hi > lo else np.array([lo])

    def peak(ke, speed, phases=1):
        """The largest force [N] over ``phases`` sampling phases of the reference."""
        return max(_peak(free, contact, KF, alpha, fd, ke, speed, depth, rates, inner_loop,
                         k / phases) for k in range(phases))  # fmt: skip

    def fastest(ke, phases=1, below=None):
        return _fastest(lambda speed: peak(ke, speed, phases), f_max, below)

    speeds = [fastest(ke) for ke in grid]  # the search: one phase
    worst = int(np.argmin(speeds))
    speed, ke_worst = float(speeds[worst]), float(grid[worst])
    check = np.geomspace(lo, hi, 2 * int(n) - 1) if hi > lo else grid
    peaks = np.full(check.size, np.inf)
    for _ in range(REFINE + 1):  # between the search's stiffnesses and phases: tighter?
        if speed <= 0.0:
            break
        peaks = np.array([peak(ke, speed, PHASES) for ke in check])
        if np.all(peaks <= f_max):
            break
        i = int(np.argmax(peaks - f_max))
        speed, ke_worst = min(speed, fastest(float(check[i]), PHASES, speed)), float(check[i])
    faster = (np.array([peak(ke, FASTER * speed, PHASES) for ke in check]) if speed > 0
              else peaks)  # fmt: skip
    return ApproachLimit(
        speed=speed, fd=fd, f_max=f_max, depth=depth, ke_worst=ke_worst,
        stiffnesses=check, peaks=peaks, peaks_faster=faster,
        ramp_bound=float(KF) * (f_max - fd) / float(contact.K[0]),
    )  # fmt: skip


@dataclass(frozen=True)
class GuardedApproach:
    """What :func:`guarded_approach` found: a reference that runs fast through free space
    and at the guaranteed speed where the surface may be.

    Parameters
    ----------
    fast, slow : float
        The free-space speed and the contact speed (:attr:`ApproachLimit.speed`) [m/s].
    near, far : float
        The nearest and farthest positions the surface may have [m] (the reference
        moves toward +z).
    guard : float
        Where the reference has slowed to ``slow`` [m]: ``near - slow RUN_UP - Bx fast /
        Kx`` (the tool, ``Bx fast / Kx`` behind the reference at speed, catches up that
        much while it slows, then runs at ``slow`` for :data:`RUN_UP` before ``near``).
    start : float
        Where the reference starts at rest [m].
    limit : ApproachLimit
        The constant-speed search that gives ``slow``.
    stiffnesses : np.ndarray
        The check's stiffnesses [N/m] (the search's check grid).
    peaks : np.ndarray
        The largest force [N] of the guarded approach, shape (stiffnesses, 2): the surface
        at ``near`` and at ``far`` (the worst of :data:`PHASES` positions over a controller
        period's travel at ``slow``).
    peaks_fast : np.ndarray
        The largest force [N] of a constant approach at ``fast`` onto the surface at
        ``near`` (what a reference without the guard does), per stiffness.
    contact_time : float
        When the tool reaches ``far`` on the guarded reference, from the start [s] (the
        stiffest surface's first contact).
    contact_time_slow : float
        The same for a reference at ``slow`` all the way from ``start`` [s].
    """

    fast: float
    slow: float
    near: float
    far: float
    guard: float
    start: float
    limit: ApproachLimit
    stiffnesses: np.ndarray
    peaks: np.ndarray
    peaks_fast: np.ndarray
    contact_time: float
    contact_time_slow: float

    @property
    def holds(self) -> bool:
        """Whether every guarded run stayed under the hard limit."""
        return bool(np.all(self.peaks <= self.limit.f_max))

    def reference(self, depth: float | None = None) -> tuple[Waypoints, float]:
        """The guarded reference and its run's duration (:func:`guarded_reference`).

        Parameters
        ----------
        depth : float, optional
            Where it stops, past ``far`` [m] (default: the search's depth).

        Returns
        -------
        Waypoints
            The desired position [m].
        float
            The run's duration [s].
        """
        depth = self.limit.depth if depth is None else depth
        return guarded_reference(self.fast, self.slow, self.start, self.guard, self.far + depth)


def guarded_reference(fast: float, slow: float, start: float, guard: float,
                      end: float) -> tuple[Waypoints, float]:  # fmt: skip
    """A reference at rest at ``start``, at ``fast`` through free space, slowed to ``slow``
    by ``guard`` and on at ``slow`` to ``end``, then held (blends of :data:`BLEND` s,
    constant acceleration).

    Parameters
    ----------
    fast, slow : float
        Speeds [m/s], ``fast >= slow > 0``.
    start, guard, end : float
        Positions [m], in this order along +z with room for the blends.

    Returns
    -------
    Waypoints
        The desired position [m].
    float
        The run's duration [s].
    """
    if not fast >= slow > 0.0:
        raise ParameterError(f"fast must be >= slow > 0 m/s, got fast {fast!r}, slow {slow!r}")
    up, down, stop = 0.5 * fast * BLEND, 0.5 * (fast + slow) * BLEND, 0.5 * slow * BLEND
    if not (start + up < guard - down and guard < end - stop):
        raise ParameterError(f"the guarded reference needs start + {up:g} m < guard - {down:g}"
                             f" m and guard < end - {stop:g} m, got start {start:g}, guard "
                             f"{guard:g}, end {end:g} m")  # fmt: skip
    t1 = BLEND
    t2 = t1 + (guard - down - start - up) / fast
    t3 = t2 + BLEND
    t4 = t3 + (end - stop - guard) / slow
    t5 = t4 + BLEND
    xd = Waypoints((0.0, t1, t2, t3, t4, t5),
                   (start, start + up, guard - down, guard, end - stop, end),
                   (0.0, fast, fast, slow, slow, 0.0))  # fmt: skip
    return xd, t5 + HOLD


def guarded_approach(limit: ApproachLimit, fast: float, band: tuple[float, float],
                     free: Impedance | None = None, contact: Impedance | None = None,
                     KF: float = 40.0, alpha: float = DEFAULT_ALPHA, rates: Rates | None = None,
                     inner_loop: InnerLoop | None = None, free_travel: float | None = None
                     ) -> GuardedApproach:  # fmt: skip
    """A guarded approach under the hard limit of ``limit``: fast where the surface cannot
    be, at ``limit.speed`` where it may be, checked by simulation.

    The peak of a contact is set by the tool's speed when it meets the surface. The
    reference runs at ``fast`` and slows to ``limit.speed`` early enough that the tool
    itself runs at that speed for :data:`RUN_UP` before the nearest position the surface
    may have (the state :func:`max_approach_speed` searched from); from there on every
    surface position of ``band`` is met as in the search. Checked on the search's stiffness
    grid with the surface at both ends of the band; compared with a constant approach at
    ``fast`` (the same law without the guard) and with a constant approach at
    ``limit.speed`` from the same start (how much time the guard saves).

    Parameters
    ----------
    limit : ApproachLimit
        :func:`max_approach_speed`'s answer, with the same gains, rates and inner loop.
    fast : float
        The free-space speed [m/s], >= ``limit.speed``.
    band : (float, float)
        The nearest and farthest positions the surface may have [m], along +z.
    free, contact, KF, alpha, rates, inner_loop
        As for :func:`max_approach_speed`.
    free_travel : float, optional
        Free-space travel at ``fast`` before the guard [m] (default: ``0.5 fast``, half a
        second of it).

    Returns
    -------
    GuardedApproach

    Raises
    ------
    ParameterError
        If the limit found no speed, ``fast`` is below it or the band is inverted.
    """
    if not limit.speed > 0.0:
        raise ParameterError("limit.speed is 0: no approach speed keeps the force under the "
                             "limit, nothing to guard")  # fmt: skip
    fast = v.positive("fast", fast)
    if fast < limit.speed:
        raise ParameterError(f"fast must be >= limit.speed ({limit.speed:g} m/s), got {fast!r}")
    near, far = float(band[0]), float(band[1])
    if not (math.isfinite(near) and math.isfinite(far) and near <= far):
        raise ParameterError(f"band must be finite (near, far) with near <= far, got {band!r}")
    free = free or paper_impedance(1)
    contact = contact or free
    rates = rates or Rates()
    inner_loop = inner_loop or InnerLoop("ideal")
    slow = limit.speed
    ratio = float(free.B[0]) / float(free.K[0])  # the free-space ramp lag per speed [s]
    guard = near - slow * RUN_UP - ratio * fast
    travel = 0.5 * fast if free_travel is None else v.positive("free_travel", free_travel)
    start = guard - 0.5 * (fast + slow) * BLEND - travel - 0.5 * fast * BLEND
    end = far + limit.depth

    def run(ke, xd, duration, surface_at):
        return _approach(free, contact, KF, alpha, limit.fd, ke, surface_at, xd, duration,
                         rates, inner_loop)  # fmt: skip

    xd, duration = guarded_reference(fast, slow, start, guard, end)
    if not duration / rates.plant_dt <= MAX_PLANT_STEPS:
        raise ParameterError(
            f"band {band!r} m is {(far - near) * 1e3:.4g} mm deep: at the contact speed "
            f"({slow * 1e3:.3g} mm/s) a run of {duration:.4g} s, over the simulator's budget "
            f"of {MAX_PLANT_STEPS:.3g} plant steps of {rates.plant_dt:g} s"
        )
    ke_stiff = float(limit.stiffnesses[-1])
    # the surface's position within a controller period of travel: the sampling phases
    shift = slow * rates.controller_dt / PHASES
    peaks = np.array([[max(run(ke, xd, duration, z + k * shift).fe.max() for k in range(PHASES))
                       for z in (near, far)] for ke in limit.stiffnesses])  # fmt: skip
    stiff_far = run(ke_stiff, xd, duration, far)
    contact_time = float(stiff_far.t[np.argmax(stiff_far.fe > 0.0)])
    fast_ref, fast_duration = guarded_reference(fast, fast, start, guard, end)  # no guard
    peaks_fast = np.array([run(ke, fast_ref, fast_duration, near).fe.max()
                           for ke in limit.stiffnesses])  # fmt: skip
    # a constant approach at the contact speed from the same start meets far after the
    # blend, the distance and the free-space lag
    contact_time_slow = BLEND + (far - start - 0.5 * slow * BLEND) / slow + ratio
    return GuardedApproach(fast=fast, slow=slow, near=near, far=far, guard=guard, start=start,
                           limit=limit, stiffnesses=limit.stiffnesses, peaks=peaks,
                           peaks_fast=peaks_fast, contact_time=contact_time,
                           contact_time_slow=contact_time_slow)  # fmt: skip

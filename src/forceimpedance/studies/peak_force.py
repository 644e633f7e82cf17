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
per stiffness; it assumes that the peak grows with the speed, which the check tests.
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
        The largest force of each at ``speed`` [N].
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


def _peak(free, contact, KF, alpha, fd, ke, speed, depth, rates, inner_loop) -> float:
    ctrl = ForceImpedanceController(rates.controller_dt, free, contact, KF=KF, alpha=alpha)
    lag = float(free.B[0]) * speed / float(free.K[0])  # the free-space tracking lag
    xd, duration = approach_reference(speed, depth, lag)
    with warnings.catch_warnings():  # a run over the limit is a result here, not a warning
        warnings.simplefilter("ignore", StabilityWarning)
        r = simulate_1dof(ctrl, ElasticSurface(ke, 0.0), xd, fd=fd, duration=duration,
                          rates=rates, inner_loop=inner_loop)  # fmt: skip
    return float(r.fe.max())


def _fastest(peak, f_max: float) -> float:
    """The search for one stiffness: the largest speed of ``SPEED_RANGE`` [m/s] whose
    ``peak(speed)`` [N] stays under ``f_max`` [N], by bisection of ``log(speed)`` to
    ``RESOLUTION`` (0 when even the slowest exceeds it, the fastest when even that stays under)."""
    a, b = SPEED_RANGE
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
    grid = np.geomspace(lo, hi, int(n)) if hi > lo else np.array([lo])

    def peak(ke, speed):
        return _peak(free, contact, KF, alpha, fd, ke, speed, depth, rates, inner_loop)

    def fastest(ke):
        return _fastest(lambda speed: peak(ke, speed), f_max)

    speeds = [fastest(ke) for ke in grid]
    worst = int(np.argmin(speeds))
    speed, ke_worst = float(speeds[worst]), float(grid[worst])
    check = np.geomspace(lo, hi, 2 * int(n) - 1) if hi > lo else grid
    peaks = np.full(check.size, np.inf)
    for _ in range(REFINE + 1):  # a stiffness between the search's may be tighter
        if speed <= 0.0:
            break
        peaks = np.array([peak(ke, speed) for ke in check])
        if np.all(peaks <= f_max):
            break
        i = int(np.argmax(peaks - f_max))
        speed, ke_worst = min(speed, fastest(float(check[i]))), float(check[i])
    faster = np.array([peak(ke, FASTER * speed) for ke in check]) if speed > 0 else peaks
    return ApproachLimit(
        speed=speed, fd=fd, f_max=f_max, depth=depth, ke_worst=ke_worst,
        stiffnesses=check, peaks=peaks, peaks_faster=faster,
        ramp_bound=float(KF) * (f_max - fd) / float(contact.K[0]),
    )  # fmt: skip

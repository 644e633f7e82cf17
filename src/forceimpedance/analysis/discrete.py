"""The force-controlled loop of one axis in discrete time, as the simulator runs it.

The controller (period Tc, :mod:`forceimpedance.kernels.controller`, push integrator
active, structured form of Fig. 4) samples the position, velocity and contact force
``fe = Ke (x - xe)``; its acceleration reference is held (zero-order hold) and sampled by the
inner loop (period Ti, ``Tc = m Ti``), optionally one inner period late (computation delay);
the inner loop ``Gaa(s)`` and the double integrator are discretised exactly at Ti. The
closed loop is a linear map of ``[plant state, x_delta, v_delta, u_push (, held reference)]``
per controller period; it is stable when every eigenvalue lies inside the unit circle.

The force-loop gain enters the kernel only through the push integrator's gain
``g = Tc KF / Kf`` (field ``gi`` of the parameter record), and only in the update of
``u_push``, linearly. So the closed-loop matrix is ``A(KF) = A0 + g(KF) A1``: ``A0`` and
``A1`` are read off the kernel (:func:`~forceimpedance.controllers.linear.linear_maps` at
``gi = 0`` and ``gi = 1``, the linearity checked at ``gi = 2``) once per gain set,
stiffness, rates and inner loop, and a gain search costs one small eigenvalue problem per
step. The plant's and the controller's matrix exponentials are cached.
"""

from __future__ import annotations

import functools
import math
import warnings
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.controllers.gains import Impedance, require_force_limited
from forceimpedance.controllers.linear import linear_maps
from forceimpedance.laws.force_impedance import pack
from forceimpedance.plants.onedof.inner_loop import InnerLoop, discretize

if TYPE_CHECKING:  # python-control is imported where a transfer function is built
    import control as ct


class DiscreteLoop:
    """Closed-loop matrix and the open force loop of one axis (period ``period``).

    Parameters
    ----------
    closed : (n, n) array
        Closed-loop state matrix over one controller period.
    open_ss : control.StateSpace or None
        Force loop broken at the push integrator, from its output ``u`` [m] to ``fe`` [N]
        (the integrator removed); ``None``: built from ``closed`` on first use (needs
        ``force_output``).
    integrator_gain : float
        ``g = Tc KF / Kf`` [m/N].
    period : float
        Controller period Tc [s].
    integrator : int
        Index of the push integrator's state in ``closed``.
    force_output : (n,) array, optional
        Row giving the measured contact force [N] from the closed-loop state.
    """

    def __init__(self, closed, open_ss=None, integrator_gain=0.0, period=2e-3, integrator=-1,
                 force_output=None):  # fmt: skip
        self._closed = closed
        self._open_ss = open_ss
        self._integrator_gain = float(integrator_gain)
        self._period = float(period)
        self._integrator = int(integrator)
        self._force_output = force_output

    @property
    def closed(self) -> np.ndarray:
        """Closed-loop state matrix over one controller period (read-only)."""
        return self._closed

    @property
    def integrator_gain(self) -> float:
        """The push integrator's gain per period, ``Tc KF / Kf`` [m/N]."""
        return self._integrator_gain

    @property
    def period(self) -> float:
        """Controller period Tc [s]."""
        return self._period

    @property
    def integrator(self) -> int:
        """Index of the push integrator's state in :attr:`closed`."""
        return self._integrator

    def __repr__(self) -> str:
        return (
            f"DiscreteLoop(states={self._closed.shape[0]}, "
            f"integrator_gain={self._integrator_gain:g}, period={self._period:g})"
        )

    def _keep(self) -> list[int]:
        i = self._integrator % self._closed.shape[0]
        return [j for j in range(self._closed.shape[0]) if j != i]

    @property
    def open_ss(self) -> ct.StateSpace:
        """The force loop broken at the integrator: from its output u [m] to fe [N]
        (python-control, built on first use)."""
        if self._open_ss is None:
            import control as ct

            if self._force_output is None:
                raise ValueError("DiscreteLoop without open_ss needs force_output")
            keep = self._keep()
            a_open = self._closed[np.ix_(keep, keep)]
            b_open = self._closed[keep, self._integrator].reshape(-1, 1)
            c_open = np.asarray(self._force_output, dtype=float)[keep].reshape(1, -1)
            self._open_ss = ct.ss(a_open, b_open, c_open, np.zeros((1, 1)), self._period)
        return self._open_ss

    def poles(self) -> np.ndarray:
        """Closed-loop eigenvalues (z-domain, dimensionless), largest modulus first."""
        z = np.linalg.eigvals(self._closed)
        return z[np.argsort(-np.abs(z), kind="stable")]

    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus of the closed loop (stable: < 1)."""
        return float(np.max(np.abs(np.linalg.eigvals(self._closed))))

    def impedance_only_stable(self) -> bool:
        """Stability without the force loop (the integrator's state removed): then a small
        positive KF is stable too, its integrator pole moving in from z = 1."""
        keep = self._keep()
        sub = self._closed[np.ix_(keep, keep)]
        return bool(np.max(np.abs(np.linalg.eigvals(sub))) < 1.0)

    def is_stable(self) -> bool:
        """Whether every closed-loop eigenvalue lies inside the unit circle."""
        return self.spectral_radius() < 1.0

    def loop_transfer(self) -> ct.TransferFunction:
        """Force loop broken at the integrator: ``L(z) = g/(z - 1) G_fe,u(z)`` (negative
        feedback), for margins."""
        import control as ct

        integ = ct.tf([self._integrator_gain], [1.0, -1.0], self._period)
        return integ * ct.ss2tf(self.open_ss)

    def margins(self) -> dict:
        """Gain margin (factor), phase margin [deg] and their frequencies [rad/s]."""
        import control as ct

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # python-control's method fallback
            gm, pm, _, wpc, wgc, _ = ct.stability_margins(self.loop_transfer(), returnall=False)
        return {
            "gain_margin": float(gm),
            "phase_margin_deg": float(pm),
            "phase_crossover_rad_s": float(wpc),
            "gain_crossover_rad_s": float(wgc),
        }


def _frozen(*arrays):
    for a in arrays:
        if a is not None:
            a.setflags(write=False)
    return arrays


@functools.lru_cache(maxsize=64)
def _plant_blocks(inner: InnerLoop, ti: float, m: int, delay: bool):
    """Plant transition over one controller period (m inner periods, input held) and the
    input gains: all new, or, with the delay, the previous reference over the first inner
    period (``g_old``) and the new one over the rest (``g_new``). Cached (read-only)."""
    a, b = inner.state_space()
    phi, gam = discretize(a, b, ti, m)  # after j+1 inner periods
    g_all = gam[m - 1]
    if not delay:
        return (*_frozen(phi[m - 1].copy(), g_all.copy()), None, a.shape[0])
    g_old = phi[m - 2] @ gam[0] if m > 1 else gam[0]
    return (*_frozen(phi[m - 1].copy(), g_all - g_old, g_old.copy()), a.shape[0])


def _check_affine(m0, m1, m2) -> None:
    for x0, x1, x2 in zip(m0, m1, m2, strict=True):
        scale = max(1.0, float(np.max(np.abs(x2))))
        if not np.allclose(x2 - x1, x1 - x0, rtol=0.0, atol=1e-9 * scale):
            raise RuntimeError(
                "the controller kernel's law is no longer affine in the integrator gain gi; "
                "analysis.discrete's cheap gain update does not apply"
            )


@functools.lru_cache(maxsize=1024)
def _controller_maps(tc: float, mx: float, bx: float, kx: float, mf: float, bf: float,
                     kf: float):  # fmt: skip
    """The controller's linear maps read off the kernel at ``gi = 0`` and ``gi = 1``, and
    ``gi`` per unit KF (from :func:`pack`). Cached (read-only)."""
    p = pack(tc, (mx, bx, kx), (mf, bf, kf), [1.0], [0.0])
    g_unit = float(p[0]["gi"])
    rows = []
    for gi in (0.0, 1.0, 2.0):
        q = p.copy()
        q[0]["gi"] = gi
        rows.append(linear_maps(q))
    _check_affine(*rows)
    return _frozen(*rows[0]), _frozen(*rows[1]), g_unit


def _assemble(maps, phi, g_new, g_old, n, Ke, delay):
    """The closed-loop matrix from the controller's maps and the plant blocks."""
    ca, cb, cc, cd = maps
    # the controller sees x, v (the plant's first two states) and fe = Ke x, every
    # reference constant (a perturbation of the equilibrium)
    sense = np.zeros((7, n))
    sense[0, 0] = 1.0
    sense[1, 1] = 1.0
    sense[2, 0] = Ke
    row_p = cd[0] @ sense  # acceleration reference from the plant state
    row_c = cc[0]  # ... and from the controller state
    nc = ca.shape[0]  # xD, vD, u and any further state of the law
    nd = 1 if delay else 0
    size = n + nc + nd
    a = np.zeros((size, size))
    # plant: z+ = phi z + g_new acc_k (+ g_old acc_{k-1})
    a[:n, :n] = phi + np.outer(g_new, row_p)
    a[:n, n : n + nc] = np.outer(g_new, row_c)
    if delay:
        a[:n, n + nc] = g_old
        a[n + nc, :n] = row_p
        a[n + nc, n : n + nc] = row_c
    # controller: s+ = A s + B w
    a[n : n + nc, :n] = cb @ sense
    a[n : n + nc, n : n + nc] = ca
    return a


class GainProblem(NamedTuple):
    """One loop affine in KF for the gain search: closed-loop matrix
    ``base + (KF g_unit) slope`` (stable: spectral radius < 1).

    Parameters
    ----------
    base, slope : (n, n) arrays
        The KF-independent parts of the closed-loop matrix [-].
    g_unit : float
        The integrator gain per unit KF [m/N per 1/s].
    integrator : int
        The force loop's integrator state: without it (the matrix at KF = 1 less its row
        and column) the loop is the impedance alone, whose instability makes the search's
        answer 0 at once.
    """

    base: np.ndarray
    slope: np.ndarray
    g_unit: float
    integrator: int


class _LoopParts:
    """The KF-independent parts of one discrete loop: ``A(KF) = base + g(KF) slope``."""

    def __init__(self, base, slope, g_unit, period, integrator, force_output):
        self.base, self.slope = base, slope
        self.g_unit, self.period = g_unit, period
        self.integrator, self.force_output = integrator, force_output

    @functools.cached_property
    def impedance_only(self) -> bool:
        """Stability without the force loop (computed on first use: the batched searches
        compute it for many loops at once)."""
        return self.loop(1.0).impedance_only_stable()

    def gain(self, KF: float) -> float:
        return KF * self.g_unit

    def closed(self, KF: float) -> np.ndarray:
        return self.base + self.gain(KF) * self.slope

    def radius(self, KF: float) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.closed(KF)))))

    def radii(self, KF) -> np.ndarray:
        """Spectral radii for an array of gains (one batched eigenvalue call)."""
        g = np.asarray(KF, dtype=float) * self.g_unit
        mats = self.base[None, :, :] + g[:, None, None] * self.slope[None, :, :]
        return np.max(np.abs(np.linalg.eigvals(mats)), axis=-1)

    def stable(self, KF: float) -> bool:
        return self.radius(KF) < 1.0

    def loop(self, KF: float) -> DiscreteLoop:
        return DiscreteLoop(self.closed(KF), None, self.gain(KF), self.period, self.integrator,
                            self.force_output)  # fmt: skip

    @property
    def problem(self) -> GainProblem:
        """The loop as a :class:`GainProblem` (for :func:`largest_stable_gains`)."""
        return GainProblem(self.base, self.slope, self.g_unit, self.integrator)


@functools.lru_cache(maxsize=8192)
def _parts_cached(imp: tuple, Ke: float, tc: float, ti: float, m: int, inner: InnerLoop,
                  delay: bool) -> _LoopParts:  # fmt: skip
    maps0, maps1, g_unit = _controller_maps(tc, *imp)
    phi, g_new, g_old, n = _plant_blocks(inner, ti, m, delay)
    base = _assemble(maps0, phi, g_new, g_old, n, Ke, delay)
    # only the u_push row differs: bitwise-equal elsewhere, so the slope is exact there
    slope = _assemble(maps1, phi, g_new, g_old, n, Ke, delay) - base
    force = np.zeros(base.shape[0])
    force[0] = Ke
    _frozen(base, slope, force)
    return _LoopParts(base, slope, g_unit, tc, n + 2, force)


def _parts(free, contact, Ke, controller_dt, inner_dt, inner_loop, delay, axis) -> _LoopParts:
    Ke = v.positive("Ke", Ke)
    tc = v.period("controller_dt", controller_dt)
    ti = v.period("inner_dt", inner_dt)
    m = v.whole_multiple("controller_dt", tc, "inner_dt", ti)
    inner = inner_loop or InnerLoop("ideal")
    require_force_limited(free, contact, "the force-loop analysis", [axis])
    imp = (float(free.M[axis]), float(free.B[axis]), float(free.K[axis]),
           float(contact.M[axis]), float(contact.B[axis]), float(contact.K[axis]))  # fmt: skip
    return _parts_cached(imp, Ke, tc, ti, m, inner, bool(delay))


def clear_caches() -> None:
    """Forget the cached plant blocks, controller maps and loop parts (they are pure
    functions of their arguments; this only frees memory or times a cold start)."""
    for f in (_parts_cached, _controller_maps, _plant_blocks):
        f.cache_clear()


def discrete_loop(
    free: Impedance,
    contact: Impedance,
    KF: float,
    Ke: float,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    axis: int = 0,
) -> DiscreteLoop:
    """Build the discrete closed loop (see the module docstring).

    Parameters
    ----------
    free, contact : Impedance
        Free-space (Mx, Bx, Kx) and contact (Mf, Bf, Kf) dynamics [kg, N s/m, N/m].
    KF : float
        Force-loop integral gain [1/s], > 0.
    Ke : float
        Surface stiffness [N/m], > 0.
    controller_dt : float
        Controller period Tc [s], a whole multiple of ``inner_dt``.
    inner_dt : float
        Inner-loop period Ti [s].
    inner_loop : InnerLoop, optional
        Model of ``Gaa(s)`` (default: ideal).
    delay : bool
        One inner period of computation delay.
    axis : int
        Which axis of the impedances to use.

    Returns
    -------
    DiscreteLoop
        The closed-loop matrix over one controller period; the open loop (python-control)
        and the margins are computed on demand.
    """
    KF = v.positive("KF", KF)
    parts = _parts(free, contact, Ke, controller_dt, inner_dt, inner_loop, delay, axis)
    return parts.loop(KF)


def controller_loop(
    controller,
    Ke: float,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
) -> DiscreteLoop:
    """The discrete closed loop of any law's controller in contact with a 1-dof plant.

    The law's linear maps are read off its own step in the regime its law declares
    (:func:`~forceimpedance.controllers.linear.linear_maps`, :attr:`Law.linear
    <forceimpedance.laws.Law.linear>`) and closed around the inner loop and the double
    integrator sampled at the controller's period (as :func:`discrete_loop` does for the
    paper's law): a law of one's own gets the same analysis.

    Parameters
    ----------
    controller : Controller
        A one-axis controller (its first axis is used); its period is the controller
        period Tc.
    Ke : float
        Surface stiffness [N/m], > 0.
    inner_dt : float
        Inner-loop period Ti [s]; Tc a whole multiple of it.
    inner_loop : InnerLoop, optional
        Model of ``Gaa(s)`` (default: ideal).
    delay : bool
        One inner period of computation delay.

    Returns
    -------
    DiscreteLoop
        Its ``poles()``, ``spectral_radius()`` and ``is_stable()`` (no integrator of the
        paper's force loop is singled out).

    Raises
    ------
    ParameterError
        If a value is out of range or the law declares no linear regime.
    """
    Ke = v.positive("Ke", Ke)
    tc = controller.period
    ti = v.period("inner_dt", inner_dt)
    m = v.whole_multiple("controller's period", tc, "inner_dt", ti)
    phi, g_new, g_old, n = _plant_blocks(inner_loop or InnerLoop("ideal"), ti, m, bool(delay))
    maps = linear_maps(controller.params)
    closed = _assemble(maps, phi, g_new, g_old, n, Ke, bool(delay))
    return DiscreteLoop(closed, None, 0.0, tc)


def kf_max_discrete_grid(
    free: Impedance,
    contact: Impedance,
    Ke,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    axis: int = 0,
    rtol: float = 1e-6,
) -> np.ndarray:
    """:func:`kf_max_discrete` at each stiffness of ``Ke``, the searches run side by side
    (:func:`largest_stable_gains`: one batched eigenvalue call per step of all of them).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    Ke : sequence of float
        Surface stiffnesses [N/m], each > 0.
    controller_dt, inner_dt, inner_loop, delay, axis, rtol
        As for :func:`kf_max_discrete` (periods [s], ``rtol`` [-]).

    Returns
    -------
    np.ndarray
        The bound at each stiffness [1/s], :func:`kf_max_discrete`'s to the bit.
    """
    parts = [_parts(free, contact, k, controller_dt, inner_dt, inner_loop, delay, axis)
             for k in np.atleast_1d(np.asarray(Ke, dtype=float))]  # fmt: skip
    return largest_stable_gains([p.problem for p in parts], rtol)


def kf_max_discrete(
    free: Impedance,
    contact: Impedance,
    Ke: float,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    axis: int = 0,
    rtol: float = 1e-6,
) -> float:
    """Largest KF for which the discrete loop is stable, by :func:`largest_stable_gain`.

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    Ke : float
        Surface stiffness [N/m], > 0.
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s] (``controller_dt`` a whole multiple).
    inner_loop : InnerLoop, optional
        Model of ``Gaa(s)`` (default: ideal).
    delay : bool
        One inner period of computation delay.
    axis : int
        Which axis of the impedances to use.
    rtol : float
        Relative tolerance of the bisection [-].

    Returns
    -------
    float
        The bound [1/s]; 0 if the impedance alone is unstable in contact, ``inf`` if no
        KF up to 1e9 1/s is unstable.
    """
    parts = _parts(free, contact, Ke, controller_dt, inner_dt, inner_loop, delay, axis)
    return largest_stable_gain(parts.stable, parts.impedance_only, rtol)


class _Found(Exception):
    pass


def has_stable_gain(
    free: Impedance,
    contact: Impedance,
    Ke: float,
    controller_dt: float = 2e-3,
    inner_dt: float = 1e-3,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    axis: int = 0,
) -> bool:
    """Whether ``kf_max_discrete(...) > 0``, without the search to the bound: the same
    sequence of tests as :func:`largest_stable_gain`, stopped at the first stable one.

    Parameters
    ----------
    free, contact, Ke, controller_dt, inner_dt, inner_loop, delay, axis
        As for :func:`kf_max_discrete` (Ke [N/m], periods [s]).

    Returns
    -------
    bool
        True when some positive KF [1/s] is stable.
    """
    parts = _parts(free, contact, Ke, controller_dt, inner_dt, inner_loop, delay, axis)

    def probe(gain):
        if parts.stable(gain):
            raise _Found
        return False

    try:
        return largest_stable_gain(probe, parts.impedance_only) > 0.0
    except _Found:
        return True


_SCAN, _BISECT, _DONE = 0, 1, 2


def largest_stable_gains(problems, rtol: float = 1e-6, start: float = 1e-2, cap: float = 1e9,
                         stop_at_stable: bool = False) -> np.ndarray:  # fmt: skip
    """:func:`largest_stable_gain` for several loops at once, in lockstep.

    Each loop follows the very sequence of gains the scalar search tries (the geometric
    scan from ``start``, then the bisection to ``rtol``), with its matrix formed as
    :meth:`_LoopParts.closed` forms it, so each answer is the scalar one's to the bit; the
    loops still searching are tested together, one batched eigenvalue call per step (a
    6 x 6 eigenvalue problem costs about 10 us batched against 60 to 140 us alone, most
    of it numpy's per-call overhead).

    Parameters
    ----------
    problems : sequence of GainProblem
        The loops (any sizes).
    rtol : float
        Relative width of the final bracket [-].
    start, cap : float
        First and largest gain tried [1/s].
    stop_at_stable : bool
        Stop each search at its first stable gain (:func:`has_stable_gain`'s question).

    Returns
    -------
    np.ndarray
        The bounds [1/s] (0 when unstable without the force loop, ``inf`` when nothing
        below ``cap`` is unstable); with ``stop_at_stable``, 1.0 where some gain of the
        sequence is stable and 0.0 where none is.
    """
    result = np.zeros(len(problems))
    sizes = np.array([(p.base.shape[0], p.integrator % p.base.shape[0]) for p in problems],
                     dtype=int).reshape(-1, 2)  # fmt: skip
    for n, i_int in np.unique(sizes, axis=0):  # one stack per matrix size and integrator
        sel = np.flatnonzero((sizes[:, 0] == n) & (sizes[:, 1] == i_int))
        group = [problems[i] for i in sel]
        base = np.stack([p.base for p in group])
        slope = np.stack([p.slope for p in group])
        g_unit = np.array([p.g_unit for p in group], dtype=float)
        # without the force loop (as DiscreteLoop.impedance_only_stable: KF = 1, the
        # integrator's row and column removed), all in one eigenvalue call
        keep = np.array([j for j in range(n) if j != i_int])
        full = base + g_unit[:, None, None] * slope
        sub = full[:, keep[:, None], keep[None, :]]
        alone = np.max(np.abs(np.linalg.eigvals(sub)), axis=-1) < 1.0
        result[sel] = _lockstep(base, slope, g_unit, alone, rtol, float(start), cap,
                                stop_at_stable)  # fmt: skip
    return result


def _lockstep(base, slope, g_unit, impedance_only, rtol, start, cap, stop_at_stable):
    """:func:`largest_stable_gains` on stacked matrices of one size."""
    k = base.shape[0]
    lo = np.zeros(k)
    hi = np.full(k, start)
    result = np.zeros(k)
    phase = np.where(impedance_only, _SCAN, _DONE)
    while True:
        act = np.flatnonzero(phase != _DONE)
        if act.size == 0:
            return result
        scan = phase[act] == _SCAN
        test = np.where(scan, hi[act], 0.5 * (lo[act] + hi[act]))
        gain = test * g_unit[act]  # KF g_unit, then times the slope: as closed() does
        mats = base[act] + gain[:, None, None] * slope[act]
        ok = np.max(np.abs(np.linalg.eigvals(mats)), axis=-1) < 1.0
        if stop_at_stable:
            result[act[ok]] = 1.0
            phase[act[ok]] = _DONE
            act, scan, test, ok = act[~ok], scan[~ok], test[~ok], ok[~ok]
        # the scan: a stable gain moves on by 1.5 (to the cap at most)
        up = act[scan & ok]
        lo[up] = hi[up]
        hi[up] *= 1.5
        capped = up[hi[up] > cap]
        result[capped] = 1.0 if stop_at_stable else math.inf
        phase[capped] = _DONE
        # the first unstable gain of the scan starts the bisection of (lo, hi]
        phase[act[scan & ~ok]] = _BISECT
        lo[act[~scan & ok]] = test[~scan & ok]
        hi[act[~scan & ~ok]] = test[~scan & ~ok]
        moved = act[~(scan & ok)]  # the bracket changed or was entered: is it narrow?
        narrow = moved[~(hi[moved] - lo[moved] > rtol * hi[moved])]
        result[narrow] = (lo[narrow] > 0.0).astype(float) if stop_at_stable else lo[narrow]
        phase[narrow] = _DONE


def largest_stable_gain(stable, stable_without_force_loop: bool, rtol: float = 1e-6,
                        start: float = 1e-2, cap: float = 1e9) -> float:  # fmt: skip
    """Largest KF with ``stable(KF)`` true.

    0 when the loop is unstable without the force loop; otherwise a geometric scan from
    ``start`` to the first unstable KF (bisecting between 0 and ``start`` if that is
    already unstable), then bisection to ``rtol``. (Starting at a small but not tiny KF
    keeps the integrator's pole, which sits at z = 1 - O(KF T), clear of rounding.)

    Parameters
    ----------
    stable : callable
        ``stable(KF) -> bool`` for a gain KF [1/s].
    stable_without_force_loop : bool
        Stability with the force loop removed.
    rtol : float
        Relative width of the final bracket [-].
    start : float
        First gain tried [1/s].
    cap : float
        Largest gain tried [1/s].

    Returns
    -------
    float
        The bound [1/s] (lower end of the final bracket), 0, or ``inf`` when nothing
        below ``cap`` is unstable.
    """
    if not stable_without_force_loop:
        return 0.0
    lo, hi = 0.0, start
    if stable(hi):
        lo = hi
        while stable(hi):
            lo = hi
            hi *= 1.5
            if hi > cap:
                return math.inf
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo

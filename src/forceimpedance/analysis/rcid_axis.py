"""A linear model of one RCID task axis in force-limited contact, at the real rates.

Unlike :mod:`.discrete`, which takes the inner loop as a transfer function ``Gaa(s)`` with the
contact force perfectly compensated, this follows what the RCID's inner loop does
(:mod:`forceimpedance.kernels.rcid_loop`): the platform (effective mass ``m`` along the axis) is
pushed by the actuators, whose force lags the command at ``w_a``, and by the surface
``-Ke x``; every inner tick Ti the command is ``f = m a_f + fe_measured`` with ``a_f`` the
reference shaped by the first-order filter, and the velocity observer runs on the sampled
position and acceleration; every ``Tc/Ti`` ticks the controller (the 6-axis kernel's law,
push integrator active) updates the reference. Noise and quantisation are left out: they
do not move the stability boundary. The per-tick maps are composed over one controller
period; the loop is stable when the product's eigenvalues are inside the unit circle.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.discrete import GainProblem, _controller_maps, largest_stable_gain
from forceimpedance.controllers.gains import Impedance, require_force_limited
from forceimpedance.plants.onedof.inner_loop import discretize
from forceimpedance.plants.rcid.device import RCID
from forceimpedance.plants.rcid.observer import gains as observer_gains
from forceimpedance.plants.rcid.params import RCIDParams

# state: x, v, f_act | xh, vh | af | xD, vD, u | r (held reference) | a controller's
# further states, if its law has more than three (appended after r)
X, V, FA, XH, VH, AF, XDL, VDL, U, R = range(10)
N = 10


@functools.lru_cache(maxsize=32)
def effective_mass(params: RCIDParams, axis: int = 2) -> float:
    """The platform's inertia to a force along the axis with the other axes free.

    Parameters
    ----------
    params : RCIDParams
        The device.
    axis : int
        Task axis (2: z).

    Returns
    -------
    float
        ``1 / (M^-1)[axis, axis]`` at the home pose [kg].
    """
    dev = RCID(params)
    mass, *_ = dev.terms(dev.home, np.zeros(3), np.zeros(3))
    return 1.0 / float(np.linalg.inv(mass)[axis, axis])


def period_map(free, contact, KF, Ke, params: RCIDParams, controller_dt, inner_dt, axis=2):
    """The linear map of the state over one controller period.

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m] (one axis, or one per task axis).
    KF : float
        Force-loop integral gain [1/s].
    Ke : float
        Surface stiffness [N/m].
    params : RCIDParams
        The device (mass, actuator bandwidth, observer, inner-loop filter).
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s] (``controller_dt`` a whole multiple).
    axis : int
        Task axis (2: z).

    Returns
    -------
    (10, 10) array
        State ``[x, v, f_act, xh, vh, af, xD, vD, u, r]`` at the next controller period
        from the present one.
    """
    base, slope, g_unit = _map_parts(free, contact, Ke, params, controller_dt, inner_dt, axis)
    return base + (KF * g_unit) * slope


def _map_parts(free, contact, Ke, params, controller_dt, inner_dt, axis):
    g = 0 if free.n_axes == 1 else axis  # one-axis gains apply to the chosen axis
    imp = (float(free.M[g]), float(free.B[g]), float(free.K[g]),
           float(contact.M[g]), float(contact.B[g]), float(contact.K[g]))  # fmt: skip
    n_ticks = v.whole_multiple("controller_dt", controller_dt, "inner_dt", inner_dt)
    return _map_parts_cached(imp, float(Ke), params, float(controller_dt), float(inner_dt),
                             n_ticks, axis)  # fmt: skip


@functools.lru_cache(maxsize=8192)
def _map_parts_cached(imp, Ke, params, controller_dt, inner_dt, n_ticks, axis):
    """``period_map = base + g slope`` with ``g = Tc KF / Kf`` (``g_unit`` per unit KF):
    the integrator gain enters the kernel's law only in the u_push update, linearly (the
    maps at GI = 0, 1 and 2, :func:`.discrete._controller_maps`)."""
    maps0, maps1, g_unit = _controller_maps(controller_dt, *imp)
    t0, fwd = _period_parts(maps0, Ke, params, inner_dt, n_ticks, axis)
    t1, _ = _period_parts(maps1, Ke, params, inner_dt, n_ticks, axis)
    base, slope = t0, t1 - t0  # the u row only: the other rows are bitwise equal
    for _ in range(n_ticks - 1):
        base = fwd @ base
        slope = fwd @ slope
    base.setflags(write=False)
    slope.setflags(write=False)
    return base, slope, g_unit


def _period_parts(maps, Ke, params, ti, n_ticks, axis):
    """The tick with the controller (its maps ``maps``) and the tick without."""
    m = effective_mass(params, axis)
    wa = params.actuators.bandwidth
    l1, l2 = observer_gains(params.observer.bandwidth, ti)
    rf_w = params.inner_loop.reference_filter
    rf = 1.0 - math.exp(-rf_w * ti) if rf_w > 0 else 1.0
    ff = params.inner_loop.feedforward
    ca, cb, cc, cd = maps  # the controller's law, read off its kernel
    phi, gam = _rcid_plant(m, wa, Ke, ti)
    nt = N + ca.shape[0] - 3  # the controller's states beyond xD, vD, u follow r
    extra = list(range(N, nt))

    def tick(with_controller: bool) -> np.ndarray:
        # 1. measurements at the tick: x, a = (f_act - Ke x)/m, fe = Ke x
        meas_x = np.zeros(nt)
        meas_x[X] = 1.0
        meas_a = np.zeros(nt)
        meas_a[FA] = 1.0 / m
        meas_a[X] = -Ke / m
        fe = Ke * meas_x
        # 2. observer update (rows expressed in the old state)
        xp = np.zeros(nt)
        xp[XH] = 1.0
        xp[VH] = ti
        xp += 0.5 * ti * ti * meas_a
        vp = np.zeros(nt)
        vp[VH] = 1.0
        vp += ti * meas_a
        res = meas_x - xp
        xh_new = xp + l1 * res
        vh_new = vp + l2 / ti * res
        # 3. controller (every n ticks) on the updated estimates and the measured force
        xd_row = np.zeros(nt)
        xd_row[XDL] = 1.0
        vd_row = np.zeros(nt)
        vd_row[VDL] = 1.0
        u_row = np.zeros(nt)
        u_row[U] = 1.0
        e_rows = np.zeros((len(extra), nt))
        for k, j in enumerate(extra):
            e_rows[k, j] = 1.0
        if with_controller:
            s_rows = np.vstack([xd_row, vd_row, u_row, e_rows])
            w_rows = np.zeros((7, nt))
            w_rows[0], w_rows[1], w_rows[2] = xh_new, vh_new, fe
            c_new = ca @ s_rows + cb @ w_rows
            xdl_new, vdl_new, u_new = c_new[:3]
            e_new = c_new[3:]
            r_new = cc[0] @ s_rows + cd[0] @ w_rows
        else:
            r_new = np.zeros(nt)
            r_new[R] = 1.0
            xdl_new, vdl_new, u_new = xd_row, vd_row, u_row
            e_new = e_rows
        # 4. reference filter and command f = m a_f + fe
        af_row = np.zeros(nt)
        af_row[AF] = 1.0
        af_new = af_row + rf * (ff * r_new - af_row)
        fcmd = m * af_new + fe
        # 5. plant over the tick
        out = np.zeros((nt, nt))
        plant_old = np.zeros((3, nt))
        plant_old[0, X] = plant_old[1, V] = plant_old[2, FA] = 1.0
        out[X : FA + 1] = phi @ plant_old + np.outer(gam, fcmd)
        out[XH] = xh_new
        out[VH] = vh_new
        out[AF] = af_new
        out[XDL] = xdl_new
        out[VDL] = vdl_new
        out[U] = u_new
        out[R] = r_new
        out[N:] = e_new
        return out

    return tick(True), (tick(False) if n_ticks > 1 else None)


@functools.lru_cache(maxsize=1024)
def _rcid_plant(m, wa, Ke, ti):
    # continuous plant x' = v, m v' = f_act - Ke x, f_act' = wa (f_cmd - f_act); f_cmd held
    a = np.array([[0.0, 1.0, 0.0], [-Ke / m, 0.0, 1.0 / m], [0.0, 0.0, -wa]])
    phis, gams = discretize(a, np.array([0.0, 0.0, wa]), ti, 1)
    phi, gam = phis[0], gams[0]
    phi.setflags(write=False)
    gam.setflags(write=False)
    return phi, gam


def clear_caches() -> None:
    """Forget the cached period-map parts and plant transitions (pure functions of their
    arguments); :func:`.discrete.clear_caches` clears the controller maps."""
    for f in (_map_parts_cached, _rcid_plant):
        f.cache_clear()


def kf_max_rcid(free: Impedance, contact: Impedance, Ke: float, params: RCIDParams | None = None,
                controller_dt: float = 2e-3, inner_dt: float = 1e-3, axis: int = 2,
                rtol: float = 1e-5) -> float:  # fmt: skip
    """Largest stable KF of the RCID axis model, by :func:`.discrete.largest_stable_gain`.

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    Ke : float
        Surface stiffness [N/m], > 0.
    params : RCIDParams, optional
        The device (default parameters).
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s].
    axis : int
        Task axis (2: z).
    rtol : float
        Relative tolerance of the bisection [-].

    Returns
    -------
    float
        The bound [1/s]; 0 if the loop is unstable without the force loop.
    """
    stable, impedance_only = _stability(free, contact, Ke, params, controller_dt, inner_dt, axis)
    return largest_stable_gain(stable, impedance_only, rtol)


def _stability(free, contact, Ke, params, controller_dt, inner_dt, axis):
    """``stable(KF) -> bool`` and the stability without the force loop."""
    params = params or RCIDParams()
    Ke = v.stiffness("Ke", Ke)
    require_force_limited(free, contact, "the force-loop analysis", [axis])
    base, slope, g_unit = _map_parts(free, contact, Ke, params, controller_dt, inner_dt, axis)

    def radius(mat):
        return float(np.max(np.abs(np.linalg.eigvals(mat))))

    def stable(gain):
        return radius(base + (gain * g_unit) * slope) < 1

    full = base + g_unit * slope  # KF = 1
    keep = [i for i in range(N) if i != U]  # without the force loop's integrator
    return stable, radius(full[np.ix_(keep, keep)]) < 1.0


def gain_problem(free: Impedance, contact: Impedance, Ke: float,
                 params: RCIDParams | None = None, controller_dt: float = 2e-3,
                 inner_dt: float = 1e-3, axis: int = 2) -> GainProblem:  # fmt: skip
    """The RCID axis model's loop as a :class:`~.discrete.GainProblem`, for the searches
    of :func:`.discrete.largest_stable_gains` (:func:`kf_max_rcid`'s, side by side).

    Parameters
    ----------
    free, contact, Ke, params, controller_dt, inner_dt, axis
        As for :func:`kf_max_rcid` (Ke [N/m], periods [s]).

    Returns
    -------
    GainProblem
        ``period_map = base + (KF g_unit) slope`` and the force loop's integrator (``U``).
    """
    params = params or RCIDParams()
    Ke = v.stiffness("Ke", Ke)
    require_force_limited(free, contact, "the force-loop analysis", [axis])
    base, slope, g_unit = _map_parts(free, contact, Ke, params, controller_dt, inner_dt, axis)
    return GainProblem(base, slope, g_unit, U)


def has_stable_gain_rcid(free: Impedance, contact: Impedance, Ke: float,
                         params: RCIDParams | None = None, controller_dt: float = 2e-3,
                         inner_dt: float = 1e-3, axis: int = 2) -> bool:  # fmt: skip
    """Whether ``kf_max_rcid(...) > 0``, stopped at the first stable gain of the search.

    Parameters
    ----------
    free, contact, Ke, params, controller_dt, inner_dt, axis
        As for :func:`kf_max_rcid` (Ke [N/m], periods [s]).

    Returns
    -------
    bool
        True when some positive KF [1/s] is stable.
    """
    stable, impedance_only = _stability(free, contact, Ke, params, controller_dt, inner_dt, axis)
    if not impedance_only:
        return False
    found = []

    def probe(gain):
        if stable(gain):
            found.append(gain)
            raise StopIteration
        return False

    try:
        largest_stable_gain(probe, True)
    except StopIteration:
        return True
    return False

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
from forceimpedance.analysis.discrete import largest_stable_gain
from forceimpedance.controllers.gains import Impedance
from forceimpedance.controllers.linear import linear_maps
from forceimpedance.controllers.packing import pack
from forceimpedance.kernels import controller as k
from forceimpedance.plants.onedof.inner_loop import discretize
from forceimpedance.plants.rcid.observer import gains as observer_gains
from forceimpedance.plants.rcid.params import RCIDParams

# state: x, v, f_act | xh, vh | af | xD, vD, u | r (held reference)
X, V, FA, XH, VH, AF, XDL, VDL, U, R = range(10)
N = 10


@functools.lru_cache(maxsize=32)
def effective_mass(params: RCIDParams, axis: int = 2) -> float:
    """1 / (M^-1)[axis, axis] at the home pose [kg]: the platform's inertia to a force along
    the axis with the other axes free."""
    from forceimpedance.plants.rcid.device import RCID

    dev = RCID(params)
    mass, *_ = dev.terms(dev.home, np.zeros(3), np.zeros(3))
    return 1.0 / float(np.linalg.inv(mass)[axis, axis])


def period_map(free, contact, KF, Ke, params: RCIDParams, controller_dt, inner_dt, axis=2):
    """The linear map of the state over one controller period."""
    m = effective_mass(params, axis)
    wa = params.actuators.bandwidth
    ti = inner_dt
    n_ticks = v.whole_multiple("controller_dt", controller_dt, "inner_dt", inner_dt)
    l1, l2 = observer_gains(params.observer.bandwidth, ti)
    rf_w = params.inner_loop.reference_filter
    rf = 1.0 - math.exp(-rf_w * ti) if rf_w > 0 else 1.0
    ff = params.inner_loop.feedforward
    g = 0 if free.n_axes == 1 else axis  # one-axis gains apply to the chosen axis
    mx, bx, kx = float(free.M[g]), float(free.B[g]), float(free.K[g])
    mf, bf, kf = float(contact.M[g]), float(contact.B[g]), float(contact.K[g])
    p = pack(controller_dt, [mx], [bx], [kx], [mf], [bf], [kf], [KF], [0.0], k.FORM_STRUCTURED)
    ca, cb, cc, cd = linear_maps(p)  # the controller's law, read off its kernel

    # continuous plant x' = v, m v' = f_act - Ke x, f_act' = wa (f_cmd - f_act); f_cmd held
    a = np.array([[0.0, 1.0, 0.0], [-Ke / m, 0.0, 1.0 / m], [0.0, 0.0, -wa]])
    phis, gams = discretize(a, np.array([0.0, 0.0, wa]), ti, 1)
    phi, gam = phis[0], gams[0]

    def tick(with_controller: bool) -> np.ndarray:
        # 1. measurements at the tick: x, a = (f_act - Ke x)/m, fe = Ke x
        meas_x = np.zeros(N)
        meas_x[X] = 1.0
        meas_a = np.zeros(N)
        meas_a[FA] = 1.0 / m
        meas_a[X] = -Ke / m
        fe = Ke * meas_x
        # 2. observer update (rows expressed in the old state)
        xp = np.zeros(N)
        xp[XH] = 1.0
        xp[VH] = ti
        xp += 0.5 * ti * ti * meas_a
        vp = np.zeros(N)
        vp[VH] = 1.0
        vp += ti * meas_a
        res = meas_x - xp
        xh_new = xp + l1 * res
        vh_new = vp + l2 / ti * res
        # 3. controller (every n ticks) on the updated estimates and the measured force
        xd_row = np.zeros(N)
        xd_row[XDL] = 1.0
        vd_row = np.zeros(N)
        vd_row[VDL] = 1.0
        u_row = np.zeros(N)
        u_row[U] = 1.0
        if with_controller:
            s_rows = np.array([xd_row, vd_row, u_row])
            w_rows = np.zeros((7, N))
            w_rows[0], w_rows[1], w_rows[2] = xh_new, vh_new, fe
            xdl_new, vdl_new, u_new = ca @ s_rows + cb @ w_rows
            r_new = cc[0] @ s_rows + cd[0] @ w_rows
        else:
            r_new = np.zeros(N)
            r_new[R] = 1.0
            xdl_new, vdl_new, u_new = xd_row, vd_row, u_row
        # 4. reference filter and command f = m a_f + fe
        af_row = np.zeros(N)
        af_row[AF] = 1.0
        af_new = af_row + rf * (ff * r_new - af_row)
        fcmd = m * af_new + fe
        # 5. plant over the tick
        out = np.zeros((N, N))
        plant_old = np.zeros((3, N))
        plant_old[0, X] = plant_old[1, V] = plant_old[2, FA] = 1.0
        out[X : FA + 1] = phi @ plant_old + np.outer(gam, fcmd)
        out[XH] = xh_new
        out[VH] = vh_new
        out[AF] = af_new
        out[XDL] = xdl_new
        out[VDL] = vdl_new
        out[U] = u_new
        out[R] = r_new
        return out

    total = tick(True)
    for _ in range(n_ticks - 1):
        total = tick(False) @ total
    return total


def kf_max_rcid(free: Impedance, contact: Impedance, Ke: float, params: RCIDParams | None = None,
                controller_dt: float = 2e-3, inner_dt: float = 1e-3, axis: int = 2,
                rtol: float = 1e-5) -> float:  # fmt: skip
    """Largest stable KF [1/s] of the RCID axis model (0 if unstable without the force loop)."""
    params = params or RCIDParams()
    Ke = v.positive("Ke", Ke)

    def radius(mat):
        return float(np.max(np.abs(np.linalg.eigvals(mat))))

    def stable(kf):
        return radius(period_map(free, contact, kf, Ke, params, controller_dt, inner_dt, axis)) < 1

    full = period_map(free, contact, 1.0, Ke, params, controller_dt, inner_dt, axis)
    keep = [i for i in range(N) if i != U]  # without the force loop's integrator
    return largest_stable_gain(stable, radius(full[np.ix_(keep, keep)]) < 1.0, rtol)

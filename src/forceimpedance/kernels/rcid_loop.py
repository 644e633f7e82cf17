"""The compiled multi-rate loop of the RCID simulation.

Per inner-loop tick (period Ti): sensors are sampled, the pose is found by forward kinematics
from the measured leg lengths, the velocity observer is updated; every ``m_ctrl`` ticks the
force-impedance controller (the same kernel as :class:`ForceImpedanceController`) computes the
task acceleration reference; the inner loop turns it into leg force commands (DAC), held
while the plant is integrated over ``m_plant`` steps of h: rigid bodies and contact by RK4,
the first-order actuators exactly. State ``y``: platform CoM position c (3), quaternion (4),
linear and angular velocity (6), actual leg forces (6), all in the base frame B.
"""

from __future__ import annotations

import math

import numpy as np

from forceimpedance.kernels.controller import (
    F_ACT_SAT,
    F_FORCE_SAT,
    F_STALE,
    OUTPUT,
    controller_step,
)
from forceimpedance.kernels.faults import (
    INJ_FORCE_DROPOUT,
    INJ_FORCE_INF,
    INJ_FORCE_NAN,
)
from forceimpedance.kernels.jit import kernel, parallel_kernel, prange
from forceimpedance.kernels.linalg import cross, quat_rotvec, quat_to_rot, solve_inplace
from forceimpedance.kernels.observer import observer_update
from forceimpedance.kernels.profile import hermite5
from forceimpedance.kernels.quantize import quantize
from forceimpedance.kernels.rcid_model import (
    MP_CLEG,
    dynamics_terms,
    forward_kinematics,
    leg_vectors,
)
from forceimpedance.kernels.rcid_surface import contact_force
from forceimpedance.kernels.rcid_workspace import member_work

N_Y = 19
# Record columns (one row per inner-loop tick).
R_T = 0
R_TIP = 1  # tool-tip position in W (3)
R_ORI = 4  # orientation error rotation vector (3)
R_TIPV = 7  # tool-tip velocity in W (3)
R_FE = 10  # true contact force, fe = -(force on the tool), W (3)
R_FEM = 13  # measured fe (6: force, torque about the tip; the last finite reading)
R_XH = 19  # observer position estimate (6)
R_VH = 25  # observer velocity estimate (6)
R_ACC = 31  # controller acceleration reference (6)
R_UP = 37  # push integrators (6)
R_UL = 43  # pull integrators (6)
R_XDL = 49  # controller contact displacement x_delta (6)
R_LEGF = 55  # actual leg forces (6)
R_PEN = 61  # normal penetration
R_BASE = 62  # base position in W (3)
R_XD = 65  # desired tip position (3)
R_FD = 68  # force limit on z
R_TIPA = 69  # true tool-tip acceleration in W (3 linear, 3 angular)
R_FAULT = 75  # controller fault bits, z axis (see controllers._kernel)
R_FAULT_ANY = 76  # controller fault bits, or-ed over the six axes
N_REC = 77

STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_PENETRATION = 2
STATUS_FK = 3
STATUS_STROKE = 4


@kernel
def base_motion(bt, bv, bn, t, pos, vel, acc):
    """Robot-carried base position, velocity, acceleration at t; bv = (values, rates)."""
    for a in range(3):
        p, v, ac = hermite5(bt[a], bv[0, a], bv[1, a], bn[a], t)
        pos[a] = p
        vel[a] = v
        acc[a] = ac


@kernel
def plant_derivative(y, legf, bp, bvel, bacc, base, plat, rtool, mp, g, sp, dy, force_tip, ws):
    """dy/dt of the rigid bodies under the leg forces ``legf`` (the actuator states are
    advanced exactly, see :func:`rk4_step`), with the robot-carried base at position ``bp``,
    velocity ``bvel``, acceleration ``bacc``; force_tip receives the contact force on the tool
    (W). Returns the penetration."""
    rot = ws.rot
    quat_to_rot(y[3:7], rot)
    geff = ws.v3d
    for a in range(3):
        geff[a] = g[a] - bacc[a]
    # tool tip
    rt = ws.v3e
    for a in range(3):
        rt[a] = rot[a, 0] * rtool[0] + rot[a, 1] * rtool[1] + rot[a, 2] * rtool[2]
    wr = ws.v3f
    cross(y[10:13], rt, wr)
    tip = ws.v3g
    tipv = ws.v3h
    for a in range(3):
        tip[a] = bp[a] + y[a] + rt[a]
        tipv[a] = bvel[a] + y[7 + a] + wr[a]
    pen = contact_force(sp, tip, tipv, force_tip)
    wrench = ws.w6
    tq = ws.v3i
    cross(rt, force_tip, tq)
    for a in range(3):
        wrench[a] = force_tip[a]
        wrench[3 + a] = tq[a]
    dynamics_terms(y[0:3], rot, y[7:10], y[10:13], base, plat, mp, geff,
                   ws.mass, ws.bias, ws.grav, ws.jac, ws.ldot, ws)  # fmt: skip
    acc = ws.acc
    cl = mp[MP_CLEG]
    for a in range(6):
        s = ws.grav[a] + wrench[a] - ws.bias[a]
        for i in range(6):
            s += ws.jac[i, a] * (legf[i] - cl * ws.ldot[i])
        acc[a] = s
    solve_inplace(ws.mass, acc, 6)
    # kinematics
    for a in range(3):
        dy[a] = y[7 + a]
    w0, w1, w2 = y[10], y[11], y[12]
    q0, q1, q2, q3 = y[3], y[4], y[5], y[6]
    dy[3] = 0.5 * (-w0 * q1 - w1 * q2 - w2 * q3)
    dy[4] = 0.5 * (w0 * q0 + w1 * q3 - w2 * q2)
    dy[5] = 0.5 * (-w0 * q3 + w1 * q0 + w2 * q1)
    dy[6] = 0.5 * (w0 * q2 - w1 * q1 + w2 * q0)
    for a in range(6):
        dy[7 + a] = acc[a]
        dy[13 + a] = 0.0
    return pen


@kernel
def rk4_step(y, k1, fcmd, t, h, base, plat, rtool, mp, g, act_bw, sp, bt, bv, bn, ws):
    """One RK4 step of the rigid bodies in place, from the derivative ``k1`` already
    evaluated at (y, t). The leg forces follow their first-order actuators exactly for the
    held command: ``f(t + s) = fcmd + (f(t) - fcmd) exp(-act_bw s)`` (the stiffest part of
    the plant is thus not left to the explicit integrator)."""
    k2, k3, k4, ytmp, ftip, legf = ws.k2, ws.k3, ws.k4, ws.ytmp, ws.ftip, ws.legf
    bp, bvel, bacc = ws.v3a, ws.v3b, ws.v3c
    eh2 = math.exp(-0.5 * act_bw * h)
    eh = eh2 * eh2
    for i in range(6):
        legf[i] = fcmd[i] + (y[13 + i] - fcmd[i]) * eh2
    base_motion(bt, bv, bn, t + 0.5 * h, bp, bvel, bacc)
    for i in range(N_Y):
        ytmp[i] = y[i] + 0.5 * h * k1[i]
    plant_derivative(ytmp, legf, bp, bvel, bacc, base, plat, rtool, mp, g, sp, k2, ftip, ws)
    for i in range(N_Y):
        ytmp[i] = y[i] + 0.5 * h * k2[i]
    plant_derivative(ytmp, legf, bp, bvel, bacc, base, plat, rtool, mp, g, sp, k3, ftip, ws)
    for i in range(6):
        legf[i] = fcmd[i] + (y[13 + i] - fcmd[i]) * eh
    base_motion(bt, bv, bn, t + h, bp, bvel, bacc)
    for i in range(N_Y):
        ytmp[i] = y[i] + h * k3[i]
    plant_derivative(ytmp, legf, bp, bvel, bacc, base, plat, rtool, mp, g, sp, k4, ftip, ws)
    for i in range(N_Y):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    for i in range(6):
        y[13 + i] = legf[i]
    qn = math.sqrt(y[3] ** 2 + y[4] ** 2 + y[5] ** 2 + y[6] ** 2)
    for i in range(3, 7):
        y[i] /= qn


@kernel
def run_loop(y, n_inner, m_plant, m_ctrl, h, ti, base, plat, rtool, mp, g, act, sens, noise,
             inner, obs, cp, cs, xd, vd, ad, fd, bt, bv, bn, sp, pen_limit, lhome, stroke, rec,
             ws, inject, use_inject, rec_every, inj, ft_range):  # fmt: skip
    """Run the whole simulation; fills ``rec`` with one row every ``rec_every`` ticks.
    Returns (status, tick reached).

    With ``use_inject``, ``inject[kc]`` (n_ctrl, 6) is added to the controller's task
    acceleration reference (to measure the inner loop with the outer loop holding the pose).

    act = (bandwidth, force_max, dac_step); sens = (5, 2) noise/resolution table;
    inner = (integral gain, feedforward share); obs = (l1, l2)."""
    act_bw, fmax, dac = act[0], act[1], act[2]
    ki, ff = inner[0], inner[1]
    rf = 1.0 - math.exp(-inner[2] * ti) if inner[2] > 0.0 else 0.0
    afilt = np.zeros(6)
    l1, l2 = obs[0], obs[1]
    rot = np.empty((3, 3))
    cest = y[0:3].copy()
    qest = y[3:7].copy()
    lmeas = np.empty(6)
    lt = np.empty(6)
    xm = np.zeros(6)
    am = np.zeros(6)
    xh = np.zeros(6)
    vh = np.zeros(6)
    fem = np.zeros(6)
    fcmd = y[13:19].copy()
    zint = np.zeros(6)
    acc_ref = np.zeros(6)
    cout = np.zeros(6, dtype=OUTPUT)
    health = np.zeros(6)
    fsafe = np.zeros(6)  # the last finite F/T reading (the inner loop's compensation)
    stale = False  # the force sample the controller will read is not new
    act_sat = False  # an actuator hit its limit since the last controller step
    fault_any = 0
    bp = np.empty(3)
    bvel = np.empty(3)
    bacc = np.empty(3)
    rt = np.empty(3)
    tmp3 = np.empty(3)
    tmp3b = np.empty(3)
    wrench = np.empty(6)
    adesp = np.empty(6)
    qcmd = np.empty(6)
    acmd = np.empty(6)
    mass = np.empty((6, 6))
    bias = np.empty(6)
    grav = np.empty(6)
    jac = np.empty((6, 6))
    jt = np.empty((6, 6))
    ldot = np.empty(6)
    xi = np.empty(6)
    geff = np.empty(3)
    dy0 = np.empty(N_Y)
    ftrue = np.empty(3)
    rr = np.empty((6, 3))
    uu = np.empty((6, 3))
    centr = np.empty(6)  # scratch: centripetal acceleration w x (w x r)
    amt = np.empty(6)
    xdk = np.zeros(6)
    vdk = np.zeros(6)
    adk = np.zeros(6)
    fdk = np.zeros(6)
    kc = -1
    for k in range(n_inner):
        t = k * ti
        # --- true state and its derivative (accelerometers read the true acceleration)
        base_motion(bt, bv, bn, t, bp, bvel, bacc)
        pen = plant_derivative(y, y[13:19], bp, bvel, bacc, base, plat, rtool, mp, g, sp, dy0,
                               ftrue, ws)  # fmt: skip
        for i in range(N_Y):
            if not math.isfinite(y[i]):
                return STATUS_NONFINITE, k
        if pen > pen_limit:
            return STATUS_PENETRATION, k
        quat_to_rot(y[3:7], rot)
        # --- sensors
        leg_vectors(y[0:3], rot, base, plat, rr, uu, lt)
        for i in range(6):
            if abs(lt[i] - lhome[i]) > stroke:
                return STATUS_STROKE, k
        for i in range(6):
            lmeas[i] = quantize(lt[i] + sens[0, 0] * noise[k, i], sens[0, 1])
        for a in range(3):
            am[a] = quantize(dy0[7 + a] + bacc[a] + sens[1, 0] * noise[k, 6 + a], sens[1, 1])
            am[3 + a] = quantize(dy0[10 + a] + sens[2, 0] * noise[k, 9 + a], sens[2, 1])
        # force/torque sensor: a new sample unless a dropout is injected (the driver then
        # hands on the last one and says so); readings clipped to the sensor's range
        code = int(inj[k])
        stale = (code & INJ_FORCE_DROPOUT) != 0
        if not stale:
            for a in range(3):
                # fe = -(force on the tool); torque about the tip is zero for a point contact
                f = quantize(-ftrue[a] + sens[3, 0] * noise[k, 12 + a], sens[3, 1])
                fem[a] = min(max(f, -ft_range), ft_range)
                fem[3 + a] = quantize(sens[4, 0] * noise[k, 15 + a], sens[4, 1])
        for a in range(6):
            if math.isfinite(fem[a]):
                fsafe[a] = fem[a]
        if code & INJ_FORCE_NAN:
            for a in range(3):
                fem[a] = math.nan
        if code & INJ_FORCE_INF:
            for a in range(3):
                fem[a] = math.inf
        # --- pose from the measured legs (warm start)
        # 1e-10 m: far below the leg sensors' 0.5 um resolution
        it = forward_kinematics(lmeas, cest, qest, base, plat, 1e-10, 4, ws)
        if it == -1:
            return STATUS_FK, k
        quat_to_rot(qest, rot)
        for a in range(3):
            rt[a] = rot[a, 0] * rtool[0] + rot[a, 1] * rtool[1] + rot[a, 2] * rtool[2]
        quat_rotvec(qest, tmp3)
        for a in range(3):
            xm[a] = bp[a] + cest[a] + rt[a]
            xm[3 + a] = tmp3[a]
        # tip acceleration from the platform's: a_tip = a_c + alpha x r + w x (w x r)
        cross(am[3:6], rt, tmp3)
        cross(vh[3:6], rt, tmp3b)
        cross(vh[3:6], tmp3b, centr[0:3])
        for a in range(3):
            amt[a] = am[a] + tmp3[a] + centr[a]
            amt[3 + a] = am[3 + a]
        if k == 0:
            for i in range(6):
                xh[i] = xm[i]
                vh[i] = 0.0
        else:
            observer_update(xh, vh, xm, amt, l1, l2, ti)
        # --- outer loop: force-impedance controller at its own rate
        if k % m_ctrl == 0:
            kc += 1
            for i in range(6):
                xdk[i] = xd[kc, i]
                vdk[i] = vd[kc, i]
                adk[i] = ad[kc, i]
                fdk[i] = fd[kc, i]
            for i in range(6):
                hb = 0.0
                if stale:
                    hb += F_STALE
                if i < 3 and abs(fem[i]) >= ft_range:
                    hb += F_FORCE_SAT
                if act_sat:
                    hb += F_ACT_SAT
                health[i] = hb
            act_sat = False
            controller_step(cp, cs, xh, vh, fem, xdk, vdk, adk, fdk, health, cout)
            fault_any = 0
            for i in range(6):
                fault_any |= int(cout[i]["fault"])
            for i in range(6):
                acc_ref[i] = cout[i]["acc_ref"]
                if use_inject:
                    acc_ref[i] += inject[kc, i]
        # --- inner loop: platform acceleration wanted in B
        cross(acc_ref[3:6], rt, tmp3)
        cross(vh[3:6], rt, tmp3b)
        cross(vh[3:6], tmp3b, centr[0:3])
        for a in range(3):
            adesp[a] = acc_ref[a] - bacc[a] - tmp3[a] - centr[a]
            adesp[3 + a] = acc_ref[3 + a]
        if rf > 0.0:
            for a in range(6):
                afilt[a] += rf * (adesp[a] - afilt[a])
                adesp[a] = afilt[a]
        # measured platform acceleration in B: a_c = am - b''
        for a in range(6):
            meas = am[a] - bacc[a] if a < 3 else am[a]
            zint[a] += ki * ti * (adesp[a] - meas)
            acmd[a] = ff * adesp[a] + zint[a]
        # estimated twist of the platform in B
        cross(vh[3:6], rt, tmp3)
        for a in range(3):
            xi[a] = vh[a] - bvel[a] - tmp3[a]
            xi[3 + a] = vh[3 + a]
            geff[a] = g[a] - bacc[a]
        dynamics_terms(cest, rot, xi[0:3], xi[3:6], base, plat, mp, geff, mass, bias, grav,
                       jac, ldot, ws)  # fmt: skip
        # measured contact wrench on the platform at its CoM (force on the tool = -fe)
        cross(rt, fsafe[0:3], tmp3)
        for a in range(3):
            wrench[a] = -fsafe[a]
            wrench[3 + a] = -tmp3[a] - fsafe[3 + a]
        for a in range(6):
            s = bias[a] - grav[a] - wrench[a]
            for b in range(6):
                s += mass[a, b] * acmd[b]
            for i in range(6):
                s += jac[i, a] * mp[MP_CLEG] * ldot[i]
            qcmd[a] = s
        for a in range(6):
            for b in range(6):
                jt[a, b] = jac[b, a]
        if not solve_inplace(jt, qcmd, 6):
            return STATUS_FK, k
        for i in range(6):
            if abs(qcmd[i]) > fmax:
                act_sat = True
            f = min(max(qcmd[i], -fmax), fmax)
            fcmd[i] = quantize(f, dac)
        # --- record (every rec_every-th tick)
        if k % rec_every == 0:
            row = rec[k // rec_every]
            row[R_T] = t
            for a in range(3):
                row[R_TIP + a] = bp[a] + y[a] + (rot[a, 0] * rtool[0] + rot[a, 1] * rtool[1]
                                                  + rot[a, 2] * rtool[2])  # fmt: skip
                row[R_FE + a] = -ftrue[a]
                row[R_BASE + a] = bp[a]
                row[R_XD + a] = xdk[a]
            quat_rotvec(y[3:7], tmp3)
            for a in range(3):
                row[R_ORI + a] = tmp3[a]
            quat_to_rot(y[3:7], rot)
            for a in range(3):
                rt[a] = rot[a, 0] * rtool[0] + rot[a, 1] * rtool[1] + rot[a, 2] * rtool[2]
            cross(y[10:13], rt, tmp3)
            for a in range(3):
                row[R_TIPV + a] = bvel[a] + y[7 + a] + tmp3[a]
            cross(dy0[10:13], rt, tmp3b)
            cross(y[10:13], tmp3, centr[0:3])
            for a in range(3):
                row[R_TIPA + a] = bacc[a] + dy0[7 + a] + tmp3b[a] + centr[a]
                row[R_TIPA + 3 + a] = dy0[10 + a]
            for i in range(6):
                row[R_FEM + i] = fsafe[i]
                row[R_XH + i] = xh[i]
                row[R_VH + i] = vh[i]
                row[R_ACC + i] = acc_ref[i]
                row[R_UP + i] = cs[i]["u_push"]
                row[R_UL + i] = cs[i]["u_pull"]
                row[R_XDL + i] = cs[i]["x_delta"]
                row[R_LEGF + i] = y[13 + i]
            row[R_PEN] = pen
            row[R_FD] = fdk[2]
            row[R_FAULT] = cout[2]["fault"]
            row[R_FAULT_ANY] = fault_any
        # --- plant over one inner period
        # the derivative at the tick (dy0) is the first RK4 stage of the first step
        for j in range(m_plant):
            if j > 0:
                base_motion(bt, bv, bn, t + j * h, bp, bvel, bacc)
                plant_derivative(y, y[13:19], bp, bvel, bacc, base, plat, rtool, mp, g, sp, dy0,
                                 ftrue, ws)  # fmt: skip
            rk4_step(y, dy0, fcmd, t + j * h, h, base, plat, rtool, mp, g, act_bw, sp, bt, bv,
                     bn, ws)  # fmt: skip
    return STATUS_OK, n_inner


@parallel_kernel
def run_loop_batch(y, base, plat, rtool, mp, g, act, sens, noise, inner, obs, cp, cs, xd, vd,
                   ad, fd, bt, bv, bn, sp, pen_limit, lhome, stroke, n_inner, m_plant, m_ctrl,
                   h, ti, rec, ws_stack, rec_every, status, ticks, inj, ft_range):  # fmt: skip
    """:func:`run_loop` for members 0..N-1 (the first axis of every stacked array), in
    parallel; no injection."""
    no_inject = np.zeros((1, 6))
    for k in prange(y.shape[0]):
        ws = member_work(ws_stack, k)
        st, tk = run_loop(y[k], n_inner, m_plant, m_ctrl, h, ti, base[k], plat[k], rtool[k],
                          mp[k], g[k], act[k], sens[k], noise[k], inner[k], obs[k], cp[k], cs[k],
                          xd[k], vd[k], ad[k], fd[k], bt[k], bv[k], bn[k], sp[k], pen_limit[k],
                          lhome[k], stroke[k], rec[k], ws, no_inject, False, rec_every,
                          inj[k], ft_range[k])  # fmt: skip
        status[k] = st
        ticks[k] = tk


@parallel_kernel
def run_loop_single(y, n_inner, m_plant, m_ctrl, h, ti, base, plat, rtool, mp, g, act, sens,
                    noise, inner, obs, cp, cs, xd, vd, ad, fd, bt, bv, bn, sp, pen_limit,
                    lhome, stroke, rec, ws, inject, use_inject, rec_every, inj, ft_range,
                    out):  # fmt: skip
    """:func:`run_loop` for one run, called from a parallel kernel as the batch calls it.

    Same function, same bits; but numba compiles a loop called from a ``prange`` body
    with its array arguments known not to alias, and on this model that measured about
    1.8x faster than the direct call (9.1 against 4.9 us per 1 ms tick, case 1). ``out``
    receives (status, tick)."""
    for _ in prange(1):
        st, tk = run_loop(y, n_inner, m_plant, m_ctrl, h, ti, base, plat, rtool, mp, g, act,
                          sens, noise, inner, obs, cp, cs, xd, vd, ad, fd, bt, bv, bn, sp,
                          pen_limit, lhome, stroke, rec, ws, inject, use_inject, rec_every, inj,
                          ft_range)  # fmt: skip
        out[0] = st
        out[1] = tk

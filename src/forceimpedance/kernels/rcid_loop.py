"""The compiled multi-rate loop of the RCID simulation.

Per inner-loop tick (period ``ti``): sensors are sampled, the pose is found by forward
kinematics from the measured leg lengths, the velocity observer is updated; every ``m_ctrl``
ticks the controller's law (:mod:`forceimpedance.laws`, the step its controller object takes)
computes the task acceleration reference; the inner loop turns it into leg force commands
(DAC), held while the plant is integrated over ``m_plant`` steps of ``h``: rigid bodies and
contact by RK4, the first-order actuators exactly.

The kernels take their arguments by name, grouped as in pinocchio (model / data):

* ``model`` (:data:`RCIDModel`): the device, the surface and the rates, constant in a run;
* ``inputs`` (:data:`RCIDInputs`): what the run is fed: references, robot base motion,
  sensor noise, injected faults and accelerations;
* the plant kernels below the loop take only what they read: :data:`PlantModel` and
  :data:`BasePath`, picked out of ``model`` and ``inputs`` once per run;
* ``law``, ``sig``, ``cp``, ``cs``: the controller's law (its compiled step), the state
  columns recorded as its signals, its parameter and state rows (6, n), handed to
  :func:`controller_step` as they are (the state is updated in place);
* ``y`` (N_Y,): the plant state, updated in place; layout ``Y_*`` in :mod:`.rcid_workspace`:
  platform CoM position c, quaternion, linear and angular velocity, actual leg forces, all
  in the base frame B;
* ``data`` (:data:`LoopData`): the loop's own state and scratch (the launchers allocate
  it, :func:`new_loop_data`); ``work`` (:class:`.rcid_workspace.Work`): the scratch of the
  kernels it calls;
* ``rec`` (n_rows, N_REC): the record, one row every ``rec_every`` ticks, columns ``R_*``.

Frames: B (base) and W (surface) are parallel, W = B + base position. Six-vectors (twists,
wrenches, task axes ``AX_*``) are (linear, angular). The batch kernel takes the same
namedtuples with every field stacked along a leading member axis
(:func:`.rcid_workspace.stack_members`) and picks member k with ``member_*``.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from forceimpedance.kernels.controller import (
    F_ACT_SAT,
    F_FORCE_SAT,
    F_STALE,
    O_ACC,
    O_FAULT,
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
from forceimpedance.kernels.rcid_workspace import (
    N_Y,
    Y_LEGF,
    Y_OMEGA,
    Y_POS,
    Y_QUAT,
    Y_VEL,
    member_work,
)

# Record columns (one row per recorded inner-loop tick).
R_T = 0
R_TIP = 1  # tool-tip position in W (3)
R_ORI = 4  # orientation error rotation vector (3)
R_TIPV = 7  # tool-tip velocity in W (3)
R_FE = 10  # true contact force, fe = -(force on the tool), W (3)
R_FEM = 13  # measured fe (6: force, torque about the tip; the last finite reading)
R_XH = 19  # observer position estimate (6)
R_VH = 25  # observer velocity estimate (6)
R_ACC = 31  # controller acceleration reference (6)
# the law's recorded state (its signals, forceimpedance.laws.Law.signals), 6 axes each,
# before the step of each row: signal j at column R_SIGNAL[j] + axis
R_SIG0 = 37
R_SIG1 = 43
R_SIG2 = 49
R_LEGF = 55  # actual leg forces (6)
R_PEN = 61  # normal penetration
R_BASE = 62  # base position in W (3)
R_XD = 65  # desired tip position (3)
R_FD = 68  # force limit on z
R_TIPA = 69  # true tool-tip linear acceleration in W (3)
R_TIP_ALPHA = 72  # true angular acceleration of the tool (3)
R_FAULT = 75  # controller fault bits, z axis (see kernels.controller)
R_FAULT_ANY = 76  # controller fault bits, or-ed over the six axes
R_SIG3 = 77
R_SIGNAL = (R_SIG0, R_SIG1, R_SIG2, R_SIG3)
N_REC = 83

STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_PENETRATION = 2
STATUS_FK = 3
STATUS_STROKE = 4

# Task axes (rows of the controller's arrays, columns of the references).
AX_X, AX_Y, AX_Z, AX_RX, AX_RY, AX_RZ = range(6)
# Rows of the sensor table (plants.rcid.sensors.sensor_table) and its columns.
SENS_LEG, SENS_ACC, SENS_ANGACC, SENS_FORCE, SENS_TORQUE = range(5)
SENS_NOISE, SENS_RES = 0, 1  # noise standard deviation, quantisation step
# First columns of the standard normal draws (plants.rcid.sensors.draw_noise), per sensor.
NOISE_LEG, NOISE_ACC, NOISE_ANGACC, NOISE_FORCE, NOISE_TORQUE = 0, 6, 9, 12, 15
N_NOISE = 18
# Rows of the base waypoint table ``bv``.
BV_VALUE, BV_RATE = 0, 1
# Forward kinematics of the measured legs, warm-started at the last pose: 1e-10 m is far
# below the leg sensors' 0.5 um resolution.
FK_TOL = 1e-10
FK_MAX_ITER = 4

# name: what it holds. Scalars unless a shape is given.
MODEL_FIELDS = {
    "base": "(6, 3) base joint centres b_i in B [m]",
    "plat": "(6, 3) platform joint centres p_i in P, from the CoM [m]",
    "rtool": "(3,) tool tip in P, from the CoM [m]",
    "mp": "(11,) packed masses, columns MP_* of rcid_model [kg, m, kg m^2, N s/m]",
    "g": "(3,) gravity in B [m/s^2]",
    "lhome": "(6,) home leg lengths [m]",
    "stroke": "leg travel each side of its home length [m]",
    "act_bw": "actuator force bandwidth (first order) [rad/s]",
    "f_max": "actuator force limit [N]",
    "dac_step": "quantisation step of the force command [N]",
    "sens": "(5, 2) sensor table: rows SENS_*, columns SENS_NOISE, SENS_RES [SI]",
    "ft_range": "force range of the F/T sensor [N] (inf: unlimited)",
    "ki": "inner-loop integral gain on the acceleration error [1/s]",
    "ff": "inner-loop feedforward share of the reference acceleration [1]",
    "ref_bw": "inner-loop reference filter bandwidth [rad/s] (0: none)",
    "l1": "observer position gain [1]",
    "l2": "observer velocity gain [1] (applied as l2 / ti)",
    "sp": "(11,) surface row, columns SP_* of rcid_surface",
    "pen_limit": "penetration beyond which the run stops as diverged [m]",
    "h": "plant integration step [s]",
    "ti": "inner-loop period [s]",
    "m_plant": "plant steps per inner period",
    "m_ctrl": "inner periods per controller period",
}
RCIDModel = namedtuple("RCIDModel", list(MODEL_FIELDS))

INPUT_FIELDS = {
    "n_inner": "inner-loop ticks to run",
    "noise": "(n_inner, N_NOISE) standard normal draws, columns NOISE_*",
    "inj": "(n_inner,) injected fault codes per tick (INJ_* bits of kernels.faults, float)",
    "xd": "(n_ctrl, 6) desired tip pose in W per controller step [m, rad]",
    "vd": "(n_ctrl, 6) desired tip velocity [m/s, rad/s]",
    "ad": "(n_ctrl, 6) desired tip acceleration [m/s^2, rad/s^2]",
    "fd": "(n_ctrl, 6) force limit (or desired force, for the baselines) [N, N m]",
    "bt": "(3, k) robot-carried base waypoint times per axis [s]",
    "bv": "(2, 3, k) base waypoint values [m] and rates [m/s] (rows BV_*)",
    "bn": "(3,) base waypoint counts per axis (int)",
    "inject": "(n_ctrl or 1, 6) added to the acceleration reference [m/s^2, rad/s^2]",
    "use_inject": "bool: add ``inject`` (to measure the inner loop)",
}
RCIDInputs = namedtuple("RCIDInputs", list(INPUT_FIELDS))

# What the plant kernels read, picked out of the model and the inputs once per run: numba
# passes a namedtuple as all its fields, so the kernels called every tick get only theirs.
PlantModel = namedtuple("PlantModel", ["base", "plat", "rtool", "mp", "g", "sp", "act_bw", "h"])
BasePath = namedtuple("BasePath", ["bt", "bv", "bn"])

# The loop's state and scratch (what each holds: see new_loop_data).
LoopData = namedtuple(
    "LoopData",
    """
    base_pos base_vel base_acc dy f_tip rot leg_r leg_u leg_true leg_meas acc_meas
    fe_meas fe_last c_est q_est tool rotvec alpha_x_r w_x_r centripetal r_x_f pose_meas
    acc_tip_meas x_hat v_hat xd vd ad fd health ctrl_out acc_ref acc_des acc_filt
    acc_int acc_cmd twist_est g_eff mass bias grav jac ldot jac_t wrench_meas
    leg_force_des leg_cmd
    """.split(),
)


@kernel
def new_loop_data():
    """A zeroed :data:`LoopData` (:func:`run_loop` initialises it). Allocated by the
    launchers, inside their parallel region: numba hands every array that enters one to
    the region's gufunc as a separate argument, and beyond about 90 of them LLVM's SROA on
    the launcher grows superlinearly (the compile took minutes)."""
    return LoopData(
        # true state at the tick
        base_pos=np.zeros(3),  # base position in W [m]
        base_vel=np.zeros(3),  # base velocity [m/s]
        base_acc=np.zeros(3),  # base acceleration [m/s^2]
        dy=np.zeros(N_Y),  # plant state derivative at the tick (the first RK4 stage)
        f_tip=np.zeros(3),  # true contact force on the tool, W [N]
        rot=np.zeros((3, 3)),  # rotation of the estimated pose, then of the true one (record)
        leg_r=np.zeros((6, 3)),  # true r_i = R p_i [m]
        leg_u=np.zeros((6, 3)),  # true leg unit vectors
        leg_true=np.zeros(6),  # true leg lengths [m]
        # sensors
        leg_meas=np.zeros(6),  # measured leg lengths [m]
        acc_meas=np.zeros(6),  # measured platform acceleration in W [m/s^2, rad/s^2]
        fe_meas=np.zeros(6),  # F/T reading fe [N, N m] (as the controller reads it)
        fe_last=np.zeros(6),  # the last finite F/T reading [N, N m]
        # estimation
        c_est=np.zeros(3),  # CoM position from the measured legs (warm start) [m]
        q_est=np.zeros(4),  # quaternion from the measured legs (warm start)
        tool=np.zeros(3),  # tool-tip offset R r_tool in B [m]
        rotvec=np.zeros(3),  # a rotation vector [rad]
        alpha_x_r=np.zeros(3),  # angular acceleration x tool offset [m/s^2]
        w_x_r=np.zeros(3),  # angular velocity x tool offset [m/s]
        centripetal=np.zeros(3),  # w x (w x r) [m/s^2]
        r_x_f=np.zeros(3),  # tool offset x measured force [N m]
        pose_meas=np.zeros(6),  # tip pose from the legs: position in W [m], rotvec [rad]
        acc_tip_meas=np.zeros(6),  # measured tip acceleration in W [m/s^2, rad/s^2]
        x_hat=np.zeros(6),  # observer tip pose estimate [m, rad]
        v_hat=np.zeros(6),  # observer tip velocity estimate [m/s, rad/s]
        # controller
        xd=np.zeros(6),  # references of the current controller step (from inputs)
        vd=np.zeros(6),
        ad=np.zeros(6),
        fd=np.zeros(6),
        health=np.zeros(6),  # health bits per axis (F_* of kernels.controller)
        ctrl_out=np.zeros((6, 4)),  # controller outputs (OUTPUT rows, kernels.controller)
        acc_ref=np.zeros(6),  # task acceleration reference, held [m/s^2, rad/s^2]
        # inner loop
        acc_des=np.zeros(6),  # platform acceleration wanted in B [m/s^2, rad/s^2]
        acc_filt=np.zeros(6),  # reference filter state
        acc_int=np.zeros(6),  # integral of the acceleration error
        acc_cmd=np.zeros(6),  # acceleration command of the linearisation
        twist_est=np.zeros(6),  # estimated platform twist in B [m/s, rad/s]
        g_eff=np.zeros(3),  # gravity less the base acceleration [m/s^2]
        mass=np.zeros((6, 6)),  # mass matrix at the estimated state
        bias=np.zeros(6),  # bias at the estimated state
        grav=np.zeros(6),  # gravity force at the estimated state
        jac=np.zeros((6, 6)),  # leg Jacobian at the estimated pose
        ldot=np.zeros(6),  # estimated leg rates [m/s]
        jac_t=np.zeros((6, 6)),  # J^T, factorised in place
        wrench_meas=np.zeros(6),  # measured contact wrench on the platform at its CoM [N, N m]
        leg_force_des=np.zeros(6),  # wanted generalised force, then (solved) leg forces [N]
        leg_cmd=np.zeros(6),  # leg force commands after the DAC, held over the period [N]
    )


@kernel
def plant_model(model):
    """The :data:`PlantModel` part of a :data:`RCIDModel`."""
    return PlantModel(base=model.base, plat=model.plat, rtool=model.rtool, mp=model.mp,
                      g=model.g, sp=model.sp, act_bw=model.act_bw, h=model.h)  # fmt: skip


@kernel
def base_path(inputs):
    """The :data:`BasePath` part of :data:`RCIDInputs`."""
    return BasePath(bt=inputs.bt, bv=inputs.bv, bn=inputs.bn)


@kernel
def base_motion(path, t, pos, vel, acc):
    """Writes the robot-carried base position [m], velocity [m/s] and acceleration [m/s^2]
    in W at time t [s] into pos, vel, acc (3,), from the waypoints ``path``
    (:data:`BasePath`: times, (values, rates), counts per axis)."""
    bt, bv, bn = path.bt, path.bv, path.bn
    for a in range(3):
        p, v, ac = hermite5(bt[a], bv[BV_VALUE, a], bv[BV_RATE, a], bn[a], t)
        pos[a] = p
        vel[a] = v
        acc[a] = ac


@kernel
def plant_derivative(plant, y, legf, base_pos, base_vel, base_acc, dy, f_tip, work):
    """Writes dy/dt (N_Y,) of the rigid bodies of ``plant`` (:data:`PlantModel`) at the
    state ``y`` under the leg forces
    ``legf`` (6) [N] (the actuator states are advanced exactly by :func:`rk4_step`, their
    rates are set to 0), with the robot-carried base at ``base_pos`` [m], moving at
    ``base_vel`` [m/s], ``base_acc`` [m/s^2] (3, in W); ``f_tip`` (3) receives the contact
    force on the tool [N] (W). Scratch: ``work.rot`` .. ``work.acc`` and those of
    :func:`dynamics_terms`. Returns the normal penetration [m]."""
    rot = work.rot
    quat_to_rot(y[Y_QUAT : Y_QUAT + 4], rot)
    g_eff = work.g_eff
    for a in range(3):
        g_eff[a] = plant.g[a] - base_acc[a]
    rtool = plant.rtool
    tool = work.tool
    for a in range(3):
        tool[a] = rot[a, 0] * rtool[0] + rot[a, 1] * rtool[1] + rot[a, 2] * rtool[2]
    tool_vel = work.tool_vel
    cross(y[Y_OMEGA : Y_OMEGA + 3], tool, tool_vel)
    tip = work.tip
    tip_vel = work.tip_vel
    for a in range(3):
        tip[a] = base_pos[a] + y[Y_POS + a] + tool[a]
        tip_vel[a] = base_vel[a] + y[Y_VEL + a] + tool_vel[a]
    pen = contact_force(plant.sp, tip, tip_vel, f_tip)
    wrench = work.wrench
    torque = work.torque
    cross(tool, f_tip, torque)
    for a in range(3):
        wrench[a] = f_tip[a]
        wrench[3 + a] = torque[a]
    mass, bias, grav, jac, ldot = work.mass, work.bias, work.grav, work.jac, work.ldot
    dynamics_terms(y[Y_POS : Y_POS + 3], rot, y[Y_VEL : Y_VEL + 3], y[Y_OMEGA : Y_OMEGA + 3],
                   plant.base, plant.plat, plant.mp, g_eff, mass, bias, grav, jac, ldot,
                   work)  # fmt: skip
    acc = work.acc
    cl = plant.mp[MP_CLEG]
    for a in range(6):
        s = grav[a] + wrench[a] - bias[a]
        for i in range(6):
            s += jac[i, a] * (legf[i] - cl * ldot[i])
        acc[a] = s
    solve_inplace(mass, acc, 6)
    # kinematics
    for a in range(3):
        dy[Y_POS + a] = y[Y_VEL + a]
    w0, w1, w2 = y[Y_OMEGA], y[Y_OMEGA + 1], y[Y_OMEGA + 2]
    q0, q1, q2, q3 = y[Y_QUAT], y[Y_QUAT + 1], y[Y_QUAT + 2], y[Y_QUAT + 3]
    dy[Y_QUAT] = 0.5 * (-w0 * q1 - w1 * q2 - w2 * q3)
    dy[Y_QUAT + 1] = 0.5 * (w0 * q0 + w1 * q3 - w2 * q2)
    dy[Y_QUAT + 2] = 0.5 * (-w0 * q3 + w1 * q0 + w2 * q1)
    dy[Y_QUAT + 3] = 0.5 * (w0 * q2 - w1 * q1 + w2 * q0)
    for a in range(6):
        dy[Y_VEL + a] = acc[a]  # (v', w'): Y_OMEGA follows Y_VEL
        dy[Y_LEGF + a] = 0.0
    return pen


@kernel
def rk4_step(plant, path, y, k1, leg_cmd, t, work):
    """One RK4 step of length ``plant.h`` [s] of the rigid bodies, ``y`` in place, from the
    derivative ``k1`` (N_Y,) already evaluated at (y, t [s]). The leg forces follow their
    first-order actuators exactly for the held command ``leg_cmd`` (6) [N]:
    ``f(t + s) = leg_cmd + (f(t) - leg_cmd) exp(-act_bw s)`` (the stiffest part of the plant
    is thus not left to the explicit integrator). The base moves along ``path``.
    Scratch: ``work.k2`` .. ``work.base_acc`` and those of :func:`plant_derivative`."""
    k2, k3, k4, ytmp = work.k2, work.k3, work.k4, work.y_stage
    ftip, legf = work.f_tip, work.leg_force
    bp, bvel, bacc = work.base_pos, work.base_vel, work.base_acc
    h = plant.h
    eh2 = math.exp(-0.5 * plant.act_bw * h)
    eh = eh2 * eh2
    for i in range(6):
        legf[i] = leg_cmd[i] + (y[Y_LEGF + i] - leg_cmd[i]) * eh2
    base_motion(path, t + 0.5 * h, bp, bvel, bacc)
    for i in range(N_Y):
        ytmp[i] = y[i] + 0.5 * h * k1[i]
    plant_derivative(plant, ytmp, legf, bp, bvel, bacc, k2, ftip, work)
    for i in range(N_Y):
        ytmp[i] = y[i] + 0.5 * h * k2[i]
    plant_derivative(plant, ytmp, legf, bp, bvel, bacc, k3, ftip, work)
    for i in range(6):
        legf[i] = leg_cmd[i] + (y[Y_LEGF + i] - leg_cmd[i]) * eh
    base_motion(path, t + h, bp, bvel, bacc)
    for i in range(N_Y):
        ytmp[i] = y[i] + h * k3[i]
    plant_derivative(plant, ytmp, legf, bp, bvel, bacc, k4, ftip, work)
    for i in range(N_Y):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    for i in range(6):
        y[Y_LEGF + i] = legf[i]
    qn = math.sqrt(y[Y_QUAT] ** 2 + y[Y_QUAT + 1] ** 2 + y[Y_QUAT + 2] ** 2 + y[Y_QUAT + 3] ** 2)
    for i in range(Y_QUAT, Y_QUAT + 4):
        y[i] /= qn


@kernel
def run_loop(model, inputs, law, sig, cp, cs, y, data, work, rec, rec_every):
    """Run the whole simulation from the plant state ``y`` (N_Y,) (advanced in place) and
    the controller state ``cs`` (6, n_state) of the law ``law`` (its compiled step, its
    parameter rows ``cp``); fills ``rec`` with one row every ``rec_every`` ticks, the state
    columns ``sig`` (4,; -1: none) recorded as the law's signals.
    ``data`` is initialised here. Returns (status STATUS_*, tick reached).

    With ``inputs.use_inject``, ``inputs.inject[kc]`` is added to the controller's task
    acceleration reference at controller step kc (to measure the inner loop with the outer
    loop holding the pose)."""
    ti, h, m_plant, m_ctrl = model.ti, model.h, model.m_plant, model.m_ctrl
    base, plat, rtool, mp, g = model.base, model.plat, model.rtool, model.mp, model.g
    sens, noise, ft_range = model.sens, inputs.noise, model.ft_range
    fmax, dac, ki, ff = model.f_max, model.dac_step, model.ki, model.ff
    rf = 1.0 - math.exp(-model.ref_bw * ti) if model.ref_bw > 0.0 else 0.0
    plant, path = plant_model(model), base_path(inputs)
    # true state at the tick, sensors, estimates
    bp, bvel, bacc, dy, ftrue = data.base_pos, data.base_vel, data.base_acc, data.dy, data.f_tip
    rot, rr, uu, lt = data.rot, data.leg_r, data.leg_u, data.leg_true
    lmeas, am, fem, fsafe = data.leg_meas, data.acc_meas, data.fe_meas, data.fe_last
    cest, qest, rt, rotvec = data.c_est, data.q_est, data.tool, data.rotvec
    alpha_r, w_r, centr, r_f = data.alpha_x_r, data.w_x_r, data.centripetal, data.r_x_f
    xm, amt, xh, vh = data.pose_meas, data.acc_tip_meas, data.x_hat, data.v_hat
    # controller
    xdk, vdk, adk, fdk = data.xd, data.vd, data.ad, data.fd
    health, cout, acc_ref = data.health, data.ctrl_out, data.acc_ref
    # inner loop
    adesp, afilt, zint, acmd = data.acc_des, data.acc_filt, data.acc_int, data.acc_cmd
    xi, geff, mass, bias, grav = data.twist_est, data.g_eff, data.mass, data.bias, data.grav
    jac, ldot, jt, wrench = data.jac, data.ldot, data.jac_t, data.wrench_meas
    qcmd, fcmd = data.leg_force_des, data.leg_cmd
    # initial values: pose estimate and commands from y, the rest zero
    for a in range(3):
        cest[a] = y[Y_POS + a]
    for a in range(4):
        qest[a] = y[Y_QUAT + a]
    for i in range(6):
        fcmd[i] = y[Y_LEGF + i]
        afilt[i] = 0.0
        xm[i] = 0.0
        am[i] = 0.0
        xh[i] = 0.0
        vh[i] = 0.0
        fem[i] = 0.0
        zint[i] = 0.0
        acc_ref[i] = 0.0
        health[i] = 0.0
        fsafe[i] = 0.0  # the last finite F/T reading (the inner loop's compensation)
        xdk[i] = 0.0
        vdk[i] = 0.0
        adk[i] = 0.0
        fdk[i] = 0.0
        for c in range(4):
            cout[i, c] = 0.0
    stale = False  # the force sample the controller will read is not new
    act_sat = False  # an actuator hit its limit since the last controller step
    fault_any = 0
    kc = -1
    for k in range(inputs.n_inner):
        t = k * ti
        # --- true state and its derivative (accelerometers read the true acceleration)
        base_motion(path, t, bp, bvel, bacc)
        pen = plant_derivative(plant, y, y[Y_LEGF : Y_LEGF + 6], bp, bvel, bacc, dy, ftrue,
                               work)  # fmt: skip
        for i in range(N_Y):
            if not math.isfinite(y[i]):
                return STATUS_NONFINITE, k
        if pen > model.pen_limit:
            return STATUS_PENETRATION, k
        quat_to_rot(y[Y_QUAT : Y_QUAT + 4], rot)
        # --- sensors
        leg_vectors(y[Y_POS : Y_POS + 3], rot, base, plat, rr, uu, lt)
        for i in range(6):
            if abs(lt[i] - model.lhome[i]) > model.stroke:
                return STATUS_STROKE, k
        for i in range(6):
            lmeas[i] = quantize(lt[i] + sens[SENS_LEG, SENS_NOISE] * noise[k, NOISE_LEG + i],
                                sens[SENS_LEG, SENS_RES])  # fmt: skip
        for a in range(3):
            am[a] = quantize(
                dy[Y_VEL + a] + bacc[a] + sens[SENS_ACC, SENS_NOISE] * noise[k, NOISE_ACC + a],
                sens[SENS_ACC, SENS_RES],
            )
            am[3 + a] = quantize(
                dy[Y_OMEGA + a] + sens[SENS_ANGACC, SENS_NOISE] * noise[k, NOISE_ANGACC + a],
                sens[SENS_ANGACC, SENS_RES],
            )
        # force/torque sensor: a new sample unless a dropout is injected (the driver then
        # hands on the last one and says so); readings clipped to the sensor's range
        code = int(inputs.inj[k])
        stale = (code & INJ_FORCE_DROPOUT) != 0
        if not stale:
            for a in range(3):
                # fe = -(force on the tool); torque about the tip is zero for a point contact
                f = quantize(
                    -ftrue[a] + sens[SENS_FORCE, SENS_NOISE] * noise[k, NOISE_FORCE + a],
                    sens[SENS_FORCE, SENS_RES],
                )
                fem[a] = min(max(f, -ft_range), ft_range)
                fem[3 + a] = quantize(
                    sens[SENS_TORQUE, SENS_NOISE] * noise[k, NOISE_TORQUE + a],
                    sens[SENS_TORQUE, SENS_RES],
                )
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
        it = forward_kinematics(lmeas, cest, qest, base, plat, FK_TOL, FK_MAX_ITER, work)
        if it == -1:
            return STATUS_FK, k
        quat_to_rot(qest, rot)
        for a in range(3):
            rt[a] = rot[a, 0] * rtool[0] + rot[a, 1] * rtool[1] + rot[a, 2] * rtool[2]
        quat_rotvec(qest, rotvec)
        for a in range(3):
            xm[a] = bp[a] + cest[a] + rt[a]
            xm[3 + a] = rotvec[a]
        # tip acceleration from the platform's: a_tip = a_c + alpha x r + w x (w x r)
        cross(am[3:6], rt, alpha_r)
        cross(vh[3:6], rt, w_r)
        cross(vh[3:6], w_r, centr)
        for a in range(3):
            amt[a] = am[a] + alpha_r[a] + centr[a]
            amt[3 + a] = am[3 + a]
        if k == 0:
            for i in range(6):
                xh[i] = xm[i]
                vh[i] = 0.0
        else:
            observer_update(xh, vh, xm, amt, model.l1, model.l2, ti)
        # --- outer loop: force-impedance controller at its own rate
        if k % m_ctrl == 0:
            kc += 1
            for i in range(6):
                xdk[i] = inputs.xd[kc, i]
                vdk[i] = inputs.vd[kc, i]
                adk[i] = inputs.ad[kc, i]
                fdk[i] = inputs.fd[kc, i]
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
            controller_step(law, cp, cs, xh, vh, fem, xdk, vdk, adk, fdk, health, cout)
            fault_any = 0
            for i in range(6):
                fault_any |= int(cout[i, O_FAULT])
            for i in range(6):
                acc_ref[i] = cout[i, O_ACC]
                if inputs.use_inject:
                    acc_ref[i] += inputs.inject[kc, i]
        # --- inner loop: platform acceleration wanted in B
        cross(acc_ref[3:6], rt, alpha_r)
        cross(vh[3:6], rt, w_r)
        cross(vh[3:6], w_r, centr)
        for a in range(3):
            adesp[a] = acc_ref[a] - bacc[a] - alpha_r[a] - centr[a]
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
        cross(vh[3:6], rt, w_r)
        for a in range(3):
            xi[a] = vh[a] - bvel[a] - w_r[a]
            xi[3 + a] = vh[3 + a]
            geff[a] = g[a] - bacc[a]
        dynamics_terms(cest, rot, xi[0:3], xi[3:6], base, plat, mp, geff, mass, bias, grav,
                       jac, ldot, work)  # fmt: skip
        # measured contact wrench on the platform at its CoM (force on the tool = -fe)
        cross(rt, fsafe[0:3], r_f)
        for a in range(3):
            wrench[a] = -fsafe[a]
            wrench[3 + a] = -r_f[a] - fsafe[3 + a]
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
                # rot is still the estimated pose's rotation here (the true one follows)
                row[R_TIP + a] = bp[a] + y[Y_POS + a] + (rot[a, 0] * rtool[0]
                                                          + rot[a, 1] * rtool[1]
                                                          + rot[a, 2] * rtool[2])  # fmt: skip
                row[R_FE + a] = -ftrue[a]
                row[R_BASE + a] = bp[a]
                row[R_XD + a] = xdk[a]
            quat_rotvec(y[Y_QUAT : Y_QUAT + 4], rotvec)
            for a in range(3):
                row[R_ORI + a] = rotvec[a]
            quat_to_rot(y[Y_QUAT : Y_QUAT + 4], rot)
            for a in range(3):
                rt[a] = rot[a, 0] * rtool[0] + rot[a, 1] * rtool[1] + rot[a, 2] * rtool[2]
            cross(y[Y_OMEGA : Y_OMEGA + 3], rt, w_r)
            for a in range(3):
                row[R_TIPV + a] = bvel[a] + y[Y_VEL + a] + w_r[a]
            cross(dy[Y_OMEGA : Y_OMEGA + 3], rt, alpha_r)
            cross(y[Y_OMEGA : Y_OMEGA + 3], w_r, centr)
            for a in range(3):
                row[R_TIPA + a] = bacc[a] + dy[Y_VEL + a] + alpha_r[a] + centr[a]
                row[R_TIP_ALPHA + a] = dy[Y_OMEGA + a]
            for i in range(6):
                row[R_FEM + i] = fsafe[i]
                row[R_XH + i] = xh[i]
                row[R_VH + i] = vh[i]
                row[R_ACC + i] = acc_ref[i]
                for j in range(4):
                    c = sig[j]
                    row[R_SIGNAL[j] + i] = cs[i, c] if c >= 0 else 0.0
                row[R_LEGF + i] = y[Y_LEGF + i]
            row[R_PEN] = pen
            row[R_FD] = fdk[AX_Z]
            row[R_FAULT] = cout[AX_Z, O_FAULT]
            row[R_FAULT_ANY] = fault_any
        # --- plant over one inner period
        # the derivative at the tick (dy) is the first RK4 stage of the first step
        for j in range(m_plant):
            if j > 0:
                base_motion(path, t + j * h, bp, bvel, bacc)
                plant_derivative(plant, y, y[Y_LEGF : Y_LEGF + 6], bp, bvel, bacc, dy, ftrue,
                                 work)  # fmt: skip
            rk4_step(plant, path, y, dy, fcmd, t + j * h, work)
    return STATUS_OK, inputs.n_inner


@kernel
def member_model(stack, k):
    """Member k of a stacked :data:`RCIDModel` (views, and scalars)."""
    return RCIDModel(
        base=stack.base[k],
        plat=stack.plat[k],
        rtool=stack.rtool[k],
        mp=stack.mp[k],
        g=stack.g[k],
        lhome=stack.lhome[k],
        stroke=stack.stroke[k],
        act_bw=stack.act_bw[k],
        f_max=stack.f_max[k],
        dac_step=stack.dac_step[k],
        sens=stack.sens[k],
        ft_range=stack.ft_range[k],
        ki=stack.ki[k],
        ff=stack.ff[k],
        ref_bw=stack.ref_bw[k],
        l1=stack.l1[k],
        l2=stack.l2[k],
        sp=stack.sp[k],
        pen_limit=stack.pen_limit[k],
        h=stack.h[k],
        ti=stack.ti[k],
        m_plant=stack.m_plant[k],
        m_ctrl=stack.m_ctrl[k],
    )


@kernel
def member_inputs(stack, k):
    """Member k of stacked :data:`RCIDInputs`."""
    return RCIDInputs(
        n_inner=stack.n_inner[k],
        noise=stack.noise[k],
        inj=stack.inj[k],
        xd=stack.xd[k],
        vd=stack.vd[k],
        ad=stack.ad[k],
        fd=stack.fd[k],
        bt=stack.bt[k],
        bv=stack.bv[k],
        bn=stack.bn[k],
        inject=stack.inject[k],
        use_inject=stack.use_inject[k],
    )


@kernel
def run_member(models, inputs, law, sig, cp, cs, y, work, rec, rec_every, k):
    """:func:`run_loop` for member k of stacked arguments (each with a leading member axis),
    with a fresh :data:`LoopData`; returns (status, tick reached)."""
    return run_loop(member_model(models, k), member_inputs(inputs, k), law, sig, cp[k], cs[k],
                    y[k], new_loop_data(), member_work(work, k), rec[k], rec_every)  # fmt: skip


@parallel_kernel
def run_loop_batch(models, inputs, law, sig, cp, cs, y, work, rec, rec_every, status, ticks):
    """:func:`run_loop` for members 0..N-1 of stacked arguments (leading axis N; ``rec``
    (N, n_rows, N_REC)), all of the law ``law``, in parallel; ``status`` and ``ticks``
    (N,) receive what each returns.

    The prange body is a single call: with no array view taken in it, numba finds no
    aliases and compiles it with its array arguments known not to alias. A single run is
    a batch of one (:func:`forceimpedance.sim.rcid.simulate_rcid`): called directly, the
    loop measured 1.8x slower (9.1 against 4.9 us per 1 ms tick, case 1)."""
    for k in prange(y.shape[0]):
        st, tk = run_member(models, inputs, law, sig, cp, cs, y, work, rec, rec_every, k)
        status[k] = st
        ticks[k] = tk

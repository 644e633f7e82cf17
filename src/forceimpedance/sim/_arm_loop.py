"""The arm's multi-rate loop (:func:`_loop`), which :func:`forceimpedance.sim.arm.simulate_arm`
runs on a prepared run (:class:`_Setup`, from :mod:`forceimpedance.sim.arm`'s ``_prepare``),
and the columns of its record (:func:`layout`: one joint angle and torque column per joint;
``REC``, ``COL`` by name for the 6-joint Jaco).

Each inner-loop tick: MuJoCo's first stage (positions and velocities) and the tcp
Jacobian; the F/T sample with its faults, preprocessed; at a controller step the controller
and (position interface) the IK reference; the joint torques (operational-space control or
the joint servo: :mod:`forceimpedance.sim.arm` states the formulas), clipped to the
actuators' limits; MuJoCo's second stage and the tick's remaining plant steps; the checks
(MuJoCo's warnings, a finite state, the penetration) and the tick's recorded row.

The loop reads and writes MuJoCo's arrays in place and works in preallocated buffers; the
signals that change only at a controller step are recorded once per step and spread over
the ticks at the end (``tests/test_arm_loop.py`` holds it against a plain reference loop).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance.controllers.registry import MAX_SIGNALS
from forceimpedance.errors import SimulationError
from forceimpedance.kernels.controller import F_ACT_SAT, F_STALE
from forceimpedance.kernels.faults import INJ_FORCE_DROPOUT, INJ_FORCE_INF, INJ_FORCE_NAN
from forceimpedance.plants.arm import model as am_
from forceimpedance.plants.arm.ft import FTPreprocessor
from forceimpedance.spatial import orientation_error, wrench_adjoint

AXES = ("x", "y", "z", "rx", "ry", "rz")
R_BT = am_.R_BASE_TASK  # the task frame in the base frame

# the record's columns (one row per recorded tick; the result names them): the columns up to
# the law's signals, the same for every robot, then one q_{i} and one tau_{i} per joint
# (record_columns), then the tip's acceleration
_REC_HEAD = (
    "t", "tip_x", "tip_y", "tip_z", "tip_vx", "tip_vy", "tip_vz", "rot_x", "rot_y", "rot_z",
    "fe_x", "fe_y", "fe_z", "xd_x", "xd_y", "xd_z", "fd", "penetration", "fault_z",
    "fault_any",
    *(f"fe_meas_{a}" for a in AXES), *(f"acc_ref_{a}" for a in AXES),
    *(f"x_ref_{a}" for a in AXES),
    # the law's recorded state (forceimpedance.laws.Law.signals), named by the law in the
    # result: signal j of axis a in column sig{j}_{a}
    *(f"sig{j}_{a}" for j in range(MAX_SIGNALS) for a in AXES),
)  # fmt: skip
_REC_TAIL = ("tip_ax", "tip_ay", "tip_az", "tip_alphax", "tip_alphay", "tip_alphaz")


def record_columns(n_joints: int) -> tuple[str, ...]:
    """The record's column names for an arm of ``n_joints`` joints.

    Parameters
    ----------
    n_joints : int
        The robot's joint count [-] (6 on the Jaco, 7 on the FR3).

    Returns
    -------
    tuple of str
        The columns: the tick's signals, ``q_0`` .. ``q_{n-1}`` [rad], ``tau_0`` ..
        ``tau_{n-1}`` [N m], the tip's acceleration.
    """
    joints = (*(f"q_{i}" for i in range(n_joints)), *(f"tau_{i}" for i in range(n_joints)))
    return (*_REC_HEAD, *joints, *_REC_TAIL)


#: The 6-joint record's columns (the Jaco's) and their indices by name; :func:`layout`
#: gives any robot's (the columns before ``q_0`` are at the same indices for every robot).
REC = record_columns(6)
COL = {name: i for i, name in enumerate(REC)}


def _cols(first: str, n: int, col: dict | None = None) -> slice:
    i = (COL if col is None else col)[first]
    return slice(i, i + n)


@dataclass(frozen=True)
class _Layout:
    """The record's columns for a joint count: names, indices by name and the slices of
    the joint-dependent columns (joint angles and torques, the tip's acceleration)."""

    rec: tuple
    col: dict
    q: slice
    tau: slice
    tip_a: slice
    tip_alpha: slice
    tip_acc: slice  # tip_a* then tip_alpha*


def layout(n_joints: int) -> _Layout:
    """The record's layout for an arm of ``n_joints`` joints [-] (:func:`record_columns`)."""
    rec = record_columns(n_joints)
    col = {name: i for i, name in enumerate(rec)}
    return _Layout(rec, col, _cols("q_0", n_joints, col), _cols("tau_0", n_joints, col),
                   _cols("tip_ax", 3, col), _cols("tip_alphax", 3, col),
                   _cols("tip_ax", 6, col))  # fmt: skip


S_TIP, S_TIP_V, S_ROT = _cols("tip_x", 3), _cols("tip_vx", 3), _cols("rot_x", 3)
S_FE = _cols("fe_x", 3)
S_XD, S_FE_MEAS, S_ACC_REF = _cols("xd_x", 3), _cols("fe_meas_x", 6), _cols("acc_ref_x", 6)
S_X_REF = _cols("x_ref_x", 6)
S_SIGNAL = tuple(_cols(f"sig{j}_x", 6) for j in range(MAX_SIGNALS))
C_PEN = COL["penetration"]
# the columns that change only at a controller step (recorded once per step; all before q_0)
CTRL_REC = np.r_[np.arange(len(REC))[S_TIP_V], np.arange(len(REC))[S_ROT], COL["fault_z"],
                 COL["fault_any"],
                 np.arange(COL["acc_ref_x"], COL[f"sig{MAX_SIGNALS - 1}_rz"] + 1)]  # fmt: skip
R_TB = np.ascontiguousarray(R_BT.T)  # R_task_base
# the same rotation on both halves of a twist, wrench or 6-axis acceleration
R6_BT = np.kron(np.eye(2), R_BT)
R6_TB = np.ascontiguousarray(R6_BT.T)
EYE3 = np.eye(3)
MIN_PIVOT = 1e-15  # smallest pivot of J M^-1 J^T's Cholesky factor counted as full rank


@dataclass(frozen=True)
class _Setup:
    """An arm run ready for its loop (``forceimpedance.sim.arm._prepare``): the compiled
    arm and its data at the start pose (held still, the first F/T reading computed), the
    controller, the F/T preprocessor, the per-controller-step references, the per-tick
    fault codes and sensor noise, and the loop's step counts."""

    run: object  # the ArmRun (forceimpedance.sim.arm)
    amod: object
    data: object
    ctrl: object
    ft: FTPreprocessor
    payload: object
    q0: np.ndarray
    n_inner: int  # inner-loop ticks
    m_plant: int  # MuJoCo steps per tick
    m_ctrl: int  # ticks per controller step
    n_ctrl: int  # controller steps
    xd: np.ndarray  # (n_ctrl, 6) references: position [m, rad]
    vd: np.ndarray  # velocity
    ad: np.ndarray  # acceleration
    fd: np.ndarray  # force limit / desired force [N, N m]
    inj: np.ndarray  # (n_inner,) fault codes
    noise: np.ndarray  # (n_inner, 6) F/T noise [N, N m]
    bias: np.ndarray  # (6,) F/T bias [N, N m]
    inject: np.ndarray | None  # (n_ctrl, 6) added to the acceleration reference


def _loop(setup: _Setup, rec_every: int) -> tuple[np.ndarray, float, float]:
    """The run's ticks: the recorded signals (the columns of ``layout(n_joints)``, one row
    per recorded tick),
    the loop's wall time and the part of it inside MuJoCo's step functions [s]. The
    tick's stages: :class:`_FTChain`, :class:`_Controller` (at a controller step),
    :class:`_JointServo` or :class:`_OperationalSpace`; the record: :func:`_task_frame`."""
    mj = am_._mujoco()
    run, amod, data = setup.run, setup.amod, setup.data
    n_inner, m_plant, m_ctrl, n_ctrl = setup.n_inner, setup.m_plant, setup.m_ctrl, setup.n_ctrl
    m = amod.model
    nv = m.nv
    tcp, tool_body = amod.tcp, amod.tool_body
    position = run.arm.interface == "position"
    dt = run.rates.inner_dt
    # MuJoCo's arrays read and written in place: views into data, valid for the whole run
    # (the contact and constraint arrays change size and are read when needed)
    qpos, qvel, qacc = data.qpos, data.qvel, data.qacc
    ctrl_in, warned = data.ctrl, data.warning.number
    p = data.site_xpos[tcp]  # tcp, base frame
    lo, hi = _actuator_limits(m)
    # this tick's state and Jacobians (base frame), its torque and the torque applied
    qd = np.zeros(nv)
    jac, jdot = np.zeros((6, nv)), np.zeros((6, nv))
    tau, clipped = np.zeros(nv), np.zeros(nv)

    lay = layout(amod.robot.n_joints)
    s_q, s_tau, s_tip_acc = lay.q, lay.tau, lay.tip_acc
    ticks = np.arange(0, n_inner, rec_every)
    rec = np.zeros((ticks.size, len(lay.rec)))  # per recorded tick (tip, fe, tip_a*: base frame)
    rec_ctrl = np.zeros((n_ctrl, len(lay.rec)))  # per controller step (CTRL_REC columns)
    ft = _FTChain(setup)
    fe_t = ft.fe_t
    controller = _Controller(setup, jac, qd, fe_t, rec_ctrl)
    if position:
        servo = _JointServo(setup, qd)
        torque = servo.torque
    else:
        torque = _OperationalSpace(setup, jac, jdot, qd, controller.acc_t, ft.fe_b).torque
    out = setup.ctrl.output
    f_con = np.zeros(3)
    sat = 0
    t_mj = 0.0
    step1, step2, mj_step, jac_site = mj.mj_step1, mj.mj_step2, mj.mj_step, mj.mj_jacSite
    ft_read, controller_step = ft.read, controller.step
    clock = time.perf_counter
    t0 = clock()
    for k in range(n_inner):
        t_a = clock()
        step1(m, data)
        t_mj += clock() - t_a
        jac_site(m, data, jac[:3], jac[3:], tcp)
        qd[:] = qvel
        fe_valid, ft_health = ft_read(k)  # the F/T sample, its faults, preprocessed
        if k % m_ctrl == 0:
            controller_step(k // m_ctrl, ft_health | sat)
            if position:
                servo.follow(out)
        mj.mj_jacDot(m, data, jdot[:3], jdot[3:], p, tool_body)
        torque(k, tau)
        np.minimum(np.maximum(tau, lo, out=clipped), hi, out=clipped)  # np.clip, in place
        sat = F_ACT_SAT if (clipped != tau).any() else 0
        ctrl_in[:] = clipped
        t_a = clock()
        step2(m, data)
        t_mj += clock() - t_a
        recording = k % rec_every == 0
        if recording:
            row = rec[k // rec_every]
            # the tip's acceleration at the tick's start state (qacc of step2), base frame
            tip_acc = row[s_tip_acc]
            np.matmul(jac, qacc, out=tip_acc)
            tip_acc += jdot @ qd
        t_a = clock()
        for _ in range(m_plant - 1):
            mj_step(m, data)
        t_mj += clock() - t_a
        if warned.any():  # MuJoCo reset or ignored something: stop here
            am_.check_warnings(data, f"arm run stopped at t={k * dt:.4f} s")
        if not math.isfinite(qpos.sum()):
            raise SimulationError(f"arm run stopped at t={k * dt:.4f} s: the plant "
                                  "state became non-finite")  # fmt: skip
        # MuJoCo's deepest contact (negative distance), the divergence check
        penetration = -float(data.efc_pos.min()) if data.nefc else 0.0
        if recording:
            row[S_TIP] = p
            row[S_FE] = _contact_force(data, f_con)
            row[C_PEN] = penetration
            row[S_FE_MEAS] = fe_t if fe_valid else 0.0
            row[s_q] = qpos
            row[s_tau] = clipped
        if penetration > run.penetration_limit:
            raise SimulationError(
                f"arm run stopped at t={k * dt:.4f} s: the penetration exceeded "
                f"{run.penetration_limit * 1e3:g} mm"
            )
    wall = clock() - t0
    _task_frame(rec, rec_ctrl, ticks, setup, lay)
    return rec, wall, t_mj


def _actuator_limits(m) -> tuple[np.ndarray, np.ndarray]:
    """The actuators' lower and upper torque limits [N m], an unlimited motor at +-inf."""
    limited = m.actuator_ctrllimited.astype(bool)
    lo = np.where(limited, m.actuator_ctrlrange[:, 0], -np.inf)
    hi = np.where(limited, m.actuator_ctrlrange[:, 1], np.inf)
    return lo, hi


class _FTChain:
    """The F/T sensor's chain at a tick (:meth:`read`): the raw sample (the previous MuJoCo
    step's acceleration-stage reading) with its bias, noise and injected faults, the last
    one held over a dropout, preprocessed (:class:`FTPreprocessor`: saturation, tool
    compensation, low-pass) and carried to the tcp in the task frame (``fe_t``) and, for the
    operational-space feed-forward, in the base frame (``fe_b``)."""

    def __init__(self, setup: _Setup):
        data, amod = setup.data, setup.amod
        self.ft, self.noise, self.bias = setup.ft, setup.noise, setup.bias
        self.codes = setup.inj.tolist()  # the ticks' fault codes as Python ints
        # views into MuJoCo's data: the sensor's reading, the F/T site's and the tcp's pose
        fts = amod.ft_site
        self.ft_raw = data.sensordata[:6]
        self.p_s, self.r_s = data.site_xpos[fts], data.site_xmat[fts].reshape(3, 3)
        self.p = data.site_xpos[amod.tcp]
        # the raw sample, the one held over a dropout, the wrench in the task and base frames
        self.sample = np.zeros(6)
        self.held = self.ft_raw + self.bias
        self.fe_t, self.fe_b = np.zeros(6), np.zeros(6)

    def read(self, k: int) -> tuple[bool, int]:
        """Tick ``k``'s wrench into ``fe_t`` and ``fe_b`` (NaN in ``fe_t`` for a non-finite
        reading; ``fe_b`` keeps its last valid value); whether the reading was finite, and
        its health bits (``F_STALE`` over a dropout, the preprocessor's saturation bit)."""
        code = self.codes[k]
        stale = 0
        if code & INJ_FORCE_DROPOUT:
            reading = self.held
            stale = F_STALE
        else:
            reading = self.sample
            np.add(self.ft_raw, self.bias, out=reading)
            reading += self.noise[k]
            if code & INJ_FORCE_NAN:
                reading[:] = np.nan
            elif code & INJ_FORCE_INF:
                reading[2] = np.inf
            self.held[:] = reading
        if math.isfinite(reading.sum()):
            r_s = self.r_s
            w_s, fsat = self.ft.step(reading, r_s)
            # to the task frame, about the tcp
            np.matmul(wrench_adjoint(R_TB @ r_s, R_TB @ (self.p_s - self.p)), w_s, out=self.fe_t)
            np.matmul(R6_BT, self.fe_t, out=self.fe_b)
            return True, stale | fsat
        self.fe_t[:] = np.nan
        return False, stale


class _Controller:
    """The controller at a controller step (:meth:`step`): the measured tcp pose and twist in
    the task frame, the health bits, the law's step on the step's references, the
    acceleration reference (with ``inject`` added: ``acc_t``) and the step's record row."""

    def __init__(self, setup: _Setup, jac, qd, fe_t, rec_ctrl):
        data, amod, ctrl = setup.data, setup.amod, setup.ctrl
        self.ctrl, self.inject, self.rec_ctrl = ctrl, setup.inject, rec_ctrl
        self.xd, self.vd, self.ad, self.fd = setup.xd, setup.vd, setup.ad, setup.fd
        # the tcp (views into MuJoCo's data, base frame) and the tick's Jacobian and rates
        self.p, self.r_tool = data.site_xpos[amod.tcp], data.site_xmat[amod.tcp].reshape(3, 3)
        self.origin, self.jac, self.qd, self.fe_t = amod.origin, jac, qd, fe_t
        # the controller's measurements, health bits and (possibly injected) acceleration
        self.x, self.v, self.health, self.acc_t = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
        self.tw = np.zeros(6)  # the tcp's twist, base frame
        self.out, self.state, self.signals = ctrl.output, ctrl.state_array, ctrl.law.signals

    def step(self, i: int, health: int) -> None:
        """Controller step ``i`` with the health bits ``health``."""
        x, v, out, acc_t = self.x, self.v, self.out, self.acc_t
        np.matmul(R_TB, self.p - self.origin, out=x[:3])
        x[3:] = orientation_error(R_TB @ self.r_tool, EYE3)
        np.matmul(self.jac, self.qd, out=self.tw)
        np.matmul(R6_TB, self.tw, out=v)
        self.health[:] = health
        self.ctrl.step(x, v, self.fe_t, self.xd[i], self.vd[i], self.ad[i], self.fd[i],
                       self.health)  # fmt: skip
        acc_t[:] = out.acc_ref
        if self.inject is not None:
            acc_t += self.inject[i]
        _record_controller(self.rec_ctrl[i], x, v, out, self.state, acc_t, self.signals)


class _JointServo:
    """The position interface: at a controller step the compliant reference through IK
    (:meth:`follow`), at every tick the computed-torque PID on the joints (:meth:`torque`)."""

    def __init__(self, setup: _Setup, qd):
        self.mj = am_._mujoco()
        arm, amod, data = setup.run.arm, setup.amod, setup.data
        self.amod, self.m, self.data, self.qd = amod, amod.model, data, qd
        self.qpos, self.qfrc_bias, self.dt = data.qpos, data.qfrc_bias, setup.run.rates.inner_dt
        nv = self.m.nv
        wn, zeta = arm.servo_bandwidth, arm.servo_damping
        self.kp, self.kd, self.ki = wn * wn, 2.0 * zeta * wn, arm.servo_integral * wn**3
        # the joint command and its rates, the error and its integral, the servo's M a
        self.q_cmd, self.qd_cmd = setup.q0.copy(), np.zeros(nv)
        self.e, self.e_int, self.servo_tau = np.zeros(nv), np.zeros(nv), np.zeros(nv)
        # the IK's own data, the reference's tcp Jacobian and position
        self.d_ik, self.j_ik, self.p_ref = self.mj.MjData(self.m), np.zeros((6, nv)), np.zeros(3)

    def follow(self, out) -> None:
        """The controller's compliant reference ``out.x_ref, out.v_ref`` to the joint
        command: IK (two Newton steps from the last solution) and the joint rates of its
        velocity."""
        amod, p_ref, j_ik = self.amod, self.p_ref, self.j_ik
        np.matmul(R_BT, out.x_ref[:3], out=p_ref)
        p_ref += amod.origin
        r_ref = R_BT @ Rotation.from_rotvec(out.x_ref[3:]).as_matrix()
        self.q_cmd, _ = am_.inverse_kinematics(amod, self.d_ik, p_ref, r_ref, self.q_cmd, iters=2)
        self.mj.mj_jacSite(self.m, self.d_ik, j_ik[:3], j_ik[3:], amod.tcp)
        if self.m.nv == 6:
            self.qd_cmd = np.linalg.solve(j_ik, R6_BT @ out.v_ref)
        else:  # a redundant arm: the least-norm joint rates, as the IK's steps
            self.qd_cmd = j_ik.T @ np.linalg.solve(j_ik @ j_ik.T, R6_BT @ out.v_ref)

    def torque(self, k: int, tau: np.ndarray) -> None:
        """Tick ``k``'s joint torques into ``tau``:
        ``M (kp e + kd de + ki int e) + b``."""
        e, e_int, kp, kd, ki = self.e, self.e_int, self.kp, self.kd, self.ki
        np.subtract(self.q_cmd, self.qpos, out=e)
        e_int += e * self.dt
        self.mj.mj_mulM(self.m, self.data, self.servo_tau,
                        kp * e + kd * (self.qd_cmd - self.qd) + ki * e_int)  # fmt: skip
        np.add(self.servo_tau, self.qfrc_bias, out=tau)


class _OperationalSpace:
    """The torque interface at a tick (:meth:`torque`): the controller's task acceleration
    ``acc_t`` realised by ``tau = J^T (Lambda (a - Jdot qdot) + fe) + b``, ``Lambda (a -
    Jdot qdot)`` by MuJoCo's Cholesky factor of ``J M^-1 J^T``, and on a redundant arm the
    null-space posture term."""

    def __init__(self, setup: _Setup, jac, jdot, qd, acc_t, fe_b):
        self.mj = am_._mujoco()
        data, m = setup.data, setup.amod.model
        self.m, self.data, self.nv = m, data, m.nv
        self.qpos, self.qfrc_bias, self.dt = data.qpos, data.qfrc_bias, setup.run.rates.inner_dt
        self.jac, self.jdot, self.qd, self.acc_t, self.fe_b = jac, jdot, qd, acc_t, fe_b
        # operational-space terms: M^-1 J^T (transposed), J M^-1 J^T and its Cholesky factor
        nv = m.nv
        self.minv_jt_t, self.lam_inv = np.zeros((6, nv)), np.zeros((6, 6))
        self.a_b, self.lam_y, self.mass = np.zeros(6), np.zeros(6), np.zeros((nv, nv))
        self.posture_gain, self.q_post = setup.run.arm.posture_gain, setup.q0.copy()

    def torque(self, k: int, tau: np.ndarray) -> None:
        """Tick ``k``'s joint torques into ``tau``; raises ``SimulationError`` at a
        singular tcp Jacobian."""
        mj, m, data, jac, qd = self.mj, self.m, self.data, self.jac, self.qd
        minv_jt_t, lam_inv, a_b, lam_y = self.minv_jt_t, self.lam_inv, self.a_b, self.lam_y
        np.matmul(R6_BT, self.acc_t, out=a_b)
        mj.mj_solveM(m, data, minv_jt_t, jac)  # M^-1 J^T, from MuJoCo's factor of M
        np.matmul(jac, minv_jt_t.T, out=lam_inv)
        if mj.mju_cholFactor(lam_inv, MIN_PIVOT) < 6:
            raise SimulationError(
                f"arm run stopped at t={k * self.dt:.4f} s: the tcp Jacobian is singular "
                "(the arm is at a singularity)"
            )
        a_b -= self.jdot @ qd
        mj.mju_cholSolve(lam_y, lam_inv, a_b)  # Lambda (a - Jdot qdot)
        lam_y += self.fe_b
        np.matmul(jac.T, lam_y, out=tau)
        tau += self.qfrc_bias
        nv, gain = self.nv, self.posture_gain
        if nv > 6 and gain > 0.0:  # null space: only a redundant arm has one
            mj.mj_fullM(m, data, self.mass)
            jbar = minv_jt_t.T @ np.linalg.inv(jac @ minv_jt_t.T)
            posture = self.mass @ (gain * (self.q_post - self.qpos) - 2.0 * math.sqrt(gain) * qd)
            tau += (np.eye(nv) - jac.T @ jbar.T) @ posture


def _task_frame(rec: np.ndarray, rec_ctrl: np.ndarray, ticks: np.ndarray, setup: _Setup,
                lay: _Layout) -> None:  # fmt: skip
    """The record finished in place: the base-frame columns to the task frame; the
    controller's columns and the references from the controller step each recorded tick
    belongs to; the ticks' times."""
    rec[:, S_TIP] -= setup.amod.origin
    for s in (S_TIP, S_FE, lay.tip_a, lay.tip_alpha):
        rec[:, s] = rec[:, s] @ R_BT  # each row r: R_BT^T r
    ci = ticks // setup.m_ctrl
    rec[:, CTRL_REC] = rec_ctrl[ci][:, CTRL_REC]
    rec[:, COL["t"]] = ticks * setup.run.rates.inner_dt
    rec[:, S_XD] = setup.xd[ci, :3]
    rec[:, COL["fd"]] = setup.fd[ci, 2]


def _contact_force(data, f: np.ndarray) -> np.ndarray:
    """The true contact force of the tool on the surface [N], base frame, into ``f``:
    MuJoCo's normal constraint forces along the surface's inward normal (each contact
    frame's normal turned to point down, into the surface)."""
    f[:] = 0.0
    ncon = data.ncon
    if ncon:
        contacts, efc_force = data.contact, data.efc_force
        frames, rows = contacts.frame, contacts.efc_address
        for c in range(ncon):
            n = frames[c, :3]
            f_n = efc_force[rows[c]]
            if n[2] < 0.0:
                f += f_n * n
            else:
                f -= f_n * n
    return f


def _record_controller(row, x, v, out, state, acc, signals) -> None:
    """The controller-rate signals of one controller step into ``row`` (CTRL_REC); the
    state fields ``signals`` (the law's) into the signal columns."""
    row[S_TIP_V] = v[:3]
    row[S_ROT] = x[3:]
    fault = out.fault
    row[COL["fault_z"]] = fault[2]
    row[COL["fault_any"]] = np.bitwise_or.reduce(fault)
    row[S_ACC_REF] = acc
    row[S_X_REF] = out.x_ref
    for j, name in enumerate(signals):
        row[S_SIGNAL[j]] = state[name]

"""Run the force-impedance controller on the MuJoCo arm (:mod:`forceimpedance.plants.arm`).

The multi-rate loop of the other plants, in Python around MuJoCo's C step: the plant at
``rates.plant_dt`` (MuJoCo's time step), the inner loop and the F/T sensor at
``rates.inner_dt``, the controller (the same controller object and kernel as every other
plant: :func:`forceimpedance.controllers.build_controller`) at ``rates.controller_dt``.
The controller's six axes are the task frame's: tool-tip position (x, y, z; z the inward
normal) and the orientation error of :func:`forceimpedance.spatial.orientation_error`.

Two interfaces (``arm.interface``):

* ``"torque"``: operational-space control. The controller's task acceleration ``a`` is
  realised by ``tau = J^T (Lambda (a - Jdot qdot) + fe) + b(q, qdot) + N^T tau_posture``
  with ``Lambda = (J M^-1 J^T)^-1`` from MuJoCo's mass matrix and the tcp Jacobian
  (``M^-1 J^T`` by ``mj_solveM``, ``Lambda (a - Jdot qdot)`` by MuJoCo's Cholesky factor
  of ``J M^-1 J^T``: ``mju_cholFactor``, ``mju_cholSolve``), ``b`` gravity and
  Coriolis, ``fe`` the compensated F/T wrench (cancelling the contact force
  the controller already accounts for), ``N`` the dynamically consistent null-space
  projector (zero on the 6-joint Jaco: the task uses every joint).
* ``"position"``: the controller's compliant reference ``x_ref, v_ref`` (Fig. 2's
  ``xd + x_delta + u``) through inverse kinematics (two Newton steps per controller sample
  from the last solution) to a joint position servo, computed-torque PID at 1 kHz:
  ``tau = M (wn^2 e + 2 zeta wn de + wi wn^2 int e) + b`` with ``wi = servo_integral wn``.

The loop reads and writes MuJoCo's arrays in place and works in preallocated buffers; the
signals that change only at a controller step are recorded once per step and spread over
the ticks at the end (:func:`_loop`; ``tests/test_arm_loop.py`` holds it against a plain
reference loop).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.gains import Impedance
from forceimpedance.controllers.law_config import LawConfig
from forceimpedance.controllers.registry import MAX_SIGNALS
from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels.controller import F_ACT_SAT, F_STALE
from forceimpedance.kernels.faults import INJ_FORCE_DROPOUT, INJ_FORCE_INF, INJ_FORCE_NAN
from forceimpedance.plants.arm import model as am_
from forceimpedance.plants.arm.ft import FTPreprocessor, identify_payload
from forceimpedance.plants.arm.params import ArmParams
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.sim.contact_status import warn_if_unstable
from forceimpedance.sim.faults import INJ_POSITION_NAN, injection
from forceimpedance.sim.onedof import check_sensor_range
from forceimpedance.sim.rates import MAX_ARM_PLANT_STEPS, Rates
from forceimpedance.sim.rcid import RCIDTask, axis_unit
from forceimpedance.sim.result import SimulationResult
from forceimpedance.spatial import orientation_error, wrench_adjoint

AXES = ("x", "y", "z", "rx", "ry", "rz")


@strict_kwargs
@dataclass(frozen=True)
class ArmRun:
    """Everything an arm run needs (a scenario with ``plant = "arm"``, built).

    Parameters
    ----------
    task : RCIDTask
        References and limits in the task frame (``z_tip_home`` is not used).
    surface : ProfiledSurface
        The surface (stiffness [N/m], z0, incline, hump); no edge, no friction.
    free, contact : Impedance
        Free-space and contact dynamics, 6 axes.
    law : LawConfig
        The control law and its own options (default: the paper's force-impedance
        controller), built at ``rates.controller_dt``; the baselines control the normal
        force only unless their ``force_axes`` option says otherwise.
    rates : Rates
        MuJoCo step, inner-loop and controller periods [s].
    arm : ArmParams
        The arm, tool, sensor and interface.
    seed : int
        Seed of the sensor noise.
    penetration_limit : float
        Penetration beyond which the run stops as diverged [m].
    faults : tuple of Fault
        Injected F/T faults (force_nan, force_inf, force_dropout).
    """

    task: RCIDTask
    surface: ProfiledSurface
    free: Impedance
    contact: Impedance
    law: LawConfig = field(default_factory=LawConfig)
    rates: Rates = Rates(plant_dt=5e-4)
    arm: ArmParams = ArmParams()
    seed: int = 0
    penetration_limit: float = 5e-3
    faults: tuple = ()


R_BT = am_.R_BASE_TASK  # the task frame in the base frame


def identify(arm_model, arm: ArmParams, q_start, rng) -> tuple:
    """Static identification of the F/T bias and the tool (``arm.ident_poses`` poses: the
    start with the three wrist joints turned by up to 0.9 rad; ``arm.ident_samples``
    noisy readings averaged per pose; MuJoCo computes each reading with the arm held still
    by gravity-compensating torques).

    Parameters
    ----------
    arm_model : ArmModel
        The compiled arm.
    arm : ArmParams
        Its parameters (bias, noise, pose and sample counts).
    q_start : array_like
        The run's start posture [rad].
    rng : numpy.random.Generator
        Source of the readings' noise.

    Returns
    -------
    Payload
        The identified bias, weight and centre of mass.
    """
    mj = am_._mujoco()
    m = arm_model.model
    data = mj.MjData(m)
    fs, ts, rs = [], [], []
    # 10 cm above the start, clear of the surface
    lifted, res = am_.inverse_kinematics(arm_model, data, arm_model.origin + [0.0, 0.0, 0.1],
                                         R_BT, q_start)  # fmt: skip
    if res > 1e-6:
        raise ParameterError(f"the identification pose is unreachable (IK residual {res:.3g})")
    for i in range(arm.ident_poses):
        # wrist joints turned about the start: the tool's up direction sweeps the sphere
        q = lifted.copy()
        if i:
            q[3:6] += 0.9 * np.array([math.cos(2.4 * i), math.sin(2.4 * i), math.cos(1.3 * i)])
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mj.mj_forward(m, data)
        data.ctrl[:] = data.qfrc_bias  # held still: qacc = 0
        mj.mj_forward(m, data)
        if data.ncon:
            raise ParameterError(f"identification pose {i} touches the surface")
        noise = rng.standard_normal((arm.ident_samples, 6))
        noise[:, :3] *= arm.ft_noise
        noise[:, 3:] *= arm.ft_torque_noise
        reading = data.sensordata[:6] + _bias(arm) + noise.mean(axis=0)
        fs.append(reading[:3])
        ts.append(reading[3:])
        rs.append(data.site_xmat[arm_model.ft_site].reshape(3, 3).copy())
    am_.check_warnings(data, "the F/T identification", ParameterError)
    return identify_payload(np.array(fs), np.array(ts), np.array(rs))


def _bias(arm: ArmParams) -> np.ndarray:
    # the sensor's offset: ft_bias on its z force channel, a tenth of it (in N m / N per
    # 0.01 m) on a torque channel, so the torque fit has a bias to find too
    return np.array([0.0, 0.0, arm.ft_bias, 0.01 * arm.ft_bias, 0.0, 0.0])


def _references(task: RCIDTask, tc: np.ndarray):
    n = tc.size
    xd, vd, ad = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    xd[:, 0], vd[:, 0], ad[:, 0] = task.x.sample(tc)
    xd[:, 2], vd[:, 2], ad[:, 2] = task.z.sample(tc)
    fd = np.zeros((n, 6))
    fd[:, 2] = task.fd.sample(tc)[0]
    if np.any(fd[:, 2] < 0.0):
        i = int(np.argmax(fd[:, 2] < 0.0))
        raise ParameterError(f"fd must be >= 0, got {float(fd[i, 2])!r} N at t={tc[i]:g} s")
    return xd, vd, ad, fd


REC = (
    "t", "tip_x", "tip_y", "tip_z", "tip_vx", "tip_vy", "tip_vz", "rot_x", "rot_y", "rot_z",
    "fe_x", "fe_y", "fe_z", "xd_x", "xd_y", "xd_z", "fd", "penetration", "fault_z",
    "fault_any",
    *(f"fe_meas_{a}" for a in AXES), *(f"acc_ref_{a}" for a in AXES),
    *(f"x_ref_{a}" for a in AXES),
    # the law's recorded state (forceimpedance.laws.Law.signals), named by the law in the
    # result: signal j of axis a in column sig{j}_{a}
    *(f"sig{j}_{a}" for j in range(MAX_SIGNALS) for a in AXES),
    *(f"q_{i}" for i in range(6)), *(f"tau_{i}" for i in range(6)),
    "tip_ax", "tip_ay", "tip_az", "tip_alphax", "tip_alphay", "tip_alphaz",
)  # fmt: skip
COL = {name: i for i, name in enumerate(REC)}


def _cols(first: str, n: int) -> slice:
    return slice(COL[first], COL[first] + n)


S_TIP, S_TIP_V, S_ROT = _cols("tip_x", 3), _cols("tip_vx", 3), _cols("rot_x", 3)
S_FE = _cols("fe_x", 3)
S_XD, S_FE_MEAS, S_ACC_REF = _cols("xd_x", 3), _cols("fe_meas_x", 6), _cols("acc_ref_x", 6)
S_X_REF = _cols("x_ref_x", 6)
S_SIGNAL = tuple(_cols(f"sig{j}_x", 6) for j in range(MAX_SIGNALS))
S_Q, S_TAU = _cols("q_0", 6), _cols("tau_0", 6)
S_TIP_A, S_TIP_ALPHA = _cols("tip_ax", 3), _cols("tip_alphax", 3)
S_TIP_ACC = _cols("tip_ax", 6)  # tip_a* then tip_alpha*
C_PEN = COL["penetration"]
# the columns that change only at a controller step (recorded once per step)
CTRL_REC = np.r_[np.arange(len(REC))[S_TIP_V], np.arange(len(REC))[S_ROT], COL["fault_z"],
                 COL["fault_any"],
                 np.arange(COL["acc_ref_x"], COL[f"sig{MAX_SIGNALS - 1}_rz"] + 1)]  # fmt: skip
R_TB = np.ascontiguousarray(R_BT.T)  # R_task_base
# the same rotation on both halves of a twist, wrench or 6-axis acceleration
R6_BT = np.kron(np.eye(2), R_BT)
R6_TB = np.ascontiguousarray(R6_BT.T)
EYE3 = np.eye(3)
MIN_PIVOT = 1e-15  # smallest pivot of J M^-1 J^T's Cholesky factor counted as full rank


class _Timer:
    """Wall time spent in MuJoCo's calls vs the rest (the benchmark's split)."""

    def __init__(self):
        self.mujoco = 0.0


@strict_kwargs
def simulate_arm(run: ArmRun, inject: np.ndarray | None = None, rec_every: int = 1,
                 timer: _Timer | None = None) -> SimulationResult:  # fmt: skip
    """Simulate an arm run.

    Parameters
    ----------
    run : ArmRun
        The run (see :func:`forceimpedance.studies.scenario.load`).
    inject : (n_controller_steps, 6) array, optional
        Added to the controller's task acceleration reference [m/s^2, rad/s^2] (torque
        interface; used to measure the inner loop).
    rec_every : int
        Record every ``rec_every``-th inner-loop tick, >= 1.
    timer : optional
        A ``_Timer`` collecting the wall time inside MuJoCo's step functions [s].

    Returns
    -------
    SimulationResult
        Named signals (task frame): ``tip_*`` [m], ``tip_v*`` [m/s], ``rot_*`` orientation
        error [rad], ``fe_*`` true contact force (tool on surface) [N], ``fe_meas_*`` the
        preprocessed F/T wrench the controller read [N, N m], ``xd_*``, ``fd``, the
        controller's ``acc_ref_*`` (with ``inject``: what the inner loop received),
        the tool tip's true acceleration ``tip_a*`` [m/s^2] and ``tip_alpha*`` [rad/s^2],
        ``x_ref_*``, ``x_delta_*``, ``u_push_*``, ``u_pull_*``,
        joint angles ``q_*`` [rad] and torques ``tau_*`` [N m], fault bits,
        ``surface_z`` [m]; ``meta`` holds the identified payload and the realised contact
        stiffness setting.

    Raises
    ------
    ParameterError
        Inconsistent rates, more plant steps than
        :data:`forceimpedance.sim.rates.MAX_ARM_PLANT_STEPS` (a duration shorter than one
        controller period), unreachable start, a fault kind the arm has no sensor for.
    SimulationError
        Non-finite state, penetration beyond ``penetration_limit``, or (torque interface)
        a tcp Jacobian without full rank (the arm at a singularity).

    Warns
    -----
    UnstableContactWarning
        When the recorded normal force oscillates or grows, or the contact is lost while
        the task means it (``result.contact_status``,
        :mod:`forceimpedance.sim.contact_status`).

    Notes
    -----
    MuJoCo's own warnings never reach stderr: a warning MuJoCo counts during the run
    stops it with a one-line ``SimulationError``, during the surface calibration or the
    identification a ``ParameterError`` (:func:`forceimpedance.plants.arm.model.check_warnings`).
    Before the run, a position servo unstable at its period and torque limits that cannot
    hold the arm against gravity at the start are refused (``ParameterError``).
    """
    with am_.mujoco_messages():
        return _simulate(run, inject, rec_every, timer)


def _simulate(run: ArmRun, inject, rec_every: int, timer) -> SimulationResult:
    if isinstance(rec_every, bool) or not isinstance(rec_every, int) or rec_every < 1:
        raise ParameterError(f"rec_every must be an integer >= 1, got {rec_every!r}")
    setup = _prepare(run, inject)
    rec, wall, t_mj = _loop(setup, rec_every)
    if timer is not None:
        timer.mujoco += t_mj
    return _result(rec, run, wall, setup.payload, setup.amod, setup.ctrl.law)


@dataclass(frozen=True)
class _Setup:
    """An arm run ready for its loop (:func:`_prepare`): the compiled arm and its data at
    the start pose (held still, the first F/T reading computed), the controller, the F/T
    preprocessor, the per-controller-step references, the per-tick fault codes and
    sensor noise, and the loop's step counts."""

    run: ArmRun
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


def _prepare(run: ArmRun, inject) -> _Setup:
    mj = am_._mujoco()
    rates, task, arm = run.rates, run.task, run.arm
    rates.plant_steps(task.duration, MAX_ARM_PLANT_STEPS, prefix="rates.")
    n_inner = int(round(task.duration / rates.inner_dt))
    if n_inner < 2:
        raise ParameterError(
            f"duration must cover at least two inner periods, got {task.duration!r}"
        )
    m_plant, m_ctrl = rates.plant_per_inner, rates.inner_per_controller
    n_ctrl = (n_inner + m_ctrl - 1) // m_ctrl
    xd_all, vd_all, ad_all, fd_all = _references(task, np.arange(n_ctrl) * rates.controller_dt)
    # the baselines control the normal force only (as on the RCID)
    normal_only = (False, False, True, False, False, False)
    ctrl = run.law.build(rates.controller_dt, run.free, run.contact, {"force_axes": normal_only})
    if ctrl.n_axes != 6:
        raise ParameterError(f"the arm needs 6-axis gains, got {ctrl.n_axes}")
    if ctrl.setpoint:
        fd_all[:, :2] = 0.0
    else:
        fd_all[:, :2] = task.fd_tangential
        fd_all[:, 3:] = task.fd_torque
    if inject is not None:
        inject = np.asarray(inject, dtype=float)
        if inject.shape != (n_ctrl, 6) or not np.all(np.isfinite(inject)):
            raise ParameterError(
                f"inject must be {n_ctrl} x 6 finite values (one row per controller step), "
                f"got shape {inject.shape}"
            )
        if arm.interface != "torque":
            raise ParameterError("inject needs arm.interface = torque (an acceleration input)")
    inj = injection(run.faults, np.arange(n_inner) * rates.inner_dt).astype(np.int64)
    if np.any(inj & INJ_POSITION_NAN):
        raise ParameterError("fault kind position_nan is not available on the arm (joint "
                             "encoders); use force_nan, force_inf or force_dropout")  # fmt: skip

    check_sensor_range(arm.ft_range, fd_all[:, 2], "arm.ft_range")
    if arm.interface == "position":
        am_.check_servo(arm, rates.inner_dt, rates.plant_dt)
    amod = am_.build_arm(arm, run.surface, rates.plant_dt)
    m = amod.model
    data = mj.MjData(m)
    rng = np.random.default_rng(run.seed)
    start = amod.origin + R_BT @ np.array([xd_all[0, 0], 0.0, xd_all[0, 2]])
    q0, res = am_.inverse_kinematics(amod, data, start, R_BT, amod.robot.q_guess)
    if res > 1e-6:
        raise ParameterError(f"the start pose is out of the arm's reach (IK residual {res:.3g})")
    data.qpos[:] = q0
    am_.check_torque_limits(amod, data, arm, "the start pose")
    payload = identify(amod, arm, q0, rng) if arm.compensate else None
    ft = FTPreprocessor(payload, rates.inner_dt, arm.ft_filter_hz, arm.ft_range)
    noise = rng.standard_normal((n_inner, 6))
    noise[:, :3] *= arm.ft_noise
    noise[:, 3:] *= arm.ft_torque_noise
    bias = _bias(arm)

    data.qpos[:] = q0
    data.qvel[:] = 0.0
    mj.mj_forward(m, data)
    data.ctrl[:] = data.qfrc_bias
    mj.mj_forward(m, data)  # the first F/T reading: held still
    return _Setup(run, amod, data, ctrl, ft, payload, q0, n_inner, m_plant, m_ctrl, n_ctrl,
                  xd_all, vd_all, ad_all, fd_all, inj, noise, bias, inject)  # fmt: skip


def _loop(setup: _Setup, rec_every: int) -> tuple[np.ndarray, float, float]:
    """The run's ticks: the recorded signals (``REC`` columns, one row per recorded tick),
    the loop's wall time and the part of it inside MuJoCo's step functions [s]."""
    mj = am_._mujoco()
    run, amod, data, ctrl, ft = setup.run, setup.amod, setup.data, setup.ctrl, setup.ft
    arm, rates, q0, inject = run.arm, run.rates, setup.q0, setup.inject
    n_inner, m_plant, m_ctrl, n_ctrl = setup.n_inner, setup.m_plant, setup.m_ctrl, setup.n_ctrl
    xd_all, vd_all, ad_all, fd_all = setup.xd, setup.vd, setup.ad, setup.fd
    inj, noise, bias = setup.inj, setup.noise, setup.bias
    m = amod.model
    nv = m.nv
    origin = amod.origin
    tcp, fts, tool_body = amod.tcp, amod.ft_site, amod.tool_body
    position = arm.interface == "position"
    dt = rates.inner_dt
    # MuJoCo's arrays read and written in place: views into data, valid for the whole run
    # (the contact and constraint arrays change size and are read when needed)
    qpos, qvel, qacc, qfrc_bias = data.qpos, data.qvel, data.qacc, data.qfrc_bias
    ctrl_in, warned, ft_raw = data.ctrl, data.warning.number, data.sensordata[:6]
    p, r_tool = data.site_xpos[tcp], data.site_xmat[tcp].reshape(3, 3)  # tcp, base frame
    p_s, r_s = data.site_xpos[fts], data.site_xmat[fts].reshape(3, 3)  # F/T sensor
    # actuator limits, an unlimited motor at +-inf
    limited = m.actuator_ctrllimited.astype(bool)
    lo = np.where(limited, m.actuator_ctrlrange[:, 0], -np.inf)
    hi = np.where(limited, m.actuator_ctrlrange[:, 1], np.inf)
    # this tick's state and Jacobians (base frame)
    qd, tw = np.zeros(nv), np.zeros(6)
    jac, jdot = np.zeros((6, nv)), np.zeros((6, nv))
    # the F/T chain: raw sample, the one held over a dropout, the wrench in the task frame
    sample = np.zeros(6)
    held = ft_raw + bias
    fe_t, fe_b = np.zeros(6), np.zeros(6)
    # the controller's measurements, health bits and (possibly injected) acceleration
    x, v, health, acc_t = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    out, state = ctrl.output, ctrl.state_array
    signals = ctrl.law.signals
    # operational-space terms: M^-1 J^T (transposed), J M^-1 J^T and its Cholesky factor
    minv_jt_t, lam_inv = np.zeros((6, nv)), np.zeros((6, 6))
    a_b, lam_y, mass = np.zeros(6), np.zeros(6), np.zeros((nv, nv))
    tau, clipped = np.zeros(nv), np.zeros(nv)
    # position interface: IK reference, joint command, servo
    wn, zeta = arm.servo_bandwidth, arm.servo_damping
    kp, kd, ki = wn * wn, 2.0 * zeta * wn, arm.servo_integral * wn**3
    q_cmd, qd_cmd, e, e_int = q0.copy(), np.zeros(nv), np.zeros(nv), np.zeros(nv)
    servo_tau, j_ik, p_ref = np.zeros(nv), np.zeros((6, nv)), np.zeros(3)
    d_ik = mj.MjData(m)
    q_post = q0.copy()

    ticks = np.arange(0, n_inner, rec_every)
    rec = np.zeros((ticks.size, len(REC)))  # per recorded tick (tip, fe, tip_a*: base frame)
    rec_ctrl = np.zeros((n_ctrl, len(REC)))  # per controller step (CTRL_REC columns)
    f_con = np.zeros(3)
    codes = inj.tolist()  # the ticks' fault codes as Python ints
    sat = 0
    t_mj = 0.0
    step1, step2, mj_step, jac_site = mj.mj_step1, mj.mj_step2, mj.mj_step, mj.mj_jacSite
    clock = time.perf_counter
    t0 = clock()
    for k in range(n_inner):
        t_a = clock()
        step1(m, data)
        t_mj += clock() - t_a
        jac_site(m, data, jac[:3], jac[3:], tcp)
        qd[:] = qvel
        # F/T sample (the previous step's acceleration-stage reading), faults, preprocessing
        code = codes[k]
        stale = 0
        if code & INJ_FORCE_DROPOUT:
            reading = held
            stale = F_STALE
        else:
            reading = sample
            np.add(ft_raw, bias, out=reading)
            reading += noise[k]
            if code & INJ_FORCE_NAN:
                reading[:] = np.nan
            elif code & INJ_FORCE_INF:
                reading[2] = np.inf
            held[:] = reading
        fe_valid = math.isfinite(reading.sum())
        if fe_valid:
            w_s, fsat = ft.step(reading, r_s)
            # to the task frame, about the tcp
            np.matmul(wrench_adjoint(R_TB @ r_s, R_TB @ (p_s - p)), w_s, out=fe_t)
            np.matmul(R6_BT, fe_t, out=fe_b)  # the fed-forward wrench keeps its last valid value
        else:
            fe_t[:] = np.nan
            fsat = 0
        if k % m_ctrl == 0:
            i = k // m_ctrl
            np.matmul(R_TB, p - origin, out=x[:3])
            x[3:] = orientation_error(R_TB @ r_tool, EYE3)
            np.matmul(jac, qd, out=tw)
            np.matmul(R6_TB, tw, out=v)
            health[:] = stale | fsat | sat
            ctrl.step(x, v, fe_t, xd_all[i], vd_all[i], ad_all[i], fd_all[i], health)
            acc_t[:] = out.acc_ref
            if inject is not None:
                acc_t += inject[i]
            _record_controller(rec_ctrl[i], x, v, out, state, acc_t, signals)
            if position:
                # the compliant reference through IK (two Newton steps from the last
                # solution) and the joint rates of its velocity
                np.matmul(R_BT, out.x_ref[:3], out=p_ref)
                p_ref += origin
                r_ref = R_BT @ Rotation.from_rotvec(out.x_ref[3:]).as_matrix()
                q_cmd, _ = am_.inverse_kinematics(amod, d_ik, p_ref, r_ref, q_cmd, iters=2)
                jac_site(m, d_ik, j_ik[:3], j_ik[3:], tcp)
                qd_cmd = np.linalg.solve(j_ik, R6_BT @ out.v_ref)
        mj.mj_jacDot(m, data, jdot[:3], jdot[3:], p, tool_body)
        if position:
            # computed-torque PID on the joints
            np.subtract(q_cmd, qpos, out=e)
            e_int += e * dt
            mj.mj_mulM(m, data, servo_tau, kp * e + kd * (qd_cmd - qd) + ki * e_int)
            np.add(servo_tau, qfrc_bias, out=tau)
        else:
            # operational space: tau = J^T (Lambda (a - Jdot qdot) + fe) + b
            np.matmul(R6_BT, acc_t, out=a_b)
            mj.mj_solveM(m, data, minv_jt_t, jac)  # M^-1 J^T, from MuJoCo's factor of M
            np.matmul(jac, minv_jt_t.T, out=lam_inv)
            if mj.mju_cholFactor(lam_inv, MIN_PIVOT) < 6:
                raise SimulationError(
                    f"arm run stopped at t={k * dt:.4f} s: the tcp Jacobian is singular "
                    "(the arm is at a singularity)"
                )
            a_b -= jdot @ qd
            mj.mju_cholSolve(lam_y, lam_inv, a_b)  # Lambda (a - Jdot qdot)
            lam_y += fe_b
            np.matmul(jac.T, lam_y, out=tau)
            tau += qfrc_bias
            if nv > 6 and arm.posture_gain > 0.0:  # null space: only a redundant arm has one
                mj.mj_fullM(m, data, mass)
                jbar = minv_jt_t.T @ np.linalg.inv(jac @ minv_jt_t.T)
                posture = mass @ (arm.posture_gain * (q_post - qpos)
                                  - 2.0 * math.sqrt(arm.posture_gain) * qd)  # fmt: skip
                tau += (np.eye(nv) - jac.T @ jbar.T) @ posture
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
            tip_acc = row[S_TIP_ACC]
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
            row[S_Q] = qpos[:6]
            row[S_TAU] = clipped[:6]
        if penetration > run.penetration_limit:
            raise SimulationError(
                f"arm run stopped at t={k * dt:.4f} s: the penetration exceeded "
                f"{run.penetration_limit * 1e3:g} mm"
            )
    wall = clock() - t0
    # the base-frame columns to the task frame; the controller's columns and the
    # references from the controller step each recorded tick belongs to
    rec[:, S_TIP] -= origin
    for s in (S_TIP, S_FE, S_TIP_A, S_TIP_ALPHA):
        rec[:, s] = rec[:, s] @ R_BT  # each row r: R_BT^T r
    ci = ticks // m_ctrl
    rec[:, CTRL_REC] = rec_ctrl[ci][:, CTRL_REC]
    rec[:, COL["t"]] = ticks * dt
    rec[:, S_XD] = xd_all[ci, :3]
    rec[:, COL["fd"]] = fd_all[ci, 2]
    return rec, wall, t_mj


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


def _result(rec, run, wall, payload, amod, law) -> SimulationResult:
    units = {}
    sig = {}
    for name, col in COL.items():
        if name.startswith("sig"):  # the law's signals, by their names
            j, ax = int(name[3]), name.split("_", 1)[1]
            if j < len(law.signals):
                own = f"{law.signals[j]}_{ax}"
                sig[own] = rec[:, col]
                units[own] = axis_unit(law.units.get(law.signals[j], ""), ax in "xyz")
            continue
        sig[name] = rec[:, col]
        if name == "t":
            u = "s"
        elif name.startswith(("tip_v",)):
            u = "m/s"
        elif name.startswith("tip_alpha"):
            u = "rad/s^2"
        elif name.startswith("tip_a"):
            u = "m/s^2"
        elif name.startswith(("rot_", "q_")):
            u = "rad"
        elif name.startswith(("fe", "fd")):
            u = "N m" if name.endswith(("_rx", "_ry", "_rz")) else "N"
        elif name.startswith("tau_"):
            u = "N m"
        elif name.startswith("acc_ref"):
            u = "rad/s^2" if name.endswith(("_rx", "_ry", "_rz")) else "m/s^2"
        elif name.startswith("fault"):
            u = "1"
        else:
            u = "rad" if name.endswith(("_rx", "_ry", "_rz")) else "m"
        units[name] = u
    sig["surface_z"] = am_.surface_height(run.surface, sig["tip_x"])
    units["surface_z"] = "m"
    meta = {
        "plant": "arm",
        "interface": run.arm.interface,
        "plant_dt": run.rates.plant_dt,
        "inner_dt": run.rates.inner_dt,
        "controller_dt": run.rates.controller_dt,
        "Ke": run.surface.stiffness,
        "solref": list(amod.solref),
        "seed": run.seed,
        "wall_time_s": wall,
    }
    if payload is not None:
        meta.update(payload_mass_kg=payload.mass, payload_com_m=payload.com.tolist(),
                    ft_bias=payload.bias.tolist())  # fmt: skip
    result = SimulationResult(sig, units, meta)
    warn_if_unstable(result.contact_status, "arm run")  # never silent
    return result

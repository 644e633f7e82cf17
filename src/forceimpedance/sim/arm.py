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
  with ``Lambda = (J M^-1 J^T)^-1`` from MuJoCo's mass matrix and the tcp Jacobian, ``b``
  gravity and Coriolis, ``fe`` the compensated F/T wrench (cancelling the contact force
  the controller already accounts for), ``N`` the dynamically consistent null-space
  projector (zero on the 6-joint Jaco: the task uses every joint).
* ``"position"``: the controller's compliant reference ``x_ref, v_ref`` (Fig. 2's
  ``xd + x_delta + u``) through inverse kinematics (two Newton steps per controller sample
  from the last solution) to a joint position servo, computed-torque PID at 1 kHz:
  ``tau = M (wn^2 e + 2 zeta wn de + wi wn^2 int e) + b`` with ``wi = servo_integral wn``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers import build_controller
from forceimpedance.controllers.gains import DEFAULT_ALPHA, PAPER_KF, Impedance, StiffnessAdaptation
from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels.controller import F_ACT_SAT, F_STALE
from forceimpedance.kernels.faults import INJ_FORCE_DROPOUT, INJ_FORCE_INF, INJ_FORCE_NAN
from forceimpedance.plants.arm import model as am_
from forceimpedance.plants.arm.ft import FTPreprocessor, identify_payload
from forceimpedance.plants.arm.params import ArmParams
from forceimpedance.plants.rcid.surface import Surface
from forceimpedance.sim.contact_status import warn_if_unstable
from forceimpedance.sim.faults import INJ_POSITION_NAN, injection
from forceimpedance.sim.onedof import check_sensor_range
from forceimpedance.sim.rates import MAX_ARM_PLANT_STEPS, Rates
from forceimpedance.sim.rcid import RCIDTask
from forceimpedance.sim.result import SimulationResult
from forceimpedance.spatial import orientation_error, wrench_adjoint

R_BT = am_.R_BASE_TASK
AXES = ("x", "y", "z", "rx", "ry", "rz")


@strict_kwargs
@dataclass(frozen=True)
class ArmRun:
    """Everything an arm run needs (a scenario with ``plant = "arm"``, built).

    Parameters
    ----------
    task : RCIDTask
        References and limits in the task frame (``z_tip_home`` is not used).
    surface : Surface
        The surface (stiffness [N/m], z0, incline, hump); no edge, no friction.
    free, contact : Impedance
        Free-space and contact dynamics, 6 axes.
    KF : float or tuple
        Force-loop integral gain [1/s].
    alpha : float or tuple
        Pull limit factor [-].
    rates : Rates
        MuJoCo step, inner-loop and controller periods [s].
    arm : ArmParams
        The arm, tool, sensor and interface.
    seed : int
        Seed of the sensor noise.
    penetration_limit : float
        Penetration beyond which the run stops as diverged [m].
    controller : str
        A name of :data:`forceimpedance.controllers.CONTROLLERS`.
    faults : tuple of Fault
        Injected F/T faults (force_nan, force_inf, force_dropout).
    adaptation : StiffnessAdaptation, optional
        The adaptive controller's estimate and schedule (default: its defaults).
    """

    task: RCIDTask
    surface: Surface
    free: Impedance
    contact: Impedance
    KF: tuple | float = PAPER_KF
    alpha: float = DEFAULT_ALPHA
    rates: Rates = Rates(plant_dt=5e-4)
    arm: ArmParams = ArmParams()
    seed: int = 0
    penetration_limit: float = 5e-3
    controller: str = "force_impedance"
    faults: tuple = ()
    adaptation: StiffnessAdaptation | None = None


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
    *(f"x_ref_{a}" for a in AXES), *(f"x_delta_{a}" for a in AXES),
    *(f"u_push_{a}" for a in AXES), *(f"u_pull_{a}" for a in AXES),
    *(f"q_{i}" for i in range(6)), *(f"tau_{i}" for i in range(6)),
    "tip_ax", "tip_ay", "tip_az", "tip_alphax", "tip_alphay", "tip_alphaz",
)  # fmt: skip
COL = {name: i for i, name in enumerate(REC)}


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
        Non-finite state or penetration beyond ``penetration_limit``.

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
    mj = am_._mujoco()
    if isinstance(rec_every, bool) or not isinstance(rec_every, int) or rec_every < 1:
        raise ParameterError(f"rec_every must be an integer >= 1, got {rec_every!r}")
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
    ctrl = build_controller(run.controller, rates.controller_dt, run.free, run.contact,
                            KF=run.KF, alpha=run.alpha, force_axes=normal_only,
                            adaptation=run.adaptation)  # fmt: skip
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
    q0, res = am_.inverse_kinematics(amod, data, start, R_BT, am_.Q_GUESS)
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
    nv = m.nv
    mass = np.zeros((nv, nv))
    jac = np.zeros((6, nv))
    jdot = np.zeros((6, nv))
    minv_jt_t = np.zeros((6, nv))
    servo_tau = np.zeros(nv)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    limited = m.actuator_ctrllimited.astype(bool)
    origin = amod.origin
    tcp, fts, tool_body = amod.tcp, amod.ft_site, amod.tool_body
    eye6 = np.eye(6)
    position = arm.interface == "position"
    wn, zeta = arm.servo_bandwidth, arm.servo_damping
    kp, kd, ki = wn * wn, 2.0 * zeta * wn, arm.servo_integral * wn**3
    q_cmd, qd_cmd, e_int = q0.copy(), np.zeros(nv), np.zeros(nv)
    d_ik = mj.MjData(m)
    q_post = q0.copy()

    n_rec = (n_inner + rec_every - 1) // rec_every
    rec = np.zeros((n_rec, len(REC)))
    acc_t = np.zeros(6)
    fe_t = np.zeros(6)
    fe_b = np.zeros(6)
    health = np.zeros(6)
    last_reading = np.array(data.sensordata[:6]) + bias
    sat = 0
    t_mj = 0.0
    x = np.zeros(6)
    v = np.zeros(6)
    out = ctrl.output
    t0 = time.perf_counter()
    for k in range(n_inner):
        t_a = time.perf_counter()
        mj.mj_step1(m, data)
        t_mj += time.perf_counter() - t_a
        p = data.site_xpos[tcp]
        r_tool = data.site_xmat[tcp].reshape(3, 3)
        mj.mj_jacSite(m, data, jac[:3], jac[3:], tcp)
        qd = data.qvel.copy()
        tw = jac @ qd
        # F/T sample (the previous step's acceleration-stage reading), faults, preprocessing
        code = inj[k]
        stale = 0
        if code & INJ_FORCE_DROPOUT:
            reading = last_reading
            stale = F_STALE
        else:
            reading = data.sensordata[:6] + bias + noise[k]
            if code & INJ_FORCE_NAN:
                reading = reading * np.nan
            elif code & INJ_FORCE_INF:
                reading = np.where(np.arange(6) == 2, np.inf, reading)
            last_reading = reading
        r_s = data.site_xmat[fts].reshape(3, 3)
        if math.isfinite(reading.sum()):
            w_s, fsat = ft.step(reading, r_s)
            # to the task frame, about the tcp
            ad_ = wrench_adjoint(R_BT.T @ r_s, R_BT.T @ (data.site_xpos[fts] - p))
            fe_t[:] = ad_ @ w_s
        else:
            fe_t[:] = np.nan
            fsat = 0
        if k % m_ctrl == 0:
            i = k // m_ctrl
            x[:3] = R_BT.T @ (p - origin)
            x[3:] = orientation_error(R_BT.T @ r_tool, eye6[:3, :3])
            v[:3] = R_BT.T @ tw[:3]
            v[3:] = R_BT.T @ tw[3:]
            health[:] = stale | fsat | sat
            ctrl.step(x, v, fe_t, xd_all[i], vd_all[i], ad_all[i], fd_all[i], health)
            acc_t[:] = out.acc_ref
            if inject is not None:
                acc_t += inject[i]
            if position:
                p_ref = origin + R_BT @ out.x_ref[:3]
                r_ref = R_BT @ Rotation.from_rotvec(out.x_ref[3:]).as_matrix()
                q_cmd, _ = am_.inverse_kinematics(amod, d_ik, p_ref, r_ref, q_cmd, iters=2)
                j_ik = am_.tcp_jacobian(amod, d_ik)
                v_ref_b = np.r_[R_BT @ out.v_ref[:3], R_BT @ out.v_ref[3:]]
                qd_cmd = np.linalg.solve(j_ik, v_ref_b)
        mj.mj_jacDot(m, data, jdot[:3], jdot[3:], p, tool_body)
        if position:
            e = q_cmd - data.qpos
            e_int += e * rates.inner_dt
            mj.mj_mulM(m, data, servo_tau, kp * e + kd * (qd_cmd - qd) + ki * e_int)
            tau = servo_tau + data.qfrc_bias
        else:
            a_b = np.r_[R_BT @ acc_t[:3], R_BT @ acc_t[3:]]
            if math.isfinite(fe_t.sum()):
                fe_b[:3] = R_BT @ fe_t[:3]
                fe_b[3:] = R_BT @ fe_t[3:]
            mj.mj_solveM(m, data, minv_jt_t, jac)  # M^-1 J^T, from MuJoCo's factor of M
            minv_jt = minv_jt_t.T
            lam = np.linalg.inv(jac @ minv_jt)
            tau = jac.T @ (lam @ (a_b - jdot @ qd) + fe_b) + data.qfrc_bias
            if nv > 6 and arm.posture_gain > 0.0:  # null space: only a redundant arm has one
                mj.mj_fullM(m, data, mass)
                jbar = minv_jt @ lam
                posture = mass @ (arm.posture_gain * (q_post - data.qpos)
                                  - 2.0 * math.sqrt(arm.posture_gain) * qd)  # fmt: skip
                tau += (np.eye(nv) - jac.T @ jbar.T) @ posture
        clipped = np.where(limited, np.clip(tau, lo, hi), tau)
        sat = F_ACT_SAT if np.any(clipped != tau) else 0
        data.ctrl[:] = clipped
        t_a = time.perf_counter()
        mj.mj_step2(m, data)
        tip_acc = jac @ data.qacc + jdot @ qd  # at the tick's start state, base frame
        for _ in range(m_plant - 1):
            mj.mj_step(m, data)
        t_mj += time.perf_counter() - t_a
        if data.warning.number.any():  # MuJoCo reset or ignored something: stop here
            am_.check_warnings(data, f"arm run stopped at t={k * rates.inner_dt:.4f} s")
        if not math.isfinite(data.qpos.sum()):
            raise SimulationError(f"arm run stopped at t={k * rates.inner_dt:.4f} s: the plant "
                                  "state became non-finite")  # fmt: skip
        if k % rec_every == 0:
            _record(rec[k // rec_every], k * rates.inner_dt, data, amod, run, x, v, fe_t, out,
                    ctrl.state_array, acc_t, tip_acc,
                    xd_all[k // m_ctrl], fd_all[k // m_ctrl, 2], tau=clipped)  # fmt: skip
        # MuJoCo's deepest contact (negative distance), the divergence check
        if data.nefc and -float(data.efc_pos.min()) > run.penetration_limit:
            raise SimulationError(
                f"arm run stopped at t={k * rates.inner_dt:.4f} s: the penetration exceeded "
                f"{run.penetration_limit * 1e3:g} mm"
            )
    wall = time.perf_counter() - t0
    if timer is not None:
        timer.mujoco += t_mj
    return _result(rec, run, wall, payload, amod)


def _record(row, t, data, amod, run, x, v, fe_t, out, state, acc, tip_acc, xd, fd,
            tau) -> None:  # fmt: skip
    p = data.site_xpos[amod.tcp]
    tip = R_BT.T @ (p - amod.origin)
    row[COL["t"]] = t
    row[COL["tip_x"] : COL["tip_z"] + 1] = tip
    row[COL["tip_vx"] : COL["tip_vz"] + 1] = v[:3]
    row[COL["rot_x"] : COL["rot_z"] + 1] = x[3:]
    # true contact force of the tool on the surface, task frame: normal force along the
    # outward surface normal's opposite
    f = np.zeros(3)
    for i in range(data.ncon):
        c = data.contact[i]
        n = np.array(c.frame[:3])
        if n[2] < 0.0:
            n = -n
        f -= data.efc_force[c.efc_address] * n
    row[COL["fe_x"] : COL["fe_z"] + 1] = R_BT.T @ f
    row[COL["xd_x"] : COL["xd_z"] + 1] = xd[:3]
    row[COL["fd"]] = fd
    row[COL["penetration"]] = -float(data.efc_pos.min()) if data.nefc else 0.0
    row[COL["fault_z"]] = out.fault[2]
    bits = 0
    for f in out.fault:
        bits |= int(f)
    row[COL["fault_any"]] = bits
    base = COL["fe_meas_x"]
    row[base : base + 6] = fe_t if math.isfinite(fe_t.sum()) else 0.0
    row[COL["acc_ref_x"] : COL["acc_ref_x"] + 6] = acc
    row[COL["x_ref_x"] : COL["x_ref_x"] + 6] = out.x_ref
    row[COL["tip_ax"] : COL["tip_ax"] + 3] = R_BT.T @ tip_acc[:3]
    row[COL["tip_alphax"] : COL["tip_alphax"] + 3] = R_BT.T @ tip_acc[3:]
    for name in ("x_delta", "u_push", "u_pull"):
        b = COL[f"{name}_x"]
        row[b : b + 6] = state[name]
    row[COL["q_0"] : COL["q_5"] + 1] = data.qpos[:6]
    row[COL["tau_0"] : COL["tau_5"] + 1] = tau[:6]


def _result(rec, run, wall, payload, amod) -> SimulationResult:
    units = {}
    sig = {}
    for name, col in COL.items():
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

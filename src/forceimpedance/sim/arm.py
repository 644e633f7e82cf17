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
the ticks at the end (``forceimpedance.sim._arm_loop``; ``tests/test_arm_loop.py`` holds it
against a plain reference loop). This module holds the run's description (:class:`ArmRun`),
the F/T identification, the run's preparation for the loop and its result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.gains import Impedance
from forceimpedance.controllers.law_config import LawConfig
from forceimpedance.errors import ParameterError
from forceimpedance.plants.arm import model as am_
from forceimpedance.plants.arm.ft import FTPreprocessor, identify_payload
from forceimpedance.plants.arm.params import ArmParams
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.sim._arm_loop import (  # noqa: F401 - importable from here as before
    AXES,
    COL,
    R_BT,
    REC,
    _loop,
    _Setup,
    layout,
)
from forceimpedance.sim.contact_status import warn_if_unstable
from forceimpedance.sim.faults import INJ_POSITION_NAN, injection
from forceimpedance.sim.onedof import check_sensor_range
from forceimpedance.sim.rates import MAX_ARM_PLANT_STEPS, Rates
from forceimpedance.sim.rcid import RCIDTask, axis_unit
from forceimpedance.sim.result import SimulationResult
from forceimpedance.sim.runner import checked_inject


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
    compiled : bool
        Run the torque interface's loop compiled (:func:`simulate_arm`'s ``compiled``;
        a scenario's ``loop = "compiled"``).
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
    compiled: bool = False

    plant: ClassVar[str] = "arm"

    def simulate(self, rec_every: int = 1, inject: np.ndarray | None = None) -> SimulationResult:
        """Simulate the run (:func:`simulate_arm`; :class:`~forceimpedance.sim.runner.Run`).

        Parameters
        ----------
        rec_every : int
            Record every ``rec_every``-th inner-loop tick.
        inject : np.ndarray, optional
            Added to the controller's task acceleration reference, one row of 6 per
            controller step [m/s^2, rad/s^2].

        Returns
        -------
        SimulationResult
        """
        return simulate_arm(self, inject=inject, rec_every=rec_every, compiled=self.compiled)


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
        # the last three (wrist) joints turned about the start: the tool's up direction
        # sweeps the sphere (joints 4-6 of the Jaco, 5-7 of the FR3)
        q = lifted.copy()
        if i:
            q[-3:] += 0.9 * np.array([math.cos(2.4 * i), math.sin(2.4 * i), math.cos(1.3 * i)])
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


class _Timer:
    """Wall time spent in MuJoCo's calls vs the rest (the benchmark's split)."""

    def __init__(self):
        self.mujoco = 0.0


@strict_kwargs
def simulate_arm(run: ArmRun, inject: np.ndarray | None = None, rec_every: int = 1,
                 timer: _Timer | None = None,
                 compiled: bool = False) -> SimulationResult:  # fmt: skip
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
    compiled : bool
        Run the torque interface's loop compiled (:mod:`forceimpedance.sim._arm_loop_compiled`:
        one numba kernel calling MuJoCo's C functions; every signal within 1e-10 of its
        range of the Python loop's, measured 6e-11 over arm_case1; its loop 16 times
        faster there); needs numba. Default: the Python loop.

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
        a tcp Jacobian without full rank (the arm at a singularity); compiled, an
        orientation error beyond 2.94 rad (the Python loop takes it).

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
        return _simulate(run, inject, rec_every, timer, compiled)


def _simulate(run: ArmRun, inject, rec_every: int, timer, compiled: bool = False
              ) -> SimulationResult:  # fmt: skip
    if isinstance(rec_every, bool) or not isinstance(rec_every, int) or rec_every < 1:
        raise ParameterError(f"rec_every must be an integer >= 1, got {rec_every!r}")
    if not isinstance(compiled, bool):
        raise ParameterError(f"compiled must be True or False, got {compiled!r}")
    if compiled:
        from forceimpedance.sim import _arm_loop_compiled

        loop = _arm_loop_compiled.checked_loop(run)
    else:
        loop = _loop
    setup = _prepare(run, inject)
    rec, wall, t_mj = loop(setup, rec_every)
    if timer is not None:
        timer.mujoco += t_mj
    return _result(rec, run, wall, setup.payload, setup.amod, setup.ctrl.law)


def arm_controller(run: ArmRun, n_steps: int | None = None) -> tuple:
    """The controller and the references of an arm run, for any robot: the arm plant's
    (:func:`simulate_arm`) and the robot loop's (:func:`forceimpedance.robots.loop.run_task`,
    on a real robot too).

    Parameters
    ----------
    run : ArmRun
        The run (an arm scenario, built).
    n_steps : int, optional
        Controller steps (default: those of ``run.task.duration``).

    Returns
    -------
    controller : Controller
        The run's law at ``run.rates.controller_dt``, 6 task axes (the baselines control the
        normal force only), told the F/T noise.
    references : tuple of np.ndarray
        ``xd, vd, ad, fd``, one row of 6 per controller step, task frame [m, rad, N, N m].

    Raises
    ------
    ParameterError
        A negative force limit, gains that are not 6-axis.
    """
    rates, task = run.rates, run.task
    if n_steps is None:
        n_inner = int(round(task.duration / rates.inner_dt))
        m_ctrl = rates.inner_per_controller
        n_steps = (n_inner + m_ctrl - 1) // m_ctrl
    xd, vd, ad, fd = _references(task, np.arange(n_steps) * rates.controller_dt)
    # the baselines control the normal force only (as on the RCID)
    normal_only = (False, False, True, False, False, False)
    noise = {"force_noise": run.arm.ft_noise} if run.arm.ft_noise > 0.0 else {}
    ctrl = run.law.build(rates.controller_dt, run.free, run.contact,
                         {"force_axes": normal_only, **noise})  # fmt: skip
    if ctrl.n_axes != 6:
        raise ParameterError(f"the arm needs 6-axis gains, got {ctrl.n_axes}")
    if ctrl.setpoint:
        fd[:, :2] = 0.0
    else:
        fd[:, :2] = task.fd_tangential
        fd[:, 3:] = task.fd_torque
    return ctrl, (xd, vd, ad, fd)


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
    ctrl, (xd_all, vd_all, ad_all, fd_all) = arm_controller(run, n_ctrl)
    if inject is not None:
        inject = checked_inject(inject, n_ctrl)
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


def _result(rec, run, wall, payload, amod, law) -> SimulationResult:
    units = {}
    sig = {}
    for name, col in layout(amod.robot.n_joints).col.items():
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

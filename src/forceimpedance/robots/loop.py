"""The controller's loop on a robot: one read and one write per robot period, whatever the
robot (:mod:`forceimpedance.robots.protocol`).

Each period: the state (a missed one: the safety layer holds the last command); the wrench
to the task frame about the tcp (a raw F/T reading through the preprocessor: tool
compensation, low-pass, saturation bit); the safety layer's state guards; at a controller
step the law, on the tcp's pose and twist in the task frame; the interface layer for the
command the robot takes:

* ``torque``: operational-space control, ``tau = J^T (Lambda (a - Jdot qdot) + fe) + b +
  N^T tau_posture`` with ``Lambda = (J M^-1 J^T)^-1`` from the robot's dynamics (the
  formulas of :mod:`forceimpedance.sim.arm`; the null-space posture term on a redundant
  arm);
* ``joint_position``: the compliant reference ``x_ref, v_ref`` through inverse
  kinematics (two Newton steps per controller step from the last solution) and the joint
  rates of its velocity, for the robot's own joint servo;
* ``cartesian_pose``: the compliant reference as the tcp pose and twist in the base frame;

then the safety layer's command guards (:mod:`forceimpedance.robots.safety`) and the write.
A stop (a guard, or the task's ``stops``) keeps the law from running; at a restart the
controller is reset and its reference ramps from where the tool is to the task's reference
(``restart_ramp``), so that neither end of a pressing task kicks.

On the MuJoCo arm with the safety layer off, the loop gives the arm plant's numbers
(:func:`forceimpedance.sim.arm.simulate_arm`) to rounding: ``tests/test_robot_loop.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance.controllers.registry import MAX_SIGNALS
from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels.controller import F_ACT_SAT, F_STALE
from forceimpedance.robots.protocol import H_ROBOT_ERROR, H_STATE_MISSED, H_WRENCH_STALE
from forceimpedance.robots.safety import G_TORQUE_MAX, GUARDS, SafetyConfig, SafetyLayer
from forceimpedance.sim.contact_status import warn_if_unstable
from forceimpedance.sim.rcid import axis_unit
from forceimpedance.sim.result import SimulationResult
from forceimpedance.spatial import orientation_error, wrench_adjoint

AXES = ("x", "y", "z", "rx", "ry", "rz")
EYE3 = np.eye(3)
MIN_PIVOT = 1e-15  # smallest pivot of J M^-1 J^T's Cholesky factor counted as full rank
#: The stop reason of a task's own stop (a Stop), the one a restart ends.
TASK_STOP = "the task's stop"


@dataclass(frozen=True)
class Stop:
    """A stop of the task and its restart.

    Parameters
    ----------
    at : float
        When the task stops [s] (the law stops; the robot goes to its hold).
    restart : float
        When it restarts [s] (inf: never), > ``at``.
    ramp : float
        A torque robot's restart: the reference's ramp from where the tool is to the
        task's reference [s], > 0 (a position robot held its command: no ramp).
    """

    at: float
    restart: float = math.inf
    ramp: float = 0.3

    def __post_init__(self):
        if not (math.isfinite(self.at) and self.at >= 0.0):
            raise ParameterError(f"stop.at must be finite and >= 0 s, got {self.at!r}")
        if not self.restart > self.at:
            raise ParameterError(f"stop.restart must be > stop.at ({self.at:g} s), got "
                                 f"{self.restart!r}")  # fmt: skip
        if not (self.ramp > 0.0 and math.isfinite(self.ramp)):
            raise ParameterError(f"stop.ramp must be finite and > 0 s, got {self.ramp!r}")


def run_task(backend, controller, references, *, task_frame, ft=None, posture=None,
             posture_gain: float = 0.0, safety: SafetyConfig | None = None, stops=(),
             inject_torque=None, rec_every: int = 1, periods: int | None = None):  # fmt: skip
    """Run a controller on a robot (module docstring).

    Parameters
    ----------
    backend : RobotBackend
        The robot.
    controller : Controller
        The law, 6 axes, its period a whole multiple of the robot's.
    references : tuple of np.ndarray
        ``xd, vd, ad, fd``: one row of 6 per controller step, task frame [m, rad, N, N m].
    task_frame : tuple
        The task frame's origin in the base frame [m] and ``R_base_task``.
    ft : FTPreprocessor, optional
        For a robot that gives raw F/T readings (``wrench_frame = "sensor"``).
    posture : np.ndarray, optional
        The null-space posture [rad] (redundant torque-controlled arms; default: the
        first state's).
    posture_gain : float
        Its stiffness per unit inertia [1/s^2], >= 0 (0: none).
    safety : SafetyConfig, optional
        The safety layer (default: on, the robot's limits).
    stops : tuple of Stop
        The task's stops and restarts.
    inject_torque : np.ndarray, optional
        Added to the law's torque command before the safety layer, one row per period
        [N m] (a fault: a command over the rate limit).
    rec_every : int
        Record every ``rec_every``-th period, >= 1.
    periods : int, optional
        Robot periods to run (default: the controller steps' span, or the simulated
        robot's prepared length).

    Returns
    -------
    SimulationResult
        Task-frame signals (as the arm plant's): ``tip_*``, ``tip_v*``, ``rot_*``,
        ``fe_meas_*``, ``fe_*`` and ``penetration`` (when the robot knows the true contact:
        a simulated one), ``xd_*``, ``fd``, ``acc_ref_*``, ``x_ref_*``, the law's signals,
        ``q_*``, ``tau_*`` (the torque command, or the torques a position robot reports),
        ``cmd_*`` (a position robot's command: joint positions or the tcp pose), ``health``,
        ``fault_z``, ``fault_any`` and ``guard`` (the safety layer's bits, per period);
        ``meta["events"]`` lists (time, guard, what) and ``meta["stop_reason"]`` the last
        stop's cause.

    Raises
    ------
    ParameterError
        Inconsistent periods or references.
    SimulationError
        The robot or the simulation stopped (a singular Jacobian on a torque robot).
    """
    loop = _Loop(
        backend,
        controller,
        references,
        task_frame,
        ft,
        posture,
        posture_gain,
        safety if safety is not None else SafetyConfig(),
        stops,
        inject_torque,
    )
    return loop.run(rec_every, periods)


class _Loop:
    def __init__(self, backend, ctrl, references, task_frame, ft, posture, posture_gain,
                 safety, stops, inject):  # fmt: skip
        self.backend, self.ctrl, self.ft = backend, ctrl, ft
        if ctrl.n_axes != 6:
            raise ParameterError(f"a robot's controller needs 6 axes, got {ctrl.n_axes}")
        ratio = ctrl.period / backend.period
        self.m_ctrl = int(round(ratio))
        if self.m_ctrl < 1 or abs(ratio - self.m_ctrl) > 1e-9 * ratio:
            raise ParameterError(f"the controller's period ({ctrl.period:g} s) must be a whole "
                                 f"multiple of the robot's ({backend.period:g} s)")  # fmt: skip
        self.xd, self.vd, self.ad, self.fd = (np.asarray(r, float) for r in references)
        if (
            not self.xd.shape == self.vd.shape == self.ad.shape == self.fd.shape
            or self.xd.ndim != 2
            or self.xd.shape[1] != 6
        ):
            raise ParameterError("references must be four arrays of shape (n_steps, 6)")
        origin, r_bt = task_frame
        self.origin = np.asarray(origin, float)
        self.r_bt = np.asarray(r_bt, float)
        self.r_tb = np.ascontiguousarray(self.r_bt.T)
        self.r6_bt = np.kron(np.eye(2), self.r_bt)
        self.r6_tb = np.ascontiguousarray(self.r6_bt.T)
        self.posture, self.posture_gain = posture, float(posture_gain)
        if not (self.posture_gain >= 0.0 and math.isfinite(self.posture_gain)):
            raise ParameterError(f"posture_gain must be finite and >= 0 1/s^2, got "
                                 f"{posture_gain!r}")  # fmt: skip
        if not isinstance(safety, SafetyConfig):
            raise ParameterError(f"safety must be a SafetyConfig, got {safety!r}")
        self.safety_config = safety
        self.stops = tuple(sorted(stops, key=lambda s: s.at))
        for s in self.stops:
            if not isinstance(s, Stop):
                raise ParameterError(f"stops must hold Stop objects, got {s!r}")
        self.inject = inject

    # -- the run -------------------------------------------------------------------------------
    def run(self, rec_every: int, periods: int | None) -> SimulationResult:
        if isinstance(rec_every, bool) or not isinstance(rec_every, int) or rec_every < 1:
            raise ParameterError(f"rec_every must be an integer >= 1, got {rec_every!r}")
        be, ctrl = self.backend, self.ctrl
        n_ctrl = self.xd.shape[0]
        n = periods if periods is not None else getattr(be, "ticks", n_ctrl * self.m_ctrl)
        n = min(n, n_ctrl * self.m_ctrl)
        nj = be.n_joints
        if self.inject is not None:
            self.inject = np.asarray(self.inject, float)
            if self.inject.shape != (n, nj):
                raise ParameterError(f"inject_torque must have shape ({n}, {nj}), got "
                                     f"{self.inject.shape}")  # fmt: skip
        rec = _Record(n, rec_every, nj, ctrl.law.signals, be.command)
        state = be.connect()
        try:
            return self._ticks(be, state, n, rec)
        finally:
            be.close()

    def _ticks(self, be, state, n: int, rec: _Record) -> SimulationResult:
        nj = be.n_joints
        if self.posture is None:
            self.posture = state.q.copy()
        start = _hold(be, state)
        self.guard = SafetyLayer(self.safety_config, be, start)
        self.fe_t, self.fe_b = np.zeros(6), np.zeros(6)
        self.x, self.v, self.health = np.zeros(6), np.zeros(6), np.zeros(6)
        self.acc = np.zeros(6)
        self.out = self.ctrl.output
        self.q_cmd, self.qd_cmd = state.q.copy(), np.zeros(nj)
        self.offset, self.ramp_from, self.ramp = np.zeros(6), -1.0, 1.0
        self.sat = 0
        pending = list(self.stops)
        truth = hasattr(be, "contact_force")
        i = -1
        t = state.t
        for k in range(n):
            if k:
                state = be.read()
            # a lost state repeats the last one: its period's time is one period on
            t = t + be.period if state.health & H_STATE_MISSED and k else state.t
            if state.health & H_ROBOT_ERROR and not self.guard.stopped:
                self.guard.stop(t, "the robot reported an error", state)
            if state.health & H_STATE_MISSED:
                cmd, gbits = self.guard.missed_state(t)
                be.write(cmd)
                rec.row(k, t, self, state, cmd, gbits, 0, None, truth and be)
                continue
            valid, ft_health, force = self._wrench(state)
            gbits = self.guard.check_state(state, force)
            if pending:  # the task's own stop and restart
                s = pending[0]
                if t >= s.restart and k % self.m_ctrl == 0:  # at a controller step
                    if self.guard.stopped and self.guard.stop_reason == TASK_STOP:
                        self._restart(state, k // self.m_ctrl, s.ramp)
                    pending.pop(0)
                elif t >= s.at and not self.guard.stopped:
                    self.guard.stop(t, TASK_STOP, state)
            law = None
            if not self.guard.stopped:
                if k % self.m_ctrl == 0:
                    i = k // self.m_ctrl
                    self._control(state, i, ft_health | self.sat)
                law = self._command(state, k)
            cmd, g2 = self.guard.command(state, law, gbits)
            self.sat = F_ACT_SAT if g2 & G_TORQUE_MAX else 0
            be.write(cmd)
            rec.row(k, t, self, state, cmd, g2, ft_health, max(i, 0), truth and be)
        return rec.result(self, be)

    def _restart(self, state, i: int, ramp: float) -> None:
        """End the task's stop without a kick. A torque robot went to its hold and
        unloaded: the law restarts from its reset state, its reference ramped (zero rate at
        both ends) from the tool's pose to the task's over ``ramp``. A position robot held
        the last command, so nothing moved: the law goes on from the state it stopped in."""
        self.guard.resume(state.t)
        if self.backend.command != "torque":
            return
        self.ramp = ramp
        self.ctrl.reset()
        self._pose(state)
        i = min(i, self.xd.shape[0] - 1)
        self.offset = self.x - self.xd[i]
        self.ramp_from = state.t

    # -- the stages --------------------------------------------------------------------------
    def _wrench(self, state) -> tuple[bool, int, float]:
        """The state's wrench into ``fe_t`` (task frame, tcp) and ``fe_b`` (base frame; its
        last valid value over an invalid sample); validity, health bits and the force's
        norm for the hard limit [N] (before the low-pass: the filter's delay, 0.8 ms at
        200 Hz, would hold a force over the limit a period longer)."""
        w = state.wrench
        stale = F_STALE if state.health & H_WRENCH_STALE else 0
        if not math.isfinite(float(w.sum())):
            self.fe_t[:] = np.nan
            return False, stale, math.nan
        if state.wrench_frame == "sensor":
            r_s = state.sensor_rotation
            if self.ft is None:
                raise ParameterError(f"robot {self.backend.name} gives raw F/T readings: "
                                     "run_task needs ft (an FTPreprocessor)")  # fmt: skip
            f = self.ft.compensate(w, r_s)[:3]
            force = math.sqrt(f @ f)
            w_s, fsat = self.ft.step(w, r_s)
            ad = wrench_adjoint(self.r_tb @ r_s, self.r_tb @ (state.sensor_position -
                                                                state.position))  # fmt: skip
            np.matmul(ad, w_s, out=self.fe_t)
        else:
            fsat = 0
            force = math.sqrt(w[:3] @ w[:3])
            np.matmul(self.r6_tb, w, out=self.fe_t)
        np.matmul(self.r6_bt, self.fe_t, out=self.fe_b)
        return True, stale | fsat, force

    def _pose(self, state) -> None:
        np.matmul(self.r_tb, state.position - self.origin, out=self.x[:3])
        self.x[3:] = orientation_error(self.r_tb @ state.rotation, EYE3)
        np.matmul(self.r6_tb, state.twist, out=self.v)

    def _control(self, state, i: int, health: int) -> None:
        self._pose(state)
        self.health[:] = health
        xd, vd = self.xd[i], self.vd[i]
        ad = self.ad[i]
        if self.ramp_from >= 0.0:  # the restart's offset, faded out by 1 - (3 s^2 - 2 s^3)
            s, T = (state.t - self.ramp_from) / self.ramp, self.ramp
            if s < 1.0:
                xd = xd + (1.0 - s * s * (3.0 - 2.0 * s)) * self.offset
                vd = vd - 6.0 * s * (1.0 - s) / T * self.offset
                ad = ad - 6.0 * (1.0 - 2.0 * s) / (T * T) * self.offset
            else:
                self.ramp_from = -1.0
        self.ctrl.step(self.x, self.v, self.fe_t, xd, vd, ad, self.fd[i], self.health)
        self.acc[:] = self.out.acc_ref

    def _command(self, state, k: int) -> np.ndarray:
        kind = self.backend.command
        if kind == "torque":
            tau = self._operational_space(state, k)
            if self.inject is not None:
                tau = tau + self.inject[k]
            return tau
        out = self.out
        p_ref = self.r_bt @ out.x_ref[:3] + self.origin
        r_ref = self.r_bt @ Rotation.from_rotvec(out.x_ref[3:]).as_matrix()
        if kind == "joint_position":
            if k % self.m_ctrl == 0:
                kin = self.backend.kinematics()
                self.q_cmd = kin.inverse(p_ref, r_ref, self.q_cmd, 2)
                jac = kin.jacobian_at(self.q_cmd)
                v_b = self.r6_bt @ out.v_ref
                if jac.shape[1] == 6:
                    self.qd_cmd = np.linalg.solve(jac, v_b)
                else:  # a redundant arm: the least-norm joint rates, as the IK's steps
                    self.qd_cmd = jac.T @ np.linalg.solve(jac @ jac.T, v_b)
            return np.stack([self.q_cmd, self.qd_cmd])
        pose = np.concatenate([p_ref, Rotation.from_matrix(r_ref).as_rotvec()])
        return np.stack([pose, self.r6_bt @ out.v_ref])

    def _operational_space(self, state, k: int) -> np.ndarray:
        dyn = self.backend.dynamics()
        jac = dyn.jacobian()
        a_b = self.r6_bt @ self.acc
        minv_jt_t = dyn.solve_mass(jac)  # M^-1 J^T, transposed
        lam_inv = jac @ minv_jt_t.T
        try:
            chol = np.linalg.cholesky(lam_inv)
        except np.linalg.LinAlgError:
            chol = None
        if chol is None or np.min(np.diag(chol)) ** 2 < MIN_PIVOT:
            raise SimulationError(f"robot loop stopped at t={state.t:.4f} s: the tcp Jacobian "
                                  "is singular (the arm is at a singularity)")  # fmt: skip
        lam = np.linalg.inv(lam_inv)  # the task-space inertia Lambda
        a_b -= dyn.jdot_qdot()
        lam_y = lam @ a_b  # Lambda (a - Jdot qdot)
        lam_y += self.fe_b
        tau = jac.T @ lam_y + dyn.bias()
        nv, gain = self.backend.n_joints, self.posture_gain
        if nv > 6 and gain > 0.0:  # null space: only a redundant arm has one
            jbar = minv_jt_t.T @ lam
            post = dyn.mass() @ (gain * (self.posture - state.q) - 2.0 * math.sqrt(gain) *
                                 state.dq)  # fmt: skip
            tau += (np.eye(nv) - jac.T @ jbar.T) @ post
        return tau


def _hold(backend, state) -> np.ndarray:
    """The command that holds the robot as it is at the start."""
    if backend.command == "torque":
        return np.array(backend.dynamics().bias(), float)
    if backend.command == "joint_position":
        return np.stack([state.q, np.zeros_like(state.q)])
    pose = np.concatenate([state.position, Rotation.from_matrix(state.rotation).as_rotvec()])
    return np.stack([pose, np.zeros(6)])


class _Record:
    """The loop's record, one row per recorded period: one preallocated array whose
    columns are named (``col``), filled by slices, split into named signals at the end."""

    def __init__(self, n: int, every: int, nj: int, law_signals, command: str):
        self.every = every
        # tau_*: the torque command (torque robots) or the torques the robot reports; cmd_*:
        # the joint positions or the tcp pose written (position robots)
        self.cmd = "tau" if command == "torque" else "cmd"
        self.width = 6 if command == "cartesian_pose" else nj
        self.ticks = np.arange(0, n, every)
        self.law_signals = law_signals[:MAX_SIGNALS]
        names = ["t", *(f"tip_{a}" for a in "xyz"), *(f"tip_v{a}" for a in "xyz"),
                 *(f"rot_{a}" for a in "xyz"), *(f"fe_{a}" for a in "xyz"), "penetration",
                 *(f"fe_meas_{a}" for a in AXES), *(f"xd_{a}" for a in "xyz"), "fd",
                 *(f"acc_ref_{a}" for a in AXES), *(f"x_ref_{a}" for a in AXES),
                 *(f"{s}_{a}" for s in self.law_signals for a in AXES),
                 *(f"q_{j}" for j in range(nj)), *(f"tau_{j}" for j in range(nj)),
                 *(f"cmd_{j}" for j in range(self.width) if self.cmd == "cmd"),
                 "health", "fault_z", "fault_any", "guard"]  # fmt: skip
        self.names = names
        self.col = {name: c for c, name in enumerate(names)}
        self.data = np.zeros((self.ticks.size, len(names)))
        c = self.col
        self.s_tip = slice(c["tip_x"], c["tip_x"] + 3)
        self.s_v = slice(c["tip_vx"], c["tip_vx"] + 3)
        self.s_rot = slice(c["rot_x"], c["rot_x"] + 3)
        self.s_fe = slice(c["fe_x"], c["fe_x"] + 3)
        self.s_meas = slice(c["fe_meas_x"], c["fe_meas_x"] + 6)
        self.s_acc = slice(c["acc_ref_x"], c["acc_ref_x"] + 6)
        self.s_xref = slice(c["x_ref_x"], c["x_ref_x"] + 6)
        self.s_xd = slice(c["xd_x"], c["xd_x"] + 3)
        self.s_sig = [slice(c[f"{name}_x"], c[f"{name}_x"] + 6) for name in self.law_signals]
        self.s_q, self.s_tau = slice(c["q_0"], c["q_0"] + nj), slice(c["tau_0"], c["tau_0"] + nj)
        self.s_cmd = slice(c["cmd_0"], c["cmd_0"] + self.width) if self.cmd == "cmd" else None
        self.nj = nj
        self.truth = False
        self._f = np.zeros(3)

    def row(self, k, t, loop, state, cmd, guard, health, i, backend) -> None:
        if k % self.every:
            return
        row, c = self.data[k // self.every], self.col
        row[c["t"]] = t
        np.matmul(loop.r_tb, state.position - loop.origin, out=row[self.s_tip])
        row[self.s_v] = (loop.r6_tb @ state.twist)[:3]
        row[self.s_rot] = orientation_error(loop.r_tb @ state.rotation, EYE3)
        if backend:
            self.truth = True
            np.matmul(loop.r_tb, backend.contact_force(self._f), out=row[self.s_fe])
            row[c["penetration"]] = backend.penetration()
        fe = loop.fe_t
        if math.isfinite(float(fe.sum())):
            row[self.s_meas] = fe
        out = loop.out
        row[self.s_acc] = loop.acc
        row[self.s_xref] = out.x_ref
        if i is not None:
            row[self.s_xd] = loop.xd[i, :3]
            row[c["fd"]] = loop.fd[i, 2]
            st = loop.ctrl.state_array
            for name, sl in zip(self.law_signals, self.s_sig, strict=True):
                row[sl] = st[name]
        cmd = np.asarray(cmd)
        first = cmd if cmd.ndim == 1 else cmd[0]
        row[self.s_q] = state.q
        row[self.s_tau] = first if self.cmd == "tau" else state.tau
        if self.s_cmd is not None:
            row[self.s_cmd] = first
        row[c["health"]] = state.health | health
        fault = out.fault
        row[c["fault_z"]] = fault[2]
        row[c["fault_any"]] = np.bitwise_or.reduce(fault)
        row[c["guard"]] = guard

    def result(self, loop, backend) -> SimulationResult:
        sig = {name: self.data[:, c].copy() for name, c in self.col.items()}
        if not self.truth:
            for a in "xyz":
                del sig[f"fe_{a}"]
            del sig["penetration"]
        units = {name: _unit(name, loop.ctrl.law) for name in sig}
        guard = loop.guard
        meta = {
            "plant": "robot", "backend": backend.name, "command": backend.command,
            "period": backend.period, "controller_dt": loop.ctrl.period,
            "events": list(guard.events), "stop_reason": guard.stop_reason,
            "guards": {name: bit for bit, name in GUARDS.items()},
            "safety": loop.safety_config.enabled,
        }  # fmt: skip
        result = SimulationResult(sig, units, meta)
        if self.truth:
            warn_if_unstable(result.contact_status, "robot run")
        return result


def _unit(name: str, law) -> str:
    rot = name.endswith(("_rx", "_ry", "_rz"))
    if name == "t":
        return "s"
    if name.startswith("tip_v"):
        return "m/s"
    if name.startswith(("rot_", "q_")):
        return "rad"
    if name.startswith(("fe", "fd")):
        return "N m" if rot else "N"
    if name.startswith("tau_"):
        return "N m"
    if name.startswith("cmd_"):
        return ""  # joint positions [rad] or a pose [m, rad]: the robot's command kind
    if name.startswith("acc_ref"):
        return "rad/s^2" if rot else "m/s^2"
    if name in ("health", "fault_z", "fault_any", "guard"):
        return "1"
    base = name.rsplit("_", 1)[0]
    if base in law.signals:
        return axis_unit(law.units.get(base, ""), not rot)
    return "rad" if rot else "m"

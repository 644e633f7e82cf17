"""The MuJoCo arm as a robot backend: the arm plant of :mod:`forceimpedance.plants.arm`
(a Jaco or an FR3 with a tool on a wrist F/T sensor, over an elastic surface) behind the
protocol of :mod:`forceimpedance.robots.protocol`, one robot period per inner-loop tick.

A period is what :func:`forceimpedance.sim.arm.simulate_arm`'s loop does in a tick, cut
where a real robot's interface cuts it: :meth:`MujocoArm.read` finishes the last period
with the command written for it (MuJoCo's second stage and the period's remaining plant
steps; the position servo's torque from the held joint command), then computes the new
period's positions and velocities and the F/T sample (bias, noise and the scenario's
injected faults: a dropout holds the last sample and sets ``H_WRENCH_STALE``);
:meth:`MujocoArm.write` stores the command. The robot stops as libfranka does: after
``limits.max_missed`` periods in a row without a command (``SimulationError``).

``arm_task(run)`` builds the backend, the controller, the references, the F/T
preprocessor and the task frame of an :class:`~forceimpedance.sim.arm.ArmRun` (an arm
scenario), the arguments of :func:`forceimpedance.robots.loop.run_task`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels.faults import INJ_FORCE_DROPOUT, INJ_FORCE_INF, INJ_FORCE_NAN
from forceimpedance.plants.arm import model as am_
from forceimpedance.robots.protocol import (
    H_WRENCH_STALE,
    Dynamics,
    Kinematics,
    RobotBackend,
    RobotLimits,
    RobotState,
)
from forceimpedance.robots.safety import SafetyConfig
from forceimpedance.sim import arm as sim_arm
from forceimpedance.sim._arm_loop import _actuator_limits, _contact_force, _JointServo
from forceimpedance.sim.result import SimulationResult

#: The torque-rate limit of the simulated arms [N m/s], per joint: the Franka's 1000 N m/s
#: (1 N m per 1 ms period), the rate libfranka refuses beyond.
TORQUE_RATE = 1000.0


class _MujocoDynamics(Dynamics):
    """The rigid-body terms of :class:`MujocoArm`'s last state, from MuJoCo's data."""

    def __init__(self, arm: MujocoArm):
        self._arm = arm
        self._jdot = np.zeros((6, arm.n_joints))
        self._mass = np.zeros((arm.n_joints, arm.n_joints))

    def jacobian(self) -> np.ndarray:
        return self._arm._jac

    def jdot_qdot(self) -> np.ndarray:
        a = self._arm
        mj = am_._mujoco()
        mj.mj_jacDot(a._m, a._data, self._jdot[:3], self._jdot[3:], a._p, a._amod.tool_body)
        return self._jdot @ a._qd

    def solve_mass(self, rhs: np.ndarray) -> np.ndarray:
        a = self._arm
        rhs = np.ascontiguousarray(rhs, dtype=float)
        out = np.zeros(rhs.shape if rhs.ndim == 2 else (1, rhs.size))
        am_._mujoco().mj_solveM(a._m, a._data, out, rhs.reshape(out.shape))
        return out if rhs.ndim == 2 else out[0]

    def mass(self) -> np.ndarray:
        a = self._arm
        am_._mujoco().mj_fullM(a._m, a._data, self._mass)
        return self._mass

    def bias(self) -> np.ndarray:
        return self._arm._data.qfrc_bias


class _MujocoKinematics(Kinematics):
    """The tcp's kinematics of :class:`MujocoArm`'s model (its own scratch data)."""

    def __init__(self, arm: MujocoArm):
        self._amod = arm._amod
        self._data = am_._mujoco().MjData(arm._m)
        self._jac = np.zeros((6, arm.n_joints))

    def inverse(self, position, rotation, q0, iters):
        q, _ = am_.inverse_kinematics(self._amod, self._data, position, rotation, q0, iters=iters)
        return q

    def jacobian_at(self, q):
        # at the last IK solution (the posture ``q`` it returned): its kinematics are current
        mj = am_._mujoco()
        if not np.array_equal(self._data.qpos, q):
            self._data.qpos[:] = q
            mj.mj_kinematics(self._amod.model, self._data)
            mj.mj_comPos(self._amod.model, self._data)
        mj.mj_jacSite(self._amod.model, self._data, self._jac[:3], self._jac[3:], self._amod.tcp)
        return self._jac


class MujocoArm(RobotBackend):
    """A simulated arm run behind the robot protocol (module docstring).

    Parameters
    ----------
    setup : forceimpedance.sim._arm_loop._Setup
        A prepared arm run (``arm_task`` makes it from an ``ArmRun``).
    torque_rate : float
        The torque-rate limit it declares [N m/s] (default :data:`TORQUE_RATE`).

    Notes
    -----
    ``command`` is ``"torque"`` for ``arm.interface = "torque"``; for ``"position"`` it
    is ``"joint_position"``: the joint servo (computed-torque PID, the arm plant's) runs
    inside the robot at every period on the last joint command.
    """

    def __init__(self, setup, torque_rate: float = TORQUE_RATE):
        run = setup.run
        self.name = f"mujoco:{setup.amod.robot.name}"
        self._setup, self._amod, self._data = setup, setup.amod, setup.data
        self._m = setup.amod.model
        self.n_joints = self._m.nv
        self.period = run.rates.inner_dt
        self.command = "torque" if run.arm.interface == "torque" else "joint_position"
        self.wrench_noisy = run.arm.ft_noise > 0.0 or run.arm.ft_torque_noise > 0.0
        lo, hi = _actuator_limits(self._m)
        self._lo, self._hi = lo, hi
        self.limits = RobotLimits(torque_max=tuple(np.minimum(-lo, hi)),
                                  torque_rate=(torque_rate,) * self.n_joints)  # fmt: skip
        d = self._data
        self._p = d.site_xpos[setup.amod.tcp]
        self._r = d.site_xmat[setup.amod.tcp].reshape(3, 3)
        self._p_s = d.site_xpos[setup.amod.ft_site]
        self._r_s = d.site_xmat[setup.amod.ft_site].reshape(3, 3)
        self._jac = np.zeros((6, self.n_joints))
        self._qd = np.zeros(self.n_joints)
        self._codes = setup.inj.tolist()
        self._held = d.sensordata[:6] + setup.bias
        self._k = -1
        self._cmd = None  # the command acting (torque [N m], or joint position and rate)
        self._written = True
        self._missed = 0
        # the position interface's joint servo inside the robot (the arm plant's, on the
        # state's joint rates), and the torque it computes
        self._servo = _JointServo(setup, self._qd) if self.command == "joint_position" else None
        self._servo_tau = np.zeros(self.n_joints)
        self._dyn = _MujocoDynamics(self)
        self._kin = None
        # the torque applied last period [N m]: at the start, the hold of the preparation
        self.applied = np.array(d.ctrl, dtype=float)

    # -- the protocol ---------------------------------------------------------------------
    def connect(self) -> RobotState:
        """The first period's state (the arm held still at the start pose).

        Returns
        -------
        RobotState
        """
        if self._k >= 0:
            raise SimulationError(f"robot {self.name} is already connected")
        return self._next()

    def read(self) -> RobotState:
        """Finish the last period under its command, then the next period's state.

        Returns
        -------
        RobotState

        Raises
        ------
        SimulationError
            After ``limits.max_missed`` periods in a row without a command, past the
            prepared run, or when the simulation fails (MuJoCo's warnings, a non-finite
            state, the penetration limit).
        """
        if self._k < 0:
            return self.connect()
        if not self._written:
            self._missed += 1
            if self._missed >= self.limits.max_missed:
                raise SimulationError(
                    f"robot {self.name} stopped at t={self._k * self.period:.4f} s: "
                    f"{self._missed} periods in a row without a command "
                    "(communication_constraints_violation)"
                )
        else:
            self._missed = 0
        self._written = False
        self._finish()
        return self._next()

    def write(self, command: np.ndarray) -> None:
        """This period's command (clipped to the motors' peak torques when applied).

        Parameters
        ----------
        command : np.ndarray
            Joint torques [N m] (n,), or joint positions [rad] and rates [rad/s] (2, n).
        """
        self._cmd = np.array(command, dtype=float)
        self._written = True

    def close(self) -> None:
        """End the session (nothing to release in a simulation)."""
        self._k = max(self._k, 0)

    def dynamics(self) -> Dynamics:
        """MuJoCo's rigid-body terms at the last state (torque interface).

        Returns
        -------
        Dynamics
        """
        if self.command != "torque":
            return super().dynamics()
        return self._dyn

    def kinematics(self) -> Kinematics:
        """The tcp's kinematics from the model (its own scratch data).

        Returns
        -------
        Kinematics
        """
        if self._kin is None:
            self._kin = _MujocoKinematics(self)
        return self._kin

    # -- simulation -----------------------------------------------------------------------
    @property
    def ticks(self) -> int:
        """The periods the run was prepared for [-]."""
        return self._setup.n_inner

    def contact_force(self, f: np.ndarray) -> np.ndarray:
        """The true contact force of the tool on the surface (the simulation's truth).

        Parameters
        ----------
        f : np.ndarray
            Output, (3,).

        Returns
        -------
        np.ndarray
            ``f``: the force in the base frame [N].
        """
        return _contact_force(self._data, f)

    def penetration(self) -> float:
        """MuJoCo's deepest contact [m] (0 out of contact)."""
        d = self._data
        return -float(d.efc_pos.min()) if d.nefc else 0.0

    def _finish(self) -> None:
        """The last period's second stage and remaining plant steps under its command."""
        mj = am_._mujoco()
        m, d, k = self._m, self._data, self._k
        if self._servo is not None:
            if self._cmd is not None:  # else the start posture, at rest
                self._servo.q_cmd, self._servo.qd_cmd = self._cmd[0], self._cmd[1]
            self._servo.torque(k, self._servo_tau)
            tau = self._servo_tau
        else:
            tau = self._cmd if self._cmd is not None else d.qfrc_bias.copy()
        np.minimum(np.maximum(tau, self._lo, out=self.applied), self._hi, out=self.applied)
        d.ctrl[:] = self.applied
        mj.mj_step2(m, d)
        for _ in range(self._setup.m_plant - 1):
            mj.mj_step(m, d)
        t = k * self.period
        if d.warning.number.any():
            am_.check_warnings(d, f"arm run stopped at t={t:.4f} s")
        if not math.isfinite(d.qpos.sum()):
            raise SimulationError(f"arm run stopped at t={t:.4f} s: the plant state became "
                                  "non-finite")  # fmt: skip
        limit = self._setup.run.penetration_limit
        if self.penetration() > limit:
            raise SimulationError(f"arm run stopped at t={t:.4f} s: the penetration exceeded "
                                  f"{limit * 1e3:g} mm")  # fmt: skip

    def _next(self) -> RobotState:
        """The new period's first stage and state."""
        mj = am_._mujoco()
        m, d = self._m, self._data
        self._k += 1
        k = self._k
        if k >= self._setup.n_inner:
            raise SimulationError(f"robot {self.name}: the run was prepared for "
                                  f"{self._setup.n_inner} periods")  # fmt: skip
        mj.mj_step1(m, d)
        mj.mj_jacSite(m, d, self._jac[:3], self._jac[3:], self._amod.tcp)
        self._qd[:] = d.qvel
        health = 0
        code = self._codes[k]
        if code & INJ_FORCE_DROPOUT:
            reading = self._held.copy()
            health |= H_WRENCH_STALE
        else:
            reading = d.sensordata[:6] + self._setup.bias
            reading += self._setup.noise[k]
            if code & INJ_FORCE_NAN:
                reading[:] = np.nan
            elif code & INJ_FORCE_INF:
                reading[2] = np.inf
            self._held[:] = reading
        return RobotState(
            t=k * self.period, q=d.qpos.copy(), dq=self._qd.copy(), tau=self.applied.copy(),
            position=self._p.copy(), rotation=self._r.copy(), twist=self._jac @ self._qd,
            wrench=reading, wrench_frame="sensor", sensor_position=self._p_s.copy(),
            sensor_rotation=self._r_s.copy(), health=health,
        )  # fmt: skip


def arm_task(run, torque_rate: float = TORQUE_RATE) -> dict:
    """The arguments of :func:`forceimpedance.robots.loop.run_task` for an arm run.

    Parameters
    ----------
    run : forceimpedance.sim.arm.ArmRun
        An arm run (an arm scenario, built).
    torque_rate : float
        The torque-rate limit the backend declares [N m/s].

    Returns
    -------
    dict
        ``backend`` (:class:`MujocoArm`), ``controller``, ``references`` (``xd, vd, ad,
        fd``: one row of 6 per controller step), ``ft`` (the F/T preprocessor with the
        identified payload), ``task_frame`` (origin [m], ``R_base_task``), ``posture``
        (the start posture [rad]) and ``posture_gain`` [1/s^2] of the null-space term.
    """
    setup = sim_arm._prepare(run, None)
    return {
        "backend": MujocoArm(setup, torque_rate=torque_rate),
        "controller": setup.ctrl,
        "references": (setup.xd, setup.vd, setup.ad, setup.fd),
        "ft": setup.ft,
        "task_frame": (setup.amod.origin.copy(), am_.R_BASE_TASK.copy()),
        "posture": setup.q0.copy(),
        "posture_gain": run.arm.posture_gain,
    }


@dataclass(frozen=True)
class RobotArmRun(sim_arm.ArmRun):
    """An arm run through the robot backend protocol (a scenario with ``loop = "robot"``):
    the MuJoCo arm as a :class:`MujocoArm`, the loop of :func:`~forceimpedance.robots.loop.
    run_task` with its safety layer. Its results carry the arm plant's names and metadata,
    so the scenario's metrics, the bags and the command line read them as any arm run's.

    Parameters
    ----------
    task, surface, free, contact, law, rates, arm, seed, penetration_limit, faults
        As :class:`~forceimpedance.sim.arm.ArmRun`'s.
    compiled : bool
        False: the protocol's loop is the robot's (the arm plant's compiled loop is
        another loop).
    safety : SafetyConfig
        The safety layer (scenario section ``[safety]``).
    """

    safety: SafetyConfig = field(default_factory=SafetyConfig)

    def __post_init__(self):
        if self.compiled:
            raise ParameterError("compiled applies to the arm plant's loop (loop = "
                                 '"compiled"), not to a run through the robot '
                                 "protocol")  # fmt: skip

    def simulate(self, rec_every: int = 1, inject: np.ndarray | None = None):
        """Run it through the protocol.

        Parameters
        ----------
        rec_every : int
            Record every ``rec_every``-th robot period (inner-loop tick).
        inject : None
            Not available through the protocol (the inner-loop measurement uses the arm
            plant's loop).

        Returns
        -------
        SimulationResult
            As :func:`~forceimpedance.robots.loop.run_task`'s, with ``surface_z`` [m] and the
            arm plant's metadata (``plant = "arm"``, rates, the identified payload).
        """
        if inject is not None:
            raise ParameterError("inject needs the arm plant's loop (loop = plant)")
        from forceimpedance.robots.loop import run_task

        with am_.mujoco_messages():
            task = arm_task(self, torque_rate=TORQUE_RATE)
            t0 = time.perf_counter()
            r = run_task(**task, safety=self.safety, rec_every=rec_every)
            wall = time.perf_counter() - t0
        sig, units = dict(r.signals), dict(r.units)
        sig["surface_z"] = am_.surface_height(self.surface, sig["tip_x"])
        units["surface_z"] = "m"
        payload = task["ft"].payload
        meta = {**r.meta, "plant": "arm", "loop": "robot", "interface": self.arm.interface,
                "plant_dt": self.rates.plant_dt, "inner_dt": self.rates.inner_dt,
                "controller_dt": self.rates.controller_dt, "Ke": self.surface.stiffness,
                "solref": list(task["backend"]._amod.solref), "seed": self.seed,
                "wall_time_s": wall}  # fmt: skip
        if payload is not None:
            meta.update(payload_mass_kg=payload.mass, payload_com_m=payload.com.tolist(),
                        ft_bias=payload.bias.tolist())  # fmt: skip
        return SimulationResult(sig, units, meta)

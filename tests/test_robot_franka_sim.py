"""The Franka backend in closed loop: ``FrankaBackend`` and ``run_task`` driving the simulated
FR3 through libfranka's interface (a stand-in for pylibfranka whose robot is the MuJoCo FR3:
``readOnce`` gives the arm's state as libfranka lays it out, ``writeOnce`` applies the
torques plus gravity, as the robot does, and the model gives the Jacobian, mass matrix and
Coriolis torques column-major).

What this checks that the mapping tests cannot: that the backend, its dynamics and the loop
fit together into a press that holds fd, with libfranka's conventions (column-major
arrays, the end-effector frame, the external wrench's sign, gravity added by the robot).
What it cannot check: the real robot's packets and timing (docs/robots-real.md).
"""

from __future__ import annotations

import types
import warnings

import numpy as np
import pytest

pytest.importorskip("mujoco")
import mujoco  # noqa: E402

from forceimpedance.robots import franka  # noqa: E402
from forceimpedance.robots.loop import run_task  # noqa: E402
from forceimpedance.robots.mujoco import arm_task  # noqa: E402
from forceimpedance.robots.safety import SafetyConfig  # noqa: E402
from forceimpedance.spatial import wrench_adjoint  # noqa: E402
from forceimpedance.studies import scenario  # noqa: E402

FD = 40.0  # N
PRESS = ["task.fd=[40.0]", "task.x_times=[0.0]", "task.x=[0.0]", "task.x_rates=[0.0]",
         "task.z_times=[0.1, 0.9]", "task.z=[-0.0005, 0.0003]", "duration=1.6"]  # fmt: skip


def _column_major(a) -> list:
    return np.asarray(a, float).flatten(order="F").tolist()


class SimulatedFranka:
    """pylibfranka's names the backend uses, over the simulated FR3 (``MujocoArm``)."""

    class NetworkException(RuntimeError):
        pass

    ControlException = CommandException = InvalidOperationException = RuntimeError
    RealtimeException = RuntimeError
    RealtimeConfig = types.SimpleNamespace(kEnforce="enforce", kIgnore="ignore")

    class Torques:
        def __init__(self, tau):
            self.tau_J = list(tau)
            self.motion_finished = False

    def __init__(self, task):
        self.arm, self.ft = task["backend"], task["ft"]
        self.state = None
        m = self.arm._m
        self._gravity_data = mujoco.MjData(m)
        lib = self

        class Model:
            def zero_jacobian(self, raw):
                return _column_major(lib.arm.dynamics().jacobian())

            def mass(self, raw):
                return _column_major(lib.arm.dynamics().mass())

            def coriolis(self, raw):
                return (lib.arm.dynamics().bias() - lib.gravity()).tolist()

        class Control:
            def readOnce(self):
                s = lib.arm.connect() if lib.state is None else lib.arm.read()
                lib.state = s
                return lib.raw(s), types.SimpleNamespace(to_sec=lambda: 1e-3)

            def writeOnce(self, cmd):
                if not cmd.motion_finished:
                    lib.arm.write(np.asarray(cmd.tau_J) + lib.gravity())

        class Robot:
            def __init__(self, host, config):
                pass

            def load_model(self):
                return Model()

            def start_torque_control(self):
                return Control()

            def set_collision_behavior(self, *thresholds):
                pass

            def stop(self):
                pass

        self.Robot = Robot

    def gravity(self) -> np.ndarray:
        """The joint torques that hold the arm against gravity at its posture [N m]."""
        d = self._gravity_data
        d.qpos[:] = self.arm._data.qpos
        d.qvel[:] = 0.0
        mujoco.mj_forward(self.arm._m, d)
        return d.qfrc_bias.copy()

    def raw(self, s):
        """The state as libfranka's RobotState: O_T_EE column-major; O_F_ext_hat_K the
        compensated F/T wrench in the base frame about the end effector, positive when the
        robot pushes on the environment (libfranka's convention)."""
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = s.rotation, s.position
        w_s = self.ft.compensate(s.wrench, s.sensor_rotation)
        w_b = wrench_adjoint(s.sensor_rotation, s.sensor_position - s.position) @ w_s
        return types.SimpleNamespace(
            q=s.q.tolist(), dq=s.dq.tolist(), tau_J=s.tau.tolist(), tau_J_d=[0.0] * 7,
            O_T_EE=_column_major(pose), O_F_ext_hat_K=w_b.tolist(),
            time=types.SimpleNamespace(to_sec=lambda: s.t), current_errors=False,
            robot_mode=types.SimpleNamespace(name="Move"),
        )  # fmt: skip


def test_the_franka_backend_presses_the_simulated_fr3_to_fd(monkeypatch):
    """The press through FrankaBackend: the force holds fd (the last 0.2 s within 5 %), no
    guard but the rate limit acts, the torques written stay within the Franka's limits, and
    the run follows the one through the MuJoCo backend (the Franka path has no F/T low-pass
    and differences the Jacobian for Jdot qdot: the held force within 1 N of it)."""
    run = scenario.load("arm_fr3_case1").with_overrides(PRESS).build()
    direct = arm_task(run)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = run_task(**direct, safety=SafetyConfig(force_limit=80.0))
    task = arm_task(run)
    lib = SimulatedFranka(task)
    monkeypatch.setattr(franka, "_pylibfranka", lambda: lib)
    robot = franka.FrankaBackend("simulated", realtime=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_task(robot, task["controller"], task["references"],
                     task_frame=task["task_frame"], posture=task["posture"],
                     posture_gain=task["posture_gain"],
                     safety=SafetyConfig(force_limit=80.0))
    late = r.t > r.t[-1] - 0.2
    assert abs(r.fe_meas_z[late].mean() - FD) < 0.05 * FD
    assert abs(r.fe_meas_z[late].mean() - ref.fe_meas_z[ref.t > ref.t[-1] - 0.2].mean()) < 1.0
    assert {e[1] for e in r.meta["events"]} <= {"rate"}, r.meta["events"][:5]
    taus = np.stack([r.signals[f"tau_{j}"] for j in range(7)])
    assert np.all(np.abs(taus) <= np.asarray(franka.FRANKA_LIMITS.torque_max)[:, None])
    assert np.abs(np.diff(taus, axis=1)).max() <= 1.0 + 1e-9

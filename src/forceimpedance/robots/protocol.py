"""The robot backend protocol: what the controller's loop reads from a robot and writes to it.

A backend is one robot (simulated or real) behind the shape of the real-time interfaces our
users own: a blocking :meth:`RobotBackend.read` that returns the state of the next robot
period (pylibfranka's ``readOnce``, ur_rtde's ``initPeriod`` + ``getActual...``) and a
:meth:`RobotBackend.write` of that period's command (``writeOnce``; ``servoL`` /
``waitPeriod``). The loop of :mod:`forceimpedance.robots.loop` runs the F/T preprocessing,
the controller, the operational-space or inverse-kinematics layer and the safety layer
(:mod:`forceimpedance.robots.safety`) against it, whatever the robot.

Units are SI, frames named: ``base`` is the robot's base frame (z up), poses and twists of
the tool centre point (tcp) are given in it; the wrench is the one the tool exerts on the
environment, in the frame :attr:`RobotState.wrench_frame` names.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import numpy as np

from forceimpedance.errors import ParameterError

#: The command a robot takes (:attr:`RobotBackend.command`).
COMMANDS = ("torque", "joint_position", "cartesian_pose")
#: Wrench frames: ``"sensor"`` a raw F/T reading (bias and tool weight included) in the
#: sensor's frame about its origin, to be compensated with the identified payload;
#: ``"base_tcp"`` already compensated (the robot's estimate of the external wrench), base
#: frame, about the tcp.
WRENCH_FRAMES = ("sensor", "base_tcp")

# -- health bits of a state (RobotState.health) ------------------------------------------------
#: No new state this period (the packet was lost): the fields are the last state's.
H_STATE_MISSED = 1
#: The wrench is not new (a dropped or frozen F/T sample): the last one.
H_WRENCH_STALE = 2
#: The robot reports an error or has stopped on its own (a reflex, a protective stop).
H_ROBOT_ERROR = 4


@dataclass
class RobotState:
    """One robot period's state.

    Parameters
    ----------
    t : float
        The robot's time [s].
    q, dq : np.ndarray
        Joint positions [rad] and velocities [rad/s], shape (n_joints,).
    tau : np.ndarray
        The joint torques the robot applied last period [N m] (zeros where unknown).
    position : np.ndarray
        The tcp's position in the base frame [m], shape (3,).
    rotation : np.ndarray
        The tcp's orientation ``R_base_tcp``, shape (3, 3).
    twist : np.ndarray
        The tcp's linear then angular velocity in the base frame [m/s, rad/s], shape (6,).
    wrench : np.ndarray
        Force then torque [N, N m], shape (6,), in ``wrench_frame`` (NaN: no valid sample).
    wrench_frame : str
        One of :data:`WRENCH_FRAMES`.
    sensor_position, sensor_rotation : np.ndarray
        The F/T sensor's origin [m] and orientation ``R_base_sensor`` in the base frame
        (for ``wrench_frame = "sensor"``; the tcp's otherwise).
    health : int
        OR of the ``H_*`` bits (0: a fresh, valid state).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    twist: np.ndarray
    wrench: np.ndarray
    wrench_frame: str = "sensor"
    sensor_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sensor_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    health: int = 0


@dataclass(frozen=True)
class RobotLimits:
    """What a robot accepts.

    Parameters
    ----------
    torque_max : tuple of float
        Peak joint torques [N m], one per joint (``inf``: none).
    torque_rate : tuple of float
        Largest change of the commanded torque per second [N m/s], one per joint (the
        Franka's 1000 N m/s: 1 N m per 1 ms step; ``inf``: none).
    max_missed : int
        Consecutive periods without a command after which the robot stops itself
        (libfranka: 20, ``communication_constraints_violation``).
    """

    torque_max: tuple
    torque_rate: tuple
    max_missed: int = 20

    def __post_init__(self):
        if len(self.torque_max) != len(self.torque_rate):
            raise ParameterError(
                f"torque_max and torque_rate must have one value per joint, "
                f"got {len(self.torque_max)} and {len(self.torque_rate)}"
            )
        for name in ("torque_max", "torque_rate"):
            a = np.asarray(getattr(self, name), float)
            if np.any(~(a > 0.0)):
                raise ParameterError(f"{name} must be > 0 (inf: none), got {getattr(self, name)}")
        if (
            isinstance(self.max_missed, bool)
            or not isinstance(self.max_missed, int)
            or self.max_missed < 1
        ):
            raise ParameterError(f"max_missed must be an integer >= 1, got {self.max_missed!r}")


class Dynamics(abc.ABC):
    """The rigid-body terms of the state last read, for operational-space control on a
    torque-controlled robot (MuJoCo's, or the robot's own model: libfranka's ``Model``)."""

    @abc.abstractmethod
    def jacobian(self) -> np.ndarray:
        """The tcp's geometric Jacobian in the base frame (linear rows first), (6, n)."""

    @abc.abstractmethod
    def jdot_qdot(self) -> np.ndarray:
        """``Jdot qdot`` [m/s^2, rad/s^2], (6,)."""

    @abc.abstractmethod
    def solve_mass(self, rhs: np.ndarray) -> np.ndarray:
        """``M^-1 rhs``.

        Parameters
        ----------
        rhs : np.ndarray
            Joint-space vectors [N m], shape (n,) or (k, n) (one per row).

        Returns
        -------
        np.ndarray
            Joint accelerations [rad/s^2], the shape of ``rhs``.
        """

    @abc.abstractmethod
    def mass(self) -> np.ndarray:
        """The joint-space mass matrix [kg m^2], (n, n)."""

    @abc.abstractmethod
    def bias(self) -> np.ndarray:
        """The torque the command must add for the arm to follow ``M qddot = tau_cmd``
        [N m], (n,): gravity and Coriolis on a robot that takes raw torques (MuJoCo),
        Coriolis only on one that compensates gravity itself (Franka)."""


class Kinematics(abc.ABC):
    """The tcp's kinematics, for a robot that takes joint positions."""

    @abc.abstractmethod
    def inverse(self, position: np.ndarray, rotation: np.ndarray, q0: np.ndarray,
                iters: int) -> np.ndarray:  # fmt: skip
        """Joint positions that put the tcp at a pose.

        Parameters
        ----------
        position : np.ndarray
            The tcp's position in the base frame [m], (3,).
        rotation : np.ndarray
            ``R_base_tcp``, (3, 3).
        q0 : np.ndarray
            The joint positions to start from [rad], (n,).
        iters : int
            Newton steps.

        Returns
        -------
        np.ndarray
            Joint positions [rad], (n,).
        """

    @abc.abstractmethod
    def jacobian_at(self, q: np.ndarray) -> np.ndarray:
        """The tcp's Jacobian at a posture.

        Parameters
        ----------
        q : np.ndarray
            Joint positions [rad], (n,).

        Returns
        -------
        np.ndarray
            The geometric Jacobian in the base frame, linear rows first, (6, n).
        """


class RobotBackend(abc.ABC):
    """A robot the controller's loop runs on.

    Attributes
    ----------
    name : str
        What the robot is (``"mujoco:jaco"``, ``"franka"``, ``"ur"``).
    period : float
        The robot's period [s]: one :meth:`read` and one :meth:`write` per period.
    n_joints : int
        Actuated joints.
    command : str
        What :meth:`write` takes, one of :data:`COMMANDS`: joint torques [N m] (n,),
        joint positions [rad] and velocities [rad/s] (2, n), or a tcp pose in the base
        frame (position [m], rotation vector [rad]) and its twist [m/s, rad/s] (2, 6).
    limits : RobotLimits
        Peak torques, torque rate, missed-command count.
    wrench_noisy : bool
        Whether the wrench carries noise, so that a live sensor never repeats a sample
        exactly (a real F/T sensor or torque-based estimate: True; a noise-free simulation:
        False). The safety layer takes exact repeats for a frozen sensor only when True.
    """

    name: str = "robot"
    wrench_noisy: bool = True
    period: float
    n_joints: int
    command: str
    limits: RobotLimits

    @abc.abstractmethod
    def connect(self) -> RobotState:
        """Start the real-time session and return the first state (the robot holds still
        until the first :meth:`write`)."""

    @abc.abstractmethod
    def read(self) -> RobotState:
        """Block until the next period; its state. The command written last period acts
        until then; a period without a :meth:`write` repeats the last command and counts
        as missed (``limits.max_missed`` in a row: the robot stops,
        :class:`forceimpedance.errors.SimulationError` on the simulated one)."""

    @abc.abstractmethod
    def write(self, command: np.ndarray) -> None:
        """This period's command.

        Parameters
        ----------
        command : np.ndarray
            Shape and units as :attr:`command` says.
        """

    @abc.abstractmethod
    def close(self) -> None:
        """End the session (the robot holds or brakes as it does on its own)."""

    def dynamics(self) -> Dynamics:
        """The rigid-body terms at the last state (torque-controlled robots)."""
        raise ParameterError(f"robot {self.name} takes {self.command} commands: it gives no "
                             "dynamics for operational-space control")  # fmt: skip

    def kinematics(self) -> Kinematics:
        """The tcp's kinematics (robots that take joint positions)."""
        raise ParameterError(f"robot {self.name} takes {self.command} commands: it gives no "
                             "kinematics for inverse kinematics")  # fmt: skip

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

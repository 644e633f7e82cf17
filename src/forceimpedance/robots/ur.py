"""A Universal Robots arm behind the robot backend protocol, through ur_rtde's servoL.

:class:`URBackend` streams tcp poses at the RTDE rate (500 Hz on the e-Series) with
``servoL`` inside ur_rtde's ``initPeriod()`` / ``waitPeriod(t_start)`` and reads the state
from ``RTDEReceiveInterface``'s getters. The mapping to
:class:`~forceimpedance.robots.protocol.RobotState` is the plain function :func:`ur_state`
(values in, state out), tested on known values without a robot.

The wrench: RTDE's ``actual_TCP_force`` (``getActualTCPForce``) is the external wrench
ACTING ON the tcp (the force the environment exerts on the tool), payload-compensated,
its components in the base frame. Where that is written: ur_rtde documents the getter as
"generalized forces in the TCP"; UR's own staff on the UR forum (thread "Some doubts about
URScript: get_tcp_force", forum.universal-robots.com/t/4481): "get_tcp_force will give
feedback of forces acting on the end point of the TCP"; the base-frame components from
ros-industrial-attic/ur_modern_driver issue #318 and UniversalRobots/
Universal_Robots_ROS2_Driver pull request #1615 (which rotate it out of the base frame).
Ours is the wrench the tool exerts on the environment: the negative (:data:`TCP_FORCE_SIGN`).
Not checked on a robot here: docs/robots-real.md gives the one-minute check to run first.

ur_rtde is imported when a backend is built, not with this module: ``import
forceimpedance.robots.ur`` works without it (``pip install 'forceimpedance[ur]'``).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.robots.protocol import (
    H_ROBOT_ERROR,
    H_STATE_MISSED,
    RobotBackend,
    RobotLimits,
    RobotState,
)

#: ``getActualTCPForce`` is the wrench on the tool; ours the wrench by the tool: -1.
TCP_FORCE_SIGN = -1.0

N_JOINTS = 6

#: A UR takes tcp poses: no torque limits of ours apply. It does not stop on its own when
#: commands stop coming (ur_rtde's control script keeps servoing to the last target), so
#: ``max_missed`` is the largest count.
UR_LIMITS = RobotLimits(torque_max=(math.inf,) * N_JOINTS, torque_rate=(math.inf,) * N_JOINTS,
                        max_missed=sys.maxsize)  # fmt: skip

#: servoL's ranges (ur_rtde's documentation): lookahead time [s] and proportional gain [-].
LOOKAHEAD_RANGE = (0.03, 0.2)
GAIN_RANGE = (100.0, 2000.0)


def _rtde():
    """(rtde_control, rtde_receive), or a one-line error naming the extra."""
    try:
        import rtde_control
        import rtde_receive
    except ImportError:
        raise ParameterError("URBackend needs ur_rtde, which is not installed: pip install "
                             "'forceimpedance[ur]'") from None  # fmt: skip
    return rtde_control, rtde_receive


def _fmt(values) -> str:
    return "(" + ", ".join(f"{float(v):.6g}" for v in np.ravel(values)) + ")"


def _vector(name: str, values, n: int) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be {n} numbers, got {values!r}") from None
    if a.shape != (n,):
        raise ParameterError(f"{name} must have {n} values, got shape {a.shape}")
    return a.copy()


def ur_state(q, dq, tcp_pose, tcp_speed, tcp_force, timestamp, protective_stopped=False,
             emergency_stopped=False) -> RobotState:  # fmt: skip
    """Our :class:`~forceimpedance.robots.protocol.RobotState` from ur_rtde's values.

    ============ ======================================= =================================
    ours         ur_rtde (RTDEReceiveInterface)          frame, sign, unit
    ============ ======================================= =================================
    t            ``getTimestamp()``                      controller clock [s]
    q, dq        ``getActualQ()``, ``getActualQd()``     [rad], [rad/s]
    tau          (none)                                  zeros
    position     ``getActualTCPPose()[:3]``              base [m]
    rotation     ``getActualTCPPose()[3:]`` (rot. vec.)  ``R_base_tcp``
    twist        ``getActualTCPSpeed()``                 base, linear first [m/s, rad/s]
    wrench       ``-getActualTCPForce()``                base, about the tcp [N, N m]
    health       ``isProtectiveStopped()``,              :data:`H_ROBOT_ERROR`
                 ``isEmergencyStopped()``
    ============ ======================================= =================================

    Parameters
    ----------
    q : sequence of float
        Joint positions [rad], 6.
    dq : sequence of float
        Joint velocities [rad/s], 6.
    tcp_pose : sequence of float
        ``(x, y, z, rx, ry, rz)``: the tcp's position [m] and rotation vector [rad], base
        frame.
    tcp_speed : sequence of float
        The tcp's linear then angular velocity, base frame [m/s, rad/s].
    tcp_force : sequence of float
        ``actual_TCP_force``: the force then torque on the tool [N, N m], base frame.
    timestamp : float
        The controller's time [s].
    protective_stopped, emergency_stopped : bool
        The robot's stop flags.

    Returns
    -------
    RobotState
        ``wrench_frame = "base_tcp"``, ``tau`` zeros (RTDE gives currents, not torques).

    Raises
    ------
    ParameterError
        If a value has the wrong length.
    """
    pose = _vector("tcp_pose", tcp_pose, 6)
    position = pose[:3].copy()
    rotation = Rotation.from_rotvec(pose[3:]).as_matrix()
    stopped = bool(protective_stopped) or bool(emergency_stopped)
    return RobotState(
        t=float(timestamp),
        q=_vector("q", q, N_JOINTS),
        dq=_vector("dq", dq, N_JOINTS),
        tau=np.zeros(N_JOINTS),
        position=position,
        rotation=rotation,
        twist=_vector("tcp_speed", tcp_speed, 6),
        wrench=TCP_FORCE_SIGN * _vector("tcp_force", tcp_force, 6),
        wrench_frame="base_tcp",
        sensor_position=position.copy(),
        sensor_rotation=rotation.copy(),
        health=H_ROBOT_ERROR if stopped else 0,
    )


def ur_read(receive) -> RobotState:
    """The state now, from an ``RTDEReceiveInterface`` (or any object with its getters).

    Parameters
    ----------
    receive : rtde_receive.RTDEReceiveInterface or object
        Gives ``getActualQ``, ``getActualQd``, ``getActualTCPPose``, ``getActualTCPSpeed``,
        ``getActualTCPForce``, ``getTimestamp``, ``isProtectiveStopped``,
        ``isEmergencyStopped``.

    Returns
    -------
    RobotState
        :func:`ur_state` of the values.
    """
    return ur_state(
        q=receive.getActualQ(),
        dq=receive.getActualQd(),
        tcp_pose=receive.getActualTCPPose(),
        tcp_speed=receive.getActualTCPSpeed(),
        tcp_force=receive.getActualTCPForce(),
        timestamp=receive.getTimestamp(),
        protective_stopped=receive.isProtectiveStopped(),
        emergency_stopped=receive.isEmergencyStopped(),
    )


class URBackend(RobotBackend):
    """A Universal Robots arm (e-Series: 500 Hz; CB3: 125 Hz) streaming tcp poses through
    ur_rtde's ``servoL``.

    Building it imports ur_rtde; :meth:`connect` connects the receive interface and the
    control interface (which uploads ur_rtde's control script: the robot must be in remote
    control on the e-Series). A command is a tcp pose (position [m], rotation vector [rad],
    base frame) and its twist; ``servoL`` takes the pose only (the twist is checked finite
    and otherwise unused). A pose more than ``max_speed * period`` (linear) or
    ``max_angular_speed * period`` (angle of the relative rotation) from the last one
    written (from the measured pose for the first) is refused with a one-line
    :class:`~forceimpedance.errors.ParameterError`.

    Parameters
    ----------
    host : str
        The robot's address.
    frequency : float
        The RTDE and servo rate [Hz]: 500 on the e-Series, at most 125 on a CB3.
    max_speed : float
        The largest tcp speed a pose step may imply [m/s] (0.25 by default: ISO 10218's
        reduced speed for collaborative operation).
    max_angular_speed : float
        The largest rotation rate a pose step may imply [rad/s] (1.0 by default).
    lookahead_time : float
        servoL's lookahead [s], within 0.03 .. 0.2 (ur_rtde's range; longer: smoother,
        later).
    gain : float
        servoL's proportional gain [-], within 100 .. 2000.

    Raises
    ------
    ParameterError
        If ur_rtde is not installed, or a parameter is out of range.
    """

    name = "ur"
    n_joints = N_JOINTS
    command = "cartesian_pose"

    def __init__(self, host: str, frequency: float = 500.0, max_speed: float = 0.25,
                 max_angular_speed: float = 1.0, lookahead_time: float = 0.1,
                 gain: float = 300.0):  # fmt: skip
        if not isinstance(host, str) or not host.strip():
            raise ParameterError(f"host must be the robot's address (a non-empty string, e.g. "
                                 f"'192.168.1.10'), got {host!r}")  # fmt: skip
        self.frequency = _in("frequency", frequency, 1.0, 500.0, "Hz")
        self.max_speed = _in("max_speed", max_speed, 1e-6, 5.0, "m/s")
        self.max_angular_speed = _in("max_angular_speed", max_angular_speed, 1e-6, 10.0,
                                     "rad/s")  # fmt: skip
        self.lookahead_time = _in("lookahead_time", lookahead_time, *LOOKAHEAD_RANGE, "s")
        self.gain = _in("gain", gain, *GAIN_RANGE, "-")
        self._control_mod, self._receive_mod = _rtde()
        self.host = host
        self.period = 1.0 / self.frequency
        self.limits = UR_LIMITS
        self._control = None
        self._receive = None
        self._t_start = None
        self._waited = True
        self._state = None
        self._last_pose = None
        self._last_rotation = None
        #: Why the robot stopped during the session (None: it did not).
        self.error: str | None = None

    def connect(self) -> RobotState:
        """Connect to the robot (receive, then control interface); the first state.

        Returns
        -------
        RobotState
            The state now; the first period starts.

        Raises
        ------
        ParameterError
            If no robot answers at ``host`` (ur_rtde's ``RuntimeError``).
        """
        if self._control is not None:
            raise ParameterError(f"the UR at {self.host} is already connected: close() it "
                                 "first")  # fmt: skip
        what = "receive"
        try:
            self._receive = self._receive_mod.RTDEReceiveInterface(self.host, self.frequency)
            what = "control"
            self._control = self._control_mod.RTDEControlInterface(self.host, self.frequency)
        except RuntimeError as exc:
            if self._receive is not None:
                try:
                    self._receive.disconnect()
                except Exception:  # noqa: BLE001, S110
                    pass
            self._drop()
            msg = " ".join(str(exc).split()) or type(exc).__name__
            raise ParameterError(
                f"no UR answers at host {self.host!r} (ur_rtde's {what} interface: {msg}): "
                f"check the robot is on and its arm powered, in remote control (e-Series), "
                f"that no other program holds RTDE, and that this computer reaches "
                f"{self.host} (ping {self.host})"
            ) from None
        self.error = None
        self._t_start = self._control.initPeriod()
        self._waited = False
        state = ur_read(self._receive)
        self._state = state
        self._last_pose = state.position.copy()
        self._last_rotation = state.rotation.copy()
        return state

    def read(self) -> RobotState:
        """Start the next period (``initPeriod``; a period without a :meth:`write` is first
        waited out) and read its state.

        Returns
        -------
        RobotState
            This period's state; :data:`H_STATE_MISSED` when the controller's timestamp did
            not advance, :data:`H_ROBOT_ERROR` on a protective or emergency stop, after a
            servoL the controller refused, or once the RTDE connection is lost.

        Raises
        ------
        ParameterError
            If the backend is not connected.
        """
        control = self._active()
        if not self._waited:
            control.waitPeriod(self._t_start)
        self._t_start = control.initPeriod()
        self._waited = False
        state = ur_read(self._receive)
        if self._state is not None and state.t <= self._state.t:
            state.health |= H_STATE_MISSED
        if self.error is None and not self._receive.isConnected():
            self.error = "the RTDE connection was lost"
        if self.error is not None:
            state.health |= H_ROBOT_ERROR
        self._state = state
        return state

    def write(self, command: np.ndarray) -> None:
        """This period's tcp pose through ``servoL``, then wait for the period's end.

        Parameters
        ----------
        command : np.ndarray
            Shape (2, 6): the pose (position [m], rotation vector [rad], base frame) and its
            twist [m/s, rad/s] (unused by servoL).

        Raises
        ------
        ParameterError
            If the backend is not connected, or the command is not finite, or its pose
            step exceeds ``max_speed`` / ``max_angular_speed`` times the period.
        SimulationError
            If the robot stopped earlier in the session (:attr:`error`).
        """
        control = self._active()
        pose, rotation = self.check_command(command)
        if self.error is not None:
            raise SimulationError(f"the UR at {self.host} has stopped: {self.error}")
        ok = control.servoL(pose.tolist(), 0.5, 0.5, self.period, self.lookahead_time,
                            self.gain)  # fmt: skip
        control.waitPeriod(self._t_start)
        self._waited = True
        if ok is False:
            self.error = "servoL was refused (the control script is not running)"
            return
        self._last_pose, self._last_rotation = pose[:3].copy(), rotation

    def check_command(self, command):
        """The command's pose, or a one-line refusal.

        Parameters
        ----------
        command : array_like
            Shape (2, 6): pose (position [m], rotation vector [rad]) and twist [m/s, rad/s].

        Returns
        -------
        tuple
            The pose (6,) and its rotation matrix (3, 3).

        Raises
        ------
        ParameterError
            If it is not (2, 6) finite values, or the step from the last pose exceeds
            ``max_speed * period`` [m] or ``max_angular_speed * period`` [rad].
        """
        try:
            c = np.asarray(command, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"command must be a tcp pose and twist, shape (2, 6), got "
                                 f"{command!r}") from None  # fmt: skip
        if c.shape != (2, 6):
            raise ParameterError(f"command must be a tcp pose and twist, shape (2, 6), got "
                                 f"shape {c.shape}")  # fmt: skip
        if not np.all(np.isfinite(c)):
            raise ParameterError(f"command must be finite, got pose {_fmt(c[0])} and twist "
                                 f"{_fmt(c[1])}")  # fmt: skip
        pose = c[0].copy()
        rotation = Rotation.from_rotvec(pose[3:]).as_matrix()
        step = float(np.linalg.norm(pose[:3] - self._last_pose))
        allowed = self.max_speed * self.period
        if step > allowed * (1.0 + 1e-9):
            raise ParameterError(f"command pose {_fmt(pose)} moves the tcp {step:.6g} m in one "
                                 f"period, more than max_speed * period = {allowed:.6g} m "
                                 f"({self.max_speed:g} m/s)")  # fmt: skip
        angle = float(Rotation.from_matrix(self._last_rotation.T @ rotation).magnitude())
        allowed = self.max_angular_speed * self.period
        if angle > allowed * (1.0 + 1e-9):
            raise ParameterError(f"command pose {_fmt(pose)} turns the tcp {angle:.6g} rad in "
                                 f"one period, more than max_angular_speed * period = "
                                 f"{allowed:.6g} rad ({self.max_angular_speed:g} "
                                 "rad/s)")  # fmt: skip
        return pose, rotation

    def close(self) -> None:
        """Stop servoing (``servoStop``), stop the control script, disconnect. Safe to call
        twice."""
        control, receive = self._control, self._receive
        if control is not None:
            for step in (control.servoStop, control.stopScript, control.disconnect):
                try:
                    step()
                except Exception:  # noqa: BLE001, S110 - best effort: the robot holds
                    pass
        if receive is not None:
            try:
                receive.disconnect()
            except Exception:  # noqa: BLE001, S110
                pass
        self._drop()

    def _drop(self):
        self._control = None
        self._receive = None
        self._t_start = None
        self._waited = True

    def _active(self):
        if self._control is None:
            raise ParameterError(f"the UR at {self.host} is not connected: call connect() "
                                 "first")  # fmt: skip
        return self._control


def _in(name: str, value, low: float, high: float, unit: str) -> float:
    if isinstance(value, (bool, str, bytes)) or np.ndim(value) != 0:
        raise ParameterError(f"{name} must be a number [{unit}] within {low:g} .. {high:g}, "
                             f"got {value!r}")  # fmt: skip
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number [{unit}] within {low:g} .. {high:g}, "
                             f"got {value!r}") from None  # fmt: skip
    if not (low <= out <= high):
        raise ParameterError(f"{name} must be within {low:g} .. {high:g} [{unit}], got {out!r}")
    return out

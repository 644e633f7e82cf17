"""A Franka FR3 / Panda behind the robot backend protocol, through pylibfranka's torque control.

:class:`FrankaBackend` runs libfranka's external ("active") torque control: each period one
``readOnce`` (blocking until the robot's next 1 kHz packet) and one ``writeOnce(Torques)``.
The robot compensates gravity itself: the torque written is what the arm needs on top of it
(:meth:`FrankaDynamics.bias` is Coriolis only).

The mapping from libfranka's state to :class:`~forceimpedance.robots.protocol.RobotState` is
the plain function :func:`franka_state`, the one from its model to
:class:`~forceimpedance.robots.protocol.Dynamics` the class :class:`FrankaDynamics`: both take
any object with pylibfranka's attribute and method names, so they are tested on known values
without a robot (pylibfranka's ``RobotState`` has no Python constructor).

pylibfranka is imported when a backend is built, not with this module: ``import
forceimpedance.robots.franka`` works without it (``pip install 'forceimpedance[franka]'``).
"""

from __future__ import annotations

import numpy as np

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.robots.protocol import (
    H_ROBOT_ERROR,
    H_STATE_MISSED,
    Dynamics,
    RobotBackend,
    RobotLimits,
    RobotState,
)

#: The FR3's (and Panda's) limits as libfranka states them: peak joint torques [N m], the
#: largest torque change per second [N m/s] (libfranka's ``kMaxTorqueRate``, 1 N m per 1 ms
#: step), and 20 missed commands in a row before the robot stops with
#: ``communication_constraints_violation``.
FRANKA_LIMITS = RobotLimits(
    torque_max=(87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0),
    torque_rate=(1000.0,) * 7,
    max_missed=20,
)

#: Robot modes (``RobotState.robot_mode``, by name) in which the robot has stopped on its own.
STOPPED_MODES = ("Reflex", "UserStopped", "AutomaticErrorRecovery")

#: The sign that turns libfranka's ``O_F_ext_hat_K`` into the wrench the tool exerts on the
#: environment. libfranka's include/franka/robot_state.h documents ``O_F_ext_hat_K`` as the
#: "estimated external wrench (force, torque) acting on stiffness frame, expressed relative to
#: the base frame. Forces applied by the robot to the environment are positive, while forces
#: applied by the environment on the robot are negative" (and frankarobotics/libfranka issue
#: #26 reports the same from a robot: pulling the gripper along +z of K reads a negative z
#: force): it is already the wrench the robot applies, our convention, so the sign is +1.
EXT_WRENCH_SIGN = 1.0

N_JOINTS = 7


def _pylibfranka():
    """pylibfranka, or a one-line error naming the extra that installs it."""
    try:
        import pylibfranka
    except ImportError:
        raise ParameterError("FrankaBackend needs pylibfranka, which is not installed: pip "
                             "install 'forceimpedance[franka]'") from None  # fmt: skip
    return pylibfranka


def _fmt(values) -> str:
    """Numbers on one line (a numpy repr may wrap)."""
    return "(" + ", ".join(f"{float(v):.6g}" for v in np.ravel(values)) + ")"


def column_major(name: str, values, rows: int, cols: int) -> np.ndarray:
    """A matrix from libfranka's column-major flat array (or an already shaped one).

    Parameters
    ----------
    name : str
        The field's name, for the error message.
    values : sequence of float
        ``rows * cols`` values in column-major order (libfranka's ``std::array`` layout), or
        an array of shape ``(rows, cols)``, taken as it is [-].
    rows, cols : int
        The matrix's shape.

    Returns
    -------
    np.ndarray
        Shape ``(rows, cols)``.

    Raises
    ------
    ParameterError
        If ``values`` has neither ``rows * cols`` values nor shape ``(rows, cols)``.
    """
    a = np.asarray(values, dtype=float)
    if a.shape == (rows, cols):
        return a.copy()
    if a.ndim != 1 or a.size != rows * cols:
        raise ParameterError(f"{name} must have {rows * cols} values (a column-major "
                             f"{rows}x{cols} matrix), got shape {a.shape}")  # fmt: skip
    return a.reshape((rows, cols), order="F")


def _vector(name: str, values, n: int) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    if a.shape != (n,):
        raise ParameterError(f"{name} must have {n} values, got shape {a.shape}")
    return a.copy()


def robot_error(raw) -> bool:
    """Whether a libfranka state reports an error or a stop of the robot's own.

    Parameters
    ----------
    raw : pylibfranka.RobotState or object
        Anything with ``current_errors`` (truthy when an error is set, as pylibfranka's
        ``Errors``) and ``robot_mode`` (an enum member whose ``name`` is one of libfranka's
        modes; a missing attribute counts as no error).

    Returns
    -------
    bool
        True if ``current_errors`` is set or the mode is one of :data:`STOPPED_MODES`.
    """
    if bool(getattr(raw, "current_errors", False)):
        return True
    mode = getattr(raw, "robot_mode", None)
    return getattr(mode, "name", str(mode)) in STOPPED_MODES


def franka_state(raw, model=None, jacobian=None) -> RobotState:
    """Our :class:`~forceimpedance.robots.protocol.RobotState` from a libfranka state.

    ============== ============================== ==================================
    ours           libfranka                      frame, sign, unit
    ============== ============================== ==================================
    t              ``time.to_sec()``              the robot's clock [s]
    q, dq, tau     ``q``, ``dq``, ``tau_J``       [rad], [rad/s], measured [N m]
    position       ``O_T_EE[12:15]``              base, the end effector [m]
    rotation       ``O_T_EE`` (column-major 4x4)  ``R_base_ee``
    twist          zero Jacobian @ ``dq``         base, linear first [m/s, rad/s]
    wrench         ``O_F_ext_hat_K``              base, about K; + = by the robot [N, N m]
    health         ``current_errors``, mode       :data:`H_ROBOT_ERROR`
    ============== ============================== ==================================

    The tcp is libfranka's end-effector frame EE (set in Desk or with ``set_EE``) and the
    wrench's reference point the stiffness frame K, which is EE unless ``set_K`` moved it.
    libfranka reports ``O_F_ext_hat_K`` as zero near a singularity.

    Parameters
    ----------
    raw : pylibfranka.RobotState or object
        The state (``readOnce``'s first value), or any object with its attribute names.
    model : pylibfranka.Model or object, optional
        Gives ``zero_jacobian(raw)`` (42 values, column-major 6x7) when ``jacobian`` is None.
    jacobian : np.ndarray, optional
        The zero Jacobian at ``raw`` already computed, (6, 7) [m/rad, -].

    Returns
    -------
    RobotState
        ``wrench_frame = "base_tcp"``.

    Raises
    ------
    ParameterError
        If a field has the wrong number of values, or neither ``model`` nor ``jacobian``
        is given.
    """
    if jacobian is None:
        if model is None:
            raise ParameterError("franka_state needs model (for zero_jacobian) or jacobian, "
                                 "got neither")  # fmt: skip
        jacobian = column_major("zero_jacobian", model.zero_jacobian(raw), 6, N_JOINTS)
    else:
        jacobian = column_major("jacobian", jacobian, 6, N_JOINTS)
    q = _vector("q", raw.q, N_JOINTS)
    dq = _vector("dq", raw.dq, N_JOINTS)
    tau = _vector("tau_J", raw.tau_J, N_JOINTS)
    pose = column_major("O_T_EE", raw.O_T_EE, 4, 4)
    wrench = EXT_WRENCH_SIGN * _vector("O_F_ext_hat_K", raw.O_F_ext_hat_K, 6)
    position, rotation = pose[:3, 3].copy(), pose[:3, :3].copy()
    return RobotState(
        t=float(raw.time.to_sec()),
        q=q,
        dq=dq,
        tau=tau,
        position=position,
        rotation=rotation,
        twist=jacobian @ dq,
        wrench=wrench,
        wrench_frame="base_tcp",
        sensor_position=position.copy(),
        sensor_rotation=rotation.copy(),
        health=H_ROBOT_ERROR if robot_error(raw) else 0,
    )


class FrankaDynamics(Dynamics):
    """The rigid-body terms of one libfranka state, from libfranka's model.

    The mass matrix and the Coriolis torques are asked of the model the first time they are
    needed and kept for this state.

    Parameters
    ----------
    model : pylibfranka.Model or object
        Gives ``mass(raw)`` (49 values, column-major 7x7) and ``coriolis(raw)`` (7 values).
    raw : pylibfranka.RobotState or object
        The state.
    jacobian : np.ndarray
        The zero Jacobian at ``raw``, (6, 7) [m/rad, -].
    dq : np.ndarray
        The joint velocities at ``raw``, (7,) [rad/s].
    jacobian_rate : np.ndarray or None
        ``dJ/dt`` estimated from the last two states, (6, 7) [m/(rad s), 1/s]; None: unknown
        (the first state), ``Jdot qdot`` is then zero.
    """

    def __init__(self, model, raw, jacobian, dq, jacobian_rate=None):
        self._model = model
        self._raw = raw
        self._jacobian = column_major("jacobian", jacobian, 6, N_JOINTS)
        self._dq = _vector("dq", dq, N_JOINTS)
        self._jacobian_rate = None if jacobian_rate is None else np.asarray(jacobian_rate, float)
        self._mass = None
        self._coriolis = None

    def jacobian(self) -> np.ndarray:
        """libfranka's zero Jacobian of the end effector: base frame, linear rows first, (6, 7)."""
        return self._jacobian.copy()

    def jdot_qdot(self) -> np.ndarray:
        """``Jdot qdot`` [m/s^2, rad/s^2], (6,), with ``Jdot`` the difference of the zero
        Jacobians of the last two states over their time step.

        libfranka's model gives no ``Jdot``; the difference quotient is ``Jdot`` half a step
        back (an error of the order of ``Jddot`` times 0.5 ms at 1 kHz), and zero on the
        first state.
        """
        if self._jacobian_rate is None:
            return np.zeros(6)
        return self._jacobian_rate @ self._dq

    def mass(self) -> np.ndarray:
        """libfranka's joint-space mass matrix (the configured end effector and load
        included) [kg m^2], (7, 7)."""
        if self._mass is None:
            self._mass = column_major("mass", self._model.mass(self._raw), N_JOINTS, N_JOINTS)
        return self._mass.copy()

    def solve_mass(self, rhs: np.ndarray) -> np.ndarray:
        """``M^-1 rhs``.

        Parameters
        ----------
        rhs : np.ndarray
            Shape (7,), or (k, 7): one right-hand side per row [N m or as given].

        Returns
        -------
        np.ndarray
            The same shape as ``rhs``.

        Raises
        ------
        ParameterError
            If ``rhs`` has another shape.
        """
        b = np.asarray(rhs, dtype=float)
        if b.ndim not in (1, 2) or b.shape[-1] != N_JOINTS:
            raise ParameterError(f"rhs must have shape (7,) or (k, 7), got shape {b.shape}")
        m = self.mass() if self._mass is None else self._mass
        return np.linalg.solve(m, b) if b.ndim == 1 else np.linalg.solve(m, b.T).T

    def bias(self) -> np.ndarray:
        """libfranka's Coriolis and centrifugal torques [N m], (7,): no gravity, which the
        robot compensates itself under torque control."""
        if self._coriolis is None:
            self._coriolis = _vector("coriolis", self._model.coriolis(self._raw), N_JOINTS)
        return self._coriolis.copy()


class FrankaBackend(RobotBackend):
    """A Franka FR3 or Panda, torque-controlled at 1 kHz through pylibfranka.

    Building it imports pylibfranka; :meth:`connect` connects to the robot, loads its model
    and starts torque control. The robot must be unlocked with FCI activated (Desk), and
    this computer on its network with a real-time kernel (``realtime=False`` lets libfranka
    run without one, for trials; missed packets become likelier).

    A command is refused (:class:`~forceimpedance.errors.ParameterError`) unless it is 7
    finite torques within ``limits.torque_max`` that differ from the last command by at most
    ``limits.torque_rate * period``: the safety layer limits the command before it comes here.

    Parameters
    ----------
    host : str
        The robot's address (the control box's FCI interface, e.g. ``"172.16.0.2"``).
    limits : RobotLimits, optional
        Torque limits no wider than :data:`FRANKA_LIMITS` (the default).
    realtime : bool
        Require a real-time kernel (libfranka's ``RealtimeConfig.kEnforce``); False:
        ``kIgnore``.
    collision : tuple of sequence of float, optional
        ``(lower_torque, upper_torque, lower_force, upper_force)``: the robot's contact and
        collision thresholds [N m] (7 each) and [N, N m] (6 each), given to libfranka's
        ``set_collision_behavior`` before torque control starts (above the upper ones the
        robot stops with a reflex: set them above the task's contact force). None: the
        robot's own.

    Raises
    ------
    ParameterError
        If pylibfranka is not installed, or a parameter is out of range.
    """

    name = "franka"
    period = 1e-3
    n_joints = N_JOINTS
    command = "torque"

    def __init__(self, host: str, limits: RobotLimits | None = None, realtime: bool = True,
                 collision=None):  # fmt: skip
        if not isinstance(host, str) or not host.strip():
            raise ParameterError(f"host must be the robot's address (a non-empty string, e.g. "
                                 f"'172.16.0.2'), got {host!r}")  # fmt: skip
        if not isinstance(realtime, bool):
            raise ParameterError(f"realtime must be True or False, got {realtime!r}")
        limits = FRANKA_LIMITS if limits is None else limits
        if not isinstance(limits, RobotLimits):
            raise ParameterError(f"limits must be a RobotLimits, got {type(limits).__name__} "
                                 f"{limits!r}")  # fmt: skip
        if len(limits.torque_max) != N_JOINTS:
            raise ParameterError(f"limits must have 7 joints, got {len(limits.torque_max)}")
        for field in ("torque_max", "torque_rate"):
            ours = np.asarray(getattr(limits, field), float)
            franka = np.asarray(getattr(FRANKA_LIMITS, field), float)
            if np.any(ours > franka):
                raise ParameterError(f"limits.{field} must be <= the Franka's "
                                     f"{_fmt(franka)}, got {_fmt(ours)}")  # fmt: skip
        if limits.max_missed > FRANKA_LIMITS.max_missed:
            raise ParameterError(f"limits.max_missed must be <= the Franka's 20, got "
                                 f"{limits.max_missed}")  # fmt: skip
        self.collision = None if collision is None else _collision(collision)
        self._lib = _pylibfranka()
        self.host = host
        self.realtime = realtime
        self.limits = limits
        self._torque_max = np.asarray(limits.torque_max, float)
        self._step_max = np.asarray(limits.torque_rate, float) * self.period
        self._robot = None
        self._model = None
        self._control = None
        self._state = None
        self._raw = None
        self._jacobian = None
        self._jacobian_rate = None
        self._last = np.zeros(N_JOINTS)
        #: The robot's message when it stopped during the session (None: it did not).
        self.error: str | None = None

    # -- the session --------------------------------------------------------------------
    def connect(self) -> RobotState:
        """Connect, load the robot's model, start torque control; the first state.

        Returns
        -------
        RobotState
            The state of the first control period.

        Raises
        ------
        ParameterError
            If no robot answers at ``host`` (libfranka's ``NetworkException``), or the
            robot refuses torque control (a ``RealtimeException`` without a real-time kernel,
            a ``ControlException`` when it is locked or in an error).
        """
        lib = self._lib
        if self._control is not None:
            raise ParameterError(f"the Franka at {self.host} is already connected: close() it "
                                 "first")  # fmt: skip
        config = lib.RealtimeConfig.kEnforce if self.realtime else lib.RealtimeConfig.kIgnore
        try:
            self._robot = lib.Robot(self.host, config)
        except lib.NetworkException as exc:
            raise ParameterError(
                f"no Franka answers at host {self.host!r} ({_line(exc)}): check the robot is "
                f"on and unlocked with FCI activated in Desk, and that this computer reaches "
                f"{self.host} over the control box's LAN port (ping {self.host})"
            ) from None
        except (lib.RealtimeException, lib.ControlException, lib.CommandException,
                lib.InvalidOperationException) as exc:  # fmt: skip
            raise ParameterError(f"the Franka at {self.host} refused the connection: "
                                 f"{_line(exc)}") from None  # fmt: skip
        try:
            if self.collision is not None:
                self._robot.set_collision_behavior(*(c.tolist() for c in self.collision))
            self._model = self._robot.load_model()
            self._control = self._robot.start_torque_control()
            raw, _ = self._control.readOnce()
        except lib.RealtimeException as exc:
            self._drop()
            raise ParameterError(f"the Franka at {self.host} needs a real-time kernel for "
                                 f"torque control ({_line(exc)}): boot a PREEMPT_RT kernel, or "
                                 "pass realtime=False for a trial") from None  # fmt: skip
        except (lib.NetworkException, lib.ControlException, lib.CommandException,
                lib.InvalidOperationException) as exc:  # fmt: skip
            self._drop()
            raise ParameterError(f"the Franka at {self.host} refused torque control: "
                                 f"{_line(exc)} (is it unlocked, FCI active, no error in "
                                 "Desk?)") from None  # fmt: skip
        self.error = None
        self._jacobian_rate = None
        self._raw = None
        self._last = np.asarray(getattr(raw, "tau_J_d", np.zeros(N_JOINTS)), float).copy()
        if self._last.shape != (N_JOINTS,) or not np.all(np.isfinite(self._last)):
            self._last = np.zeros(N_JOINTS)
        return self._take(raw)

    def _take(self, raw) -> RobotState:
        jacobian = column_major("zero_jacobian", self._model.zero_jacobian(raw), 6, N_JOINTS)
        state = franka_state(raw, jacobian=jacobian)
        if self._raw is not None and self._state is not None:
            dt = state.t - self._state.t
            self._jacobian_rate = (jacobian - self._jacobian) / dt if dt > 0.0 else None
        self._raw, self._jacobian, self._state = raw, jacobian, state
        return state

    def read(self) -> RobotState:
        """Block until the robot's next packet (``readOnce``); its state.

        When the robot has stopped (a reflex, a lost connection: libfranka raises), the
        last state comes back with :data:`H_ROBOT_ERROR` and :data:`H_STATE_MISSED` set and
        :attr:`error` holds the robot's message.

        Returns
        -------
        RobotState
            This period's state.

        Raises
        ------
        ParameterError
            If the backend is not connected.
        """
        control = self._active()
        if self.error is not None:
            return self._failed_state()
        lib = self._lib
        try:
            raw, _ = control.readOnce()
        except (lib.ControlException, lib.NetworkException, lib.CommandException,
                lib.InvalidOperationException) as exc:  # fmt: skip
            self.error = _line(exc)
            return self._failed_state()
        return self._take(raw)

    def _failed_state(self) -> RobotState:
        s = self._state
        return RobotState(t=s.t, q=s.q.copy(), dq=s.dq.copy(), tau=s.tau.copy(),
                          position=s.position.copy(), rotation=s.rotation.copy(),
                          twist=s.twist.copy(), wrench=s.wrench.copy(),
                          wrench_frame=s.wrench_frame, sensor_position=s.sensor_position.copy(),
                          sensor_rotation=s.sensor_rotation.copy(),
                          health=s.health | H_ROBOT_ERROR | H_STATE_MISSED)  # fmt: skip

    def write(self, command: np.ndarray) -> None:
        """This period's joint torques (``writeOnce(Torques)``), on top of the robot's own
        gravity compensation.

        Parameters
        ----------
        command : np.ndarray
            7 joint torques [N m].

        Raises
        ------
        ParameterError
            If the backend is not connected, or the command is not 7 finite torques within
            ``limits.torque_max`` and ``limits.torque_rate * period`` of the last command.
        SimulationError
            If the robot stopped earlier in the session (:attr:`error`).
        """
        control = self._active()
        tau = self.check_command(command)
        if self.error is not None:
            raise SimulationError(f"the Franka at {self.host} has stopped: {self.error}")
        lib = self._lib
        try:
            control.writeOnce(lib.Torques(tau.tolist()))
        except (lib.ControlException, lib.NetworkException, lib.CommandException,
                lib.InvalidOperationException) as exc:  # fmt: skip
            self.error = _line(exc)  # the next read reports it
            return
        self._last = tau

    def check_command(self, command) -> np.ndarray:
        """The command as 7 torques, or a one-line refusal.

        Parameters
        ----------
        command : array_like
            7 joint torques [N m].

        Returns
        -------
        np.ndarray
            Shape (7,) [N m].

        Raises
        ------
        ParameterError
            If it is not 7 finite values, exceeds ``limits.torque_max``, or differs from
            the last command written by more than ``limits.torque_rate * period``.
        """
        try:
            tau = np.asarray(command, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"command must be 7 joint torques [N m], got "
                                 f"{command!r}") from None  # fmt: skip
        if tau.shape != (N_JOINTS,):
            raise ParameterError(f"command must be 7 joint torques [N m], got shape {tau.shape}")
        if not np.all(np.isfinite(tau)):
            raise ParameterError(f"command must be finite, got {_fmt(tau)} N m")
        over = np.abs(tau) > self._torque_max
        if np.any(over):
            raise ParameterError(f"command {_fmt(tau)} N m exceeds torque_max "
                                 f"{_fmt(self._torque_max)} N m at joints "
                                 f"{(np.flatnonzero(over) + 1).tolist()}")  # fmt: skip
        step = np.abs(tau - self._last)
        fast = step > self._step_max * (1.0 + 1e-9) + 1e-12
        if np.any(fast):
            raise ParameterError(f"command {_fmt(tau)} N m changes by {_fmt(step)} N m in one "
                                 f"period, more than torque_rate * period "
                                 f"{_fmt(self._step_max)} N m, at joints "
                                 f"{(np.flatnonzero(fast) + 1).tolist()}")  # fmt: skip
        return tau

    def close(self) -> None:
        """End torque control (a last zero-torque command marked ``motion_finished``; the
        robot then holds with its own controller) and drop the connection. Safe to call
        twice."""
        control, lib = self._control, self._lib
        if control is not None and self.error is None:
            try:
                last = lib.Torques([0.0] * N_JOINTS)
                last.motion_finished = True
                control.writeOnce(last)
            except Exception:  # noqa: BLE001 - best effort: the robot stops on its own
                try:
                    self._robot.stop()
                except Exception:  # noqa: BLE001, S110
                    pass
        self._drop()

    def _drop(self):
        self._control = None
        self._model = None
        self._robot = None

    def _active(self):
        if self._control is None:
            raise ParameterError(f"the Franka at {self.host} is not connected: call connect() "
                                 "first")  # fmt: skip
        return self._control

    def dynamics(self) -> FrankaDynamics:
        """The rigid-body terms at the last state read (libfranka's model).

        Returns
        -------
        FrankaDynamics
            Jacobian, ``Jdot qdot`` (differenced), mass matrix, Coriolis torques.

        Raises
        ------
        ParameterError
            If the backend is not connected.
        """
        self._active()
        return FrankaDynamics(self._model, self._raw, self._jacobian, self._state.dq,
                              self._jacobian_rate)  # fmt: skip


def _collision(collision) -> tuple:
    sizes = (N_JOINTS, N_JOINTS, 6, 6)
    what = ("collision must be (lower_torque, upper_torque, lower_force, upper_force) of 7, "
            "7, 6 and 6 values > 0 [N m, N]")  # fmt: skip
    if not isinstance(collision, (tuple, list)) or len(collision) != 4:
        raise ParameterError(f"{what}, got {collision!r}")
    out = []
    for c, n in zip(collision, sizes, strict=True):
        try:
            a = np.asarray(c, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"{what}, got {collision!r}") from None
        if a.shape != (n,) or not np.all(np.isfinite(a)) or np.any(a <= 0.0):
            raise ParameterError(f"{what}, got {collision!r}")
        out.append(a)
    for lo, hi, name in ((out[0], out[1], "torque"), (out[2], out[3], "force")):
        if np.any(lo > hi):
            raise ParameterError(f"collision's lower_{name} must be <= its upper_{name}, got "
                                 f"{_fmt(lo)} and {_fmt(hi)}")  # fmt: skip
    return tuple(out)


def _line(exc: BaseException) -> str:
    """An exception's message on one line."""
    return " ".join(str(exc).split()) or type(exc).__name__

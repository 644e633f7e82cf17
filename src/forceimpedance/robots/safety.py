"""The safety layer between the control law and the robot.

Every period the loop (:mod:`forceimpedance.robots.loop`) hands the layer the state it read
and the command its law computed; the layer returns the command to write and the bits of
the guards that acted (``G_*``, recorded per period, with the first time each acted):

* **command rate**: a torque command moves at most ``torque_rate * period`` per joint
  from the last one written (the Franka's 1000 N m/s, libfranka's
  ``controller_torque_discontinuity``), then is clipped to the peak torques;
* **missed state**: a period whose state did not arrive (``H_STATE_MISSED``) repeats the
  last command; ``max_missed`` in a row (libfranka's 20) stop the task;
* **stale or frozen sensor**: a wrench flagged stale, or, on a robot whose wrench is noisy
  (``wrench_noisy``), one that repeats the last sample exactly (a frozen sensor: with any
  noise a live sample never does), for ``stale_after`` periods in a row stops the task; a
  non-finite wrench or state at once;
* **hard force limit**: a measured force above ``force_limit`` (its norm) stops the task
  (KUKA's ``setMaxControlForce(..., addStopCondition)``);
* **stop** (a guard, or the task's own end: :meth:`SafetyLayer.stop`): the command goes,
  at the rate limit, to the robot's hold with joint damping: ``tau = b - M (d qdot)`` on a
  torque-controlled robot (``b`` the bias its dynamics give: the arm stays where it is,
  unloads what it pressed and comes to rest), the last command at rest on a
  position-controlled one (the joint positions or the pose last written, zero rates: its
  servo's error, hence its torque, as it was; a press is held, not released).
  :meth:`SafetyLayer.resume` ends a stop (the loop resets the controller and ramps the
  reference from where the tool is: no kick).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError
from forceimpedance.robots.protocol import H_ROBOT_ERROR, H_WRENCH_STALE

# -- guard bits (the record's ``guard`` column) ------------------------------------------------
G_RATE = 1  #: a command step over the rate limit was limited
G_TORQUE_MAX = 2  #: the command was clipped to the peak torques
G_MISSED = 4  #: a state did not arrive: the last command held
G_STALE = 8  #: the wrench was stale or frozen for stale_after periods: stop
G_FORCE = 16  #: the measured force was over the hard limit: stop
G_INVALID = 32  #: a non-finite state, wrench or command: stop
G_STOP = 64  #: stopping or stopped
G_ROBOT = 128  #: the robot reported an error: stop
#: Missed states in a row held before a stop by default: libfranka's count (a robot that
#: never stops on its own, a UR, is stopped there too).
MAX_MISSED = 20
#: The guards' names, bit by bit (the record and the events name them).
GUARDS = {G_RATE: "rate", G_TORQUE_MAX: "torque_max", G_MISSED: "missed",
          G_STALE: "stale", G_FORCE: "force", G_INVALID: "invalid", G_STOP: "stop",
          G_ROBOT: "robot"}  # fmt: skip


@strict_kwargs
@dataclass(frozen=True)
class SafetyConfig:
    """The safety layer's settings.

    Parameters
    ----------
    enabled : bool
        False: the command goes to the robot as the law computed it (clipped to the peak
        torques); the simulator's plain runs.
    torque_rate : float or None
        Largest torque change per second [N m/s], > 0 (None: the robot's
        ``limits.torque_rate``).
    force_limit : float
        Hard limit on the measured force's norm [N], > 0 (inf: none).
    max_missed : int or None
        Missed states in a row held before a stop, >= 1 (None: :data:`MAX_MISSED`, or the
        robot's ``limits.max_missed`` when it stops sooner).
    stale_after : int
        Periods of a stale or frozen wrench before a stop, >= 1.
    stop_damping : float
        The stop's joint velocity decay rate [1/s], >= 0.
    """

    enabled: bool = True
    torque_rate: float | None = None
    force_limit: float = math.inf
    max_missed: int | None = None
    stale_after: int = 20
    stop_damping: float = 20.0

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise ParameterError(f"safety.enabled must be true or false, got {self.enabled!r}")
        if self.torque_rate is not None and not self.torque_rate > 0.0:
            raise ParameterError(f"safety.torque_rate must be > 0 N m/s (or None: the robot's), "
                                 f"got {self.torque_rate!r}")  # fmt: skip
        if not self.force_limit > 0.0:
            raise ParameterError(f"safety.force_limit must be > 0 N (inf: none), got "
                                 f"{self.force_limit!r}")  # fmt: skip
        for name in ("max_missed", "stale_after"):
            value = getattr(self, name)
            if value is None and name == "max_missed":
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"safety.{name} must be an integer >= 1, got {value!r}")
        if not (self.stop_damping >= 0.0 and math.isfinite(self.stop_damping)):
            raise ParameterError(f"safety.stop_damping must be finite and >= 0 1/s, got "
                                 f"{self.stop_damping!r}")  # fmt: skip


class SafetyLayer:
    """The guards of one task on one robot (module docstring).

    Parameters
    ----------
    config : SafetyConfig
        The settings.
    backend : RobotBackend
        The robot (its period, command kind, limits and, for a stop on a
        torque-controlled robot, dynamics).
    start : np.ndarray
        The command that holds the robot at the start (the rate limit's first reference).
    """

    def __init__(self, config: SafetyConfig, backend, start: np.ndarray):
        self.config = config
        self.backend = backend
        lim = backend.limits
        rate = config.torque_rate if config.torque_rate is not None else np.asarray(lim.torque_rate)
        self.step_max = np.broadcast_to(np.asarray(rate, float) * backend.period,
                                        (backend.n_joints,)).copy()  # fmt: skip
        self.torque_max = np.asarray(lim.torque_max, float)
        self.max_missed = (config.max_missed if config.max_missed is not None
                           else min(lim.max_missed, MAX_MISSED))  # fmt: skip
        self.torque = backend.command == "torque"
        self.noisy = bool(getattr(backend, "wrench_noisy", True))
        self.last = np.array(start, dtype=float)
        self.missed = 0
        self.stale = 0
        self._last_wrench = None
        self.stopped = False
        self.stop_reason = ""
        self._hold = None  # a position robot's command while stopped
        #: (time [s], guard name, what) of each guard's acting (a guard again after it
        #: stopped acting is a new event)
        self.events: list[tuple[float, str, str]] = []
        self._active = 0

    # -- stops ------------------------------------------------------------------------------
    def stop(self, t: float, reason: str, state=None) -> None:
        """Stop the task (the command goes to the hold; :meth:`resume` ends it).

        Parameters
        ----------
        t : float
            The time [s].
        reason : str
            Why (recorded).
        state : RobotState, optional
            The state at the stop (a position robot holds its posture or pose).
        """
        if self.stopped:
            return
        self.stopped = True
        self.stop_reason = reason
        self.events.append((t, "stop", reason))
        if not self.torque:  # hold the last command, at rest: the servo's error as it was
            self._hold = np.stack([self.last[0], np.zeros_like(self.last[1])])

    def resume(self, t: float) -> None:
        """End a stop (the task restarts from where the robot is).

        Parameters
        ----------
        t : float
            The time [s].
        """
        if self.stopped:
            self.events.append((t, "resume", self.stop_reason))
        self.stopped = False
        self.stop_reason = ""
        self.missed = self.stale = 0

    # -- the period's command -----------------------------------------------------------------
    def missed_state(self, t: float) -> tuple[np.ndarray, int]:
        """A period whose state did not arrive: the last command again, and the guard bits.

        Parameters
        ----------
        t : float
            The period's time [s].

        Returns
        -------
        command : np.ndarray
        guard : int
        """
        self.missed += 1
        bits = G_MISSED
        if self.missed >= self.max_missed:
            self.stop(t, f"{self.missed} states missed in a row")
        if self.stopped:
            bits |= G_STOP
        self._note(t, bits)
        return self.last, bits

    def check_state(self, state, force: float) -> int:
        """The state's guards (before the law runs): stale/frozen or invalid wrench, the
        hard force limit, a robot error; a stop when one trips.

        Parameters
        ----------
        state : RobotState
            The period's state.
        force : float
            The measured force's norm [N] (NaN: no valid sample).

        Returns
        -------
        int
            Guard bits.
        """
        t, cfg = state.t, self.config
        self.missed = 0
        bits = 0
        if not cfg.enabled:
            return 0
        w = state.wrench
        frozen = (self.noisy and self._last_wrench is not None
                  and np.array_equal(w, self._last_wrench))  # fmt: skip
        if state.health & H_WRENCH_STALE or frozen:
            self.stale += 1
        else:
            self.stale = 0
        self._last_wrench = w.copy()
        if self.stale >= cfg.stale_after:
            bits |= G_STALE
            self.stop(t, f"the wrench stale or frozen for {self.stale} periods", state)
        finite = math.isfinite(float(np.sum(state.q)) + float(np.sum(state.dq)))
        if not finite or not math.isfinite(force):
            bits |= G_INVALID
            self.stop(t, "a non-finite state or wrench", state)
        elif force > cfg.force_limit:
            bits |= G_FORCE
            self.stop(t, f"force {force:.4g} N over the hard limit {cfg.force_limit:g} N",
                      state)  # fmt: skip
        if state.health & H_ROBOT_ERROR:
            bits |= G_ROBOT
            self.stop(t, "the robot reported an error", state)
        return bits

    def command(self, state, command: np.ndarray | None, bits: int = 0) -> tuple[np.ndarray, int]:
        """The command to write this period.

        Parameters
        ----------
        state : RobotState
            The period's state.
        command : np.ndarray or None
            The law's command (None while stopped: the law did not run).
        bits : int
            The guard bits of :meth:`check_state`.

        Returns
        -------
        command : np.ndarray
            What to write.
        guard : int
            Guard bits.
        """
        cfg, t = self.config, state.t
        if command is not None and not np.all(np.isfinite(command)):
            if cfg.enabled:
                bits |= G_INVALID
                self.stop(t, "a non-finite command", state)
            else:
                raise ParameterError(f"the law's command at t={t:.4f} s is not finite")
        if self.stopped:
            bits |= G_STOP
            command = self._stop_command(state)
        if self.torque:
            out = command.copy()
            if cfg.enabled:
                step = out - self.last
                limited = np.clip(step, -self.step_max, self.step_max)
                if (limited != step).any():
                    bits |= G_RATE
                    out = self.last + limited
            clipped = np.clip(out, -self.torque_max, self.torque_max)
            if (clipped != out).any():
                bits |= G_TORQUE_MAX
            out = clipped
        else:
            out = np.array(command, dtype=float)
        self.last = out
        self._note(t, bits)
        return out, bits

    def _stop_command(self, state) -> np.ndarray:
        if not self.torque:
            return self._hold
        dyn = self.backend.dynamics()
        return dyn.bias() - dyn.mass() @ (self.config.stop_damping * state.dq)

    def _note(self, t: float, bits: int) -> None:
        new = bits & ~self._active
        for bit, name in GUARDS.items():
            if new & bit and bit != G_STOP:
                self.events.append((t, name, "acted"))
        self._active = bits

"""Faults between a robot and its controller, injected around any backend: what a real
network, sensor and real-time loop do that a simulator hides.

:class:`FaultyRobot` wraps a backend and, over given time windows, loses state packets (the
loop gets the last state flagged ``H_STATE_MISSED``: its safety layer holds the last
command), loses command packets (the robot repeats its last command and counts them:
libfranka stops after 20 in a row), freezes the wrench (the same sample again, unflagged:
a sensor that hangs), or adds a spike to it for one period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.robots.protocol import H_STATE_MISSED, RobotBackend, RobotState

KINDS = ("state_lost", "command_lost", "wrench_frozen", "wrench_spike")


@dataclass(frozen=True)
class RobotFault:
    """One injected fault.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    start : float
        Its first period [s], >= 0.
    duration : float
        How long [s], >= 0 (a spike lasts one period whatever this says).
    value : tuple of float
        ``wrench_spike``: the wrench added [N, N m], six values in the state's wrench frame.
    """

    kind: str
    start: float
    duration: float = 0.0
    value: tuple = (0.0,) * 6

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ParameterError(f"fault kind must be one of {', '.join(KINDS)}, got "
                                 f"{self.kind!r}")  # fmt: skip
        if not (math.isfinite(self.start) and self.start >= 0.0):
            raise ParameterError(f"fault start must be finite and >= 0 s, got {self.start!r}")
        if not (math.isfinite(self.duration) and self.duration >= 0.0):
            raise ParameterError(f"fault duration must be finite and >= 0 s, got "
                                 f"{self.duration!r}")  # fmt: skip
        if len(self.value) != 6 or not all(math.isfinite(v) for v in self.value):
            raise ParameterError(f"fault value must be 6 finite numbers [N, N m], got "
                                 f"{self.value!r}")  # fmt: skip

    def active(self, t: float, period: float) -> bool:
        """Whether the fault acts in a period.

        Parameters
        ----------
        t : float
            The period's time [s].
        period : float
            The robot's period [s] (a spike's length).

        Returns
        -------
        bool
        """
        if self.kind == "wrench_spike":
            return self.start <= t < self.start + period
        return self.start <= t < self.start + self.duration


class FaultyRobot(RobotBackend):
    """A backend with faults injected between it and the loop (module docstring).

    Parameters
    ----------
    backend : RobotBackend
        The robot.
    faults : tuple of RobotFault
        The faults.
    """

    def __init__(self, backend: RobotBackend, faults=()):
        self.inner = backend
        self.faults = tuple(faults)
        for f in self.faults:
            if not isinstance(f, RobotFault):
                raise ParameterError(f"faults must hold RobotFault objects, got {f!r}")
        self.name = f"{backend.name}+faults"
        self.period, self.n_joints = backend.period, backend.n_joints
        self.command, self.limits = backend.command, backend.limits
        self.wrench_noisy = getattr(backend, "wrench_noisy", True)
        self._last: RobotState | None = None
        self._frozen = None
        self._t = 0.0

    def _active(self, kind: str, t: float) -> RobotFault | None:
        for f in self.faults:
            if f.kind == kind and f.active(t, self.period):
                return f
        return None

    def _filter(self, state: RobotState) -> RobotState:
        t = self._t = state.t
        if self._active("state_lost", t) and self._last is not None:
            return replace(self._last, health=self._last.health | H_STATE_MISSED)
        if self._active("wrench_frozen", t):
            if self._frozen is None:
                self._frozen = (self._last or state).wrench.copy()
            state = replace(state, wrench=self._frozen.copy())
        else:
            self._frozen = None
        spike = self._active("wrench_spike", t)
        if spike is not None:
            state = replace(state, wrench=state.wrench + np.asarray(spike.value, float))
        self._last = state
        return state

    def connect(self) -> RobotState:
        """The robot's first state, through the faults.

        Returns
        -------
        RobotState
        """
        return self._filter(self.inner.connect())

    def read(self) -> RobotState:
        """The robot's next state, through the faults.

        Returns
        -------
        RobotState
        """
        return self._filter(self.inner.read())

    def write(self, command: np.ndarray) -> None:
        """The command to the robot, unless a ``command_lost`` fault drops it.

        Parameters
        ----------
        command : np.ndarray
            As the robot takes it.
        """
        if self._active("command_lost", self._t):
            return  # lost on the way: the robot repeats its last command
        self.inner.write(command)

    def close(self) -> None:
        """Close the robot."""
        self.inner.close()

    def dynamics(self):
        """The robot's dynamics.

        Returns
        -------
        Dynamics
        """
        return self.inner.dynamics()

    def kinematics(self):
        """The robot's kinematics.

        Returns
        -------
        Kinematics
        """
        return self.inner.kinematics()

    def __getattr__(self, name):  # the simulated robot's truth (contact force, ticks)
        if name in ("contact_force", "penetration", "ticks"):
            return getattr(self.inner, name)
        raise AttributeError(name)

"""The discrete-time controller object around :func:`controller_step`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.gains import ForceLoop, Impedance
from forceimpedance.controllers.packing import new_output, new_state, pack
from forceimpedance.kernels import controller as k

_F8 = np.dtype(np.float64)


@dataclass(frozen=True)
class ControllerState:
    """Internal state of a controller, per axis (copies).

    x_delta, v_delta : contact displacement [m] and its rate [m/s] (Fig. 2).
    u_push, u_pull : outputs of the push (<= 0) and pull (>= 0) limited integrators [m].
    force_integral, engaged : the baselines' force-error integral [N] and contact switch
        (1: force loop engaged); zero for the paper's controllers.
    """

    x_delta: np.ndarray
    v_delta: np.ndarray
    u_push: np.ndarray
    u_pull: np.ndarray
    force_integral: np.ndarray
    engaged: np.ndarray


@dataclass(frozen=True)
class ControllerOutput:
    """One step's output (views into the controller's buffer, overwritten each step).

    acc_ref : acceleration reference for the inner acceleration loop [m/s^2].
    x_ref, v_ref : compliant position and velocity references [m], [m/s], for robots
        that only accept position commands: ``xd + x_delta + u`` and ``vd + v_delta``.
    fault : fault bits per axis (0: none), see
        :func:`forceimpedance.kernels.controller.controller_step`:
        1 invalid inputs (outputs of the last valid step, state not advanced), 2 stale
        force sample, 4 force sensor saturated, 8 actuator saturated (integrators frozen),
        16 dropout beyond ``max_age`` periods (safe stop: braking to rest).
    """

    acc_ref: np.ndarray
    x_ref: np.ndarray
    v_ref: np.ndarray
    fault: np.ndarray


class Controller:
    """Base of the interaction controllers: n axes (1..6), fixed sample period.

    Not built directly: use :class:`ImpedanceController`, :class:`NewImpedanceController`
    or :class:`ForceImpedanceController`.
    """

    kind = "controller"
    #: True when fd is a desired force to track (the baselines), False when it is a limit.
    setpoint = False

    def __init__(
        self,
        period: float,
        free: Impedance,
        contact: Impedance,
        force_loop: ForceLoop | None,
        form: int,
        force_pi: tuple | None = None,
        switch: tuple | None = None,
        max_age: int = k.DEFAULT_MAX_AGE,
    ):
        self.period = v.positive("period", period)
        if isinstance(max_age, bool) or not isinstance(max_age, int) or max_age < 0:
            raise v.ParameterError(f"max_age must be an integer >= 0 (periods), got {max_age!r}")
        self.max_age = max_age
        n = max(free.n_axes, contact.n_axes)
        self.free = free.broadcast(n)
        self.contact = contact.broadcast(n)
        self.force_loop = force_loop.broadcast(n) if force_loop is not None else None
        force_gain = self.force_loop.KF if self.force_loop else np.zeros(n)
        alpha = self.force_loop.alpha if self.force_loop else np.zeros(n)
        self.n_axes = n
        self.params = pack(
            self.period,
            self.free.M, self.free.B, self.free.K,
            self.contact.M, self.contact.B, self.contact.K,
            force_gain, alpha, form, force_pi, switch, max_age,
        )  # fmt: skip
        self.params.setflags(write=False)
        self._s = new_state(n)
        self._out = new_output(n)
        self._shape = (n,)
        self._zeros = np.zeros(n)
        self._inf = np.full(n, np.inf)
        self.output = ControllerOutput(
            self._out["acc_ref"], self._out["x_ref"], self._out["v_ref"], self._out["fault"]
        )

    # -- state ---------------------------------------------------------------------
    @property
    def state(self) -> ControllerState:
        s = self._s
        return ControllerState(
            s["x_delta"].copy(), s["v_delta"].copy(), s["u_push"].copy(), s["u_pull"].copy(),
            s["force_integral"].copy(), s["engaged"].copy(),
        )  # fmt: skip

    @property
    def state_array(self) -> np.ndarray:
        """The kernel's state (live): one ``STATE`` record per axis, fields x_delta [m],
        v_delta [m/s], u_push [m], u_pull [m], force_integral [N], engaged, age [periods]
        (see :mod:`forceimpedance.kernels.controller`)."""
        return self._s

    @strict_kwargs
    def reset(self, x_delta=0.0, v_delta=0.0, u_push=0.0, u_pull=0.0) -> None:
        """Set the internal state (default: all zero, as before any contact; the baselines'
        force integral and contact switch are reset too)."""
        n = self.n_axes
        xs = v.axis_vector("x_delta", x_delta, v.finite, n)
        vs = v.axis_vector("v_delta", v_delta, v.finite, n)
        up = v.axis_vector("u_push", u_push, v.finite, n)
        ul = v.axis_vector("u_pull", u_pull, v.finite, n)
        if np.any(up > 0.0):
            raise v.ParameterError(f"u_push must be <= 0 (push integrator limit), got {up}")
        if np.any(ul < 0.0):
            raise v.ParameterError(f"u_pull must be >= 0 (pull integrator limit), got {ul}")
        s = self._s
        s["x_delta"] = xs
        s["v_delta"] = vs
        s["u_push"] = up
        s["u_pull"] = ul
        s["force_integral"] = 0.0
        s["engaged"] = 0.0
        s["age"] = 0.0

    # -- stepping ------------------------------------------------------------------
    def _vec(self, a, default):
        if a is None:
            return default
        if type(a) is np.ndarray and a.dtype is _F8 and a.shape == self._shape:
            return a  # the real-time path: the caller's own float64 arrays, used as they are
        return np.broadcast_to(np.asarray(a, dtype=float), self._shape).copy()

    def step(self, x, v, fe, xd, vd=None, ad=None, fd=None, health=None) -> ControllerOutput:
        """Advance one period.

        Parameters are per-axis arrays of length ``n_axes`` (scalars are broadcast):
        measured position ``x`` [m], velocity ``v`` [m/s], contact force ``fe`` [N]
        (positive when the environment pushes back); desired position, velocity and
        acceleration ``xd``, ``vd``, ``ad`` (default 0); force limit ``fd`` >= 0 [N]
        (default: none, i.e. +inf; ignored by the impedance controllers). For the baselines
        (``setpoint``) fd is the desired force (default 0). ``health``: per-axis bits from
        the drivers (``F_STALE`` 2: no new force sample; ``F_FORCE_SAT`` 4: force reading
        at the sensor's range; ``F_ACT_SAT`` 8: an actuator at its limit), default 0.

        Returns the :class:`ControllerOutput` views of this step.
        """
        z = self._zeros
        fd_default = self._zeros if self.setpoint else self._inf
        k.controller_step(
            self.params, self._s,
            self._vec(x, z), self._vec(v, z), self._vec(fe, z),
            self._vec(xd, z), self._vec(vd, z), self._vec(ad, z), self._vec(fd, fd_default),
            self._vec(health, z),
            self._out,
        )  # fmt: skip
        return self.output

    def __repr__(self) -> str:
        return f"{type(self).__name__}(period={self.period}, n_axes={self.n_axes})"

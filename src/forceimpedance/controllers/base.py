"""The discrete-time controller object around
:func:`forceimpedance.kernels.controller.controller_step`."""

from __future__ import annotations

import copy
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.gains import ForceLoop, Impedance, require_force_limited
from forceimpedance.controllers.packing import new_output, new_state, pack
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import controller as k

_F8 = np.dtype(np.float64)


@dataclass(frozen=True)
class ControllerState:
    """Internal state of a controller, per axis (copies, see :attr:`Controller.state`).

    Parameters
    ----------
    x_delta : np.ndarray
        Contact displacement [m] of the contact admittance (Fig. 2, eq. 5), one entry
        per axis.
    v_delta : np.ndarray
        Its rate [m/s].
    u_push, u_pull : np.ndarray
        Outputs of the push (<= 0) and pull (>= 0) limited integrators of the force loop
        [m] (Fig. 4, eq. 8).
    force_integral : np.ndarray
        The baselines' force-error integral ``I`` [N]; zero for the paper's controllers.
    engaged : np.ndarray
        The baselines' contact switch (1: force loop engaged, 0: released); zero for the
        paper's controllers.
    """

    x_delta: np.ndarray
    v_delta: np.ndarray
    u_push: np.ndarray
    u_pull: np.ndarray
    force_integral: np.ndarray
    engaged: np.ndarray


class ControllerOutput:
    """One step's output: views into the controller's buffer, overwritten by the next step
    (:meth:`copy` keeps one).

    Parameters
    ----------
    acc_ref : np.ndarray
        Acceleration reference for the inner acceleration loop [m/s^2]: eq. 2 for the
        conventional impedance, the law of Fig. 2 (eqs. 5-6) for the others, with the force
        loop's ``u`` added through ``Kx`` (Fig. 4).
    x_ref, v_ref : np.ndarray
        Compliant position and velocity references [m], [m/s], for robots that only accept
        position commands: ``xd + x_delta + u`` and ``vd + v_delta``.
    fault : np.ndarray
        The kernel's fault words per axis (float view of its record); read back through
        :attr:`fault` as integer bits (0: none), see
        :func:`forceimpedance.kernels.controller.controller_step`: ``F_INVALID`` 1 invalid
        inputs (outputs of the last valid step, state not advanced), ``F_STALE`` 2 stale
        force sample, ``F_FORCE_SAT`` 4 force sensor saturated, ``F_ACT_SAT`` 8 actuator
        saturated (integrators frozen), ``F_DROPOUT`` 16 dropout beyond ``max_age``
        periods (safe stop: braking to rest). The constants are exported by
        :mod:`forceimpedance.controllers`.
    """

    __slots__ = ("acc_ref", "x_ref", "v_ref", "_fault")

    def __init__(self, acc_ref: np.ndarray, x_ref: np.ndarray, v_ref: np.ndarray,
                 fault: np.ndarray):  # fmt: skip
        self.acc_ref = acc_ref
        self.x_ref = x_ref
        self.v_ref = v_ref
        self._fault = fault

    @property
    def fault(self) -> np.ndarray:
        """Fault bits per axis as integers [-] (a new array: ``out.fault & F_STALE`` works)."""
        return self._fault.astype(np.int64)

    def copy(self) -> ControllerOutput:
        """A snapshot that later steps do not overwrite.

        Returns
        -------
        ControllerOutput
            Its own copies of the four arrays.
        """
        return ControllerOutput(
            self.acc_ref.copy(), self.x_ref.copy(), self.v_ref.copy(), self._fault.copy()
        )

    def __repr__(self) -> str:
        return (
            f"ControllerOutput(acc_ref={self.acc_ref!r}, x_ref={self.x_ref!r}, "
            f"v_ref={self.v_ref!r}, fault={self.fault!r})"
        )


class Controller:
    """Base of the interaction controllers: n axes (1..6), fixed sample period.

    Not built directly: use :class:`~forceimpedance.controllers.laws.ImpedanceController`,
    :class:`~forceimpedance.controllers.laws.NewImpedanceController`,
    :class:`~forceimpedance.controllers.laws.ForceImpedanceController` or a baseline of
    :mod:`forceimpedance.controllers.baselines`.

    Parameters
    ----------
    period : float
        Sample period T [s], in [1e-6, 1] (a sampled force-control loop runs between
        1 MHz and 1 Hz).
    free : Impedance
        Free-space error dynamics ``Mx, Bx, Kx`` (eq. 6) [kg, N s/m, N/m].
    contact : Impedance
        Contact admittance ``Mf, Bf, Kf`` (eq. 5) [kg, N s/m, N/m]; a one-axis set is
        broadcast to the axes of ``free`` (and the other way round).
    force_loop : ForceLoop or None
        The limited-integrator force loop (eq. 8); None: no force loop.
    form : int
        Which law the kernel runs, a ``FORM_*`` code of
        :mod:`forceimpedance.kernels.controller`.
    force_pi : tuple, optional
        The baselines' force loop: per-axis (kp [-], ki [1/s], selection 1/0).
    switch : tuple, optional
        The baselines' contact switch: (f_on [N], f_off [N], release [m]).
    max_age : int
        Periods [-] of stale or invalid measurements ridden through before the safe stop,
        >= 0.
    adaptation : dict, optional
        The stiffness-adaptive loop's parameter fields (``FORM_ADAPTIVE``, see
        :func:`~forceimpedance.controllers.packing.pack`).

    Raises
    ------
    ParameterError
        If ``period`` is not in [1e-6, 1] s, ``max_age`` is not an integer >= 0, or the gain
        sets have incompatible numbers of axes.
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
        adaptation: dict | None = None,
    ):
        self.period = v.period("period", period)
        if isinstance(max_age, bool) or not isinstance(max_age, int) or max_age < 0:
            raise v.ParameterError(f"max_age must be an integer >= 0 (periods), got {max_age!r}")
        self.max_age = max_age
        for name, imp in (("free", free), ("contact", contact)):
            if not isinstance(imp, Impedance):
                raise v.ParameterError(
                    f"{name} must be an Impedance (M, B, K per axis), got {type(imp).__name__}"
                )
        n = max(free.n_axes, contact.n_axes)
        self.free = free.broadcast(n)
        self.contact = contact.broadcast(n)
        self.force_loop = force_loop.broadcast(n) if force_loop is not None else None
        force_gain = self.force_loop.KF if self.force_loop else np.zeros(n)
        # a force limit acts through Kx (Fig. 4) and integrates fe / Kf (eq. 8)
        limited = [i for i in range(n) if force_gain[i] > 0.0]
        require_force_limited(self.free, self.contact,
                              f"the force loop (KF > 0 on axis {limited})", limited)  # fmt: skip
        alpha = self.force_loop.alpha if self.force_loop else np.zeros(n)
        self.n_axes = n
        self.params = pack(
            self.period,
            self.free.M, self.free.B, self.free.K,
            self.contact.M, self.contact.B, self.contact.K,
            force_gain, alpha, form, force_pi, switch, max_age, adaptation,
        )  # fmt: skip
        self.params.setflags(write=False)
        self._s = new_state(n)
        self._out = new_output(n)
        self._shape = (n,)
        self._zeros = np.zeros(n)
        self._inf = np.full(n, np.inf)
        self._bind_output()

    def _bind_output(self) -> None:
        """Point :attr:`output` at this controller's own output record (views, which
        :meth:`step` overwrites in place)."""
        out = self._out
        self.output = ControllerOutput(out["acc_ref"], out["x_ref"], out["v_ref"], out["fault"])

    def __deepcopy__(self, memo):
        """A controller with a copy of this one's state and parameters, stepping on its own
        (its ``output`` views its own output record, not a copy of this one's)."""
        new = self.__class__.__new__(self.__class__)
        memo[id(self)] = new
        for name, value in self.__dict__.items():
            if name != "output":
                setattr(new, name, copy.deepcopy(value, memo))
        new._bind_output()
        return new

    def __getstate__(self) -> dict:
        """What pickling keeps: everything but :attr:`output`, whose views of the output
        record pickling would turn into detached copies (a controller whose ``step``
        returned its last output before pickling, whatever the input)."""
        state = self.__dict__.copy()
        state.pop("output", None)
        return state

    def __setstate__(self, state: dict) -> None:
        """Rebuild an unpickled controller: its state, parameters (read-only again, as
        built) and an :attr:`output` that views its own output record."""
        self.__dict__.update(state)
        self.params.setflags(write=False)
        self._bind_output()

    # -- state ---------------------------------------------------------------------
    @property
    def state(self) -> ControllerState:
        """Copy of the internal state, per axis (:class:`ControllerState`)."""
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
    def reset(
        self,
        x_delta: float | Sequence[float] = 0.0,
        v_delta: float | Sequence[float] = 0.0,
        u_push: float | Sequence[float] = 0.0,
        u_pull: float | Sequence[float] = 0.0,
    ) -> None:
        """Set the internal state (default: all zero, as before any contact).

        The baselines' force integral and contact switch, the age of the last valid
        sample and the adaptive loop's stiffness estimate (back to its prior) are reset
        too. A scalar is broadcast over the axes.

        Parameters
        ----------
        x_delta : float or sequence of float
            Contact displacement [m], finite.
        v_delta : float or sequence of float
            Its rate [m/s], finite.
        u_push : float or sequence of float
            Push integrator output [m], <= 0.
        u_pull : float or sequence of float
            Pull integrator output [m], >= 0.

        Raises
        ------
        ParameterError
            If a value is not finite, has the wrong number of axes, or an integrator is
            set beyond its clamp.
        """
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
        for name in s.dtype.names:  # every other field as before the first step (the
            s[name] = 0.0  # adaptive loop's estimate back to its prior, its filters empty)
        s["x_delta"] = xs
        s["v_delta"] = vs
        s["u_push"] = up
        s["u_pull"] = ul

    # -- stepping ------------------------------------------------------------------
    def _vec(self, a, default, name):
        if type(a) is np.ndarray and a.dtype is _F8 and a.shape == self._shape:
            return a  # the real-time path: the caller's own float64 arrays, used as they are
        if a is None:
            if default is None:
                raise ParameterError(f"{name} must be given (one value per axis), got None")
            return default
        try:
            return np.broadcast_to(np.asarray(a, dtype=float), self._shape).copy()
        except (TypeError, ValueError):
            shape = np.shape(a) if not isinstance(a, str) else "a string"
            raise ParameterError(
                f"{name} must be a number or {self.n_axes} numbers (one per axis), got {shape}"
            ) from None

    def step(
        self,
        x: float | np.ndarray,
        v: float | np.ndarray,
        fe: float | np.ndarray,
        xd: float | np.ndarray,
        vd: float | np.ndarray | None = None,
        ad: float | np.ndarray | None = None,
        fd: float | np.ndarray | None = None,
        health: float | np.ndarray | None = None,
    ) -> ControllerOutput:
        """Advance one period.

        Every input is a per-axis array of length ``n_axes`` or a scalar (broadcast).
        float64 arrays of the right shape are used as they are (the real-time path: no
        copy, no allocation). Invalid (non-finite) measurements do not raise: they are
        reported in ``fault`` and the state is not advanced.

        Parameters
        ----------
        x : float or np.ndarray
            Measured position [m].
        v : float or np.ndarray
            Measured velocity [m/s].
        fe : float or np.ndarray
            Measured contact force [N], positive when the environment pushes back.
        xd : float or np.ndarray
            Desired position [m].
        vd, ad : float or np.ndarray, optional
            Desired velocity [m/s] and acceleration [m/s^2] (default 0).
        fd : float or np.ndarray, optional
            Force limit [N], >= 0 (default: none, i.e. +inf; ignored by the impedance
            controllers). For the baselines (``setpoint``) the desired force (default 0).
        health : float or np.ndarray, optional
            Per-axis bits [-] from the drivers (default 0): ``F_STALE`` 2, no new force sample;
            ``F_FORCE_SAT`` 4, force reading at the sensor's range; ``F_ACT_SAT`` 8, an
            actuator at its limit.

        Returns
        -------
        ControllerOutput
            Views of this step's outputs (overwritten by the next step: ``.copy()`` to
            keep); ``fault`` as integer bits.
        """
        z = self._zeros
        fd_default = self._zeros if self.setpoint else self._inf
        vec = self._vec
        if health is not None:
            health = vec(health, z, "health")
            if not k.health_words_valid(health):
                raise ParameterError(
                    f"health must hold integer bit words 0..63 (F_STALE, F_FORCE_SAT, "
                    f"F_ACT_SAT), got {health.tolist()}"
                )
        k.controller_step(
            self.params, self._s,
            vec(x, None, "x"), vec(v, None, "v"), vec(fe, None, "fe"), vec(xd, None, "xd"),
            vec(vd, z, "vd"), vec(ad, z, "ad"), vec(fd, fd_default, "fd"),
            z if health is None else health,
            self._out,
        )  # fmt: skip
        return self.output

    def warmup(self) -> float:
        """Compile and run the law once so that the first real step is as fast as the rest.

        The kernels compile on first use (a few hundred ms, or a cache load); call this
        before a real-time loop starts. The controller's state and outputs are left as
        they were.

        Returns
        -------
        float
            Seconds the warm-up took [s] (mostly compilation or cache loading).

        Examples
        --------
        >>> import forceimpedance as fi
        >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(6), KF=40.0)
        >>> ctrl.warmup() >= 0.0
        True
        """
        t0 = time.perf_counter()
        state, out = self._s.copy(), self._out.copy()
        z = self._zeros
        health = np.zeros(self.n_axes)
        k.health_words_valid(health)
        try:
            k.controller_step(self.params, self._s, z, z, z, z, z, z, self._inf, health,
                              self._out)  # fmt: skip
        finally:
            self._s[...] = state
            self._out[...] = out
        return time.perf_counter() - t0

    def __repr__(self) -> str:
        return f"{type(self).__name__}(period={self.period}, n_axes={self.n_axes})"

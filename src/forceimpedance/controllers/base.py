"""The discrete-time controller object: a law (:mod:`forceimpedance.laws`) stepped by
:func:`forceimpedance.kernels.controller.controller_step`."""

from __future__ import annotations

import copy
import time

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.controllers.registry import Law, get
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import controller as k
from forceimpedance.kernels.jit import entry_point

_F8 = np.dtype(np.float64)


def _rt_array(name: str, a, shape: tuple) -> None:
    """Refuse ``a`` unless it is a float64, C-contiguous numpy array of ``shape``."""
    if (type(a) is not np.ndarray or a.dtype != _F8 or a.shape != shape
            or not a.flags.c_contiguous):  # fmt: skip
        got = (f"{a.dtype} {a.shape}{'' if a.flags.c_contiguous else ' not C-contiguous'}"
               if isinstance(a, np.ndarray) else type(a).__name__)  # fmt: skip
        raise ParameterError(f"{name} must be a float64 C-contiguous array of shape {shape} "
                             f"(preallocated, written in place), got {got}")  # fmt: skip


class ControllerState:
    """Copies of a controller's state, per axis: one attribute per field of its law's
    ``STATE`` record but the header's ``age`` (see :attr:`Controller.state`).

    For the paper's controllers: ``x_delta`` [m] and ``v_delta`` [m/s], the contact
    displacement of the admittance (Fig. 2, eq. 5) and its rate, ``u_push`` (<= 0) and
    ``u_pull`` (>= 0) [m], the limited integrators (Fig. 4, eq. 8); for the baselines
    ``force_integral`` [N] and ``engaged`` (1: force loop engaged); the adaptive law adds
    its estimate and filters.

    Parameters
    ----------
    fields : mapping of str to np.ndarray
        Field name -> one value per axis.
    """

    __slots__ = ("_fields",)

    def __init__(self, fields: dict):
        object.__setattr__(self, "_fields", dict(fields))

    def __getattr__(self, name: str) -> np.ndarray:
        if name.startswith("__") or name == "_fields":
            raise AttributeError(name)
        try:
            return self._fields[name]
        except KeyError:
            raise AttributeError(f"this law's state has no field {name!r} (it has "
                                 f"{', '.join(self._fields)})") from None  # fmt: skip

    def __setattr__(self, name, value):
        raise AttributeError("ControllerState is a read-only copy (Controller.reset sets "
                             "the state)")  # fmt: skip

    @property
    def names(self) -> tuple[str, ...]:
        """The field names, in the record's order."""
        return tuple(self._fields)

    def __repr__(self) -> str:
        body = ", ".join(f"{k}={v!r}" for k, v in self._fields.items())
        return f"ControllerState({body})"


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
    """Base of the interaction controllers: a law (:mod:`forceimpedance.laws`), n axes
    (1..6), a fixed sample period.

    Not built directly: use :class:`~forceimpedance.ImpedanceController`,
    :class:`~forceimpedance.NewImpedanceController`,
    :class:`~forceimpedance.ForceImpedanceController`, a baseline, or a law's ``build``.
    A law of one's own subclasses this with its parameter records.

    Parameters
    ----------
    period : float
        Sample period T [s], in [1e-6, 1] (a sampled force-control loop runs between
        1 MHz and 1 Hz).
    law : Law
        The control law (:class:`forceimpedance.laws.Law`).
    params : np.ndarray
        The law's ``PARAMS`` records, one per axis (1..6), its header filled
        (``max_age``, ``Mx``, ``Bx``); copied and made read-only.

    Raises
    ------
    ParameterError
        If ``period`` is not in [1e-6, 1] s, ``params`` is not ``law``'s records, or the
        header's ``max_age`` is not an integer >= 0.
    """

    kind = "controller"

    def __init__(self, period: float, law, params: np.ndarray):
        self.period = v.period("period", period)
        if not isinstance(law, Law):
            raise ParameterError(f"law must be a forceimpedance.laws.Law, got {law!r}")
        if not isinstance(params, np.ndarray) or params.dtype != law.params or params.ndim != 1:
            got = getattr(params, "dtype", type(params))
            raise ParameterError(f"params must be a 1-d array of law {law.name}'s PARAMS "
                                 f"records, got {got}")  # fmt: skip
        if not 1 <= params.shape[0] <= 6:
            raise ParameterError(f"a controller has 1 to 6 axes, got {params.shape[0]}")
        age = params["max_age"]
        if np.any((age < 0) | (age != np.floor(age))):
            raise ParameterError(f"max_age must be an integer >= 0 (periods), got {age}")
        self.law = law
        self.max_age = int(age[0])
        n = params.shape[0]
        self.n_axes = n
        self._p = np.ascontiguousarray(params).copy()
        self._s = np.zeros(n, dtype=law.state)
        self._out = np.zeros(n, dtype=k.OUTPUT)
        self._bind_rows()
        self._shape = (n,)
        self._zeros = np.zeros(n)
        self._inf = np.full(n, np.inf)
        self._bind_output()

    @property
    def params(self) -> np.ndarray:
        """The law's parameter records, one per axis (a read-only view)."""
        view = self._p.view()
        view.setflags(write=False)
        return view

    @params.setter
    def params(self, records: np.ndarray) -> None:
        """Replace the parameter records (same law, same number of axes), e.g. a copy
        with one field changed; the state is kept."""
        if (not isinstance(records, np.ndarray) or records.dtype != self.law.params
                or records.shape != self._p.shape):  # fmt: skip
            raise ParameterError(f"params must be {self.n_axes} records of law "
                                 f"{self.law.name}'s PARAMS, got {records!r}")  # fmt: skip
        self._p = np.ascontiguousarray(records).copy()
        self._bind_rows()

    @property
    def setpoint(self) -> bool:
        """True when fd is a desired force to track (the baselines), False when it is a
        limit."""
        return self.law.setpoint

    def _bind_rows(self) -> None:
        """The float64 matrix views of the records that the compiled step takes."""
        self._p_rows = k.rows(self._p)
        self._s_rows = k.rows(self._s)
        self._o_rows = k.rows(self._out)
        self._entry = None  # the compiled step for these arrays, bound at the first step
        # the tables' addresses, which the steppers of realtime_step read at every call
        self._p_addr = self._p_rows.ctypes.data
        self._s_addr = self._s_rows.ctypes.data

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
            if name not in ("output", "law", "_entry") and not name.endswith("_rows"):
                setattr(new, name, copy.deepcopy(value, memo))
        new.law = self.law
        new._bind_rows()
        new._bind_output()
        return new

    def __getstate__(self) -> dict:
        """What pickling keeps: everything but :attr:`output`, whose views of the output
        record pickling would turn into detached copies (a controller whose ``step``
        returned its last output before pickling, whatever the input)."""
        state = {n: x for n, x in self.__dict__.items()
                 if n not in ("output", "law", "_entry") and not n.endswith("_rows")}  # fmt: skip
        state["law"] = (self.law.name, self.law.module)
        return state

    def __setstate__(self, state: dict) -> None:
        """Rebuild an unpickled controller: its state, parameters (read-only again, as
        built) and an :attr:`output` that views its own output record."""
        name, module = state.pop("law")
        self.__dict__.update(state)
        self.law = get(name, module)
        self._bind_rows()
        self._bind_output()

    # -- state ---------------------------------------------------------------------
    @property
    def state(self) -> ControllerState:
        """Copy of the internal state, per axis (:class:`ControllerState`: the law's state
        fields)."""
        s = self._s
        return ControllerState({n: s[n].copy() for n in s.dtype.names[1:]})

    @property
    def state_array(self) -> np.ndarray:
        """The law's state (live): one ``STATE`` record per axis, the header's ``age``
        [periods] first, then the law's fields (see its module in
        :mod:`forceimpedance.laws`)."""
        return self._s

    def reset(self, **fields) -> None:
        """Set the internal state: every field zero (as before any contact), then the given
        ones.

        Parameters
        ----------
        **fields : float or sequence of float
            State fields of the law (``state_array``'s names but ``age``) [the field's
            unit], finite, a scalar broadcast over the axes.

        Raises
        ------
        ParameterError
            If a name is not a state field of the law, or a value is not finite or has
            the wrong number of axes.
        """
        names = self._s.dtype.names[1:]
        values = {}
        for name, value in fields.items():
            if name not in names:
                raise ParameterError(f"reset: {name!r} is not a state field of law "
                                     f"{self.law.name} ({', '.join(names)})")  # fmt: skip
            values[name] = v.axis_vector(name, value, v.finite, self.n_axes)
        s = self._s
        for name in s.dtype.names:
            s[name] = 0.0
        for name, value in values.items():
            s[name] = value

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
            Force limit [N], >= 0 on every axis (``inf``: no limit; ignored by the
            impedance controllers). For the baselines (``setpoint``) the desired force [N],
            >= 0 (default 0). **Not given, a limiting law runs with fd = +inf, that is
            with no force limit at all**: the force-impedance controllers then act as
            their impedance alone and press as hard as the reference asks. Pass the limit
            at every step when the force must be capped (a negative fd is refused, a NaN
            is an invalid input: ``F_INVALID``, the state not advanced).
        health : float or np.ndarray, optional
            Per-axis bits [-] from the drivers (default 0): ``F_STALE`` 2, no new force sample;
            ``F_FORCE_SAT`` 4, force reading at the sensor's range; ``F_ACT_SAT`` 8, an
            actuator at its limit.

        Returns
        -------
        ControllerOutput
            Views of this step's outputs (overwritten by the next step: ``.copy()`` to
            keep); ``fault`` as integer bits.

        Raises
        ------
        ParameterError
            If an input has the wrong number of axes or is not a number, ``x``, ``v``,
            ``fe`` or ``xd`` is None, ``health`` is not integer bit words 0..63, or ``fd``
            is negative on an axis (the state is then not advanced). The compiled guard
            behind :meth:`realtime_step` reports a negative fd as ``F_INVALID`` instead
            (a real-time loop does not raise).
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
        fd = vec(fd, fd_default, "fd")
        if fd.min() < 0.0:  # NaN compares False: left to the guard (F_INVALID)
            what = "the desired force" if self.setpoint else "the force limit; inf: no limit"
            raise ParameterError(f"fd must be >= 0 N on every axis ({what}), got {fd.tolist()}")
        self._kernel()(
            self.law.address, self._p_rows, self._s_rows,
            vec(x, None, "x"), vec(v, None, "v"), vec(fe, None, "fe"), vec(xd, None, "xd"),
            vec(vd, z, "vd"), vec(ad, z, "ad"), fd,
            z if health is None else health,
            self._o_rows,
        )  # fmt: skip
        return self.output

    def _kernel(self):
        """The compiled guard and law for this controller's arrays (bound once)."""
        if self._entry is None:
            z = self._zeros
            self._entry = entry_point(k.controller_step, (
                self.law.address, self._p_rows, self._s_rows, z, z, z, z, z, z, z, z,
                self._o_rows))  # fmt: skip
        return self._entry

    def realtime_step(self, x: np.ndarray, v: np.ndarray, fe: np.ndarray, xd: np.ndarray,
                      vd: np.ndarray, ad: np.ndarray, fd: np.ndarray, health: np.ndarray,
                      out: np.ndarray | None = None):  # fmt: skip
        """A stepper bound to preallocated arrays: a function of no arguments that
        advances the controller one period from the arrays' current values and writes its
        outputs into ``out``, allocating nothing (the real-time path).

        :meth:`step` checks and converts its arguments at every call and allocates a few
        Python objects doing so; the stepper checks the arrays once, here, and then calls
        the compiled guard and law (those of :meth:`step`: the same outputs and state, bit
        for bit) on their addresses. Write the new measurements and references into the
        arrays in place (``x[:] = ...``, ``np.copyto``) before each call. Without numba
        the stepper calls the kernel in the interpreter, which allocates.

        Parameters
        ----------
        x : np.ndarray
            Measured position [m], one per axis (float64, C-contiguous, shape
            ``(n_axes,)``, as every input below).
        v : np.ndarray
            Measured velocity [m/s].
        fe : np.ndarray
            Measured contact force [N], positive when the environment pushes back.
        xd, vd, ad : np.ndarray
            Desired position [m], velocity [m/s], acceleration [m/s^2].
        fd : np.ndarray
            Force limit [N], >= 0 (``inf``: none); for the baselines (``setpoint``) the
            desired force.
        health : np.ndarray
            Per-axis bits from the drivers [-] (``F_STALE`` 2, ``F_FORCE_SAT`` 4,
            ``F_ACT_SAT`` 8; 0: none). Not checked at each step as :meth:`step` checks
            it: a word that is not an integer in 0..63 counts as 0 (no bit).
        out : np.ndarray, optional
            Output rows, float64, C-contiguous, shape ``(n_axes, 4)``: per axis
            ``acc_ref`` [m/s^2], ``x_ref`` [m], ``v_ref`` [m/s] and the fault bits [-]
            (as floats), the columns of
            :data:`forceimpedance.kernels.controller.OUTPUT`. Default: the controller's
            own output record, so that :attr:`output` shows each step's values.

        Returns
        -------
        callable
            ``stepper()``, returning None. It holds references to the arrays (they stay
            valid while it lives) and reads the controller's parameter and state tables
            at each call (:attr:`params` replaced and :meth:`reset` apply to it).

        Raises
        ------
        ParameterError
            If an array is not float64, C-contiguous, of its shape, or ``out`` is not
            writeable.

        Examples
        --------
        >>> import numpy as np
        >>> import forceimpedance as fi
        >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(6), KF=40.0)
        >>> x, v, fe, xd, vd, ad, health = (np.zeros(6) for _ in range(7))
        >>> fd = np.full(6, 20.0)
        >>> step = ctrl.realtime_step(x, v, fe, xd, vd, ad, fd, health)
        >>> xd[:] = 1e-3  # the loop writes this period's values in place, then steps
        >>> step()
        >>> float(ctrl.output.acc_ref[0])  # Kx xd / Mx [m/s^2]
        0.9
        """
        n = self.n_axes
        inputs = {"x": x, "v": v, "fe": fe, "xd": xd, "vd": vd, "ad": ad, "fd": fd,
                  "health": health}  # fmt: skip
        for name, a in inputs.items():
            _rt_array(name, a, (n,))
        if out is None:
            out = self._o_rows
        else:
            _rt_array("out", out, (n, 4))
            if not out.flags.writeable:
                raise ParameterError("out must be writeable (the stepper writes its rows)")
        from forceimpedance.controllers import _rt_entry

        arrays = tuple(inputs.values())
        if _rt_entry.step_at is None:  # the interpreter: the kernel on the arrays
            law, kernel = self.law.address, k.controller_step

            def stepper() -> None:
                kernel(law, self._p_rows, self._s_rows, *arrays, out)

            return stepper
        law = self.law.address
        n_p, n_s = self._p_rows.shape[1], self._s_rows.shape[1]
        xa, va, fea, xda, vda, ada, fda, ha = (a.ctypes.data for a in arrays)
        o = out.ctypes.data
        args = (law, self._p_addr, self._s_addr, o, n, n_p, n_s, xa, va, fea, xda, vda, ada,
                fda, ha)  # fmt: skip
        entry = entry_point(_rt_entry.step_at, args)
        ctrl, keep = self, (arrays, out, self.law)

        def stepper() -> None:
            keep  # noqa: B018 - the arrays and the law's code stay alive with the stepper
            entry(law, ctrl._p_addr, ctrl._s_addr, o, n, n_p, n_s, xa, va, fea, xda, vda, ada,
                  fda, ha)  # fmt: skip

        return stepper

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
            self._kernel()(self.law.address, self._p_rows, self._s_rows, z, z, z, z, z, z,
                           self._inf, health, self._o_rows)  # fmt: skip
        finally:
            self._s[...] = state
            self._out[...] = out
        return time.perf_counter() - t0

    def __repr__(self) -> str:
        return f"{type(self).__name__}(period={self.period}, n_axes={self.n_axes})"

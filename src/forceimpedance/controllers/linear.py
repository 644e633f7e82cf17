"""A controller's law as linear maps, read off the law's own step (no second copy of it).

In the regime its law declares (:attr:`forceimpedance.laws.Law.linear`; for the paper's
laws: the push integrator active, below its clamp, and the pull integrator at rest), one
step of the law is affine in the regime's state (for the paper's laws
``s = [x_delta, v_delta, u_push]``) and the inputs ``w = [x, v, fe, xd, vd, ad, fd]``:

    s+ = A s + B w,        [acc_ref, x_ref, v_ref] = C s + D w

The columns are obtained by stepping the law from a baseline and from the baseline plus
one unit of each variable; since the map is affine, the differences are its coefficients
(to rounding). The analysis modules build their loops from these maps.

The steps are the law's own step function run in the interpreter (:func:`interpreted`:
the Python source of the compiled kernel, its compiled helpers resolved to theirs), as the
guard of :func:`~forceimpedance.kernels.controller.controller_step` calls it for valid,
fresh inputs: 11 steps of a few dozen floating-point operations need no compiler (loading
the compiled kernel took 0.3 to 0.7 s of a ``fic stability``). The same IEEE operations in
the same order, so the maps are the compiled kernel's to the bit (numba compiles without
fast-math: no reassociation, no fused multiply-add); ``compiled=True`` steps the kernel
itself (tests/test_discrete.py compares the two).
"""

from __future__ import annotations

import types

import numpy as np

from forceimpedance.controllers.registry import law_of
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import OUTPUT, S_AGE, controller_step, rows

INPUTS = ("x", "v", "fe", "xd", "vd", "ad", "fd")
OUTPUTS = ("acc_ref", "x_ref", "v_ref")


_INTERPRETED: dict = {}


def interpreted(func):
    """The Python function of a compiled kernel ``func``, every compiled function it calls
    through its globals or closure replaced by its own Python function (recursively): the
    kernel's source run in the interpreter, with no compiler involved.

    Parameters
    ----------
    func : callable
        A numba dispatcher (anything with ``py_func``) or a plain Python function (without
        numba the kernels are plain functions: returned with their callees resolved alike).

    Returns
    -------
    callable
        The interpreted function (cached per kernel).
    """
    py = getattr(func, "py_func", func)
    if not isinstance(py, types.FunctionType):
        return func
    found = _INTERPRETED.get(py)
    if found is not None:
        return found
    scope = dict(py.__globals__)
    closure = py.__closure__
    new = types.FunctionType(py.__code__, scope, py.__name__, py.__defaults__, closure)
    _INTERPRETED[py] = new  # before the callees: a recursive kernel finds itself
    for name in py.__code__.co_names:
        callee = scope.get(name)
        if hasattr(callee, "py_func"):
            scope[name] = interpreted(callee)
    if closure is not None and any(hasattr(c.cell_contents, "py_func") for c in closure
                                   if _filled(c)):  # fmt: skip
        cells = tuple(types.CellType(interpreted(c.cell_contents))
                      if _filled(c) and hasattr(c.cell_contents, "py_func") else c
                      for c in closure)  # fmt: skip
        new = types.FunctionType(py.__code__, scope, py.__name__, py.__defaults__, cells)
        _INTERPRETED[py] = new
    return new


def _filled(cell) -> bool:
    try:
        cell.cell_contents  # noqa: B018 - an empty cell raises
    except ValueError:
        return False
    return True


def step_once(params: np.ndarray, state: dict, inputs,
              compiled: bool = False) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """One step of the first axis of ``params``' law.

    Parameters
    ----------
    params : np.ndarray
        A law's ``PARAMS`` records (a controller's ``params``); the first axis is used.
    state : dict
        The state before the step, field -> value (the fields not named are 0).
    inputs : sequence of float
        ``[x, v, fe, xd, vd, ad, fd]`` [m, m/s, N, m, m/s, m/s^2, N], finite (``fd``
        >= 0): valid, fresh inputs, the only ones the linear analysis steps with.
    compiled : bool
        Step through the compiled guard and law (:func:`~forceimpedance.kernels.
        controller.controller_step`) instead of the law's step in the interpreter (the
        default: no compiler loaded; the same numbers).

    Returns
    -------
    next_state : np.void
        The law's state record after the step.
    outputs : (3,) array
        ``[acc_ref, x_ref, v_ref]``.
    """
    law = law_of(params)
    p = np.ascontiguousarray(params[:1]).copy()
    s = np.zeros(1, dtype=law.state)
    for name, value in state.items():
        s[name] = value
    out = np.zeros(1, dtype=OUTPUT)
    w = [float(x) for x in inputs]
    if compiled or not (all(np.isfinite(w)) and w[6] >= 0.0):
        args = [np.array([x]) for x in w]
        controller_step(law.address, rows(p), rows(s), *args, np.zeros(1), rows(out))
        return s[0], np.array([out[0][n] for n in OUTPUTS])
    sr = rows(s)
    sr[0, S_AGE] = 0.0  # the guard's bookkeeping for a valid, fresh sample
    # the law writes nothing when it overflows (status 1), as under the guard
    interpreted(law.step)(rows(p), sr, 0, *w, False, rows(out))
    return s[0], np.array([out[0][n] for n in OUTPUTS])


def _interpreted_runner(law, params, names, others, fallback):
    """``run(state, w) -> (next state of names, outputs)``: :func:`step_once`'s interpreted
    step on records allocated once (11 steps a map, 33 a gain set of the analysis), and
    ``fallback`` (the guard) for inputs it would refuse."""
    step = interpreted(law.step)
    p = rows(np.ascontiguousarray(params[:1]).copy())
    fields = law.state.names
    idx = [fields.index(n) for n in names]
    preset = [(fields.index(n), float(x)) for n, x in others.items()]
    out_idx = [OUTPUT.names.index(n) for n in OUTPUTS]
    srow = rows(np.zeros(1, dtype=law.state))
    orow = rows(np.zeros(1, dtype=OUTPUT))

    def run(state, w):
        w = [float(x) for x in w]
        if not (all(np.isfinite(w)) and w[6] >= 0.0):
            return fallback(state, w)
        srow[0, :] = 0.0  # age 0: the guard's bookkeeping for a valid, fresh sample
        orow[0, :] = 0.0
        for i, x in preset:
            srow[0, i] = x
        for i, x in zip(idx, state, strict=True):
            srow[0, i] = x
        step(p, srow, 0, *w, False, orow)
        return srow[0, idx].copy(), orow[0, out_idx].copy()

    return run


def linear_maps(params: np.ndarray, compiled: bool = False
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(A, B, C, D) of the first axis of ``params`` (a law's ``PARAMS`` records), read off
    the law's own step in its linear regime (:attr:`forceimpedance.laws.Law.linear`).

    Parameters
    ----------
    params : np.ndarray
        A law's ``PARAMS`` records (a controller's ``params``); only the first axis is
        read.
    compiled : bool
        Step the compiled kernel instead of the law's step in the interpreter
        (:func:`step_once`; the same maps, bit for bit).

    Returns
    -------
    a : (n, n) array
        State to next state, the regime's state (for the paper's laws
        ``[x_delta, v_delta, u_push]``).
    b : (n, 7) array
        Inputs ``[x, v, fe, xd, vd, ad, fd]`` to next state.
    c : (3, n) array
        State to outputs ``[acc_ref, x_ref, v_ref]``.
    d : (3, 7) array
        Inputs to outputs.

    Raises
    ------
    ParameterError
        If the law declares no linear regime.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.controllers.linear import linear_maps
    >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1))
    >>> a, b, c, d = linear_maps(ctrl.params)
    >>> round(float(d[0, 0]), 6)  # d acc_ref / d x = -Kx / Mx [1/s^2]
    -900.0
    """
    law = law_of(params)
    regime = law.linear
    if regime is None:
        raise ParameterError(f"law {law.name} declares no linear regime (Law.linear)")
    if regime.params:
        params = np.ascontiguousarray(params[:1]).copy()
        for name, value in regime.params.items():
            params[name] = value
    names = regime.state
    ns = len(names)
    s0 = np.array([float(regime.base_state.get(n, 0.0)) for n in names])
    w0 = np.array([float(regime.base_inputs.get(n, 0.0)) for n in INPUTS])
    others = {n: x for n, x in regime.base_state.items() if n not in names}

    def run(state, w):
        nxt, y = step_once(params, {**others, **dict(zip(names, state, strict=True))}, w,
                           True)  # fmt: skip
        return np.array([nxt[n] for n in names]), y

    if not compiled:  # step_once's interpreted step, its records made once
        run = _interpreted_runner(law, params, names, others, run)

    n0, y0 = run(s0, w0)
    a = np.zeros((ns, ns))
    c = np.zeros((3, ns))
    for j in range(ns):
        sj = s0.copy()
        sj[j] += 1.0
        n1, y1 = run(sj, w0)
        a[:, j] = n1 - n0
        c[:, j] = y1 - y0
    b = np.zeros((ns, 7))
    d = np.zeros((3, 7))
    for j in range(7):
        wj = w0.copy()
        wj[j] += 1.0
        n1, y1 = run(s0, wj)
        b[:, j] = n1 - n0
        d[:, j] = y1 - y0
    return a, b, c, d

"""A controller's law as linear maps, read off the law's own step (no second copy of it).

In the regime its law declares (:attr:`forceimpedance.laws.Law.linear`; for the paper's
laws: the push integrator active, below its clamp, and the pull integrator at rest), one
step of the law is affine in the regime's state (for the paper's laws
``s = [x_delta, v_delta, u_push]``) and the inputs ``w = [x, v, fe, xd, vd, ad, fd]``:

    s+ = A s + B w,        [acc_ref, x_ref, v_ref] = C s + D w

The columns are obtained by stepping the kernel from a baseline and from the baseline plus
one unit of each variable; since the map is affine, the differences are its coefficients
(to rounding). The analysis modules build their loops from these maps.
"""

from __future__ import annotations

import numpy as np

from forceimpedance.controllers.registry import law_of
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import OUTPUT, controller_step, rows

INPUTS = ("x", "v", "fe", "xd", "vd", "ad", "fd")
OUTPUTS = ("acc_ref", "x_ref", "v_ref")


def step_once(params: np.ndarray, state: dict, inputs) -> tuple[np.ndarray, np.ndarray]:
    """One step of the first axis of ``params``' law.

    Parameters
    ----------
    params : np.ndarray
        A law's ``PARAMS`` records (a controller's ``params``); the first axis is used.
    state : dict
        The state before the step, field -> value (the fields not named are 0).
    inputs : sequence of float
        ``[x, v, fe, xd, vd, ad, fd]`` [m, m/s, N, m, m/s, m/s^2, N].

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
    args = [np.array([float(x)]) for x in inputs]
    controller_step(law.address, rows(p), rows(s), *args, np.zeros(1), rows(out))
    return s[0], np.array([out[0][n] for n in OUTPUTS])


def linear_maps(params: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of the first axis of ``params`` (a law's ``PARAMS`` records), read off
    the law's own step in its linear regime (:attr:`forceimpedance.laws.Law.linear`).

    Parameters
    ----------
    params : np.ndarray
        A law's ``PARAMS`` records (a controller's ``params``); only the first axis is
        read.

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
        nxt, y = step_once(params, {**others, **dict(zip(names, state, strict=True))}, w)
        return np.array([nxt[n] for n in names]), y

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

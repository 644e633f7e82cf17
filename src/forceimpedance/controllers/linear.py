"""The controller's law as linear maps, read off the kernel itself (no second copy of it).

With the push integrator active (below its clamp) and the pull integrator at rest, one step
of :func:`forceimpedance.kernels.controller.controller_step` is affine in the state
``s = [x_delta, v_delta, u_push]`` and the inputs ``w = [x, v, fe, xd, vd, ad, fd]``:

    s+ = A s + B w,        [acc_ref, x_ref, v_ref] = C s + D w

The columns are obtained by stepping the kernel from a baseline and from the baseline plus
one unit of each variable; since the map is affine, the differences are its coefficients
(to rounding). The analysis modules build their loops from these maps.
"""

from __future__ import annotations

import numpy as np

from forceimpedance.controllers.packing import new_output, new_state
from forceimpedance.kernels.controller import controller_step

STATE = ("x_delta", "v_delta", "u_push")
INPUTS = ("x", "v", "fe", "xd", "vd", "ad", "fd")
OUTPUTS = ("acc_ref", "x_ref", "v_ref")


def _step(p, state3, w):
    s = new_state(1)
    for name, value in zip(STATE, state3, strict=True):
        s[name] = value
    out = new_output(1)
    args = [np.array([float(x)]) for x in w]
    controller_step(p, s, *args, np.zeros(1), out)
    return np.array([s[0][n] for n in STATE]), np.array([out[0][n] for n in OUTPUTS])


def linear_maps(params: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of the first axis of ``params`` (``PARAMS`` records).

    Parameters
    ----------
    params : np.ndarray
        ``PARAMS`` records of :mod:`forceimpedance.kernels.controller` (a controller's
        ``params``, or :func:`forceimpedance.controllers.packing.pack`'s result); only the
        first axis is read.

    Returns
    -------
    a : (3, 3) array
        State to next state, state ``[x_delta, v_delta, u_push]``.
    b : (3, 7) array
        Inputs ``[x, v, fe, xd, vd, ad, fd]`` to next state.
    c : (3, 3) array
        State to outputs ``[acc_ref, x_ref, v_ref]``.
    d : (3, 7) array
        Inputs to outputs.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.controllers.linear import linear_maps
    >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1))
    >>> a, b, c, d = linear_maps(ctrl.params)
    >>> round(float(d[0, 0]), 6)  # d acc_ref / d x = -Kx / Mx [1/s^2]
    -900.0
    """
    p = np.ascontiguousarray(params[:1])
    # baseline: the push integrator deep inside its active region, the pull one clamped at
    # rest by a large pushing force (a unit change of any variable keeps both regimes)
    s0 = np.array([0.0, 0.0, -1.0])
    w0 = np.array([0.0, 0.0, 1e3, 0.0, 0.0, 0.0, 0.0])
    n0, y0 = _step(p, s0, w0)
    a = np.zeros((3, 3))
    c = np.zeros((3, 3))
    for j in range(3):
        sj = s0.copy()
        sj[j] += 1.0
        n1, y1 = _step(p, sj, w0)
        a[:, j] = n1 - n0
        c[:, j] = y1 - y0
    b = np.zeros((3, 7))
    d = np.zeros((3, 7))
    for j in range(7):
        wj = w0.copy()
        wj[j] += 1.0
        n1, y1 = _step(p, s0, wj)
        b[:, j] = n1 - n0
        d[:, j] = y1 - y0
    return a, b, c, d

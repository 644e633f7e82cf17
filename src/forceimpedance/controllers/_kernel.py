"""The control laws of the paper, per axis, in one kernel.

Every controller of :mod:`forceimpedance.controllers` steps through :func:`controller_step`;
the simulators call the same function. Parameters are packed per axis in a row of ``p``
(columns below), the state in a row of ``s``: ``[x_delta, v_delta, u_push, u_pull]``.

Discretisation (period T): the controller's internal linear dynamics are discretised exactly
under a zero-order hold of the measured force over the period:

* the contact admittance ``Mf xD'' + Bf xD' + Kf xD = -fe`` (eq. 5, Fig. 2) by its matrix
  exponential (``P`` and ``G`` columns, computed once by :func:`pack`);
* each limited integrator ``u' = (KF/Kf) (f_limit - fe)`` (eq. 8) exactly, which for a held
  input is the rectangle rule, then clamped to its side (``u_push <= 0``, ``u_pull >= 0``).

The acceleration reference at sample k uses the state at k and the measurement at k, as the
continuous law does; the state is then advanced to k+1. As T -> 0 the sampled law tends to
the continuous one (``tests/test_controllers.py::test_discrete_converges_to_continuous``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from .._jit import kernel

# Columns of the parameter array.
MX, BX, KX, MF, BF, KF, GI, ALPHA, P00, P01, P10, P11, G0, G1, FORM = range(15)
N_PARAMS = 15
# State columns.
XD, VD, UP, UL = range(4)
N_STATE = 4
# Output columns: acceleration reference, compliant position and velocity references, and
# the fault flag (1: this step's inputs were not valid, the outputs are the last valid ones).
ACC, XC, VC, FAULT = range(4)
N_OUT = 4

# Forms of the acceleration law.
FORM_STRUCTURED = 0.0  # Figs. 2 and 4: free-space dynamics track xd + xD (+ u via Kx)
FORM_DIRECT = 1.0  # Fig. 1 / eq. 2, with the force loop entering through Kd (Fig. 5)


def pack(period, Mx, Bx, Kx, Mf, Bf, Kf, KF, alpha, form):
    """Parameter array (n_axes, N_PARAMS) with the ZOH admittance coefficients."""
    n = len(Mx)
    p = np.zeros((n, N_PARAMS))
    for i in range(n):
        a = np.array([[0.0, 1.0], [-Kf[i] / Mf[i], -Bf[i] / Mf[i]]])
        # Augmented exponential gives the state transition and the held-input gain at once.
        aug = np.zeros((3, 3))
        aug[:2, :2] = a
        aug[1, 2] = -1.0 / Mf[i]
        e = expm(aug * period)
        p[i] = (
            Mx[i], Bx[i], Kx[i], Mf[i], Bf[i], Kf[i],
            period * KF[i] / Kf[i], alpha[i],
            e[0, 0], e[0, 1], e[1, 0], e[1, 1], e[0, 2], e[1, 2],
            form,
        )  # fmt: skip
    return p


@kernel
def controller_step(p, s, x, v, fe, xd, vd, ad, fd, out):
    """Advance every axis by one period.

    Parameters
    ----------
    p : (n, N_PARAMS) array, from :func:`pack`.
    s : (n, 4) array, state, updated in place.
    x, v : (n,) arrays, measured position [m] and velocity [m/s].
    fe : (n,) array, measured contact force, positive pushing back [N].
    xd, vd, ad : (n,) arrays, desired position, velocity, acceleration.
    fd : (n,) array, force limit >= 0 [N].
    out : (n, 4) array, written: acceleration reference [m/s^2], compliant position
        reference [m], compliant velocity reference [m/s], fault flag.

    Invalid inputs on an axis (a non-finite measurement or reference, fd NaN or < 0, or
    finite values so large that the law overflows): that axis keeps its outputs of the last
    valid step (zero before any), its state is not advanced, and its fault flag is 1; the
    next valid step goes on as if the invalid one had not happened. So the controller never
    emits a non-finite command.
    """
    for i in range(p.shape[0]):
        if not (
            math.isfinite(x[i]) and math.isfinite(v[i]) and math.isfinite(fe[i])
            and math.isfinite(xd[i]) and math.isfinite(vd[i]) and math.isfinite(ad[i])
            and fd[i] >= 0.0
        ):  # fmt: skip
            out[i, FAULT] = 1.0
            continue
        x_d = s[i, XD]
        v_d = s[i, VD]
        u = s[i, UP] + s[i, UL]
        f = fe[i]
        if p[i, FORM] == FORM_DIRECT:
            # eq. 2, plus the force-loop output through Kd (Fig. 5):
            # Md e'' + Bd e' + Kd e = -fe + Kd u
            acc = (
                ad[i] + (-f + p[i, BX] * (vd[i] - v[i]) + p[i, KX] * (xd[i] + u - x[i])) / p[i, MX]
            )
        else:
            # eq. 5 (Fig. 2): contact admittance driven by the force
            a_d = (-f - p[i, BF] * v_d - p[i, KF] * x_d) / p[i, MF]
            # eq. 6 with the force loop (Fig. 4, eq. 7): track xd + xD, u through Kx only
            acc = (
                ad[i]
                + a_d
                + (p[i, BX] * (vd[i] + v_d - v[i]) + p[i, KX] * (xd[i] + x_d + u - x[i])) / p[i, MX]
            )
        xc = xd[i] + x_d + u
        vc = vd[i] + v_d
        # Exact ZOH update of the admittance (eq. 5).
        xn = p[i, P00] * x_d + p[i, P01] * v_d + p[i, G0] * f
        vn = p[i, P10] * x_d + p[i, P11] * v_d + p[i, G1] * f
        # eq. 8: one-sided limited integrators of the force error divided by Kf.
        up = min(0.0, s[i, UP] + p[i, GI] * (fd[i] - f))
        ul = max(0.0, s[i, UL] + p[i, GI] * (-p[i, ALPHA] * fd[i] - f))
        if not (
            math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc) and math.isfinite(xn)
            and math.isfinite(vn) and math.isfinite(up) and math.isfinite(ul)
        ):  # fmt: skip
            out[i, FAULT] = 1.0  # finite inputs so large that the law overflows: hold too
            continue
        out[i, ACC] = acc
        out[i, XC] = xc
        out[i, VC] = vc
        out[i, FAULT] = 0.0
        s[i, XD] = xn
        s[i, VD] = vn
        s[i, UP] = up
        s[i, UL] = ul

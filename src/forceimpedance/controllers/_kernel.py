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

The baselines of :mod:`.baselines` (hybrid, parallel, force-tracking impedance) step through
the same function, with their own forms: a PI force loop ``kp ef + I``, ``I' = ki ef``,
``ef = fd - fe`` (fd is then a desired force, not a limit), engaged on the selected axes by a
contact switch with hysteresis (state ``MODE``): engaged when ``|fe| >= f_on``, released when
``|fe| < f_off`` or, where fd > 0, when the reference has withdrawn more than ``release``
behind the measured position. The integral ``I`` is zero while released.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from .._jit import kernel

# Columns of the parameter array (the last six are the baselines' force loop and switch).
MX, BX, KX, MF, BF, KF, GI, ALPHA, P00, P01, P10, P11, G0, G1, FORM = range(15)
KPF, KIF, SEL, FON, FOFF, REL = range(15, 21)
N_PARAMS = 21
# State columns: the paper's controllers use the first four, the baselines the last two
# (force-error integral [N], contact switch: 1 engaged).
XD, VD, UP, UL, IF, MODE = range(6)
N_STATE = 6
# Output columns: acceleration reference, compliant position and velocity references, and
# the fault flag (1: this step's inputs were not valid, the outputs are the last valid ones).
ACC, XC, VC, FAULT = range(4)
N_OUT = 4

# Forms of the acceleration law.
FORM_STRUCTURED = 0.0  # Figs. 2 and 4: free-space dynamics track xd + xD (+ u via Kx)
FORM_DIRECT = 1.0  # Fig. 1 / eq. 2, with the force loop entering through Kd (Fig. 5)
FORM_HYBRID = 2.0  # Raibert-Craig: selected axes switch from position to force control
FORM_PARALLEL = 3.0  # Chiaverini-Sciavicco: PD position loop plus PI force loop
FORM_TRACKING = 4.0  # force-tracking impedance: impedance about an adapted reference


def pack(period, Mx, Bx, Kx, Mf, Bf, Kf, KF, alpha, form, force_pi=None, switch=None):
    """Parameter array (n_axes, N_PARAMS) with the ZOH admittance coefficients.

    ``force_pi``: (kp, ki, selection) per-axis arrays of the baselines' force loop;
    ``switch``: (f_on, f_off, release) of their contact switch."""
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
            form, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        )  # fmt: skip
    if force_pi is not None:
        kp, ki, sel = force_pi
        p[:, KPF] = kp
        p[:, KIF] = period * np.asarray(ki)
        p[:, SEL] = sel
        p[:, FON], p[:, FOFF], p[:, REL] = switch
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
        form = p[i, FORM]
        if form >= FORM_HYBRID:
            _baseline_axis(p, s, i, x[i], v[i], fe[i], xd[i], vd[i], ad[i], fd[i], out)
            continue
        x_d = s[i, XD]
        v_d = s[i, VD]
        u = s[i, UP] + s[i, UL]
        f = fe[i]
        if form == FORM_DIRECT:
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


@kernel
def _baseline_axis(p, s, i, x, v, f, xd, vd, ad, fd, out):
    """One axis of a baseline (hybrid, parallel, force-tracking impedance); inputs valid."""
    mx, bx, kx = p[i, MX], p[i, BX], p[i, KX]
    engaged = s[i, MODE]
    integral = s[i, IF]
    if p[i, SEL] != 0.0:
        if engaged == 0.0:
            if abs(f) >= p[i, FON]:
                engaged = 1.0
                integral = 0.0
        elif abs(f) < p[i, FOFF] or (fd > 0.0 and xd < x - p[i, REL]):
            engaged = 0.0
            integral = 0.0
    ef = fd - f
    pi = p[i, KPF] * ef + integral if engaged != 0.0 else 0.0
    form = p[i, FORM]
    if form == FORM_HYBRID:
        if engaged != 0.0:
            # force control on the selected axis: Mx a = kp ef + I - Bx v
            acc = (pi - bx * v) / mx
            xc = x + pi / kx
            vc = 0.0
        else:
            # position control: Mx (a - ad) = Bx (vd - v) + Kx (xd - x)
            acc = ad + (bx * (vd - v) + kx * (xd - x)) / mx
            xc = xd
            vc = vd
    elif form == FORM_PARALLEL:
        # Mx (a - ad) = Bx (vd - v) + Kx (xd - x) + kp ef + I
        acc = ad + (bx * (vd - v) + kx * (xd - x) + pi) / mx
        xc = xd + pi / kx
        vc = vd
    else:
        # Md (a - ad) = -fe + Bd (vd - v) + Kd (xd + rho - x), Kd rho = kp ef + I
        acc = ad + (-f + bx * (vd - v) + kx * (xd - x) + pi) / mx
        xc = xd + pi / kx
        vc = vd
    integral_next = integral + p[i, KIF] * ef if engaged != 0.0 else 0.0
    if not (
        math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc)
        and math.isfinite(integral_next)
    ):  # fmt: skip
        out[i, FAULT] = 1.0
        return
    out[i, ACC] = acc
    out[i, XC] = xc
    out[i, VC] = vc
    out[i, FAULT] = 0.0
    s[i, IF] = integral_next
    s[i, MODE] = engaged

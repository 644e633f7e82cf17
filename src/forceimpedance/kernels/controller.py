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

from forceimpedance.kernels.jit import kernel

# Columns of the parameter array (the last six are the baselines' force loop and switch).
MX, BX, KX, MF, BF, KF, GI, ALPHA, P00, P01, P10, P11, G0, G1, FORM = range(15)
KPF, KIF, SEL, FON, FOFF, REL = range(15, 21)
MAXAGE = 21  # controller periods of stale or invalid data tolerated before the safe stop
N_PARAMS = 22
# State columns: the paper's controllers use the first four, the baselines IF and MODE
# (force-error integral [N], contact switch: 1 engaged); AGE counts the periods since the
# last valid fresh measurement (every controller).
XD, VD, UP, UL, IF, MODE, AGE = range(7)
N_STATE = 7
# Output columns: acceleration reference, compliant position and velocity references, and
# the fault bits below (0: none).
ACC, XC, VC, FAULT = range(4)
N_OUT = 4
# Bits of the health input (set by the sensor and actuator drivers) and of the fault output.
F_INVALID = 1  # output: a non-finite or out-of-range input this step (outputs held)
F_STALE = 2  # health: the force sensor delivered no new sample (its last one is used)
F_FORCE_SAT = 4  # health: the force reading is at the sensor's range (a lower bound)
F_ACT_SAT = 8  # health: an actuator was at its limit (the integrators are frozen)
F_DROPOUT = 16  # output: stale or invalid for more than MAXAGE periods: safe stop
HEALTH_BITS = F_STALE | F_FORCE_SAT | F_ACT_SAT
DEFAULT_MAX_AGE = 5  # periods (10 ms at 500 Hz)

# Forms of the acceleration law.
FORM_STRUCTURED = 0.0  # Figs. 2 and 4: free-space dynamics track xd + xD (+ u via Kx)
FORM_DIRECT = 1.0  # Fig. 1 / eq. 2, with the force loop entering through Kd (Fig. 5)
FORM_HYBRID = 2.0  # Raibert-Craig: selected axes switch from position to force control
FORM_PARALLEL = 3.0  # Chiaverini-Sciavicco: PD position loop plus PI force loop
FORM_TRACKING = 4.0  # force-tracking impedance: impedance about an adapted reference


@kernel
def controller_step(p, s, x, v, fe, xd, vd, ad, fd, health, out):
    """Advance every axis by one period.

    Parameters
    ----------
    p : (n, N_PARAMS) array, from :func:`pack`.
    s : (n, N_STATE) array, state, updated in place.
    x, v : (n,) arrays, measured position [m] and velocity [m/s].
    fe : (n,) array, measured contact force, positive pushing back [N].
    xd, vd, ad : (n,) arrays, desired position, velocity, acceleration.
    fd : (n,) array, force limit >= 0 [N].
    health : (n,) array, bits from the drivers: ``F_STALE``, ``F_FORCE_SAT``, ``F_ACT_SAT``.
    out : (n, 4) array, written: acceleration reference [m/s^2], compliant position
        reference [m], compliant velocity reference [m/s], fault bits.

    Faults, per axis (the fault output is the sum of the bits):

    * invalid inputs (a non-finite measurement or reference, fd NaN or < 0, or finite
      values so large that the law overflows), ``F_INVALID``: the axis keeps its outputs
      of the last valid step (zero before any) and its state is not advanced; the next
      valid step goes on as if the invalid one had not happened;
    * a stale force sample, ``F_STALE``: the law runs on the last sample (a dropout of up
      to ``MAXAGE`` periods is ridden through);
    * stale or invalid for more than ``MAXAGE`` periods in a row, ``F_DROPOUT``: safe
      stop, ``acc_ref = -(Bx/Mx) v`` (the axis brakes to rest where it is; 0 if that is
      not finite), ``v_ref = 0``, ``x_ref`` held, state frozen, until valid fresh data
      returns;
    * force reading saturated, ``F_FORCE_SAT``: reported; the law runs on the clipped
      reading, a lower bound of the true force: with a sensor range above fd the force
      loop keeps withdrawing;
    * actuator saturated, ``F_ACT_SAT``: reported; the integrators (eq. 8, and the
      baselines' force integral) are frozen while it lasts (no windup).

    So the controller never emits a non-finite command.
    """
    for i in range(p.shape[0]):
        h = health[i]
        bits = int(h) if 0.0 <= h < 64.0 else 0
        flags = float(bits & HEALTH_BITS)
        valid = (
            math.isfinite(x[i]) and math.isfinite(v[i]) and math.isfinite(fe[i])
            and math.isfinite(xd[i]) and math.isfinite(vd[i]) and math.isfinite(ad[i])
            and fd[i] >= 0.0
        )  # fmt: skip
        if valid and (bits & F_STALE) == 0:
            s[i, AGE] = 0.0
        else:
            s[i, AGE] += 1.0
        if s[i, AGE] > p[i, MAXAGE]:
            brake = -p[i, BX] / p[i, MX] * v[i]
            out[i, ACC] = brake if math.isfinite(brake) else 0.0
            out[i, VC] = 0.0
            out[i, FAULT] = flags + F_DROPOUT + (0.0 if valid else F_INVALID)
            continue
        if not valid:
            out[i, FAULT] = flags + F_INVALID
            continue
        freeze = (bits & F_ACT_SAT) != 0
        form = p[i, FORM]
        if form >= FORM_HYBRID:
            acc, xc, vc, integral, engaged = _baseline_law(
                form,
                p[i, MX],
                p[i, BX],
                p[i, KX],
                p[i, KPF],
                p[i, KIF],
                p[i, SEL],
                p[i, FON],
                p[i, FOFF],
                p[i, REL],
                s[i, MODE],
                s[i, IF],
                x[i],
                v[i],
                fe[i],
                xd[i],
                vd[i],
                ad[i],
                fd[i],
                freeze,
            )
            if not (
                math.isfinite(acc)
                and math.isfinite(xc)
                and math.isfinite(vc)
                and math.isfinite(integral)
            ):
                out[i, FAULT] = flags + F_INVALID
                continue
            out[i, ACC] = acc
            out[i, XC] = xc
            out[i, VC] = vc
            out[i, FAULT] = flags
            s[i, IF] = integral
            s[i, MODE] = engaged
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
        if freeze:
            up = s[i, UP]
            ul = s[i, UL]
        else:
            up = min(0.0, s[i, UP] + p[i, GI] * (fd[i] - f))
            ul = max(0.0, s[i, UL] + p[i, GI] * (-p[i, ALPHA] * fd[i] - f))
        if not (
            math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc) and math.isfinite(xn)
            and math.isfinite(vn) and math.isfinite(up) and math.isfinite(ul)
        ):  # fmt: skip
            out[i, FAULT] = flags + F_INVALID  # finite inputs so large the law overflows: hold
            continue
        out[i, ACC] = acc
        out[i, XC] = xc
        out[i, VC] = vc
        out[i, FAULT] = flags
        s[i, XD] = xn
        s[i, VD] = vn
        s[i, UP] = up
        s[i, UL] = ul


@kernel
def _baseline_law(
    form,
    mx,
    bx,
    kx,
    kpf,
    kif,
    sel,
    fon,
    foff,
    rel,
    engaged,
    integral,
    x,
    v,
    f,
    xd,
    vd,
    ad,
    fd,
    freeze,
):
    """One axis of a baseline (hybrid, parallel, force-tracking impedance), inputs valid:
    returns (acc, x_ref, v_ref, next integral, next switch state)."""
    if sel != 0.0:
        if engaged == 0.0:
            if abs(f) >= fon:
                engaged = 1.0
                integral = 0.0
        elif abs(f) < foff or (fd > 0.0 and xd < x - rel):
            engaged = 0.0
            integral = 0.0
    ef = fd - f
    pi = kpf * ef + integral if engaged != 0.0 else 0.0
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
    if engaged == 0.0:
        integral_next = 0.0
    elif freeze:
        integral_next = integral
    else:
        integral_next = integral + kif * ef
    return acc, xc, vc, integral_next, engaged

"""The control laws of the paper and the baselines, per axis, in one kernel.

Every controller of :mod:`forceimpedance.controllers` steps through :func:`controller_step`;
the simulators call the same function. Per axis, one record of each layout below:

* ``PARAMS`` (constant, :func:`forceimpedance.controllers.packing.pack`): the free-space
  impedance ``Mx, Bx, Kx``, the contact impedance ``Mf, Bf, Kf``, the force loop, the exact
  zero-order-hold coefficients of the contact admittance, the baselines' PI loop and contact
  switch, the tolerated age of the measurements and the form of the law (``FORM_*``);
* ``STATE`` (advanced in place): the contact displacement and its rate, the two limited
  integrators, the baselines' force integral and switch, the age of the last valid sample;
* ``OUTPUT`` (written): the acceleration reference, the compliant references, fault bits.

Discretisation (period T): the controller's internal linear dynamics are discretised exactly
under a zero-order hold of the measured force over the period:

* the contact admittance ``Mf xD'' + Bf xD' + Kf xD = -fe`` (eq. 5, Fig. 2) by its matrix
  exponential (fields ``p00 .. p11``, ``g0``, ``g1``);
* each limited integrator ``u' = (KF/Kf) (f_limit - fe)`` (eq. 8) exactly, which for a held
  input is the rectangle rule (gain ``gi = T KF / Kf``), then clamped to its side
  (``u_push <= 0``, ``u_pull >= 0``).

The acceleration reference at sample k uses the state at k and the measurement at k, as the
continuous law does; the state is then advanced to k+1. As T -> 0 the sampled law tends to
the continuous one (``tests/test_simulation.py::test_discrete_converges_to_continuous``).

The baselines of :mod:`forceimpedance.controllers.baselines` (hybrid, parallel,
force-tracking impedance) step through the same function, with their own forms: a PI force
loop ``kp ef + I``, ``I' = ki ef``, ``ef = fd - fe`` (fd is then a desired force, not a
limit), engaged on the selected axes by a contact switch with hysteresis (state
``engaged``): engaged when ``|fe| >= f_on``, released when ``|fe| < f_off`` or, where
fd > 0, when the reference has withdrawn more than ``release`` behind the measured
position. The integral ``I`` is zero while released.
"""

from __future__ import annotations

import math

import numpy as np

from forceimpedance.kernels.jit import inline_kernel, kernel

#: Per-axis parameters (one record per axis; SI units).
PARAMS = np.dtype(
    [
        ("Mx", "f8"), ("Bx", "f8"), ("Kx", "f8"),  # free-space impedance [kg, N s/m, N/m]
        ("Mf", "f8"), ("Bf", "f8"), ("Kf", "f8"),  # contact impedance [kg, N s/m, N/m]
        ("gi", "f8"),  # limited integrators' gain per period, T KF / Kf [m/N]
        ("alpha", "f8"),  # pull limit factor: the pulling force is limited to alpha fd
        # ZOH of the admittance: [xD, vD]+ = [[p00, p01], [p10, p11]] [xD, vD] + [g0, g1] fe
        ("p00", "f8"), ("p01", "f8"), ("p10", "f8"), ("p11", "f8"), ("g0", "f8"), ("g1", "f8"),
        ("kp", "f8"),  # baselines: proportional force gain [1]
        ("ki_T", "f8"),  # baselines: integral force gain times the period, T ki [1]
        ("force_axis", "f8"),  # baselines: 1 where the axis is force controlled
        ("f_on", "f8"), ("f_off", "f8"),  # baselines: contact switch thresholds [N]
        ("release", "f8"),  # baselines: withdrawal behind the tool that releases [m]
        ("max_age", "f8"),  # periods of stale or invalid data tolerated before the safe stop
        ("form", "i8"),  # which law: FORM_*
    ]
)  # fmt: skip
#: Per-axis state.
STATE = np.dtype(
    [
        ("x_delta", "f8"), ("v_delta", "f8"),  # contact displacement [m], its rate [m/s]
        ("u_push", "f8"), ("u_pull", "f8"),  # limited integrators (<= 0, >= 0) [m]
        ("force_integral", "f8"),  # baselines: integral of the force error, I [N]
        ("engaged", "f8"),  # baselines: contact switch, 1 engaged
        ("age", "f8"),  # periods since the last valid, fresh measurement
    ]
)  # fmt: skip
#: Per-axis output of one step.
OUTPUT = np.dtype(
    [
        ("acc_ref", "f8"),  # acceleration reference for the inner loop [m/s^2]
        ("x_ref", "f8"), ("v_ref", "f8"),  # compliant position [m] and velocity [m/s] refs
        ("fault", "f8"),  # fault bits below (0: none)
    ]
)  # fmt: skip

# Bits of the health input (set by the sensor and actuator drivers) and of the fault output.
F_INVALID = 1  # output: a non-finite or out-of-range input this step (outputs held)
F_STALE = 2  # health: the force sensor delivered no new sample (its last one is used)
F_FORCE_SAT = 4  # health: the force reading is at the sensor's range (a lower bound)
F_ACT_SAT = 8  # health: an actuator was at its limit (the integrators are frozen)
F_DROPOUT = 16  # output: stale or invalid for more than max_age periods: safe stop
HEALTH_BITS = F_STALE | F_FORCE_SAT | F_ACT_SAT
DEFAULT_MAX_AGE = 5  # periods (10 ms at 500 Hz)

# Forms of the acceleration law.
FORM_STRUCTURED = 0  # Figs. 2 and 4: free-space dynamics track xd + xD (+ u via Kx)
FORM_DIRECT = 1  # Fig. 1 / eq. 2, with the force loop entering through Kd (Fig. 5)
FORM_HYBRID = 2  # Raibert-Craig: selected axes switch from position to force control
FORM_PARALLEL = 3  # Chiaverini-Sciavicco: PD position loop plus PI force loop
FORM_TRACKING = 4  # force-tracking impedance: impedance about an adapted reference


@kernel
def health_words_valid(health):
    """Whether every entry of ``health`` is an integer bit word 0..63 (NaN is not)."""
    for i in range(health.shape[0]):
        h = health[i]
        if not (0.0 <= h < 64.0 and h == math.floor(h)):
            return False
    return True


@inline_kernel
def copy_state(src, dst):
    """Copy one ``STATE`` record into another."""
    dst["x_delta"] = src["x_delta"]
    dst["v_delta"] = src["v_delta"]
    dst["u_push"] = src["u_push"]
    dst["u_pull"] = src["u_pull"]
    dst["force_integral"] = src["force_integral"]
    dst["engaged"] = src["engaged"]
    dst["age"] = src["age"]


@kernel
def controller_step(p, s, x, v, fe, xd, vd, ad, fd, health, out):
    """Advance every axis by one period.

    Parameters
    ----------
    p : (n,) array of ``PARAMS`` records
    s : (n,) array of ``STATE`` records, advanced in place
    x, v : (n,) arrays
        Measured position [m] and velocity [m/s].
    fe : (n,) array
        Measured contact force, positive pushing back [N].
    xd, vd, ad : (n,) arrays
        Desired position [m], velocity [m/s], acceleration [m/s^2].
    fd : (n,) array
        Force limit >= 0 (the baselines: desired force) [N].
    health : (n,) array
        Bits from the drivers: ``F_STALE``, ``F_FORCE_SAT``, ``F_ACT_SAT``.
    out : (n,) array of ``OUTPUT`` records, written

    Notes
    -----
    Faults, per axis (the fault output is the sum of the bits):

    * invalid inputs (a non-finite measurement or reference, fd NaN or < 0, or finite
      values so large that the law overflows), ``F_INVALID``: the axis keeps its outputs
      of the last valid step (zero before any) and its state is not advanced; the next
      valid step goes on as if the invalid one had not happened;
    * a stale force sample, ``F_STALE``: the law runs on the last sample (a dropout of up
      to ``max_age`` periods is ridden through);
    * stale or invalid for more than ``max_age`` periods in a row, ``F_DROPOUT``: safe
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
        pi = p[i]
        si = s[i]
        oi = out[i]
        h = health[i]
        bits = int(h) if 0.0 <= h < 64.0 else 0
        flags = float(bits & HEALTH_BITS)
        valid = (
            math.isfinite(x[i]) and math.isfinite(v[i]) and math.isfinite(fe[i])
            and math.isfinite(xd[i]) and math.isfinite(vd[i]) and math.isfinite(ad[i])
            and fd[i] >= 0.0
        )  # fmt: skip
        if valid and (bits & F_STALE) == 0:
            si["age"] = 0.0
        else:
            si["age"] += 1.0
        if si["age"] > pi["max_age"]:
            brake = -pi["Bx"] / pi["Mx"] * v[i]
            oi["acc_ref"] = brake if math.isfinite(brake) else 0.0
            oi["v_ref"] = 0.0
            oi["fault"] = flags + F_DROPOUT + (0.0 if valid else F_INVALID)
            continue
        if not valid:
            oi["fault"] = flags + F_INVALID
            continue
        freeze = (bits & F_ACT_SAT) != 0
        if pi["form"] >= FORM_HYBRID:
            _baseline_law(pi, si, oi, x[i], v[i], fe[i], xd[i], vd[i], ad[i], fd[i], freeze,
                          flags)  # fmt: skip
        else:
            _force_impedance_law(pi, si, oi, x[i], v[i], fe[i], xd[i], vd[i], ad[i], fd[i],
                                 freeze, flags)  # fmt: skip


@inline_kernel
def _force_impedance_law(pi, si, oi, x, v, f, xd, vd, ad, fd, freeze, flags):
    """One axis of the paper's controllers (inputs valid): outputs and next state, or the
    outputs held and ``F_INVALID`` when finite inputs overflow the law."""
    x_d = si["x_delta"]
    v_d = si["v_delta"]
    u = si["u_push"] + si["u_pull"]
    if pi["form"] == FORM_DIRECT:
        # eq. 2, plus the force-loop output through Kd (Fig. 5):
        # Md e'' + Bd e' + Kd e = -fe + Kd u
        acc = ad + (-f + pi["Bx"] * (vd - v) + pi["Kx"] * (xd + u - x)) / pi["Mx"]
    else:
        # eq. 5 (Fig. 2): contact admittance driven by the force
        a_d = (-f - pi["Bf"] * v_d - pi["Kf"] * x_d) / pi["Mf"]
        # eq. 6 with the force loop (Fig. 4, eq. 7): track xd + xD, u through Kx only
        acc = ad + a_d + (pi["Bx"] * (vd + v_d - v) + pi["Kx"] * (xd + x_d + u - x)) / pi["Mx"]
    xc = xd + x_d + u
    vc = vd + v_d
    # Exact ZOH update of the admittance (eq. 5).
    xn = pi["p00"] * x_d + pi["p01"] * v_d + pi["g0"] * f
    vn = pi["p10"] * x_d + pi["p11"] * v_d + pi["g1"] * f
    # eq. 8: one-sided limited integrators of the force error divided by Kf.
    if freeze:
        up = si["u_push"]
        ul = si["u_pull"]
    else:
        up = min(0.0, si["u_push"] + pi["gi"] * (fd - f))
        ul = max(0.0, si["u_pull"] + pi["gi"] * (-pi["alpha"] * fd - f))
    if not (
        math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc) and math.isfinite(xn)
        and math.isfinite(vn) and math.isfinite(up) and math.isfinite(ul)
    ):  # fmt: skip
        oi["fault"] = flags + F_INVALID  # finite inputs so large the law overflows: hold
        return
    oi["acc_ref"] = acc
    oi["x_ref"] = xc
    oi["v_ref"] = vc
    oi["fault"] = flags
    si["x_delta"] = xn
    si["v_delta"] = vn
    si["u_push"] = up
    si["u_pull"] = ul


@inline_kernel
def _baseline_law(pi, si, oi, x, v, f, xd, vd, ad, fd, freeze, flags):
    """One axis of a baseline (hybrid, parallel, force-tracking impedance), inputs valid:
    outputs and next state (force integral, switch), or the outputs held and
    ``F_INVALID`` when finite inputs overflow the law."""
    mx, bx, kx = pi["Mx"], pi["Bx"], pi["Kx"]
    engaged = si["engaged"]
    integral = si["force_integral"]
    if pi["force_axis"] != 0.0:
        if engaged == 0.0:
            if abs(f) >= pi["f_on"]:
                engaged = 1.0
                integral = 0.0
        elif abs(f) < pi["f_off"] or (fd > 0.0 and xd < x - pi["release"]):
            engaged = 0.0
            integral = 0.0
    ef = fd - f
    pi_out = pi["kp"] * ef + integral if engaged != 0.0 else 0.0
    form = pi["form"]
    if form == FORM_HYBRID:
        if engaged != 0.0:
            # force control on the selected axis: Mx a = kp ef + I - Bx v
            acc = (pi_out - bx * v) / mx
            xc = x + pi_out / kx
            vc = 0.0
        else:
            # position control: Mx (a - ad) = Bx (vd - v) + Kx (xd - x)
            acc = ad + (bx * (vd - v) + kx * (xd - x)) / mx
            xc = xd
            vc = vd
    elif form == FORM_PARALLEL:
        # Mx (a - ad) = Bx (vd - v) + Kx (xd - x) + kp ef + I
        acc = ad + (bx * (vd - v) + kx * (xd - x) + pi_out) / mx
        xc = xd + pi_out / kx
        vc = vd
    else:
        # Md (a - ad) = -fe + Bd (vd - v) + Kd (xd + rho - x), Kd rho = kp ef + I
        acc = ad + (-f + bx * (vd - v) + kx * (xd - x) + pi_out) / mx
        xc = xd + pi_out / kx
        vc = vd
    if engaged == 0.0:
        integral_next = 0.0
    elif freeze:
        integral_next = integral
    else:
        integral_next = integral + pi["ki_T"] * ef
    if not (
        math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc)
        and math.isfinite(integral_next)
    ):  # fmt: skip
        oi["fault"] = flags + F_INVALID
        return
    oi["acc_ref"] = acc
    oi["x_ref"] = xc
    oi["v_ref"] = vc
    oi["fault"] = flags
    si["force_integral"] = integral_next
    si["engaged"] = engaged

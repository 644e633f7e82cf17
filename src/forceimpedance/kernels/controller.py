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

The stiffness-adaptive form (``FORM_ADAPTIVE``, controller ``force_impedance_adaptive``)
runs the structured law with, at each step, a contact-stiffness estimate
(:func:`_estimate`), the integrator gain and contact damping scheduled from it
(:func:`adaptive_schedule`), the exact ZOH of the admittance with that damping
(:func:`zoh_admittance`), the reference's motion and the surface's estimated motion
(the change of ``x - fe / Ke_hat``) fed into the active integrators; its fields are zero in
the records of the other forms, which compute exactly what they did.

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
        # FORM_ADAPTIVE only (zero for the other forms): see _adaptive_law below
        ("period", "f8"),  # controller period T [s]
        ("lam", "f8"),  # force-loop bandwidth lambda [1/s]: KF = lambda (1 + Kf / Ke_hat)
        ("ke_min", "f8"), ("ke_max", "f8"),  # range of the stiffness estimate [N/m]
        ("ke_damp", "f8"),  # Ke_hat above which Bf grows as sqrt(Ke_hat / ke_damp) [N/m]
        ("ke_slow", "f8"),  # lambda falls as 1 / (1 + Ke_hat / ke_slow) [N/m]
        ("hp", "f8"),  # high-pass coefficient per period, 1 - exp(-T / tau_hp) [-]
        ("rate_up", "f8"), ("rate_down", "f8"),  # log-estimate gains per update [-]
        ("f_contact", "f8"),  # |fe| above which the axis is in contact [N]
        ("f_gate", "f8"),  # smallest high-passed force change used by the estimate [N]
        ("x_gate", "f8"),  # smallest high-passed position change used by the estimate [m]
        ("feedforward", "f8"),  # 1: the reference's velocity enters the active integrators
        ("surface_ff", "f8"),  # weight of the surface's estimated motion in the active integrators
        ("ff_band", "f8"),  # force-equivalent dead band of the surface feed-forward [N]
        ("ff_after", "f8"),  # time in contact [s] after which surface_ff ramps in (over as long)
        ("lead", "f8"),  # lead time [s] of the force rate in the limited integrators' inputs
        ("lead_lp", "f8"),  # low-pass coefficient per period of that rate, 1 - exp(-T / tau)
        ("relax", "f8"),  # per period, 1 - exp(-T rate): xD moved toward -fd / Kf (_adaptive_law)
        ("land", "f8"),  # factor on the force-loop gain during a landing (first ff_after) [-]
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
        # FORM_ADAPTIVE only
        ("ke_hat", "f8"),  # stiffness estimate [N/m] (0: not yet set, read as ke_max)
        ("mx", "f8"), ("mf", "f8"),  # low-passed position [m] and force [N] in contact
        ("in_contact", "f8"),  # 1 while |fe| > f_contact
        ("x_prev", "f8"), ("f_prev", "f8"),  # last step's position [m] and force [N]
        ("contact_t", "f8"),  # time in contact so far [s] (0 out of contact)
        ("fd_prev", "f8"),  # last step's force limit [N] (0 before the first step)
        ("f_rate", "f8"),  # low-passed rate of the measured force in contact [N/s]
        ("r_rate", "f8"),  # the same low-pass of the force limit's rate [N/s]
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
FORM_ADAPTIVE = 5  # Fig. 4 with the stiffness-adaptive force loop (_adaptive_law)
# while a limited integrator is active, evidence of a softer surface needs a force change of
# ACTIVE_GATE f_gate (the loop then holds the force: small changes are its own regulation)
ACTIVE_GATE = 2.5
# the surface feed-forward acts once the estimate has left its prior by this factor
FF_EVIDENCE = 0.9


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
    dst["ke_hat"] = src["ke_hat"]
    dst["mx"] = src["mx"]
    dst["mf"] = src["mf"]
    dst["in_contact"] = src["in_contact"]
    dst["x_prev"] = src["x_prev"]
    dst["f_prev"] = src["f_prev"]
    dst["contact_t"] = src["contact_t"]
    dst["fd_prev"] = src["fd_prev"]
    dst["f_rate"] = src["f_rate"]
    dst["r_rate"] = src["r_rate"]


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
        age0 = si["age"]
        if valid and (bits & F_STALE) == 0:
            si["age"] = 0.0
        else:
            si["age"] += 1.0
        if si["age"] > pi["max_age"]:
            _safe_stop(pi, oi, v[i], flags + (0.0 if valid else F_INVALID))
            continue
        if not valid:
            oi["fault"] = flags + F_INVALID
            continue
        freeze = (bits & F_ACT_SAT) != 0
        if pi["form"] == FORM_ADAPTIVE:
            _adaptive_law(pi, si, oi, x[i], v[i], fe[i], xd[i], vd[i], ad[i], fd[i], freeze,
                          flags)  # fmt: skip
        elif pi["form"] >= FORM_HYBRID:
            _baseline_law(pi, si, oi, x[i], v[i], fe[i], xd[i], vd[i], ad[i], fd[i], freeze,
                          flags)  # fmt: skip
        else:
            _force_impedance_law(pi, si, oi, x[i], v[i], fe[i], xd[i], vd[i], ad[i], fd[i],
                                 freeze, flags)  # fmt: skip
        if (int(oi["fault"]) & F_INVALID) != 0:
            # valid inputs the law overflowed on (outputs held): counted as invalid data,
            # so that a persistent overflow reaches the safe stop after max_age periods
            si["age"] = age0 + 1.0
            if si["age"] > pi["max_age"]:
                _safe_stop(pi, oi, v[i], flags + F_INVALID)


@inline_kernel
def _safe_stop(pi, oi, v, flags):
    """The dropout's outputs: brake to rest where the axis is, ``acc_ref = -(Bx/Mx) v`` (0
    if that is not finite), ``v_ref = 0``, ``x_ref`` held; fault ``flags + F_DROPOUT``."""
    brake = -pi["Bx"] / pi["Mx"] * v
    oi["acc_ref"] = brake if math.isfinite(brake) else 0.0
    oi["v_ref"] = 0.0
    oi["fault"] = flags + F_DROPOUT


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
    _commit(oi, si, acc, xc, vc, xn, vn, up, ul, flags)


@inline_kernel
def _commit(oi, si, acc, xc, vc, xn, vn, up, ul, flags):
    """Write one axis's outputs and next state of the paper's law (Fig. 4, eqs. 5-8), or,
    when finite inputs overflowed it, hold them and report ``F_INVALID``; True if written."""
    if not (
        math.isfinite(acc) and math.isfinite(xc) and math.isfinite(vc) and math.isfinite(xn)
        and math.isfinite(vn) and math.isfinite(up) and math.isfinite(ul)
    ):  # fmt: skip
        oi["fault"] = flags + F_INVALID  # finite inputs so large the law overflows: hold
        return False
    oi["acc_ref"] = acc
    oi["x_ref"] = xc
    oi["v_ref"] = vc
    oi["fault"] = flags
    si["x_delta"] = xn
    si["v_delta"] = vn
    si["u_push"] = up
    si["u_pull"] = ul
    return True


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


@inline_kernel
def zoh_admittance(mf, bf, kf, t):
    """Exact zero-order-hold coefficients of ``mf xD'' + bf xD' + kf xD = -fe`` over ``t``
    [s]: ``(p00, p01, p10, p11, g0, g1)``, the matrix exponential of the augmented system
    by scaling and squaring of a degree-12 Taylor series (relative error ~1e-15)."""
    # M = [[0, 1, 0], [-kf/mf, -bf/mf, -1/mf], [0, 0, 0]] t = [[0, a01, 0], [a10, a11, b1],
    # [0, 0, 0]], exp(M) = [[A, g], [0, 1]]
    a01 = t
    a10 = -kf / mf * t
    a11 = -bf / mf * t
    b1 = -t / mf
    norm = max(a01, abs(a10) + abs(a11) + abs(b1))
    sq = 0
    while norm > 0.25:
        norm *= 0.5
        sq += 1
    scale = 0.5**sq
    a01 *= scale
    a10 *= scale
    a11 *= scale
    b1 *= scale
    # Horner: P <- I + M P / k, P = [[q00, q01, h0], [q10, q11, h1], [0, 0, 1]]
    q00, q01, q10, q11, h0, h1 = 1.0, 0.0, 0.0, 1.0, 0.0, 0.0
    for k in range(12, 0, -1):
        r = 1.0 / k
        # M P: row 0 = a01 row1(P); row 1 = a10 row0(P) + a11 row1(P) + b1 e3
        m00, m01, m0g = a01 * q10, a01 * q11, a01 * h1
        m10 = a10 * q00 + a11 * q10
        m11 = a10 * q01 + a11 * q11
        m1g = a10 * h0 + a11 * h1 + b1
        q00, q01, h0 = 1.0 + r * m00, r * m01, r * m0g
        q10, q11, h1 = r * m10, 1.0 + r * m11, r * m1g
    for _ in range(sq):
        # [[Q, h], [0, 1]]^2 = [[Q Q, Q h + h], [0, 1]]
        n00 = q00 * q00 + q01 * q10
        n01 = q00 * q01 + q01 * q11
        n10 = q10 * q00 + q11 * q10
        n11 = q10 * q01 + q11 * q11
        g0 = q00 * h0 + q01 * h1 + h0
        g1 = q10 * h0 + q11 * h1 + h1
        q00, q01, q10, q11, h0, h1 = n00, n01, n10, n11, g0, g1
    return q00, q01, q10, q11, h0, h1


@inline_kernel
def adaptive_schedule(pi, ke):
    """The scheduled loop at the stiffness estimate ``ke`` [N/m]: ``(gi, bf)``, the
    integrators' gain per period ``T lam_k (1/ke + 1/Kf)`` [m/N] (that is KF = lam_k
    (1 + Kf/ke), ``lam_k = lambda / (1 + ke / ke_slow)``) and the contact damping
    ``Bf max(1, sqrt(ke / ke_damp))`` [N s/m]."""
    lam = pi["lam"] / (1.0 + ke / pi["ke_slow"])
    gi = pi["period"] * lam * (1.0 / ke + 1.0 / pi["Kf"])
    bf = pi["Bf"] * max(1.0, math.sqrt(ke / pi["ke_damp"]))
    return gi, bf


@inline_kernel
def _estimate(pi, si, x, f):
    """One update of the contact stiffness estimate (inputs valid); the new
    ``(ke_hat, mx, mf, in_contact)``, not yet stored.

    Out of contact (``|fe| <= f_contact``) the estimate returns to its prior ``ke_max``
    (the stiffest surface expected: the slowest, safe force loop) and the filters follow
    the measurements. In contact, ``x`` and ``fe`` are high-passed by the same first-order
    filter (``hx = x - mx``, ``hf = fe - mf``, started at the first contact sample), so
    for an elastic surface ``fe = Ke (x - xe)`` at rest, ``hf = Ke hx`` exactly whatever
    ``xe``. A sample with ``|hf| > f_gate``, ``|hx| > x_gate`` and ``hf hx > 0`` (loading
    or unloading; a surface that moves toward the tool gives opposite signs and is
    ignored) moves ``log ke_hat`` toward ``log(hf / hx)`` (clipped to the range), fast
    upward (``rate_up``) and more slowly downward (``rate_down``); while an integrator is
    active, downward at 0.3 ``rate_down`` and only from a force change beyond
    ``ACTIVE_GATE f_gate`` (the tool then no longer simply follows the reference into a
    surface that stands still: the loop holds the force while a surface that moves
    carries the tool, and the small force changes of that regulation against large
    position changes would read as a soft surface; measured on the RCID's hump, 2e6 N/m,
    without this gate the estimate fell to 1e5 N/m): noise and moving surfaces bias the
    estimate toward stiffer, i.e. slower, gains."""
    ke = si["ke_hat"] if si["ke_hat"] > 0.0 else pi["ke_max"]
    if abs(f) <= pi["f_contact"]:
        return pi["ke_max"], x, f, 0.0
    if si["in_contact"] == 0.0:
        return ke, x, f, 1.0
    hx = x - si["mx"]
    hf = f - si["mf"]
    mx = si["mx"] + pi["hp"] * hx
    mf = si["mf"] + pi["hp"] * hf
    if abs(hf) > pi["f_gate"] and abs(hx) > pi["x_gate"] and hf * hx > 0.0:
        r = min(max(hf / hx, pi["ke_min"]), pi["ke_max"])
        d = math.log(r) - math.log(ke)
        if d > 0.0:
            ke = ke * math.exp(pi["rate_up"] * d)
        elif si["u_push"] == 0.0 and si["u_pull"] == 0.0:
            ke = ke * math.exp(pi["rate_down"] * d)
        elif abs(hf) > ACTIVE_GATE * pi["f_gate"]:
            ke = ke * math.exp(0.3 * pi["rate_down"] * d)
        ke = min(max(ke, pi["ke_min"]), pi["ke_max"])
    return ke, mx, mf, 1.0


@inline_kernel
def _adaptive_law(pi, si, oi, x, v, f, xd, vd, ad, fd, freeze, flags):
    """One axis of the stiffness-adaptive force-impedance controller (inputs valid).

    The law of Fig. 4 (structured form) with, this step, the gain and contact damping of
    :func:`adaptive_schedule` at the updated estimate (:func:`_estimate`) and the exact
    zero-order hold of the admittance with that damping (out of contact the damping of
    the gains: no contact mode to damp, and the admittance relaxes as the paper's); with
    ``feedforward`` an active
    integrator (``u_push < 0`` or ``u_pull > 0`` before the step) also moves by
    ``-T vd``, so a reference pressing in at a constant rate leaves no force error; with
    ``surface_ff`` it moves first (before this step's command) by the weighted change of
    the surface estimate ``x - fe / Ke_hat`` since the last step, so a surface that moves
    leaves no force error either (for an elastic surface and ``Ke_hat = Ke`` the estimate
    does not depend on the tool: a pure feed-forward; for ``Ke_hat != Ke`` it feeds back
    ``(1 - Ke/Ke_hat) (x - xe)``, analysed in :mod:`forceimpedance.analysis.adaptive`).
    The weight ramps in over ``ff_after`` .. ``2 ff_after`` of contact and is zero while
    ``Ke_hat >= FF_EVIDENCE ke_max``; it acts on one side only (the push integrator follows a
    surface coming toward the tool while the force is over fd, the pull integrator one
    going away while the pull is over alpha fd), beyond a dead band of ``ff_band /
    Ke_hat`` per period; with ``lead`` the integrators integrate their errors predicted
    ``lead`` ahead, ``fd - fe - lead d(fe - fd)/dt`` (push) and ``-alpha fd - fe - lead
    d(fe + alpha fd)/dt`` (pull), the rates of the force and of its limit low-passed
    (``f_rate``, ``r_rate``) and the lead ramped in over the first ``ff_after`` of
    contact: a force that rises onto the limit engages the push integrator that much
    earlier, a limit that falls is anticipated by as much; linear, so noise leaves no
    bias; during a landing (the first ``ff_after`` of contact) the integrators' gain is
    ``land`` times the schedule's, back to it over ``ff_after`` .. ``2 ff_after`` (the
    estimate is still far above the truth and falling: at the full gain a landing at 10
    mm/s on 4e5 N/m bounced and rose again over the cap after 0.2 s); with ``relax``
    (ramped in as the surface feed-forward), while an integrator is
    active the admittance's displacement moves toward its static value ``-fd / Kf`` (pull
    side ``alpha fd / Kf``) at that rate, in the direction of the force error only, and the
    integrator takes the difference, the compliant reference unchanged: the integrator
    winds back after a landing (and follows a falling limit) without waiting for the
    admittance's slow pole ``Kf / Bf'``."""
    ke, mx, mf, contact = _estimate(pi, si, x, f)
    gi, bf = adaptive_schedule(pi, ke)
    if contact == 0.0:
        bf = pi["Bf"]  # no contact mode to damp: the admittance returns at the paper's rate
    x_d = si["x_delta"]
    v_d = si["v_delta"]
    # the rates, low-passed, of the measured force and of its limit (both 0 out of contact
    # and at a new contact; the limit's 0 at the first step and for fd = inf)
    fr = 0.0
    rr = 0.0
    if contact != 0.0 and si["in_contact"] != 0.0:
        fr = si["f_rate"] + pi["lead_lp"] * ((f - si["f_prev"]) / pi["period"] - si["f_rate"])
        known = si["ke_hat"] != 0.0 and math.isfinite(fd) and math.isfinite(si["fd_prev"])
        dfd = (fd - si["fd_prev"]) / pi["period"] if known else 0.0
        rr = si["r_rate"] + pi["lead_lp"] * (dfd - si["r_rate"])
    u_push = si["u_push"]
    u_pull = si["u_pull"]
    ct = si["contact_t"] + pi["period"] if contact != 0.0 and si["in_contact"] != 0.0 else 0.0
    # the ramp of the terms that need evidence (surface feed-forward, relaxation) and of
    # the landing's gain back to the schedule's: ff_after .. 2 ff_after of contact
    ramp = min(1.0, max(0.0, ct / pi["ff_after"] - 1.0))
    gi = gi * (pi["land"] + (1.0 - pi["land"]) * ramp)
    # the surface feed-forward needs an estimate: off while Ke_hat is within 10 % of its
    # prior (no evidence yet: the tool's own motion would pass for the surface's; at half
    # the prior, as first built, a 2e7 N/m surface estimated at 2.9e7 never had it)
    if ct > pi["ff_after"] and pi["surface_ff"] != 0.0 and ke < FF_EVIDENCE * pi["ke_max"]:
        # the surface's estimated displacement this period, x - fe / Ke_hat differenced
        w = pi["surface_ff"] * ramp
        ds = w * ((x - si["x_prev"]) - (f - si["f_prev"]) / ke)
        band = pi["ff_band"] / ke
        # only the safe side, and only while the force is beyond the limit: a push
        # integrator follows a surface coming toward the tool (ds < 0) while fe > fd, a
        # pull integrator one going away while fe < -alpha fd; the rest is left to the
        # integrators' own error (an estimate far too stiff makes the tool's own motion
        # look like the surface's: into a soft part like a receding surface, which would
        # cancel the reference's feed-forward, back out of it like an approaching one,
        # which would ratchet the force under fd); a dead band of ff_band / Ke_hat per
        # period is taken off (force noise would otherwise ratchet the integrator)
        if u_push < 0.0 and ds < -band and f > fd:
            u_push = u_push + ds + band
        if u_pull > 0.0 and ds > band and f < -pi["alpha"] * fd:
            u_pull = u_pull + ds - band
    u = u_push + u_pull
    # an active integrator follows the reference (feed-forward): the compliant reference
    # xd + xD + u then stands still, and so does its velocity
    active = pi["feedforward"] != 0.0 and (u_push < 0.0 or u_pull > 0.0)
    vr = 0.0 if active else vd
    ar = 0.0 if active else ad
    a_d = (-f - bf * v_d - pi["Kf"] * x_d) / pi["Mf"]
    acc = ar + a_d + (pi["Bx"] * (vr + v_d - v) + pi["Kx"] * (xd + x_d + u - x)) / pi["Mx"]
    xc = xd + x_d + u
    vc = vr + v_d
    p00, p01, p10, p11, g0, g1 = zoh_admittance(pi["Mf"], bf, pi["Kf"], pi["period"])
    xn = p00 * x_d + p01 * v_d + g0 * f
    vn = p10 * x_d + p11 * v_d + g1 * f
    if freeze:
        up = u_push
        ul = u_pull
    else:
        ff = pi["feedforward"] * pi["period"] * vd
        # the lead, ramped in over the first ff_after of contact (it needs no estimate; an
        # impact's force rate does not engage it at once)
        lead = pi["lead"] * min(1.0, ct / pi["ff_after"])
        # each integrator's error predicted lead ahead: fd - fe - lead d(fe - fd)/dt for
        # the push side, -alpha fd - fe - lead d(fe + alpha fd)/dt for the pull side
        alpha = pi["alpha"]
        # the pull side's limit alpha fd (0 when alpha = 0, also for fd = inf: no NaN)
        afd = alpha * fd if alpha != 0.0 else 0.0
        up = u_push + gi * (fd - f - lead * (fr - rr))
        if u_push < 0.0:
            up -= ff
        up = min(0.0, up)
        ul = u_pull + gi * (-afd - f - lead * (fr + alpha * rr))
        if u_pull > 0.0:
            ul -= ff
        ul = max(0.0, ul)
        # the admittance's relaxation: while an integrator is active, the displacement
        # xD moves toward its static value (-fd / Kf, the pull side alpha fd / Kf) and the
        # integrator takes the difference: the compliant reference xd + xD + u is
        # unchanged by the transfer. Only in the direction of the force error: under the
        # limit it only unwinds the integrator (an xD still beyond its static value is
        # left to the admittance: moving it back would hold the integrator active and, as
        # the reference withdraws, delay its release, the tool then overshooting the
        # reference), over the limit it only winds it further, and never an integrator
        # that this step's own error has just released. Ramped in with the surface
        # feed-forward (ramp).
        rk = pi["relax"] * ramp
        if rk != 0.0 and u_push < 0.0 and up < 0.0:
            d = rk * (-fd / pi["Kf"] - xn)
            d = max(min(d, 0.0), up) if f < fd else max(d, 0.0)
            up -= d
            xn += d
        elif rk != 0.0 and u_pull > 0.0 and ul > 0.0:
            d = rk * (afd / pi["Kf"] - xn)
            d = min(max(d, 0.0), ul) if f > -afd else min(d, 0.0)
            ul -= d
            xn += d
    if not (math.isfinite(mx) and math.isfinite(mf) and math.isfinite(fr)
            and math.isfinite(rr)):  # fmt: skip
        oi["fault"] = flags + F_INVALID
        return
    if not _commit(oi, si, acc, xc, vc, xn, vn, up, ul, flags):
        return
    si["ke_hat"] = ke
    si["mx"] = mx
    si["mf"] = mf
    si["in_contact"] = contact
    si["x_prev"] = x
    si["f_prev"] = f
    si["contact_t"] = ct
    si["fd_prev"] = fd
    si["f_rate"] = fr
    si["r_rate"] = rr

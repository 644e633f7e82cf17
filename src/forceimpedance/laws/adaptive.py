"""The stiffness-adaptive force-impedance law (``force_impedance_adaptive``).

The structured law of Fig. 4 (:mod:`forceimpedance.laws.force_impedance`) run with, at each
step, a recursive least-squares estimate of the contact compliance and its standard error
(:func:`_estimate`), the integrator gain scheduled at the upper and the contact damping at
the lower confidence bound of the stiffness (:func:`adaptive_schedule`), the exact ZOH of
the admittance with that damping (:func:`~forceimpedance.kernels.zoh.zoh_admittance`), the
reference's and the limit's changes fed into the active integrators, once the estimate is
known the surface's estimated motion and a lead on the force, and a floor that keeps the
integrator from holding the tool off the part. Every threshold is in units of the force
noise. Its configuration is :class:`~forceimpedance.laws.adaptation.StiffnessAdaptation`;
its design and analysis are in ``docs/controllers.md`` and ``docs/stability.md``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import DEFAULT_ALPHA, ForceLoop, Impedance
from forceimpedance.controllers.records import index_of, layout
from forceimpedance.controllers.registry import Law, LinearRegime, register
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import DEFAULT_MAX_AGE
from forceimpedance.kernels.jit import inline_kernel, law_kernel
from forceimpedance.kernels.zoh import zoh_admittance
from forceimpedance.laws import force_impedance as fi_law
from forceimpedance.laws.adaptation import DEFAULT_FORCE_NOISE, StiffnessAdaptation
from forceimpedance.laws.force_impedance import commit

NAME = "force_impedance_adaptive"
#: The structured law's fields, then the adaptive loop's (SI units).
PARAMS, STATE = layout(
    NAME,
    params=fi_law.PARAMS.names[3:] + (
        "period",  # controller period T [s]
        "lam",  # force-loop bandwidth lambda [1/s]: KF = lambda (1 + Kf / Ke_s)
        "ke_min", "ke_max",  # range of the stiffness estimate [N/m]
        "ke_damp",  # Ke_s above which Bf grows as sqrt(Ke_s / ke_damp) [N/m]
        "ke_slow",  # lambda falls as 1 / (1 + Ke_s / ke_slow) [N/m]
        "hp",  # high-pass coefficient per period, 1 - exp(-T / tau_hp) [-]
        "tau_hp",  # its time constant [s] (the lead reads the force rate as hf / tau_hp)
        "forget",  # forgetting factor of the estimate per accepted sample, exp(-T / tau_est)
        "max_step",  # largest change of log Ke_s per period in contact [-]
        "noise",  # standard deviation of the measured force [N]
        "lead",  # lead time [s] of the force in the limited integrators' inputs
        "surface_ff",  # weight [-] of the surface's estimated motion in the active integrators
        "m_lag",  # per period, 1 - exp(-T Kx / Bx): the impedance's lag of a limit change
    ),
    state=fi_law.STATE.names[1:] + (
        "ke_hat",  # the scheduled (conservative) stiffness Ke_s [N/m] (0: not yet set)
        "c_hat",  # compliance estimate 1/Ke [m/N]
        "p_c",  # its inverse information (RLS covariance without the residual) [1/N^2]
        "r_var",  # weighted mean square of the estimate's prediction error [m^2]
        "n_eff",  # the weight of that mean: the accepted samples, forgotten as c_hat's [-]
        "mx", "mf",  # low-passed position [m] and force [N] in contact
        "in_contact",  # 1 while |fe| > 4 noise
        "x_prev", "f_prev",  # last step's position [m] and force [N]
        "fd_prev",  # last step's force limit [N] (0 before the first step)
        "fd_m",  # the limit as the integrators see it: fd through the impedance's lag [N]
    ),
)  # fmt: skip
MX, BX = index_of(PARAMS, "Mx Bx")
KX, MF, BF, KF, GI, ALPHA = index_of(PARAMS, "Kx Mf Bf Kf gi alpha")
PERIOD, LAM, KE_MIN = index_of(PARAMS, "period lam ke_min")
KE_MAX, KE_DAMP, KE_SLOW = index_of(PARAMS, "ke_max ke_damp ke_slow")
HP, TAU_HP, FORGET, MAX_STEP = index_of(PARAMS, "hp tau_hp forget max_step")
NOISE, LEAD, SURFACE_FF, M_LAG = index_of(PARAMS, "noise lead surface_ff m_lag")
S_X_DELTA, S_V_DELTA, S_U_PUSH = index_of(STATE, "x_delta v_delta u_push")
S_U_PULL, S_KE_HAT, S_C_HAT = index_of(STATE, "u_pull ke_hat c_hat")
S_P_C, S_R_VAR, S_N_EFF = index_of(STATE, "p_c r_var n_eff")
S_MX, S_MF = index_of(STATE, "mx mf")
S_IN_CONTACT, S_X_PREV, S_F_PREV, S_FD_PREV = index_of(STATE, "in_contact x_prev f_prev fd_prev")
S_FD_M = index_of(STATE, "fd_m")[0]
#: Thresholds in units of the force noise: contact, the estimate's smallest force change,
#: the surface feed-forward's dead band per period (module docstring of the adaptation).
N_CONTACT, N_EXCITE, N_BAND = 4.0, 3.0, 4.0
#: The confidence bound: the conservative compliance is the estimate less this many
#: standard errors.
N_SE = 2.0
#: The innovation gate while an integrator regulates: prediction errors beyond this many
#: root-mean-square errors of the fit are not evidence of a softer surface.
N_GATE = 3.0
#: The largest change of the gain's stiffness per period, in log (a factor e^0.5): the
#: search for a destabilizing variation of the frozen loops found none up to three times
#: this rate (docs/stability.md section 6).
LOG_STEP_MAX = 0.5


@inline_kernel
def adaptive_schedule(p, i, ke, ke_d):
    """The scheduled loop (compiled).

    Parameters
    ----------
    p : np.ndarray
        The parameter rows of every axis.
    i : int
        The axis (row) [-].
    ke : float
        The gain's stiffness Ke_s [N/m] (the estimate's upper confidence bound).
    ke_d : float
        The damping's stiffness [N/m] (the estimate's lower confidence bound).

    Returns
    -------
    gi : float
        The integrators' gain per period ``T lam_k (1/ke + 1/Kf)`` [m/N] (that is
        ``KF = lam_k (1 + Kf/ke)``, ``lam_k = lambda / (1 + ke / ke_slow)``).
    bf : float
        The contact damping ``Bf max(1, sqrt(ke_d / ke_damp))`` [N s/m].
    """
    lam = p[i, LAM] / (1.0 + ke / p[i, KE_SLOW])
    gi = p[i, PERIOD] * lam * (1.0 / ke + 1.0 / p[i, KF])
    bf = p[i, BF] * max(1.0, math.sqrt(ke_d / p[i, KE_DAMP]))
    return gi, bf


@inline_kernel
def prior(p, i):
    """The estimate's prior: the stiffest surface expected, with the information of one
    sample at the excitation threshold (no prediction error measured yet: the confidence
    is zero until the first accepted sample) (compiled).

    Parameters
    ----------
    p : np.ndarray
        The parameter rows of every axis.
    i : int
        The axis (row) [-].

    Returns
    -------
    c_hat : float
        The compliance ``1 / ke_max`` [m/N].
    p_c : float
        Its inverse information ``1 / (3 noise)^2`` [1/N^2].
    """
    f0 = N_EXCITE * p[i, NOISE]
    return 1.0 / p[i, KE_MAX], 1.0 / (f0 * f0)


@inline_kernel
def _estimate(p, s, i, x, f, fd):
    """One update of the compliance estimate (inputs valid): the new ``(ke, ke_d, known,
    c_hat, se, p_c, r_var, n_eff, mx, mf, in_contact, hf)``, not yet stored.

    Out of contact (``|fe|`` at most ``4 noise``, or half of fd when that is smaller) the
    estimate returns to its prior (:func:`prior`) and the filters follow the measurements.
    In contact, ``x`` and ``fe`` are high-passed by the same first-order filter (``hx = x -
    mx``, ``hf = fe - mf``, started at the first contact sample): for an elastic surface
    ``fe = Ke (x - xe)``, ``hx = hf / Ke`` whatever ``xe``. The compliance ``c = 1/Ke`` is
    the recursive least-squares fit of ``hx`` on ``hf`` with the forgetting factor
    ``forget`` per accepted sample, projected onto ``[1/ke_max, 1/ke_min]``. A sample is
    accepted when the force changed beyond ``3 noise`` (a dead zone in units of the noise)
    with the position in the same direction; while an integrator regulates the force, a
    sample that reads softer is accepted only if its prediction error is within ``N_GATE``
    root-mean-square errors of the fit. The force is the regressor: its noise biases the
    fit toward a stiffer surface (slower gains), and a force that does not change (the
    loop holding it while a surface carries the tool) gives no information rather than a
    wrong one. The standard error ``se`` of ``c`` is ``sqrt(r_var p_c)``, ``r_var`` the mean
    square of the a-priori prediction errors weighted as the fit weighs its samples (inf
    before the first accepted sample). The gain's stiffness ``ke`` is ``1 / (c - 2 se)``,
    the upper confidence bound of the stiffness (``ke_max`` while that bound is not above
    ``1/ke_max``), its logarithm moving at most ``max_step`` per period; the damping's,
    ``ke_d``, is ``1 / (c + 2 se)``, the lower bound (``ke_min`` without data); ``known``:
    the lower compliance bound is above zero (the estimate excludes a rigid surface)."""
    ke_old = s[i, S_KE_HAT] if s[i, S_KE_HAT] > 0.0 else p[i, KE_MAX]
    c0, p0 = prior(p, i)
    # contact: the force beyond 4 noise, or beyond half the limit when that is smaller (a
    # limit within a few noise levels of zero)
    threshold = N_CONTACT * p[i, NOISE]
    if 0.0 < fd < 2.0 * threshold:
        threshold = 0.5 * fd
    if abs(f) <= threshold:
        return p[i, KE_MAX], p[i, KE_MIN], False, c0, math.inf, p0, 0.0, 0.0, x, f, 0.0, 0.0
    if s[i, S_IN_CONTACT] == 0.0:
        return p[i, KE_MAX], p[i, KE_MIN], False, c0, math.inf, p0, 0.0, 0.0, x, f, 1.0, 0.0
    hx = x - s[i, S_MX]
    hf = f - s[i, S_MF]
    mx = s[i, S_MX] + p[i, HP] * hx
    mf = s[i, S_MF] + p[i, HP] * hf
    c = s[i, S_C_HAT]
    pc = s[i, S_P_C]
    rv = s[i, S_R_VAR]
    ne = s[i, S_N_EFF]
    e = hx - c * hf
    # a sample is evidence when the force changed beyond the noise with the position in
    # the same direction (the tool loading or unloading the part; a surface that moves
    # under the tool gives opposite signs or no position change); while a limited
    # integrator regulates the force, evidence of a softer surface is taken only when its
    # prediction error is within N_GATE root-mean-square errors of the fit (closed-loop
    # data: the force's changes are then the loop's own, correlated with the surface's
    # motion, which reads as a much softer surface; a stiffer reading only slows the loop)
    regulating = s[i, S_U_PUSH] < 0.0 or s[i, S_U_PULL] > 0.0
    outlier = regulating and ne > 0.0 and e * hf > 0.0 and e * e > N_GATE * N_GATE * rv
    if abs(hf) > N_EXCITE * p[i, NOISE] and hf * hx > 0.0 and not outlier:
        lam = p[i, FORGET]
        den = lam + pc * hf * hf
        c = c + pc * hf / den * e
        pc = min(pc / den, p0)
        ne = lam * ne + 1.0
        rv = rv + (e * e - rv) / ne
        c = min(max(c, 1.0 / p[i, KE_MAX]), 1.0 / p[i, KE_MIN])
    # the confidence bounds of the compliance (none without a measured prediction error)
    se = math.sqrt(rv * pc) if ne > 0.0 else math.inf
    lower = c - N_SE * se
    target = p[i, KE_MAX] if lower * p[i, KE_MAX] <= 1.0 else 1.0 / lower
    # the gain's stiffness moves at most max_step in log per period
    step = p[i, MAX_STEP]
    ke = min(max(target, ke_old * math.exp(-step)), ke_old * math.exp(step))
    ke_d = 1.0 / min(1.0 / p[i, KE_MIN], c + N_SE * se)
    return ke, ke_d, lower > 0.0, c, se, pc, rv, ne, mx, mf, 1.0, hf


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
    """One axis of the stiffness-adaptive force-impedance controller (inputs valid).

    The law of Fig. 4 (structured form) with, this step, the gain of :func:`adaptive_schedule`
    at the gain's stiffness of :func:`_estimate` and the contact damping at the damping's
    (the exact zero-order hold of the admittance recomputed for it; out of contact the
    damping of the gains: no contact mode to damp, and the admittance relaxes as the
    paper's). Around the integrators, each term with its reason (docs/controllers.md):

    * *reference feed-forward*: an active integrator (``u_push < 0`` or ``u_pull > 0``)
      also moves by ``-T vd``, so a reference pressing in at a constant rate leaves no
      force error;
    * *surface feed-forward* (``surface_ff``, once the estimate is known): an active
      integrator first moves by the change of the surface estimate ``x - c_hat fe`` since
      the last step, on the safe side only (the push integrator follows a surface coming
      toward the tool while fe > fd, the pull integrator one going away while the pull is
      over alpha fd) and beyond a dead band of ``4 noise c_hat`` per period; for an elastic
      surface and ``c_hat = 1/Ke`` a pure feed-forward, otherwise a feedback of ``(1 - Ke
      c_hat) (x - xe)`` (:mod:`forceimpedance.analysis.adaptive`);
    * *limit feed-forward*: an active integrator follows a change of the limit by the
      change of the static reference, ``(c + 1/Kf) dfd`` at the stiffest compliance within
      the confidence bounds, and integrates against the limit lagged by the free-space
      impedance's time constant ``Bx/Kx`` (``fd_m``): a falling limit neither overshoots
      nor takes the tool off the part;
    * *lead* (``lead``, once the estimate is known): the integrators integrate ``fd_m - fe -
      lead hf / tau_hp`` (the pull side ``-alpha fd_m - fe - ...``), ``hf / tau_hp`` the
      high-passed force read as its rate; linear, so noise leaves no bias, and zero at rest
      (Fig. 3's static relation and free space are the paper's);
    * *floor*: the push integrator is never wound back behind the surface, ``xd + u`` not
      behind ``x - c fe`` for any compliance within the confidence bounds (the stiffest
      while fe < fd, the softest while fe > fd), out of contact not behind the tool: it
      never holds the tool off the part."""
    ke, ke_d, known, c, se, pc, rv, ne, mx, mf, contact, hf = _estimate(p, s, i, x, f, fd)
    gi, bf = adaptive_schedule(p, i, ke, ke_d)
    if contact == 0.0:
        bf = p[i, BF]  # no contact mode to damp: the admittance returns at the paper's rate
    x_d = s[i, S_X_DELTA]
    v_d = s[i, S_V_DELTA]
    u_push = s[i, S_U_PUSH]
    u_pull = s[i, S_U_PULL]
    w = p[i, SURFACE_FF] if known else 0.0
    if w > 0.0:
        # the surface's estimated displacement this period, x - c fe differenced
        ds = w * ((x - s[i, S_X_PREV]) - c * (f - s[i, S_F_PREV]))
        band = N_BAND * p[i, NOISE] * c
        # only the safe side, and only while the force is beyond the limit: a push
        # integrator follows a surface coming toward the tool (ds < 0) while fe > fd, a
        # pull integrator one going away while fe < -alpha fd; a dead band in units of
        # the noise is taken off (one-sided, the noise would otherwise ratchet it)
        if u_push < 0.0 and ds < -band and f > fd:
            u_push = u_push + ds + band
        if u_pull > 0.0 and ds > band and f < -p[i, ALPHA] * fd:
            u_pull = u_pull + ds - band
    # an active integrator follows a change of the limit by the change of the static
    # reference, (c + 1/Kf) dfd at the stiffest compliance within the confidence bounds
    # (the smallest move: the force does not overshoot the new limit)
    fd0 = s[i, S_FD_PREV]
    # the limit the integrators integrate against: the limit's change reaches the force
    # through the free-space impedance, with its time constant Bx/Kx; the feed-forward
    # above moves the reference for it, so the integrators take only the rest
    fdm = fd
    if math.isfinite(fd) and math.isfinite(fd0) and s[i, S_KE_HAT] != 0.0:
        fdm = s[i, S_FD_M] + p[i, M_LAG] * (fd - s[i, S_FD_M])
    if math.isfinite(fd) and math.isfinite(fd0) and fd != fd0 and s[i, S_KE_HAT] != 0.0:
        dq = (fd - fd0) * (max(1.0 / p[i, KE_MAX], c - N_SE * se) + 1.0 / p[i, KF])
        if u_push < 0.0:
            u_push = min(0.0, u_push + dq)
        if u_pull > 0.0:
            u_pull = max(0.0, u_pull - p[i, ALPHA] * dq)
    u = u_push + u_pull
    # an active integrator follows the reference (feed-forward): the compliant reference
    # xd + xD + u then stands still, and so does its velocity
    active = u_push < 0.0 or u_pull > 0.0
    vr = 0.0 if active else vd
    ar = 0.0 if active else ad
    a_d = (-f - bf * v_d - p[i, KF] * x_d) / p[i, MF]
    acc = ar + a_d + (p[i, BX] * (vr + v_d - v) + p[i, KX] * (xd + x_d + u - x)) / p[i, MX]
    xc = xd + x_d + u
    vc = vr + v_d
    p00, p01, p10, p11, g0, g1 = zoh_admittance(p[i, MF], bf, p[i, KF], p[i, PERIOD])
    xn = p00 * x_d + p01 * v_d + g0 * f
    vn = p10 * x_d + p11 * v_d + g1 * f
    if freeze:
        up = u_push
        ul = u_pull
    else:
        ff = p[i, PERIOD] * vd
        # the force's rate, read off the high-pass (hf = tau_hp dfe/dt for a slow force),
        # once the estimate is known
        lead = p[i, LEAD] * hf / p[i, TAU_HP] if known else 0.0
        alpha = p[i, ALPHA]
        # the pull side's limit alpha fd (0 when alpha = 0, also for fd = inf: no NaN)
        afd = alpha * fdm if alpha != 0.0 else 0.0
        up = u_push + gi * (fdm - f - lead)
        if u_push < 0.0:
            up -= ff
        up = min(0.0, up)
        # the floor of the push integrator: never wound back behind the surface, i.e. the
        # compliant reference less the admittance, xd + u, not behind x - c fe for any
        # compliance c within the estimate's confidence bounds (the stiffest of them while
        # fe < fd, the softest while fe > fd: the static force there is then at most 0);
        # out of contact, not behind the tool. The integrator thus never holds the tool
        # off the part; it reduces the force from there at its own rate.
        if up < 0.0:
            if f > fd:
                cu = min(1.0 / p[i, KE_MIN], c + N_SE * se)
            else:
                cu = max(1.0 / p[i, KE_MAX], c - N_SE * se)
            floor = x - xd - cu * max(f, 0.0)
            up = max(up, min(0.0, floor))
        ul = u_pull + gi * (-afd - f - lead)
        if u_pull > 0.0:
            ul -= ff
        ul = max(0.0, ul)
    if not (math.isfinite(mx) and math.isfinite(mf) and math.isfinite(c)
            and math.isfinite(pc) and math.isfinite(rv)):  # fmt: skip
        return 1
    if commit(s, out, i, acc, xc, vc, xn, vn, up, ul) != 0:
        return 1
    s[i, S_KE_HAT] = ke
    s[i, S_C_HAT] = c
    s[i, S_P_C] = pc
    s[i, S_R_VAR] = rv
    s[i, S_N_EFF] = ne
    s[i, S_MX] = mx
    s[i, S_MF] = mf
    s[i, S_IN_CONTACT] = contact
    s[i, S_X_PREV] = x
    s[i, S_F_PREV] = f
    s[i, S_FD_PREV] = fd
    s[i, S_FD_M] = fdm
    return 0


@strict_kwargs
class AdaptiveForceImpedanceController(fi_law.StructuredController):
    """The force-impedance controller with a stiffness-adaptive force loop.

    The law of Fig. 4 (eqs. 5-8) with, at every step, an online estimate of the contact
    compliance and its standard error from the measured force and position; the
    force-loop gain ``KF = bandwidth (1 + Kf / Ke_s) / (1 + Ke_s / slow_from)`` at the upper
    confidence bound ``Ke_s`` of the stiffness (the series stiffness divided out: the force
    error decays at about ``bandwidth`` on every surface) and the contact damping ``Bf
    max(1, sqrt(Ke_d / damping_from))`` at the lower one (:class:`StiffnessAdaptation`).
    An active integrator also follows the reference's velocity and the limit's changes,
    once the estimate is known the surface's estimated motion, and never holds the tool
    behind the surface. Below the limit, in free space and at rest the controller is the
    paper's (Fig. 3's static relation; no mode switch). See ``docs/controllers.md`` and
    ``docs/stability.md``.

    Parameters
    ----------
    period : float
        Sample period [s], > 0.
    free : Impedance
        Free-space error dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m] (eq. 6).
    contact : Impedance, optional
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] (eq. 5; ``Bf`` is the damping
        below ``damping_from``); default: ``free``.
    adaptation : StiffnessAdaptation, optional
        The estimate and the schedule (default: :class:`StiffnessAdaptation`'s).
    alpha : float or sequence of float
        Pulling limit factor [-], >= 0 (default 0.25).
    max_age : int
        Periods [-] of stale or invalid measurements ridden through before the safe stop,
        >= 0.

    Raises
    ------
    ParameterError
        If a gain is out of range.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.laws import AdaptiveForceImpedanceController
    >>> ctrl = AdaptiveForceImpedanceController(2e-3, fi.paper_impedance(1))
    >>> out = ctrl.step(x=0.0, v=0.0, fe=0.0, xd=1e-3, fd=50.0)
    >>> round(float(out.acc_ref[0]), 9)  # free space: Kx (xd - x) / Mx [m/s^2]
    0.9
    >>> float(ctrl.state_array["ke_hat"][0])  # out of contact: the prior [N/m]
    50000000.0
    """

    kind = "force_impedance_adaptive"

    def __init__(
        self,
        period: float,
        free: Impedance,
        contact: Impedance | None = None,
        adaptation: StiffnessAdaptation | None = None,
        alpha: float | Sequence[float] = DEFAULT_ALPHA,
        max_age: int = DEFAULT_MAX_AGE,
    ) -> None:
        contact = free if contact is None else contact
        a = StiffnessAdaptation() if adaptation is None else adaptation
        if not isinstance(a, StiffnessAdaptation):
            raise ParameterError(f"adaptation must be a StiffnessAdaptation, got {a!r}")
        self.adaptation = a
        t = float(period) if isinstance(period, (int, float)) and period > 0 else 1.0
        fields = {
            "lam": a.bandwidth, "ke_min": a.ke_min, "ke_max": a.ke_max,
            "ke_damp": a.damping_from, "ke_slow": a.slow_from, "hp": -math.expm1(-t / a.tau_hp),
            "tau_hp": a.tau_hp, "forget": math.exp(-t / a.tau_est), "max_step": LOG_STEP_MAX,
            "noise": DEFAULT_FORCE_NOISE if a.force_noise is None else a.force_noise,
            "lead": a.lead, "surface_ff": 1.0 if a.surface_ff else 0.0,
        }  # fmt: skip
        # KF in the record is the gain at the prior (ke_max); the kernel schedules its own
        n = max(free.n_axes, contact.n_axes)
        kf = np.asarray(contact.broadcast(n).K, dtype=float)
        loop = ForceLoop(np.array([a.kf(a.ke_max, x) for x in kf]), alpha)
        period, free, contact, loop, n = fi_law.impedance_setup(period, free, contact, loop,
                                                                max_age)  # fmt: skip
        self.free, self.contact, self.force_loop = free, contact, loop
        params = fi_law.pack(period, free, contact, loop.KF, loop.alpha, max_age, PARAMS)
        params["period"] = period
        for name, value in fields.items():
            params[name] = value
        params["m_lag"] = -np.expm1(-period * params["Kx"] / params["Bx"])
        super().__init__(period, LAW, params)


def build(period: float, free: Impedance, contact: Impedance | None, options) -> Controller:
    """The law's controller from a scenario's gains.

    Parameters
    ----------
    period : float
        Sample period [s].
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance or None
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] (None: ``free``).
    options : mapping
        ``adaptation`` (:class:`StiffnessAdaptation`), ``alpha`` [-], ``force_noise`` [N]
        (the run's sensor model: used when the adaptation leaves ``force_noise`` at None).

    Returns
    -------
    Controller
    """
    opts = dict(options)
    noise = opts.pop("force_noise", None)
    a = opts.get("adaptation") or StiffnessAdaptation()
    if noise is not None and isinstance(a, StiffnessAdaptation) and a.force_noise is None:
        opts["adaptation"] = dataclasses.replace(a, force_noise=float(noise))
    return AdaptiveForceImpedanceController(period, free, contact, **opts)


#: The regime in which the law's estimate is analysed frozen
#: (:func:`forceimpedance.analysis.adaptive.frozen_maps`, which sets ``ke_hat`` and
#: ``c_hat`` and weighs the feed-forward and the lead by a confidence on top of it): the
#: schedule's stiffness held (``max_step = 0``), no information gain (``p_c = 0``) and no
#: prediction error (``r_var = 0``), so that the compliance estimate holds; the push
#: integrator deep in its active region and over its limit (a large force against fd = 0,
#: which also clamps the pull side; the low-passed force there too), far above its floor
#: (the reference far beyond the tool); the last sample far
#: beyond the present position (the surface estimate has moved toward the tool, on the side
#: and beyond the dead band where the feed-forward applies). A unit change of any state or
#: input keeps every one of these; the state is ``[x_delta, v_delta, u_push, mf]``.
FROZEN = LinearRegime(
    state=("x_delta", "v_delta", "u_push", "mf"),
    base_state={"x_delta": -100.0, "u_push": -100.0, "in_contact": 1.0, "p_c": 0.0,
                "r_var": 0.0, "n_eff": 1.0, "x_prev": 10.0, "f_prev": 1e3, "mf": 1e3},
    base_inputs={"fe": 1e3, "xd": 1e3},
    params={"max_step": 0.0},
)  # fmt: skip

LAW = register(Law(
    name=NAME,
    description="force-impedance, stiffness-adaptive force loop, reference feed-forward",
    params=PARAMS, state=STATE, step=step, build=build,
    options=("adaptation", "alpha", "force_noise"),
    signals=("x_delta", "u_push", "u_pull", "ke_hat"),
    units={"x_delta": "m", "u_push": "m", "u_pull": "m", "ke_hat": "N/m"},
    module=__name__,
))  # fmt: skip

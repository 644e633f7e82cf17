"""The stiffness-adaptive force-impedance law (``force_impedance_adaptive``).

The structured law of Fig. 4 (:mod:`forceimpedance.laws.force_impedance`) run with, at each
step, a contact-stiffness estimate (:func:`_estimate`), the integrator gain and contact
damping scheduled from it (:func:`adaptive_schedule`), the exact ZOH of the admittance with
that damping (:func:`~forceimpedance.kernels.zoh.zoh_admittance`), and the reference's
motion and the surface's estimated motion (the change of ``x - fe / Ke_hat``) fed into the
active integrators. Its configuration is
:class:`~forceimpedance.laws.adaptation.StiffnessAdaptation`; its behaviour and margins are
in ``docs/controllers.md`` and ``docs/stability.md``.
"""

from __future__ import annotations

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
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.laws.force_impedance import commit

NAME = "force_impedance_adaptive"
#: The structured law's fields, then the adaptive loop's (SI units).
PARAMS, STATE = layout(
    NAME,
    params=fi_law.PARAMS.names[3:] + (
        "period",  # controller period T [s]
        "lam",  # force-loop bandwidth lambda [1/s]: KF = lambda (1 + Kf / Ke_hat)
        "ke_min", "ke_max",  # range of the stiffness estimate [N/m]
        "ke_damp",  # Ke_hat above which Bf grows as sqrt(Ke_hat / ke_damp) [N/m]
        "ke_slow",  # lambda falls as 1 / (1 + Ke_hat / ke_slow) [N/m]
        "hp",  # high-pass coefficient per period, 1 - exp(-T / tau_hp) [-]
        "rate_up", "rate_down",  # log-estimate gains per update [-]
        "f_contact",  # |fe| above which the axis is in contact [N]
        "f_gate",  # smallest high-passed force change used by the estimate [N]
        "x_gate",  # smallest high-passed position change used by the estimate [m]
        "feedforward",  # 1: the reference's velocity enters the active integrators
        "surface_ff",  # weight of the surface's estimated motion in the active integrators
        "ff_band",  # force-equivalent dead band of the surface feed-forward [N]
        "ff_after",  # time in contact [s] after which surface_ff ramps in (over as long)
        "lead",  # lead time [s] of the force rate in the limited integrators' inputs
        "lead_lp",  # low-pass coefficient per period of that rate, 1 - exp(-T / tau)
        "relax",  # per period, 1 - exp(-T rate): xD moved toward -fd / Kf (see step)
        "land",  # factor on the force-loop gain during a landing (first ff_after) [-]
    ),
    state=fi_law.STATE.names[1:] + (
        "ke_hat",  # stiffness estimate [N/m] (0: not yet set, read as ke_max)
        "mx", "mf",  # low-passed position [m] and force [N] in contact
        "in_contact",  # 1 while |fe| > f_contact
        "x_prev", "f_prev",  # last step's position [m] and force [N]
        "contact_t",  # time in contact so far [s] (0 out of contact)
        "fd_prev",  # last step's force limit [N] (0 before the first step)
        "f_rate",  # low-passed rate of the measured force in contact [N/s]
        "r_rate",  # the same low-pass of the force limit's rate [N/s]
    ),
)  # fmt: skip
MX, BX = index_of(PARAMS, "Mx Bx")
KX, MF, BF, KF, GI, ALPHA = index_of(PARAMS, "Kx Mf Bf Kf gi alpha")
P00, P01, P10, P11, G0, G1 = index_of(PARAMS, "p00 p01 p10 p11 g0 g1")
PERIOD, LAM, KE_MIN = index_of(PARAMS, "period lam ke_min")
KE_MAX, KE_DAMP, KE_SLOW = index_of(PARAMS, "ke_max ke_damp ke_slow")
HP, RATE_UP, RATE_DOWN = index_of(PARAMS, "hp rate_up rate_down")
F_CONTACT, F_GATE, X_GATE = index_of(PARAMS, "f_contact f_gate x_gate")
FEEDFORWARD, SURFACE_FF, FF_BAND = index_of(PARAMS, "feedforward surface_ff ff_band")
FF_AFTER, LEAD, LEAD_LP = index_of(PARAMS, "ff_after lead lead_lp")
RELAX, LAND = index_of(PARAMS, "relax land")
S_X_DELTA, S_V_DELTA, S_U_PUSH = index_of(STATE, "x_delta v_delta u_push")
S_U_PULL, S_KE_HAT, S_MX = index_of(STATE, "u_pull ke_hat mx")
S_MF, S_IN_CONTACT, S_X_PREV = index_of(STATE, "mf in_contact x_prev")
S_F_PREV, S_CONTACT_T, S_FD_PREV = index_of(STATE, "f_prev contact_t fd_prev")
S_F_RATE, S_R_RATE = index_of(STATE, "f_rate r_rate")
# while a limited integrator is active, evidence of a softer surface needs a force change of
# ACTIVE_GATE f_gate (the loop then holds the force: small changes are its own regulation)
ACTIVE_GATE = 2.5
# the surface feed-forward acts once the estimate has left its prior by this factor
FF_EVIDENCE = 0.9


@inline_kernel
def adaptive_schedule(p, i, ke):
    """The scheduled loop at a stiffness estimate (compiled).

    Parameters
    ----------
    p : np.ndarray
        The parameter rows of every axis.
    i : int
        The axis (row) [-].
    ke : float
        Stiffness estimate [N/m].

    Returns
    -------
    gi : float
        The integrators' gain per period ``T lam_k (1/ke + 1/Kf)`` [m/N] (that is
        ``KF = lam_k (1 + Kf/ke)``, ``lam_k = lambda / (1 + ke / ke_slow)``).
    bf : float
        The contact damping ``Bf max(1, sqrt(ke / ke_damp))`` [N s/m].
    """
    lam = p[i, LAM] / (1.0 + ke / p[i, KE_SLOW])
    gi = p[i, PERIOD] * lam * (1.0 / ke + 1.0 / p[i, KF])
    bf = p[i, BF] * max(1.0, math.sqrt(ke / p[i, KE_DAMP]))
    return gi, bf


@inline_kernel
def _estimate(p, s, i, x, f):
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
    ke = s[i, S_KE_HAT] if s[i, S_KE_HAT] > 0.0 else p[i, KE_MAX]
    if abs(f) <= p[i, F_CONTACT]:
        return p[i, KE_MAX], x, f, 0.0
    if s[i, S_IN_CONTACT] == 0.0:
        return ke, x, f, 1.0
    hx = x - s[i, S_MX]
    hf = f - s[i, S_MF]
    mx = s[i, S_MX] + p[i, HP] * hx
    mf = s[i, S_MF] + p[i, HP] * hf
    if abs(hf) > p[i, F_GATE] and abs(hx) > p[i, X_GATE] and hf * hx > 0.0:
        r = min(max(hf / hx, p[i, KE_MIN]), p[i, KE_MAX])
        d = math.log(r) - math.log(ke)
        if d > 0.0:
            ke = ke * math.exp(p[i, RATE_UP] * d)
        elif s[i, S_U_PUSH] == 0.0 and s[i, S_U_PULL] == 0.0:
            ke = ke * math.exp(p[i, RATE_DOWN] * d)
        elif abs(hf) > ACTIVE_GATE * p[i, F_GATE]:
            ke = ke * math.exp(0.3 * p[i, RATE_DOWN] * d)
        ke = min(max(ke, p[i, KE_MIN]), p[i, KE_MAX])
    return ke, mx, mf, 1.0


@law_kernel
def step(p, s, i, x, v, f, xd, vd, ad, fd, freeze, out):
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
    ke, mx, mf, contact = _estimate(p, s, i, x, f)
    gi, bf = adaptive_schedule(p, i, ke)
    if contact == 0.0:
        bf = p[i, BF]  # no contact mode to damp: the admittance returns at the paper's rate
    x_d = s[i, S_X_DELTA]
    v_d = s[i, S_V_DELTA]
    # the rates, low-passed, of the measured force and of its limit (both 0 out of contact
    # and at a new contact; the limit's 0 at the first step and for fd = inf)
    fr = 0.0
    rr = 0.0
    if contact != 0.0 and s[i, S_IN_CONTACT] != 0.0:
        fr = s[i, S_F_RATE] + p[i, LEAD_LP] * ((f - s[i, S_F_PREV]) / p[i, PERIOD] - s[i, S_F_RATE])
        known = s[i, S_KE_HAT] != 0.0 and math.isfinite(fd) and math.isfinite(s[i, S_FD_PREV])
        dfd = (fd - s[i, S_FD_PREV]) / p[i, PERIOD] if known else 0.0
        rr = s[i, S_R_RATE] + p[i, LEAD_LP] * (dfd - s[i, S_R_RATE])
    u_push = s[i, S_U_PUSH]
    u_pull = s[i, S_U_PULL]
    ct = s[i, S_CONTACT_T] + p[i, PERIOD] if contact != 0.0 and s[i, S_IN_CONTACT] != 0.0 else 0.0
    # the ramp of the terms that need evidence (surface feed-forward, relaxation) and of
    # the landing's gain back to the schedule's: ff_after .. 2 ff_after of contact
    ramp = min(1.0, max(0.0, ct / p[i, FF_AFTER] - 1.0))
    gi = gi * (p[i, LAND] + (1.0 - p[i, LAND]) * ramp)
    # the surface feed-forward needs an estimate: off while Ke_hat is within 10 % of its
    # prior (no evidence yet: the tool's own motion would pass for the surface's; at half
    # the prior, as first built, a 2e7 N/m surface estimated at 2.9e7 never had it)
    if ct > p[i, FF_AFTER] and p[i, SURFACE_FF] != 0.0 and ke < FF_EVIDENCE * p[i, KE_MAX]:
        # the surface's estimated displacement this period, x - fe / Ke_hat differenced
        w = p[i, SURFACE_FF] * ramp
        ds = w * ((x - s[i, S_X_PREV]) - (f - s[i, S_F_PREV]) / ke)
        band = p[i, FF_BAND] / ke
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
        if u_pull > 0.0 and ds > band and f < -p[i, ALPHA] * fd:
            u_pull = u_pull + ds - band
    u = u_push + u_pull
    # an active integrator follows the reference (feed-forward): the compliant reference
    # xd + xD + u then stands still, and so does its velocity
    active = p[i, FEEDFORWARD] != 0.0 and (u_push < 0.0 or u_pull > 0.0)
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
        ff = p[i, FEEDFORWARD] * p[i, PERIOD] * vd
        # the lead, ramped in over the first ff_after of contact (it needs no estimate; an
        # impact's force rate does not engage it at once)
        lead = p[i, LEAD] * min(1.0, ct / p[i, FF_AFTER])
        # each integrator's error predicted lead ahead: fd - fe - lead d(fe - fd)/dt for
        # the push side, -alpha fd - fe - lead d(fe + alpha fd)/dt for the pull side
        alpha = p[i, ALPHA]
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
        rk = p[i, RELAX] * ramp
        if rk != 0.0 and u_push < 0.0 and up < 0.0:
            d = rk * (-fd / p[i, KF] - xn)
            d = max(min(d, 0.0), up) if f < fd else max(d, 0.0)
            up -= d
            xn += d
        elif rk != 0.0 and u_pull > 0.0 and ul > 0.0:
            d = rk * (afd / p[i, KF] - xn)
            d = min(max(d, 0.0), ul) if f > -afd else min(d, 0.0)
            ul -= d
            xn += d
    if not (math.isfinite(mx) and math.isfinite(mf) and math.isfinite(fr)
            and math.isfinite(rr)):  # fmt: skip
        return 1
    if commit(s, out, i, acc, xc, vc, xn, vn, up, ul) != 0:
        return 1
    s[i, S_KE_HAT] = ke
    s[i, S_MX] = mx
    s[i, S_MF] = mf
    s[i, S_IN_CONTACT] = contact
    s[i, S_X_PREV] = x
    s[i, S_F_PREV] = f
    s[i, S_CONTACT_T] = ct
    s[i, S_FD_PREV] = fd
    s[i, S_F_RATE] = fr
    s[i, S_R_RATE] = rr
    return 0


@strict_kwargs
class AdaptiveForceImpedanceController(fi_law.StructuredController):
    """The force-impedance controller with a stiffness-adaptive force loop.

    The law of Fig. 4 (eqs. 5-8) with, at every step, an online estimate ``Ke_hat`` of the
    contact stiffness from the measured force and position, and from it the force-loop
    gain ``KF = bandwidth (1 + Kf / Ke_hat) / (1 + Ke_hat / slow_from)`` and the contact
    damping
    ``Bf max(1, sqrt(Ke_hat / damping_from))`` (:class:`StiffnessAdaptation`). With a
    stiffness known exactly the force error decays at ``bandwidth`` on every surface; the
    estimate is biased toward stiffer (slower gains) and returns to ``ke_max`` out of
    contact. With ``feedforward`` an active integrator also follows the reference's
    velocity, so a reference that keeps pressing in leaves no excess over ``fd``, and
    with ``surface_ff`` the surface's estimated motion ``x - fe / Ke_hat``, so a surface
    that rises under the tool (a hump) leaves none either. Below
    the limit, in free space and at rest the controller is the paper's (Fig. 3's static
    relation; no mode switch). See ``docs/controllers.md`` and ``docs/stability.md``.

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
            "rate_up": -math.expm1(-t / a.tau_up), "rate_down": -math.expm1(-t / a.tau_down),
            "f_contact": a.f_contact, "f_gate": a.f_gate, "x_gate": a.x_gate,
            "feedforward": 1.0 if a.feedforward else 0.0, "surface_ff": a.surface_ff,
            "ff_after": a.ff_after, "ff_band": a.ff_band, "lead": a.lead,
            "lead_lp": -math.expm1(-t / a.tau_lead), "relax": -math.expm1(-t * a.relax),
            "land": a.land_gain,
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
        ``adaptation`` (:class:`StiffnessAdaptation`), ``alpha`` [-].

    Returns
    -------
    Controller
    """
    return AdaptiveForceImpedanceController(period, free, contact, **dict(options))


#: The regime in which the law's estimate is analysed frozen
#: (:func:`forceimpedance.analysis.adaptive.frozen_maps`, which sets ``ke_hat`` and the
#: coordinate ``w = u_push - c s_prev`` on top of it): the estimate's update rates 0; long in
#: contact (the feed-forward and the lead at their full weight); the push integrator deep
#: in its active region and over its limit (a large force against fd = 0, which also
#: clamps the pull side; the low-passed force there too); the admittance's offset far
#: beyond its static value (its relaxation winds the integrator further); the last sample
#: far beyond the present position (the surface estimate has moved toward the tool, on the
#: side and beyond the dead band where the feed-forward applies). A unit change of any
#: state or input keeps every one of these; the state is ``[x_delta, v_delta, u_push,
#: f_rate, f_prev]``.
FROZEN = LinearRegime(
    state=("x_delta", "v_delta", "u_push", "f_rate", "f_prev"),
    base_state={"x_delta": -100.0, "u_push": -100.0, "in_contact": 1.0, "contact_t": 1e6,
                "x_prev": 10.0, "f_prev": 1e3, "mf": 1e3},
    base_inputs={"fe": 1e3},
    params={"rate_up": 0.0, "rate_down": 0.0},
)  # fmt: skip

LAW = register(Law(
    name=NAME,
    description="force-impedance, stiffness-adaptive force loop, reference feed-forward",
    params=PARAMS, state=STATE, step=step, build=build,
    options=("adaptation", "alpha"),
    signals=("x_delta", "u_push", "u_pull", "ke_hat"),
    units={"x_delta": "m", "u_push": "m", "u_pull": "m", "ke_hat": "N/m"},
    module=__name__,
))  # fmt: skip

"""Impact force: the simulator against the linear contact model of analysis.impact, and the
bound it gives with the force loop on.

analysis.impact integrates the model with python-control but reads the acceleration law
(eq. 6) off the controller kernel (controllers.linear.linear_maps): against the simulator
it checks the sampled loop and the contact, not the law (test_paper_law.py checks the law
against the paper). The abrupt-stop peak is checked against a separate integration (scipy)
of the paper's equations written out here."""

import functools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import forceimpedance as fi
from forceimpedance.analysis.discrete import kf_max_discrete
from forceimpedance.analysis.impact import approach_peak, contact_response
from forceimpedance.studies.compare import Case, reference_1dof

IDEAL = fi.InnerLoop("ideal")
IMP = fi.paper_impedance(1)


def approach(speed, depth=5e-4, start=-1e-3, n=100001):
    """The suite's approach reference, its contact instant (xd crossing the surface at
    x = 0 on the constant-speed segment) and the reference sampled on n points over the
    second after it."""
    xd = reference_1dof(Case("a", "1dof", {"approach_speed": speed, "depth": depth,
                                           "retract_at": 3.0, "start": start}))  # fmt: skip
    t_contact = 0.2 + 0.02 + (0.0 - (start + 0.5 * speed * 0.02)) / speed
    tau = np.linspace(0.0, 1.0, n)
    x_, v_, a_ = xd.sample(t_contact + tau)
    return xd, t_contact, tau, x_, v_, a_


def predicted(free, contact, ke, speed, **kw):
    xd, tc, tau, x_, v_, a_ = approach(speed, **kw)
    assert abs(x_[0]) < 1e-12 and abs(v_[0] - speed) < 1e-12 and abs(a_[0]) < 1e-9
    fe, t_off = contact_response(free, contact, ke, tau, x_, v_, a_, [0.0, speed, 0.0, 0.0])
    return xd, tc, float(fe[tau <= t_off].max()), t_off


def points_per_second(imp, ke):
    """Samples of the model's second: 50 per radian of its contact mode sqrt((K + Ke)/M),
    so that its peak reads low by at most (1/50)^2 / 8 = 5e-5 (a 10 us grid costs 0.8 s)."""
    w = math.sqrt((float(imp.K[0]) + ke) / float(imp.M[0]))
    return max(1001, int(math.ceil(50.0 * w)) + 1)


@functools.cache
def predicted_paper(ke, speed):
    """:func:`predicted` for the paper's gains, computed once per (ke, speed)."""
    return predicted(IMP, IMP, ke, speed, n=points_per_second(IMP, ke))


@pytest.mark.parametrize("ke", [2e5, 2e6, 2e7])
@pytest.mark.parametrize("speed", [0.002, 0.02])
def test_impact_peak_matches_the_linear_contact_model(ke, speed):
    """Force loop off (fd = inf), 0.1 ms controller: the simulated peak is the linear
    model's within 2 % (the sampled loop's departure from the continuous one grows with
    w T, 0.03 for the 2e7 N/m contact mode)."""
    xd, tc, peak, _ = predicted_paper(ke, speed)
    c = fi.ForceImpedanceController(1e-4, IMP, KF=40.0)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, duration=tc + 1.0,
                         rates=fi.Rates(1e-5, 1e-4, 1e-4), inner_loop=IDEAL)  # fmt: skip
    assert r.fe.max() == pytest.approx(peak, rel=0.02)


@pytest.mark.parametrize("ke", [2e5, 2e6])
def test_impact_peak_at_500_hz(ke):
    """At the paper's 500 Hz the continuous model still gives the impact within 5 % up to
    the paper's 2e6 N/m (20 mm/s: 461 N predicted)."""
    xd, tc, peak, _ = predicted_paper(ke, 0.02)
    c = fi.ForceImpedanceController(2e-3, IMP, KF=40.0)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, duration=tc + 1.0,
                         rates=fi.Rates(1e-4, 1e-3, 2e-3), inner_loop=IDEAL)  # fmt: skip
    assert r.fe.max() == pytest.approx(peak, rel=0.05)


def paper_approach_peak(imp, ke, speed, depth, horizon=1.0):
    """The peak force of approach_peak's task from the paper's equations, integrated by
    scipy (DOP853, rtol 1e-12): states p (penetration, surface at 0), v, xD, vD; fe = Ke p;
    eq. 5 Mf xD'' + Bf xD' + Kf xD = -fe; eq. 6 with u = 0 (force loop off) and an ideal
    inner loop: x'' = xd'' + xD'' + (Bx (xd' + xD' - x') + Kx (xd + xD - x)) / Mx; the
    reference at ``speed`` until ``depth``, then at rest; until the tool would leave the
    surface (p back to 0) or ``horizon``."""
    from scipy.integrate import solve_ivp

    m, b, k = float(imp.M[0]), float(imp.B[0]), float(imp.K[0])
    t_stop = depth / speed

    def rhs(t, z, moving):
        p, v, x_d, v_d = z
        xd, vd = (speed * t, speed) if moving else (depth, 0.0)
        a_d = (-ke * p - b * v_d - k * x_d) / m  # eq. 5
        return [v, a_d + (b * (vd + v_d - v) + k * (xd + x_d - p)) / m, v_d, a_d]  # eq. 6

    def leaves(t, z, moving):
        return z[0]

    leaves.terminal, leaves.direction = True, -1
    peak, z0 = 0.0, [0.0, speed, 0.0, 0.0]
    for moving, span in ((True, (0.0, t_stop)), (False, (t_stop, horizon))):
        sol = solve_ivp(rhs, span, z0, args=(moving,), method="DOP853", rtol=1e-12,
                        atol=1e-15, dense_output=True, events=leaves)  # fmt: skip
        tt = np.linspace(sol.t[0], sol.t[-1], 200001)
        peak = max(peak, ke * float(sol.sol(tt)[0].max()))
        if sol.status == 1:  # left the surface
            break
        z0 = sol.y[:, -1]
    return peak


def test_approach_peak_abrupt_stop():
    """approach_peak (reference stopping dead at the depth) bounds the blended approach of
    the suite (the blend only slows the reference) and equals the paper's equations
    integrated separately: 467.13 N at 20 mm/s, 2e6 N/m. Tolerance 1e-4: approach_peak
    samples its input every 10 us and interpolates across the reference's stop (measured
    4e-11 here, 1.3e-4 at 50 mm/s)."""
    _, _, blended, _ = predicted_paper(2e6, 0.02)
    abrupt = approach_peak(IMP, IMP, 2e6, 0.02, 5e-4)
    assert blended <= abrupt
    assert abrupt == pytest.approx(paper_approach_peak(IMP, 2e6, 0.02, 5e-4), rel=1e-4)


@settings(suppress_health_check=[HealthCheck.filter_too_much])
@given(
    md=st.floats(20.0, 500.0),
    wn=st.floats(10.0, 80.0),
    zeta=st.floats(0.6, 2.0),
    log_ke=st.floats(3.0, 8.0),
    frac=st.floats(0.1, 0.8),
    speed=st.floats(0.001, 0.05),
    fd=st.floats(10.0, 200.0),
)
def test_the_force_loop_only_lowers_the_impact(md, wn, zeta, log_ke, frac, speed, fd):
    """The documented bound: with the force loop on, the first contact's force never
    exceeds the linear impedance model's peak by more than 5 % + 0.5 N (while the model's
    contact holds), for gain sets the sampled analysis calls stable and sampling fine
    against the contact mode, w T < 0.05; and the force loop only lowers it: never above
    the same run's without the force loop.

    w T < 0.05, not the documented 0.1: the sampled loop's own excess over the model grows
    as ~0.55 w T (Md 146 kg, wn 18 rad/s, Ke 3.2e5 N/m, 47 mm/s, force loop off: +6.0 %
    at w T = 0.1, +3.2 % at 0.05, +1.7 % at 0.025), so at 0.1 the 5 % does not hold
    (that example: +5.5 % with fd = 10 N)."""
    ke = 10.0**log_ke
    imp = fi.Impedance(md, 2.0 * zeta * md * wn, md * wn * wn)
    w = math.sqrt((ke + imp.K[0]) / md)
    period = next((p for p in (2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5) if w * p < 0.05), None)
    assume(period is not None)
    kmax = kf_max_discrete(imp, imp, ke, period, period)
    assume(kmax > 0.0)
    depth = 5e-4
    assume(depth * ke < 1e6)  # the planned force stays physical
    n = points_per_second(imp, ke)
    xd, tc, peak, t_off = predicted(imp, imp, ke, speed, depth=depth, n=n)
    peaks = []
    for limit in (fd, math.inf):
        c = fi.ForceImpedanceController(period, imp, KF=frac * min(kmax, 1e4))
        r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, fd=limit, duration=tc + 1.0,
                             rates=fi.Rates(period, period, period), inner_loop=IDEAL)  # fmt: skip
        m = (r.t >= tc) & (r.t <= tc + min(t_off, 1.0))
        peaks.append(r.fe[m].max())
    assert peaks[0] <= 1.05 * peak + 0.5
    assert peaks[0] <= peaks[1] * (1.0 + 1e-12)  # the force loop only lowers the peak


@pytest.mark.parametrize("fd", [math.inf, 60.0])
def test_reference_step_in_contact(fd):
    """In contact at rest (reference 0.1 mm in, 17.8 N at 2e6 N/m), the reference steps to
    0.4 mm in 0.1 s (faster, the 200 kg virtual mass's feedforward pulls the tool off the
    surface, which the linear model does not cover): without the force loop the force
    follows the linear model (2 %); with fd = 60 N it stays under the model's peak
    (5 % + 0.5 N)."""
    ke = 2e6
    kd = IMP.K[0]
    ks = kd * ke / (kd + ke)
    x0, x1, t0, t1 = 1e-4, 4e-4, 0.2, 0.3
    f0 = ks * x0
    xd = fi.Waypoints((0.0, t0, t1), (x0, x0, x1))
    c = fi.ForceImpedanceController(1e-4, IMP, KF=40.0)
    c.reset(x_delta=-f0 / kd)  # the admittance at rest under f0 (Kf xD = -fe)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, fd=fd, duration=1.0, x0=f0 / ke,
                         rates=fi.Rates(1e-5, 1e-4, 1e-4), inner_loop=IDEAL)  # fmt: skip
    t = np.linspace(0.0, 1.0, 100001)
    x_, v_, a_ = xd.sample(t)
    fe, t_off = contact_response(IMP, IMP, ke, t, x_, v_, a_, [f0 / ke, 0.0, -f0 / kd, 0.0])
    assert t_off == math.inf
    assert abs(r.fe[0] - f0) < 1e-9 * f0  # the run starts at rest, as the model does
    if math.isinf(fd):
        assert r.fe.max() == pytest.approx(fe.max(), rel=0.02)
    else:
        assert fe.max() > fd  # the step would pass the limit
        assert r.fe.max() <= 1.05 * fe.max() + 0.5


@pytest.mark.parametrize("fd", [math.inf, 50.0])
def test_recontact_after_an_edge(fd):
    """The surface dropped away and comes back (10 mm in 1 s, a quintic) onto the tool
    resting on its reference 0.5 mm inside the surface's place: the re-contact follows the
    linear model with the surface's velocity as input (2 %), and with fd = 50 N stays under
    its peak (5 % + 0.5 N)."""
    ke = 2e6
    depth = 5e-4
    back = fi.Waypoints((0.0, 1.0), (0.010, 0.0))  # surface offset: 10 mm away, returning
    c = fi.ForceImpedanceController(1e-4, IMP, KF=40.0)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke, offset=back), depth, fd=fd, duration=2.0,
                         rates=fi.Rates(1e-5, 1e-4, 1e-4), inner_loop=IDEAL)  # fmt: skip
    # contact when the surface reaches the tool (at depth): offset(t) = depth
    tt = np.linspace(0.0, 1.0, 1_000_001)
    off = back.sample(tt)[0]
    tc = tt[np.argmax(off <= depth)]
    t = np.linspace(0.0, 2.0 - tc, 200001)
    xe, ve, _ = back.sample(tc + t)
    fe, t_off = contact_response(IMP, IMP, ke, t, depth - xe, np.zeros_like(t), np.zeros_like(t),
                                 [depth - xe[0], 0.0, 0.0, 0.0], ve=ve)  # fmt: skip
    assert t_off == math.inf
    if math.isinf(fd):
        assert r.fe.max() == pytest.approx(fe.max(), rel=0.02)
    else:
        assert fe.max() > fd
        assert r.fe.max() <= 1.05 * fe.max() + 0.5

"""Impact force: the simulator against the linear contact model of analysis.impact (an
independent computation, python-control), and the bound it gives with the force loop on."""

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


def approach(speed, depth=5e-4, start=-1e-3):
    """The suite's approach reference, its contact instant (xd crossing the surface at
    x = 0 on the constant-speed segment) and the linear model's force after it."""
    xd = reference_1dof(Case("a", "1dof", {"approach_speed": speed, "depth": depth,
                                           "retract_at": 3.0, "start": start}))  # fmt: skip
    t_contact = 0.2 + 0.02 + (0.0 - (start + 0.5 * speed * 0.02)) / speed
    tau = np.linspace(0.0, 1.0, 100001)
    x_, v_, a_ = xd.sample(t_contact + tau)
    return xd, t_contact, tau, x_, v_, a_


def predicted(free, contact, ke, speed, **kw):
    xd, tc, tau, x_, v_, a_ = approach(speed, **kw)
    assert abs(x_[0]) < 1e-12 and abs(v_[0] - speed) < 1e-12 and abs(a_[0]) < 1e-9
    fe, t_off = contact_response(free, contact, ke, tau, x_, v_, a_, [0.0, speed, 0.0, 0.0])
    return xd, tc, float(fe[tau <= t_off].max()), t_off


@pytest.mark.parametrize("ke", [2e5, 2e6, 2e7])
@pytest.mark.parametrize("speed", [0.002, 0.02])
def test_impact_peak_matches_the_linear_contact_model(ke, speed):
    """Force loop off (fd = inf), 0.1 ms controller: the simulated peak is the linear
    model's within 2 % (the sampled loop's departure from the continuous one grows with
    w T, 0.03 for the 2e7 N/m contact mode)."""
    xd, tc, peak, _ = predicted(IMP, IMP, ke, speed)
    c = fi.ForceImpedanceController(1e-4, IMP, KF=40.0)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, duration=tc + 1.0,
                         rates=fi.Rates(1e-5, 1e-4, 1e-4), inner_loop=IDEAL)  # fmt: skip
    assert r.fe.max() == pytest.approx(peak, rel=0.02)


@pytest.mark.parametrize("ke", [2e5, 2e6])
def test_impact_peak_at_500_hz(ke):
    """At the paper's 500 Hz the continuous model still gives the impact within 5 % up to
    the paper's 2e6 N/m (20 mm/s: 461 N predicted)."""
    xd, tc, peak, _ = predicted(IMP, IMP, ke, 0.02)
    c = fi.ForceImpedanceController(2e-3, IMP, KF=40.0)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, duration=tc + 1.0,
                         rates=fi.Rates(1e-4, 1e-3, 2e-3), inner_loop=IDEAL)  # fmt: skip
    assert r.fe.max() == pytest.approx(peak, rel=0.05)


def test_approach_peak_abrupt_stop():
    """approach_peak (reference stopping dead at the depth) bounds the blended approach of
    the suite (the blend only slows the reference) and reads 467 N at 20 mm/s, 2e6 N/m."""
    _, _, blended, _ = predicted(IMP, IMP, 2e6, 0.02)
    abrupt = approach_peak(IMP, IMP, 2e6, 0.02, 5e-4)
    assert blended <= abrupt
    assert abrupt == pytest.approx(467.1, abs=0.5)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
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
    against the contact mode (w T < 0.1)."""
    ke = 10.0**log_ke
    imp = fi.Impedance(md, 2.0 * zeta * md * wn, md * wn * wn)
    w = math.sqrt((ke + imp.K[0]) / md)
    period = next((p for p in (2e-3, 5e-4, 1e-4, 2e-5) if w * p < 0.1), None)
    assume(period is not None)
    kmax = kf_max_discrete(imp, imp, ke, period, period)
    assume(kmax > 0.0)
    depth = 5e-4
    assume(depth * ke < 1e6)  # the planned force stays physical
    xd, tc, peak, t_off = predicted(imp, imp, ke, speed, depth=depth)
    c = fi.ForceImpedanceController(period, imp, KF=frac * min(kmax, 1e4))
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, fd=fd, duration=tc + 1.0,
                         rates=fi.Rates(period, period, period), inner_loop=IDEAL)  # fmt: skip
    m = (r.t >= tc) & (r.t <= tc + min(t_off, 1.0))
    assert r.fe[m].max() <= 1.05 * peak + 0.5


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

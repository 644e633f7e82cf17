"""Property tests (hypothesis): for gain sets the sampled-loop analysis calls stable and
surfaces from 1e3 to 1e8 N/m, the force settles at the limit and never beyond it by 1 %, and
the position stays behind xd. Also: every registered scenario is deterministic."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import forceimpedance as fi
from forceimpedance import scenario
from forceimpedance.analysis.discrete import discrete_loop, kf_max_discrete
from forceimpedance.rcid.simulate import simulate_rcid

IDEAL = fi.InnerLoop("ideal")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    md=st.floats(20.0, 500.0),
    wn=st.floats(10.0, 80.0),
    zeta=st.floats(0.6, 2.0),
    log_ke=st.floats(3.0, 8.0),
    fd=st.floats(10.0, 200.0),
    frac=st.floats(0.1, 0.8),
)
def test_force_settles_at_the_limit_and_never_beyond(md, wn, zeta, log_ke, fd, frac):
    ke = 10.0**log_ke
    imp = fi.Impedance(md, 2.0 * zeta * md * wn, md * wn * wn)
    # the slowest controller rate (of three) at which the analysis finds a stable KF
    for period in (2e-3, 5e-4, 1e-4):
        kmax = kf_max_discrete(imp, imp, ke, period, period)
        if kmax > 0.0:
            break
    assume(kmax > 0.0)
    kf = frac * min(kmax, 1e4)
    radius = discrete_loop(imp, imp, kf, ke, period, period).spectral_radius()
    tau = -period / math.log(radius)  # slowest decay of the linear loop [s]
    assume(tau < 3.0)
    duration = 1.0 + 12.0 * tau
    ks = imp.K[0] * ke / (imp.K[0] + ke)
    depth = 4.0 * fd / ks  # the planned force is four times the limit
    c = fi.ForceImpedanceController(period, imp, KF=kf)
    xd = fi.Waypoints((0.0, 0.5), (-1e-3 - fd / ke, depth))
    rates = fi.Rates(period, period, period)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, fd=fd, duration=duration, rates=rates,
                         inner_loop=IDEAL)  # fmt: skip
    final = r.window(duration - 2.0 * tau - 0.05, duration).fe
    assert final.max() <= fd * 1.01
    assert final.mean() >= fd * 0.99
    assert np.all(r.u_push <= 0.0) and np.all(r.u_pull >= 0.0)  # integrators on their side
    tail = r.t > duration - 2.0 * tau - 0.05
    assert np.all(r.x[tail] < r.xd[tail])  # position limited: behind xd


@pytest.mark.parametrize("name", sorted(scenario.registry()))
def test_every_registered_scenario_is_deterministic(name):
    run = scenario.load(name).with_overrides(["duration=4.0"]).build()
    a = simulate_rcid(run)
    b = simulate_rcid(run)
    for sig in a.names:
        np.testing.assert_array_equal(a.signals[sig], b.signals[sig])


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(*[st.floats(allow_nan=True, allow_infinity=True, width=64)] * 7),
        min_size=1,
        max_size=30,
    )
)
def test_the_controller_never_emits_a_non_finite_command(samples):
    c = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    for x, v, fe, xd, vd, ad, fd in samples:
        o = c.step(x, v, fe, xd, vd, ad, fd)
        assert math.isfinite(o.acc_ref[0]) and math.isfinite(o.x_ref[0])
        assert math.isfinite(o.v_ref[0])

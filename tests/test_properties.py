"""Property tests (hypothesis): for gain sets the sampled-loop analysis calls stable and
surfaces from 1e3 to 1e8 N/m, the force settles at the limit and never beyond it by 1 %, and
the position stays behind xd. Also: every registered scenario is deterministic."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import forceimpedance as fi
from forceimpedance.analysis.discrete import discrete_loop, kf_max_discrete
from forceimpedance.errors import ParameterError
from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.studies import scenario

IDEAL = fi.InnerLoop("ideal")


def _stable_case(md, wn, zeta, log_ke, frac):
    """A gain set, stiffness and the slowest controller period (of three) at which the
    sampled-loop analysis finds a stable KF, with the slowest decay time of its linear loop
    (or None when none, or slower than 3 s)."""
    ke = 10.0**log_ke
    imp = fi.Impedance(md, 2.0 * zeta * md * wn, md * wn * wn)
    for period in (2e-3, 5e-4, 1e-4):
        kmax = kf_max_discrete(imp, imp, ke, period, period)
        if kmax > 0.0:
            break
    if kmax <= 0.0:
        return None
    kf = frac * min(kmax, 1e4)
    radius = discrete_loop(imp, imp, kf, ke, period, period).spectral_radius()
    tau = -period / math.log(radius)
    if tau >= 3.0:
        return None
    return imp, ke, kf, period, tau


@settings(suppress_health_check=[HealthCheck.filter_too_much])
@given(
    md=st.floats(20.0, 500.0),
    wn=st.floats(10.0, 80.0),
    zeta=st.floats(0.6, 2.0),
    log_ke=st.floats(3.0, 8.0),
    fd=st.floats(10.0, 200.0),
    frac=st.floats(0.1, 0.8),
)
def test_force_settles_at_the_limit_and_never_beyond(md, wn, zeta, log_ke, fd, frac):
    case = _stable_case(md, wn, zeta, log_ke, frac)
    assume(case is not None)
    imp, ke, kf, period, tau = case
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


# the RCID's scenarios; the arm's (plant = "arm") are checked in tests/test_arm.py
@pytest.mark.parametrize(
    "name", sorted(n for n in scenario.registry() if scenario.load(n).data.get("plant") == "rcid")
)
def test_every_registered_scenario_is_deterministic(name, rcid_run):
    # 6 s: the same run as test_rcid_sim.py's case2 checks, simulated once per session
    a, run, _ = rcid_run(name, "duration=6.0", metrics=False)
    b = simulate_rcid(run)
    for sig in a.names:
        np.testing.assert_array_equal(a.signals[sig], b.signals[sig])


# each example costs ~10 us of stepping: five times the profile's count (150 under ``ci``)
@settings(max_examples=5 * settings.default.max_examples)
@given(
    st.lists(
        st.tuples(*[st.floats(allow_nan=True, allow_infinity=True, width=64)] * 7),
        min_size=1,
        max_size=30,
    )
)
def test_the_controller_never_emits_a_non_finite_command(samples):
    """Any float inputs, NaN and inf included, through the real-time path (the compiled
    guard, which takes a negative fd as invalid data) and through ``step`` (which refuses a
    negative fd with a ParameterError instead, the state not advanced): the commands are
    always finite, and both paths give the same ones."""
    c = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    rt = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    cur = [np.zeros(1) for _ in range(8)]
    out = np.zeros((1, 4))
    step_rt = rt.realtime_step(*cur, out=out)
    for x, v, fe, xd, vd, ad, fd in samples:
        for arr, value in zip(cur, (x, v, fe, xd, vd, ad, fd, 0.0), strict=True):
            arr[0] = value
        step_rt()
        assert np.all(np.isfinite(out[0, :3]))
        if fd < 0.0:
            with pytest.raises(ParameterError, match="fd must be >= 0"):
                c.step(x, v, fe, xd, vd, ad, fd)
            c.step(x, v, fe, xd, vd, ad, math.nan)  # the guard's invalid step, as rt's
        else:
            c.step(x, v, fe, xd, vd, ad, fd)
        o = c.output
        assert math.isfinite(o.acc_ref[0]) and math.isfinite(o.x_ref[0])
        assert math.isfinite(o.v_ref[0])
        assert (o.acc_ref[0], o.x_ref[0], o.v_ref[0]) == tuple(out[0, :3])


@settings(suppress_health_check=[HealthCheck.filter_too_much])
@given(
    md=st.floats(20.0, 500.0),
    wn=st.floats(10.0, 80.0),
    zeta=st.floats(0.6, 2.0),
    log_ke=st.floats(3.0, 8.0),
    fd=st.floats(10.0, 200.0),
    frac=st.floats(0.1, 0.8),
)
def test_pulling_force_settles_at_minus_alpha_fd(md, wn, zeta, log_ke, fd, frac):
    """A part bonded to the tool (the run starts at rest in contact, below the push limit),
    the reference withdrawn far enough to pull four times the pulling limit: the force
    settles at -alpha fd, never beyond it by 1 %, and the tool stays ahead of the
    withdrawing reference. (An impact is left out: see the divergence test below.)"""
    case = _stable_case(md, wn, zeta, log_ke, frac)
    assume(case is not None)
    imp, ke, kf, period, tau = case
    alpha = 0.25
    ks = imp.K[0] * ke / (imp.K[0] + ke)
    touch = 0.5 * fd / ks  # pressing at half the limit
    pull = -4.0 * alpha * fd / ks  # planned pull: four times the pulling limit
    t_pull = 0.1
    duration = t_pull + 0.5 + 12.0 * tau
    c = fi.ForceImpedanceController(period, imp, KF=kf, alpha=alpha)
    xd = fi.Waypoints((0.0, t_pull, t_pull + 0.5), (touch, touch, pull))
    surf = fi.ElasticSurface(ke, bilateral=True)
    rates = fi.Rates(period, period, period)
    r = fi.simulate_1dof(c, surf, xd, fd=fd, duration=duration, rates=rates, inner_loop=IDEAL,
                         x0=ks * touch / ke)  # fmt: skip
    tail = r.t > duration - 2.0 * tau - 0.05
    final = r.fe[tail]
    assert final.min() >= -alpha * fd * 1.01
    assert final.mean() <= -alpha * fd * 0.99
    assert np.all(r.u_push <= 0.0) and np.all(r.u_pull >= 0.0)
    assert np.all(r.x[tail] > r.xd[tail])  # position limited on the pulling side


def test_bonded_impact_divergence_is_stopped():
    """Found by the property test above, when it started with an impact: on a bonded part
    the impact rings the lightly damped contact mode (damping ratio 0.045) past both limits,
    and the oscillation, switching between the push and the pull integrators, grows without
    bound, although each integrator's linear loop is stable (KF = 0.75 of the sampled
    bound). The simulator stops the run at the penetration limit with the time."""
    md, wn, zeta, ke, fd = 20.0, 10.0, 1.0, 1e6, 10.0
    imp = fi.Impedance(md, 2.0 * zeta * md * wn, md * wn * wn)
    period = 5e-4
    kmax = kf_max_discrete(imp, imp, ke, period, period)
    kf = 0.75 * kmax
    assert discrete_loop(imp, imp, kf, ke, period, period).spectral_radius() < 1.0
    touch = 0.5 * fd / (imp.K[0] * ke / (imp.K[0] + ke))
    c = fi.ForceImpedanceController(period, imp, KF=kf)
    xd = fi.Waypoints((0.0, 0.5), (-1e-3, touch))
    with pytest.raises(fi.SimulationError, match=r"stopped at t=[0-9.]+ s: the penetration "
                       r"exceeded 1000 mm"):  # fmt: skip
        fi.simulate_1dof(c, fi.ElasticSurface(ke, bilateral=True), xd, fd=fd, duration=20.0,
                         rates=fi.Rates(period, period, period), inner_loop=IDEAL)  # fmt: skip
    # the same impact on an ordinary (unilateral) surface settles
    c.reset()
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, fd=fd, duration=20.0,
                         rates=fi.Rates(period, period, period), inner_loop=IDEAL)  # fmt: skip
    assert abs(r.fe[-1] - 0.5 * fd) < 0.01 * fd


@settings(suppress_health_check=[HealthCheck.filter_too_much])
@given(
    md=st.floats(20.0, 500.0),
    wn=st.floats(10.0, 80.0),
    zeta=st.floats(0.6, 2.0),
    log_ke=st.floats(5.0, 8.0),
    frac=st.floats(0.1, 0.8),
    levels=st.lists(st.sampled_from([0.0, 10.0, 50.0, 120.0]), min_size=2, max_size=4),
    ramp=st.booleans(),
    gap=st.booleans(),
)
def test_transients_keep_the_integrators_on_their_side(md, wn, zeta, log_ke, frac, levels,
                                                       ramp, gap):  # fmt: skip
    """fd stepping or ramping between levels (zero included), the surface dropping away and
    coming back: the integrators never leave their sides;
    no windup: every level is reached again within its hold (the way back to the surface,
    once fd returns, is at the integrator's rate KF fd / Kf); at the end of each hold the
    force is within
    fd (1 +- 1 %) +- 1 % of the largest level (1.2 N; what matters when fd = 0, which the
    force approaches only asymptotically)."""
    case = _stable_case(md, wn, zeta, log_ke, frac)
    assume(case is not None)
    imp, ke, kf, period, tau = case
    kd = imp.K[0]
    ks = kd * ke / (kd + ke)
    depth = 1.5 * 120.0 / ks  # every level is force limited
    # settling of the contact loop, plus the way back from a reference pulled back to the
    # surface at the slowest return rate (KF 10 N / Kd)
    hold = 1.0 + 12.0 * tau + 2.0 * (depth + 1e-3) * kd / (kf * 10.0)
    assume(hold < 60.0)
    t0 = max(0.5, depth / 0.02)  # approach at 20 mm/s at most
    times, values = [0.0], [levels[0]]
    for i, f in enumerate(levels[1:], start=1):
        t = t0 + i * hold
        times += [t, t + (0.2 * hold if ramp else period)]
        values += [values[-1], f]
    fd = fi.Waypoints(tuple(times), tuple(values))
    duration = t0 + len(levels) * hold + 0.2 * hold
    offset = None
    if gap:  # the surface drops 5 mm away early in the first hold, then comes back slowly
        offset = fi.Waypoints((t0 + 0.1 * hold, t0 + 0.1 * hold + period, t0 + 0.15 * hold,
                               t0 + 0.2 * hold), (0.0, 5e-3, 5e-3, 0.0))  # fmt: skip
    c = fi.ForceImpedanceController(period, imp, KF=kf)
    xd = fi.Waypoints((0.0, t0), (-1e-3, depth))
    rates = fi.Rates(period, period, period)
    r = fi.simulate_1dof(c, fi.ElasticSurface(ke, offset=offset), xd, fd=fd, duration=duration,
                         rates=rates, inner_loop=IDEAL)  # fmt: skip
    assert np.all(r.u_push <= 0.0) and np.all(r.u_pull >= 0.0)
    for i, f in enumerate(levels):
        end = t0 + (i + 1) * hold  # the end of level i's hold, before the next change
        m = (r.t > end - 2.0 * tau - 0.05) & (r.t <= end)
        seg = r.fe[m]
        tol = 0.01 * 120.0
        assert seg.max() <= f * 1.01 + tol
        assert seg.mean() >= f * 0.99 - tol  # reached: no windup held it back

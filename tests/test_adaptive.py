"""The stiffness-adaptive force-impedance controller (``force_impedance_adaptive``): its
kernel pieces against independent computations, the estimate's convergence and its
behaviour at contact loss, the exact cap under a reference that keeps pressing in, the
paper's free-space and static behaviour kept, and property tests of the cap and of finite
commands over random stiffness, stiffness steps and ramps, contact loss and re-contact."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

import forceimpedance as fi
from forceimpedance import laws
from forceimpedance.analysis.adaptive import bandwidth_margin
from forceimpedance.analysis.discrete import kf_max_discrete
from forceimpedance.controllers import LawConfig, build_controller
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import zoh as k
from forceimpedance.laws import AdaptiveForceImpedanceController, StiffnessAdaptation
from forceimpedance.studies.compare import load_suite, run_case

T = 2e-3  # s, the controller period of the suite (500 Hz)
FD = 50.0  # N


def _imp():
    return fi.paper_impedance(1)


def test_registered_and_bad_adaptation_rejected():
    assert "force_impedance_adaptive" in laws.names()
    ctrl = build_controller("force_impedance_adaptive", T, _imp())
    assert isinstance(ctrl, AdaptiveForceImpedanceController)
    assert ctrl.law is laws.get("force_impedance_adaptive")
    assert laws.law_of(ctrl.params) is ctrl.law
    with pytest.raises(ParameterError, match="ke_min must be < ke_max"):
        StiffnessAdaptation(ke_min=1e6, ke_max=1e5)
    with pytest.raises(ParameterError, match="bandwidth must be > 0"):
        StiffnessAdaptation(bandwidth=-1.0)
    with pytest.raises(ParameterError, match="adaptation must be a StiffnessAdaptation"):
        AdaptiveForceImpedanceController(T, _imp(), adaptation={"bandwidth": 5.0})


@pytest.mark.parametrize(
    "m, b, kk, t",
    [
        (200.0, 1.2e4, 1.8e5, 2e-3),
        (200.0, 8.5e4, 1.8e5, 2e-3),
        (1.0, 40.0, 400.0, 1e-3),
        (5.0, 1.0, 1e6, 1e-2),
    ],
)
def test_kernel_zoh_equals_scipy_expm(m, b, kk, t):
    """The kernel's scaling-and-squaring Taylor exponential against scipy's Pade one
    (independent algorithm): agreement to 1e-12 of the largest coefficient (both are
    accurate to ~1e-15 relative; the squarings add a few ulps)."""
    aug = np.zeros((3, 3))
    aug[:2, :2] = [[0.0, 1.0], [-kk / m, -b / m]]
    aug[1, 2] = -1.0 / m
    e = expm(aug * t)
    ref = np.array([e[0, 0], e[0, 1], e[1, 0], e[1, 1], e[0, 2], e[1, 2]])
    got = np.array(k.zoh_admittance(m, b, kk, t))
    scale = np.abs(ref).max()
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * scale)


def test_frozen_estimate_is_the_structured_law_with_the_scheduled_gains(rng):
    """With the estimate pinned (ke_min ~ ke_max = Ke), no feed-forwards, no lead, no
    relaxation and no landing gain, a step of the
    adaptive law is the paper's Fig. 4 law with KF = lam (1 + Kf/Ke), lam = bandwidth /
    (1 + Ke/slow_from), and Bf scaled by sqrt(Ke/damping_from): what docs/stability.md's
    frozen-loop analysis (analysis.discrete) assumes. Agreement 1e-9 relative (the two
    exponentials differ by rounding only)."""
    imp = _imp()
    for ke in (3e3, 2e6, 2e7):
        a = StiffnessAdaptation(ke_min=ke, ke_max=ke * (1 + 1e-12), feedforward=False,
                                surface_ff=0.0, lead=0.0, relax=0.0, land_gain=1.0)
        ad = AdaptiveForceImpedanceController(T, imp, adaptation=a)
        contact = fi.Impedance(200.0, a.damping(ke, 1.2e4), 1.8e5)
        ref = fi.ForceImpedanceController(T, imp, contact, KF=a.kf(ke, 1.8e5))
        for _ in range(200):
            w = dict(
                x=rng.normal(0, 1e-4),
                v=rng.normal(0, 1e-3),
                fe=rng.uniform(5, 150),
                xd=rng.normal(0, 1e-4),
                vd=rng.normal(0, 1e-3),
                ad=0.0,
                fd=FD,
            )
            o1 = ad.step(**w)
            o2 = ref.step(**w)
            for name in ("acc_ref", "x_ref", "v_ref"):
                v1, v2 = getattr(o1, name)[0], getattr(o2, name)[0]
                assert v1 == pytest.approx(v2, rel=1e-9, abs=1e-12), (ke, name)
        s1, s2 = ad.state, ref.state
        assert s1.u_push[0] == pytest.approx(s2.u_push[0], rel=1e-9, abs=1e-15)
        assert s1.x_delta[0] == pytest.approx(s2.x_delta[0], rel=1e-9, abs=1e-15)


def test_frozen_loop_reader_agrees_with_the_structured_loop_analysis():
    """analysis.adaptive reads the frozen adaptive law off the kernel and closes it around
    the 1-dof model; without the surface feed-forward that loop is the Fig. 4 loop with
    the scheduled gains, whose bound analysis.discrete computes independently (from the
    structured form's maps): margin = kf_max_discrete / KF(Ke_hat), within the two
    bisections' tolerances (1e-3 relative). The lead and the relaxation off: they are the
    adaptive law's own (checked against simulation in test_lead_margin_matches_simulation
    and test_relaxation_margin_matches_simulation)."""
    imp = _imp()
    a = StiffnessAdaptation(surface_ff=0.0, lead=0.0, relax=0.0)
    ctrl = AdaptiveForceImpedanceController(T, imp, adaptation=a)
    for ke, ke_hat in ((1e3, 2e3), (1e5, 1e5), (2e6, 1e6), (1e7, 5e7)):
        contact = fi.Impedance(200.0, a.damping(ke_hat, 1.2e4), 1.8e5)
        ref = kf_max_discrete(imp, contact, ke, 2e-3, 1e-3) / a.kf(ke_hat, 1.8e5)
        assert bandwidth_margin(ctrl.params, ke, ke_hat) == pytest.approx(ref, rel=2e-3)


def test_lead_margin_matches_simulation():
    """The frozen-loop reader with the lead (a state for the filtered rate and one for the
    last force sample) against the kernel in closed loop: a lead of 0.1 s (five times the
    default, so that the lead, not the integrator, sets the bound) on 1e6 N/m with the
    estimate pinned at the truth. The analysis gives a bandwidth margin m = 0.94; after a
    5 N step of fd the simulated force error decays at 0.9 m (envelope ratio 0.052) and
    does not at 1.1 m (1.0: the limit cycle that the integrator's clamp makes of the
    instability). Without the lead the same check gives the analysis' 2.28 (0.043 at
    0.9 m, 1.0 at 1.1 m)."""
    from forceimpedance.analysis.adaptive import bandwidth_margin as bm

    imp = _imp()
    ke = 1e6

    def ctrl(scale):
        a = StiffnessAdaptation(ke_min=ke, ke_max=ke * (1 + 1e-12), surface_ff=0.0,
                                lead=0.1, ff_after=1e-3, bandwidth=25.0 * scale)
        return AdaptiveForceImpedanceController(T, imp, adaptation=a)

    m = bm(ctrl(1.0).params, ke, ke)
    assert 0.3 < m < 3.0  # the lead sets the bound in this range
    assert _envelope_ratio(ctrl(0.9 * m), ke) < 0.1
    assert _envelope_ratio(ctrl(1.1 * m), ke) > 0.5


def _envelope_ratio(c, ke):
    """Step ``c`` in closed loop with a unit mass on an elastic surface ``ke`` (ideal
    acceleration tracking), fd 40 -> 45 N at 1 s; the largest force error after 3 s over
    the largest from 1.5 to 2.5 s (< 1: decaying, ~1: a sustained oscillation)."""
    x, v = 0.0, 0.0
    f_hist = []
    for i in range(int(4.0 / T)):
        t = i * T
        fd = 40.0 if t < 1.0 else 45.0
        f = ke * x if x > 0.0 else 0.0
        out = c.step(x=x, v=v, fe=f, xd=1e-3, vd=0.0, fd=fd)
        a = float(out.acc_ref[0])
        x, v = x + v * T + 0.5 * a * T * T, v + a * T
        f_hist.append(f - fd)
    e = np.abs(np.array(f_hist))
    return e[int(3.0 / T):].max() / e[int(1.5 / T):int(2.5 / T)].max()


def test_relaxation_margin_matches_simulation():
    """The frozen-loop reader with the admittance's relaxation against the kernel in closed
    loop (as the lead's check above): relax = 1000 1/s (the largest allowed, so that it
    moves the bound) on 1e6 N/m, the estimate pinned at the truth, no lead, no
    feed-forward. The analysis gives a margin m = 1.89 (2.28 without the relaxation); the
    simulated force error decays at 0.9 m (envelope ratio 0.016) and does not at 1.1 m
    (1.005), where without the relaxation it decays (0.065)."""
    ke = 1e6

    def ctrl(scale, relax):
        a = StiffnessAdaptation(ke_min=ke, ke_max=ke * (1 + 1e-12), surface_ff=0.0, lead=0.0,
                                relax=relax, ff_after=1e-3, bandwidth=25.0 * scale)
        return AdaptiveForceImpedanceController(T, _imp(), adaptation=a)

    m = bandwidth_margin(ctrl(1.0, 1000.0).params, ke, ke)
    m0 = bandwidth_margin(ctrl(1.0, 0.0).params, ke, ke)
    assert m < 0.9 * m0  # the relaxation moves the bound
    assert _envelope_ratio(ctrl(0.9 * m, 1000.0), ke) < 0.1
    assert _envelope_ratio(ctrl(1.1 * m, 1000.0), ke) > 0.5
    assert _envelope_ratio(ctrl(1.1 * m, 0.0), ke) < 0.2


RATIOS = (0.5, 1.0, 2.0, 10.0)  # estimate / truth, and the prior ke_max beside them


def _regimes():
    """The frozen law's regimes: the defaults (feed-forward, lead and relaxation acting),
    the feed-forward off (inside its dead band, at rest in contact), and the relaxation
    clamped as well (at rest its step changes sign with the noise)."""
    return [AdaptiveForceImpedanceController(T, _imp(), adaptation=StiffnessAdaptation(**kw))
            for kw in ({}, {"surface_ff": 0.0}, {"surface_ff": 0.0, "relax": 0.0})]  # fmt: skip


def _margins(ctrl, ke, plant, inner_dt=1e-3):
    a = ctrl.adaptation
    hats = [min(max(r * ke, a.ke_min), a.ke_max) for r in RATIOS] + [a.ke_max]
    return [bandwidth_margin(ctrl.params, ke, h, plant, 2e-3, inner_dt) for h in hats]


@pytest.mark.parametrize("ke", [1e3, 1e4, 1e5, 1e6, 2e6, 5e6, 1e7])
def test_frozen_scheduled_loop_is_stable_with_margin_on_the_1dof_model(ke):
    """The default schedule with the surface feed-forward, the lead and the relaxation,
    frozen at estimates from half to ten times the truth and at the prior: the 1-dof
    sampled loop (500 Hz, 1 kHz ideal inner loop) keeps a bandwidth margin of at least 1.5
    (measured minimum 1.55, at 1e6 N/m with a tenfold overestimate; 1.57 without the
    relaxation, 1.67 without the lead)."""
    default, rest, still = _regimes()
    m = _margins(default, ke, "1dof")
    assert min(m) >= 1.5, m
    # at rest in contact the feed-forward is off (inside its dead band): measured minimum
    # 1.08, at 1e3 N/m with a twofold underestimate, with the relaxation acting or clamped
    # (1.12 without the lead)
    assert min(_margins(rest, ke, "1dof")) >= 1.05
    assert min(_margins(still, ke, "1dof")) >= 1.05


@pytest.mark.parametrize("ke", [1e5, 1e6, 2e6, 5e6, 1e7, 3e7])
def test_frozen_scheduled_loop_is_stable_with_margin_on_the_rcid_model(ke):
    """The same on the RCID axis model at its rates (500 Hz controller, 1 kHz inner loop)
    outside the band where no gain is stable: margin >= 2.5 (measured minimum 2.58 at 1e5
    N/m with the estimate at half the truth; 2.61 without the relaxation); at rest, the
    feed-forward off, >= 1.5 (measured 1.71 there with the relaxation acting, 1.78 with it
    clamped)."""
    default, rest, still = _regimes()
    m = _margins(default, ke, "rcid")
    assert min(m) >= 2.5, m
    assert min(_margins(rest, ke, "rcid")) >= 1.5
    assert min(_margins(still, ke, "rcid")) >= 1.5


def test_rcid_2e7_has_no_stable_gain_at_1khz_and_margin_at_2khz():
    """At 2e7 N/m the RCID's bare contact mode meets its 1 kHz inner loop's Nyquist
    frequency (docs/stability.md section 5): the frozen adaptive loop is unstable for any
    bandwidth and any estimate (margin 0), so no schedule can hold the cap there at the
    paper's rates; with a 2 kHz inner loop the margin is >= 3 (measured 7.9)."""
    ctrl = AdaptiveForceImpedanceController(T, _imp())
    assert _margins(ctrl, 2e7, "rcid") == [0.0] * 5
    assert min(_margins(ctrl, 2e7, "rcid", 5e-4)) >= 3.0


def _run_1dof(case_name, controller="force_impedance_adaptive"):
    case = {c.name: c for c in load_suite()}[case_name]
    return run_case(case, controller)


@pytest.mark.parametrize(
    "name, ke", [("stiffness_1e3", 1e3), ("stiffness_1e5", 1e5), ("stiffness_1e7", 1e7)]
)
def test_estimate_converges_from_above_and_the_cap_holds(name, ke):
    """On the suite's 1-dof cases: the stiffness estimate ends within +100 % / -10 % of the
    true stiffness (biased stiffer by design: upward 5x faster than downward; measured
    +6.8 % at 1e3, +11.4 % at 1e5, +34 % at 1e7, where the integrator is active from the
    first steps and the estimate descends only on force changes beyond ACTIVE_GATE f_gate,
    at 0.3 times the rate (+70 % before the admittance's relaxation); a factor 2 is inside
    the range of estimates, 0.5..10x, over which the frozen loop's margins are checked),
    and after 0.2 s of contact the force never exceeds 1.05 fd + 1 N. Over 4 other noise
    seeds and one ulp of Ke the final ratio moved by 0.052 at 1e3 N/m (1.050 .. 1.120),
    0.042 at 1e5, 0.033 at 1e7: the lower bound of 0.9 is 3 of them below the 1e3 case's
    1.068 (-2 % was 1.7); the largest late force stayed 2.5 N or more under the cap
    (spread 0.12 N)."""
    from forceimpedance.controllers.gains import paper_impedance
    from forceimpedance.plants.onedof.inner_loop import InnerLoop
    from forceimpedance.plants.onedof.sensor import ForceSensor
    from forceimpedance.plants.onedof.surface import ElasticSurface
    from forceimpedance.sim.onedof import simulate_1dof
    from forceimpedance.sim.rates import Rates
    from forceimpedance.studies.compare import reference_1dof

    case = {c.name: c for c in load_suite()}[name]
    d = case.data
    ctrl = build_controller("force_impedance_adaptive", T, paper_impedance(1))
    r = simulate_1dof(
        ctrl,
        ElasticSurface(ke, 0.0),
        reference_1dof(case),
        fd=FD,
        duration=float(d["retract_at"]),
        rates=Rates(1e-4, 1e-3, 2e-3),
        inner_loop=InnerLoop("ideal"),
        force_sensor=ForceSensor(noise=0.1, seed=1),
    )
    ke_end = r.signals["ke_hat"][-1]
    assert 0.9 * ke <= ke_end <= 2.0 * ke
    contact = r.fe > 0.5
    late = r.t >= r.t[np.argmax(contact)] + 0.2
    assert r.fe[late].max() <= 1.05 * FD + 1.0


def _one_step_with_and_without_relaxation(ctrl, **w):
    """Step ``ctrl`` and a copy of it (same state) whose relaxation is off; return both
    states after the step."""
    import copy

    probe = copy.deepcopy(ctrl)
    params = probe.params.copy()
    params["relax"] = 0.0
    probe.params = params
    ctrl.step(**w)
    probe.step(**w)
    return ctrl.state_array[0].copy(), probe.state_array[0].copy()


def test_relaxation_moves_the_admittance_not_the_compliant_reference():
    """The relaxation moves xD toward -fd / Kf and the active integrator by the opposite
    amount: from the same state, a step with it and a step without leave the same
    compliant reference xd + xD + u (1e-12 relative) with different xD, over the limit
    (xD less compressed, the integrator wound further) and under it (the opposite); in
    the first ff_after of contact (the ramp) nothing is transferred (bit-identical)."""
    ctrl = AdaptiveForceImpedanceController(T, _imp())
    kf = 1.8e5
    assert ctrl.adaptation.relax > 0.0
    over = dict(x=1e-5, v=0.0, fe=100.0, xd=1e-3, fd=FD)
    for _ in range(50):  # 0.1 s in contact: inside the ramp
        ctrl.step(**over)
    on, off = _one_step_with_and_without_relaxation(ctrl, **over)
    assert on.tobytes() == off.tobytes()
    for _ in range(300):  # 0.7 s in contact, over the limit: the integrator winds in
        ctrl.step(**over)
    assert ctrl.state_array["u_push"][0] < 0.0
    on, off = _one_step_with_and_without_relaxation(ctrl, **over)
    assert float(on["x_delta"] + on["u_push"]) == pytest.approx(
        float(off["x_delta"] + off["u_push"]), rel=1e-12)  # fmt: skip
    assert float(on["x_delta"]) - float(off["x_delta"]) > 1e-8  # toward -fd / Kf
    assert float(on["x_delta"]) < -FD / kf < 0.0  # still beyond it: fe > fd
    under = dict(x=1e-5, v=0.0, fe=30.0, xd=1e-3, fd=FD)
    for _ in range(100):  # the force drops under the limit: xD relaxes above -fd / Kf
        ctrl.step(**under)
    assert float(ctrl.state_array["x_delta"][0]) > -FD / kf
    on, off = _one_step_with_and_without_relaxation(ctrl, **under)
    assert float(on["x_delta"] + on["u_push"]) == pytest.approx(
        float(off["x_delta"] + off["u_push"]), rel=1e-12)  # fmt: skip
    assert float(off["x_delta"]) - float(on["x_delta"]) > 1e-8
    # the next command of the controller sees that compliant reference
    nxt = ctrl.step(**under)
    assert float(nxt.x_ref[0]) == pytest.approx(
        1e-3 + float(on["x_delta"] + on["u_push"]), rel=1e-9)  # fmt: skip


def test_relaxation_on_the_pull_side_and_never_rewinding_a_released_integrator():
    """The pull side mirrors the push side (pulling over alpha fd: xD toward alpha fd / Kf,
    the pull integrator wound further, the compliant reference unchanged); and a
    withdrawal at 20 mm/s from a capped press on 1e4 N/m, where the lead's predicted error
    releases the push integrator while the measured force is still over fd: the
    relaxation never holds on to an integrator that its own step released (found by review:
    it did on 4 steps of this run)."""

    from forceimpedance.controllers.gains import paper_impedance

    ctrl = AdaptiveForceImpedanceController(T, _imp(), alpha=0.25)
    pulled = dict(x=-1e-5, v=0.0, fe=-40.0, xd=-1e-3, fd=FD)  # over alpha fd = 12.5 N
    for _ in range(400):
        ctrl.step(**pulled)
    assert ctrl.state_array["u_pull"][0] > 0.0
    on, off = _one_step_with_and_without_relaxation(ctrl, **pulled)
    assert float(on["x_delta"] + on["u_pull"]) == pytest.approx(
        float(off["x_delta"] + off["u_pull"]), rel=1e-12)  # fmt: skip
    assert float(off["x_delta"]) - float(on["x_delta"]) > 1e-8  # toward +alpha fd / Kf

    ke = 1e4
    c = AdaptiveForceImpedanceController(T, paper_impedance(1))
    x, v = -1e-3, 0.0
    noise = np.random.default_rng(1).normal(0.0, 0.1, 1250)
    rewound = 0
    for i in range(1250):
        t = i * T
        deep = FD / ke + 3e-3
        if t < 1.0:
            xd = min(-1e-3 + 0.01 * t, deep)
            vd = 0.01 if xd < deep else 0.0
        else:
            xd, vd = deep - 0.02 * (t - 1.0), -0.02
        f = ke * x if x > 0.0 else 0.0
        w = dict(x=x, v=v, fe=f + noise[i], xd=xd, vd=vd, fd=FD)
        before = float(c.state_array["u_push"][0])
        on, off = _one_step_with_and_without_relaxation(c, **w)
        a = float(c.output.acc_ref[0])
        released = before < 0.0 and float(off["u_push"]) == 0.0
        rewound += released and float(on["u_push"]) < 0.0
        x, v = x + v * T + 0.5 * a * T * T, v + a * T
    assert rewound == 0


def test_no_limit_with_alpha_zero_keeps_the_pull_side_finite():
    """alpha = 0 and fd = inf (no limit, step's default) while the pull integrator is
    active: the pull limit alpha fd is 0 (alpha = 0: no pulling allowed), not NaN (found by
    review: the relaxation's NaN held the axis in F_INVALID with its last acceleration for
    good); the law goes on (the integrator keeps limiting the pull) with finite commands."""
    from forceimpedance.controllers import F_INVALID

    c = AdaptiveForceImpedanceController(T, _imp(), alpha=0.0)
    for _ in range(400):
        c.step(x=-1e-5, v=0.0, fe=-40.0, xd=-1e-3, fd=FD)
    u0 = float(c.state_array["u_pull"][0])
    assert u0 > 0.0
    for _ in range(20):
        out = c.step(x=-1e-5, v=0.0, fe=-5.0, xd=-1e-3)
        assert not int(out.fault[0]) & F_INVALID
        assert math.isfinite(float(out.acc_ref[0]))
    assert float(c.state_array["u_pull"][0]) > u0  # the state advanced: 5 N pulled over 0


def test_a_deep_copy_steps_on_its_own():
    """copy.deepcopy of a controller: its output views its own record (before, the copy's
    step returned the outputs of the original's last step)."""
    import copy

    a = AdaptiveForceImpedanceController(T, _imp())
    a.step(x=0.0, v=0.0, fe=0.0, xd=1e-3, fd=FD)
    b = copy.deepcopy(a)
    out_b = b.step(x=0.0, v=0.0, fe=0.0, xd=2e-3, fd=FD)
    assert float(out_b.acc_ref[0]) == pytest.approx(1.8e5 * 2e-3 / 200.0, rel=1e-9)
    assert float(a.output.acc_ref[0]) == pytest.approx(1.8e5 * 1e-3 / 200.0, rel=1e-9)


@pytest.mark.parametrize("name", ["stiffness_1e5", "stiffness_1e6", "stiffness_1e7"])
def test_settling_within_half_a_second_from_first_contact(name):
    """Issue 12's settling goal on the suite's cases whose references allow it (at 1e3 and
    1e4 N/m the reference itself needs 0.94 s and 0.50 s from first contact to press
    0.98 fd into the surface): within 2 % of the capped force in <= 0.5 s (measured 0.49,
    0.28, 0.42 s; without the admittance's relaxation 0.50, 0.38 and 0.89 s: only the
    1e7 N/m case needs it, tested below). Spread over 4 other noise seeds and one ulp of
    Ke: 0.0042, 0.0023, 0.0073 s; the closest margin, 0.021 s at 1e5 N/m, is 5 of them."""
    assert _run_1dof(name)["settling_2pct_s"] <= 0.5


def test_without_the_relaxation_the_stiff_landing_settles_slowly(monkeypatch):
    """The check above can fail: with relax = 0 the 1e7 N/m case settles in 0.89 s (the
    admittance's slow pole Kf / Bf' sets the integrator's pace)."""
    import forceimpedance.studies.compare as cmp

    def build(name, period, free, contact=None, **kw):
        return AdaptiveForceImpedanceController(
            period, free, contact, adaptation=StiffnessAdaptation(relax=0.0)
        )

    monkeypatch.setattr(cmp, "build_controller", build)
    assert _run_1dof("stiffness_1e7")["settling_2pct_s"] > 0.7


def test_estimate_returns_to_its_prior_at_contact_loss():
    ctrl = AdaptiveForceImpedanceController(T, _imp())
    ke_max = ctrl.adaptation.ke_max
    # contact at 1e4 N/m with the tool moving in: the estimate falls toward 1e4
    x = 0.0
    for _ in range(300):
        x += 1e-5
        ctrl.step(x=x, v=5e-3, fe=1e4 * x, xd=x, fd=1e3)
    assert ctrl.state_array["ke_hat"][0] == pytest.approx(1e4, rel=0.05)
    ctrl.step(x=-1e-3, v=0.0, fe=0.0, xd=-1e-3, fd=1e3)  # contact lost
    assert ctrl.state_array["ke_hat"][0] == ke_max
    assert ctrl.state_array["in_contact"][0] == 0.0


def test_exact_cap_while_the_reference_keeps_pressing_in():
    """press_10mm_s: the paper's law settles at fd + Kf v / KF (the limited integrator's
    ramp error: 1.8e5 * 0.01 / 40 = 45 N over 50 N; measured within 0.5 %), the adaptive
    law's feed-forward at fd within 1 % (measured 50.0005 N). Over 4 other noise seeds and
    one ulp of Ke the steady forces move by 0.005 and 0.006 N, and the largest force after
    0.2 s of contact stays 2.8 N below 1.05 fd + 1 N (spread 0.13 N): no time over the cap
    is a margin of 20 spreads, not a knife edge."""
    paper = _run_1dof("press_10mm_s", "force_impedance")
    assert paper["steady_force_N"] == pytest.approx(FD + 1.8e5 * 0.01 / 40.0, rel=5e-3)
    adaptive = _run_1dof("press_10mm_s")
    assert adaptive["steady_force_N"] == pytest.approx(FD, rel=0.01)
    assert adaptive["cap_violation_after_s"] == 0.0


def test_free_space_is_the_paper_law_bit_for_bit():
    """Out of contact (fe = 0) the adaptive law computes the paper's expressions on the same
    numbers (the contact displacement stays 0, the integrators at their clamps)."""
    ad = AdaptiveForceImpedanceController(T, _imp())
    pa = fi.ForceImpedanceController(T, _imp())
    for i in range(500):
        w = dict(
            x=1e-4 * math.sin(0.01 * i),
            v=1e-3 * math.cos(0.01 * i),
            fe=0.0,
            xd=2e-4 * math.sin(0.013 * i),
            vd=1e-3,
            ad=0.1,
            fd=FD,
        )
        o1, o2 = ad.step(**w), pa.step(**w)
        assert o1.acc_ref[0] == o2.acc_ref[0] and o1.x_ref[0] == o2.x_ref[0]


def test_static_relation_below_the_limit_is_the_impedance():
    """Fig. 3: below fd the force is Kd Ke / (Kd + Ke) times the reference's depth (the
    integrators at rest): approach_2mm_s with fd = 500 N gives 1.65e5 * 0.5 mm = 82.57 N
    (within 0.5 %: sensor noise and the finite steady window; measured 82.567 N, spread
    0.015 N over 4 other noise seeds and one ulp of Ke, against a tolerance of 0.41 N)."""
    case = {c.name: c for c in load_suite()}["approach_2mm_s"]
    case = type(case)(case.name, case.plant, {**case.data, "fd": 500.0})
    row = run_case(case, "force_impedance_adaptive")
    assert row["steady_force_N"] == pytest.approx(1.8e5 * 2e6 / 2.18e6 * 5e-4, rel=5e-3)


# -- property tests: an independent plant in the test ---------------------------------------
def _approach(t):
    """Reference: from 2 mm before the nominal surface at 10 mm/s to 2 mm inside it [m],
    and its velocity [m/s]."""
    xd = min(-2e-3 + 0.01 * t, 2e-3)
    return xd, (0.01 if xd < 2e-3 else 0.0)


def _press(ke_of_t, gap_of_t, duration, seed, ref=_approach, adaptation=None):
    """The 1-dof plant with an ideal inner loop, stepped here (exact double integrator under
    the held acceleration), a surface at ``gap_of_t(t)`` [m] of stiffness ``ke_of_t(t)``
    [N/m], the reference ``ref(t)``, 0.1 N force noise. Returns t, the true force and
    whether every command was finite (and the controller)."""
    if adaptation is None:
        ctrl = build_controller("force_impedance_adaptive", T, _imp())
    else:
        ctrl = AdaptiveForceImpedanceController(T, _imp(), adaptation=adaptation)
    noise = np.random.default_rng(seed).normal(0.0, 0.1, int(duration / T) + 1)
    x, v = -2e-3, 0.0
    n = int(duration / T)
    ts, fs = np.zeros(n), np.zeros(n)
    finite = True
    for i in range(n):
        t = i * T
        xd, vd = ref(t)
        pen = x - gap_of_t(t)
        f = ke_of_t(t) * pen if pen > 0.0 else 0.0
        out = ctrl.step(x=x, v=v, fe=f + noise[i], xd=xd, vd=vd, fd=FD)
        a = float(out.acc_ref[0])
        finite &= math.isfinite(a)
        x, v = x + v * T + 0.5 * a * T * T, v + a * T
        ts[i], fs[i] = t, f
    return ts, fs, finite, ctrl


def _late(t, f, events):
    """Samples in contact more than 0.2 s after the last contact onset and after the last
    of ``events`` [s]."""
    contact = f > 0.5
    start = np.full(t.size, -np.inf)
    last = -np.inf
    for i in range(t.size):
        if contact[i] and (i == 0 or not contact[i - 1]):
            last = t[i]
        start[i] = max([last, *[e for e in events if e <= t[i]]])
    return contact & (t >= start + 0.2)


_log_ke = st.floats(math.log10(1e3), math.log10(1e7))
# a few examples in the default profile (each is ~1000 controller steps in Python)
_FEW = max(3, settings.default.max_examples // 10)


@settings(max_examples=_FEW)
@given(lk=_log_ke, seed=st.integers(0, 2**16))
# a landing at 10 mm/s on 5e5 N/m bounced and rose to 56.6 N after 0.2 s before the
# landing gain (land_gain); on 3.2e4 N/m the transition onto the cap reached 53.50 N just
# after 0.2 s before the lead ramped in from the first contact (both 51.1 N now)
@example(lk=5.7, seed=0)
@example(lk=4.5, seed=1)
def test_cap_and_finite_commands_over_random_stiffness(lk, seed):
    ke = 10.0**lk
    t, f, finite, _ = _press(lambda _t: ke, lambda _t: 0.0, 2.0, seed)
    assert finite
    assert f[_late(t, f, [])].max(initial=0.0) <= 1.05 * FD + 1.0


STEP_GRACE = 0.4  # s: a tenfold step of stiffness under a held penetration multiplies the
# force by ~10 at once (450 N over the cap at fd = 50 N); the force loop needs
# ln(450 / 3.5) / lambda = 0.19 s (lambda = 25 1/s), after its estimate has risen
RAMP_RATE = math.log(2.0)  # 1/s: the fastest ramp of ln Ke tested (a factor 2 per second).
# With Ke << Kf the force grows at fd d(ln Ke)/dt under a held penetration and the loop's
# lag leaves about fd (d ln Ke/dt) / lambda over fd; the estimate also rises above the truth
# while the force grows without motion, slowing the loop: measured 59.3 N at a factor 4 per
# second from 1e4 N/m (over the cap), at most 52.6 N at a factor 2 per second in the examples
# then run (the thorough profile has since found 54.8 N: the strict xfail below)


@settings(max_examples=_FEW)
@given(
    lk=_log_ke,
    factor=st.floats(-1.0, 1.0),
    ramp=st.floats(0.0, 3.5),
    t_change=st.floats(0.8, 1.2),
    seed=st.integers(0, 2**16),
)
def test_cap_under_stiffness_steps_and_ramps(lk, factor, ramp, t_change, seed):
    """The part gets up to 10x stiffer or softer (within 1e3..1e7 N/m) while pressed, as a
    step (ramp 0 s) or a geometric ramp no faster than RAMP_RATE: after a step the force is
    back under the cap within STEP_GRACE, a ramp gets no grace."""
    ke0 = 10.0**lk
    ke1 = min(max(ke0 * 10.0**factor, 1e3), 1e7)
    if ramp > 0.0:
        ramp = max(ramp, abs(math.log(ke1 / ke0)) / RAMP_RATE)

    def ke_of_t(t):
        if t <= t_change:
            return ke0
        if ramp == 0.0 or t >= t_change + ramp:
            return ke1
        return ke0 * (ke1 / ke0) ** ((t - t_change) / ramp)

    t, f, finite, _ = _press(ke_of_t, lambda _t: 0.0, t_change + ramp + 1.0, seed)
    assert finite
    late = _late(t, f, [])
    if ramp == 0.0:
        late &= ~((t >= t_change) & (t < t_change + STEP_GRACE))
    assert f[late].max(initial=0.0) <= 1.05 * FD + 1.0


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "found by the thorough profile (the law before and after the landing gain alike): the "
    "part stiffens from 5.6e3 to 5.6e4 N/m at 2x per second under a held 2 mm reference; "
    "the estimate stays at 6.8e3 N/m while the force rises without motion (0.23x the truth "
    "when the force reaches the cap at 3e4 N/m), the loop then over-corrects (47.9 N) and, "
    "as the regulated tool turns (hx near 0), the ramp's force change reads as a stiffer "
    "surface: the estimate jumps to 4.2e5 N/m (11x), the loop slows to about a quarter of "
    "its bandwidth and the ramp carries the force to 54.8 N, over 1.05 fd + 1 N = 53.5 N"))
def test_stiffening_ramp_through_the_cap_counterexample():
    test_cap_under_stiffness_steps_and_ramps.hypothesis.inner_test(
        lk=3.75, factor=1.0, ramp=1.0, t_change=1.0, seed=0)  # fmt: skip


@settings(max_examples=_FEW)
@given(
    lk=_log_ke,
    lk2=_log_ke,
    t_loss=st.floats(0.8, 1.2),
    gap=st.floats(0.0, 0.5),
    seed=st.integers(0, 2**16),
)
def test_cap_through_contact_loss_and_recontact(lk, lk2, t_loss, gap, seed):
    """The surface drops 10 mm away at t_loss (an edge: contact lost while pressing); the
    reference withdraws at 20 mm/s to 2 mm before the surface, where a part of another
    stiffness has come back, waits ``gap`` s and approaches again at 10 mm/s: after
    0.2 s of each contact the force stays under the cap."""
    ke0, ke1 = 10.0**lk, 10.0**lk2
    t_back = t_loss + 0.3  # the new part in place, the tool 2 mm before it
    t_again = t_back + gap

    def ref(t):
        if t < t_loss + 0.05:
            return _approach(t)
        if t < t_again:
            return max(2e-3 - 0.02 * (t - t_loss - 0.05), -2e-3), (
                -0.02 if t < t_loss + 0.25 else 0.0
            )
        return _approach(t - t_again)

    def gap_of_t(t):
        return 0.01 if t_loss <= t < t_back else 0.0

    t, f, finite, _ = _press(lambda s: ke1 if s >= t_back else ke0, gap_of_t, t_again + 1.5, seed,
                          ref)  # fmt: skip
    assert finite
    assert f[_late(t, f, [])].max(initial=0.0) <= 1.05 * FD + 1.0


def test_recontact_after_a_bounce():
    """Found by the thorough profile before the landing gain (land_gain): re-contact at 10
    mm/s on 4.2e5 N/m after a 1e3 N/m part bounced the tool nearly off (9 N) and the second
    rise peaked at 54.16 N 0.21 s after contact, over 1.05 fd + 1 N = 53.5 N (50.7 N now)."""
    test_cap_through_contact_loss_and_recontact.hypothesis.inner_test(
        lk=3.0, lk2=5.625, t_loss=1.0, gap=0.0, seed=0)  # fmt: skip


# -- the simulators run the law: single and batch, 1-dof and RCID -----------------------------
def test_batch_members_are_the_single_runs_bit_for_bit():
    from forceimpedance.sim.batch import Member, simulate_1dof_batch

    members = []
    for ke in (1e3, 1e5, 1e7):
        c = build_controller("force_impedance_adaptive", T, _imp())
        xd = fi.Waypoints((0.0, 0.5, 1.0, 1.4), (-1e-3, 2e-3, 2e-3, -1e-3))
        members.append(Member(c, fi.ElasticSurface(ke), xd, fd=FD))
    rates = fi.Rates()
    inner = fi.InnerLoop("ideal")
    batch = simulate_1dof_batch(members, 1.6, rates, inner)
    per = rates.plant_per_inner * rates.inner_per_controller
    for i, m in enumerate(members):
        m.controller.reset()
        single = fi.simulate_1dof(m.controller, m.surface, m.xd, m.fd, 1.6, rates, inner)
        np.testing.assert_array_equal(batch.fe[i], single.fe[::per])
        np.testing.assert_array_equal(batch.acc_ref[i], single.acc_ref[::per])
    assert np.ptp(batch.u_push.min(axis=1)) > 1e-4  # the members really differ


def test_rcid_batch_runs_the_adaptive_law_as_the_single_run():
    """The RCID simulator builds the controller by name (``controller`` of the run) and
    its batch gives the single run's bits; the adaptive law is not the paper's there."""

    from forceimpedance.sim.rcid import simulate_rcid, simulate_rcid_batch
    from forceimpedance.studies import scenario

    sc = scenario.load("case1").with_overrides(["duration=4.0"])
    run, ada = sc.build(), sc.build(controller="force_impedance_adaptive")
    single = simulate_rcid(ada, rec_every=10)
    (batch,) = simulate_rcid_batch([ada], rec_every=10)
    np.testing.assert_array_equal(single.fe_z, batch.fe_z)
    paper = simulate_rcid(run, rec_every=10)
    assert not np.array_equal(single.fe_z, paper.fe_z)
    assert single.fe_z.max() > 20.0  # in contact by 4 s


@settings(max_examples=_FEW)
@given(lk=_log_ke, speed=st.floats(2e-3, 1e-2), seed=st.integers(0, 2**16))
def test_steady_force_within_1pct_while_the_reference_presses_in(lk, speed, seed):
    """A reference that keeps pressing in at 2..10 mm/s from 1 mm before the surface: the
    mean force over the last 0.3 s, 2.5 s after the plan has pressed fd's depth
    fd (1/Ke + 1/Kd), is within 1 % of fd (the feed-forward removes the paper's Kf v / KF;
    the 1 % covers the noise's mean over 150 samples and the loop's residual transient)."""
    ke = 10.0**lk
    duration = (1e-3 + FD * (1.0 / ke + 1.0 / 1.8e5)) / speed + 2.5

    def ref(t):
        return -1e-3 + speed * t, speed

    t, f, finite, _ = _press(lambda _t: ke, lambda _t: 0.0, duration, seed, ref)
    assert finite
    assert f[t >= duration - 0.3].mean() == pytest.approx(FD, rel=0.01)


def test_surface_moving_toward_the_tool_is_fed_forward():
    """A capped contact (1e6 N/m, reference 2 mm deep, fd = 50 N) whose surface then moves
    toward the tool at 1 mm/s for 2 s. Without the surface feed-forward (and without the
    admittance's relaxation, which winds the integrator faster) the integrator
    lags the ramp by the analysis's ``v_s T / gi`` (gi the scheduled gain per period at the
    final estimate: 7.04 N measured, 7.04 N predicted; 2 % allowed for the noise's mean and
    the estimate's drift). With it the active integrator follows the estimated surface
    while the force is over fd, less the dead band ``ff_band / Ke_hat`` per period (a third
    of the surface's 2 um per period at the estimate of 7.6e5 N/m): the excess over fd is
    less than half the lag without it (measured 3.05 N), and the force stays under
    1.05 fd + 1 N."""
    v_s = 1e-3

    def gap(t):
        return -v_s * (t - 1.0) if t > 1.0 else 0.0

    window = slice(int(2.0 / T), int(3.0 / T))
    off = StiffnessAdaptation(surface_ff=0.0, relax=0.0)
    t, f, finite, ctrl = _press(lambda _t: 1e6, gap, 3.0, 7, adaptation=off)
    assert finite
    p = ctrl.params[0]
    ke_hat = float(ctrl.state_array["ke_hat"][0])
    lam = p["lam"] / (1.0 + ke_hat / p["ke_slow"])
    gi = T * lam * (1.0 / ke_hat + 1.0 / p["Kf"])
    lag = v_s * T / gi
    assert f[window].mean() - FD == pytest.approx(lag, rel=0.02)
    t, f, finite, _ = _press(lambda _t: 1e6, gap, 3.0, 7)
    assert finite
    assert 0.0 < f[window].mean() - FD < 0.5 * lag
    assert f[window].max() <= 1.05 * FD + 1.0


def test_surface_feedforward_options_checked():
    with pytest.raises(ParameterError, match=r"surface_ff must be in \[0, 1\]"):
        StiffnessAdaptation(surface_ff=1.5)
    with pytest.raises(ParameterError, match="surface_ff must be >= 0"):
        StiffnessAdaptation(surface_ff=-0.1)
    with pytest.raises(ParameterError, match="ff_after must be > 0"):
        StiffnessAdaptation(ff_after=0.0)
    with pytest.raises(ParameterError, match="ff_band must be >= 0"):
        StiffnessAdaptation(ff_band=-1.0)


def test_rcid_hump_keeps_the_stiffness_estimate():
    """On case 1's hump (2e6 N/m) the surface rises under the capped tool and the loop
    holds the force: small force changes against large position changes. The estimate
    stays within 0.1..10x of the truth while the integrator is active on the hump
    (measured 2.31e6 .. 2.88e6 N/m on seed 1; over 3 other seeds and one ulp of Ke its
    lowest value ranged 1.21e6 .. 2.49e6 N/m, a spread of 0.65 in log, so 0.5x, the
    earlier bound, was within 1.3 spreads; 0.1x is 3.8 spreads away. Before the
    ACTIVE_GATE it fell to 1e5 N/m there, 0.05x, a gain 3x the schedule's for the true
    stiffness). Not covered,
    known: once the
    integrator releases on the hump's far side the surface still recedes under the tool
    and the estimate falls to 5.4e5 N/m within 40 ms (slow gains are not at stake there:
    the force is below the cap and falling)."""
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    run = scenario.load("case1").build(controller="force_impedance_adaptive")
    r = simulate_rcid(run, rec_every=10)
    capped = (r.t > 17.0) & (r.t < 22.5) & (r.signals["u_push_z"] < 0.0)
    assert capped.sum() > 100  # the hump is passed with the force at the cap
    keh = r.signals["ke_hat_z"][capped]
    assert 2e5 <= keh.min() and keh.max() <= 2e7


def _falling_limit(rate, lead, pull=False, ke=2e6, relax=15.0):
    """The 1-dof plant pressed (push: reference 2 mm deep) or bonded and pulled back
    (pull: reference 2 mm behind the surface from 1 s) on ``ke``; from 2.5 s the limit
    falls from 80 N to 40 N at ``rate`` [N/s] (None: a step). Returns the largest excess
    over the active limit (fd, or alpha fd pulling) and the smallest force magnitude
    from 2.5 s to 4.5 s."""
    from forceimpedance.controllers.gains import paper_impedance

    ctrl = AdaptiveForceImpedanceController(
        T, paper_impedance(1), adaptation=StiffnessAdaptation(lead=lead, relax=relax))
    x, v = (0.0 if pull else -1e-3), 0.0
    noise = np.random.default_rng(3).normal(0.0, 0.1, 2250)
    excess, low = [], np.inf
    for i in range(2250):
        t = i * T
        fall = 80.0 - (rate * (t - 2.5) if rate else 40.0) if t >= 2.5 else 80.0
        fd = max(fall, 40.0)
        xd = (-2e-3 if t >= 1.0 else 2e-3) if pull else 2e-3
        f = ke * x if (pull or x > 0.0) else 0.0
        out = ctrl.step(x=x, v=v, fe=f + noise[i], xd=xd, vd=0.0, fd=fd)
        a = float(out.acc_ref[0])
        assert math.isfinite(a)
        x, v = x + v * T + 0.5 * a * T * T, v + a * T
        if t >= 2.5:
            excess.append(-0.25 * fd - f if pull else f - fd)
            low = min(low, abs(f))
    return max(excess), low


def test_a_falling_force_limit_is_anticipated_by_the_lead():
    """The lead's rate includes the limit's: a falling limit is anticipated, on the push
    side (d(fe - fd)/dt) and on the pull side (d(fe + alpha fd)/dt). Measured at 400 N/s
    (noise seed 3),
    the relaxation off: largest excess over the falling limit 12.8 N with the lead, 14.5 N
    without (push), 3.25 / 3.73 N (pull). The admittance's relaxation (over the limit it
    winds the integrator further as the admittance is compressed beyond -fd / Kf) cuts the
    excess further: 10.2 N (push) and 2.8 N (pull) at 400 N/s, 2.65 -> 1.05 N at 40 N/s. A
    step fall never takes the tool off the surface (lowest force 25.3 N pushing, 6.2 N
    pulling; 34.9 / 8.8 N without the relaxation; a feed-forward of the fall through the
    series compliance, tried, lost contact at a step: counted once by the jump and again
    by the integrator while the tool followed)."""
    push_on, _ = _falling_limit(400.0, 0.02, relax=0.0)
    push_off, _ = _falling_limit(400.0, 0.0, relax=0.0)
    pull_on, _ = _falling_limit(400.0, 0.02, pull=True, relax=0.0)
    pull_off, _ = _falling_limit(400.0, 0.0, pull=True, relax=0.0)
    # over noise seeds 3..7 the lead's gain moved 1.72 .. 1.77 N pushing (1 N asserted) and
    # 0.37 .. 0.53 N pulling (0.42 N on seed 3, spread 0.11 N): pulling, only its sign
    # clears 3 spreads
    assert push_on < push_off - 1.0
    assert pull_on < pull_off
    assert _falling_limit(400.0, 0.02)[0] < push_on - 1.0
    assert _falling_limit(40.0, 0.02)[0] < 0.6 * _falling_limit(40.0, 0.02, relax=0.0)[0]
    assert _falling_limit(None, 0.02)[1] > 20.0
    assert _falling_limit(None, 0.02, pull=True)[1] > 4.0


def test_reset_is_a_fresh_controller():
    """``reset`` clears every state field (the estimate, its filters, the rates, the last
    samples): after a run ending at another limit, a reset controller steps bit for bit
    as a new one."""
    from forceimpedance.controllers.gains import paper_impedance

    used = AdaptiveForceImpedanceController(T, paper_impedance(1))
    for i in range(500):
        used.step(x=2e-5, v=0.0, fe=40.0 + 0.1 * i, xd=1e-3, fd=100.0)
    used.reset(u_push=-1e-3)
    fresh = AdaptiveForceImpedanceController(T, paper_impedance(1))
    fresh.reset(u_push=-1e-3)
    for i in range(50):
        w = dict(x=2e-5, v=0.0, fe=60.0 - 0.2 * i, xd=1e-3, fd=50.0)
        a, b = used.step(**w).copy(), fresh.step(**w).copy()
        assert np.array_equal(a.acc_ref, b.acc_ref) and np.array_equal(a.x_ref, b.x_ref)
    assert np.array_equal(used.state_array, fresh.state_array)


def test_an_absurd_force_jump_is_a_fault_not_a_nan():
    """A force jump of 2e307 N (finite samples, a rate beyond the float range) is refused
    with F_INVALID and leaves the state finite, with the lead on and off."""
    from forceimpedance.controllers import F_INVALID
    from forceimpedance.controllers.gains import paper_impedance

    for lead in (0.0, 0.02):
        ctrl = AdaptiveForceImpedanceController(T, paper_impedance(1),
                                                adaptation=StiffnessAdaptation(lead=lead))
        for _ in range(300):
            ctrl.step(x=2e-5, v=0.0, fe=1e3, xd=1e-3, fd=50.0)
        faults = []
        for fe in (1e307, -1e307, 1e307):
            faults.append(int(ctrl.step(x=2e-5, v=0.0, fe=fe, xd=1e-3, fd=50.0).fault[0]))
        assert any(f & F_INVALID for f in faults)
        for name in ctrl.state_array.dtype.names:
            assert np.all(np.isfinite(ctrl.state_array[name])), name


# The RCID's hump peak and time over the cap move with the path through the 16-bit DAC's
# dead band (docs/rcid.md): measured over 4 other noise seeds, one ulp of Ke up and down and
# the plant step halved (tests/spread.py; re-measured by tests/test_tolerances.py, slow).
# Adaptive law: force max 104.4 .. 105.9 N on case 1 (spread 1.0 N), 103.2 .. 104.2 N at
# 1e5 N/m (0.58 N), 104.9 .. 106.1 N at 1e6 N/m (1.15 N); time over 1.05 fd + 1 N after
# 0.2 s of contact 0 s everywhere but 1e6 N/m: 0 .. 0.022 s (spread 0.020 s).
ADAPTIVE_HUMP_MAX_N = 110.0  # 1.10 fd: 3x the largest spread (3.45 N) above the largest base
ADAPTIVE_OVER_CAP_AFTER_S = 0.07  # s: 3x the 0.022 s worst case, rounded up


def test_rcid_cases_with_the_one_configuration():
    """The contact suite's RCID cases with the defaults (one configuration): the hump's
    force max within 1.10 fd and at most 0.07 s over 1.05 fd + 1 N after 0.2 s of contact
    at 2e6, 1e5 and 1e6 N/m. Issue 12's goal of 1.05 fd is met by the seed-1 run of case 1
    (104.9 N) but not by every run the DAC's dead band allows: 104.4 .. 106.1 N over the
    perturbations above, against 106.8 .. 108.6 N for the paper's law (whose time over the
    cap after 0.2 s is 0.09 .. 0.19 s on case 1)."""
    cases = {c.name: c for c in load_suite()}
    for name in ("rcid_case1", "rcid_stiffness_1e5", "rcid_stiffness_1e6"):
        row = run_case(cases[name], "force_impedance_adaptive")
        assert row["status"] == "ok", name
        assert row["force_max_N"] <= ADAPTIVE_HUMP_MAX_N, name
        assert row["cap_violation_after_s"] <= ADAPTIVE_OVER_CAP_AFTER_S, name


def test_scenario_adaptation_section_reaches_the_kernel():
    """``[adaptation]`` (or ``--set adaptation.KEY=...``) sets the adaptive controller's
    StiffnessAdaptation in a scenario: case 1 with ``adaptation.lead=0`` is, bit for bit,
    the run with ``StiffnessAdaptation(lead=0)`` and not the default's; a bad value names
    the section; the section is refused for another controller, and a
    comparison runs the other controllers without it."""
    import dataclasses

    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    base = ["controller=force_impedance_adaptive"]
    off = scenario.load("case1").with_overrides([*base, "adaptation.lead=0",
                                                 "duration=24.0"]).build()  # fmt: skip
    on = scenario.load("case1").with_overrides([*base, "duration=24.0"]).build()  # past the hump
    assert off.law.get("adaptation").lead == 0.0
    assert on.law.get("adaptation") == StiffnessAdaptation()
    # the section's value is the one the kernel runs: the same bits as the Python API's
    # StiffnessAdaptation(lead=0) (a plumbing check; the lead's effect on the hump, 0.25 ..
    # 1.1 N over seeds, ulps and half steps, is too small beside its own spread to assert)
    api = dataclasses.replace(on, law=on.law.with_options(adaptation=StiffnessAdaptation(lead=0.0)))
    fe_off = simulate_rcid(off, rec_every=2).fe_z
    np.testing.assert_array_equal(fe_off, simulate_rcid(api, rec_every=2).fe_z)
    assert not np.array_equal(fe_off, simulate_rcid(on, rec_every=2).fe_z)
    with pytest.raises(ParameterError, match=r"\[adaptation\] lead must be >= 0"):
        scenario.load("case1").with_overrides([*base, "adaptation.lead=-1"])
    with pytest.raises(ParameterError, match="applies to controller force_impedance_adaptive"):
        scenario.load("case1").with_overrides(["adaptation.lead=0"])
    with pytest.raises(ParameterError, match="adaptation does not apply to controller "
                                             "force_impedance"):
        LawConfig("force_impedance", off.law.options)
    from forceimpedance.studies.compare import Case, run_rcid_case

    case = Case("short", "rcid", {"scenario": "case1", "set": [
        *base, "adaptation.lead=0", "duration=4.0", "metrics.kind=generic"]})  # fmt: skip
    fe_paper = run_rcid_case(case, "force_impedance")[1]
    fe_adaptive = run_rcid_case(case, "force_impedance_adaptive")[1]
    assert fe_paper.max() > 20.0 and not np.array_equal(fe_paper, fe_adaptive)


def test_the_command_line_says_what_the_adaptive_run_ignores(tmp_path, capsys):
    """``fic run`` with the adaptive controller: a KF other than the paper's is ignored (the
    law schedules its own) and says so; ``-v`` says that no pre-run check covers it."""
    from forceimpedance.cli import main

    base = ["run", "case1", "--set", "controller=force_impedance_adaptive", "--set",
            "duration=1", "--set", "metrics.kind=generic", "--out", str(tmp_path)]  # fmt: skip
    assert main(["-v", *base, "--set", "gains.KF=1e6"]) == 0
    out = capsys.readouterr()
    assert "gains.KF is ignored by controller force_impedance_adaptive" in out.err
    assert "stability check: none before the run for force_impedance_adaptive" in out.out
    assert main(["-q", *base]) == 0
    assert "ignored" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "kw, message",
    [({"lead": 5.0}, r"lead must be in \[0, 1\] s"),
     ({"bandwidth": 1e-30}, r"bandwidth must be in \[0.001, 10000\] 1/s"),
     ({"tau_hp": 1e9}, r"tau_hp must be in \[1e-06, 10\] s"),
     ({"ke_max": 1e300}, r"ke_max must be in \[1, 1e\+12\] N/m"),
     ({"f_gate": 1e6}, r"f_gate must be at most 1e4 N")],  # fmt: skip
)
def test_absurd_adaptation_values_are_refused(kw, message):
    # lead = 5 s gave a 200 N hump at exit 0, bandwidth = 1e-30 lost contact unnoticed
    with pytest.raises(ParameterError, match=message):
        StiffnessAdaptation(**kw)


def test_set_of_a_whole_section_and_the_arm_analysis_of_the_adaptive_law(tmp_path, capsys):
    """``--set gains=1`` says to set a key of the section; ``fic stability --plant arm``
    refuses a controller it does not model instead of analysing the fixed-gain law."""
    from forceimpedance.cli import main

    assert main(["run", "case1", "--set", "gains=1", "--out", str(tmp_path)]) == 2
    assert "set one of its keys, --set gains.KEY=VALUE" in capsys.readouterr().err
    assert main(["stability", "--plant", "arm", "--set", "arm.interface=position", "--set",
                 "controller=force_impedance_adaptive"]) == 2  # fmt: skip
    assert "is not modelled by --plant arm" in capsys.readouterr().err

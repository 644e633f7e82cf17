"""The stiffness-adaptive force-impedance controller (``force_impedance_adaptive``): its
kernel pieces against independent computations (the exponential, an offline weighted least
squares fit of the compliance, the Fig. 4 law with the scheduled gains, the structured
loop's bound), the frozen loops' margins and their variation, the goals of the issue that
made it scale-free (fd from 5 to 500 N over 1e3..1e7 N/m, a falling limit, impacts), the
paper's free-space and static behaviour kept, and property tests of the cap over random
stiffness, limits and noise, stiffness steps and ramps, contact loss and re-contact."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

import forceimpedance as fi
from forceimpedance import laws
from forceimpedance.analysis.adaptive import bandwidth_margin, variation_growth
from forceimpedance.analysis.discrete import kf_max_discrete
from forceimpedance.controllers import LawConfig, build_controller
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import zoh as k
from forceimpedance.laws import AdaptiveForceImpedanceController, StiffnessAdaptation
from forceimpedance.laws import adaptive as law
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.studies.compare import load_suite, run_case

T = 2e-3  # s, the controller period of the suite (500 Hz)
FD = 50.0  # N
KD = 1.8e5  # N/m, the paper's Kd (= Kf)
FIRST_ORDER = InnerLoop("first_order", 400.0)  # the tool: first-order, 400 rad/s


def _imp():
    return fi.paper_impedance(1)


def _adaptive(**kw):
    return AdaptiveForceImpedanceController(T, _imp(), adaptation=StiffnessAdaptation(**kw))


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


def test_at_most_ten_tunable_parameters_each_with_a_unit():
    """The configuration is ten fields, each documented with its unit."""
    import dataclasses

    fields = [f.name for f in dataclasses.fields(StiffnessAdaptation)]
    assert len(fields) <= 10, fields
    doc = StiffnessAdaptation.__doc__
    for name in fields:
        assert name in doc, name
    assert doc.count("[") >= len(fields) - 1  # surface_ff is a switch: no unit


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


def test_estimate_is_the_weighted_least_squares_fit_of_the_high_passed_pair(rng):
    """The estimator against an independent computation: the tool pressed into a 1e5 N/m
    surface along a noisy path (no integrator active: fd far above the force), with 0.1 N
    of force noise. The compliance after each accepted sample is the minimiser of the
    exponentially weighted least squares with the prior, ``sum_j w_j (hx_j - c hf_j)^2 +
    w_0 (c - c_0)^2 / p_0``, computed here in closed form from the same high-passed pair
    (re-derived in numpy), and the mean square prediction error is the weighted mean of the
    a-priori errors (1e-9 relative: the recursion's rounding)."""
    ctrl = _adaptive()
    p = ctrl.params[0]
    lam, hp, noise = float(p["forget"]), float(p["hp"]), float(p["noise"])
    c0, p0 = 1.0 / float(p["ke_max"]), 1.0 / (3.0 * noise) ** 2
    x_path = np.cumsum(np.abs(rng.normal(2e-6, 3e-6, 400)))
    f_path = 1e5 * x_path + rng.normal(0.0, noise, 400)
    mx = mf = None
    num, den = c0 / p0, 1.0 / p0  # the prior's terms of the normal equation
    c, wsum, werr = c0, 0.0, 0.0
    accepted = 0
    for x, f in zip(x_path, f_path, strict=True):
        ctrl.step(x=x, v=0.0, fe=f, xd=x, fd=1e6)
        if abs(f) <= 4.0 * noise:
            continue
        if mx is None:  # the first contact sample starts the filters
            mx, mf = x, f
            continue
        hx, hf = x - mx, f - mf
        mx, mf = mx + hp * hx, mf + hp * hf
        if abs(hf) > 3.0 * noise and hf * hx > 0.0:
            e = hx - c * hf
            wsum, werr = lam * wsum + 1.0, lam * werr + e * e
            num, den = lam * num + hf * hx, lam * den + hf * hf
            c = num / den
            accepted += 1
            s = ctrl.state_array
            assert float(s["c_hat"][0]) == pytest.approx(c, rel=1e-9)
            assert float(s["r_var"][0]) == pytest.approx(werr / wsum, rel=1e-9)
    assert accepted > 100
    assert 1.0 / c == pytest.approx(1e5, rel=0.05)


def test_confidence_bounds_order_and_prior():
    """Out of contact: the prior (the stiffest surface, no confidence); after a loading in
    contact the gain's stiffness is the upper and the damping's the lower bound of the
    stiffness, the truth between them, both within a factor of 2 of it."""
    ctrl = _adaptive()
    s = ctrl.state_array
    ctrl.step(x=-1e-3, v=0.0, fe=0.0, xd=0.0, fd=FD)
    assert float(s["ke_hat"][0]) == ctrl.adaptation.ke_max
    assert float(s["n_eff"][0]) == 0.0
    rng = np.random.default_rng(4)
    x = 0.0
    for _ in range(300):
        x += 1e-6
        ctrl.step(x=x, v=5e-4, fe=1e6 * x + rng.normal(0.0, 0.1), xd=x, fd=1e6)
    c = float(s["c_hat"][0])
    se = math.sqrt(float(s["r_var"][0]) * float(s["p_c"][0]))
    upper, lower = 1.0 / (c - law.N_SE * se), 1.0 / (c + law.N_SE * se)
    assert float(s["ke_hat"][0]) == pytest.approx(upper, rel=1e-12)
    assert lower < 1e6 < upper
    assert 0.5e6 < lower and upper < 2e6


def test_frozen_estimate_is_the_structured_law_with_the_scheduled_gains(rng):
    """With the estimate pinned (ke_min ~ ke_max = Ke), no surface feed-forward and no lead,
    a step of the adaptive law is the paper's Fig. 4 law with KF = lam (1 + Kf/Ke), lam =
    bandwidth / (1 + Ke/slow_from), and Bf scaled by sqrt(Ke/damping_from): what
    docs/stability.md's frozen-loop analysis assumes. The reference 1 m beyond the tool
    (the integrator's floor out of reach), fd held (the limit's feed-forward idle) and the
    reference at rest (the active integrator's feed-forward of its velocity idle).
    Agreement 1e-9 relative (the two exponentials differ by rounding only)."""
    imp = _imp()
    for ke in (3e3, 2e6, 2e7):
        a = StiffnessAdaptation(ke_min=ke, ke_max=ke * (1 + 1e-12), surface_ff=False, lead=0.0)
        ad = AdaptiveForceImpedanceController(T, imp, adaptation=a)
        contact = fi.Impedance(200.0, a.damping(ke, 1.2e4), KD)
        ref = fi.ForceImpedanceController(T, imp, contact, KF=a.kf(ke, KD))
        for _ in range(200):
            x = rng.normal(0, 1e-4)
            w = dict(x=x, v=rng.normal(0, 1e-3), fe=rng.uniform(5, 150), xd=x + 1.0,
                     vd=0.0, ad=0.0, fd=FD)  # fmt: skip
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
    the 1-dof model; without the surface feed-forward and the lead that loop is the Fig. 4
    loop with the scheduled gains, whose bound analysis.discrete computes independently
    (from the structured form's maps): margin = kf_max_discrete / KF(Ke_hat), within the
    two bisections' tolerances (1e-3 relative)."""
    imp = _imp()
    a = StiffnessAdaptation(surface_ff=False, lead=0.0)
    ctrl = AdaptiveForceImpedanceController(T, imp, adaptation=a)
    for ke, ke_hat in ((1e3, 2e3), (1e5, 1e5), (2e6, 1e6), (1e7, 5e7)):
        contact = fi.Impedance(200.0, a.damping(ke_hat, 1.2e4), KD)
        ref = kf_max_discrete(imp, contact, ke, 2e-3, 1e-3) / a.kf(ke_hat, KD)
        assert bandwidth_margin(ctrl.params, ke, ke_hat) == pytest.approx(ref, rel=2e-3)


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
    return e[int(3.0 / T) :].max() / e[int(1.5 / T) : int(2.5 / T)].max()


def test_lead_margin_matches_simulation():
    """The frozen-loop reader with the lead (through the high-pass filter's state) against
    the kernel in closed loop: a lead of 0.1 s (five times the default, so that the lead
    sets the bound) on 1e6 N/m with the estimate pinned at the truth. After a 5 N step of
    fd the simulated force error decays at 0.9 times the analysed margin and does not at
    1.1 times it."""
    ke = 1e6

    def ctrl(scale):
        a = StiffnessAdaptation(ke_min=ke, ke_max=ke * (1 + 1e-12), surface_ff=False,
                                lead=0.1, bandwidth=15.0 * scale)  # fmt: skip
        return AdaptiveForceImpedanceController(T, _imp(), adaptation=a)

    m = bandwidth_margin(ctrl(1.0).params, ke, ke)
    assert 0.3 < m < 3.0  # the lead sets the bound in this range
    assert _envelope_ratio(ctrl(0.9 * m), ke) < 0.1
    assert _envelope_ratio(ctrl(1.1 * m), ke) > 0.5


RATIOS = (0.8, 1.0, 2.0, 10.0)  # schedule / truth, and the prior ke_max beside them


def _margins(ke, plant, inner_loop=None, inner_dt=1e-3, kappa=1.0, **kw):
    """The default law's bandwidth margins with its gain's stiffness at RATIOS times the
    truth and at the prior, the compliance estimate at the truth (the damping and the
    surface feed-forward's), the feed-forward and the lead at ``kappa``."""
    ctrl = _adaptive(**kw)
    a = ctrl.adaptation
    hats = [min(max(r * ke, a.ke_min), a.ke_max) for r in RATIOS] + [a.ke_max]
    return [bandwidth_margin(ctrl.params, ke, h, plant, 2e-3, inner_dt, inner_loop=inner_loop,
                             c_hat=1.0 / ke, kappa=kappa) for h in hats]  # fmt: skip


@pytest.mark.parametrize("ke", [1e3, 1e4, 1e5, 1e6, 2e6, 5e6, 1e7, 2e7])
def test_frozen_scheduled_loop_is_stable_with_margin_on_the_1dof_models(ke):
    """The default schedule frozen from 0.8 to 10 times the truth and at the prior, the
    feed-forward and the lead acting and not: the 1-dof sampled loop (500 Hz, 1 kHz inner
    loop) keeps a bandwidth margin of at least 1.5 with the ideal inner loop (the suite's;
    measured minimum 2.54, at 1e6 N/m with the schedule at 0.8 of the truth) and with the
    first-order 400 rad/s one (measured minimum 2.18 there; docs/stability.md section 6)."""
    for loop in (None, FIRST_ORDER):
        for kappa in (0.0, 1.0):
            m = _margins(ke, "1dof", loop, kappa=kappa)
            assert min(m) >= 1.5, (loop, kappa, m)


@pytest.mark.parametrize("ke", [1e5, 1e6, 2e6, 5e6, 1e7])
def test_frozen_scheduled_loop_is_stable_with_margin_on_the_rcid_model(ke):
    """The same on the RCID axis model at its rates (500 Hz controller, 1 kHz inner loop)
    outside the band where no gain is stable: margin >= 2.5 (measured minimum 4.33, at
    1e5 N/m with the schedule at 0.8 of the truth; 2.55 at 0.4 of it)."""
    for kappa in (0.0, 1.0):
        assert min(_margins(ke, "rcid", kappa=kappa)) >= 2.5
    # the hump's closed-loop data pulls the estimate down to 0.43x (test below): at 0.4x
    ctrl = _adaptive()
    assert bandwidth_margin(ctrl.params, ke, 0.4 * ke, "rcid", c_hat=1.0 / ke) >= 2.0


def test_rcid_2e7_has_no_stable_gain_at_1khz_and_margin_at_2khz():
    """At 2e7 N/m the RCID's bare contact mode meets its 1 kHz inner loop's Nyquist
    frequency (docs/stability.md section 5): the frozen adaptive loop is unstable for any
    bandwidth and any estimate (margin 0), so no schedule can hold the cap there at the
    paper's rates; with a 2 kHz inner loop the margin is >= 3."""
    assert _margins(2e7, "rcid") == [0.0] * 5
    assert min(_margins(2e7, "rcid", inner_dt=5e-4)) >= 3.0


@pytest.mark.parametrize("ke", [1e3, 1e5, 1e6, 1e7])
def test_the_loop_decays_while_its_schedule_moves(ke):
    """Stability while the estimate moves (docs/stability.md section 6): the gain's
    stiffness swept up and down between any two points of 0.8 times the truth .. the prior,
    at the law's largest rate (LOG_STEP_MAX per period) and at three times it, the loop
    shrinks every period (growth < 1; the frozen loops' slowest mode is the bound for slow
    sweeps: on 1e3 N/m with the schedule at the prior the loop barely moves, 1 - 3e-5 per
    period). The sweep at three times the rate is beyond what the law allows: no
    destabilizing variation was found there either."""
    ctrl = _adaptive()
    g = variation_growth(ctrl.params, ke, (0.8, ctrl.adaptation.ke_max / ke),
                         (law.LOG_STEP_MAX, 3.0 * law.LOG_STEP_MAX), "1dof",
                         inner_loop=FIRST_ORDER, n_grid=17)  # fmt: skip
    assert np.all(g < 1.0), g


def test_variation_growth_finds_an_unstable_loop():
    """The sweep analysis can fail: on the RCID at 2e7 N/m (1 kHz inner loop), where every
    frozen loop is unstable, every sweep grows."""
    ctrl = _adaptive()
    g = variation_growth(ctrl.params, 2e7, (1.0, 2.5), (0.05, 0.5), "rcid", n_grid=5)
    assert np.all(g > 1.0), g


# -- the goals on the 1-dof tool: scale-free over fd and stiffness ------------------
def _tool_run(ke, fd, law_name="force_impedance_adaptive", *, noise=0.1, seed=0, fd_profile=None,
              duration=3.5):  # fmt: skip
    """The issue's 1-dof tool: first-order 400 rad/s acceleration tracking, 500 Hz
    controller, ``noise`` [N] of force noise; the reference from 0.5 mm before the surface
    to 2 mm beyond the depth where the static impedance force reaches 2 fd, at 2 mm/s or as
    fast as reaching it in 1.5 s needs. Returns the result."""
    from forceimpedance.plants.onedof.sensor import ForceSensor

    ks = ke * KD / (ke + KD)
    x0, end = -5e-4, 2.0 * fd / ks + 2e-3
    speed = max(2e-3, (end - x0) / 1.5)
    t1 = (end - x0) / speed
    xd = fi.Waypoints((0.0, 0.05, 0.05 + t1, 0.1 + t1),
                      (x0, x0 + speed * 0.025, end - speed * 0.025, end),
                      (0.0, speed, speed, 0.0))  # fmt: skip
    opts = {"KF": 40.0} if law_name == "force_impedance" else {}
    ctrl = build_controller(law_name, T, _imp(), _imp(), opts)
    return fi.simulate_1dof(ctrl, fi.ElasticSurface(ke), xd,
                            fd if fd_profile is None else fd_profile, duration,
                            inner_loop=FIRST_ORDER,
                            force_sensor=ForceSensor(noise=noise, seed=seed))  # fmt: skip


def _goal_metrics(r):
    """Time over 1.05 fd + 1 N from 0.2 s after the first contact [s], the longest loss of
    contact after it [s], the steady force's error and its RMS over the last 0.5 s [% of
    the final fd] (computed from the true contact force)."""
    t, f, fd = r.t, r.fe, r.signals["fd"]
    first = np.argmax(f > 0.0)
    dt = t[1] - t[0]
    over = float(np.sum((f > 1.05 * fd + 1.0) & (t >= t[first] + 0.2)) * dt)
    off = (f <= 0.0) & (t >= t[first])
    longest, run = 0, 0
    for o in off:
        run = run + 1 if o else 0
        longest = max(longest, run)
    tail = t >= t[-1] - 0.5
    return {"over": over, "lost": longest * dt,
            "err": 100.0 * (f[tail].mean() / fd[-1] - 1.0),
            "rms": 100.0 * f[tail].std() / fd[-1]}  # fmt: skip


GRID = [(ke, fd) for ke in (1e3, 1e4, 1e5, 1e6, 1e7) for fd in (5.0, 50.0, 500.0)]
#: The two cells where the force exceeds 1.05 fd + 1 N after 0.2 s of contact: pressing at
#: 5.7 mm/s into 1e6 N/m at fd = 500 N (the integrator releases and re-engages while the
#: reference presses in: 0.021 s), and the landing on 1e7 N/m at fd = 5 N (0.002 .. 0.008 s
#: over 5 noise seeds and one ulp of Ke). Their bound: 0.03 s.
OVER_CELLS = {(1e6, 500.0), (1e7, 5.0)}


@pytest.fixture(scope="module")
def tool_grid():
    return {cell: _goal_metrics(_tool_run(*cell)) for cell in GRID}


@pytest.mark.parametrize("cell", GRID, ids=[f"{ke:.0e}-{fd:g}N" for ke, fd in GRID])
def test_one_configuration_from_5_to_500_N_on_1e3_to_1e7_N_per_m(tool_grid, cell):
    """The issue's goals with the one configuration, noise on: after 0.2 s of contact no
    time over 1.05 fd + 1 N (but in OVER_CELLS, at most 0.03 s); the steady force within
    1 % of fd; its RMS within 1 % of fd plus the sensor's noise; no loss of contact longer
    than 0.1 s after the first impact. Measured over 5 noise seeds and one ulp of Ke: steady
    errors -0.33 .. +0.12 %, RMS at most 1.65 % at fd = 5 N (allowed 3 %), contact lost at
    most 0.052 s (spreads 0.003 s and below)."""
    ke, fd = cell
    m = tool_grid[cell]
    assert m["over"] <= (0.03 if cell in OVER_CELLS else 0.0), m
    assert abs(m["err"]) <= 1.0, m
    assert m["rms"] <= 1.0 + 100.0 * 0.1 / fd, m
    assert m["lost"] <= 0.1, m


def test_the_goal_check_fails_the_papers_law():
    """The check above can fail: the paper's law (KF = 40) on the same tool chatters on
    steel at fd = 50 N and needs far longer than the run to reach fd on 1e3 N/m."""
    stiff = _goal_metrics(_tool_run(1e7, 50.0, "force_impedance"))
    soft = _goal_metrics(_tool_run(1e3, 50.0, "force_impedance"))
    assert stiff["rms"] > 10.0 and stiff["over"] > 0.1
    assert abs(soft["err"]) > 10.0


def test_a_falling_limit_does_not_lift_the_tool_off():
    """The limit falls from 80 to 20 N (a step) on 1e5 N/m: the reference moves at once by
    the static change (the limit's feed-forward through the series compliance), the
    integrators take the rest against the limit lagged by the free-space impedance (Bx/Kx):
    the force does not dip under 0.9 of the new limit (measured 19.96 N; the paper's law
    dips to 12.2 N) and is within 2 % of it 0.6 s after the step (measured 0.51 s; the
    paper's 0.41 s)."""
    prof = fi.Step(time=2.0, before=80.0, after=20.0)
    r = _tool_run(1e5, 80.0, fd_profile=prof, duration=4.0)
    after = r.t >= 2.0
    assert r.fe[after].min() >= 0.9 * 20.0
    settled = after & (r.t >= 2.6)
    assert np.all(np.abs(r.fe[settled] - 20.0) <= 0.02 * 20.0)


def test_a_rising_limit_is_followed_without_overshoot():
    """The limit rises from 20 to 80 N on 1e5 N/m: the force does not exceed 1.05 of the
    new limit plus 1 N (the feed-forward's stiffest compliance: the smallest move)."""
    prof = fi.Step(time=2.0, before=20.0, after=80.0)
    r = _tool_run(1e5, 20.0, fd_profile=prof, duration=4.0)
    assert r.fe[r.t >= 2.0].max() <= 1.05 * 80.0 + 1.0
    assert r.fe[r.t >= 3.5].mean() == pytest.approx(80.0, rel=0.01)


def test_the_integrator_never_holds_the_tool_behind_the_surface():
    """The push integrator's floor: out of contact (a bounce) an integrator wound back by an
    impact is released to the tool's position (xd + u not behind x), not left to unwind at
    its own slow rate; in contact it is not wound behind the surface estimate x - c fe."""
    ctrl = _adaptive()
    ctrl.reset(u_push=-5e-3)  # wound 5 mm back
    ctrl.step(x=0.0, v=0.0, fe=0.0, xd=1e-3, fd=FD)  # out of contact, 1 mm short of xd
    assert float(ctrl.state_array["u_push"][0]) == pytest.approx(-1e-3, rel=1e-12)
    # in contact, over the limit, the estimate not known (its softest bound, 1/ke_min):
    # the floor far away, the integrator winds freely
    u0 = float(ctrl.state_array["u_push"][0])
    ctrl.step(x=0.0, v=0.0, fe=100.0, xd=1e-3, fd=FD)
    ctrl.step(x=0.0, v=0.0, fe=100.0, xd=1e-3, fd=FD)
    assert float(ctrl.state_array["u_push"][0]) < u0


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
    (within 0.5 %: sensor noise and the finite steady window)."""
    case = {c.name: c for c in load_suite()}["approach_2mm_s"]
    case = type(case)(case.name, case.plant, {**case.data, "fd": 500.0})
    row = run_case(case, "force_impedance_adaptive")
    assert row["steady_force_N"] == pytest.approx(KD * 2e6 / (KD + 2e6) * 5e-4, rel=5e-3)


def test_estimate_returns_to_its_prior_at_contact_loss():
    ctrl = AdaptiveForceImpedanceController(T, _imp())
    ke_max = ctrl.adaptation.ke_max
    rng = np.random.default_rng(2)
    x = 0.0
    for _ in range(300):  # contact at 1e4 N/m with the tool moving in
        x += 1e-5
        ctrl.step(x=x, v=5e-3, fe=1e4 * x + rng.normal(0.0, 0.1), xd=x, fd=1e3)
    assert 1.0 / float(ctrl.state_array["c_hat"][0]) == pytest.approx(1e4, rel=0.05)
    assert float(ctrl.state_array["ke_hat"][0]) == pytest.approx(1e4, rel=0.2)
    ctrl.step(x=-1e-3, v=0.0, fe=0.0, xd=-1e-3, fd=1e3)  # contact lost
    s = ctrl.state_array
    assert float(s["ke_hat"][0]) == ke_max and float(s["c_hat"][0]) == 1.0 / ke_max
    assert float(s["in_contact"][0]) == 0.0 and float(s["n_eff"][0]) == 0.0


def _run_1dof(case_name, controller="force_impedance_adaptive"):
    case = {c.name: c for c in load_suite()}[case_name]
    return run_case(case, controller)


def test_exact_cap_while_the_reference_keeps_pressing_in():
    """press_10mm_s: the paper's law settles at fd + Kf v / KF (the limited integrator's
    ramp error: 1.8e5 * 0.01 / 40 = 45 N over 50 N; measured within 0.5 %), the adaptive
    law's feed-forward at fd within 1 %, with no time over the cap after 0.2 s."""
    paper = _run_1dof("press_10mm_s", "force_impedance")
    assert paper["steady_force_N"] == pytest.approx(FD + KD * 0.01 / 40.0, rel=5e-3)
    adaptive = _run_1dof("press_10mm_s")
    assert adaptive["steady_force_N"] == pytest.approx(FD, rel=0.01)
    assert adaptive["cap_violation_after_s"] == 0.0


@pytest.mark.parametrize("name", ["impact_20mm_s", "approach_2mm_s", "press_10mm_s"])
def test_impact_peaks_below_the_papers(name):
    """The suite's impacts at 2, 10 and 20 mm/s peak lower than with the paper's law
    (measured 51.1 / 195 / 356 N against 77.7 / 231 / 454 N). At 50 mm/s they do not: 846
    against 762 N (docs/controllers.md)."""
    assert _run_1dof(name)["impact_peak_N"] < _run_1dof(name, "force_impedance")["impact_peak_N"]


# -- property tests: an independent plant in the test ---------------------------------------
def _approach(t):
    """Reference: from 2 mm before the nominal surface at 10 mm/s to 2 mm inside it [m],
    and its velocity [m/s]."""
    xd = min(-2e-3 + 0.01 * t, 2e-3)
    return xd, (0.01 if xd < 2e-3 else 0.0)


def _press(ke_of_t, gap_of_t, duration, seed, ref=_approach, adaptation=None, fd=FD,
           noise=0.1):  # fmt: skip
    """The 1-dof plant with an ideal inner loop, stepped here (exact double integrator under
    the held acceleration), a surface at ``gap_of_t(t)`` [m] of stiffness ``ke_of_t(t)``
    [N/m], the reference ``ref(t)``, ``noise`` [N] of force noise (the law told its level).
    Returns t, the true force and whether every command was finite (and the controller)."""
    a = adaptation or StiffnessAdaptation()
    if a.force_noise is None:
        import dataclasses

        a = dataclasses.replace(a, force_noise=max(noise, 1e-3))
    ctrl = AdaptiveForceImpedanceController(T, _imp(), adaptation=a)
    rng = np.random.default_rng(seed).normal(0.0, noise, int(duration / T) + 1)
    x, v = -2e-3, 0.0
    n = int(duration / T)
    ts, fs = np.zeros(n), np.zeros(n)
    finite = True
    for i in range(n):
        t = i * T
        xd, vd = ref(t)
        pen = x - gap_of_t(t)
        f = ke_of_t(t) * pen if pen > 0.0 else 0.0
        out = ctrl.step(x=x, v=v, fe=f + rng[i], xd=xd, vd=vd, fd=fd)
        acc = float(out.acc_ref[0])
        finite &= math.isfinite(acc)
        x, v = x + v * T + 0.5 * acc * T * T, v + acc * T
        ts[i], fs[i] = t, f
    return ts, fs, finite, ctrl


def _late(t, f, events, fd=FD):
    """Samples in contact more than 0.2 s after the last contact onset and after the last
    of ``events`` [s]."""
    contact = f > 0.01 * fd
    start = np.full(t.size, -np.inf)
    last = -np.inf
    for i in range(t.size):
        if contact[i] and (i == 0 or not contact[i - 1]):
            last = t[i]
        start[i] = max([last, *[e for e in events if e <= t[i]]])
    return contact & (t >= start + 0.2)


_log_ke = st.floats(math.log10(1e3), math.log10(1e7))
_log_fd = st.floats(math.log10(5.0), math.log10(500.0))
# a few examples in the default profile (each is ~1000 controller steps in Python)
_FEW = max(3, settings.default.max_examples // 10)


@settings(max_examples=_FEW)
@given(lk=_log_ke, lfd=_log_fd, noise=st.sampled_from([0.0, 0.1, 1.0]),
       seed=st.integers(0, 2**16))  # fmt: skip
@example(lk=5.7, lfd=math.log10(50.0), noise=0.1, seed=0)
@example(lk=7.0, lfd=math.log10(5.0), noise=1.0, seed=1)
def test_cap_and_finite_commands_over_random_stiffness_limit_and_noise(lk, lfd, noise, seed):
    """Pressing at 10 mm/s to 2 mm deep: with the stiffness, the limit (5 .. 500 N) and the
    noise (0, 0.1 N, or 10x on the smallest limits) drawn, after 0.2 s of contact the force
    stays under 1.05 fd + 1 N plus five noise standard deviations (the true force; the law
    sees the noisy one). On steel the measured noise reaches the true force through the
    admittance (the compliant reference moves with the measured force): at 1 N of noise,
    1e7 N/m and fd = 5 N its RMS is 0.84 N (the chatter goal, 1 % of fd plus the noise,
    holds) and its largest sample over the window 9.3 N, 3.1 noise levels over the cap."""
    ke, fd = 10.0**lk, 10.0**lfd
    t, f, finite, _ = _press(lambda _t: ke, lambda _t: 0.0, 2.0, seed, fd=fd, noise=noise)
    assert finite
    assert f[_late(t, f, [], fd)].max(initial=0.0) <= 1.05 * fd + 1.0 + 5.0 * noise


STEP_GRACE = 0.4  # s: a tenfold step of stiffness under a held penetration multiplies the
# force by ~10 at once (450 N over the cap at fd = 50 N); the force loop needs a few of its
# time constants (1/lambda = 67 ms) to bring it back
RAMP_RATE = math.log(2.0)  # 1/s: the fastest ramp of ln Ke tested (a factor 2 per second)


@settings(max_examples=_FEW)
@given(
    lk=_log_ke,
    factor=st.floats(-1.0, 1.0),
    ramp=st.floats(0.0, 3.5),
    t_change=st.floats(0.8, 1.2),
    seed=st.integers(0, 2**16),
)
@example(lk=3.75, factor=1.0, ramp=1.0, t_change=1.0, seed=0)
def test_cap_under_stiffness_steps_and_ramps(lk, factor, ramp, t_change, seed):
    """The part gets up to 10x stiffer or softer (within 1e3..1e7 N/m) while pressed, as a
    step (ramp 0 s) or a geometric ramp no faster than RAMP_RATE: after a step the force is
    back under the cap within STEP_GRACE, a ramp gets no grace. The example is the
    counterexample the thorough profile found for the law before this one (5.6e3 ->
    5.6e4 N/m at 2x per second: 54.8 N over the 53.5 N cap); it holds now."""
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


@settings(max_examples=_FEW)
@given(
    lk=_log_ke,
    lk2=_log_ke,
    t_loss=st.floats(0.8, 1.2),
    gap=st.floats(0.0, 0.5),
    seed=st.integers(0, 2**16),
)
@example(lk=3.0, lk2=5.625, t_loss=1.0, gap=0.0, seed=0)
def test_cap_through_contact_loss_and_recontact(lk, lk2, t_loss, gap, seed):
    """The surface drops 10 mm away at t_loss (an edge: contact lost while pressing); the
    reference withdraws at 20 mm/s to 2 mm before the surface, where a part of another
    stiffness has come back, waits ``gap`` s and approaches again at 10 mm/s: after
    0.2 s of each contact the force stays under the cap. The example is a re-contact that
    the thorough profile once found over the cap (54.16 N) for the law before this one."""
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


@settings(max_examples=_FEW)
@given(lk=_log_ke, speed=st.floats(2e-3, 1e-2), seed=st.integers(0, 2**16))
def test_steady_force_within_1pct_while_the_reference_presses_in(lk, speed, seed):
    """A reference that keeps pressing in at 2..10 mm/s from 1 mm before the surface: the
    mean force over the last 0.3 s, 2.5 s after the plan has pressed fd's depth
    fd (1/Ke + 1/Kd), is within 1 % of fd (the feed-forward removes the paper's Kf v / KF;
    the 1 % covers the noise's mean over 150 samples and the loop's residual transient)."""
    ke = 10.0**lk
    duration = (1e-3 + FD * (1.0 / ke + 1.0 / KD)) / speed + 2.5

    def ref(t):
        return -1e-3 + speed * t, speed

    t, f, finite, _ = _press(lambda _t: ke, lambda _t: 0.0, duration, seed, ref)
    assert finite
    assert f[t >= duration - 0.3].mean() == pytest.approx(FD, rel=0.01)


def test_surface_moving_toward_the_tool_is_fed_forward():
    """A capped contact (1e6 N/m, reference 2 mm deep, fd = 50 N) whose surface then moves
    toward the tool at 1 mm/s for 2 s. Without the surface feed-forward the integrator
    lags the ramp by ``v_s T / gi`` (gi the scheduled gain per period at the final
    estimate: within 5 % of it measured, for the noise's mean and the estimate's drift).
    With it the active integrator follows the estimated surface x - c fe while the force
    is over fd (less the dead band of 4 noise c per period): the excess over fd is less
    than half the lag without it, and the force stays under 1.05 fd + 1 N."""
    v_s = 1e-3

    def gap(t):
        return -v_s * (t - 1.0) if t > 1.0 else 0.0

    window = slice(int(2.0 / T), int(3.0 / T))
    t, f, finite, ctrl = _press(lambda _t: 1e6, gap, 3.0, 7,
                                adaptation=StiffnessAdaptation(surface_ff=False))  # fmt: skip
    assert finite
    p = ctrl.params[0]
    ke_hat = float(ctrl.state_array["ke_hat"][0])
    lam = p["lam"] / (1.0 + ke_hat / p["ke_slow"])
    gi = T * lam * (1.0 / ke_hat + 1.0 / p["Kf"])
    lag = v_s * T / gi
    assert f[window].mean() - FD == pytest.approx(lag, rel=0.05)
    t, f, finite, _ = _press(lambda _t: 1e6, gap, 3.0, 7)
    assert finite
    assert f[window].mean() - FD < 0.5 * lag
    assert f[window].max() <= 1.05 * FD + 1.0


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


def test_the_simulators_give_the_law_their_sensors_noise():
    """The RCID gives the law its force channel's standard deviation (noise and
    quantisation, sqrt(0.1^2 + 0.05^2 / 12) N), unless the configuration sets its own."""
    from forceimpedance.studies import scenario

    run = scenario.load("case1").build(controller="force_impedance_adaptive")
    sigma = run.device.sensors.force_sigma()
    assert sigma == pytest.approx(math.sqrt(0.1**2 + 0.05**2 / 12.0))
    ctrl = run.law.build(2e-3, run.free, run.contact, {"force_noise": sigma})
    assert float(ctrl.params["noise"][0]) == sigma
    own = run.law.with_options(adaptation=StiffnessAdaptation(force_noise=0.7))
    assert float(own.build(2e-3, run.free, run.contact, {"force_noise": sigma})
                 .params["noise"][0]) == 0.7  # fmt: skip
    default = LawConfig("force_impedance_adaptive").build(2e-3, run.free, run.contact)
    assert float(default.params["noise"][0]) == laws.adaptation.DEFAULT_FORCE_NOISE


def test_rcid_hump_keeps_the_stiffness_estimate():
    """On case 1's hump (2e6 N/m) the surface rises under the capped tool and the loop
    holds the force: small force changes against large position changes, closed-loop data
    that reads as a softer surface. The gain's stiffness stays within 0.4..10x of the truth
    while the integrator is active on the hump (measured 0.43x .. 0.87x: the closed-loop
    data the gate lets through still reads softer; the RCID's frozen loops keep a margin
    above 2 at 0.4x, test_frozen_scheduled_loop_is_stable_with_margin_on_the_rcid_model)."""
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    run = scenario.load("case1").build(controller="force_impedance_adaptive")
    r = simulate_rcid(run, rec_every=10)
    capped = (r.t > 17.0) & (r.t < 22.5) & (r.signals["u_push_z"] < 0.0)
    assert capped.sum() > 100  # the hump is passed with the force at the cap
    keh = r.signals["ke_hat_z"][capped]
    assert 8e5 <= keh.min() and keh.max() <= 2e7


def test_reset_is_a_fresh_controller():
    """``reset`` clears every state field (the estimate, its filters, the last samples):
    after a run ending at another limit, a reset controller steps bit for bit as a new
    one."""
    used = AdaptiveForceImpedanceController(T, _imp())
    for i in range(500):
        used.step(x=2e-5, v=0.0, fe=40.0 + 0.1 * i, xd=1e-3, fd=100.0)
    used.reset(u_push=-1e-3)
    fresh = AdaptiveForceImpedanceController(T, _imp())
    fresh.reset(u_push=-1e-3)
    for i in range(50):
        w = dict(x=2e-5, v=0.0, fe=60.0 - 0.2 * i, xd=1e-3, fd=50.0)
        a, b = used.step(**w).copy(), fresh.step(**w).copy()
        assert np.array_equal(a.acc_ref, b.acc_ref) and np.array_equal(a.x_ref, b.x_ref)
    assert np.array_equal(used.state_array, fresh.state_array)


def test_a_deep_copy_steps_on_its_own():
    """copy.deepcopy of a controller: its output views its own record."""
    import copy

    a = AdaptiveForceImpedanceController(T, _imp())
    a.step(x=0.0, v=0.0, fe=0.0, xd=1e-3, fd=FD)
    b = copy.deepcopy(a)
    out_b = b.step(x=0.0, v=0.0, fe=0.0, xd=2e-3, fd=FD)
    assert float(out_b.acc_ref[0]) == pytest.approx(KD * 2e-3 / 200.0, rel=1e-9)
    assert float(a.output.acc_ref[0]) == pytest.approx(KD * 1e-3 / 200.0, rel=1e-9)


def test_no_limit_with_alpha_zero_keeps_the_pull_side_finite():
    """alpha = 0 and fd = inf (no limit, step's default) while the pull integrator is
    active: the pull limit alpha fd is 0, not NaN; the law goes on with finite commands."""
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


def test_an_absurd_force_jump_is_a_fault_not_a_nan():
    """Force samples of +-1e307 N (finite, their changes beyond the float range): each step
    either goes through with finite values or is refused with F_INVALID, the state stays
    finite and the next ordinary sample gives a finite command, with the lead on and off."""
    from forceimpedance.controllers import F_INVALID

    for lead in (0.0, 0.02):
        ctrl = _adaptive(lead=lead)
        for _ in range(300):
            ctrl.step(x=2e-5, v=0.0, fe=1e3, xd=1e-3, fd=50.0)
        faults = []
        for fe in (1e307, -1e307, 1e307):
            faults.append(int(ctrl.step(x=2e-5, v=0.0, fe=fe, xd=1e-3, fd=50.0).fault[0]))
        out = ctrl.step(x=2e-5, v=0.0, fe=1e3, xd=1e-3, fd=50.0)
        assert all(f == 0 or f & F_INVALID for f in faults)
        assert math.isfinite(float(out.acc_ref[0]))
        for name in ctrl.state_array.dtype.names:
            assert np.all(np.isfinite(ctrl.state_array[name])), name


# The RCID's hump peak and time over the cap move with the path through the 16-bit DAC's
# dead band (docs/rcid.md): measured over the seeds 1..5 of each case (seed 1 the suite's).
# Force max 104.9 .. 106.3 N on case 1 (spread 1.4 N), 105.6 .. 107.4 N at 1e5 N/m (1.9 N),
# 105.1 .. 107.0 N at 1e6 N/m (1.9 N); time over 1.05 fd + 1 N after 0.2 s of contact
# 0 .. 0.016 s on case 1, 0 .. 0.19 s at 1e5 N/m, 0 .. 0.046 s at 1e6 N/m.
ADAPTIVE_HUMP_MAX_N = 114.0  # the largest base (107.4 N) and three times the largest spread
ADAPTIVE_OVER_CAP_AFTER_S = {
    "rcid_case1": 0.06,
    "rcid_stiffness_1e5": 0.76,
    "rcid_stiffness_1e6": 0.19,
}  # the worst case + 3 spreads


def test_rcid_cases_with_the_one_configuration():
    """The contact suite's RCID hump cases with the defaults (one configuration): the
    hump's force max and the time over 1.05 fd + 1 N after 0.2 s of contact within the
    measured ranges above (the issue's goal of 1.05 fd is met on case 1 by some seeds,
    104.9 N, not by all: 106.3 N; at 1e5 N/m this law is over the cap up to 0.19 s, the
    previous one was not: docs/controllers.md)."""
    cases = {c.name: c for c in load_suite()}
    for name, over in ADAPTIVE_OVER_CAP_AFTER_S.items():
        row = run_case(cases[name], "force_impedance_adaptive")
        assert row["status"] == "ok", name
        assert row["force_max_N"] <= ADAPTIVE_HUMP_MAX_N, name
        assert row["cap_violation_after_s"] <= over, name


def test_scenario_adaptation_section_reaches_the_kernel():
    """``[adaptation]`` (or ``--set adaptation.KEY=...``) sets the adaptive controller's
    StiffnessAdaptation in a scenario: case 1 with ``adaptation.lead=0`` is, bit for bit,
    the run with ``StiffnessAdaptation(lead=0)`` and not the default's; a bad value names
    the section; the section is refused for another controller, and a comparison runs the
    other controllers without it."""
    import dataclasses

    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    base = ["controller=force_impedance_adaptive"]
    off = scenario.load("case1").with_overrides([*base, "adaptation.lead=0",
                                                 "duration=24.0"]).build()  # fmt: skip
    on = scenario.load("case1").with_overrides([*base, "duration=24.0"]).build()  # past the hump
    assert off.law.get("adaptation").lead == 0.0
    assert on.law.get("adaptation") == StiffnessAdaptation()
    api = dataclasses.replace(on, law=on.law.with_options(adaptation=StiffnessAdaptation(lead=0.0)))
    fe_off = simulate_rcid(off, rec_every=2).fe_z
    np.testing.assert_array_equal(fe_off, simulate_rcid(api, rec_every=2).fe_z)
    assert not np.array_equal(fe_off, simulate_rcid(on, rec_every=2).fe_z)
    with pytest.raises(ParameterError, match=r"\[adaptation\] lead must be >= 0"):
        scenario.load("case1").with_overrides([*base, "adaptation.lead=-1"])
    with pytest.raises(ParameterError, match="applies to controller force_impedance_adaptive"):
        scenario.load("case1").with_overrides(["adaptation.lead=0"])
    with pytest.raises(
        ParameterError, match="adaptation does not apply to controller force_impedance"
    ):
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
    [
        ({"lead": 5.0}, r"lead must be in \[0, 1\] s"),
        ({"bandwidth": 1e-30}, r"bandwidth must be in \[0.001, 10000\] 1/s"),
        ({"tau_hp": 1e9}, r"tau_hp must be in \[1e-06, 10\] s"),
        ({"tau_est": 0.0}, r"tau_est must be > 0"),
        ({"ke_max": 1e300}, r"ke_max must be in \[1, 1e\+12\] N/m"),
        ({"force_noise": 0.0}, r"force_noise must be > 0"),
        ({"force_noise": 1e4}, r"force_noise must be in \[1e-09, 1000\] N"),
        ({"force_noise": float("nan")}, r"force_noise"),
        ({"surface_ff": 0.5}, r"surface_ff must be True or False"),
    ],  # fmt: skip
)
def test_absurd_adaptation_values_are_refused(kw, message):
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

"""Discrete-time stability (z-domain) against the 1-dof simulator and the continuous bounds."""

import cmath
import math
import warnings

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance import analysis as an
from forceimpedance.analysis.design import design_contact
from forceimpedance.analysis.discrete import discrete_loop, kf_max_discrete
from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max
from forceimpedance.analysis.stability import check_controller_stability, checked_controller

from .conftest import KE
from .test_simulation import equilibrium

IDEAL = fi.InnerLoop("ideal")
SECOND = fi.InnerLoop("second_order", 400.0)


def envelope(free, contact, KF, inner, rates, duration=8.0):
    """Force-error envelope after a 10 N step in fd from equilibrium: (maximum over 1 to 2 s,
    maximum over the last second) [N]. A growing critical mode raises the second; once it
    grows into a limit cycle (the contact lost: the ideal-inner-loop cases at 1.05 kmax
    settle at 155-181 N) the envelope stays large."""
    xd = 10e-3
    x0, x_delta, u = equilibrium(contact, xd, 100.0)
    c = fi.ForceImpedanceController(rates.controller_dt, free, contact, KF=KF)
    c.reset(x_delta=x_delta, u_push=u)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fi.StabilityWarning)
        r = fi.simulate_1dof(c, fi.ElasticSurface(KE), xd, fd=fi.Step(0.0, 100.0, 110.0),
                             duration=duration, rates=rates, inner_loop=inner, x0=x0)  # fmt: skip
    err = np.abs(r.fe - 110.0)
    late = err[r.t > duration - 1.0].max()
    early = err[(r.t >= 1.0) & (r.t < 2.0)].max()
    return early, late, r.contact_status.status


CASES = [
    ("equal, ideal", fi.paper_impedance(1), fi.paper_impedance(1), IDEAL),
    ("equal, 400 rad/s", fi.paper_impedance(1), fi.paper_impedance(1), SECOND),
    ("general, ideal", fi.Impedance(100.0, 8e3, 2.5e5), fi.Impedance(200.0, 1.2e4, 1.8e5), IDEAL),
]


@pytest.mark.parametrize("label, free, contact, inner", CASES, ids=[c[0] for c in CASES])
def test_predicted_boundary_matches_simulation_within_5pct(label, free, contact, inner):
    rates = fi.Rates()  # the real rates: 0.1 ms plant, 1 kHz inner loop, 500 Hz controller
    kmax = kf_max_discrete(free, contact, KE, rates.controller_dt, rates.inner_dt, inner)
    assert kmax < an.kf_max(free, contact, KE, 0, inner)  # sampling costs stability
    # Over the 6 s between the windows the slowest case (400 rad/s inner loop, kmax 6.2 1/s)
    # has its critical mode's radius rho^(6 s / Tc) = 0.50 at 0.95 kmax and 1.99 at 1.05
    # kmax (measured: 0.47 and 1.99); the ideal-loop cases decay by ~1e-3 and grow into a
    # limit cycle ~4-5x the early envelope. Thresholds 0.7 and 1.5 keep a margin for the
    # ripple of a maximum over a window; a true boundary more than ~3 % from the predicted
    # one in the slowest case, or 5 % in any, fails one of them.
    early, late, status = envelope(free, contact, 0.95 * kmax, inner, rates)
    assert late < 0.7 * early  # decaying
    assert status == "ok"  # the run-time detector agrees on both sides of the boundary
    early, late, status = envelope(free, contact, 1.05 * kmax, inner, rates)
    assert late > 1.5 * early  # growing
    assert status != "ok"


def test_discrete_bound_tends_to_the_continuous_one(paper_axis):
    cont = an.kf_bound_eq16(200.0, 1.2e4, 1.8e5, KE)
    errs = [abs(kf_max_discrete(paper_axis, paper_axis, KE, t, t) / cont - 1) for t in (1e-3, 1e-4)]
    assert errs[1] < errs[0] / 5 and errs[1] < 0.02


def test_gain_margin_equals_the_kf_ratio(paper_axis):
    dl = discrete_loop(paper_axis, paper_axis, 40.0, KE)
    kmax = kf_max_discrete(paper_axis, paper_axis, KE)
    m = dl.margins()
    assert m["gain_margin"] == pytest.approx(kmax / 40.0, rel=1e-3)
    # The phase margin against the continuous loop, by hand from eq. 15's cubic
    # s (Md s^2 + Bd s + Kd + Ke) + KF Ke: L(s) = KF Ke / (s (Md s^2 + Bd s + Kd + Ke)),
    # crossing |L| = 1 at 42.3 rad/s with 74.4 deg. The sampled loop crosses at nearly the
    # same frequency (w T = 0.085) and loses phase: the hold's half period alone costs
    # w T / 2 = 2.4 deg; measured 72.4 deg. Bound: between no loss and one whole period.
    from scipy.optimize import brentq

    kf, md, bd, kd = 40.0, 200.0, 1.2e4, 1.8e5

    def loop(w):
        s = 1j * w
        return kf * KE / (s * (md * s * s + bd * s + kd + KE))

    wc = brentq(lambda w: abs(loop(w)) - 1.0, 1.0, 1e4)
    pm = 180.0 + math.degrees(cmath.phase(loop(wc)))
    assert m["gain_crossover_rad_s"] == pytest.approx(wc, rel=0.01)
    lag = math.degrees(wc * 2e-3)
    assert pm - lag < m["phase_margin_deg"] < pm


def test_computation_delay_lowers_the_bound(paper_axis):
    no_delay = kf_max_discrete(paper_axis, paper_axis, KE)
    delayed = kf_max_discrete(paper_axis, paper_axis, KE, delay=True)
    assert delayed < no_delay


def test_stiff_surface_is_unstable_at_500hz_without_force_loop(paper_axis):
    # the impedance alone at 2e7 N/m: discrete bound 0 (cf. tests/test_simulation.py)
    assert kf_max_discrete(paper_axis, paper_axis, 2e7) == 0.0
    # at 5 kHz a bound exists, below eq. 16's 60.5 1/s by a loss first order in T (measured
    # 50.2 at 0.2 ms, 55.3 at 0.1 ms, 57.9 at 0.05 ms: -2.7 w T with w = 318 rad/s): the
    # Richardson extrapolation 2 k(T/2) - k(T) removes it and gives eq. 16 within 1 % (0.2 %).
    k1 = kf_max_discrete(paper_axis, paper_axis, 2e7, 2e-4, 2e-4)
    k2 = kf_max_discrete(paper_axis, paper_axis, 2e7, 1e-4, 1e-4)
    assert 2.0 * k2 - k1 == pytest.approx(an.kf_bound_eq16(200.0, 1.2e4, 1.8e5, 2e7), rel=0.01)


def _impedance(w, zeta=1.0, mass=200.0):
    return fi.Impedance(mass, 2.0 * zeta * mass * w, mass * w * w)


def test_stable_dynamics_window_edges_in_simulation():
    from forceimpedance.analysis.design import stable_dynamics_window

    lo, hi = stable_dynamics_window(200.0, 1.0, 1e4, 1e7)
    assert lo < 30.0 < hi  # the paper's 30 rad/s lies inside, near the slow edge
    # a wider stiffness range can only narrow the window
    lo6, hi6 = stable_dynamics_window(200.0, 1.0, 1e4, 1e6)
    assert lo6 <= lo and hi6 >= hi
    # the slow edge is set by the stiffest surface: check it on the 1-dof simulator at 1e7 N/m
    # (impedance only, ideal inner loop, 500 Hz), 0.9x and 1.1x the edge
    stds = []
    for w in (0.9 * lo, 1.1 * lo):
        imp = _impedance(w)
        c = fi.NewImpedanceController(2e-3, imp, imp)
        xd = fi.Waypoints((0.0, 1.0), (-2e-4, 2e-4))
        r = fi.simulate_1dof(c, fi.ElasticSurface(1e7), xd, duration=4.0, inner_loop=IDEAL)
        stds.append(r.window(3.0, 4.0).fe.std())
    assert stds[0] > 1.0 > 1e3 * stds[1]  # sustained oscillation below the edge, none above
    # the fast edge (463 rad/s, w Tc = 0.93) is the sampled free-space loop's, at every Ke:
    # in free space a 1 mm step of the reference is tracked exactly at 0.9x the edge and
    # diverges at 1.1x (the analysis's radius there 1.051 per period: x131 in 0.2 s)
    errs = []
    for w in (0.9 * hi, 1.1 * hi):
        imp = _impedance(w)
        c = fi.NewImpedanceController(2e-3, imp, imp)
        xd = fi.Waypoints((0.0, 0.1), (0.0, 1e-3))
        far = fi.ElasticSurface(1e4, offset=fi.Constant(1.0))  # never touched
        r = fi.simulate_1dof(c, far, xd, duration=0.4, inner_loop=IDEAL)
        e = np.abs(r.x - r.xd)
        errs.append((e[(r.t >= 0.1) & (r.t < 0.2)].max(), e[r.t >= 0.3].max()))
    assert errs[0][1] < 1e-9  # settled: the step fully tracked
    assert errs[1][1] > 10.0 * errs[1][0]  # growing


# -- verdicts at the real rates, and designed contact dynamics (issue 12, items 1-2) -------


def _fd_step_growth(contact, KF, Ke, period):
    """Force-error envelope late/early after a 10 N step in fd from the force-controlled
    equilibrium (fe = 100 N), paper free space, ideal inner loop, controller and inner loop
    at ``period``; 4 s. Grows (> 1) when the sampled loop is unstable."""
    xd = 10e-3
    x0 = 100.0 / Ke
    x_delta = -100.0 / float(contact.K[0])
    c = fi.ForceImpedanceController(period, fi.paper_impedance(1), contact, KF=KF)
    c.reset(x_delta=x_delta, u_push=x0 - xd - x_delta)
    r = fi.simulate_1dof(c, fi.ElasticSurface(Ke), xd, fd=fi.Step(0.0, 100.0, 110.0),
                         duration=4.0, rates=fi.Rates(period / 10, period, period),
                         inner_loop=IDEAL, x0=x0)  # fmt: skip
    err = np.abs(r.fe - 110.0)
    return err[r.t > 3.5].max() / err[(r.t > 0.2) & (r.t < 0.5)].max()


def test_issue_example_is_unstable_at_1khz_in_simulation():
    """`fic stability --Ke 5e6 --KF 50`: stable by eq. 16 (62.16 1/s), not at the real rates
    (48.2 1/s at 1 kHz, 35.9 at 500 Hz). The simulator agrees: at 1 kHz, KF = 45 decays and
    KF = 50 grows (measured envelope ratios 0.006 and 19.7 over ~3.3 s; thresholds 0.1 and
    1.5)."""
    imp = fi.paper_impedance(1)
    assert an.kf_max(imp, imp, 5e6) == pytest.approx(62.16)
    one_k = LoopModel(controller_dt=1e-3)
    assert sampled_kf_max(imp, imp, 5e6, one_k) == pytest.approx(48.2, abs=0.05)
    assert sampled_kf_max(imp, imp, 5e6) == pytest.approx(35.9, abs=0.05)
    assert _fd_step_growth(imp, 45.0, 5e6, 1e-3) < 0.1
    assert _fd_step_growth(imp, 50.0, 5e6, 1e-3) > 1.5


def test_range_check_warns_raises_or_stays_quiet():
    """The paper's KF = 40 over 1e3..1e7 N/m at 500 Hz: the worst sampled bound, 10.2 1/s at
    1e7 N/m, is exceeded; simulated there KF = 8 decays (envelope ratio 0.004 measured) and
    KF = 12 grows (9.8); KF = 40 is in a limit cycle (test below: force std 88 N)."""
    imp = fi.paper_impedance(1)
    ctrl = fi.ForceImpedanceController(2e-3, imp, KF=40.0)
    check = check_controller_stability
    with pytest.warns(fi.StabilityWarning, match=r"bound 10\.2 1/s for Ke=1e\+07 N/m \(worst"):
        assert not check(ctrl, (1e3, 1e7))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not check(ctrl, (1e3, 1e7), on_unstable="ignore")
        assert check(ctrl, (1e3, 1e6))  # 61.2 1/s at 1e6
        slow = checked_controller(
            fi.ForceImpedanceController, (1e3, 1e7), 2e-3, imp, KF=8.0, on_unstable="raise"
        )
        assert check(slow, 1e7)
    with pytest.raises(fi.StabilityError, match=r"at or beyond the sampled-loop bound 10\.2 1/s"):
        checked_controller(
            fi.ForceImpedanceController, (1e3, 1e7), 2e-3, imp, KF=40.0, on_unstable="raise"
        )
    with pytest.raises(fi.ParameterError, match="on_unstable must be one of"):
        check(ctrl, 1e6, on_unstable="loud")
    with pytest.raises(fi.ParameterError, match=r"Ke_max \(1000\) must be >= Ke_min"):
        check(ctrl, (1e7, 1e3))
    assert _fd_step_growth(imp, 8.0, 1e7, 2e-3) < 0.1
    assert _fd_step_growth(imp, 12.0, 1e7, 2e-3) > 2.0


def press(contact, KF, Ke, fd=50.0):
    """Approach at 2 mm/s to a depth planning 3 fd through the series stiffness (slower,
    50 mm/s, past 10 mm), hold; ideal inner loop, 500 Hz. (peak after the first 0.2 s of
    contact, mean and std of the force over the last 0.5 s) [N]; the hold lasts eight time
    constants Kf/(KF Ke) of the force loop, at least 3 s."""
    kf = float(contact.K[0])
    depth = 3.0 * fd * (kf + Ke) / (kf * Ke)
    t_end = 1.0 + (depth / 0.002 if depth < 0.01 else depth / 0.05)
    duration = t_end + max(3.0, 8.0 * kf / (KF * Ke))
    xd = fi.Waypoints((0.0, 1.0, t_end), (-0.002, 0.0, depth))
    c = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), contact, KF=KF)
    r = fi.simulate_1dof(c, fi.ElasticSurface(Ke), xd, fd=fd, duration=duration,
                         inner_loop=IDEAL)  # fmt: skip
    t0 = r.t[np.argmax(r.fe > 0.0)]
    last = r.fe[r.t > duration - 0.5]
    return r.fe[r.t > t0 + 0.2].max(), last.mean(), last.std()


@pytest.mark.parametrize("ke_max, check", [
    pytest.param(1e7, (1e4, 1e5, 1e6, 1e7, 1.25e7), marks=pytest.mark.slow),
    (2e7, (1e5, 1e6, 1e7, 2e7)),
])  # fmt: skip
def test_designed_contact_dynamics_hold_the_cap_in_simulation(ke_max, check):
    """design_contact over [1e3 or 1e5, ke_max] on the 1-dof plant at 500 Hz: the paper's
    contact dynamics have no stable KF at the stiff end (the contact mode at ~316 rad/s,
    damping ratio 0.09, which the sampling destabilises), the design adds contact damping
    (Bf 2.52e4 and 3.55e4 N s/m measured; Mf, Kf kept) with KF 24.4 and 18.6 1/s. Simulated
    with the designed gains the force settles at fd = 50 N at every stiffness checked, up to
    the top of the widened range, without oscillation (measured: mean within 0.07 %, std
    below 0.007 N; the sensor is noise-free); with the paper's gains at 1e7 N/m it does not
    (std 88 N, peak 266 N). Tolerances: mean within 0.5 %, std below 0.5 N. The peaks after
    the first 0.2 s of contact (72-148 N, the approach's overshoot with one KF for the whole
    range) are the business of the stiffness-adaptive controller, not tested here."""
    imp = fi.paper_impedance(1)
    # 13 stiffnesses (the command's default, 8 a decade, gives the same Bf and KF within 2 %)
    d = design_contact(imp, imp, 1e3 if ke_max == 1e7 else 1e5, ke_max, n=13)
    assert d.feasible and d.given.KF == 0.0  # the paper's: no stable KF up to 1.25 ke_max
    c = d.contact
    assert float(c.M[0]) == 200.0 and float(c.K[0]) == 1.8e5 and float(c.B[0]) > 1.2e4
    for ke in check:
        _, mean, std = press(c, d.design.KF, ke)
        assert mean == pytest.approx(50.0, rel=5e-3), ke
        assert std < 0.5, ke
    _, _, std = press(imp, 40.0, 1e7)
    assert std > 10.0

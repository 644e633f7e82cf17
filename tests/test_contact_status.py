"""Unstable contact is never silent: the run-time detector (chatter, limit cycle, growth) on
synthetic forces, on the runs issue 14 named and on the paper's and the suite's normal runs;
its growth rate against the sampled loop's eigenvalue; the check before a run at the real
rates; the command line's exit status 3."""

import dataclasses
import warnings

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.analysis import check_controller_stability
from forceimpedance.analysis.discrete import discrete_loop, kf_max_discrete
from forceimpedance.analysis.rcid_axis import kf_max_rcid
from forceimpedance.cli import main
from forceimpedance.sim import contact_status as cs
from forceimpedance.studies import compare, scenario
from forceimpedance.studies.stability_check import check_rcid, rcid_bound

IMP = fi.paper_impedance(1)
IDEAL = fi.InnerLoop("ideal")
T = np.arange(0.0, 4.0, 1e-3)
FD = np.full(T.size, 100.0)


# -- synthetic forces: each rule of the detector once ---------------------------------------
def test_synthetic_forces():
    rng = np.random.default_rng(3)
    noise = 50.0 + 0.3 * rng.standard_normal(T.size)  # a steady contact with sensor-like noise
    assert cs.contact_status(T, noise, FD).status == "ok"
    ramp = 20.0 + 20.0 * T  # fd ramps are not oscillations (the straight line is removed)
    assert cs.contact_status(T, ramp, 20.0 + 20.0 * T).status == "ok"
    settle = 50.0 + 40.0 * np.exp(-T / 0.3)  # a first-order settling: bows, never swings
    assert cs.contact_status(T, settle, FD).status == "ok"
    # the least damped stable contact of docs/stability.md's design table: 227 rad/s,
    # damping 0.01, rung by a 60 N impact: halves every 0.3 s, judged a transient
    w, z = 227.0, 0.01
    ring = 50.0 + 60.0 * np.exp(-z * w * T) * np.sin(w * T)
    assert cs.contact_status(T, ring, FD).status == "ok"
    # a slow decay (x0.7 a second, a loop at 0.95 of its bound) falls block after block
    slow = 80.0 + 20.0 * 0.7**T * np.sin(2 * np.pi * 60.0 * T)
    assert cs.contact_status(T, slow, FD).status == "ok"
    cycle = 80.0 + 20.0 * np.sin(2 * np.pi * 60.0 * T)  # in contact, steady amplitude
    s = cs.contact_status(T, cycle, FD)
    assert s.status == "limit_cycle" and s.amplitude_N == pytest.approx(20.0 / 2**0.5, rel=1e-2)
    bounce = np.maximum(0.0, 120.0 * np.sin(2 * np.pi * 13.0 * T))  # issue 14's RCID bounce
    assert cs.contact_status(T, bounce, FD).status == "chatter"
    grow = 80.0 + 2.0 * np.exp(1.2 * T) * np.sin(2 * np.pi * 60.0 * T)  # e-fold in 0.8 s
    s = cs.contact_status(T, grow, FD)
    assert s.status == "diverging" and s.onset_s > 0.5
    # a slow growth still far below the threshold (0.2 N to 0.66 N over 4 s): diverging;
    # the same small oscillation at a steady amplitude is not
    quiet = 80.0 + 0.2 * np.exp(0.3 * T) * np.sin(2 * np.pi * 60.0 * T)
    assert cs.contact_status(T, quiet, FD).status == "diverging"
    steady = 80.0 + 0.5 * np.sin(2 * np.pi * 60.0 * T) + 0.1 * rng.standard_normal(T.size)
    assert cs.contact_status(T, steady, FD).ok
    # the same growth saturating into a steady cycle before the end is a limit cycle
    sat = 80.0 + np.minimum(2.0 * np.exp(1.2 * T), 15.0) * np.sin(2 * np.pi * 60.0 * T)
    assert cs.contact_status(T, sat, FD).status == "limit_cycle"
    # thresholds: 5 % of fd + 1 N; an oscillation below it is not flagged
    small = 80.0 + 0.9 * 2**0.5 * (1.0 + 0.05 * 100.0) * np.sin(2 * np.pi * 60.0 * T)
    assert cs.contact_status(T, small, FD).ok
    # too short to judge (< SUSTAIN_S)
    short = T < 0.9
    assert cs.contact_status(T[short], bounce[short], FD[short]).ok
    # no force limit: the mean force sets the scale
    assert cs.contact_status(T, cycle, None).status == "limit_cycle"


def test_result_carries_the_status_and_the_runner_warns():
    c = fi.ForceImpedanceController(2e-3, IMP, KF=40.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a stable run: no warning at all
        ok = fi.simulate_1dof(c, fi.ElasticSurface(2e6), fi.Waypoints((0.0, 1.0), (-1e-3, 2e-3)),
                              fd=100.0, duration=3.0, inner_loop=IDEAL)  # fmt: skip
    assert ok.contact_status.status == "ok"
    c = fi.ForceImpedanceController(2e-3, IMP, KF=40.0)
    with pytest.warns(fi.UnstableContactWarning, match="contact chatter"):
        bad = fi.simulate_1dof(c, fi.ElasticSurface(1e8), fi.Waypoints((0.0, 1.0), (-1e-3, 2e-3)),
                               fd=100.0, duration=3.0, inner_loop=IDEAL)  # fmt: skip
    assert bad.contact_status.status == "chatter"


# -- the runs issue 14 named ------------------------------------------------------------
@pytest.mark.parametrize("kf", [120.0, 1000.0])
def test_a_slow_bounce_is_flagged(kf):
    # far past the bound (52 1/s) the demo bounces at 4-8 Hz, two or three swings in a 0.25 s
    # block: the 0.5 s scale sees it (the 0.25 s scale alone had let it pass as ok)
    from forceimpedance.studies.tasks import approach_contact_retract

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fi.StabilityWarning)
        r = approach_contact_retract(KF=kf)
    assert r.contact_status.status == "chatter"


def test_the_1dof_demo_at_1e8_is_flagged(tmp_path, capsys):
    # issue 14: 4946 N peak against a 100 N limit, exit 0 and no warning
    rc = main(["demo", "--Ke", "1e8", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert rc == 3
    assert "peak contact force:         4945.65 N" in captured.out
    assert "contact status:             chatter" in captured.out
    assert "fic: warning: no positive KF is stable on axis 0 at Ke=1e+08 N/m" in captured.err
    assert "fic: warning: the run: contact chatter" in captured.err
    assert (tmp_path / "demo.csv").exists()  # the files are written: they show what happened


def test_an_rcid_run_far_past_the_axis_bound_is_flagged(tmp_path, capsys):
    # issue 14: KF far past the RCID axis model's bound bounced between 0 and 120 N, exit 0
    bound = rcid_bound(_case2().build())
    kf = 5.0 * bound
    # 8 s: the bouncing starts at contact (3.3 s); a sparse CSV keeps the test short
    rc = main(["run", "case2", "--set", f"gains.KF={kf!r}", "--set", "duration=8.0",
               "--set", "metrics.force_phase=[5.0, 8.0]", "--every", "50", "--out",
               str(tmp_path)])  # fmt: skip
    captured = capsys.readouterr()
    assert rc == 3
    assert f"sampled-loop bound {bound:.4g} 1/s" in captured.err
    assert "fic: warning: RCID run: contact chatter" in captured.err
    assert "contact_status: chatter" in captured.out
    # strict: refused before anything runs or is written
    out = tmp_path / "strict"
    rc = main(["run", "case2", "--set", f"gains.KF={kf!r}", "--strict", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 3 and err[-1].startswith("fic: error: KF=") and "refused" in err[-1]
    assert not out.exists()


def _case2():
    from forceimpedance.studies.scenario import load

    return load("case2")


# -- no false positives ---------------------------------------------------------------
@pytest.mark.parametrize("name", ["case1", "case2"])
def test_the_paper_cases_are_not_flagged(name, rcid_run):
    res, run, _ = rcid_run(name)
    s = res.contact_status
    assert s.ok, s.describe()
    # measured 5.0 N (case 1: the hump's onset) and 13.1 N (case 2: a step of fd), both
    # transients in one 0.5 s block; the steady contact oscillates by 0.1-0.5 N
    assert s.amplitude_N < 15.0
    assert check_rcid(run)  # and the gain is inside the RCID axis model's bound


def test_the_contact_suite_is_flagged_exactly_where_the_sampled_loop_is_unstable():
    """Every 1-dof case of the contact suite with the force-impedance controller: the
    detector flags exactly the cases whose stiffness puts KF = 40 1/s beyond the sampled
    loop's bound at the suite's rates (1e7 and 1e8 N/m: docs/benchmarks.md shows their
    force chattering at 54 and 228 N RMS); every other case is ok."""
    rates = fi.Rates(1e-4, 1e-3, 2e-3)
    flagged, predicted = set(), set()
    for case in compare.load_suite("contact"):
        if case.plant != "1dof":
            continue
        t, fe, fd, *_ = compare.run_1dof_case(case, "force_impedance")
        if not cs.contact_status(t, fe, fd).ok:
            flagged.add(case.name)
        ke = float(case.data["stiffness"])
        if kf_max_discrete(IMP, IMP, ke, rates.controller_dt, rates.inner_dt, IDEAL) <= 40.0:
            predicted.add(case.name)
    assert predicted == {"stiffness_1e7", "stiffness_1e8"}
    assert flagged == predicted


def test_the_rcid_suite_cases_are_flagged_where_the_axis_model_predicts():
    """The RCID cases with the paper's gains: flagged exactly where the RCID axis model has
    no stable KF at 40 1/s at the real rates (rcid_stiffness_2e7: inside the band 1.33e7 ..
    2.15e7 N/m where no KF is stable at the 1 kHz inner loop, docs/stability.md)."""
    flagged, predicted = set(), set()
    for case in compare.load_suite("contact"):
        if case.plant == "rcid" and case.name != "rcid_case1":  # case 1: the paper test
            t, fe, fd, *_ = compare.run_rcid_case(case, "force_impedance")
            if not cs.contact_status(t, fe, fd).ok:
                flagged.add(case.name)
            sc = scenario.load(case.data["scenario"]).with_overrides(case.data.get("set", []))
            run = sc.build()
            if kf_max_rcid(run.free, run.contact, run.surface.stiffness) <= 40.0:
                predicted.add(case.name)
    assert predicted == {"rcid_stiffness_2e7"}
    assert flagged == predicted


# -- the detector's growth against the analysis ----------------------------------------
def test_growth_rate_matches_the_sampled_loop_eigenvalue():
    """From the force-controlled equilibrium at 1.05 x the sampled bound, a 10 N step of fd
    starts an oscillation that grows as the loop's largest eigenvalue says: amplitude x
    |z|^(t/Tc). The detector's block amplitudes grow at that rate within 3 % (the block
    RMS of a growing sinusoid has the same rate), and the run is diverging."""
    ke, tc = 2e6, 2e-3
    kf = 1.05 * kf_max_discrete(IMP, IMP, ke, tc, 1e-3, IDEAL)
    rho = discrete_loop(IMP, IMP, kf, ke, tc, 1e-3, IDEAL).spectral_radius()
    rate = np.log(rho) / tc  # [1/s]
    assert rate > 0.5
    xd, fd = 10e-3, 100.0
    x0, x_delta = fd / ke, -fd / float(IMP.K[0])
    c = fi.ForceImpedanceController(tc, IMP, KF=kf)
    c.reset(x_delta=x_delta, u_push=x0 - xd - x_delta)
    with pytest.warns(fi.UnstableContactWarning, match="diverging"):
        r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, fd=fi.Step(0.0, fd, fd + 10.0),
                             duration=3.0, inner_loop=IDEAL, x0=x0)  # fmt: skip
    assert r.contact_status.status == "diverging"
    start, amp = cs.oscillation_amplitudes(r.t, r.fe)
    grow = slice(1, 10)  # after the step's first block, before the force reaches 0 N
    assert np.all(r.fe[r.t < 2.5] > 0.5)
    fit = np.polyfit(start[grow], np.log(amp[grow]), 1)[0]
    assert fit == pytest.approx(rate, rel=0.03)


# -- the check before a run ------------------------------------------------------------
def test_check_before_the_run_at_the_real_rates():
    rates = fi.Rates()
    check = check_controller_stability  # the one pre-run check (the demo task's)
    bound = kf_max_discrete(IMP, IMP, 2e6, rates.controller_dt, rates.inner_dt, IDEAL)
    assert 50.0 < bound < 55.0  # 52.04 1/s, below eq. 16's continuous 65.4 1/s
    inside = fi.ForceImpedanceController(2e-3, IMP, KF=0.99 * bound)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check(inside, 2e6, IDEAL, inner_dt=rates.inner_dt)
    # 60 1/s: inside eq. 16 (the continuous check passes) but beyond the sampled bound
    past = fi.ForceImpedanceController(2e-3, IMP, KF=60.0)
    assert check(past, 2e6, IDEAL, sampled=False)
    with pytest.warns(fi.StabilityWarning, match=f"sampled-loop bound {bound:.4g} 1/s"):
        assert not check(past, 2e6, IDEAL, inner_dt=rates.inner_dt)
    with pytest.raises(fi.StabilityError, match="refused: strict"):
        check(past, 2e6, IDEAL, inner_dt=rates.inner_dt, on_unstable="raise")
    # the delay lowers the bound: a gain inside it without the delay is beyond with it
    delayed = kf_max_discrete(IMP, IMP, 2e6, rates.controller_dt, rates.inner_dt, IDEAL, True)
    assert delayed < bound
    mid = fi.ForceImpedanceController(2e-3, IMP, KF=0.5 * (delayed + bound))
    assert check(mid, 2e6, IDEAL, inner_dt=rates.inner_dt)
    with pytest.warns(fi.StabilityWarning, match="one inner period of delay"):
        assert not check(mid, 2e6, IDEAL, inner_dt=rates.inner_dt, delay=True)


def test_the_rcid_adapter_checks_the_normal_axis_on_the_axis_model():
    """check_rcid is check_controller_stability on the run's normal axis, RCID axis model,
    the run's device and rates: its bound is kf_max_rcid's, to the bit."""
    from forceimpedance.studies import stability_check

    assert not hasattr(stability_check, "check_1dof")  # one 1-dof check: the analysis's
    run = _case2().build()
    direct = kf_max_rcid(run.free, run.contact, run.surface.stiffness, run.device,
                         run.rates.controller_dt, run.rates.inner_dt, 2)  # fmt: skip
    assert rcid_bound(run) == direct
    past = dataclasses.replace(run, KF=1.01 * direct)
    with pytest.warns(fi.StabilityWarning, match=r"on axis 2 \(z\) is at or beyond the "
                                                 r"sampled-loop bound .*RCID axis model"):
        assert not check_rcid(past)  # fmt: skip
    with pytest.raises(fi.StabilityError, match="refused: strict"):
        check_rcid(past, strict=True)
    # only the normal axis: a tangential KF far past any bound is not the surface's to judge
    tangential = dataclasses.replace(run, KF=(1e3, 1e3, 0.5 * direct, 40.0, 40.0, 40.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_rcid(tangential)


def test_demo_strict_refuses_before_writing(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--Ke", "1e7", "--strict", "--out", str(out)]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: KF=40 1/s on axis 0 is at or beyond")
    assert not out.exists()

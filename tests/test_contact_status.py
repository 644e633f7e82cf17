"""Unstable contact is never silent: the run-time detector (chatter, limit cycle, growth,
contact lost) on synthetic forces, on the runs issue 14 named and on the paper's and the
suite's normal runs; decaying oscillations (a scattered bounce dying out, a light tool's
impact and re-contact) are ok; its growth rate against the sampled loop's eigenvalue; the
check before a run at the real rates; the command line's exit status 3."""

import dataclasses
import re
import warnings

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.analysis import check_controller_stability
from forceimpedance.analysis.discrete import discrete_loop, kf_max_discrete
from forceimpedance.analysis.rcid_axis import kf_max_rcid
from forceimpedance.cli import main
from forceimpedance.errors import ParameterError, SimulationError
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


# -- decaying oscillations are ok ---------------------------------------------------------
def bounce(rate, seed, fd=50.0, peak=150.0):
    """A tool bouncing on the surface: 30 ms half-sine impacts every 60-100 ms (10-17 Hz)
    whose peaks decay by ``rate`` per second and scatter by 25 % (lognormal), the force 0
    between them (contact lost at every bounce); the block amplitudes are neither
    monotone nor smooth, as a real bounce's are (the impacts fall unevenly into blocks)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 4.0, 1e-4)
    f = np.zeros(t.size)
    t0 = 0.0
    while t0 < t[-1]:
        m = (t >= t0) & (t < t0 + 0.03)
        f[m] += peak * rate**t0 * np.exp(0.25 * rng.standard_normal()) * np.sin(
            np.pi * (t[m] - t0) / 0.03)  # fmt: skip
        t0 += rng.uniform(0.06, 0.1)
    return t, f, np.full(t.size, fd)


SEEDS = range(8)


@pytest.mark.parametrize("rate", [0.3, 0.5, 0.6, 0.7])
def test_a_scattered_bounce_that_decays_is_ok(rate, monkeypatch):
    """Decaying by x0.3 to x0.7 a second (x0.6: the slow bounce of the known limit this
    replaces), eight scatters each: ok. At x0.7 the envelope fit is what says so: without
    it (the median halves and the block-to-block trend alone) half of them read chatter."""
    runs = [bounce(rate, seed) for seed in SEEDS]
    assert all(cs.contact_status(*r).ok for r in runs)
    if rate == 0.7:
        monkeypatch.setattr(cs, "envelope_decays", lambda *a: False)
        assert sum(cs.contact_status(*r).status == "chatter" for r in runs) >= 3


@pytest.mark.parametrize("rate", [0.9, 1.0])
def test_a_sustained_or_barely_decaying_bounce_is_chatter(rate):
    """The same bounce at a steady amplitude, and decaying by only x0.9 a second (slower
    than DECAY_PER_S: over a 1-5 s contact phase practically sustained): chatter."""
    for seed in SEEDS:
        s = cs.contact_status(*bounce(rate, seed))
        assert s.status == "chatter", (seed, s.describe())


def wobbling_ring(rate, seed):
    """A force oscillation in contact (60 Hz about 80 N, fd 100 N: threshold 6 N) decaying
    by ``rate`` per second, its amplitude wobbling by 25 % (a lognormal factor every 0.1 s,
    interpolated): neither monotone nor smooth block to block."""
    rng = np.random.default_rng(seed)
    knots = np.arange(0.0, 4.2, 0.1)
    mod = np.exp(np.interp(T, knots, 0.25 * rng.standard_normal(knots.size)))
    return T, 80.0 + 30.0 * rate**T * mod * np.sin(2 * np.pi * 60.0 * T), FD


@pytest.mark.parametrize("rate, status", [(0.6, "ok"), (0.7, "ok"), (0.9, "limit_cycle"),
                                          (1.0, "limit_cycle")])  # fmt: skip
def test_a_wobbling_oscillation_in_contact_decays_or_cycles(rate, status):
    """The in-contact side of the same rule: decaying by x0.6 and x0.7 a second (above the
    threshold for 2.5-3.5 s): ok for every wobble (measured before the envelope fit: 5
    and 2 of 8 ok); at x0.9 and steady: a limit cycle."""
    for seed in SEEDS:
        s = cs.contact_status(*wobbling_ring(rate, seed))
        assert s.status == status, (seed, s.describe())


def test_envelope_fit():
    t = 0.25 * np.arange(8)
    scatter = np.array([1.0, 1.2, 0.9, 1.1, 1.0, 0.8, 1.2, 1.0])
    assert cs.envelope_decays(10.0 * 0.6**t * scatter)  # x0.6 a second, scattered
    assert not cs.envelope_decays(10.0 * scatter)  # no trend
    assert not cs.envelope_decays(10.0 * 0.85**t)  # smooth, but slower than x0.8 a second
    # one outlying block (an impact) does not tilt the Theil-Sen line: a steady
    # oscillation after a large first block is not a decay
    assert not cs.envelope_decays(np.r_[100.0, 10.0 * scatter])
    # nor is a level oscillation cut by a drop (a planned retraction's last block): at
    # four blocks the drop would be half the pairs, so the fit needs five; at five the
    # level pairs hold the median
    assert not cs.envelope_decays([70.6, 69.2, 68.7, 9.3])  # edge_gap, parallel baseline
    assert not cs.envelope_decays([70.6, 69.2, 68.7, 68.5, 9.3])
    assert cs.envelope_decays(10.0 * 0.6 ** t[:5])
    # significance (Mann-Kendall, one-sided 5 %): a decay at x0.6 a second, over five
    # blocks, with two of its ten pairs rising, is not significant; with one, it is
    assert not cs.envelope_decays(10.0 * 0.6 ** t[:5] * [1.0, 1.3, 1.0, 1.3, 1.0])
    assert cs.envelope_decays(10.0 * 0.6 ** t[:5] * [1.0, 1.3, 1.0, 1.0, 1.0])


def _light_tool_recontact(levels):
    """tests/test_properties.py's transients test at the examples its ``thorough``
    hypothesis profile flagged: a 20 kg impedance (wn 30 1/s, zeta 1 or 0.6), 7.5e6 N/m,
    KF at 0.75-0.78 of the sampled bound; the surface drops 5 mm away 0.1 hold after
    contact and comes back: the impact rings down and the re-contact strikes it anew."""
    md, wn, zeta, frac = (20.0, 30.0, 1.0, 0.75) if levels == [50.0, 0.0] else (
        20.0, 30.4904524308741, 0.6020861169123706, 0.7814221923364889)  # fmt: skip
    imp = fi.Impedance(md, 2.0 * zeta * md * wn, md * wn * wn)
    ke, period = 10.0**6.875, 1e-4
    kf = frac * kf_max_discrete(imp, imp, ke, period, period)
    tau = -period / np.log(discrete_loop(imp, imp, kf, ke, period, period).spectral_radius())
    kd = imp.K[0]
    depth = 1.5 * 120.0 / (kd * ke / (kd + ke))
    hold = 1.0 + 12.0 * tau + 2.0 * (depth + 1e-3) * kd / (kf * 10.0)
    t0 = max(0.5, depth / 0.02)
    times, values = [0.0], [levels[0]]
    for i, f in enumerate(levels[1:], start=1):
        times += [t0 + i * hold, t0 + i * hold + period]
        values += [values[-1], f]
    offset = fi.Waypoints((t0 + 0.1 * hold, t0 + 0.1 * hold + period, t0 + 0.15 * hold,
                           t0 + 0.2 * hold), (0.0, 5e-3, 5e-3, 0.0))  # fmt: skip
    c = fi.ForceImpedanceController(period, imp, KF=kf)
    rates = fi.Rates(period, period, period)
    with warnings.catch_warnings():
        warnings.simplefilter("error", fi.UnstableContactWarning)  # none: the run is ok
        return fi.simulate_1dof(c, fi.ElasticSurface(ke, offset=offset),
                                fi.Waypoints((0.0, t0), (-1e-3, depth)),
                                fd=fi.Waypoints(tuple(times), tuple(values)),
                                duration=t0 + len(levels) * hold + 0.2 * hold,
                                rates=rates, inner_loop=IDEAL)  # fmt: skip


@pytest.mark.parametrize("levels", [[50.0, 0.0], [120.0, 10.0, 0.0, 10.0]])
def test_a_light_tools_impact_and_recontact_are_two_decaying_transients(levels):
    """Both examples were flagged chatter (one stretch: the impact had rung down to 0.21
    and 0.23 of its peak, just above SPLIT_RATIO, when the re-contact struck it anew). The
    jump rule cuts the stretch there; each part decays: ok, no warning."""
    r = _light_tool_recontact(levels)
    assert r.contact_status.ok, r.contact_status.describe()
    _, amp = cs.oscillation_amplitudes(r.t, r.fe)
    b = int(np.argmax(amp))  # the re-contact's block
    before = amp[:b].max()
    assert cs.SPLIT_RATIO < amp[b - 1] / before < cs.JUMP_FLOOR  # not cut by SPLIT_RATIO
    assert amp[b] > cs.JUMP_RATIO * amp[b - 1]  # measured x9.5 and x12.8


def test_a_slowly_decaying_light_tool_on_a_very_stiff_surface_is_ok():
    """The known limit's setting (a 20 kg tool on 7.5e7 N/m at fd = 2 N; its exact
    example no longer reproduces): wn 20 1/s, zeta 1, KF 0.8 of the sampled bound at 20 us,
    approaching at 2 mm/s as tests/test_impact.py does. The force rings at 1.1-2 N RMS per
    block for seconds, above the 1.1 N threshold, decaying as the sampled loop's slowest
    eigenvalue says (x0.78 a second; the detector's block amplitudes within 3 %, measured
    1.2 %: the ratio of the block RMS of a decaying sinusoid is its decay): ok (its block
    amplitudes fall in every block: the trend rule, before and after the envelope fit)."""
    from .test_impact import approach

    imp = fi.Impedance(20.0, 2.0 * 20.0 * 20.0, 20.0 * 20.0**2)
    ke, period = 7.5e7, 2e-5
    kf = 0.8 * kf_max_discrete(imp, imp, ke, period, period)
    rho = discrete_loop(imp, imp, kf, ke, period, period).spectral_radius()
    per_s = rho ** (1.0 / period)
    assert 0.7 < per_s < 0.85
    xd, tc, *_ = approach(0.002, n=11)
    c = fi.ForceImpedanceController(period, imp, KF=kf)
    with warnings.catch_warnings():
        warnings.simplefilter("error", fi.UnstableContactWarning)
        r = fi.simulate_1dof(c, fi.ElasticSurface(ke), xd, fd=2.0, duration=tc + 3.0,
                             rates=fi.Rates(period, period, period), inner_loop=IDEAL)  # fmt: skip
    assert r.contact_status.ok
    start, amp = cs.oscillation_amplitudes(r.t, r.fe)
    # from 1 s after contact (the faster modes gone: the block-to-block ratio settles at
    # 0.94 from 0.91) to 2 s, when the oscillation stops (measured: 1.34 N, then 0.2 N)
    ring = (start > tc + 1.0) & (start < tc + 2.0)
    assert np.all(amp[ring] > 1.1)  # above the threshold (5 % of 2 N + 1 N) throughout
    fit = np.exp(np.polyfit(start[ring], np.log(amp[ring]), 1)[0])
    assert fit == pytest.approx(per_s, rel=0.03)


# -- contact lost -----------------------------------------------------------------------
def test_contact_lost_on_synthetic_forces():
    t = np.arange(0.0, 4.0, 1e-3)
    fd = np.full(t.size, 100.0)
    inside = np.full(t.size, 1e-3)  # the reference 1 mm inside the surface throughout
    off = np.where(t < 1.0, 50.0, 0.0)  # in contact, then off to the end
    s = cs.contact_status(t, off, fd, inside)
    assert s.status == "lost" and s.onset_s == pytest.approx(1.0, abs=2e-3)
    assert s.contact_share == 0.0 and not s.ok
    assert "contact lost" in s.describe()
    # the same force, planned: the reference withdrawn at 1 s; fd set to zero at 1 s
    assert cs.contact_status(t, off, fd, np.where(t < 1.0, 1e-3, -1e-3)).ok
    assert cs.contact_status(t, off, np.where(t < 1.0, 100.0, 0.0), inside).ok
    # no planned penetration given, or no force limit (inf: the reference alone decides)
    assert cs.contact_status(t, off, fd).ok
    assert cs.contact_status(t, off, np.full(t.size, np.inf), inside).status == "lost"
    # the reference withdrawing from 30 mm inside at 10 mm/s, the tool lifted off with it
    # at 1 s while the reference is still 20 mm inside (press_10mm_s): planned
    withdraw = np.where(t < 0.0, 0.0, 0.03 - 0.01 * t)
    assert cs.contact_status(t, off, fd, withdraw).ok
    # the same with the reference holding still for 2 s after the lift-off: lost
    hold = np.where(t < 3.0, 0.02, 0.05 - 0.01 * t)
    assert cs.contact_status(t, off, fd, hold).status == "lost"
    # off for 1.5 s, then the tool lands again by itself (a force loop unwinding): a return
    back = np.where((t >= 1.0) & (t < 2.5), 0.0, 50.0)
    assert cs.contact_status(t, back, fd, inside).ok
    # fd to zero at 1 s (the force decays after it), back to 100 N at 2 s while the tool
    # is still away: the loss was planned, and the way back is not a loss
    slow = np.where(t < 1.0, 50.0, np.where(t < 3.0, 50.0 * np.exp(-(t - 1.0) / 0.02), 50.0))
    assert cs.contact_status(t, slow, np.where((t >= 1.0) & (t < 2.0), 0.0, 100.0), inside).ok
    # a tool that bounces off and touches the surface for 5 ms every 0.3 s: still lost
    touches = off + np.where((t > 1.0) & ((t - 1.0) % 0.3 < 5e-3), 300.0, 0.0)
    s = cs.contact_status(t, touches, fd, inside)
    assert s.status == "lost" and s.contact_share == pytest.approx(5.0 / 300.0, rel=0.2)
    # its amplitude is the blocks' (RMS about their line), as for every status: 0.3 s
    # apart, a 5 ms pulse of 300 N is about 300 sqrt(5 / 250) = 42 N RMS in a 0.25 s block
    assert 30.0 < s.amplitude_N < 50.0
    # off for less than LOST_S before the record ends: not judged
    short = t < 1.9
    assert cs.contact_status(t[short], off[short], fd[short], inside[short]).ok
    # never in contact (the surface farther than planned): nothing was lost
    assert cs.contact_status(t, np.zeros(t.size), fd, inside).ok
    with pytest.raises(ParameterError, match=r"depth must have one value per sample of t"):
        cs.contact_status(t, off, fd, inside[:-1])


def test_a_gain_that_throws_the_tool_off_the_surface_is_lost(tmp_path, capsys):
    """The 1-dof demo with KF = 1e6 1/s (the sampled bound is 52 1/s): the first press
    throws the tool off; it touches the surface for about 5 ms every 0.25-0.3 s while the
    reference is 0.3-3 mm inside it and fd = 100 N, until the planned retraction. The
    detector said ok (too few swings a block for chatter); now lost, exit status 3. The
    demo at its own KF (40 1/s) withdraws at 4-5 s with fd = 100 N and is ok."""
    from forceimpedance.studies.tasks import approach_contact_retract

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fi.StabilityWarning)
        r = approach_contact_retract(KF=1e6)
    s = r.contact_status
    assert s.status == "lost", s.describe()
    assert 2.0 < s.onset_s < 2.5 and s.duration_s > 1.5  # lost at 2.2 s, to the retraction
    assert s.contact_share < 0.05  # measured 2.1 %
    assert approach_contact_retract().contact_status.ok
    rc = main(["demo", "--KF", "1e6", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert rc == 3
    assert "contact status:             lost" in captured.out
    assert "fic: warning: the run: contact lost" in captured.err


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
    # the chatter's peak is chaotic: 4946, 5092 and 5342 N at Ke = 1e8 and one ulp either
    # side; what holds is that it is tens of times the 100 N limit
    peak = float(re.search(r"peak contact force:\s+([0-9.]+) N", captured.out).group(1))
    assert peak > 10.0 * 100.0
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
    force chattering at 54 and 228 N RMS); every other case is ok, with the planned
    penetration given, so contact lost is judged too: the planned retractions (fd > 0
    throughout), edge_gap's surface dropping away for 1.5 s and surface_5mm_far's contact
    that never comes are not losses. The 1e7 N/m cases at fd = 5 and 500 N and the pad on
    1e7 N/m steel are predicted too; the detector misses one of them: at fd = 5 N on 1e7 N/m
    the paper's law bounces on the part (off it 70 % of each 0.25 s block, peaks of 27 N, for
    1.5 s until the withdrawal) and is judged ok (asserted as the known miss, so that a fix
    shows here)."""
    rates = fi.Rates(1e-4, 1e-3, 2e-3)
    flagged, predicted = set(), set()
    for case in compare.load_suite("contact"):
        if case.plant != "1dof":
            continue
        t, fe, fd, _, xd, _, surface = compare.run_1dof_case(case, "force_impedance")
        if not cs.contact_status(t, fe, fd, xd - surface).ok:
            flagged.add(case.name)
        ke = float(case.data["stiffness"])
        if kf_max_discrete(IMP, IMP, ke, rates.controller_dt, rates.inner_dt, IDEAL) <= 40.0:
            predicted.add(case.name)
    assert predicted == {"stiffness_1e7", "stiffness_1e8", "stiffness_1e7_fd5",
                         "stiffness_1e7_fd500", "pad_on_steel"}  # fmt: skip
    missed = {"stiffness_1e7_fd5"}  # the bouncing chatter at fd = 5 N, judged ok
    assert flagged == predicted - missed


@pytest.mark.slow  # 3.6 s of RCID runs; the judgement itself: the tests above
def test_the_rcid_suite_cases_are_flagged_where_the_axis_model_predicts():
    """The RCID cases with the paper's gains: flagged exactly where the RCID axis model has
    no stable KF at 40 1/s at the real rates (rcid_stiffness_2e7: inside the band 1.33e7 ..
    2.15e7 N/m where no KF is stable at the 1 kHz inner loop, docs/stability.md)."""
    flagged, predicted = set(), set()
    for case in compare.load_suite("contact"):
        if case.plant == "rcid" and case.name != "rcid_case1":  # case 1: the paper test
            try:
                t, fe, fd, _, xd, _, surface = compare.run_rcid_case(case, "force_impedance")
            except SimulationError:  # the unstable case's growth may reach a leg's stroke
                flagged.add(case.name)  # (one ulp of Ke does): stopped, flagged as well
            else:
                if not cs.contact_status(t, fe, fd, xd - surface).ok:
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
    past = dataclasses.replace(run, law=run.law.with_options(KF=1.01 * direct))
    with pytest.warns(fi.StabilityWarning, match=r"on axis 2 \(z\) is at or beyond the "
                                                 r"sampled-loop bound .*RCID axis model"):
        assert not check_rcid(past)  # fmt: skip
    with pytest.raises(fi.StabilityError, match="refused: strict"):
        check_rcid(past, strict=True)
    # only the normal axis: a tangential KF far past any bound is not the surface's to judge
    tangential = dataclasses.replace(
        run, law=run.law.with_options(KF=(1e3, 1e3, 0.5 * direct, 40.0, 40.0, 40.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_rcid(tangential)


def test_demo_strict_refuses_before_writing(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--Ke", "1e7", "--strict", "--out", str(out)]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: KF=40 1/s on axis 0 is at or beyond")
    assert not out.exists()

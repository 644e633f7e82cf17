"""The largest approach speed under a hard force limit (studies/peak_force.py): the boundary
where it is claimed (under the limit at the speed, over it 20 % faster), checked also on
stiffnesses the search never ran, the soft end's peak against the ramp error of eq. 8, and
the inputs it refuses. The runs are noise-free (exact force), so the numbers are
deterministic; the tolerances below are analysis against simulation."""

import re

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.errors import ParameterError, StabilityError
from forceimpedance.studies.peak_force import (
    FASTER,
    approach_reference,
    max_approach_speed,
)

F_MAX, FD, KF = 30.0, 20.0, 20.0  # N, N, 1/s (the paper's 40 1/s is unstable at 5e6 N/m)
RANGE = (1e5, 5e6)  # N/m


@pytest.fixture(scope="module")
def limit():
    return max_approach_speed(F_MAX, FD, RANGE, KF=KF, n=3)


def _peak(speed, ke, depth, phase=0.0):
    """The largest force [N] of the approach, its start shifted back by ``phase`` of a
    controller period (2 ms)."""
    imp = fi.paper_impedance(1)
    ctrl = fi.ForceImpedanceController(2e-3, imp, KF=KF)
    lag = float(imp.B[0]) * speed / float(imp.K[0])
    xd, duration = approach_reference(speed, depth, lag + phase * speed * 2e-3)
    r = fi.simulate_1dof(ctrl, fi.ElasticSurface(ke), xd, fd=FD, duration=duration,
                         inner_loop=fi.InnerLoop("ideal"))  # fmt: skip
    return float(r.fe.max())


def test_the_boundary_is_where_it_is_claimed(limit):
    """Under the limit at the speed on the check's 5 stiffnesses, over it 20 % faster on one
    (the stiffest: the impact grows with sqrt(Ke)); measured 0.49 mm/s, 29.94 N at 5e6 N/m
    and 31.9 N 20 % faster."""
    assert limit.checked
    assert 1e-4 < limit.speed < limit.ramp_bound
    assert np.all(limit.peaks <= F_MAX) and limit.peaks_faster.max() > F_MAX
    assert limit.ke_worst == RANGE[1]


def test_stiffnesses_the_search_never_ran_stay_under_the_limit(limit):
    rng = np.random.default_rng(7)
    for ke in np.exp(rng.uniform(np.log(RANGE[0]), np.log(RANGE[1]), 3)):
        assert _peak(limit.speed, ke, limit.depth) <= F_MAX, ke


def test_sampling_phases_between_the_check_s_stay_under_the_limit(limit):
    """The check runs PHASES = 4 phases of the reference against the controller's samples
    (the stop's peak on a stiff part moves with its phase); the phases halfway between
    them stay under the limit too (before the check ran phases, the search's own phase was
    its best case: 29.90 N against 30.36 N at the worst of 8, on the gallery's task)."""
    from forceimpedance.studies.peak_force import PHASES

    peaks = [_peak(limit.speed, RANGE[1], limit.depth, (k + 0.5) / PHASES)
             for k in range(PHASES)]  # fmt: skip
    assert max(peaks) <= F_MAX, peaks


def test_the_soft_end_is_the_ramp_error_of_the_limited_integrator(limit):
    """While the reference presses in at v, the integrator of eq. 8 follows it when
    (KF / Kf) (fd - fe) = -v: the force settles at fd + Kf v / KF (24.42 N at 0.49 mm/s),
    which on the soft end of the range is the whole peak (no impact to speak of); measured
    within 6e-5 of it at 1e5 N/m, 1e-8 above."""
    ramp = FD + 1.8e5 * limit.speed / KF
    assert limit.peaks[0] == pytest.approx(ramp, rel=1e-3)
    # and so the bound the ramp error alone sets is the speed at which it reaches f_max
    assert limit.ramp_bound == pytest.approx(KF * (F_MAX - FD) / 1.8e5)


def test_faster_is_the_documented_factor(limit):
    from forceimpedance.studies.peak_force import PHASES

    assert FASTER == 1.2
    worst = max(_peak(FASTER * limit.speed, RANGE[1], limit.depth, k / PHASES)
                for k in range(PHASES))  # fmt: skip
    assert worst == pytest.approx(limit.peaks_faster[-1], rel=1e-12)


@pytest.mark.parametrize("kw, message", [
    ({"f_max": 20.0}, r"f_max \(20 N\) must be > fd \(20 N\)"),
    ({"f_max": -1.0}, "f_max must be > 0"),
    ({"stiffness": (1e6, 1e5)}, r"ke_max \(100000\) must be >= ke_min"),
    ({"n": 1}, "n must be in 2..50"),
])  # fmt: skip
def test_bad_input_is_refused_naming_the_parameter(kw, message):
    args = {"f_max": F_MAX, "fd": FD, "stiffness": RANGE, "KF": KF, **kw}
    with pytest.raises(ParameterError, match=message):
        max_approach_speed(**args)


def test_an_unstable_gain_is_refused_before_any_run():
    with pytest.raises(StabilityError, match="sampled-loop bound"):
        max_approach_speed(F_MAX, FD, RANGE, KF=40.0)


def test_fic_design_answers_a_hard_limit(capsys):
    """`fic design --max-force`: the approach speed for the design it prints (here the KF
    design for the given dynamics), the same as the library's for that KF."""
    import json

    from forceimpedance.cli import main

    args = ["design", "--ke-min", "1e5", "--ke-max", "5e6", "--points", "3", "--kf-only",
            "--max-force", "30", "--fd", "20", "--json"]  # fmt: skip
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    a = out["approach"]
    assert a["design"] == "given"  # --kf-only: the given dynamics with the KF design
    assert a["checked"] and a["peak_N"] <= 30.0 < a["peak_faster_N"]
    lib = max_approach_speed(F_MAX, FD, RANGE, KF=out["KF"], rates=fi.Rates(1e-4, 1e-3, 2e-3))
    assert a["speed_m_s"] == lib.speed


def test_fic_design_s_hard_limit_is_for_the_design_it_ends_on(capsys):
    """Without free-space options fic design sizes them and designs on them: --max-force's
    speed is that whole design's (the one its "the whole design" line gives)."""
    import json

    from forceimpedance.cli import main

    args = ["design", "--ke-min", "1e6", "--ke-max", "2e6", "--points", "3",
            "--max-force", "150", "--fd", "100", "--json"]  # fmt: skip
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    a, fs = out["approach"], out["free_space"]
    assert a["design"] == "sized" and a["checked"]
    # the search ran on the sized design's Kf and KF: its ramp bound KF (f_max - fd) / Kf
    sized = fs["proposal"]
    assert a["ramp_bound_m_s"] == pytest.approx(
        sized["KF"] * (150.0 - 100.0) / sized["contact"]["Kf"], rel=1e-12)  # fmt: skip
    assert sized["contact"]["Kf"] != 1.8e5  # not the paper's (given-dynamics) Kf


@pytest.mark.parametrize("extra, message", [
    (["--max-force", "30", "--fd", "30"], r"--fd \(30 N\) must be < --max-force \(30 N\)"),
    (["--fd", "20"], "--fd applies with --max-force"),
    (["--max-force", "30", "--model", "rcid", "--plant", "rcid"],
     "--max-force simulates the 1-dof plant"),
    (["--max-force", "-3"], "--max-force must be > 0"),
])  # fmt: skip
def test_fic_design_refuses_a_bad_hard_limit(extra, message, capsys):
    from forceimpedance.cli import main

    assert main(["design", "--kf-only", "--points", "3", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(message, err[0]), err


def test_a_run_over_the_hard_limit_says_so_and_exits_4(tmp_path, capsys):
    """`fic demo --max-force`: the demo's deep press peaks at 123.4 N (fd = 100 N: the cap is
    a steady-state cap); under a 200 N limit the run is ok and says its largest force, over
    a 110 N one it says when and how much (one line) and exits 4, its files written."""
    from forceimpedance.cli import main

    assert main(["demo", "--out", str(tmp_path / "a"), "--max-force", "200"]) == 0
    assert "under --max-force 200 N" in capsys.readouterr().out
    assert main(["demo", "--out", str(tmp_path / "b"), "--max-force", "110"]) == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.match(
        r"fic: error: the contact force reached 12\d\.\d N at t = 2\.\d+ s, over --max-force "
        r"110 N \(exit status 4\)", err[0]), err  # fmt: skip
    assert (tmp_path / "b" / "demo.csv").exists()


@pytest.fixture(scope="module")
def guarded(limit):
    from forceimpedance.studies.peak_force import guarded_approach

    return guarded_approach(limit, 20e-3, (0.0, 3e-3), KF=KF)


def test_a_guarded_approach_keeps_the_limit_and_saves_time(limit, guarded):
    """Fast (20 mm/s) where the surface cannot be, at the guaranteed speed from where it
    may be (0 to 3 mm): under the limit on every stiffness with the surface at either end
    of the band and every sampling phase, where the same law at a constant 20 mm/s hits
    hard (hundreds of N; issue 25: 474 N at 10 mm/s on aluminium); it meets the farthest
    surface sooner than a constant approach at the guaranteed speed from the same start."""
    assert guarded.holds and guarded.peaks.max() <= F_MAX
    assert guarded.peaks_fast.max() > 10.0 * F_MAX
    assert guarded.contact_time < 0.5 * guarded.contact_time_slow
    # the guard: the tool runs RUN_UP at the slow speed before the nearest surface,
    # after catching up the free-space lag Bx fast / Kx it had at speed
    from forceimpedance.studies.peak_force import RUN_UP

    lag_fast = 1.2e4 * 20e-3 / 1.8e5
    assert guarded.guard == pytest.approx(0.0 - limit.speed * RUN_UP - lag_fast, rel=1e-12)


def test_the_guarded_reference_runs_its_speeds(guarded):
    xd, duration = guarded.reference()
    t = np.linspace(0.0, duration, 200001)
    x, speed, _ = xd.sample(t)
    assert x[0] == pytest.approx(guarded.start) and x[-1] == pytest.approx(
        guarded.far + guarded.limit.depth)  # fmt: skip
    assert speed.max() == pytest.approx(guarded.fast, rel=1e-9)
    assert speed[x >= guarded.guard].max() == pytest.approx(guarded.slow, rel=1e-9)
    assert speed.min() >= 0.0  # never backs off


@pytest.mark.parametrize("kw, message", [
    ({"fast": 1e-5}, "fast must be >= limit.speed"),
    ({"band": (3e-3, 0.0)}, "band must be finite"),
    ({"fast": -1.0}, "fast must be > 0"),
])  # fmt: skip
def test_a_bad_guarded_approach_is_refused(limit, kw, message):
    from forceimpedance.studies.peak_force import guarded_approach

    args = {"fast": 20e-3, "band": (0.0, 3e-3), "KF": KF, **kw}
    with pytest.raises(ParameterError, match=message):
        guarded_approach(limit, **args)


def test_a_force_limit_too_large_to_search_is_refused_naming_fd():
    # the approach's end 2 fd (1/Kx + 1/ke_min) past the surface, run at the search's
    # slowest speed: over the simulator's budget (it used to fail inside the reference)
    for f_max in (1e6, 1e308):
        with pytest.raises(ParameterError, match=r"fd \(.* N\) puts the approach's end"):
            max_approach_speed(f_max, f_max / 1.5, RANGE, KF=KF)


def test_a_guarded_band_too_deep_to_simulate_is_refused_naming_band(limit):
    from forceimpedance.studies.peak_force import guarded_approach

    with pytest.raises(ParameterError, match=r"band \(0\.0, 1000\.0\) m is 1e\+06 mm deep"):
        guarded_approach(limit, 20e-3, (0.0, 1e3), KF=KF)

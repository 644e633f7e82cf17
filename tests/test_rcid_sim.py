"""The RCID simulation: the paper's cases against the acceptance figures, robustness to Ke,
plant-step convergence, inner-loop bandwidth, determinism, and one controller code path."""

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.sim.rcid import AXES, simulate_rcid
from forceimpedance.studies import acceptance, scenario
from forceimpedance.studies.bandwidth import measure_inner_loop
from forceimpedance.studies.metrics import scenario_metrics


def run_only(name, *overrides):
    sc = scenario.load(name)
    if overrides:
        sc = sc.with_overrides(list(overrides))
    run = sc.build()
    return simulate_rcid(run), run, sc


def run_metrics(name, *overrides):
    res, run, sc = run_only(name, *overrides)
    return res, run, scenario_metrics(res, run, sc.data["metrics"])


@pytest.fixture
def case1(rcid_run):
    return rcid_run("case1")


@pytest.fixture
def case2(rcid_run):
    return rcid_run("case2")


def test_case1_acceptance(case1):
    """The paper's lines (studies/acceptance.py). Measured over 6 other noise seeds and one
    ulp of Ke (SPREAD below): the hump's 107.5 N moves by 1.1 N (7.5 N to the 115 N line),
    the flat error's 0.34 % by 0.27 % (5 % line). The tracking error after contact, 0.034 mm,
    moves by 0.0086 mm: every run measured meets the 0.05 mm line (at most 0.042 mm), but with
    less than 3 spreads to spare, so the test holds it to 0.034 + 3 x 0.009 = 0.061 mm and the
    report (fic reproduce) judges the 0.05 mm line."""
    res, run, m = case1
    fd = m["force_limit_N"]
    assert fd == 100.0
    assert not acceptance.failed("case1", m, only=("hump_force_max_N", "flat_force_error_pct"))
    assert m["free_space_error_after_mm"] < 0.061
    assert m["hump_force_max_N"] > 0.9 * fd  # ... and the hump did push to the limit
    # flat parts: the impedance prediction Kd Ke/(Kd+Ke) * 0.3 mm = 49.54 N within 5 %
    assert m["impedance_prediction_N"] == pytest.approx(49.541, rel=1e-4)
    assert np.all(res.u_push_z <= 0.0) and res.u_push_z.min() < -1e-4  # the limit acted


def test_acceptance_lines_fail_where_they_should():
    good = {"hump_force_max_N": 114.9, "force_limit_N": 100.0, "flat_force_error_pct": 4.9,
            "free_space_error_after_mm": 0.049}  # fmt: skip
    assert acceptance.failed("case1", good) == []
    bad = {**good, "hump_force_max_N": 115.1, "free_space_error_after_mm": 0.05}
    lines = acceptance.failed("case1", bad)
    assert len(lines) == 2 and lines[0].startswith("hump force <= 1.15 fd")
    assert "bound 0.05" in lines[1]  # strict: the bound itself fails


def test_case2_acceptance(case2):
    # RMS error 1.72 % moving by 0.055 % (5 % line); excess beyond xd 0.015 mm moving by
    # 0.0071 mm (0.1 mm line): both lines clear 3 spreads
    res, run, m = case2
    assert not acceptance.failed("case2", m)
    assert m["mean_desired_force_N"] > 50.0


@pytest.mark.parametrize("Ke, step", [(2e5, 1e-3), (1e7, 2.5e-4)])
def test_force_cap_holds_for_other_stiffnesses(Ke, step):
    _, _, m = run_metrics("case1", f"surface.stiffness={Ke}", f"rates.plant_dt={step}")
    assert not acceptance.failed("case1", m, only=("hump_force_max_N", "flat_force_error_pct"))


@pytest.mark.xfail(
    strict=True,
    reason="at the paper's rates the RCID's 1 kHz inner loop is unstable in contact for Ke in "
    "1.33e7..2.15e7 N/m whatever the controller's gains (the platform's bare contact mode "
    "sqrt(Ke/m), m = 2.18 kg, just below the inner loop's Nyquist frequency; RCID axis "
    "model, docs/stability.md); the cap is lost into a limit cycle. A 2 kHz inner loop holds "
    "it (test_rcid_stability.py::test_designed_rcid_keeps_the_cap_at_2e7)",
)
def test_force_cap_at_2e7():
    _, _, m = run_metrics("case1", "surface.stiffness=2e7", "rates.plant_dt=2.5e-4")
    assert not acceptance.failed("case1", m, only=("hump_force_max_N",))


# Two steps agree when a metric changes by < 1 %, by less than the transducers resolve
# twice over (1 um for positions: leg sensors 0.5 um; 0.1 N for forces: F/T 0.05 N), or by
# less than 3x what the metric moves anyway: SPREAD is its largest change over 6 other noise
# seeds and one ulp of Ke up and down (tests/spread.py, from seed 1; re-measured by
# tests/test_tolerances.py, slow); halving the step moved none by more than 0.25 N or
# 3 um. The DAC's dead band makes peaks
# path-dependent: case 2's largest excess beyond xd ranged 0.0076 .. 0.0177 mm.
FLOOR = {"mm": 1e-3, "N": 0.1, "pct": 0.1}
SPREAD = {  # rounded up
    "case1": {"flat_force_N": 0.27, "flat_force_before_N": 0.22, "flat_force_after_N": 0.48,
              "flat_force_error_pct": 0.27, "hump_force_max_N": 1.1,
              "impact_force_peak_N": 1.9, "position_error_max_mm": 5.1e-4,
              "free_space_error_after_mm": 0.009},
    "case2": {"force_rms_error_N": 0.043, "force_rms_error_pct": 0.055,
              "force_error_max_N": 1.1, "position_excess_max_mm": 0.0071,
              "position_excess_any_max_mm": 0.0071, "impact_force_peak_N": 1.8,
              "free_space_error_after_mm": 0.014},
}  # fmt: skip


def _floor(key):
    for suffix, value in FLOOR.items():
        if key.endswith(suffix):
            return value
    return 0.0


def half_step_tolerance(name, key, value):
    """The largest change of metric ``key`` (value ``value``) of scenario ``name`` that
    halving the plant step may make."""
    return max(0.01 * abs(value), _floor(key), 3.0 * SPREAD[name].get(key, 0.0))


def test_inner_loop_bandwidth_is_400_rad_s():
    """The paper's 400 rad/s within 15 % on the translations (measured 406, 410, 400; five
    multisine and noise seeds give 392 .. 417, a spread of 11 rad/s on x, 9 on y, 8 on z:
    the tolerance is 3x the largest axis's 16 rad/s), the cross-coupling below 0.12 (it is
    the sensor noise's floor: 0.046 at most on seed 1, 0.023 spread over seeds; the six
    axes against docs/rcid.md's table: test_cli.py)."""
    resp = measure_inner_loop(scenario.load("case1").build(), axes=range(3))
    for ax in range(3):
        assert resp.bandwidth_rad_s[ax] == pytest.approx(400.0, rel=0.15), AXES[ax]
        assert resp.coupling[ax] < 0.12
    assert np.all(np.isnan(resp.bandwidth_rad_s[3:]))  # the axes not asked for


def test_same_seed_same_bits_other_seed_other_noise(rcid_run):
    a, _, _ = rcid_run("case2", "duration=6.0", metrics=False)  # shared with other tests
    b, _, _ = run_only("case2", "duration=6.0")  # a fresh run
    c, _, _ = run_only("case2", "duration=6.0", "seed=99")
    for name in a.names:
        np.testing.assert_array_equal(a.signals[name], b.signals[name])
    assert not np.array_equal(a.fe_meas_z, c.fe_meas_z)


def test_rcid_runs_the_controller_kernel_itself(rcid_run):
    """Replaying the recorded measurements through ForceImpedanceController.step gives the
    recorded acceleration references bit for bit: one control law, two callers."""
    res, run, _ = rcid_run("case2", "duration=6.0", metrics=False)
    ctrl = fi.ForceImpedanceController(run.rates.controller_dt, run.free, run.contact,
                                       **dict(run.law.options))  # fmt: skip
    every = run.rates.inner_per_controller
    tc = res.t[::every]
    xd = np.zeros((tc.size, 6))
    vd = np.zeros((tc.size, 6))
    ad = np.zeros((tc.size, 6))
    xd[:, 0], vd[:, 0], ad[:, 0] = run.task.x.sample(tc)
    xd[:, 2], vd[:, 2], ad[:, 2] = run.task.z.sample(tc)
    fd = np.array([run.task.fd_tangential] * 2 + [0.0] + [run.task.fd_torque] * 3)
    for k, i in enumerate(range(0, res.t.size, every)):
        # the controller at tick i saw the observer output and the force of that tick
        xh = np.array([res.signals[f"xhat_{a}"][i] for a in AXES])
        vh = np.array([res.signals[f"vhat_{a}"][i] for a in AXES])
        fe = np.array([res.signals[f"fe_meas_{a}"][i] for a in AXES])
        fd[2] = run.task.fd.sample(tc[k])[0][0]
        out = ctrl.step(xh, vh, fe, xd[k], vd[k], ad[k], fd)
        got = np.array([res.signals[f"acc_ref_{a}"][i] for a in AXES])
        np.testing.assert_array_equal(out.acc_ref, got)


def test_run_stops_with_a_clear_error_when_a_leg_leaves_its_stroke():
    with pytest.raises(fi.SimulationError, match=r"t=\d+\.\d+ s: a leg left its stroke"):
        run_only("case1", "duration=4.0", "surface.z0=1.0", "task.z=[-0.005, 0.03, 0.03, -0.005]")


def test_too_coarse_a_plant_step_for_a_stiff_surface_is_refused():
    with pytest.raises(fi.ParameterError, match=r"rates.plant_dt \(0.001 s\) is too coarse for "
                       r"surface.stiffness \(2e\+07 N/m\)"):  # fmt: skip
        run_only("case1", "surface.stiffness=2e7")


def test_scenario_registry_and_overrides():
    assert {"case1", "case2"} <= set(scenario.registry())
    sc = scenario.load("case1").with_overrides(["surface.stiffness=2e5", "seed=3"])
    run = sc.build()
    assert run.surface.stiffness == 2e5 and run.seed == 3


@pytest.mark.parametrize(
    "override, message",
    [
        ("surface.stifness=1", "unknown key 'stifness' in --set surface.stifness; allowed in"),
        ("surfac.stiffness=1", "unknown section 'surfac'"),
        ("surface.stiffness=-1", "surface.stiffness must be > 0, got -1.0"),
        ("rates.plant_dt=3e-4", "inner_dt (0.001 s) must be a whole multiple of plant_dt"),
        ("gains.KF=0", "KF must be > 0 (on at least one axis; 0 on an axis: no force loop "
                       "there), got 0.0"),
        ("seed=-1", "seed must be an integer >= 0, got -1"),
        ("noequals", "--set expects key=value"),
    ],
)
def test_bad_overrides(override, message):
    with pytest.raises(fi.ParameterError) as info:
        scenario.load("case1").with_overrides([override])
    assert message in str(info.value)


def test_unknown_key_in_a_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\n[surface]\nstiffness = 2e6\nhardness = 3\n')
    with pytest.raises(fi.ParameterError, match=r"unknown key 'hardness' in \[surface\]"):
        scenario.load(str(path))


def test_inject_must_cover_every_controller_step():
    # the compiled loop reads one row per controller step: a short array would be read past
    # its end
    run = scenario.load("case1").with_overrides(["duration=0.1"]).build()
    with pytest.raises(fi.ParameterError, match=r"inject must be 50 x 6 finite values"):
        simulate_rcid(run, inject=np.zeros((3, 6)))
    with pytest.raises(fi.ParameterError, match=r"inject must be 50 x 6"):
        simulate_rcid(run, inject=np.full((50, 6), np.nan))

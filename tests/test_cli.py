"""The command line: stability figures, the demo's files, the reproduction, design, runs,
the stability report, the benchmark figures and the inner-loop measurement."""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.cli import main

from .conftest import TINY_SUITE
from .test_analysis import largest_stable_kf

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_stability_json_paper_values(capsys):
    assert main(["stability", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    cont = out["continuous"]
    assert cont["kf_max"] == pytest.approx(65.4)
    assert cont["kf_bound_ke_independent"] == pytest.approx(60.0)
    assert cont["stable"] is True
    # the verdict is the sampled loop's (500 Hz / 1 kHz): lower than eq. 16, still above 40
    assert out["stable"] is True and out["verdict"] == "stable"
    assert 40.0 < out["kf_max"] == out["sampled"]["kf_max"] < cont["kf_max"]
    poles = np.array([p["re"] + 1j * p["im"] for p in cont["poles"]])
    # the eq. 15 cubic 200 s^3 + 1.2e4 s^2 + 2.18e6 s + 8e7 has exactly these roots
    np.testing.assert_allclose(
        np.sort_complex(poles), np.sort_complex(np.roots([200, 1.2e4, 2.18e6, 8e7])), rtol=1e-9
    )


def test_stability_general_case_and_inner_loop(capsys):
    assert (
        main(
            [
                "stability",
                "--json",
                "--Kx",
                "4e5",
                "--Bx",
                "2e4",
                "--inner-loop",
                "second_order",
                "--KF",
                "5",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["equal_dynamics"] is False and out["continuous"]["kf_bound_eq16"] is None
    # Written out here: with s^2 X = Gaa(s) Ar, Gaa = N/D = w^2/(s^2 + 2 z w s + w^2) (400
    # rad/s, z = 1/sqrt(2), the CLI's defaults) and the law of eq. 7 (u through Kx only),
    # the characteristic polynomial times Mx B(s) Kf s is
    #   Mx Kf s^3 D B + N [Mx Kf Ke s^3 + Kf s (Bx s + Kx)(Ke + B)] + KF N Kx Ke B
    # (with N = D = 1 it is eq. 14's QX); its largest stable KF by numpy's roots: 15.07 1/s
    mx, bx, kx, mf, bf, kf, ke = 200.0, 2e4, 4e5, 200.0, 1.2e4, 1.8e5, 2e6
    w, z = 400.0, 2.0**-0.5
    n, d, b, s3 = [w * w], [1.0, 2.0 * z * w, w * w], [mf, bf, kf], [1.0, 0.0, 0.0, 0.0]
    p0 = np.polyadd(
        mx * kf * np.polymul(s3, np.polymul(d, b)),
        np.polymul(n, np.polyadd(mx * kf * ke * np.asarray(s3),
                                 kf * np.polymul([1.0, 0.0], np.polymul([bx, kx],
                                                                      np.polyadd([ke], b))))),
    )  # fmt: skip
    p1 = np.polymul(n, kx * ke * np.asarray(b))
    assert out["continuous"]["kf_max"] == pytest.approx(largest_stable_kf(p0, p1), rel=1e-6)
    assert out["continuous"]["stable"] is True  # KF = 5 < 15.07
    # sampled at 500 Hz with a 1 kHz inner loop the bound falls to ~6.2 1/s, still above 5
    assert out["stable"] is True and 5.0 < out["kf_max"] < out["continuous"]["kf_max"]


def test_stability_text_reports_instability(capsys):
    assert main(["stability", "--KF", "70"]) == 3  # beyond both bounds: exit status 3
    text = capsys.readouterr().out
    assert "KF bound (largest stable KF): 65.4 1/s" in text  # the continuous one, beside
    assert "verdict: UNSTABLE at the real rates" in text


def test_demo_writes_plot_and_csv(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert (tmp_path / "demo.png").stat().st_size > 10_000
    data = np.genfromtxt(tmp_path / "demo.csv", delimiter=",", names=True)
    assert len(data) == 6000  # 6 s at 1 kHz
    fe = data["fe_N"]
    t = data["t_s"]
    # shallow dwell: impedance force Ks * 0.3 mm; deep dwell: capped at fd = 100 N
    ks = 1.8e5 * 2e6 / 2.18e6
    assert fe[(t > 1.7) & (t < 2.0)].mean() == pytest.approx(ks * 0.3e-3, rel=5e-3)
    assert fe[(t > 3.7) & (t < 4.0)].mean() == pytest.approx(100.0, rel=5e-3)
    assert "limit fd = 100 N" in text


def test_demo_warns_when_beyond_the_inner_loop_bound(tmp_path, capsys):
    # a 400 rad/s second-order inner loop sampled at 1 ms: the sampled loop's bound is far
    # below the paper's KF = 40 1/s; the warning names it before the run, and the run's force
    # is then found bouncing (exit 3)
    from forceimpedance.analysis.discrete import kf_max_discrete

    bound = kf_max_discrete(fi.paper_impedance(1), fi.paper_impedance(1), 2e6, 2e-3, 1e-3,
                            fi.InnerLoop("second_order", 400.0))  # fmt: skip
    assert bound < 40.0
    assert main(["demo", "--out", str(tmp_path), "--inner-loop", "second_order"]) == 3
    err = capsys.readouterr().err
    assert (f"fic: warning: KF=40 1/s on axis 0 is at or beyond the sampled-loop bound "
            f"{bound:.4g} 1/s") in err  # fmt: skip
    assert "fic: warning: the run: contact chatter" in err


def test_scenarios_lists_the_paper_cases(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    names = [line.split()[0] for line in out.splitlines()]
    assert {"case1", "case2"} <= set(names) and names == sorted(names)


def test_reproduce_writes_fig6_and_metrics(tmp_path, capsys, rcid_run):
    """The main job end to end: the six panels, and metrics.json holding exactly the metrics
    of the registered cases (same seeds, same bits: the runs test_rcid_sim.py checks against
    the acceptance figures), with the acceptance table."""
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    for letter in "abcdef":
        assert (tmp_path / f"fig6{letter}.png").stat().st_size > 10_000
    m = json.loads((tmp_path / "metrics.json").read_text())
    for name in ("case1", "case2"):
        res, run, expected = rcid_run(name)
        assert m[name]["simulated_s"] == pytest.approx(run.task.duration)
        for key, value in expected.items():
            assert m[name][key] == value, (name, key)
    text = (tmp_path / "metrics.md").read_text()
    assert "| hump force <= 1.15 fd | pass |" in text
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert set(prov["scenarios"]) == {"case1", "case2"}
    assert prov["scenarios"]["case1"]["data"]["seed"] == rcid_run("case1")[1].seed


def test_run_with_override_and_bad_override(tmp_path, capsys):
    assert (
        main(
            [
                "run",
                "case2",
                "--set",
                "duration=6.0",
                "--set",
                "metrics.force_phase=[5.0, 6.0]",
                "--out",
                str(tmp_path),
                "--every",
                "10",
            ]
        )
        == 0
    )
    data = np.genfromtxt(tmp_path / "case2.csv", delimiter=",", names=True)
    assert len(data) == 600
    # provenance: the resolved scenario (with the overrides) rebuilds the run that was made
    prov = json.loads((tmp_path / "case2_provenance.json").read_text())
    assert prov["forceimpedance"] == fi.__version__ and prov["numpy"]
    resolved = prov["scenarios"]["case2"]
    assert resolved["data"]["duration"] == 6.0
    assert resolved["data"]["metrics"]["force_phase"] == [5.0, 6.0]
    from forceimpedance.studies.scenario import Scenario, load

    rebuilt = Scenario(resolved["data"], "provenance").build()
    direct = load("case2").with_overrides(["duration=6.0", "metrics.force_phase=[5.0, 6.0]"])
    expect = direct.build()
    same = ("task", "surface", "seed", "law", "device", "rates")
    assert all(getattr(rebuilt, f) == getattr(expect, f) for f in same)
    assert main(["run", "case2", "--set", "surface.hardness=1", "--out", str(tmp_path)]) == 2
    assert "unknown key 'hardness'" in capsys.readouterr().err


def test_design_json_and_maps(tmp_path, capsys):
    assert (
        main(
            [
                "design",
                "--json",
                "--ke-min",
                "1e5",
                "--ke-max",
                "2e6",
                "--points",
                "4",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    # worst case at the stiffest surface, KF = bound / 2, the bound from the z-domain model
    from forceimpedance.analysis.discrete import kf_max_discrete
    from forceimpedance.controllers.gains import paper_impedance

    imp = paper_impedance(1)
    assert out["ke_worst"] == pytest.approx(2e6)
    assert out["kf_max_worst"] == pytest.approx(kf_max_discrete(imp, imp, 2e6), rel=1e-6)
    assert out["KF"] == pytest.approx(out["kf_max_worst"] / 2.0)
    # the least damped pole at KF against the continuous eq. 15 cubic
    # Md s^3 + Bd s^2 + (Kd + Ke) s + KF Ke, by numpy's roots: the sampled loop departs from
    # it by O(w T) (cf. the bound's -1.1 w T in test_discrete.py). Measured: frequencies
    # within 2.5 %, damping ratios within 0.22 w T (0.126 against 0.170 at 2e6 N/m, w T = 0.2)
    assert len(out["range"]) == 4
    for r in out["range"]:
        roots = np.roots([200.0, 1.2e4, 1.8e5 + r["Ke"], out["KF"] * r["Ke"]])
        i = int(np.argmin(-roots.real / np.abs(roots)))
        w, zeta = abs(roots[i]), -roots[i].real / abs(roots[i])
        assert r["pole_rad_s"] == pytest.approx(w, rel=0.05)
        assert r["damping"] == pytest.approx(zeta, abs=0.3 * w * 2e-3)
    assert (tmp_path / "map_ke_kf.png").stat().st_size > 10_000
    assert (tmp_path / "map_ratio_kf.png").stat().st_size > 10_000
    # its provenance: the versions and the design it printed (the command is the process's
    # argv, pytest's here)
    record = json.loads((tmp_path / "design_provenance.json").read_text())
    assert record["forceimpedance"] == fi.__version__
    assert record["design"]["KF"] == out["KF"] and record["design"]["maps"] == out["maps"]


def test_design_rejects_an_inverted_range(capsys):
    assert main(["design", "--ke-min", "1e7", "--ke-max", "1e5"]) == 2
    assert "Ke_max (100000) must be >= Ke_min (1e+07)" in capsys.readouterr().err


@pytest.mark.slow  # 4 s: the whole page; its tables' parts are tested in test_discrete.py
def test_stability_report_regenerates_the_page(tmp_path, capsys):
    """`fic stability-report` writes the page and its figures, and the page is the committed
    docs/stability.md (a generated page: when the analysis changes, regenerate it)."""
    assert main(["stability-report", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "stability.md").read_text()
    assert "KF < Bf Kf Mx / (Kx Mf^2)" in text and "| ideal | 65.4 |" in text
    for name in ("kf_bound_vs_ke.png", "map_ke_kf.png", "map_ratio_kf.png"):
        assert (tmp_path / "figures" / name).stat().st_size > 10_000
    assert text == (DOCS / "stability.md").read_text()


def test_bench_quick_json(capsys):
    """`fic bench --quick --json`: one JSON object with every figure, finite and positive
    where it is a time or a rate, and consistent with each other (no thresholds on speed:
    the machine decides those)."""
    assert main(["bench", "--quick", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    numbers = (
        "controller_step_us_1axis",
        "controller_step_us_6axis",
        "controller_first_call_s",
        "period_budget_pct_6axis",
        "case1_simulated_s",
        "case1_wall_s_median",
        "case1_realtime_factor",
        "rcid_first_call_s",
        "realtime_goal_ratio",
    )
    assert set(out) == {*numbers, "compiled"}
    for key in numbers:
        assert isinstance(out[key], float) and math.isfinite(out[key]) and out[key] > 0.0, key
    from forceimpedance.kernels.jit import HAVE_NUMBA

    assert out["compiled"] is HAVE_NUMBA
    assert out["case1_simulated_s"] == 41.0  # case1.toml's duration
    rel = 1e-12
    assert out["case1_realtime_factor"] == pytest.approx(
        out["case1_simulated_s"] / out["case1_wall_s_median"], rel=rel
    )
    ratio = out["case1_realtime_factor"] / 100.0  # against the 100x real-time goal
    assert out["realtime_goal_ratio"] == pytest.approx(ratio, rel=rel)
    assert out["period_budget_pct_6axis"] == pytest.approx(
        out["controller_step_us_6axis"] / 2000.0 * 100.0, rel=rel
    )  # the step's share of the 2 ms period


# docs/rcid.md, "Inner acceleration loop": the measured table (rad/s; cross-coupling)
DOC_BANDWIDTH = {"x": 406, "y": 410, "z": 400, "rx": 401, "ry": 411, "rz": 406}
DOC_COUPLING = {"x": 0.046, "y": 0.031, "z": 0.046, "rx": 0.039, "ry": 0.051, "rz": 0.049}


# The measurement's own spread (tests/spread.py): with its seed fixed, one ulp of Md or Bd
# changes nothing and the plant step halved moves a bandwidth by at most 0.23 rad/s and a
# coupling by 5.7e-4; four other multisine seeds and another sensor-noise seed move a
# bandwidth by up to 16.3 rad/s (ry) and a coupling by up to 0.023 (coupling is the sensor
# noise's floor).
TABLE_TOL_RAD_S = 1.0  # > 3x 0.23 rad/s
TABLE_TOL_COUPLING = 2e-3  # > 3x 5.7e-4
PAPER_BANDWIDTH_REL = 0.15  # 60 rad/s: > 3x the 16.3 rad/s spread over seeds


def test_inner_loop_json_matches_the_documented_table(capsys):
    """`fic inner-loop --json` on case 1's device, all six axes. The measurement is seeded
    (multisine phases, sensor noise), so it reproduces the table in docs/rcid.md to its
    rounding (1 rad/s, 0.002: 3x the spread of a halved plant step); and every axis is
    the paper's 400 rad/s within 15 % (3x what another seed moves it; measured 389 to
    417 over five seeds)."""
    assert main(["inner-loop", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["bandwidth_rad_s"]) == set(DOC_BANDWIDTH)
    for ax, bw in out["bandwidth_rad_s"].items():
        assert bw == pytest.approx(DOC_BANDWIDTH[ax], abs=TABLE_TOL_RAD_S), ax
        assert bw == pytest.approx(400.0, rel=PAPER_BANDWIDTH_REL), ax
        assert out["cross_coupling"][ax] == pytest.approx(DOC_COUPLING[ax],
                                                          abs=TABLE_TOL_COUPLING), ax  # fmt: skip


@pytest.mark.parametrize(
    "name", ["../escape", "/tmp/fic_abs_escape", "", ".hidden", "a/b", "x" * 101]
)
def test_a_scenario_name_never_writes_outside_out(tmp_path, monkeypatch, capsys, name):
    # the scenario's name names the run's files: a hostile one is refused before anything
    # is written (nothing appears in the working folder, in --out or at an absolute path)
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "deep" / "out"
    rc = main(["run", "case1", "--set", f"name={json.dumps(name)}", "--set", "duration=0.1",
               "--out", str(out)])  # fmt: skip
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: name must be 1-100 letters")
    assert list(tmp_path.iterdir()) == []
    assert not Path("/tmp/fic_abs_escape.csv").exists()


def test_a_suite_case_name_is_a_safe_file_name(tmp_path):
    from forceimpedance.studies.compare import load_suite

    f = tmp_path / "s.toml"
    f.write_text('[[case]]\nname = "../../x"\nstiffness = 1e5\n')
    with pytest.raises(fi.ParameterError, match=r"case\[0\]\.name must be 1-100 letters"):
        load_suite(f)


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "case1", "--out", ""], "argument --out: --out must name a folder"),
        (["stability-report"], "the following arguments are required: --out"),
        (["stability", "--Kd", "abc"], "argument --Kd: invalid float value: 'abc'"),
        (["bogus"], "argument COMMAND: invalid choice: 'bogus'"),
        (["reproduce", "--case", "3", "--out", "x"], "argument --case: invalid choice: 3"),
        (["reproduce", "--case", "one", "--out", "x"], "argument --case: invalid int value"),
        (["-q", "-v", "scenarios"], "argument -v/--verbose: not allowed with argument -q"),
        (["scenarios", "-q", "-v"], "argument -v/--verbose: not allowed with argument -q"),
        (["stability", "--strict"], "unrecognized arguments: --strict"),
        # refused by the parser, not after the run with an empty --out left behind
        (["run", "case2", "--every", "0", "--out", "x"],
         "argument --every: must be an integer >= 1, got 0"),
        (["run", "case2", "--every", "-1", "--out", "x"],
         "argument --every: must be an integer >= 1, got -1"),
    ],
)  # fmt: skip
def test_usage_errors_are_one_line(capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"fic: error: {message}"), err


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"fic {fi.__version__}"


def test_a_closed_pipe_stops_quietly():
    # fic scenarios | (a reader that has gone): no "Broken pipe" error, no traceback
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    for buffering in ({}, {"PYTHONUNBUFFERED": "1"}):
        read_end, write_end = os.pipe()
        os.close(read_end)
        try:
            proc = subprocess.run([sys.executable, "-m", "forceimpedance.cli", "scenarios"],
                                  stdout=write_end, stderr=subprocess.PIPE, text=True,
                                  env={**env, **buffering})  # fmt: skip
        finally:
            os.close(write_end)
        assert (proc.returncode, proc.stderr) == (1, ""), buffering


SWEEP_SPEC = 'scenario = "case2"\n[parameters]\n"seed" = [1]\n'


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "case1", "--set", "duration=1e12", "--out", "OUT"],
         "the run would take 1e+15 plant steps (duration 1e+12 s / rates.plant_dt 0.001 s), "
         "more than the budget of 3e+07"),
        (["demo", "--plant-dt", "1e-9", "--out", "OUT"], "the run would take 6e+09 plant steps"),
        (["sweep", "SPEC", "--out", "OUT", "--workers", "0"],
         "argument --workers: must be an integer >= 1, got 0"),
        (["sweep", "SPEC", "--out", "OUT", "--workers", "-2"],
         "argument --workers: must be an integer >= 1, got -2"),
        (["sweep", "SPEC", "--out", "OUT", "--scheduler", "notanaddress", "--quiet"],
         "--scheduler 'notanaddress': "),
        (["run", "case1", "--set", "penetration_limit=0", "--out", "OUT"],
         "penetration_limit must be > 0, got 0.0"),
        (["run", "case1", "--set", "penetration_limit=nan", "--out", "OUT"],
         "penetration_limit must be finite, got nan"),
        (["run", "case1", "--set", "task.fd_tangential=-1", "--out", "OUT"],
         "task.fd_tangential must be >= 0, got -1.0"),
        (["run", "case1", "--set", "task.fd_torque=-1", "--out", "OUT"],
         "task.fd_torque must be >= 0, got -1.0"),
        (["run", "case1", "--set", 'metrics.kind="bogus"', "--out", "OUT"],
         "metrics.kind must be one of case1, case2, generic, got 'bogus'"),
        (["run", "case2", "--set", "metrics.force_phase=[6.0, 5.0]", "--out", "OUT"],
         "metrics.force_phase must be [t0, t1] in s with t0 < t1"),
    ],
)  # fmt: skip
def test_hostile_inputs_are_one_line_errors(tmp_path, capsys, args, message):
    spec = tmp_path / "spec.toml"
    spec.write_text(SWEEP_SPEC)
    args = [str(tmp_path / "out") if a == "OUT" else str(spec) if a == "SPEC" else a
            for a in args]  # fmt: skip
    try:
        rc = main(args)
    except SystemExit as exc:  # argparse's errors
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"fic: error: {message}"), err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*.csv"))


def test_stability_json_is_valid_for_extreme_values(capsys):
    # numbers beyond float range come out as null: valid JSON, never Infinity or NaN
    # (KF = 1e300 1/s: unstable, exit 3; an inertia of 1e300 kg is out of range, exit 2)
    assert main(["stability", "--KF", "1e300", "--json"]) == 3
    text = capsys.readouterr().out
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard JSON {c}"))
    assert None not in data["continuous"]["routh_first_column"]  # finite: no overflow
    assert main(["stability", "--Md", "1e300", "--KF", "1e300", "--json"]) == 2


def test_scenarios_show_prints_a_start_for_a_file(tmp_path, capsys):
    assert main(["scenarios", "--show", "case2"]) == 0
    text = capsys.readouterr().out
    f = tmp_path / "mine.toml"
    f.write_text(text.replace('name = "case2"', 'name = "mine"'))
    from forceimpedance.studies.scenario import load

    assert load(str(f)).name == "mine"  # what it printed is a valid scenario file
    assert main(["scenarios", "--show", "nope"]) == 2


def test_a_number_is_a_one_waypoint_list():
    from forceimpedance.studies.scenario import load

    run = load("case1").with_overrides(["task.fd_times=0.0", "task.fd=60"]).build()
    assert run.task.fd.values == (60.0,) and run.task.fd.times == (0.0,)
    # its rate likewise (it was refused as "must be a list of numbers")
    run = load("case1").with_overrides(["task.fd_times=0.0", "task.fd=60",
                                        "task.fd_rates=0.0"]).build()  # fmt: skip
    assert run.task.fd.values == (60.0,) and run.task.fd.rates == (0.0,)


def test_ctrl_c_is_one_line(monkeypatch, capsys):
    from forceimpedance.studies import scenario

    def interrupted(args):
        raise KeyboardInterrupt

    # fic scenarios imports the registry when it runs (the parser stays light)
    monkeypatch.setattr(scenario, "registry", lambda: interrupted(None))
    assert main(["scenarios"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["fic: interrupted"]


def test_stability_judges_the_sampled_loop_and_exits_3(capsys):
    """The issue's example: stable by eq. 16 (62.16 1/s), unstable at the real rates: 35.9
    1/s at 500 Hz (the default), 48.2 1/s at 1 kHz (test_discrete.py simulates both sides of
    the 1 kHz bound); exit status 3 with the reason and what to change."""
    assert main(["stability", "--Ke", "5e6", "--KF", "50"]) == 3
    text = capsys.readouterr().out
    assert "sampled loop: 500 Hz controller, 1 kHz ideal inner loop" in text
    assert "KF bound (largest stable KF): 35.8986 1/s" in text and "62.16 1/s" in text
    assert "verdict: UNSTABLE at the real rates (exit status 3)" in text
    assert "lower KF below 35.9 1/s" in text
    assert "at 1 kHz controller, 1 kHz inner loop the bound is 48.22 1/s" in text
    assert main(["stability", "--Ke", "5e6", "--KF", "50", "--controller-rate", "1000",
                 "--json"]) == 3  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == "unstable" and out["exit_status"] == 3
    assert out["kf_max"] == pytest.approx(48.2, abs=0.05) == out["sampled"]["kf_max"]
    assert out["sampled"]["spectral_radius"] > 1.0 and out["sampled"]["stable"] is False
    assert out["continuous"]["stable"] is True
    assert out["continuous"]["kf_max"] == pytest.approx(62.16)
    assert out["loop"]["controller_rate_hz"] == 1000.0 and out["remedies"]
    assert main(["stability", "--Ke", "5e6", "--KF", "45", "--controller-rate", "1000"]) == 0


def test_stability_rcid_plant_names_the_inner_loop_band(capsys):
    """--plant rcid: at 2e7 N/m no KF is stable at the paper's rates (the inner loop's band,
    test_rcid_sim.py's xfail), a 2 kHz inner loop has room for KF = 40; above the band, at
    2.5e7 N/m, the paper's gains are stable again (the RCID simulation agrees:
    test_rcid_stability.py)."""
    assert main(["stability", "--plant", "rcid", "--Ke", "2e7", "--json"]) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["kf_max"] == 0.0 and "even without the force loop" in out["reason"]
    assert out["faster"]["500 Hz controller, 2 kHz inner loop"] > 100.0
    assert out["proposal"]["alternative"]["loop"]["inner_rate_hz"] == 2000.0
    assert main(["stability", "--plant", "rcid", "--Ke", "2.5e7"]) == 0


@pytest.mark.parametrize("argv, message", [
    (["--plant", "rcid", "--inner-loop", "second_order"], "--inner-loop second_order applies"),
    (["--plant", "rcid", "--delay"], "delay applies to the 1-dof model"),
    (["--controller-rate", "300"], "controller_dt (0.0033"),
    (["--inner-rate", "0"], "inner-rate must be"),
])  # fmt: skip
def test_stability_rate_options_reject_bad_input(argv, message, capsys):
    assert main(["stability", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: ") and message in err[0], err


def test_design_proposes_contact_dynamics_or_says_none_exists(capsys):
    """1-dof, 1e5..2e7 N/m at 500 Hz: the paper's contact dynamics have no stable KF at the
    stiff end; the proposal (more contact damping, simulated in test_discrete.py) has.
    RCID at the paper's rates: no choice exists in the inner loop's band (exit 3); the
    faster rates that have a design are named."""
    assert main(["design", "--ke-min", "1e5", "--ke-max", "2e7", "--points", "13",
                 "--json"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert out["KF"] == 0.0 and out["exit_status"] == 0  # the given dynamics
    prop = out["proposal"]
    assert prop["feasible"] and prop["contact"]["Mf"] == 200.0 and prop["contact"]["Kf"] == 1.8e5
    assert prop["contact"]["Bf"] > 1.2e4 and prop["KF"] > 10.0
    assert prop["design"]["ke_worst"] <= 2e7 * 1.25
    assert all(r["kf_max"] >= 2.0 * prop["KF"] * (1 - 1e-9) for r in prop["design"]["range"])
    assert main(["design", "--plant", "rcid", "--ke-min", "1e5", "--ke-max", "2e7",
                 "--points", "13"]) == 3  # fmt: skip
    text = capsys.readouterr().out
    assert "no choice exists at these rates" in text and "2 kHz RCID inner loop" in text


def test_an_internal_error_is_one_line_exit_70(monkeypatch, capsys):
    # a bug in a command (here: one planted) is one line and exit 70, never a traceback;
    # -v adds the traceback for the report
    from forceimpedance.cli import simulate

    def planted(args):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(simulate, "cmd_scenarios", planted)
    assert main(["scenarios"]) == 70
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [
        "fic: internal error: ZeroDivisionError: planted (a bug: please report the command; "
        "-v shows the traceback)"
    ]
    assert main(["-v", "scenarios"]) == 70
    assert "Traceback" in capsys.readouterr().err


# -- fic stability: no NaN at extreme KF, bounds in words; stiffness messages agree -------
def test_stability_routh_column_is_finite_at_kf_1e300(capsys):
    # eq. 15's cubic 200 s^3 + 1.2e4 s^2 + 2.18e6 s + 2e306 (KF Ke = 1e300 x 2e6): its
    # Routh column is 200, 1.2e4, 2.18e6 - 200 x 2e306 / 1.2e4, 2e306, all within float
    # range (the cross-multiplied form overflowed to -inf, nan). rtol 1e-12: a few roundings
    assert main(["stability", "--KF", "1e300"]) == 3
    text = capsys.readouterr().out
    assert "nan" not in text.lower() and "inf " not in text
    (line,) = [ln for ln in text.splitlines() if "Routh first column" in ln]
    column = [float(c) for c in line.split(":")[1].split()]
    expected = [200.0, 1.2e4, 2.18e6 - 200.0 / 1.2e4 * 2e306, 2e306]  # -3.333e304
    np.testing.assert_allclose(column, expected, rtol=1e-3)  # printed with 4 digits
    assert main(["stability", "--KF", "1e300", "--json"]) == 3
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(data["continuous"]["routh_first_column"], expected, rtol=1e-12)


@pytest.mark.parametrize("argv", [
    ["--KF", "1e300", "--Kx", "1e5"],  # eq. 14's quintic: KF x its coefficients overflow
    ["--KF", "1e300", "--inner-loop", "second_order"],
    ["--KF", "1e300", "--Ke", "1e12"],  # KF Ke = 1e312
    ["--KF", "1e308"],
])  # fmt: skip
def test_stability_kf_beyond_float_range_is_one_line_with_the_bounds(argv, capsys):
    # was an internal error (exit 70: LinAlgError) or a table of NaN
    assert main(["stability", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: KF = "), err
    assert "is too large to analyse" in err[0] and "largest stable KF is" in err[0]
    assert "nan" not in err[0]


def test_stability_says_why_there_is_no_bound(capsys):
    # a contact loop unstable without the force loop: the sampled bound is 0, printed as
    # "none" (was "0 1/s"); Kx = 1e-6 N/m: no KF up to the search's 1e9 1/s is unstable
    # (was "inf 1/s")
    assert main(["stability", "--Md", "1e-3", "--Bd", "1e10", "--Kd", "1e12",
                 "--Ke", "1e12"]) == 3  # fmt: skip
    text = capsys.readouterr().out
    assert "KF bound (largest stable KF): none: no KF > 0 is stable" in text
    main(["stability", "--Kx", "1e-6"])
    text = capsys.readouterr().out
    assert "none found: every KF up to 1e9 1/s is stable" in text and "inf" not in text


def test_stability_eq16_line_uses_the_free_space_dynamics(capsys):
    # Kx = Kf = 1e5 (equal dynamics, Kd = 1e4 unused): eq. 16 is Bd (Kx + Ke) / (Md Ke)
    # = 1.2e4 x 2.1e6 / (200 x 2e6) = 63 1/s (was 60.3: the unused Kd)
    assert main(["stability", "--Kd", "1e4", "--Kx", "1e5", "--Kf", "1e5", "--json"]) == 0
    cont = json.loads(capsys.readouterr().out)["continuous"]
    assert cont["kf_bound_eq16"] == pytest.approx(63.0, rel=1e-12)
    assert cont["kf_max"] == pytest.approx(63.0, rel=1e-9)  # the same bound, kf_max's way


STIFF = "the force loop needs Kx > 0 and Kf > 0: its limit acts through Kx, it integrates fe / Kf)"


@pytest.mark.parametrize(("argv", "message"), [
    (["stability", "--Kd", "0"], f"Kd must be > 0 (Kx and Kf default to it; {STIFF}, got 0.0"),
    (["stability", "--Kd", "-3"], f"Kd must be > 0 (Kx and Kf default to it; {STIFF}, got -3.0"),
    (["stability", "--Kd", "0", "--Kx", "1e5"], f"Kd must be > 0 (Kf defaults to it; {STIFF}"),
    (["stability", "--Kx", "0"], f"Kx must be > 0 ({STIFF}, got 0.0"),
    (["stability", "--Kf", "-1"], f"Kf must be > 0 ({STIFF}, got -1.0"),
    (["design", "--Kd", "0"], f"Kd must be > 0 (Kx and Kf default to it; {STIFF}, got 0.0"),
    (["demo", "--Kd", "-3", "--out", "OUT"], f"Kd must be > 0 (Kx and Kf default to it; {STIFF}"),
    # a Kd that neither Kx nor Kf takes keeps the desired impedance's own rule (>= 0)
    (["stability", "--Kd", "-3", "--Kx", "1e5", "--Kf", "1e5"],
     "Kd must be >= 0 (0: no stiffness), got -3.0"),
])  # fmt: skip
def test_stiffness_messages_agree_with_what_is_allowed(argv, message, tmp_path, capsys):
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"fic: error: {message}"), err


def test_stability_kd_zero_is_allowed_when_kx_and_kf_are_given(capsys):
    # then Kd is only the desired impedance, where 0 (no stiffness) is allowed
    assert main(["stability", "--Kd", "0", "--Kx", "1e5", "--Kf", "1e5"]) == 0
    assert "verdict: stable" in capsys.readouterr().out


# -- fic run: a run too short for its scenario's metrics is refused before it runs --------
@pytest.mark.parametrize(("argv", "message"), [
    (["run", "case1", "--set", "duration=3"],
     'metrics.kind = "case1" needs the tool at the contact depth (z reference 0.3 mm) '
     "sliding over the flat before the hump (x 30..55 mm), the hump (x 60..90 mm), the flat "
     "after it (x 95..120 mm); duration = 3 s misses the flat before the hump, the hump, the "
     "flat after it: the task's reference is in all of them by t = 24 s (set duration > 24); "
     "or --set metrics.kind=generic"),
    # case1.toml: x at 5 mm/s from 6 s, 5 mm at 6 s, so x = 95 mm (the flat after the hump,
    # its start excluded) just after 6 + 90 / 5 = 24 s; the 20 s run misses only that flat
    (["run", "case1", "--set", "duration=20"], "duration = 20 s misses the flat after it:"),
    (["run", "case2", "--set", "duration=10"],
     'metrics.kind = "case2" measures the force over metrics.force_phase [5, 13] s, which '
     "needs duration >= 13 s, got duration = 10 s"),
    # the arm: judged before its simulation too (tests below: nothing is simulated)
    (["run", "arm_case2", "--set", "duration=0.3"],
     'metrics.kind = "case2" measures the force over metrics.force_phase [5, 13] s, which '
     "needs duration >= 13 s, got duration = 0.3 s"),
])  # fmt: skip
def test_run_too_short_for_its_metrics_says_what_they_need(argv, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: ") and message in err[0], err
    assert "--set metrics.kind=generic" in err[0]
    assert not out.exists()  # refused before anything is written


# -- fic compare: the header is the command that ran; a bad controller list is refused ----
@pytest.mark.parametrize(("value", "message"), [
    ("", "--controllers must name at least one of force_impedance, "),
    (" , ", "--controllers must name at least one of "),
    ("force_impedance,,impedance", "got an empty name in 'force_impedance,,impedance'"),
    ("pid", "got 'pid' in 'pid'"),
    ("impedance,impedance", "--controllers names a controller twice: 'impedance,impedance'"),
])  # fmt: skip
def test_compare_refuses_an_empty_or_unknown_controller_list(value, message, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--quick", "--controllers", value, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: ") and message in err[0], err
    assert not out.exists()  # refused before anything ran


def test_compare_header_is_the_command_that_ran(tmp_path, capsys):
    suite = tmp_path / "suite.toml"
    suite.write_text(TINY_SUITE)
    out = tmp_path / "cmp"
    assert main(["compare", "--suite", str(suite), "--controllers", "impedance, force_impedance",
                 "--out", str(out)]) == 0  # fmt: skip
    md = (out / "compare.md").read_text()
    assert (f"Generated by `fic compare --suite {suite} --controllers "
            f"impedance,force_impedance --out {out}`") in md  # fmt: skip
    (controllers,) = [ln for ln in md.splitlines() if ln.startswith("Controllers: ")]
    assert controllers.startswith("Controllers: `force_impedance`: ")
    assert "`impedance`: " in controllers
    for other in ("force_impedance_adaptive", "hybrid", "parallel", "force_tracking"):
        assert f"`{other}`" not in controllers  # did not run: not listed


@pytest.mark.parametrize("value", ["0", "-5", "1e7"])
def test_stability_rate_options_give_their_range_whatever_the_value(value, capsys):
    # one message for --controller-rate whatever is wrong with it (0 said "> 0", 1e7 named
    # controller_dt): the allowed range in Hz, that of a control loop's period
    assert main(["stability", "--controller-rate", value]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"fic: error: controller-rate must be in [1, 1e+06] Hz (a sampled control "
                   f"loop runs at 1 Hz to 1 MHz), got {float(value)!r}"]  # fmt: skip


# -- nothing is simulated for a run that will be refused; results are written all or none --
def _no_simulation(monkeypatch):
    """Make any simulation of fic run / fic reproduce fail the test (the warm-up included)."""
    from forceimpedance.reports import reproduce

    def simulate(run):
        raise AssertionError("simulated a run that is refused")

    monkeypatch.setattr(reproduce, "simulate", simulate)


@pytest.mark.parametrize(("argv", "message"), [
    # the arm used to simulate first (warm-up and 20 s of MuJoCo: minutes) and refuse after
    (["run", "arm_case1", "--set", "duration=20"],
     'metrics.kind = "case1" needs the tool at the contact depth'),
    (["run", "arm_case2", "--set", "duration=12"],
     'metrics.kind = "case2" measures the force over metrics.force_phase [5, 13] s'),
    (["run", "arm_case1", "--set", "duration=1e9"], "the run would take 2e+12 plant steps"),
    # case 2's phase beyond its run: case 1 used to run first and leave its files
    (["reproduce", "--set", "metrics.force_phase=[0.0, 50.0]"],
     "metrics.force_phase [0, 50] s, which needs duration >= 50 s"),
])  # fmt: skip
def test_a_refused_run_is_refused_before_any_simulation(argv, message, tmp_path, monkeypatch,
                                                        capsys):  # fmt: skip
    _no_simulation(monkeypatch)
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: ") and message in err[0], err
    assert not out.exists()


@pytest.mark.parametrize("below", ["", "sub"])
def test_an_out_that_is_a_file_is_refused_before_the_run(below, tmp_path, monkeypatch, capsys):
    # it used to run, then fail on mkdir: "[Errno 17] File exists" without naming --out
    _no_simulation(monkeypatch)
    f = tmp_path / "results.txt"
    f.write_text("keep me")
    out = f / below if below else f
    assert main(["run", "case2", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"fic: error: --out must be a folder, got "
                                               f"{str(out)!r} ("), err  # fmt: skip
    assert f.read_text() == "keep me"


SHORT_RUN = ["run", "case2", "--set", "duration=0.2", "--set", 'metrics.kind="generic"',
             "--every", "10"]  # fmt: skip


def test_an_interrupted_run_keeps_the_earlier_result_whole(tmp_path, monkeypatch, capsys):
    """Ctrl-C while the results are written: the earlier run's files stay as they were
    (the new CSV used to replace the old one beside the old plot, metrics and provenance:
    a mixed result that looks complete); a run that completes replaces them and says so."""
    out = tmp_path / "out"
    assert main([*SHORT_RUN, "--set", "seed=1", "--out", str(out)]) == 0
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    assert sorted(before) == ["case2.csv", "case2.png", "case2_metrics.json",
                              "case2_provenance.json"]  # fmt: skip
    capsys.readouterr()
    from forceimpedance.plotting import rcid as plots

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:  # the plot comes after the CSV
        m.setattr(plots, "time_panels", interrupted)
        assert main([*SHORT_RUN, "--set", "seed=2", "--out", str(out)]) == 130
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before  # nothing half-written
    assert capsys.readouterr().err.strip().splitlines() == ["fic: interrupted"]
    assert main([*SHORT_RUN, "--set", "seed=2", "--out", str(out)]) == 0
    after = {f.name: f.read_bytes() for f in out.iterdir()}
    assert sorted(after) == sorted(before) and after["case2.csv"] != before["case2.csv"]
    assert f"fic: replaced 4 files of an earlier run in {out}" in capsys.readouterr().err


def test_an_interrupted_first_run_leaves_no_folder(tmp_path, monkeypatch, capsys):
    from forceimpedance.plotting import rcid as plots

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "time_panels", interrupted)
    out = tmp_path / "new" / "out"
    assert main([*SHORT_RUN, "--out", str(out)]) == 130
    assert not out.exists()  # the folder it made, empty, is removed (not its parents)


def test_the_stiffest_surface_is_analysed_without_naming_a_stiffer_one(capsys):
    # the proposal checks the range up to Ke x 1.25 (the models' margin): at the largest
    # stiffness allowed, 1e12 N/m, this used to refuse the run with "Ke must be in [1,
    # 1e+12] N/m, got 1250000000000.0", a value nobody gave; the margin now ends at 1e12
    assert main(["stability", "--plant", "rcid", "--Ke", "1e12", "--json"]) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == "unstable" and out["Ke"] == 1e12
    from forceimpedance.analysis.design import design_contact

    imp = fi.paper_impedance(1)
    d = design_contact(imp, imp, 1e11, 1e12, n=2, suggest=False)
    assert d.ke_max * d.ke_margin == pytest.approx(1e12, rel=1e-12)


def test_staged_results_are_moved_in_whole_or_not_at_all(tmp_path):
    """The staging behind every command that writes results: subfolders kept (the
    stability report's figures/), files of other runs left alone, an error inside the block
    leaves the folder as it was and removes the staging folder."""
    from forceimpedance.cli._common import staged

    out = tmp_path / "docs"
    out.mkdir()
    (out / "other.md").write_text("not ours")
    with staged(out) as stage:
        (stage.path / "figures").mkdir()
        (stage.path / "figures" / "a.png").write_text("new a")
        (stage.path / "page.md").write_text("new page")
        assert not (out / "page.md").exists()  # nothing visible before the block ends
    assert stage.replaced == 0
    assert (out / "figures" / "a.png").read_text() == "new a"
    assert (out / "page.md").read_text() == "new page"
    with pytest.raises(RuntimeError), staged(out) as stage:
        (stage.path / "page.md").write_text("half")
        raise RuntimeError("the figure failed")
    assert (out / "page.md").read_text() == "new page"
    assert sorted(p.name for p in out.iterdir()) == ["figures", "other.md", "page.md"]
    with staged(out) as stage:
        (stage.path / "page.md").write_text("newer page")
    assert stage.replaced == 1 and (out / "page.md").read_text() == "newer page"
    # beside it, other.md is not this run's (figures/ it did not write into: not counted)
    assert stage.kept == 1


@pytest.mark.slow  # 7 s: two whole reproductions
def test_a_partial_rewrite_says_which_files_are_not_from_this_run(tmp_path, capsys):
    """fic reproduce --case 2 into case 1's reproduction folder replaces its metrics and
    provenance and leaves case 1's files: said on stderr, not silently mixed."""
    assert main(["reproduce", "--case", "1", "--out", str(tmp_path), "-q"]) == 0
    capsys.readouterr()
    assert main(["reproduce", "--case", "2", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    left = sorted(p.name for p in tmp_path.glob("case1*")) + sorted(
        p.name for p in tmp_path.glob("fig6[abc].png"))
    assert len(left) == 5  # case1.csv, case1_time.png, fig6a..c.png
    assert "other files there are not from this run" in err
    assert f"; {len(left)} other files" in err


def test_design_maps_are_written_both_or_neither(tmp_path, monkeypatch, capsys):
    """fic design --out stages its two maps: when the second map fails, the folder keeps
    the earlier run's maps (drawn for another range) untouched and no staging folder is
    left."""
    import forceimpedance.plotting.stability as ps
    from forceimpedance.cli._common import EXIT_INTERRUPTED

    args = ["design", "--ke-min", "1e5", "--ke-max", "2e6", "--points", "3", "--kf-only",
            "--out", str(tmp_path)]  # fmt: skip
    assert main([*args[:4], "3e6", *args[5:]]) == 0  # an earlier run: other maps
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert sorted(before) == ["design_provenance.json", "map_ke_kf.png", "map_ratio_kf.png"]

    def broken(*_a, **_k):
        raise KeyboardInterrupt  # Ctrl-C while the second map is drawn

    monkeypatch.setattr(ps, "map_ratio_kf", broken)
    assert main(args) == EXIT_INTERRUPTED  # Ctrl-C: one line, no traceback
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    capsys.readouterr()


def test_a_killed_writers_staging_folder_is_removed_by_the_next_run(tmp_path):
    """A writer killed outright leaves its .fic-partial-* folder; the next staged write
    into the same --out removes it once nothing holds its lock (a folder without one, an
    earlier version's, too), and keeps a live writer's (its lock held, here by this
    process through a descriptor of its own; tests/test_commit.py has the other cases)."""
    import fcntl

    from forceimpedance.cli._common import LOCK, PARTIAL, staged

    dead, live, old = (tmp_path / f"{PARTIAL}{n}" for n in ("dead", "live", "123-old"))
    for folder in (dead, live, old):
        folder.mkdir()
        (folder / "results.csv").write_text("half")
    os.close(os.open(dead / LOCK, os.O_RDWR | os.O_CREAT))
    fd = os.open(live / LOCK, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        with staged(tmp_path) as stage:
            (stage.path / "results.csv").write_text("whole")
        assert not dead.exists() and not old.exists()
        assert live.exists()
    finally:
        os.close(fd)
    assert (tmp_path / "results.csv").read_text() == "whole"


@pytest.mark.slow  # 4.5 s: a design per remedy
def test_the_remedies_never_suggest_rates_beyond_the_allowed_ones(capsys):
    # unstable at 1 Hz with a 1 MHz inner loop: the faster rates tried for the remedies
    # halve the inner period, and 5e-7 s used to end the command with "inner_dt must be
    # in [1e-06, 1] s ..., got 5e-07", a value nobody gave; it is now left out
    assert main(["stability", "--inner-rate", "1e6", "--controller-rate", "1", "--json"]) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == "unstable"
    # of the two tried (controller twice as fast; inner loop twice as fast) the first only
    assert list(out["faster"]) == ["2 Hz controller, 1000 kHz inner loop"], out["faster"]


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_an_out_the_system_refuses_is_refused_before_the_run(monkeypatch, capsys):
    # no folder can be made in /proc, whoever asks (root passes a permission check): it
    # used to run first, then fail with "[Errno 2] No such file or directory: '/proc/...'"
    _no_simulation(monkeypatch)
    assert main(["run", "case2", "--out", "/proc/fic_no_such/out"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fic: error: --out must be a folder you may write in, got "
                   "'/proc/fic_no_such/out' (No such file or directory)"]  # fmt: skip


def test_demo_runs_the_contact_dynamics_it_is_given(tmp_path, capsys):
    """`fic demo --Mf/--Bf/--Kf` sets the contact dynamics of the run (they were dropped: the
    CSV with --Bf 1e6 was the default's byte for byte, and exit 0), and the run agrees with
    `fic stability` on the same options: Bf = 1e6 N s/m puts the sampled bound at 7.4 1/s,
    below KF = 40 1/s (both exit 3, the demo chatters); the design of issue 25 (Bf 2.152e4
    N s/m, KF 23.67 1/s on 2e6 N/m) is stable there and its demo holds the contact (both
    exit 0, status ok)."""
    assert main(["demo", "--out", str(tmp_path / "a")]) == 0
    capsys.readouterr()
    assert main(["stability", "--Bf", "1e6"]) == 3
    assert main(["demo", "--Bf", "1e6", "--out", str(tmp_path / "b")]) == 3
    assert "contact status:             chatter" in capsys.readouterr().out
    a = (tmp_path / "a" / "demo.csv").read_bytes()
    assert a != (tmp_path / "b" / "demo.csv").read_bytes()
    prov = json.loads((tmp_path / "b" / "demo_provenance.json").read_text())
    assert prov["demo"]["contact"] == [200.0, 1e6, 1.8e5]
    design = ["--Bf", "2.152e4", "--KF", "23.67"]
    assert main(["stability", *design]) == 0
    assert main(["demo", *design, "--out", str(tmp_path / "c")]) == 0
    assert "contact status:             ok" in capsys.readouterr().out


def test_demo_csv_is_the_library_run_with_the_given_contact_impedance(tmp_path):
    """The demo's CSV with --Bf 2.152e4 N s/m (and issue 25's KF = 23.67 1/s, stable
    there) differs from the one with the default contact damping and is, byte for byte,
    approach_contact_retract run with the contact impedance (Md, 2.152e4 N s/m, Kd) (the
    paper's Md = 200 kg, Kd = 1.8e5 N/m) at the command's rates and inner loop."""
    from forceimpedance.cli import build_parser
    from forceimpedance.cli._common import inner_loop
    from forceimpedance.sim import Rates
    from forceimpedance.studies.tasks import approach_contact_retract

    assert main(["demo", "--KF", "23.67", "--out", str(tmp_path / "a"), "-q"]) == 0
    design = ["--Bf", "2.152e4", "--KF", "23.67"]
    assert main(["demo", *design, "--out", str(tmp_path / "b"), "-q"]) == 0
    a, b = ((tmp_path / d / "demo.csv").read_bytes() for d in "ab")
    assert a != b
    args = build_parser().parse_args(["demo", *design, "--out", str(tmp_path / "c")])
    free = fi.paper_impedance(1)
    contact = fi.Impedance(free.M, [2.152e4], free.K)
    rates = Rates(args.plant_dt, args.inner_dt, args.controller_dt)
    res = approach_contact_retract(KF=23.67, impedance=free, contact=contact, rates=rates,
                                   inner_loop=inner_loop(args))  # fmt: skip
    res.to_csv(tmp_path / "lib.csv", every=max(1, round(1e-3 / rates.plant_dt)))
    assert (tmp_path / "lib.csv").read_bytes() == b

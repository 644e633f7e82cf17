"""The 1-dof plant as a scenario (plant = "1dof"): the run it builds is simulate_1dof's with
the same values, every key reaches the run or is refused in one line, `fic run`, `fic sweep`
and the stability pre-check reach it, and `fic demo` is the shipped scenario demo1dof."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.cli import main
from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.studies.scenario import Scenario, load

# a short run that touches, is capped, slides a moving surface and withdraws
BASE = {
    "plant": "1dof",
    "duration": 1.0,
    "penetration_limit": 0.05,
    "rates": {"plant_dt": 1e-4, "inner_dt": 1e-3, "controller_dt": 2e-3},
    "gains": {"KF": 5.0},
    "surface": {"stiffness": 1e5},
    "task": {"z_times": [0.0, 0.3, 0.6, 0.8], "z": [-1e-3, 1.5e-3, 1.5e-3, -1e-3],
             "fd_times": [0.0, 0.45, 0.55], "fd": [60.0, 55.0, 50.0]},
}  # fmt: skip


def _scenario(**sections) -> Scenario:
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for key, value in sections.items():
        if isinstance(value, dict):
            data[key] = {**data.get(key, {}), **value}
        else:
            data[key] = value
    return Scenario(data, "test")


def _signals(run) -> dict:
    with warnings.catch_warnings():  # the contact-status warnings of runs made to differ
        warnings.simplefilter("ignore")
        res = run.simulate()
    return {k: res.signals[k] for k in ("x", "fe", "acc_ref", "fe_meas")}


def test_the_scenario_is_simulate_1dof_with_the_same_values():
    """Every section set to a value that is not its default: the scenario's run is, bit for
    bit, simulate_1dof called with those values."""
    sc = _scenario(
        seed=7,
        gains={"Md": 150.0, "Bd": 1e4, "Kd": 2e5, "Bf": 3e4, "Kf": 1.5e5, "KF": 4.0,
               "alpha": 0.3},
        surface={"stiffness": 2e5, "damping": 300.0, "z0": 1e-4, "offset_times": [0.5, 0.7],
                 "offset": [0.0, -2e-4]},
        inner_loop={"kind": "second_order", "bandwidth": 600.0, "damping": 0.9,
                    "acc_limit": 50.0},
        sensors={"force_noise": 0.2, "force_resolution": 0.01, "force_range": 1e3},
    )  # fmt: skip
    run = sc.build()
    ctrl = fi.ForceImpedanceController(2e-3, fi.Impedance(150.0, 1e4, 2e5),
                                       fi.Impedance(150.0, 3e4, 1.5e5), KF=4.0, alpha=0.3)
    surface = fi.ElasticSurface(stiffness=2e5, position=1e-4, damping=300.0,
                                offset=fi.Waypoints((0.5, 0.7), (0.0, -2e-4)))
    direct = fi.simulate_1dof(
        ctrl, surface, fi.Waypoints((0.0, 0.3, 0.6, 0.8), (-1e-3, 1.5e-3, 1.5e-3, -1e-3)),
        fd=fi.Waypoints((0.0, 0.45, 0.55), (60.0, 55.0, 50.0)), duration=1.0,
        rates=fi.Rates(1e-4, 1e-3, 2e-3),
        inner_loop=fi.InnerLoop("second_order", 600.0, 0.9, acc_limit=50.0),
        force_sensor=fi.ForceSensor(noise=0.2, resolution=0.01, range=1e3, seed=7),
        penetration_limit=0.05,
    )  # fmt: skip
    res = run.simulate()
    assert set(res.signals) == set(direct.signals)
    for name, values in direct.signals.items():
        np.testing.assert_array_equal(res.signals[name], values, err_msg=name)
    assert res.meta["inner_loop"] == "second_order" and res.meta["wall_time_s"] > 0.0


# key -> the value that makes another run (sections merged into BASE)
CHANGES = {
    "seed": dict(seed=3, sensors={"force_noise": 0.5}),
    "duration": dict(duration=0.9),
    "controller": dict(controller="impedance"),
    "rates.controller_dt": dict(rates={"controller_dt": 4e-3}),
    "rates.inner_dt": dict(rates={"inner_dt": 5e-4}),
    "rates.plant_dt": dict(rates={"plant_dt": 5e-5}, inner_loop={"kind": "first_order"}),
    "gains.Md": dict(gains={"Md": 100.0}),
    "gains.Bd": dict(gains={"Bd": 2e4}),
    "gains.Kd": dict(gains={"Kd": 1e5}),
    "gains.Mx": dict(gains={"Mx": 100.0}),
    "gains.Bx": dict(gains={"Bx": 2e4}),
    "gains.Kx": dict(gains={"Kx": 1e5}),
    "gains.Mf": dict(gains={"Mf": 100.0}),
    "gains.Bf": dict(gains={"Bf": 2e4}),
    "gains.Kf": dict(gains={"Kf": 1e5}),
    "gains.KF": dict(gains={"KF": 3.0}),
    "gains.alpha": dict(gains={"alpha": 0.0}, surface={"bilateral": True}),
    "surface.stiffness": dict(surface={"stiffness": 2e5}),
    "surface.damping": dict(surface={"damping": 500.0}),
    "surface.z0": dict(surface={"z0": 2e-4}),
    "surface.bilateral": dict(surface={"bilateral": True}),
    "surface.pad": dict(surface={"pad_thickness": 2e-4, "pad_stiffness": 2e4}),
    "surface.offset": dict(surface={"offset_times": [0.5, 0.7], "offset": [0.0, -2e-4]}),
    "surface.offset_rates": dict(surface={"offset_times": [0.4, 0.55, 0.7],
                                          "offset": [0.0, -1e-4, -2e-4],
                                          "offset_rates": [0.0, -1e-3, 0.0]}),
    "task.z": dict(task={"z": [-1e-3, 1e-3, 1e-3, -1e-3]}),
    "task.z_times": dict(task={"z_times": [0.0, 0.2, 0.6, 0.8]}),
    "task.z_rates": dict(task={"z_rates": [0.0, 0.0, -1e-3, 0.0]}),
    "task.fd": dict(task={"fd": [60.0, 50.0, 40.0]}),
    "task.fd_times": dict(task={"fd_times": [0.0, 0.4, 0.5]}),
    "task.fd_rates": dict(task={"fd_rates": [0.0, -60.0, 0.0]}),
    "inner_loop.kind": dict(inner_loop={"kind": "ideal"}),
    "inner_loop.bandwidth": dict(inner_loop={"bandwidth": 800.0}),
    "inner_loop.damping": dict(inner_loop={"damping": 1.0}),
    "inner_loop.acc_limit": dict(inner_loop={"acc_limit": 0.05}),
    "sensors.force_noise": dict(sensors={"force_noise": 0.3}),
    "sensors.force_resolution": dict(sensors={"force_resolution": 0.5}),
    "sensors.force_range": dict(sensors={"force_range": 60.5}),
}  # fmt: skip


def test_every_key_has_a_case():
    """CHANGES covers every key of the 1-dof tables (the top level's run keys included)."""
    from forceimpedance.studies import schema

    covered = {k.split(".")[-1] for k in CHANGES} | {"pad_thickness", "pad_stiffness",
                                                     "offset_times"}  # fmt: skip
    for name in ("surface", "task", "inner_loop", "sensors", "gains", "rates"):
        missing = schema.SCENARIO_SECTIONS_1DOF[name].names() - covered
        assert not missing, (name, missing)


@pytest.fixture(scope="module")
def base_signals():
    return _signals(_scenario().build())


@pytest.mark.parametrize("key", list(CHANGES))
def test_every_key_reaches_the_run(key, base_signals):
    changed = _signals(_scenario(**CHANGES[key]).build())
    assert any(changed[k].shape != v.shape or not np.array_equal(changed[k], v)
               for k, v in base_signals.items()), key  # fmt: skip


def test_the_penetration_limit_stops_the_run():
    with pytest.raises(SimulationError, match=r"penetration exceeded 0\.01 mm"):
        _scenario(penetration_limit=1e-5).build().simulate()


@pytest.mark.parametrize(("change", "message"), [
    (dict(inner_loop={"kind": "third_order"}),
     "inner_loop.kind must be one of ideal, first_order, second_order, got 'third_order'"),
    (dict(inner_loop={"bandwidth": 0.5}), "inner_loop.bandwidth must be in [1, 1e+07] rad/s"),
    (dict(inner_loop={"damping": 500.0}), "inner_loop.damping must be in [0.001, 100]"),
    (dict(inner_loop={"kind": "ideal", "bandwidth": 400.0}),
     "inner_loop.bandwidth does not apply to inner_loop.kind = 'ideal'; it is read by kind "
     "first_order and second_order only (got 400.0)"),
    (dict(inner_loop={"kind": "first_order", "damping": 0.7}),
     "inner_loop.damping does not apply to inner_loop.kind = 'first_order'"),
    (dict(inner_loop={"acc_limit": -1.0}),
     "inner_loop.acc_limit must be > 0 [m/s^2] (inf: no limit), got -1.0"),
    (dict(sensors={"force_noise": -0.1}), "sensors.force_noise must be >= 0, got -0.1"),
    (dict(sensors={"force_range": 50.0}),
     "sensors.force_range (50 N) must exceed the largest fd (60 N)"),
    (dict(surface={"stiffness": -1.0}), "surface.stiffness must be > 0, got -1.0"),
    (dict(surface={"pad_thickness": 1e-3}),
     "surface.pad_stiffness must be > 0 N/m with a pad (pad_thickness 0.001 m), got 0.0"),
    (dict(surface={"offset_times": [0.0, 1.0]}), "need surface.offset"),
    (dict(surface={"bilateral": 1}), "bilateral in [surface] of test must be true or false, "
     "got 1 (a number)"),
    (dict(surface={"hump_height": 1e-3}),
     "unknown key 'hump_height' in [surface] of test (plant 1dof); allowed: bilateral, "),
    (dict(task={"x": [0.1]}), "unknown key 'x' in [task] of test (plant 1dof); allowed: fd, "),
    (dict(task={"fd": [-10.0, 5.0, 5.0]}), "fd must be >= 0, got -10.0 N at t=0 s"),
    (dict(gains={"Md": [200.0, 200.0]}),
     "gains.Md must be a number on plant '1dof' (one axis), got a list of 2"),
    (dict(metrics={"kind": "case1"}), "metrics.kind = 'case1' applies to the RCID and arm"),
    (dict(loop="robot"), "test: key loop does not apply to plant '1dof'"),
    (dict(geometry={"stroke": 0.01}), "section [geometry] does not apply to plant '1dof'"),
    (dict(rates={"inner_dt": 3e-3}),
     "controller_dt (0.002 s) must be a whole multiple of inner_dt (0.003 s)"),
])  # fmt: skip
def test_bad_values_are_one_line_errors(change, message):
    sc = _scenario(**change)
    with pytest.raises(ParameterError) as info:
        sc.build()
    text = str(info.value)
    assert message in text and "\n" not in text, text


def test_set_names_the_key_and_refuses_other_plants_sections():
    sc = load("demo1dof")
    with pytest.raises(ParameterError, match=r"section \[observer\] does not apply to plant "
                       r"'1dof' \(--set observer.bandwidth\); allowed: adaptation, gains"):
        sc.with_overrides(["observer.bandwidth=100"])
    assert sc.with_overrides(["surface.stiffness=1e5"]).build().surface.stiffness == 1e5


def test_fic_demo_is_the_scenario_demo1dof(tmp_path, capsys):
    """fic demo's CSV with its default options is, byte for byte, the run it wrote before
    it was a scenario (approach_contact_retract at the command's rates, ideal inner loop);
    its provenance names the scenario and the overrides."""
    from forceimpedance.studies.tasks import approach_contact_retract

    assert main(["demo", "--out", str(tmp_path / "d"), "-q"]) == 0
    before = approach_contact_retract(rates=fi.Rates(1e-4, 1e-3, 2e-3),
                                      inner_loop=fi.InnerLoop("ideal"))  # fmt: skip
    before.to_csv(tmp_path / "before.csv", every=10)
    assert (tmp_path / "d" / "demo.csv").read_bytes() == (tmp_path / "before.csv").read_bytes()
    prov = json.loads((tmp_path / "d" / "demo_provenance.json").read_text())
    assert prov["demo"]["scenario"] == "demo1dof" and "gains.KF=40.0" in prov["demo"]["set"]


def test_fic_run_writes_the_files_and_prints_the_inner_loop(tmp_path, capsys):
    assert main(["run", "demo1dof", "--set", "duration=2.5", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "plant 1dof: inner loop ideal (Gaa = 1) (the scenario's), sampled every 1 ms" in out
    metrics = json.loads((tmp_path / "demo1dof_metrics.json").read_text())
    assert metrics["contact_status"] == "ok"
    assert metrics["force_max_N"] == pytest.approx(123.44, abs=0.01)  # the demo's peak
    data = np.genfromtxt(tmp_path / "demo1dof.csv", delimiter=",", names=True)
    assert len(data) == 25000 and "fe_N" in data.dtype.names
    # no [inner_loop]: the default, said so (second order, 400 rad/s: the library's), and
    # a run that never touches the surface has no impact peak (undefined, not 0 N)
    path = tmp_path / "free.toml"
    path.write_text('plant = "1dof"\nduration = 0.5\n[gains]\nKF = 5.0\n[task]\nz = -1e-3\n')
    assert main(["run", str(path), "--out", str(tmp_path / "free")]) == 0
    out = capsys.readouterr().out
    assert ("inner loop second order, 400 rad/s, damping 0.7071 (the default: the library's, "
            "simulate_1dof's)") in out  # fmt: skip
    assert "impact_force_peak_N: undefined" in out
    assert json.loads((tmp_path / "free" / "free_metrics.json").read_text())[
        "impact_force_peak_N"] is None


def test_fic_run_checks_the_sampled_bound_before_the_run(tmp_path, capsys):
    """The pre-run check reaches the 1-dof scenario: the paper's KF = 40 1/s with the
    library's inner loop (400 rad/s, bound 6.16 1/s at 2e6 N/m) is refused with --strict
    before anything is written."""
    argv = ["run", "demo1dof", "--set", 'inner_loop.kind="second_order"', "--strict",
            "--out", str(tmp_path / "r")]  # fmt: skip
    assert main(argv) == 3
    assert "sampled-loop bound 6.16" in capsys.readouterr().err
    assert not (tmp_path / "r" / "demo1dof.csv").exists()


def test_fic_sweep_over_a_1dof_key(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "demo1dof"\n[parameters]\n"task.fd" = [60.0, 100.0]\n'
                    '"duration" = [4.0]\n')  # fmt: skip
    assert main(["sweep", str(spec), "--out", str(tmp_path / "s"), "--workers", "1", "-q"]) == 0
    rows = (tmp_path / "s" / "results.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert len(rows) == 3 and {"force_max_N", "impact_force_peak_N", "status"} <= set(header)
    peaks = [float(r.split(",")[header.index("force_max_N")]) for r in rows[1:]]
    assert all(r.endswith(",ok") for r in rows[1:]) and peaks[0] < peaks[1]

"""One table of bad inputs, library and command line: each raises ParameterError (the
command line: one line ``fic: error: ...``, exit 2, no traceback) whose message names the
field and the offending value."""

import math

import pytest

import forceimpedance as fi
from forceimpedance.cli import main
from forceimpedance.controllers.gains import ContactSwitch, ForcePI
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.plants.rcid.params import Actuators, Geometry, Sensors
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.sim.faults import Fault
from forceimpedance.studies import compare, scenario

IMP = fi.paper_impedance(1)
NAN = math.nan

# (where, what, field named in the message, value named in the message)
TABLE = [
    ("lib", lambda: fi.Impedance(-200.0, 1.2e4, 1.8e5), "Md", "-200.0"),
    ("lib", lambda: fi.Impedance(200.0, NAN, 1.8e5), "Bd", "nan"),
    ("lib", lambda: fi.Impedance(200.0, 1.2e4, 1.8e5, K2=1.0), "'K2'", "allowed: M, B, K"),
    ("lib", lambda: fi.ForceLoop(0.0), "KF", "0.0"),
    ("lib", lambda: fi.ForceLoop(40.0, -0.25), "alpha", "-0.25"),
    ("lib", lambda: ForcePI(kp=-1.0), "kp", "-1.0"),
    ("lib", lambda: ContactSwitch(f_on=2.0, f_off=3.0), "f_off", "3.0"),
    ("lib", lambda: fi.ElasticSurface(-1.0), "Ke", "-1.0"),
    ("lib", lambda: fi.ElasticSurface(2e6, bilateral="yes"), "bilateral", "'yes'"),
    ("lib", lambda: fi.ElasticSurface(2e6, offset=3.0), "offset", "3.0"),
    ("lib", lambda: ForceSensor(noise=-0.1), "force_sensor.noise", "-0.1"),
    ("lib", lambda: ForceSensor(range=0.0), "force_sensor.range", "0.0"),
    ("lib", lambda: ForceSensor(seed=-1), "force_sensor.seed", "-1"),
    ("lib", lambda: Fault("force_glitch", 0.0, 1.0), "fault kind", "'force_glitch'"),
    ("lib", lambda: Fault("force_nan", 2.0, 1.0), "fault.stop", "1.0"),
    ("lib", lambda: fi.InnerLoop("ideal", acc_limit=-1.0), "acc_limit", "-1.0"),
    ("lib", lambda: fi.InnerLoop(kind="fourth"), "inner_loop", "'fourth'"),
    ("lib", lambda: fi.Rates(plant_dt=-1e-4), "plant_dt", "-0.0001"),
    ("lib", lambda: fi.ForceImpedanceController(2e-3, IMP, Kf=40.0), "'Kf'", "allowed: period"),
    ("lib", lambda: fi.ForceImpedanceController(2e-3, IMP, max_age=-1), "max_age", "-1"),
    ("lib", lambda: fi.ForceImpedanceController(2e-3, IMP, form="fig3"), "form", "'fig3'"),
    ("lib", lambda: fi.HybridController(2e-3, IMP, force_axes=[3]), "force_axes[0]", "3"),
    ("lib", lambda: fi.ParallelController(2e-3, IMP, force="pi"), "force", "'pi'"),
    (
        "lib",
        lambda: fi.simulate_1dof(
            fi.HybridController(2e-3, IMP), fi.ElasticSurface(2e6), 0.0, duration=0.1
        ),
        "fd",
        "inf",
    ),  # fmt: skip
    (
        "lib",
        lambda: fi.simulate_1dof(
            fi.ForceImpedanceController(2e-3, IMP),
            fi.ElasticSurface(2e6),
            0.0,
            fd=50.0,
            duration=0.1,
            inner_loop=fi.InnerLoop("ideal"),
            force_sensor=ForceSensor(range=40.0),
        ),
        "force_sensor.range",
        "40",
    ),  # fmt: skip
    (
        "lib",
        lambda: fi.simulate_1dof(
            fi.ForceImpedanceController(2e-3, IMP),
            fi.ElasticSurface(2e6),
            0.0,
            duration=0.1,
            inner_loop=fi.InnerLoop("ideal"),
            penetration_limit=0.0,
        ),
        "penetration_limit",
        "0.0",
    ),  # fmt: skip
    (
        "lib",
        lambda: fi.simulate_1dof(
            fi.ForceImpedanceController(2e-3, IMP), fi.ElasticSurface(2e6), 0.0, durations=1.0
        ),
        "'durations'",
        "allowed: controller",
    ),  # fmt: skip
    ("lib", lambda: ProfiledSurface(stiffness=0.0), "surface.stiffness", "0.0"),
    ("lib", lambda: ProfiledSurface(hump_height=-1e-3), "hump_height", "-0.001"),
    ("lib", lambda: Sensors(force_range=-5.0), "force_range", "-5.0"),
    ("lib", lambda: Actuators(dac_bits=40), "dac_bits", "40"),
    ("lib", lambda: Geometry(stroke=-0.01), "stroke", "-0.01"),
    (
        "lib",
        lambda: scenario.load("case1").with_overrides(["surface.stifness=1e6"]),
        "'stifness'",
        "allowed in [surface]",
    ),  # fmt: skip
    ("lib", lambda: scenario.load("case1").with_overrides(["seed=-3"]), "seed", "-3"),
    ("lib", lambda: scenario.load("no_such_case"), "scenario", "'no_such_case'"),
    ("lib", lambda: compare.run_suite(controllers=["pid"]), "controller", "'pid'"),
    ("cli", ["stability", "--Kd", "-3"], "Kd", "-3.0"),
    ("cli", ["stability", "--KF", "nan"], "KF", "nan"),
    ("cli", ["demo", "--out", "OUT", "--fd", "-10"], "fd", "-10.0"),
    (
        "cli",
        ["run", "case1", "--set", "surface.stiffness=-2e6", "--out", "OUT"],
        "surface.stiffness",
        "-2000000.0",
    ),
    ("cli", ["run", "case1", "--set", "rates.plant_dt=0.01", "--out", "OUT"], "plant_dt", "0.01"),
    (
        "cli",
        ["run", "case1", "--set", "gains.Kdd=1", "--out", "OUT"],
        "'Kdd'",
        "allowed in [gains]",
    ),
    ("cli", ["run", "missing.toml", "--out", "OUT"], "scenario file", "'missing.toml'"),
    ("cli", ["run", "case2", "--set", "controller=pid", "--out", "OUT"], "controller", "'pid'"),
    ("cli", ["compare", "--out", "OUT", "--controllers", "pid"], "controller", "'pid'"),
    ("cli", ["compare", "--out", "OUT", "--suite", "nosuch"], "suite", "'nosuch'"),
    ("cli", ["design", "--ke-min", "1e7", "--ke-max", "1e4"], "Ke_max", "10000"),
    # found by attacking the command line: each was an internal error (70), a message about
    # a value nobody gave, or accepted
    ("lib", lambda: fi.InnerLoop("second_order", bandwidth=1e308), "inner_bandwidth", "1e+308"),
    ("lib", lambda: fi.InnerLoop("second_order", damping=1e308), "inner_damping", "1e+308"),
    (
        "lib",
        lambda: fi.simulate_1dof(
            fi.ForceImpedanceController(2e-3, IMP), fi.ElasticSurface(2e6), 0.0, fd=1e308,
            duration=0.1, inner_loop=fi.InnerLoop("ideal"),
        ),
        "fd",
        "1e+308",
    ),  # fmt: skip
    ("cli", ["stability", "--inner-bandwidth", "1e308", "--inner-loop", "second_order"],
     "inner_bandwidth", "1e+308"),
    ("cli", ["stability", "--inner-bandwidth", "1e308", "--inner-loop", "first_order"],
     "inner_bandwidth", "[1, 1e+07] rad/s"),
    ("cli", ["stability", "--inner-damping", "1e308", "--inner-loop", "second_order"],
     "inner_damping", "1e+308"),
    ("cli", ["demo", "--inner-damping", "1e308", "--inner-loop", "second_order", "--out", "OUT"],
     "inner_damping", "1e+308"),
    ("cli", ["design", "--ke-min", "1e4", "--ke-max", "1e300"], "Ke_max", "1e+300"),
    ("cli", ["design", "--ke-min", "1e-300", "--ke-max", "1e4"], "Ke_min", "[1, 1e+12] N/m"),
    ("cli", ["demo", "--fd", "1e308", "--out", "OUT"], "fd must be at most 1e+09 N", "1e+308"),
    ("cli", ["inner-loop", "--scenario", "arm_case1"], "--scenario", "'arm_case1'"),
    ("cli", ["scenarios", "--show", ""], "scenario", "got ''"),
    ("cli", ["sweep", "", "--out", "OUT"], "sweep spec", "got ''"),
    # was exit 3, "UNSTABLE: KF = 1e-300 1/s is beyond the sampled loop's bound 52.04 1/s"
    ("cli", ["stability", "--KF", "1e-300"], "KF must be at least 1e-06 1/s", "1e-300"),
    # were an internal error (SVD of NaN) and an inverse kinematics for a 5e301 m press
    ("cli", ["stability", "--plant", "arm", "--dx", "1e308"], "--dx must be in [-1, 1] m",
     "1e+308"),
    ("cli", ["stability", "--plant", "arm", "--force", "1e308"], "--force must be in (0, 200] N",
     "1e+308"),
    ("cli", ["design", "--points", "1"], "--points must be an integer in 2..400", "got 1"),
]  # fmt: skip


@pytest.mark.parametrize("where, what, field, value", TABLE)
def test_bad_input(where, what, field, value, tmp_path, capsys):
    if where == "lib":
        with pytest.raises(fi.ParameterError) as info:
            what()
        message = str(info.value)
    else:
        args = [str(tmp_path / "out") if a == "OUT" else a for a in what]
        assert main(args) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("fic: error: ")
        message = lines[0]
    assert "\n" not in message
    assert field in message, message
    assert value in message, message


@pytest.mark.parametrize(("text", "message"), [
    ('scenario = "case2"\nmode = "monte_carlo"\nsamples = 1000000000\n'
     '[parameters]\n"gains.KF" = {uniform = [1.0, 2.0]}\n',
     "samples must be an integer in 1..100000 (each draw is a run), got 1000000000"),
    ('scenario = "case2"\n[parameters]\n"gains.KF" = [' + ", ".join(["40.0"] * 400) + "]\n"
     '"seed" = [' + ", ".join(str(i) for i in range(400)) + "]\n",
     "has 160000 points (400 x 400), more than the 100000 a sweep may have"),
])  # fmt: skip
def test_a_sweep_too_large_is_refused_before_it_is_drawn(text, message, tmp_path, capsys):
    # 1e9 Monte Carlo draws used to be drawn and validated one by one: the process grew
    # until the system killed it (exit 137 after 78 s), with no message
    spec = tmp_path / "big.toml"
    spec.write_text(text)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: ") and message in err[0], err
    assert not (tmp_path / "out").exists()


def test_a_suite_case_missing_a_number_is_refused_when_loaded(tmp_path, capsys):
    # it used to be found while the suite ran (after the cases before it), as "must be a
    # number, got None"
    suite = tmp_path / "suite.toml"
    suite.write_text('[[case]]\nname = "a"\nstiffness = 2e5\n')
    with pytest.raises(fi.ParameterError, match=r"^case a: surface_position is missing \(a "
                       r"number, in the case or in the suite's \[defaults\]\)$"):  # fmt: skip
        compare.load_suite(suite)
    out = tmp_path / "out"
    assert main(["compare", "--suite", str(suite), "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("fic: error: case a: surface_position is missing")
    assert not out.exists()

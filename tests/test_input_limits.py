"""Input limits of the scenario and command-line layer: the step budget of a run, physical
ranges of masses, gains and periods, value types in data files, empty scenario files and
the controller file's messages in its own key names."""

import re

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.cli import main
from forceimpedance.sim.batch import Member, prepare_batch
from forceimpedance.sim.rates import MAX_ARM_PLANT_STEPS, MAX_PLANT_STEPS
from forceimpedance.studies import scenario

IDEAL = fi.InnerLoop("ideal")
IMP = fi.paper_impedance(1)


def _cli_error(args, capsys, tmp_path) -> str:
    """Run ``fic`` in-process, require exit 2 with one line ``fic: error: ...``, return it."""
    args = [str(tmp_path / "out") if a == "OUT" else a for a in args]
    assert main(args) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("fic: error: "), err
    assert not (tmp_path / "out").exists()  # refused before anything was written
    return err[0]


# -- 1. the step budget ---------------------------------------------------------------------
def test_the_budget_is_generous_for_the_shipped_runs():
    # the paper's cases at the RCID's default 0.1 ms step, and the arm's 0.5 ms: far inside
    assert fi.Rates().plant_steps(41.0) == 410_000 < MAX_PLANT_STEPS / 50
    assert fi.Rates(plant_dt=5e-4).plant_steps(41.0, MAX_ARM_PLANT_STEPS) == 82_000


@pytest.mark.parametrize(
    "name, override, steps",
    [
        ("case1", "rates.plant_dt=1e-7", "4.1e+08"),  # 41 s at 0.1 us
        ("case1", "duration=1e6", "1e+09"),  # 1e6 s at the scenario's 1 ms
        ("arm_case1", "rates.plant_dt=1e-5", "4.1e+06"),  # beyond the arm's own budget
    ],
)
def test_a_run_beyond_the_step_budget_is_refused_when_built(name, override, steps):
    pattern = rf"would take {re.escape(steps)} plant steps .* budget"
    with pytest.raises(fi.ParameterError, match=pattern):
        scenario.load(name).with_overrides([override])


def test_a_run_without_a_controller_step_is_refused():
    with pytest.raises(fi.ParameterError, match=r"duration \(0\.2 s\) must be at least "
                                                r"rates\.controller_dt \(0\.5 s\)"):  # fmt: skip
        scenario.load("case1").with_overrides(["rates.controller_dt=0.5", "duration=0.2"])


def test_the_budget_names_its_figure_on_the_1dof_paths():
    ctrl = fi.ForceImpedanceController(2e-3, IMP)
    rates = fi.Rates(plant_dt=1e-8)  # 1e8 steps in 1 s
    budget = re.escape(f"more than the budget of {MAX_PLANT_STEPS:.3g} plant steps")
    with pytest.raises(fi.ParameterError, match=budget):
        fi.simulate_1dof(ctrl, fi.ElasticSurface(2e6), 0.0, duration=1.0, rates=rates,
                         inner_loop=IDEAL)  # fmt: skip
    # the batch records per controller step, so no memory limit stood in the way before
    member = Member(ctrl, fi.ElasticSurface(2e6), 0.0, fd=100.0)
    with pytest.raises(fi.ParameterError, match=budget):
        prepare_batch([member], 1.0, rates, IDEAL)


def test_the_memory_limit_still_stands_within_the_budget():
    # five members of 1e7 plant steps each (inside the budget) would store 2.5e7 controller
    # samples of 200 B: more than the 4 GiB a batch may take, refused before allocating
    ctrl = fi.ForceImpedanceController(2e-3, IMP)
    members = [Member(ctrl, fi.ElasticSurface(2e6), 0.0, fd=100.0)] * 5
    with pytest.raises(fi.ParameterError, match=r"the batch would store 2\.5e\+07 samples"):
        prepare_batch(members, 1e4, fi.Rates(1e-3, 1e-3, 2e-3), IDEAL)


def test_cli_refuses_a_run_beyond_the_budget(tmp_path, capsys):
    line = _cli_error(["run", "case1", "--set", "rates.plant_dt=1e-7", "--out", "OUT"],
                      capsys, tmp_path)  # fmt: skip
    assert "4.1e+08 plant steps" in line and "budget of 3e+07" in line
    line = _cli_error(["demo", "--plant-dt", "1e-7", "--out", "OUT"], capsys, tmp_path)
    assert "6e+07 plant steps" in line and "budget of 3e+07" in line


# -- 2. physical ranges of masses, gains and periods ------------------------------------------
@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: fi.Impedance(1e-300, 1.2e4, 1.8e5),
         r"Md must be in \[0\.001, 1e\+06\] kg on a translational axis .*got 1e-300"),
        (lambda: fi.Impedance(1e300, 1.2e4, 1.8e5), r"Md must be in .* kg .*got 1e\+300"),
        (lambda: fi.Impedance(200.0, 1e300, 1.8e5), r"Bd must be at most 1e\+10 N s/m"),
        (lambda: fi.Impedance(200.0, 1.2e4, 1e300), r"Kd must be at most 1e\+12 N/m"),
        (lambda: fi.ForceImpedanceController(1e300, IMP),
         r"period must be in \[1e-06, 1\] s .*got 1e\+300"),
        (lambda: fi.HybridController(1e-300, IMP), r"period must be in \[1e-06, 1\] s"),
        (lambda: fi.Rates(controller_dt=1e300), r"controller_dt must be in \[1e-06, 1\] s"),
        (lambda: fi.Rates(plant_dt=1e-300), r"plant_dt must be in \[1e-09, 1\] s"),
    ],
)  # fmt: skip
def test_absurd_masses_gains_and_periods_are_refused_at_construction(make, message):
    with pytest.raises(fi.ParameterError, match=message):
        make()


@pytest.mark.parametrize("M, B, K, period", [(1e-3, 1.2e4, 1.8e5, 2e-3), (1e6, 1e10, 1e12, 1e-6),
                                              (200.0, 1.2e4, 1.8e5, 1.0)])
def test_the_ends_of_the_ranges_still_step_without_a_fault(M, B, K, period):
    """Inside the ranges the law does not overflow: no F_INVALID (1e-300 kg or a 1e300 s
    period made every step F_INVALID before they were refused)."""
    ctrl = fi.ForceImpedanceController(period, fi.Impedance(M, B, K), KF=40.0)
    out = ctrl.step(x=[0.0], v=[0.0], fe=[150.0], xd=[1e-3], fd=[100.0])
    assert out.fault[0] == 0.0 and np.isfinite(out.acc_ref[0])


@pytest.mark.parametrize(
    "override, message",
    [
        ("gains.Md=1e-300", r"Md must be in \[0\.001, 1e\+06\] kg"),
        ("gains.Kd=1e300", r"Kd must be at most 1e\+12 N/m"),
        ("rates.controller_dt=1e300", r"controller_dt must be in \[1e-06, 1\] s"),
        ("inner_loop.period=1e300", r"period must be in \[1e-06, 1\] s"),
        ("mass.platform_mass=1e-300", r"platform_mass must be in \[0\.001, 1000\] kg"),
        ("mass.platform_mass=1e300", r"platform_mass must be in \[0\.001, 1000\] kg"),
        ("mass.lower_leg_inertia=1e-300", r"lower_leg_inertia must be in \[1e-09, 1000\] kg m\^2"),
        ("mass.platform_inertia=[1e-300, 4e-3, 6e-3]", r"platform_inertia\[0\] must be in"),
    ],
)
def test_absurd_scenario_values_are_refused(override, message):
    with pytest.raises(fi.ParameterError, match=message):
        scenario.load("case1").with_overrides([override])


def test_absurd_arm_tool_mass_is_refused():
    with pytest.raises(fi.ParameterError, match=r"arm\.tool_mass must be at least 0\.01 kg"):
        scenario.load("arm_case1").with_overrides(["arm.tool_mass=1e-300"])


def test_cli_refuses_an_absurd_mass(tmp_path, capsys):
    line = _cli_error(["run", "case1", "--set", "gains.Md=1e-300", "--out", "OUT"],
                      capsys, tmp_path)  # fmt: skip
    assert "Md must be in [0.001, 1e+06] kg on a translational axis" in line and "1e-300" in line


def test_every_shipped_value_lies_in_the_ranges():
    """The scenarios, the suite and the paper's and examples' gains all build."""
    for name in scenario.registry():
        scenario.load(name).build()
    fi.Impedance([200.0] * 3 + [1.0] * 3, [1.2e4] * 3 + [40.0] * 3, [1.8e5] * 3 + [400.0] * 3)


# -- 6. rotational axes have their own range and units --------------------------------------
def test_rotational_axes_are_checked_in_their_own_units():
    # 5e10 N/m is a legitimate (stiff) translational value; on a rotational axis it is not
    trans = fi.Impedance([200.0] * 6, [1.2e4] * 6, [5e10] * 3 + [400.0] * 3)
    assert trans.K[0] == 5e10
    with pytest.raises(fi.ParameterError,
                       match=r"^Kd\[3\] must be at most 1e\+10 N m/rad on a rotational axis"):
        fi.Impedance([200.0] * 6, [1.2e4] * 6, [1.8e5] * 3 + [5e10] * 3)  # fmt: skip
    # the paper's 1 kg m^2 is fine on a rotational axis; 1e-7 kg m^2 too (1 g at 1 cm)
    fi.Impedance([200.0] * 3 + [1e-7] * 3, [1.2e4] * 3 + [1e-3] * 3, [1.8e5] * 3 + [0.0] * 3)
    with pytest.raises(fi.ParameterError, match=r"Md\[4\] must be in \[1e-07, 10000\] kg m\^2"):
        fi.Impedance([200.0] * 4 + [1e5, 1.0], [1.2e4] * 3 + [40.0] * 3, [1.8e5] * 3 + [400.0] * 3)
    # a one-axis set broadcast to six axes is checked on the rotational axes too
    with pytest.raises(fi.ParameterError, match=r"Kx\[3\] must be at most 1e\+10 N m/rad"):
        fi.Impedance(200.0, 1.2e4, 5e10, "x").broadcast(6)


# -- 3. value types in data files --------------------------------------------------------------
@pytest.mark.parametrize(
    "text, message",
    [
        ('[gains]\nKF = "40"\n', 'KF in [gains] of x.toml must be a number or a list of numbers, '
                                 'got "40" (a string)'),
        ("[gains]\nKF = true\n", "KF in [gains] of x.toml must be a number or a list of numbers, "
                                 "got true (a boolean)"),
        ('[gains]\nMd = ["200", 200, 200, 1, 1, 1]\n', "(a list holding a string)"),
        ('duration = "3"\n', 'duration in x.toml must be a number, got "3" (a string)'),
        ('[sensors]\nforce_range = "1000"\n', "force_range in [sensors] of x.toml must be a "
                                                "number"),
        ('[actuators]\ndac_bits = "16"\n', "dac_bits in [actuators] of x.toml must be an integer"),
        ("[sensors]\nenabled = 1\n", "enabled in [sensors] of x.toml must be true or false, got 1"),
        ("[task]\nfd = true\n", "fd in [task] of x.toml must be a number or a list of numbers"),
    ],
)  # fmt: skip
def test_a_value_of_the_wrong_type_in_a_file_names_its_key(tmp_path, text, message):
    f = tmp_path / "x.toml"
    f.write_text("duration = 0.5\n" * ("duration" not in text) + text)
    with pytest.raises(fi.ParameterError) as info:
        scenario.load(f)
    assert message.replace("x.toml", str(f)) in str(info.value)


def test_set_parses_its_text_so_numbers_stay_numbers():
    sc = scenario.load("case1").with_overrides(["gains.KF=40", "duration=0.5"])
    assert sc.data["gains"]["KF"] == 40 and sc.build().law.get("KF") == (40.0,)
    with pytest.raises(fi.ParameterError, match=r'KF in \[gains\] of case1\.toml \(with --set\) '
                                                r'must be a number .*got "40" \(a string\)'):
        scenario.load("case1").with_overrides(['gains.KF="40"'])  # fmt: skip
    with pytest.raises(fi.ParameterError, match=r"got true \(a boolean\)"):
        scenario.load("case1").with_overrides(["gains.KF=true"])


def test_the_library_refuses_strings_as_numbers():
    with pytest.raises(fi.ParameterError, match=r"Ke must be a real number, got '2e6'"):
        fi.ElasticSurface("2e6")
    with pytest.raises(fi.ParameterError, match=r"KF\[0\] must be a real number, got '40'"):
        fi.ForceLoop(["40"])


def test_cli_refuses_a_string_gain_in_a_file(tmp_path, capsys):
    f = tmp_path / "kf.toml"
    f.write_text('duration = 0.5\n[gains]\nKF = "40"\n')
    line = _cli_error(["run", str(f), "--out", "OUT"], capsys, tmp_path)
    assert line == (f'fic: error: KF in [gains] of {f} must be a number or a list of numbers, '
                    'got "40" (a string)')  # fmt: skip


# -- 4. a scenario file that defines nothing ----------------------------------------------------
@pytest.mark.parametrize("text", ["", "# only a comment\n\n", "[gains]\n[surface]\n"])
def test_an_empty_scenario_file_is_refused(tmp_path, text):
    f = tmp_path / "empty.toml"
    f.write_text(text)
    with pytest.raises(fi.ParameterError, match=rf"^{re.escape(str(f))} defines nothing"):
        scenario.load(f)


def test_one_value_is_enough_for_a_scenario_file(tmp_path):
    f = tmp_path / "short.toml"
    f.write_text("duration = 0.5  # the rest: the defaults\n")
    assert scenario.load(f).build().task.duration == 0.5


def test_cli_refuses_an_empty_scenario_file(tmp_path, capsys):
    f = tmp_path / "empty.toml"
    f.write_text("# nothing yet\n")
    line = _cli_error(["run", str(f), "--out", "OUT"], capsys, tmp_path)
    assert line.startswith(f"fic: error: {f} defines nothing (no key with a value)")


# -- 5. the controller file's messages use its own key names -----------------------------------
ADM = "[admittance]\nmass = 200\ndamping = 1.2e4\nstiffness = 1.8e5\n"


@pytest.mark.parametrize(
    "text, message",
    [
        ("[admittance]\nmass = -1\ndamping_ratio = 1\nstiffness = 1.8e5\n",
         "[admittance] mass must be > 0, got -1.0"),
        ("[admittance]\nmass = [200, -1]\ndamping = 1e4\nstiffness = 1.8e5\n",
         "[admittance] mass[1] must be > 0, got -1.0"),
        ("[admittance]\nmass = 200\ndamping = -5\nstiffness = 1.8e5\n",
         "[admittance] damping must be > 0, got -5.0"),
        ("[admittance]\nmass = 200\ndamping = 5\nstiffness = -1\n",
         "[admittance] stiffness must be >= 0 (0: no stiffness), got -1.0"),
        ("[admittance]\nmass = [200, 200]\ndamping = [5, 5, 5]\nstiffness = 1\n",
         "[admittance] mass has 2 axis values, expected 1 or 3"),
        ("[admittance]\nmass = 1e-300\ndamping = 5\nstiffness = 1e5\n",
         "[admittance] mass must be in [0.001, 1e+06] kg on a translational axis"),
        (ADM + "[contact]\nmass = 0\n", "[contact] mass must be > 0, got 0.0"),
        (ADM + "[contact]\nstiffness = 0\n",
         "[contact] stiffness[0] = 0 (no stiffness) but the force loop"),
        ("[admittance]\nmass = 200\ndamping = 5\nstiffness = [1e5, 0]\n",
         "[admittance] stiffness[1] = 0 (no stiffness) but the force loop"),
        (ADM + "[force_limit]\nKF = -1\n", "[force_limit] KF must be >= 0"),
        (ADM + "[force_limit]\nalpha = [0.25, -1]\n", "[force_limit] alpha[1] must be >= 0"),
        (ADM + '[force_limit]\nKF = "40"\n',
         "[force_limit] KF must be a number or a list of numbers, got '40'"),
        ("[admittance]\nmass = 200\ndamping_ratio = -1\nstiffness = 1e5\n",
         "[admittance] damping_ratio must be > 0"),
    ],
)  # fmt: skip
def test_controller_file_errors_name_the_keys_written_in_the_file(tmp_path, text, message):
    from forceimpedance.studies.controller_file import load_controller

    f = tmp_path / "ctrl.toml"
    f.write_text(text)
    with pytest.raises(fi.ParameterError) as info:
        load_controller(f)
    text = str(info.value)
    assert text.startswith(message), text
    for internal in ("Mx", "Bx", "Kx", "Mf", "Bf", "Kf"):  # the names the file does not use
        assert internal not in text, text


def test_controller_file_names_the_rotational_range_of_a_contact_value(tmp_path):
    from forceimpedance.studies.controller_file import load_controller

    f = tmp_path / "ctrl.toml"
    # a rotational stiffness of 5e10 N m/rad in [contact], in its own units and key
    f.write_text("[admittance]\nmass = [200, 200, 200, 1, 1, 1]\ndamping = 40\n"
                 "stiffness = [1e5, 1e5, 1e5, 400, 400, 400]\n"
                 "[contact]\nstiffness = [1e5, 1e5, 1e5, 400, 400, 5e10]\n"
                 "[force_limit]\nKF = [40, 40, 40, 0, 0, 0]\n")  # fmt: skip
    with pytest.raises(fi.ParameterError, match=re.escape(
            "[contact] stiffness[5] must be at most 1e+10 N m/rad on a rotational axis")):
        load_controller(f)  # fmt: skip


@pytest.mark.parametrize(
    "args",
    [["run", "case1", "--set", "surface.stiffness=1e300", "--out", "OUT"],
     ["stability", "--Ke", "1e300", "--plant", "rcid"],
     ["stability", "--Ke", "1e300"]],  # fmt: skip
)
def test_an_absurd_surface_stiffness_is_bad_input(args, capsys, tmp_path):
    # was an internal error (exit 70: the pre-run check's eigenvalues of inf) or a message
    # about Bf, which the user never set
    message = _cli_error(args, capsys, tmp_path)
    assert re.search(r"stiffness must be in \[1, 1e\+12\] N/m|Ke must be in \[1, 1e\+12\] N/m",
                     message), message

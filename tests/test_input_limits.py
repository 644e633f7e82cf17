"""Input limits of the scenario and command-line layer: the step budget of a run, physical
ranges of masses, gains and periods, value types in data files, empty scenario files and
the controller file's messages in its own key names."""

import re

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


def test_cli_refuses_a_run_beyond_the_budget(tmp_path, capsys):
    line = _cli_error(["run", "case1", "--set", "rates.plant_dt=1e-7", "--out", "OUT"],
                      capsys, tmp_path)  # fmt: skip
    assert "4.1e+08 plant steps" in line and "budget of 3e+07" in line
    line = _cli_error(["demo", "--plant-dt", "1e-7", "--out", "OUT"], capsys, tmp_path)
    assert "6e+07 plant steps" in line and "budget of 3e+07" in line

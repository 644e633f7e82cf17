"""A compare suite's case may name a 1-dof scenario (plant = "1dof" with ``scenario``): the
comparison runs it as ``fic run`` does, with each controller, and refuses a scenario of
another plant or the suite's own 1-dof keys beside it."""

from __future__ import annotations

import numpy as np
import pytest

from forceimpedance.errors import ParameterError
from forceimpedance.studies import compare, scenario

SUITE = (
    'name = "scenarios"\n[[case]]\nname = "demo"\nplant = "1dof"\nscenario = "demo1dof"\n'
    'set = ["duration=2.0"]\nsteady = [1.5, 1.9]\n'
)


def test_a_1dof_scenario_is_a_compare_case(tmp_path):
    path = tmp_path / "suite.toml"
    path.write_text(SUITE)
    rows = compare.run_suite(path, controllers=["force_impedance", "impedance"])
    assert [(r["case"], r["controller"], r["status"]) for r in rows] == [
        ("demo", "force_impedance", "ok"), ("demo", "impedance", "ok")]  # fmt: skip
    # the paper's law in the comparison is the scenario's run
    run = scenario.load("demo1dof").with_overrides(["duration=2.0"]).build()
    r = scenario.simulate(run)
    t, fe = rows[0]["_trace"][:2]
    np.testing.assert_array_equal(fe, r.fe)
    assert rows[0]["steady_force_N"] == pytest.approx(
        float(r.fe[(r.t >= 1.5) & (r.t <= 1.9)].mean())
    )


@pytest.mark.parametrize(
    "case, match",
    [
        (
            'plant = "1dof"\nscenario = "case1"\n',
            "plant '1dof', but its scenario 'case1' is on plant 'rcid'",
        ),
        (
            'plant = "rcid"\nscenario = "demo1dof"\n',
            "plant 'rcid', but its scenario 'demo1dof' is on plant '1dof'",
        ),
        ('plant = "1dof"\nscenario = "demo1dof"\nstiffness = 1e5\n', "unknown key 'stiffness'"),
    ],
)
def test_a_scenario_case_of_the_wrong_plant_is_refused(tmp_path, case, match):
    path = tmp_path / "suite.toml"
    path.write_text(f'name = "bad"\n[[case]]\nname = "c"\n{case}')
    with pytest.raises(ParameterError, match=match):
        rows = compare.run_suite(path, controllers=["force_impedance"])
        raise ParameterError(rows[0]["status"])  # a row that stopped carries the reason

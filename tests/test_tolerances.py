"""The tolerances of the tests that assert noisy simulation metrics, checked against the
spread measured now (tests/spread.py): each is at least 3x what the metric moves under
perturbations that should not matter (other noise seeds, one ulp of Ke, the plant step
halved). A study (about 60 RCID runs), marked slow: run it after a change to the plant, the
sensors or a law, and on a new machine or new versions."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.studies import acceptance, scenario
from forceimpedance.studies.bandwidth import measure_inner_loop
from forceimpedance.studies.compare import Case, load_suite, run_case
from forceimpedance.studies.metrics import scenario_metrics

from . import spread
from .test_adaptive import ADAPTIVE_HUMP_MAX_N, ADAPTIVE_OVER_CAP_AFTER_S
from .test_cli import DOC_BANDWIDTH, PAPER_BANDWIDTH_REL, TABLE_TOL_COUPLING, TABLE_TOL_RAD_S
from .test_rcid_sim import half_step_tolerance

pytestmark = pytest.mark.slow


def _suite_runner(name, controller, keys):
    case = {c.name: c for c in load_suite()}[name]

    def run(over):
        data = {**case.data, "set": [*case.data.get("set", []), *over]}
        row = run_case(Case(case.name, case.plant, data), controller)
        return {k: row[k] for k in keys}

    return run


@pytest.mark.parametrize("name, ke", [("rcid_case1", 2e6), ("rcid_stiffness_1e5", 1e5),
                                      ("rcid_stiffness_1e6", 1e6)])  # fmt: skip
def test_adaptive_rcid_bounds_clear_three_spreads(name, ke):
    keys = ("force_max_N", "cap_violation_after_s")
    s = spread.measure(_suite_runner(name, "force_impedance_adaptive", keys),
                       spread.scenario_perturbations(1, ke, 1e-3))  # fmt: skip
    assert ADAPTIVE_HUMP_MAX_N - s.base["force_max_N"] >= 3.0 * s.of("force_max_N"), s.table()
    worst = s.range("cap_violation_after_s")[1]
    assert ADAPTIVE_OVER_CAP_AFTER_S[name] >= 3.0 * worst, s.table()


@functools.cache
def _scenario_spread(name):
    def run(over):
        sc = scenario.load(name)
        if over:
            sc = sc.with_overrides(list(over))
        built = sc.build()
        return scenario_metrics(simulate_rcid(built), built, sc.data["metrics"])

    return spread.measure(run, spread.scenario_perturbations(1, 2e6, 1e-3, seeds=6,
                                                             half_step=False))  # fmt: skip


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_half_step_tolerances_clear_three_spreads(name):
    s = _scenario_spread(name)
    for key, value in s.base.items():
        assert spread.covers(half_step_tolerance(name, key, value), s.of(key)), s.table([key])


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_acceptance_margins_clear_three_spreads(name):
    """The lines test_rcid_sim.py asserts of the paper's cases: each clears 3 spreads (case
    1's tracking-error line of 0.05 mm does not and is asserted at 0.061 mm there)."""
    s = _scenario_spread(name)
    for check in acceptance.ACCEPTANCE[name]:
        bound = 0.061 if check.metric == "free_space_error_after_mm" else check.bound(s.base)
        margin = bound - s.base[check.metric]
        assert spread.covers(margin, s.of(check.metric)), s.table([check.metric])


def test_inner_loop_tolerances_clear_three_spreads():
    run = scenario.load("case1").build()
    base = measure_inner_loop(run)
    half = measure_inner_loop(scenario.load("case1").with_overrides(
        ["rates.plant_dt=0.0005"]).build())  # fmt: skip
    assert spread.covers(TABLE_TOL_RAD_S, np.abs(half.bandwidth_rad_s - base.bandwidth_rad_s).max())
    assert spread.covers(TABLE_TOL_COUPLING, np.abs(half.coupling - base.coupling).max())
    others = [measure_inner_loop(run, seed=s) for s in (8, 9, 10, 11)]
    others.append(measure_inner_loop(scenario.load("case1").with_overrides(["seed=2"]).build()))
    bw = np.array([o.bandwidth_rad_s for o in others])
    worst = np.abs(bw - base.bandwidth_rad_s).max()
    assert spread.covers(PAPER_BANDWIDTH_REL * 400.0, worst)
    assert np.allclose(base.bandwidth_rad_s, list(DOC_BANDWIDTH.values()), atol=TABLE_TOL_RAD_S)

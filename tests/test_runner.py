"""One pattern over the plants: every plant's run is a description that simulates itself
(forceimpedance.sim.runner)."""

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.sim import OneDofRun, Run, simulate
from forceimpedance.studies import scenario


def _onedof(ctrl):
    return OneDofRun(ctrl, fi.ElasticSurface(2e6), fi.Waypoints((0.0, 0.5), (-1e-3, 2e-3)),
                     fd=100.0, duration=2.0, inner_loop=fi.InnerLoop("ideal"))  # fmt: skip


def test_a_onedof_run_is_simulate_1dof_and_is_not_advanced():
    ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1))
    run = _onedof(ctrl)
    first, again = simulate(run), simulate(run)
    direct = fi.simulate_1dof(fi.ForceImpedanceController(2e-3, fi.paper_impedance(1)),
                              run.surface, run.xd, fd=100.0, duration=2.0,
                              inner_loop=fi.InnerLoop("ideal"))  # fmt: skip
    for name in ("fe", "x", "acc_ref"):
        np.testing.assert_array_equal(first.signals[name], direct.signals[name])
        np.testing.assert_array_equal(again.signals[name], direct.signals[name])
    assert float(first.fe[-1]) == pytest.approx(100.0, abs=0.5)  # the cap (eq. 9)
    np.testing.assert_array_equal(ctrl.state_array, fi.ForceImpedanceController(
        2e-3, fi.paper_impedance(1)).state_array)  # the description's controller at rest
    with pytest.raises(fi.ParameterError, match="rec_every must be 1 for the 1-dof plant"):
        simulate(run, rec_every=2)


def test_every_plant_run_is_a_run_and_simulates_itself():
    rcid = scenario.load("case2").with_overrides(["duration=0.3"]).build()
    arm = scenario.load("arm_case1").with_overrides(["duration=0.05"]).build()
    onedof = _onedof(fi.ForceImpedanceController(2e-3, fi.paper_impedance(1)))
    assert [r.plant for r in (onedof, rcid, arm)] == ["1dof", "rcid", "arm"]
    assert all(isinstance(r, Run) for r in (onedof, rcid, arm))
    from forceimpedance.sim.rcid import simulate_rcid

    np.testing.assert_array_equal(simulate(rcid, rec_every=5).fe_z,
                                  simulate_rcid(rcid, rec_every=5).fe_z)  # fmt: skip
    assert simulate(arm).t.size == round(0.05 / arm.rates.inner_dt)  # every inner tick
    with pytest.raises(fi.ParameterError, match="run must be a run description .* got dict"):
        simulate({"plant": "rcid"})

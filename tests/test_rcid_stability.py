"""The RCID-axis model's stability boundary against the RCID simulation (general case)."""

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.analysis.rcid_axis import kf_max_rcid
from forceimpedance.plants.rcid.params import RCIDParams, Sensors
from forceimpedance.plants.rcid.surface import Surface
from forceimpedance.sim.rcid import RCIDRun, RCIDTask, simulate_rcid

PAPER = fi.paper_impedance(6)
GENERAL_FREE = fi.Impedance([100.0] * 3 + [1.0] * 3, [8e3] * 3 + [40.0] * 3,
                            [2.5e5] * 3 + [400.0] * 3)  # fmt: skip
QUIET = RCIDParams(sensors=Sensors(enabled=False))  # noise does not move the boundary


def envelope(free, KF, Ke, duration=10.0):
    """Force-error envelope after a 10 N step in fd at 3 s, flat surface, force-limited:
    (max over 5 to 4 s before the end, max over the last second) [N]."""
    task = RCIDTask(
        x=fi.Waypoints((0.0,), (0.0,)),
        z=fi.Waypoints((0.5, 1.5), (-1e-3, 3e-3)),
        fd=fi.Waypoints((0.0, 3.0, 3.001), (100.0, 100.0, 110.0)),
        duration=duration,
    )
    res = simulate_rcid(RCIDRun(task, Surface(Ke), free, PAPER, KF=KF, device=QUIET))
    err = np.abs(res.fe_z - 110.0)
    t = res.t
    return err[(t > duration - 5) & (t < duration - 4)].max(), err[t > duration - 1].max()


@pytest.mark.parametrize("free", [GENERAL_FREE], ids=["general: Mx 100, Kx 2.5e5"])
def test_rcid_boundary_matches_the_axis_model_within_5pct(free):
    kmax = kf_max_rcid(free, PAPER, 2e6, QUIET)
    assert 20.0 < kmax < 500.0
    early, late = envelope(free, 0.95 * kmax, 2e6)
    assert late < early
    early, late = envelope(free, 1.05 * kmax, 2e6)
    assert late > early or late > 20.0


def test_rcid_axis_model_is_far_more_tolerant_than_the_gaa_model():
    # The light platform with the measured contact force fed forward through fast actuators
    # damps the contact mode; the Gaa(s) model of the same bandwidth has no such term.
    from forceimpedance.analysis.discrete import kf_max_discrete

    one = fi.paper_impedance(1)
    gaa = kf_max_discrete(one, one, 2e6, 2e-3, 1e-3, fi.InnerLoop("first_order", 400.0))
    assert kf_max_rcid(PAPER, PAPER, 2e6) > 3 * gaa

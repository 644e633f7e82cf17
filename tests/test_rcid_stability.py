"""The RCID-axis model's stability boundary against the RCID simulation (general case)."""

import warnings

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance import LawConfig
from forceimpedance.analysis.rcid_axis import kf_max_rcid
from forceimpedance.plants.rcid.params import RCIDParams, Sensors
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.sim.rcid import RCIDRun, RCIDTask, simulate_rcid

PAPER = fi.paper_impedance(6)
GENERAL_FREE = fi.Impedance([100.0] * 3 + [1.0] * 3, [8e3] * 3 + [40.0] * 3,
                            [2.5e5] * 3 + [400.0] * 3)  # fmt: skip
QUIET = RCIDParams(sensors=Sensors(enabled=False))  # noise does not move the boundary


def envelope(free, KF, Ke, duration=14.0):
    """Force-error envelope after a 10 N step in fd at 3 s, flat surface, force-limited:
    (max over 4 to 5 s, max over the last second) [N], and the run's contact status."""
    task = RCIDTask(
        x=fi.Waypoints((0.0,), (0.0,)),
        z=fi.Waypoints((0.5, 1.5), (-1e-3, 3e-3)),
        fd=fi.Waypoints((0.0, 3.0, 3.001), (100.0, 100.0, 110.0)),
        duration=duration,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fi.UnstableContactWarning)  # returned instead
        res = simulate_rcid(RCIDRun(task, ProfiledSurface(Ke), free, PAPER, LawConfig(KF=KF),
                                    device=QUIET))
    err = np.abs(res.fe_z - 110.0)
    t = res.t
    return err[(t >= 4.0) & (t < 5.0)].max(), err[t > duration - 1].max(), res.contact_status


@pytest.mark.parametrize("free", [GENERAL_FREE], ids=["general: Mx 100, Kx 2.5e5"])
def test_rcid_boundary_matches_the_axis_model_within_5pct(free):
    """The axis model's bound (68.4 1/s) checked by the simulated growth or decay of the
    force error between 4-5 s and 13-14 s. Measured: 8.39 -> 0.92 N at 0.95 kmax (the
    model's radius gives 0.70 per s; the decay floors near 0.9 N from 8 s on: with the
    sensors off, what is left is quantisation, the 16-bit DAC's); 33.8 -> 48.6 N (x1.44) at
    1.05 kmax. The simulated boundary lies a little above the model's, at ~1.04 kmax
    (1.02 kmax still decays, x0.85 per s), so the growth at 1.05 is slow, ~4 % per s
    instead of the model's 41 %.
    Thresholds: x0.5 (decaying) and x1.15 (growing): a simulated boundary above ~1.045
    kmax, or below 0.95, fails."""
    kmax = kf_max_rcid(free, PAPER, 2e6, QUIET)
    early, late, status = envelope(free, 0.95 * kmax, 2e6)
    assert late < 0.5 * early  # decaying
    assert status.ok, status.describe()  # the run-time detector agrees (x0.7 a second)
    early, late, status = envelope(free, 1.05 * kmax, 2e6)
    assert late > 1.15 * early  # growing
    assert status.status == "limit_cycle", status.describe()  # slowly: 4 % a second


def test_rcid_axis_model_is_far_more_tolerant_than_the_gaa_model():
    # The light platform with the measured contact force fed forward through fast actuators
    # damps the contact mode; the Gaa(s) model of the same bandwidth has no such term.
    from forceimpedance.analysis.discrete import kf_max_discrete

    one = fi.paper_impedance(1)
    gaa = kf_max_discrete(one, one, 2e6, 2e-3, 1e-3, fi.InnerLoop("first_order", 400.0))
    assert kf_max_rcid(PAPER, PAPER, 2e6) > 3 * gaa


def test_designed_rcid_keeps_the_cap_at_2e7(rcid_run):
    """`fic design --plant rcid --ke-min 1e5 --ke-max 2e7`: at the paper's rates no contact
    dynamics keep a positive KF stable for Ke in ~1.33e7..2.15e7 N/m (the inner loop's band,
    the same for every candidate), so the design says so and proposes the first faster rates
    that have one: a 2 kHz inner loop, the paper's contact dynamics and KF = 78 1/s (worst
    bound 156 1/s over 1e5..2.5e7 N/m, gain margin 2). Simulated, case 1 at 2e7 N/m with
    that design keeps the cap: hump force 105.1 N measured (acceptance: <= 1.15 fd; the
    paper's gains at the paper's rates: ~500 N, the strict xfail of test_rcid_sim.py)."""
    from forceimpedance.analysis.design import design_contact
    from forceimpedance.analysis.loop_model import LoopModel
    from forceimpedance.studies import acceptance

    d = design_contact(PAPER, PAPER, 1e5, 2e7, LoopModel.for_plant("rcid"), n=13)
    assert not d.feasible and len(d.infeasible) == 1
    lo, hi = d.infeasible[0]
    assert 1.2e7 < lo < 1.45e7 and 2.0e7 < hi < 2.3e7  # the band holds 2e7
    alt = d.alternative
    assert alt is not None and alt.loop.inner_dt == 5e-4 and alt.loop.controller_dt == 2e-3
    c, KF = alt.contact, alt.design.KF
    lists = [
        f"gains.{name}=[{', '.join([repr(float(x))] * 3 + [repr(r)] * 3)}]"
        for name, x, r in (("Mf", c.M[0], 1.0), ("Bf", c.B[0], 40.0), ("Kf", c.K[0], 400.0))
    ]
    _, _, m = rcid_run("case1", "surface.stiffness=2e7", "rates.plant_dt=2.5e-4",
                       "rates.inner_dt=5e-4", "inner_loop.period=5e-4", f"gains.KF={KF!r}",
                       *lists)  # fmt: skip
    assert not acceptance.failed("case1", m, only=("hump_force_max_N", "flat_force_error_pct"))
    assert m["hump_force_max_N"] < 1.1 * m["force_limit_N"]  # measured 1.051 fd


@pytest.mark.slow
@pytest.mark.parametrize("Ke, contact, holds", [
    (1.5e7, PAPER, False),
    (1.5e7, fi.Impedance([800.0] * 3 + [1.0] * 3, [1.27e5] * 3 + [40.0] * 3,
                         [1.8e5] * 3 + [400.0] * 3), False),
    (2.5e7, PAPER, True),
], ids=["1.5e7 paper", "1.5e7 Mf 800 Bf 1.27e5", "2.5e7 paper"])  # fmt: skip
def test_the_rcid_band_is_the_inner_loops(Ke, contact, holds, rcid_run):
    """The axis model's band (1.33e7..2.15e7 N/m at 1 kHz) does not depend on the contact
    dynamics, and above it the paper's gains hold the cap again. Measured (case 1, 0.25 ms
    plant step): hump force 780 N (paper) and 677 N (Mf 800 kg, Bf 1.27e5 N s/m, KF 10) at
    1.5e7 N/m; 107.6 N at 2.5e7 N/m with the paper's gains."""
    from forceimpedance.studies import acceptance

    extra = []
    if contact is not PAPER:
        extra = [f"gains.{n}=[{', '.join(repr(float(x)) for x in getattr(contact, n[0]))}]"
                 for n in ("Mf", "Bf", "Kf")] + ["gains.KF=10.0"]  # fmt: skip
    _, _, m = rcid_run("case1", f"surface.stiffness={Ke}", "rates.plant_dt=2.5e-4", *extra)
    failed = acceptance.failed("case1", m, only=("hump_force_max_N",))
    assert (not failed) == holds, m["hump_force_max_N"]

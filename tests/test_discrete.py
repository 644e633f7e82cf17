"""Discrete-time stability (z-domain) against the 1-dof simulator and the continuous bounds."""

import warnings

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance import analysis as an
from forceimpedance.analysis.discrete import discrete_loop, kf_max_discrete

from .conftest import KE
from .test_simulation import equilibrium

IDEAL = fi.InnerLoop("ideal")
SECOND = fi.InnerLoop("second_order", 400.0)


def envelope(free, contact, KF, inner, rates, duration=8.0):
    """Force-error envelope after a 10 N step in fd from equilibrium: (maximum over the
    second 4 s before the end, maximum over the last second) [N]. A growing critical mode
    raises the second; once it grows into a limit cycle (the integrator or the contact
    saturates) the envelope stays large instead."""
    xd = 10e-3
    x0, x_delta, u = equilibrium(contact, xd, 100.0)
    c = fi.ForceImpedanceController(rates.controller_dt, free, contact, KF=KF)
    c.reset(x_delta=x_delta, u_push=u)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fi.StabilityWarning)
        r = fi.simulate_1dof(c, fi.ElasticSurface(KE), xd, fd=fi.Step(0.0, 100.0, 110.0),
                             duration=duration, rates=rates, inner_loop=inner, x0=x0)  # fmt: skip
    err = np.abs(r.fe - 110.0)
    late = err[r.t > duration - 1.0].max()
    early = err[(r.t > duration - 5.0) & (r.t < duration - 4.0)].max()
    return early, late


CASES = [
    ("equal, ideal", fi.paper_impedance(1), fi.paper_impedance(1), IDEAL),
    ("equal, 400 rad/s", fi.paper_impedance(1), fi.paper_impedance(1), SECOND),
    ("general, ideal", fi.Impedance(100.0, 8e3, 2.5e5), fi.Impedance(200.0, 1.2e4, 1.8e5), IDEAL),
]


@pytest.mark.parametrize("label, free, contact, inner", CASES, ids=[c[0] for c in CASES])
def test_predicted_boundary_matches_simulation_within_5pct(label, free, contact, inner):
    rates = fi.Rates()  # the real rates: 0.1 ms plant, 1 kHz inner loop, 500 Hz controller
    kmax = kf_max_discrete(free, contact, KE, rates.controller_dt, rates.inner_dt, inner)
    assert 0.0 < kmax < an.kf_max(free, contact, KE, 0, inner)  # sampling costs stability
    early, late = envelope(free, contact, 0.95 * kmax, inner, rates)
    assert late < early and late < 1.0  # decaying
    early, late = envelope(free, contact, 1.05 * kmax, inner, rates)
    assert late > early or late > 5.0  # growing, or grown into a limit cycle


def test_discrete_bound_tends_to_the_continuous_one(paper_axis):
    cont = an.kf_bound_eq16(200.0, 1.2e4, 1.8e5, KE)
    errs = [abs(kf_max_discrete(paper_axis, paper_axis, KE, t, t) / cont - 1) for t in (1e-3, 1e-4)]
    assert errs[1] < errs[0] / 5 and errs[1] < 0.02


def test_gain_margin_equals_the_kf_ratio(paper_axis):
    dl = discrete_loop(paper_axis, paper_axis, 40.0, KE)
    kmax = kf_max_discrete(paper_axis, paper_axis, KE)
    m = dl.margins()
    assert m["gain_margin"] == pytest.approx(kmax / 40.0, rel=1e-3)
    assert 0.0 < m["phase_margin_deg"] < 180.0


def test_computation_delay_lowers_the_bound(paper_axis):
    no_delay = kf_max_discrete(paper_axis, paper_axis, KE)
    delayed = kf_max_discrete(paper_axis, paper_axis, KE, delay=True)
    assert delayed < no_delay


def test_stiff_surface_is_unstable_at_500hz_without_force_loop(paper_axis):
    # the impedance alone at 2e7 N/m: discrete bound 0 (cf. tests/test_simulation.py)
    assert kf_max_discrete(paper_axis, paper_axis, 2e7) == 0.0
    assert kf_max_discrete(paper_axis, paper_axis, 2e7, 2e-4, 2e-4) > 0.0


def _impedance(w, zeta=1.0, mass=200.0):
    return fi.Impedance(mass, 2.0 * zeta * mass * w, mass * w * w)


def test_stable_dynamics_window_edges_in_simulation():
    from forceimpedance.analysis.design import stable_dynamics_window

    lo, hi = stable_dynamics_window(200.0, 1.0, 1e4, 1e7)
    assert 1.0 < lo < 30.0 < hi  # the paper's 30 rad/s lies inside, near the slow edge
    # a wider stiffness range can only narrow the window
    lo6, hi6 = stable_dynamics_window(200.0, 1.0, 1e4, 1e6)
    assert lo6 <= lo and hi6 >= hi
    # the slow edge is set by the stiffest surface: check it on the 1-dof simulator at 1e7 N/m
    # (impedance only, ideal inner loop, 500 Hz), 0.9x and 1.1x the edge
    stds = []
    for w in (0.9 * lo, 1.1 * lo):
        imp = _impedance(w)
        c = fi.NewImpedanceController(2e-3, imp, imp)
        xd = fi.Waypoints((0.0, 1.0), (-2e-4, 2e-4))
        r = fi.simulate_1dof(c, fi.ElasticSurface(1e7), xd, duration=4.0, inner_loop=IDEAL)
        stds.append(r.window(3.0, 4.0).fe.std())
    assert stds[0] > 1.0 > 1e3 * stds[1]  # sustained oscillation below the edge, none above

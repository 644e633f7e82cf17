"""Discrete-time stability (z-domain) against the 1-dof simulator and the continuous bounds."""

import cmath
import math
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
    """Force-error envelope after a 10 N step in fd from equilibrium: (maximum over 1 to 2 s,
    maximum over the last second) [N]. A growing critical mode raises the second; once it
    grows into a limit cycle (the contact lost: the ideal-inner-loop cases at 1.05 kmax
    settle at 155-181 N) the envelope stays large."""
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
    early = err[(r.t >= 1.0) & (r.t < 2.0)].max()
    return early, late, r.contact_status.status


CASES = [
    ("equal, ideal", fi.paper_impedance(1), fi.paper_impedance(1), IDEAL),
    ("equal, 400 rad/s", fi.paper_impedance(1), fi.paper_impedance(1), SECOND),
    ("general, ideal", fi.Impedance(100.0, 8e3, 2.5e5), fi.Impedance(200.0, 1.2e4, 1.8e5), IDEAL),
]


@pytest.mark.parametrize("label, free, contact, inner", CASES, ids=[c[0] for c in CASES])
def test_predicted_boundary_matches_simulation_within_5pct(label, free, contact, inner):
    rates = fi.Rates()  # the real rates: 0.1 ms plant, 1 kHz inner loop, 500 Hz controller
    kmax = kf_max_discrete(free, contact, KE, rates.controller_dt, rates.inner_dt, inner)
    assert kmax < an.kf_max(free, contact, KE, 0, inner)  # sampling costs stability
    # Over the 6 s between the windows the slowest case (400 rad/s inner loop, kmax 6.2 1/s)
    # has its critical mode's radius rho^(6 s / Tc) = 0.50 at 0.95 kmax and 1.99 at 1.05
    # kmax (measured: 0.47 and 1.99); the ideal-loop cases decay by ~1e-3 and grow into a
    # limit cycle ~4-5x the early envelope. Thresholds 0.7 and 1.5 keep a margin for the
    # ripple of a maximum over a window; a true boundary more than ~3 % from the predicted
    # one in the slowest case, or 5 % in any, fails one of them.
    early, late, status = envelope(free, contact, 0.95 * kmax, inner, rates)
    assert late < 0.7 * early  # decaying
    assert status == "ok"  # the run-time detector agrees on both sides of the boundary
    early, late, status = envelope(free, contact, 1.05 * kmax, inner, rates)
    assert late > 1.5 * early  # growing
    assert status != "ok"


def test_discrete_bound_tends_to_the_continuous_one(paper_axis):
    cont = an.kf_bound_eq16(200.0, 1.2e4, 1.8e5, KE)
    errs = [abs(kf_max_discrete(paper_axis, paper_axis, KE, t, t) / cont - 1) for t in (1e-3, 1e-4)]
    assert errs[1] < errs[0] / 5 and errs[1] < 0.02


def test_gain_margin_equals_the_kf_ratio(paper_axis):
    dl = discrete_loop(paper_axis, paper_axis, 40.0, KE)
    kmax = kf_max_discrete(paper_axis, paper_axis, KE)
    m = dl.margins()
    assert m["gain_margin"] == pytest.approx(kmax / 40.0, rel=1e-3)
    # The phase margin against the continuous loop, by hand from eq. 15's cubic
    # s (Md s^2 + Bd s + Kd + Ke) + KF Ke: L(s) = KF Ke / (s (Md s^2 + Bd s + Kd + Ke)),
    # crossing |L| = 1 at 42.3 rad/s with 74.4 deg. The sampled loop crosses at nearly the
    # same frequency (w T = 0.085) and loses phase: the hold's half period alone costs
    # w T / 2 = 2.4 deg; measured 72.4 deg. Bound: between no loss and one whole period.
    from scipy.optimize import brentq

    kf, md, bd, kd = 40.0, 200.0, 1.2e4, 1.8e5

    def loop(w):
        s = 1j * w
        return kf * KE / (s * (md * s * s + bd * s + kd + KE))

    wc = brentq(lambda w: abs(loop(w)) - 1.0, 1.0, 1e4)
    pm = 180.0 + math.degrees(cmath.phase(loop(wc)))
    assert m["gain_crossover_rad_s"] == pytest.approx(wc, rel=0.01)
    lag = math.degrees(wc * 2e-3)
    assert pm - lag < m["phase_margin_deg"] < pm


def test_computation_delay_lowers_the_bound(paper_axis):
    no_delay = kf_max_discrete(paper_axis, paper_axis, KE)
    delayed = kf_max_discrete(paper_axis, paper_axis, KE, delay=True)
    assert delayed < no_delay


def test_stiff_surface_is_unstable_at_500hz_without_force_loop(paper_axis):
    # the impedance alone at 2e7 N/m: discrete bound 0 (cf. tests/test_simulation.py)
    assert kf_max_discrete(paper_axis, paper_axis, 2e7) == 0.0
    # at 5 kHz a bound exists, below eq. 16's 60.5 1/s by a loss first order in T (measured
    # 50.2 at 0.2 ms, 55.3 at 0.1 ms, 57.9 at 0.05 ms: -2.7 w T with w = 318 rad/s): the
    # Richardson extrapolation 2 k(T/2) - k(T) removes it and gives eq. 16 within 1 % (0.2 %).
    k1 = kf_max_discrete(paper_axis, paper_axis, 2e7, 2e-4, 2e-4)
    k2 = kf_max_discrete(paper_axis, paper_axis, 2e7, 1e-4, 1e-4)
    assert 2.0 * k2 - k1 == pytest.approx(an.kf_bound_eq16(200.0, 1.2e4, 1.8e5, 2e7), rel=0.01)


def _impedance(w, zeta=1.0, mass=200.0):
    return fi.Impedance(mass, 2.0 * zeta * mass * w, mass * w * w)


def test_stable_dynamics_window_edges_in_simulation():
    from forceimpedance.analysis.design import stable_dynamics_window

    lo, hi = stable_dynamics_window(200.0, 1.0, 1e4, 1e7)
    assert lo < 30.0 < hi  # the paper's 30 rad/s lies inside, near the slow edge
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
    # the fast edge (463 rad/s, w Tc = 0.93) is the sampled free-space loop's, at every Ke:
    # in free space a 1 mm step of the reference is tracked exactly at 0.9x the edge and
    # diverges at 1.1x (the analysis's radius there 1.051 per period: x131 in 0.2 s)
    errs = []
    for w in (0.9 * hi, 1.1 * hi):
        imp = _impedance(w)
        c = fi.NewImpedanceController(2e-3, imp, imp)
        xd = fi.Waypoints((0.0, 0.1), (0.0, 1e-3))
        far = fi.ElasticSurface(1e4, offset=fi.Constant(1.0))  # never touched
        r = fi.simulate_1dof(c, far, xd, duration=0.4, inner_loop=IDEAL)
        e = np.abs(r.x - r.xd)
        errs.append((e[(r.t >= 0.1) & (r.t < 0.2)].max(), e[r.t >= 0.3].max()))
    assert errs[0][1] < 1e-9  # settled: the step fully tracked
    assert errs[1][1] > 10.0 * errs[1][0]  # growing

"""The force's excess over the cap on a part that stiffens under a held reference
(:mod:`forceimpedance.analysis.ramp`, issue 24): the bound against simulations at three
ramp rates, with the paper's law and the adaptive law.

The press: the 1-dof plant with an ideal inner loop, stepped here at the controller period
(exact double integrator under the held acceleration, as ``tests/test_adaptive.py``), the
reference at 10 mm/s from 2 mm before the surface to 10 mm into it (180 N static on
2e4 N/m, 3.6 fd), 0.1 N of force noise; from 3 s (the cap settled: 50.00 N) Ke rises
linearly at ``rate`` for 1.5 s. Measured excess over fd = 50 N (noise seed 1; seeds 2 and 3
move it by at most 0.065 N):

==========  ==============  ===========  ==============  ===========================
rate N/m/s  bound (paper)   paper's law  adaptive law    estimate at lam = 15 1/s
==========  ==============  ===========  ==============  ===========================
3e3         1.746 N         1.492 N      0.527 N         0.454 N
1e4         6.338 N         4.346 N      1.769 N         1.548 N
3e4         25.47 N         10.77 N      5.089 N         4.940 N
==========  ==============  ===========  ==============  ===========================

The bound is loose by 1.17, 1.46 and 2.37 with the paper's law (the excess falls as the part
stiffens: the bound is the ramp's start). The adaptive law's excess is below the paper's
bound; the reduced model with its bandwidth (15 1/s) is an estimate, not a bound: the
simulation exceeds it by 3 to 16 % (the contact mode's lag, outside the first-order model).
"""

import math

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.analysis.ramp import (
    linear_ramp_excess_bound,
    quasi_steady_excess,
    ramp_excess_bound,
)
from forceimpedance.controllers import build_controller

T = 2e-3  # s, the controller period (500 Hz)
FD = 50.0  # N
KD = 1.8e5  # N/m, the paper's Kd
KF = 40.0  # 1/s, the paper's KF
KE0 = 2e4  # N/m, the part when the ramp starts
T_RAMP, RAMP_LEN = 3.0, 1.5  # s
RATES = (3e3, 1e4, 3e4)  # N/m/s
LOOSE = 3.0  # the bound is at most this factor over the simulated excess (measured 2.37)


def _press(law, rate, seed=1, noise=0.1):
    """The largest true force over fd [N] from the ramp's start on, and the mean force over
    the 0.5 s before it [N]."""
    imp = fi.paper_impedance(1)
    options = {"force_noise": noise} if law == "force_impedance_adaptive" else {}
    ctrl = build_controller(law, T, imp, imp, options)
    rng = np.random.default_rng(seed).normal(0.0, noise, int((T_RAMP + RAMP_LEN) / T))
    x, v = -2e-3, 0.0
    f = np.zeros(rng.size)
    for i in range(rng.size):
        t = i * T
        xd = min(-2e-3 + 0.01 * t, 0.010)
        ke = KE0 + rate * min(max(t - T_RAMP, 0.0), RAMP_LEN)
        f[i] = ke * x if x > 0.0 else 0.0
        a = float(ctrl.step(x=x, v=v, fe=f[i] + rng[i], xd=xd, vd=0.01 if xd < 0.010 else 0.0,
                            fd=FD).acc_ref[0])  # fmt: skip
        x, v = x + v * T + 0.5 * a * T * T, v + a * T
    ramp = np.arange(rng.size) * T >= T_RAMP
    before = (np.arange(rng.size) * T >= T_RAMP - 0.5) & ~ramp
    return float(f[ramp].max() - FD), float(f[before].mean())


def test_bound_closed_form_and_sampled_agree():
    """The linear ramp's closed form (its start) is the largest quasi-steady excess sampled
    over the ramp, and the rate over the bandwidth for slow ramps; a ramp as fast as the
    loop has no bound."""
    for rate in RATES:
        got = ramp_excess_bound(FD, KD, KF, lambda t, rate=rate: KE0 + rate * t, 0.0, RAMP_LEN)
        assert got == pytest.approx(linear_ramp_excess_bound(FD, KD, KF, KE0, rate), rel=1e-12)
    r = 1.0 / KE0 * KD / (KD + KE0)  # 1 N/m/s: Ks's relative rate [1/s]
    assert linear_ramp_excess_bound(FD, KD, KF, KE0, 1.0) == pytest.approx(
        FD * r / (KF * KE0 / (KD + KE0)), rel=1e-4)
    assert math.isinf(linear_ramp_excess_bound(FD, KD, KF, KE0, KF * KE0**2 / KD))


@pytest.mark.parametrize("rate", RATES)
def test_paper_law_excess_within_the_bound(rate):
    """The paper's law: the simulated excess is under the bound and the bound over it by at
    most LOOSE (measured 1.17 / 1.46 / 2.37; the smallest margin to the bound, 0.25 N, is
    19x the seeds' spread); the cap was settled when the ramp started (within 0.1 N of fd:
    0.02 N measured)."""
    bound = linear_ramp_excess_bound(FD, KD, KF, KE0, rate)
    excess, before = _press("force_impedance", rate)
    assert before == pytest.approx(FD, abs=0.1)
    assert excess <= bound
    assert bound <= LOOSE * excess


@pytest.mark.parametrize("rate", RATES)
def test_adaptive_law_excess_under_the_paper_bound(rate):
    """The adaptive law on the same ramps: under the paper's bound, and within -10 % .. +30 %
    of the reduced model's estimate with its bandwidth of 15 1/s (measured +3 .. +16 %; the
    estimate is not a bound)."""
    excess, before = _press("force_impedance_adaptive", rate)
    assert before == pytest.approx(FD, abs=0.1)
    assert excess <= linear_ramp_excess_bound(FD, KD, KF, KE0, rate)
    estimate = float(quasi_steady_excess(FD, KD, KF, KE0, rate, lam=15.0))
    assert 0.9 * estimate <= excess <= 1.3 * estimate

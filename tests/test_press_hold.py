"""The RCID's press-and-hold case of the contact suite (``rcid_press_hold``, issue 24): case 1
without hump or slide, the reference from 5 mm above the 2e6 N/m surface to 1.5 mm into it
(248 N static, 2.5 fd = 100 N), held; settling in the 5 % band.

Spread measured (seeds 1..4 and one ulp of Ke, ``tests/spread.py``'s perturbations):
settle 0.266 .. 0.396 s with the paper's law, 0.318 .. 0.354 s with the adaptive law; the
steady force 99.86 .. 100.07 N; the adaptive law 0 s over the cap after 0.2 s in every run.
The 2 % band (2 N) is not held (settle 2 % 0.56 .. 2.19 s: the DAC's dead band and the
sensors' noise at 2e6 N/m), which is why the case's settling band is 5 %."""

import pytest

from forceimpedance.studies.compare import load_suite, run_case

FD = 100.0  # N, case 1's limit
KS = 1.8e5 * 2e6 / (1.8e5 + 2e6)  # N/m, the impedance in series with the surface
DEPTH = 1.5e-3  # m, the reference's penetration when held


@pytest.fixture(scope="module")
def case():
    return {c.name: c for c in load_suite()}["rcid_press_hold"]


def test_the_case_presses_past_the_limit_and_holds(case):
    """The impedance alone settles at the reference's static force, 2.5 x the limit (the
    case does ask the force loop to cap): within 1 % of Ks x 1.5 mm (measured 248.13 N
    against 248.12 N)."""
    assert case.plant == "rcid"
    row = run_case(case, "impedance")
    assert row["status"] == "ok"
    assert row["steady_force_N"] == pytest.approx(KS * DEPTH, rel=0.01)
    assert KS * DEPTH > 2.4 * FD


@pytest.mark.parametrize("law, settle_max", [
    # the goal, 0.5 s (measured 0.318 .. 0.354 s: 7x the spread of 0.022 s clear)
    ("force_impedance_adaptive", 0.5),
    # the paper's law: measured 0.266 .. 0.396 s, base 0.278 s + 3 x its spread 0.118 s
    ("force_impedance", 0.65),
])  # fmt: skip
def test_capped_force_settles_in_the_5pct_band(case, law, settle_max):
    """The force is held at fd: steady force within 1 N (1 % of fd; 0.2 N of spread, 5x
    clear) and settled in the 5 % band within ``settle_max`` of the moment the reference's
    static force reaches fd (0.10 s after first contact); the adaptive law is never over
    1.05 fd + 1 N after 0.2 s of contact."""
    row = run_case(case, law)
    assert row["status"] == "ok" and row["contact_status"] == "ok"
    assert row["steady_force_N"] == pytest.approx(FD, abs=1.0)
    assert row["settling_s"] <= settle_max
    assert row["settling_start_s"] == pytest.approx(0.10, abs=0.01)
    if law == "force_impedance_adaptive":
        assert row["cap_violation_after_s"] == 0.0

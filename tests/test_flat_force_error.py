"""case 1's ``flat_force_error_pct`` is reported only where it is defined: on a flat whose
force is not at the cap (the impedance prediction and the measured mean below the window's
smallest fd by more than the cap band, 5 % of fd + 1 N). Where the force is capped the
flat's force is fd, not the impedance's, and its distance to the prediction means nothing
(it was reported, e.g. 42.7 %); with both flats capped the metric is None (undefined, as
the acceptance reads it)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from forceimpedance.studies import acceptance
from forceimpedance.studies.metrics import case1_metrics

KE, KD = 2e6, 1.8e5
CENTER, WIDTH = 0.1, 0.02  # hump [m]
BEFORE, AFTER = (0.06, 0.085), (0.115, 0.14)  # the flats' windows of the tool tip [m]


def _run_and_result(depth: float, f_before: float, f_after: float, fd_before: float,
                    fd_after: float):  # fmt: skip
    """A synthetic case-1 run: the tool slides x = 0 .. 0.2 m over 2 s at ``depth`` [m]
    below the flat surface (z0 = 0), the force [N] and the limit fd [N] set per flat."""
    t = np.linspace(0.0, 2.0, 2001)
    x = 0.1 * t
    z = np.full_like(t, depth)
    fe = np.where(x < 0.5 * (BEFORE[1] + CENTER - 0.5 * WIDTH), f_before, f_after)
    fe[np.abs(x - CENTER) < 0.5 * WIDTH] = min(fd_before, fd_after)
    fd = np.where(x < CENTER, fd_before, fd_after)
    zero = np.zeros_like(t)
    r = SimpleNamespace(t=t, fe_z=fe, fd=fd, tip_x=x, tip_y=zero, tip_z=z, xd_x=x, xd_y=zero,
                        xd_z=z)  # fmt: skip
    run = SimpleNamespace(
        surface=SimpleNamespace(stiffness=KE, z0=0.0, hump_width=WIDTH, hump_center=CENTER),
        contact=SimpleNamespace(K=np.array([0.0, 0.0, KD])),
        task=SimpleNamespace(z=SimpleNamespace(values=(0.0, depth))),
    )
    return r, run


def test_below_the_cap_the_flat_force_error_is_the_distance_to_the_prediction():
    depth = 0.3e-3
    prediction = KD * KE / (KD + KE) * depth  # 49.5 N, well under fd = 100 N
    m = case1_metrics(*_run_and_result(depth, 50.0, 49.5, 100.0, 100.0))
    assert m["impedance_prediction_N"] == pytest.approx(prediction)
    assert m["flat_force_error_pct"] == pytest.approx(100 * (50.0 - prediction) / prediction)


def test_capped_flats_have_no_flat_force_error():
    """3 mm deep, the prediction is 495 N against fd = 100 N: the flats sit at the cap;
    the error (79.8 % before) is undefined, None, and the acceptance line with it."""
    m = case1_metrics(*_run_and_result(3e-3, 100.0, 100.0, 100.0, 100.0))
    assert m["flat_force_N"] == pytest.approx(100.0)
    assert m["flat_force_error_pct"] is None
    assert acceptance.failed("case1", m, only=("flat_force_error_pct",)) == []
    # the force at the cap though the prediction is below it (95 N against 100 N): capped
    m = case1_metrics(*_run_and_result(3e-3 * 95.0 / 495.0, 100.0, 100.0, 100.0, 100.0))
    assert m["flat_force_error_pct"] is None


def test_one_capped_flat_leaves_the_error_of_the_other():
    """fd drops to 30 N after the hump: the flat after it is capped (49.5 N predicted),
    the one before is not: the error is the flat before's alone."""
    depth = 0.3e-3
    prediction = KD * KE / (KD + KE) * depth
    m = case1_metrics(*_run_and_result(depth, 51.0, 30.0, 100.0, 30.0))
    assert m["flat_force_error_pct"] == pytest.approx(100 * (51.0 - prediction) / prediction)

"""The interactive commands' fast paths give the numbers of the slow ones, bit for bit, and
load only what they need (issue 28): the law's step interpreted for its linear maps, the
gain searches side by side, Gaa(s) without python-control, the analysis without
python-control, the RCID model or pyplot."""

import subprocess
import sys

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.analysis import discrete, rcid_axis
from forceimpedance.analysis._contact_search import any_stable
from forceimpedance.analysis.continuous import gaa_polynomials
from forceimpedance.analysis.design import design_kf, stable_dynamics_window
from forceimpedance.analysis.loop_model import (
    LoopModel,
    sampled_has_stable_gain,
    sampled_kf_max,
    sampled_kf_max_grid,
    sampled_stable,
    sampled_stable_grid,
)
from forceimpedance.controllers.gains import GAIN_RANGES
from forceimpedance.controllers.linear import linear_maps, step_once

PAPER = fi.paper_impedance(1)
KES = np.geomspace(1e3, 1e9, 25)


def _controllers():
    yield fi.ForceImpedanceController(2e-3, PAPER)
    yield fi.ForceImpedanceController(1e-3, fi.Impedance(3.0, 400.0, 2e4),
                                      fi.Impedance(5.0, 900.0, 3e4), KF=12.0)  # fmt: skip
    yield fi.ImpedanceController(2e-3, PAPER)


@pytest.mark.parametrize("ctrl", list(_controllers()), ids=["paper", "general", "impedance"])
def test_linear_maps_interpreted_are_the_compiled_kernels_bit_for_bit(ctrl):
    fast = linear_maps(ctrl.params)
    kernel = linear_maps(ctrl.params, compiled=True)
    for a, b in zip(fast, kernel, strict=True):
        assert np.array_equal(a, b)


def test_step_once_interpreted_is_the_kernels_and_invalid_inputs_take_the_guard():
    p = fi.ForceImpedanceController(2e-3, PAPER, KF=40.0).params
    state = {"x_delta": 1e-3, "v_delta": -2e-3, "u_push": -1e-4}
    w = [1e-3, 0.02, 150.0, 2e-3, 0.01, 0.3, 100.0]
    s1, y1 = step_once(p, state, w)
    s2, y2 = step_once(p, state, w, compiled=True)
    assert np.array_equal(y1, y2)
    assert all(s1[n] == s2[n] for n in s1.dtype.names)
    bad = [*w[:6], -1.0]  # fd < 0: the guard holds the law (outputs zero, state kept)
    s3, y3 = step_once(p, state, bad)
    assert np.array_equal(y3, np.zeros(3)) and s3["x_delta"] == state["x_delta"]


LOOPS = [
    LoopModel(),
    LoopModel(controller_dt=1e-3),
    LoopModel(inner_loop=fi.InnerLoop("second_order", 400.0), delay=True),
    LoopModel(4e-3, 1e-3, fi.InnerLoop("first_order", 300.0)),
    LoopModel.for_plant("rcid"),
]
CONTACTS = [PAPER, fi.Impedance(200.0, 3e4, 1.8e5), fi.Impedance(50.0, 2e3, 1e5)]


@pytest.mark.parametrize("loop", LOOPS, ids=[lp.describe() for lp in LOOPS])
def test_searches_side_by_side_give_the_scalar_searches_bounds(loop):
    kes = KES if loop.model == "gaa" else KES[::3]
    for contact in CONTACTS:
        one = np.array([sampled_kf_max(PAPER, contact, k, loop) for k in kes])
        assert np.array_equal(sampled_kf_max_grid(PAPER, contact, kes, loop), one)
        assert np.array_equal(sampled_has_stable_gain(PAPER, contact, kes, loop), one > 0.0)
        gain = float(np.median(one[one > 0.0]))
        stable = [sampled_stable(PAPER, contact, gain, k, loop) for k in kes]
        assert np.array_equal(sampled_stable_grid(PAPER, contact, gain, kes, loop), stable)
        assert any_stable(PAPER, [contact], kes[-1], loop) == bool(one[-1] > 0.0)


def test_has_stable_gain_side_by_side_is_the_scalar_question():
    for inner, delay in ((None, False), (fi.InnerLoop(), True)):
        for contact in CONTACTS:
            one = [discrete.has_stable_gain(PAPER, contact, k, 2e-3, 1e-3, inner, delay)
                   for k in KES]  # fmt: skip
            parts = [discrete._parts(PAPER, contact, k, 2e-3, 1e-3, inner, delay, 0).problem
                     for k in KES]  # fmt: skip
            both = discrete.largest_stable_gains(parts, stop_at_stable=True) > 0.0
            assert np.array_equal(both, one)


def test_rcid_gain_problem_is_kf_max_rcids_search():
    for k in (1e4, 1e6, 3e7):
        prob = rcid_axis.gain_problem(PAPER, PAPER, k)
        one = rcid_axis.kf_max_rcid(PAPER, PAPER, k)
        assert discrete.largest_stable_gains([prob], 1e-5)[0] == one
        assert (discrete.largest_stable_gains([prob], 1e-5, stop_at_stable=True)[0] > 0) == (
            rcid_axis.has_stable_gain_rcid(PAPER, PAPER, k))


def test_design_kf_and_the_window_as_the_point_by_point_computation():
    d = design_kf(PAPER, PAPER, 1e4, 1e6, inner_loop=fi.InnerLoop(), delay=True, n=9)
    assert d.KF > 0.0
    ke = np.geomspace(1e4, 1e6, 9)
    one = [discrete.kf_max_discrete(PAPER, PAPER, k, 2e-3, 1e-3, fi.InnerLoop(), True)
           for k in ke]  # fmt: skip
    assert np.array_equal(d.kf_bound, one)
    for j, k in enumerate(ke):
        z = discrete.discrete_loop(PAPER, PAPER, d.KF, k, 2e-3, 1e-3, fi.InnerLoop(),
                                   True).poles()  # fmt: skip
        s = np.log(z[np.abs(z) > 1e-12].astype(complex)) / 2e-3
        zeta = -s.real / np.abs(s)
        assert d.pole_damping[j] == zeta[np.argmin(zeta)]
    lo, hi = stable_dynamics_window(200.0, 1.0, 5e6, 5e6, n_ke=1, n_w=31)
    top = GAIN_RANGES["translational"]
    ws = np.geomspace(1.0, 3000.0, 31)
    ws = ws[(200.0 * ws**2 <= top["K"][1]) & (400.0 * ws <= top["B"][1])]
    imps = [fi.Impedance(200.0, 400.0 * w, 200.0 * w * w) for w in ws]
    good = ws[[discrete.has_stable_gain(imp, imp, 5e6) for imp in imps]]
    assert (lo, hi) == (good.min(), good.max())


@pytest.mark.parametrize("inner", [fi.InnerLoop("ideal"), fi.InnerLoop("first_order", 333.0),
                                   fi.InnerLoop("second_order", 400.0, 0.3)],
                         ids=["ideal", "first", "second"])  # fmt: skip
def test_gaa_polynomials_are_the_transfer_functions(inner):
    tf = inner.transfer_function()
    num, den = gaa_polynomials(inner)
    assert np.array_equal(num, np.asarray(tf.num[0][0], dtype=float))
    assert np.array_equal(den, np.asarray(tf.den[0][0], dtype=float))


HEAVY = ("control", "scipy.signal", "scipy.spatial", "matplotlib.pyplot", "mujoco")


@pytest.mark.parametrize("argv", [["stability"], ["stability", "--KF", "80"],
                                  ["design", "--ke-min", "1e4", "--ke-max", "1e7"]],
                         ids=["stability", "unstable", "design"])  # fmt: skip
def test_the_interactive_commands_load_no_heavy_module(argv):
    """python-control (2-3 s to import), scipy.signal, the RCID model's scipy.spatial and
    pyplot are not what `fic stability` and `fic design` need (with --plant rcid or --out
    they load what those need)."""
    code = ("import contextlib, io, sys\n"
            "from forceimpedance.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    main({argv!r})\n"
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.strip().splitlines()[-1] == "[]"

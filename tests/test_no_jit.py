"""The interpreter path: without numba the same kernels run in Python and give the same
numbers (README, kernels/jit.py). ``FORCEIMPEDANCE_NO_JIT=1`` must be set before the package
is imported, so the interpreted runs happen in a subprocess.

Tolerance: none, bit for bit. Both paths execute the same IEEE-754 double operations in the
same order; numba compiles without fastmath, so LLVM may not contract a*b + c into a fused
multiply-add or reassociate sums, and every signal of both runs below came out identical
when measured (96 signals). A platform where that fails breaks the README's promise, which
is what this test is for."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def runs():
    """A short 1-dof run (approach into a 2e6 N/m surface past the force limit: impact,
    both regimes, 0.4 s) and a very short RCID run (case 1 cut to 0.1 s: sensors with
    noise and quantisation, observer, inner loop, controller, plant), as one dict of
    arrays; and whether numba compiled them."""
    import forceimpedance as fi
    from forceimpedance.kernels.jit import HAVE_NUMBA
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    c = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    xd = fi.Waypoints((0.0, 0.2), (-1e-3, 2e-3))
    one = fi.simulate_1dof(c, fi.ElasticSurface(2e6), xd, fd=100.0, duration=0.4)
    rcid = simulate_rcid(scenario.load("case1").with_overrides(["duration=0.1"]).build())
    out = {f"1dof_{n}": one.signals[n] for n in one.names}
    out.update({f"rcid_{n}": rcid.signals[n] for n in rcid.names})
    return out, HAVE_NUMBA


def test_interpreted_kernels_give_the_compiled_numbers(tmp_path):
    from forceimpedance.kernels.jit import HAVE_NUMBA

    if not HAVE_NUMBA:
        pytest.skip("numba not installed: nothing compiled to compare with")
    path = tmp_path / "interpreted.npz"
    code = (
        "import sys, numpy as np\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "from tests.test_no_jit import runs\n"
        "out, jit = runs()\n"
        "assert not jit, 'FORCEIMPEDANCE_NO_JIT=1 did not disable numba'\n"
        f"np.savez({str(path)!r}, **out)\n"
    )
    env = {**os.environ, "FORCEIMPEDANCE_NO_JIT": "1"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    compiled, jit = runs()
    assert jit
    interpreted = np.load(path)
    assert sorted(interpreted.files) == sorted(compiled)
    assert compiled["1dof_fe"].max() > 100.0  # the run did reach the contact and the limit
    for name, value in compiled.items():
        np.testing.assert_array_equal(interpreted[name], value, err_msg=name)

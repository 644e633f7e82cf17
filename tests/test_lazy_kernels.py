"""numba loads when a kernel first runs (forceimpedance.kernels.jit): the analysis, which
reads the laws' Python source, never loads it; the first kernel call puts the numba
dispatchers in place of the placeholders everywhere a compiled caller looks them up."""

from __future__ import annotations

import subprocess
import sys

import pytest

from forceimpedance.kernels.jit import HAVE_NUMBA

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed")


def _python(code: str, cwd=None) -> list[str]:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=cwd)  # fmt: skip
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_the_analysis_runs_without_numba_and_a_kernel_call_loads_it():
    code = (
        "import sys, pickle\n"
        "import forceimpedance as fi\n"
        "from forceimpedance.analysis import LoopModel, sampled_kf_max\n"
        "from forceimpedance.kernels import jit, onedof\n"
        "from forceimpedance.laws import force_impedance as law\n"
        "imp = fi.paper_impedance(1)\n"
        "loop = LoopModel.for_plant('1dof', 2e-3, 1e-3, fi.InnerLoop())\n"
        "bound = sampled_kf_max(imp, imp, 2e6, loop)\n"
        "print('numba' in sys.modules, type(law.step).__name__)\n"
        "print(pickle.loads(pickle.dumps(law.step)) is law.step)\n"
        "c = fi.ForceImpedanceController(2e-3, imp, KF=40.0)\n"
        "c.step(0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 50.0)\n"
        "print('numba' in sys.modules, type(law.step).__name__, "
        "any(isinstance(v, jit.LazyKernel) for m in (law, onedof, jit) "
        "for v in vars(m).values()), jit.prange is range)\n"
        "print(f'{bound:.6g}')\n"
    )
    before, kind, same, after, kind_after, lazy_left, prange_is_range, bound = _python(code)
    assert (before, kind, same) == ("False", "LazyKernel", "True")
    assert (after, kind_after, lazy_left, prange_is_range) == ("True", "CPUDispatcher", "False",
                                                               "False")  # fmt: skip
    # the paper's gains at 2e6 N/m, ideal inner loop, 500 Hz / 1 kHz: docs/stability.md
    assert float(bound) == pytest.approx(6.163, rel=1e-3)


def test_a_kernel_decorated_after_numba_loaded_is_a_dispatcher_and_placeholders_resolve(
        tmp_path):  # fmt: skip
    (tmp_path / "own_kernels.py").write_text(
        "from forceimpedance.kernels import jit\n"
        "@jit.kernel\n"
        "def twice(x):\n"
        "    return 2.0 * x\n"
        "@jit.kernel\n"
        "def calls(x):\n"
        "    return twice(x) + 1.0\n"
        "print(type(calls).__name__, calls(3.0), type(calls).__name__, "
        "type(twice).__name__)\n"
        "@jit.kernel\n"
        "def later(x):\n"
        "    return calls(x)\n"
        "print(type(later).__name__, later(1.0))\n"
    )
    first, value, now, callee, late, late_value = _python("import own_kernels", tmp_path)
    assert (first, value, now, callee) == ("LazyKernel", "7.0", "CPUDispatcher", "CPUDispatcher")
    assert (late, late_value) == ("CPUDispatcher", "3.0")

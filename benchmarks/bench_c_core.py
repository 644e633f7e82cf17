"""The C99 core's step time beside the numba kernel's, every ported law, 1 and 6 axes (a
benchmark, not a test).

Run: ``python benchmarks/bench_c_core.py [--build DIR] [--json FILE]``. Builds ``c/``
(Release, ``-O3 -ffp-contract=off``, the bit-exact build) into DIR (default: a temporary
folder) and loads its test library with cffi.

Both sides step the same law over the same inputs: a contact at the force limit with
noise (the paper's gains, 2 ms period; no faults; the adaptive law with its default
adaptation, in contact and estimating), cycled over 1000 rows, 1e6 steps each:

* C: ``fict_bench`` (``c/tests/fic_testing.c``), 1000 blocks of 1000 steps, each block timed
  inside C with ``clock_gettime(CLOCK_MONOTONIC)``; the step through a function pointer of
  the law table (as a caller holding several laws would);
* numba: a compiled loop copying each input row into the step's arrays and calling
  :func:`forceimpedance.kernels.controller.controller_step` (the simulators' path: the law
  through its C-callable address), 100 blocks of 10000 steps, each block one call timed
  with ``time.perf_counter`` (numba's dispatch, about 1 us a call, adds 0.1 ns a step).

Reported: the median over blocks of the time per step [ns]. CPU time on a shared machine:
the medians are stable to about 10 %, the tails are not measured here.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import forceimpedance as fi
import forceimpedance.laws as laws
from forceimpedance.kernels.controller import controller_step
from forceimpedance.kernels.jit import kernel

C_DIR = Path(__file__).resolve().parents[1] / "c"
N_CYCLE = 1000
PERIOD = 2e-3


def build(where: Path) -> Path:
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    for cmd in (["cmake", "-S", str(C_DIR), "-B", str(where), *gen, "-DCMAKE_BUILD_TYPE=Release",
                 "-DFIC_SANITIZE=OFF"], ["cmake", "--build", str(where), "-j", "2"]):  # fmt: skip
        subprocess.run(cmd, check=True, capture_output=True)
    return where / "libfic_testing.so"


def load(lib_path: Path):
    import cffi

    header = subprocess.run(["gcc", "-E", "-P", f"-I{C_DIR / 'include'}",
                             str(C_DIR / "include/forceimpedance/forceimpedance.h"),
                             str(C_DIR / "tests/fic_testing.h")],
                            check=True, capture_output=True, text=True).stdout  # fmt: skip
    ffi = cffi.FFI()
    ffi.cdef(header)
    return ffi, ffi.dlopen(str(lib_path))


def controller(name: str, n: int):
    """The law with the paper's gains on n axes (the baselines' defaults)."""
    imp = fi.paper_impedance(n)
    if name == "force_impedance":
        return fi.ForceImpedanceController(PERIOD, imp, KF=40.0)
    if name == "impedance":
        return fi.ImpedanceController(PERIOD, imp)
    if name == "force_impedance_adaptive":
        from forceimpedance.laws import AdaptiveForceImpedanceController

        return AdaptiveForceImpedanceController(PERIOD, imp)
    cls = {"hybrid": fi.HybridController, "parallel": fi.ParallelController,
           "force_tracking": fi.ForceTrackingImpedanceController}[name]  # fmt: skip
    return cls(PERIOD, imp)


def inputs(n: int) -> np.ndarray:
    """(N_CYCLE, 8, n): pressing at about the limit fd = 50 N with noise, no faults."""
    rng = np.random.default_rng(0)
    t = np.arange(N_CYCLE)[:, None] * PERIOD
    inp = np.zeros((N_CYCLE, 8, n))
    inp[:, 0] = 1e-4 + 1e-6 * rng.normal(size=(N_CYCLE, n))
    inp[:, 1] = 1e-4 * rng.normal(size=(N_CYCLE, n))
    inp[:, 2] = 50.0 + 5.0 * np.sin(2 * np.pi * 3 * t) + rng.normal(size=(N_CYCLE, n))
    inp[:, 3] = 3e-4
    inp[:, 6] = 50.0
    return inp


@kernel
def _numba_block(law, p, s, inp, x, v, fe, xd, vd, ad, fd, health, out, start, count):
    """``count`` steps from input row ``start``: each row copied into the step's own
    arrays, as the simulators' loops hand their measurements to the controller."""
    c = start
    n = x.shape[0]
    for _ in range(count):
        for i in range(n):
            x[i] = inp[c, 0, i]
            v[i] = inp[c, 1, i]
            fe[i] = inp[c, 2, i]
            xd[i] = inp[c, 3, i]
            vd[i] = inp[c, 4, i]
            ad[i] = inp[c, 5, i]
            fd[i] = inp[c, 6, i]
            health[i] = inp[c, 7, i]
        controller_step(law, p, s, x, v, fe, xd, vd, ad, fd, health, out)
        c += 1
        if c == inp.shape[0]:
            c = 0
    return c


def bench_numba(name, n, p_rows, inp, blocks=100, block_len=10_000):
    law = laws.get(name)
    s = np.zeros((n, len(law.state.names)))
    out = np.zeros((n, 4))
    bufs = [np.zeros(n) for _ in range(8)]
    _numba_block(law.address, p_rows, s, inp, *bufs, out, 0, 10)  # compile / load the cache
    times, c = [], 0
    for _ in range(blocks):
        t0 = time.perf_counter()
        c = _numba_block(law.address, p_rows, s, inp, *bufs, out, c, block_len)
        times.append((time.perf_counter() - t0) / block_len * 1e9)
    return float(np.median(times))


def bench_c(clib, name, n, p_rows, inp, blocks=1000, block_len=1000):
    ffi, lib = clib
    k = lib.fict_find(name.encode())
    ns = np.zeros(blocks)
    rc = lib.fict_bench(k, n, ffi.from_buffer("double[]", p_rows), N_CYCLE,
                        ffi.from_buffer("double[]", np.ascontiguousarray(inp)), blocks,
                        block_len, ffi.from_buffer("double[]", ns))  # fmt: skip
    assert rc == 0
    return float(np.median(ns))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", type=Path, help="build folder (default: a temporary one)")
    ap.add_argument("--json", type=Path, help="also write the results here")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        clib = load(build(args.build or Path(tmp)))
        rows = []
        for name in ("force_impedance", "impedance", "hybrid", "parallel", "force_tracking",
                     "force_impedance_adaptive"):  # fmt: skip
            for n in (1, 6):
                ctrl = controller(name, n)
                p_rows = ctrl.params.view(np.float64).reshape(n, -1).copy()
                inp = inputs(n)
                rows.append({"law": name, "axes": n,
                             "c_ns": bench_c(clib, name, n, p_rows, inp),
                             "numba_ns": bench_numba(name, n, p_rows, inp)})  # fmt: skip
    print(f"{'law':<24} {'axes':>4} {'C [ns]':>8} {'numba [ns]':>11}")
    for r in rows:
        print(f"{r['law']:<24} {r['axes']:>4} {r['c_ns']:>8.1f} {r['numba_ns']:>11.1f}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

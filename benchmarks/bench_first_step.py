"""First step of a controller in a fresh process, with and without ``warmup()``.

Each variant runs in its own interpreter (so the kernels are loaded from numba's cache or
compiled afresh, as a user's first run would); prints the medians over ``--repeat`` runs of
the first step and of the steps after it [us].

    python benchmarks/bench_first_step.py --repeat 5
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

CHILD = r"""
import json, time, numpy as np, forceimpedance as fi
ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(6), KF=40.0)
warm = {warm}
w = ctrl.warmup() if warm else 0.0
x = np.zeros(6); fe = np.full(6, 10.0); xd = np.full(6, 1e-3)
t0 = time.perf_counter(); ctrl.step(x, x, fe, xd); first = time.perf_counter() - t0
ts = []
for _ in range(2000):
    t0 = time.perf_counter(); ctrl.step(x, x, fe, xd); ts.append(time.perf_counter() - t0)
print(json.dumps({{"warmup_s": w, "first_us": first * 1e6, "rest_us": sorted(ts)[1000] * 1e6}}))
"""


def run(warm: bool) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD.format(warm=warm)], check=True,
                         capture_output=True, text=True).stdout  # fmt: skip
    return json.loads(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    for warm in (False, True):
        rows = [run(warm) for _ in range(args.repeat)]
        med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
        label = "with warmup()" if warm else "without     "
        print(f"{label}: warmup {med['warmup_s'] * 1e3:8.1f} ms, first step "
              f"{med['first_us']:9.1f} us, median later step {med['rest_us']:6.2f} us")  # fmt: skip


if __name__ == "__main__":
    main()

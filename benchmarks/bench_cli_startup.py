"""Start-up time of the command line: ``python -m forceimpedance.cli --help`` in fresh
interpreters (a measurement script, not a test).

Run from anywhere with the project installed: ``python benchmarks/bench_cli_startup.py
[--runs N]``; prints one JSON object: the median, smallest and largest wall time of ``N``
runs [s] (the first, which warms the file cache, is run and left out), and which heavy
modules importing :mod:`forceimpedance.cli` loads (python-control, scipy.signal, numba,
matplotlib's pyplot, mujoco).

Measured on the 2-core machine (load about 2.5, 3 x 11 runs, medians): 1.60 to 1.77 s
with the command modules importing the analysis, studies and plots at the top (control,
scipy.signal, numba, pyplot loaded); 0.54 to 0.56 s with the commands importing them when
called (numba only). ``import forceimpedance`` alone takes 0.50 to 0.53 s there (numba and
scipy.linalg through the controllers), the rest of what is left. Later, 2 x 11 runs each,
interleaved: 0.85 s before scipy.linalg was imported where the inner loop is discretised,
0.59 s after; 0.22 s (3 runs) with the parser built without a kernel (numba loaded after
the arguments are parsed, forceimpedance.controllers' names imported on first use).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

HEAVY = ("control", "scipy.signal", "numba", "matplotlib.pyplot", "mujoco")


def startup_times(runs: int) -> list[float]:
    """Wall times [s] of ``runs`` fresh ``python -m forceimpedance.cli --help``."""
    cmd = [sys.executable, "-m", "forceimpedance.cli", "--help"]
    subprocess.run(cmd, capture_output=True, check=True)  # warm the file cache
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True)
        times.append(time.perf_counter() - t0)
    return times


def loaded_on_import() -> list[str]:
    """The modules of :data:`HEAVY` that ``import forceimpedance.cli`` loads."""
    code = (
        "import sys, forceimpedance.cli\n"
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    return [m for m in out.stdout.strip().split(",") if m]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=9, help="timed runs (default %(default)s)")
    args = ap.parse_args(argv)
    times = startup_times(args.runs)
    print(json.dumps({
        "command": "python -m forceimpedance.cli --help",
        "runs": args.runs,
        "median_s": statistics.median(times),
        "min_s": min(times),
        "max_s": max(times),
        "heavy_modules_on_import": loaded_on_import(),
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()

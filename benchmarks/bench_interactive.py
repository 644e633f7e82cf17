"""Wall time of the interactive analysis commands in fresh processes (a measurement script,
not a test): ``fic stability`` (the paper's defaults) and ``fic design --ke-min 1e4
--ke-max 1e7``, beside ``fic --help`` as the baseline of the same run.

Run from anywhere with the project installed: ``python benchmarks/bench_interactive.py
[--runs N] [--src DIR ...]``; prints one JSON object. Each ``--src`` is a source tree
(``.../src``) put first on ``PYTHONPATH``, so one run measures a baseline checkout beside
the working tree (e.g. ``git archive <commit> src | tar -x -C /tmp/base`` and ``--src
/tmp/base/src --src src``). Per tree and command: the median, smallest and largest wall
time of ``N`` runs [s] (each command is run once first, to warm the file cache, the
bytecode and numba's cache, and left out; the runs of all commands and trees are
interleaved, so that the machine's load spreads over all of them alike), the median as a
multiple of the same tree's ``fic --help``, the goal, and which heavy modules the command
loads (python-control, scipy.signal, scipy.linalg, scipy.spatial, numba, matplotlib's
pyplot, mujoco). ``phases_s``: where a run's time goes, in one more fresh process per
command (interpreter and numpy, building the parser, the numba and matplotlib the command
line loads before every command, the command itself).

Bytecode caches stay on (``PYTHONDONTWRITEBYTECODE`` is removed from the children's
environment): a user's installed package has them.

Findings (issue 28; the 2-core machine shared with other sessions, load about 2; ``python
-X importtime`` and cProfile of both commands, then the phases above):

* Before (575f8e8^, 5 runs, the same run as below): ``fic stability`` 4.27 s, ``fic design``
  4.98 s (``--help`` 0.32 s). Imports were most of it: python-control 2.2-3 s (through
  ``analysis.closed_loop`` and ``analysis.discrete`` at module level; it pulls in
  scipy.signal, scipy.stats and matplotlib's pyplot), the RCID model's scipy.spatial
  0.6 s (``analysis.loop_model``, ``design`` and ``verdict`` imported ``analysis.rcid_axis``
  and ``plants.rcid`` at the top), pyplot again in ``fic design`` (its stability maps,
  imported without ``--out``). Then the compiled law: the sampled loop's controller maps
  were read off the kernel, whose first call loads its cached machine code (0.3-0.7 s).
  The computation itself: ``fic design`` ran 145 bisections of about 45 eigenvalue
  problems each, one 6 x 6 ``eigvals`` call at a time (6400 calls, 60-140 us each, mostly
  numpy's per-call overhead), and built every candidate's loop at every stiffness before
  a probe rejected it; ``fic stability`` one bisection (45 calls). ``Gaa(s)`` was built
  as a python-control transfer function to read its coefficients.
* After (this tree, same run): ``fic stability`` 1.40 s, ``fic design`` 1.87 s, with the
  same output (text and JSON, every digit, on 25 option combinations). The analysis
  imports python-control only to build a transfer function, the RCID model only in its
  branches, pyplot only with ``--out``; the law's step runs in the interpreter for its
  maps (bit for bit the kernel's); the searches of a grid run side by side, one batched
  ``eigvals`` per step (``analysis.discrete.largest_stable_gains``), stiffest point first.
* What is left (phases of one run): interpreter and numpy 0.2 s, the parser 0.05 s, numba
  and matplotlib 0.55 s that ``forceimpedance.cli.main`` loads before every command
  (matplotlib is not used by either command; numba is also imported by
  ``kernels.jit`` when the law's module is, though no kernel runs), and the command:
  0.38 s for ``stability``, 0.9 s for ``design``. Of the command's time, scipy.linalg's
  import is 0.25-0.3 s (for ``expm`` in ``laws.force_impedance.zoh_coefficients`` and
  ``plants.onedof.discretize``; it imports numpy.f2py, 0.1-0.2 s, through scipy's
  array-API layer), and on a loaded machine scipy's multi-threaded OpenBLAS makes each
  3 x 3 ``expm`` 8 ms instead of 40 us (``OPENBLAS_NUM_THREADS=1``: design's command
  phase 0.78 -> 0.45 s); ``fic design``'s own computation is about 0.2 s (6400 eigenvalue
  problems, 450 batched calls; 17 candidate gain sets' maps and ZOH).
* Measured without the command line's preloads and with ``FORCEIMPEDANCE_NO_JIT=1`` (no
  numba import), in a fresh process: ``fic stability`` 0.78 s, ``fic design`` 1.21 s
  (with numba imported: 1.10 s and 1.52 s).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "help": (["--help"], None),
    "stability": (["stability"], 0.8),
    "design": (["design", "--ke-min", "1e4", "--ke-max", "1e7"], 0.5),
}
HEAVY = ("control", "scipy.signal", "scipy.linalg", "scipy.spatial", "numba",
         "matplotlib.pyplot", "mujoco")  # fmt: skip

# what a command loads: the command line's main, then the heavy modules in sys.modules
_LOADED = """
import contextlib, io, sys
from forceimpedance.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        main({argv!r})
    except SystemExit:
        pass
print(",".join(m for m in {heavy!r} if m in sys.modules), file=sys.stderr)
"""

# where the time goes (the steps of forceimpedance.cli's main, timed one by one)
_PHASES = """
import time
t0 = time.perf_counter()
import contextlib, io, json, sys
import numpy
t1 = time.perf_counter()
from forceimpedance.cli import build_parser
args = build_parser().parse_args({argv!r})
t2 = time.perf_counter()
try:
    import numba
except ImportError:
    pass
import matplotlib
matplotlib.use("Agg")
t3 = time.perf_counter()
with contextlib.redirect_stdout(io.StringIO()):
    args.func(args)
t4 = time.perf_counter()
print(json.dumps({{"python_numpy": t1 - t0, "parser": t2 - t1,
                  "numba_matplotlib": t3 - t2, "command": t4 - t3}}), file=sys.stderr)
"""


def _env(src: str | None) -> dict:
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env.setdefault("MPLBACKEND", "Agg")
    if src:
        env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.abspath(src),
                                                        env.get("PYTHONPATH")) if p)  # fmt: skip
    return env


def _run(argv: list[str], env: dict) -> float:
    """Wall time [s] of one fresh ``python -m forceimpedance.cli argv``."""
    cmd = [sys.executable, "-m", "forceimpedance.cli", *argv]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, env=env)
    elapsed = time.perf_counter() - t0
    if done.returncode not in (0, 3):  # 3: unstable / no design, still a full run
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}): "
                           f"{done.stderr.decode()[-500:]}")  # fmt: skip
    return elapsed


def _script(code: str, env: dict) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, check=True)  # fmt: skip
    return done.stderr.strip().splitlines()[-1] if done.stderr.strip() else ""


def measure(trees: list[str | None], runs: int) -> dict:
    """The medians per tree and command (see the module docstring)."""
    envs = {tree: _env(tree) for tree in trees}
    times = {tree: {name: [] for name in COMMANDS} for tree in trees}
    for tree in trees:  # warm-up: file cache, bytecode, numba's cache
        for argv, _ in COMMANDS.values():
            _run(argv, envs[tree])
    for _ in range(runs):  # interleaved
        for tree in trees:
            for name, (argv, _) in COMMANDS.items():
                times[tree][name].append(_run(argv, envs[tree]))
    out = {}
    for tree in trees:
        help_median = statistics.median(times[tree]["help"])
        rows = {}
        for name, (argv, goal) in COMMANDS.items():
            ts = times[tree][name]
            med = statistics.median(ts)
            row = {"command": "fic " + " ".join(argv), "median_s": round(med, 3),
                   "min_s": round(min(ts), 3), "max_s": round(max(ts), 3),
                   "x_help": round(med / help_median, 2), "goal_s": goal}  # fmt: skip
            if name != "help":
                loaded = _script(_LOADED.format(argv=argv, heavy=HEAVY), envs[tree])
                row["heavy_modules"] = [m for m in loaded.split(",") if m]
                phases = json.loads(_script(_PHASES.format(argv=argv), envs[tree]))
                row["phases_s"] = {k: round(x, 3) for k, x in phases.items()}
            rows[name] = row
        out[tree or "installed"] = rows
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7, help="timed runs (default %(default)s)")
    ap.add_argument("--src", action="append", default=None, metavar="DIR",
                    help="a source tree to measure (repeatable; default: the installed "
                    "package)")  # fmt: skip
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error(f"--runs must be >= 1, got {args.runs}")
    trees = args.src or [None]
    result = {"runs": args.runs, "load_average": list(os.getloadavg()),
              "trees": measure(trees, args.runs)}  # fmt: skip
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()

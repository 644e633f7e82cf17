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

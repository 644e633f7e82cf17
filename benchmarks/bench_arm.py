"""Real-time factor of arm_case1 on one core, and the share of the wall time spent inside
MuJoCo's step functions (mj_step1, mj_step2, mj_step) against the project's code (the loop,
F/T preprocessing, the controller kernel, operational-space control or IK and the servo,
recording). A benchmark, not a test.

Run: ``python benchmarks/bench_arm.py [--interface torque|position] [--repeats N]
[--loop python|compiled|both]``; ``both`` interleaves the Python loop and the compiled one
(``simulate_arm(compiled=True)``, torque interface; one warm-up run first compiles or loads
it). Pinned to one core; BLAS threads limited to one before numpy loads. The real-time
factor counts the whole call (model building and the F/T identification included), the
loop's the stepping loop alone.
"""

import argparse
import json
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import statistics  # noqa: E402
import time  # noqa: E402

from forceimpedance.sim.arm import _Timer, simulate_arm  # noqa: E402
from forceimpedance.studies.scenario import load  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--interface", default="torque", choices=("torque", "position"))
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--duration", type=float, default=None, help="shorten the case [s]")
    p.add_argument("--loop", default="python", choices=("python", "compiled", "both"))
    a = p.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    sets = [f"arm.interface={a.interface}"]
    if a.duration:
        sets.append(f"duration={a.duration}")
    run = load("arm_case1").with_overrides(sets).build()
    loops = {"python": (False,), "compiled": (True,), "both": (False, True)}[a.loop]
    if True in loops:  # compile (or load the cache) outside the timing
        simulate_arm(load("arm_case1").with_overrides([*sets, "duration=0.1"]).build(),
                     compiled=True)  # fmt: skip
    stats = {c: {"rtf": [], "loop_rtf": [], "share": [], "walls": []} for c in loops}
    load_avg = [os.getloadavg()[0]] if hasattr(os, "getloadavg") else []
    for _ in range(a.repeats):
        for compiled in loops:  # interleaved
            timer = _Timer()
            t0 = time.perf_counter()
            r = simulate_arm(run, timer=timer, compiled=compiled)
            total = time.perf_counter() - t0
            loop = r.meta["wall_time_s"]  # the stepping loop, without model building
            st = stats[compiled]
            st["rtf"].append(run.task.duration / total)
            st["loop_rtf"].append(run.task.duration / loop)
            st["share"].append(timer.mujoco / loop)
            st["walls"].append(total)
    if load_avg:
        load_avg.append(os.getloadavg()[0])
    med = statistics.median
    out = {"scenario": "arm_case1", "interface": a.interface, "simulated_s": run.task.duration,
           "repeats": a.repeats, "load_average_1min_before_after": load_avg}  # fmt: skip
    for compiled, st in stats.items():
        out["compiled" if compiled else "python"] = {
            "wall_s_median": med(st["walls"]),
            "realtime_factor_median": med(st["rtf"]),
            "loop_realtime_factor_median": med(st["loop_rtf"]),
            "mujoco_share_of_loop_median": med(st["share"]),
            "project_share_of_loop_median": 1.0 - med(st["share"]),
            "loop_realtime_factors": [round(x, 2) for x in st["loop_rtf"]],
        }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

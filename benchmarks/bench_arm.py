"""Real-time factor of arm_case1 on one core, and the share of the wall time spent inside
MuJoCo's step functions (mj_step1, mj_step2, mj_step) against the project's code (the loop,
F/T preprocessing, the controller kernel, operational-space control or IK and the servo,
recording). A benchmark, not a test.

Run: ``python benchmarks/bench_arm.py [--interface torque|position] [--repeats N]``.
Pinned to one core; BLAS threads limited to one before numpy loads.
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
    a = p.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    sets = [f"arm.interface={a.interface}"]
    if a.duration:
        sets.append(f"duration={a.duration}")
    run = load("arm_case1").with_overrides(sets).build()
    rtf, share, walls = [], [], []
    for _ in range(a.repeats):
        timer = _Timer()
        t0 = time.perf_counter()
        r = simulate_arm(run, timer=timer)
        total = time.perf_counter() - t0
        loop = r.meta["wall_time_s"]  # the stepping loop, without model building
        rtf.append(run.task.duration / total)
        share.append(timer.mujoco / loop)
        walls.append(total)
    print(json.dumps({
        "scenario": "arm_case1", "interface": a.interface, "simulated_s": run.task.duration,
        "repeats": a.repeats, "wall_s_median": statistics.median(walls),
        "realtime_factor_median": statistics.median(rtf),
        "mujoco_share_of_loop_median": statistics.median(share),
        "project_share_of_loop_median": 1.0 - statistics.median(share),
    }, indent=2))  # fmt: skip


if __name__ == "__main__":
    main()

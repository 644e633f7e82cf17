"""Step cost of the stiffness-adaptive controller against the paper's, measured in the same
run (a benchmark, not a test): median wall time of one ``Controller.step`` from a Python loop
in contact (so the estimate, the schedule and the per-step zero-order hold all run), 1 and 6
axes, and the wall time of the RCID's case 1 with each controller.

Run: ``python benchmarks/bench_adaptive.py``.
"""

import json
import statistics
import time

import numpy as np

from forceimpedance.controllers import build_controller
from forceimpedance.controllers.gains import paper_impedance
from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.studies import scenario


def step_us(name: str, n_axes: int, steps: int = 20000, repeats: int = 7) -> float:
    c = build_controller(name, 2e-3, paper_impedance(n_axes))
    x, v, xd = np.zeros(n_axes), np.zeros(n_axes), np.full(n_axes, 1e-4)
    fd = np.full(n_axes, 50.0)
    rng = np.random.default_rng(1)
    fe = 60.0 + rng.normal(0.0, 1.0, (steps, n_axes))  # in contact, over the limit
    c.step(x=x, v=v, fe=fe[0], xd=xd, fd=fd)  # compile
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(steps):
            x[:] = 1e-6 * (k % 50)
            c.step(x=x, v=v, fe=fe[k], xd=xd, fd=fd)
        samples.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(samples)


def rcid_wall_s(name: str, repeats: int = 3) -> float:
    run = scenario.load("case1").build(controller=name)
    simulate_rcid(run)  # compile
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate_rcid(run)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


if __name__ == "__main__":
    out = {}
    for n in (1, 6):
        paper = step_us("force_impedance", n)
        adaptive = step_us("force_impedance_adaptive", n)
        out[f"step_us_{n}axis"] = {"paper": paper, "adaptive": adaptive,
                                   "ratio": adaptive / paper}  # fmt: skip
    paper = rcid_wall_s("force_impedance")
    adaptive = rcid_wall_s("force_impedance_adaptive")
    out["rcid_case1_wall_s"] = {"paper": paper, "adaptive": adaptive, "ratio": adaptive / paper}
    print(json.dumps(out, indent=2))

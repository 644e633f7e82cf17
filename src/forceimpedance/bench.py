"""Benchmarks (figures, not tests): controller step cost from a Python loop."""

from __future__ import annotations

import statistics
import time

import numpy as np

from ._jit import HAVE_NUMBA
from .controllers import ForceImpedanceController
from .gains import paper_impedance


def controller_step_us(n_axes: int, steps: int = 20000, repeats: int = 7) -> dict:
    """Median wall time of one ``ForceImpedanceController.step`` [us], as a user's real-time
    loop would call it: fresh per-axis measurements each step, arrays preallocated."""
    imp = paper_impedance(n_axes)
    c = ForceImpedanceController(2e-3, imp, KF=40.0)
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 1e-3, n_axes)
    v = np.zeros(n_axes)
    fe = np.abs(rng.normal(50.0, 10.0, n_axes))
    xd = np.full(n_axes, 1e-3)
    vd = np.zeros(n_axes)
    ad = np.zeros(n_axes)
    fd = np.full(n_axes, 100.0)
    t0 = time.perf_counter()
    c.step(x, v, fe, xd, vd, ad, fd)  # first call compiles (numba) or warms up
    first = time.perf_counter() - t0
    samples = []
    for _ in range(repeats):
        c.reset()
        t0 = time.perf_counter()
        for _ in range(steps):
            c.step(x, v, fe, xd, vd, ad, fd)
        samples.append((time.perf_counter() - t0) / steps * 1e6)
    return {
        "n_axes": n_axes,
        "median_us": statistics.median(samples),
        "min_us": min(samples),
        "first_call_s": first,
        "compiled": HAVE_NUMBA,
    }


def rcid_realtime(name: str = "case1", repeats: int = 3) -> dict:
    """Real-time factor (simulated s per wall s) of a registered RCID scenario, everything on
    (full dynamics, sensors with noise and quantisation, observer, inner loop, controller).
    The first call of the process (compilation, or loading numba's cache) is timed apart on
    a 0.1 s run."""
    from .rcid.simulate import simulate_rcid
    from .scenario import load

    sc = load(name)
    t0 = time.perf_counter()
    simulate_rcid(sc.with_overrides(["duration=0.1"]).build())
    first = time.perf_counter() - t0
    run = sc.build()
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate_rcid(run)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    return {
        f"{name}_simulated_s": run.task.duration,
        f"{name}_wall_s_median": wall,
        f"{name}_realtime_factor": run.task.duration / wall,
        "rcid_first_call_s": first,
    }


def run(quick: bool = False) -> dict:
    steps = 2000 if quick else 20000
    one = controller_step_us(1, steps)
    six = controller_step_us(6, steps)
    out = {
        "controller_step_us_1axis": one["median_us"],
        "controller_step_us_6axis": six["median_us"],
        "controller_first_call_s": max(one["first_call_s"], six["first_call_s"]),
        "compiled": HAVE_NUMBA,
        "period_budget_pct_6axis": six["median_us"] / 2000.0 * 100.0,
    }
    out.update(rcid_realtime("case1", 1 if quick else 3))
    out["realtime_goal_ratio"] = out["case1_realtime_factor"] / 100.0
    return out

"""Benchmarks (figures, not tests): controller step cost from a Python loop."""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence

import numpy as np

from forceimpedance.controllers.gains import paper_impedance
from forceimpedance.kernels.jit import HAVE_NUMBA
from forceimpedance.laws import ForceImpedanceController
from forceimpedance.plants.onedof import ElasticSurface
from forceimpedance.sim import Rates, Waypoints
from forceimpedance.sim.batch import Member, prepare_batch, run_prepared, simulate_1dof_batch
from forceimpedance.sim.rcid import simulate_rcid, simulate_rcid_batch
from forceimpedance.studies.scenario import load


def controller_step_us(n_axes: int, steps: int = 20000, repeats: int = 7) -> dict:
    """Median wall time of one ``ForceImpedanceController.step`` [us], as a user's real-time
    loop would call it: fresh per-axis measurements each step, arrays preallocated.

    Parameters
    ----------
    n_axes : int
        Number of axes, 1..6 (the paper's gains).
    steps : int
        Steps per timed repeat.
    repeats : int
        Timed repeats (the median is reported).

    Returns
    -------
    dict
        ``n_axes``, ``median_us``, ``min_us`` [us], ``first_call_s`` (compilation or
        warm-up) [s], ``compiled`` (numba present).
    """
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
    a 0.1 s run.

    Parameters
    ----------
    name : str
        A registered scenario.
    repeats : int
        Timed runs (the median is reported).

    Returns
    -------
    dict
        ``<name>_simulated_s``, ``<name>_wall_s_median`` [s], ``<name>_realtime_factor``
        [-] and ``rcid_first_call_s`` [s].
    """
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
    """The benchmark figures: controller step cost (1 and 6 axes) and RCID real-time factor.

    Parameters
    ----------
    quick : bool
        Fewer steps and repeats.

    Returns
    -------
    dict
        ``controller_step_us_1axis``, ``controller_step_us_6axis`` [us],
        ``controller_first_call_s`` [s], ``compiled``, ``period_budget_pct_6axis`` (share of
        the 2 ms period) [%], the :func:`rcid_realtime` figures of case 1 and
        ``realtime_goal_ratio`` (the real-time factor over the goal of 100).
    """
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


def batch_1dof(
    sizes: Sequence[int] = (1, 10, 100, 1000, 10000), duration: float = 1.0, threads: int = 1
) -> dict:
    """Controller steps per second of the batched 1-dof simulator against the batch size N
    (``threads`` numba threads; 1 = one core), preparation (reference sampling, in Python)
    timed apart and together. Rates 0.1 ms / 1 ms / 2 ms, second-order inner loop, paper
    gains, a contact task. The plant is advanced exactly once per inner period (it is linear between
    samples), so ``plant_updates_per_s`` counts inner periods, each worth 10 plant steps of
    0.1 ms.

    Parameters
    ----------
    sizes : sequence of int
        Batch sizes N.
    duration : float
        Simulated time per member [s].
    threads : int
        numba threads.

    Returns
    -------
    dict
        Per size (as a string): ``controller_steps_per_s``, ``plant_updates_per_s``
        [1/s], ``step_wall_s``, ``prepare_wall_s`` [s] (medians of 5), and
        ``end_to_end_steps_per_s`` [1/s], preparation included.
    """

    if HAVE_NUMBA:
        import numba

        numba.set_num_threads(threads)
    rates = Rates()
    imp = paper_impedance(1)
    xd = Waypoints((0.0, 0.5), (-1e-3, 1e-3))
    per_ctrl = rates.inner_per_controller
    out = {}
    simulate_1dof_batch([Member(ForceImpedanceController(2e-3, imp, KF=10.0),
                                ElasticSurface(2e5), xd, 100.0)], 0.01, rates)  # fmt: skip
    for n in sizes:
        members = [Member(ForceImpedanceController(2e-3, imp, KF=10.0),
                          ElasticSurface(1e5 + 1e3 * k), xd, 100.0) for k in range(n)]  # fmt: skip
        preps = []
        for _ in range(5):
            t0 = time.perf_counter()
            prepared = prepare_batch(members, duration, rates)
            preps.append(time.perf_counter() - t0)
        prep = statistics.median(preps)
        walls = []
        for _ in range(5):
            t0 = time.perf_counter()
            run_prepared(prepared)
            walls.append(time.perf_counter() - t0)
        wall = statistics.median(walls)
        steps = n * round(duration / rates.controller_dt)
        out[str(n)] = {
            "controller_steps_per_s": steps / wall,
            "plant_updates_per_s": steps * per_ctrl / wall,
            "step_wall_s": wall,
            "prepare_wall_s": prep,
            "end_to_end_steps_per_s": steps / (prep + wall),
        }
    return out


def batch_rcid(
    sizes: Sequence[int] = (1, 10, 100), duration: float = 2.0, threads: int = 1
) -> dict:
    """Plant steps per second of the batched RCID (case 2 cut to ``duration``, everything
    on, one record row every 10 ticks) against the batch size N, on ``threads`` cores.

    Parameters
    ----------
    sizes : sequence of int
        Batch sizes N.
    duration : float
        Simulated time per member [s].
    threads : int
        numba threads.

    Returns
    -------
    dict
        Per size (as a string): ``plant_steps_per_s`` [1/s], ``wall_s`` [s].
    """

    if HAVE_NUMBA:
        import numba

        numba.set_num_threads(threads)
    base = load("case2")
    out = {}
    simulate_rcid_batch([base.with_overrides(["duration=0.01"]).build()])  # compile / load
    for n in sizes:
        runs = [base.with_overrides([f"duration={duration}", f"seed={k}"]).build()
                for k in range(n)]  # fmt: skip
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            simulate_rcid_batch(runs, rec_every=10)
            walls.append(time.perf_counter() - t0)
        wall = statistics.median(walls)
        plant_steps = n * duration / runs[0].rates.plant_dt
        out[str(n)] = {"plant_steps_per_s": plant_steps / wall, "wall_s": wall}
    return out

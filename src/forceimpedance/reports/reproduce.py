"""The paper's two simulation cases (Fig. 6): run, plot, measure, report."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

from forceimpedance.errors import ForceImpedanceError, ParameterError
from forceimpedance.plotting.rcid import fig6_panels, time_panels
from forceimpedance.sim.arm import ArmRun
from forceimpedance.sim.rcid import RCIDRun
from forceimpedance.sim.result import SimulationResult
from forceimpedance.studies.acceptance import ACCEPTANCE
from forceimpedance.studies.metrics import (
    check_metrics,
    format_metric,
    scenario_metrics,
    status_metrics,
)
from forceimpedance.studies.provenance import provenance
from forceimpedance.studies.scenario import Scenario, load, simulate
from forceimpedance.studies.stability_check import check_rcid

CASES = {
    "case1": ("abc", "force limited impedance control"),
    "case2": ("def", "position limited force control"),
}
WARM_S = 0.01  # s, duration of the warm-up run that compiles (or loads) the kernels


def warm_up(sc: Scenario) -> float | None:
    """Run ``sc`` for ``WARM_S`` to compile its kernels (numba), or load their cache.

    The first call of a process pays the compilation (about 30 s cold, 1-2 s from numba's
    cache); later ones milliseconds. Timing it apart keeps a run's ``wall_time_s`` the
    simulation's own.

    Parameters
    ----------
    sc : Scenario
        The scenario about to run (its device and rates).

    Returns
    -------
    float or None
        The wall time of the warm-up's compiled call [s] (on a process's first call the
        compilation or the cache's loading, then about a millisecond); for an arm run the
        whole warm-up call, MuJoCo's model building included (its kernels, the compiled
        loop's too, compile in the set-up, outside the loop's own timing); None when the
        short run could not be built (the real run reports its own error).
    """
    import time

    try:
        warm = sc.with_overrides([f"duration={WARM_S!r}"]).build()
    except ForceImpedanceError:
        return None
    try:
        start = time.perf_counter()
        wall = simulate(warm).meta["wall_time_s"]  # the compiled call alone
    except ForceImpedanceError:
        return None
    return time.perf_counter() - start if warm.plant == "arm" else wall


def run_scenario(
    name: str, overrides: Sequence[str] = (), strict: bool = False
) -> tuple[Scenario, RCIDRun | ArmRun, SimulationResult, dict]:
    """Run a scenario (one of the paper's cases, or any) and measure it.

    Before the run its normal force loop is checked at the real rates
    (:func:`~forceimpedance.studies.stability_check.check_rcid`) and the kernels are warmed
    up (:func:`warm_up`).

    Parameters
    ----------
    name : str
        A registered scenario (``"case1"``, ``"case2"``, ``"arm_case1"``, ...) or a file.
    overrides : sequence of str
        ``--set`` assignments applied to the scenario.
    strict : bool
        Refuse a gain beyond the sampled-loop bound (StabilityError) instead of warning.

    Returns
    -------
    scenario : Scenario
    run : RCIDRun or ArmRun
    result : SimulationResult
    metrics : dict
        :func:`~forceimpedance.studies.metrics.scenario_metrics` of the run (with its
        ``contact_status``), ``wall_time_s`` (the simulation alone) and ``compile_time_s``
        (the warm-up: the kernels' compilation on a process's first run) [s].

    Raises
    ------
    ParameterError
        If the scenario or an override is invalid.
    SimulationError
        If the run stops.
    StabilityError
        With ``strict``, if the gain is at or beyond the sampled-loop bound.
    """
    sc, run = prepare_case(name, overrides, strict)
    result, metrics = _execute(sc, run)
    return sc, run, result, metrics


def prepare_case(
    name: str, overrides: Sequence[str] = (), strict: bool = False
) -> tuple[Scenario, RCIDRun | ArmRun]:
    """Everything :func:`run_scenario` checks before it simulates: the scenario, its overrides,
    the step budget, whether its metrics can be measured on a run this long and (RCID)
    its normal force loop at the real rates.

    Parameters
    ----------
    name : str
        A registered scenario or a file.
    overrides : sequence of str
        ``--set`` assignments applied to the scenario.
    strict : bool
        Refuse a gain beyond the sampled-loop bound (StabilityError) instead of warning.

    Returns
    -------
    scenario : Scenario
    run : RCIDRun or ArmRun

    Raises
    ------
    ParameterError
        If the scenario or an override is invalid, or the run too short for its metrics.
    StabilityError
        With ``strict``, if the gain is at or beyond the sampled-loop bound.
    """
    sc = load(name)
    if overrides:
        sc = sc.with_overrides(list(overrides))
    run = sc.build()  # the step budget checked
    # before any simulation (the warm-up included): a run too short for its metrics is
    # refused in milliseconds, not after the run (on the arm, seconds to minutes of MuJoCo)
    check_metrics(run, sc.data.get("metrics", {}))
    if run.plant == "rcid":  # the arm has no sampled-loop model of its own yet
        check_rcid(run, strict)
    return sc, run


def _execute(sc: Scenario, run: RCIDRun | ArmRun) -> tuple[SimulationResult, dict]:
    """Warm up, simulate and measure a prepared case (:func:`prepare_case`)."""
    compile_time = warm_up(sc)
    result = simulate(run)
    metrics = scenario_metrics(result, run, sc.data.get("metrics", {}))
    metrics.update(status_metrics(result))
    metrics["wall_time_s"] = result.meta["wall_time_s"]
    metrics["compile_time_s"] = compile_time
    return result, metrics


def _fmt(v):
    return format_metric(v, ".4g")  # None: "undefined"; never "-0"


def reproduce(out: str | Path, overrides: Sequence[str] = (), cases: Sequence[str] = tuple(CASES),
              strict: bool = False,
              progress: Callable[[int, int, str], object] | None = None) -> dict:  # fmt: skip
    """Run the cases of Fig. 6, write its panels, CSVs and the metrics report.

    Writes ``fig6a.png`` .. ``fig6f.png`` (of the cases run), ``case<n>_time.png``,
    ``case<n>.csv``,
    ``metrics.json``, ``metrics.md`` (the metrics and the acceptance lines of
    :data:`forceimpedance.studies.acceptance.ACCEPTANCE`) and ``provenance.json`` (what made
    them: versions, command, the resolved scenarios) into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder (created when missing).
    overrides : sequence of str
        ``--set`` assignments applied to every scenario.
    cases : sequence of str
        Which cases, of ``"case1"`` and ``"case2"`` (default both).
    strict : bool
        Refuse a gain beyond the sampled-loop bound instead of warning.
    progress : callable, optional
        Called as ``progress(done, total, label)`` before each step (run, figures) and
        once at the end.

    Returns
    -------
    dict
        Case name to its metrics (with ``contact_status``, ``wall_time_s``,
        ``compile_time_s`` and ``simulated_s`` [s]).

    Raises
    ------
    ParameterError
        If a scenario, an override or a case name is invalid.
    SimulationError
        If a run stops.
    StabilityError
        With ``strict``, if a gain is at or beyond its sampled-loop bound.
    """
    for c in cases:
        if c not in CASES:
            raise ParameterError(f"case must be one of {', '.join(CASES)}, got {c!r}")
    if not cases:
        raise ParameterError("cases must name at least one case, got none")
    steps = 2 * len(cases)

    def step(i, label):
        if progress:
            progress(i, steps, label)

    # every case is checked before the first runs: a bad override for case 2 is refused
    # before case 1's minute of simulation, not after it with case 1's files written
    prepared = [prepare_case(name, overrides, strict) for name in cases]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {}
    resolved = []
    lines = ["# Reproduction of the paper's Fig. 6", ""]
    for k, (name, (sc, run)) in enumerate(zip(cases, prepared, strict=True)):
        letters, title = CASES[name]
        step(2 * k, f"{name}: simulating")
        res, m = _execute(sc, run)
        resolved.append(sc)
        step(2 * k + 1, f"{name}: figures and CSV")
        fig6_panels(res, out, letters, title)
        time_panels(res, out / f"{name}_time.png", f"{name}: {title}")
        res.to_csv(out / f"{name}.csv", every=2)
        m["simulated_s"] = float(res.t[-1] + run.rates.inner_dt)
        metrics[name] = m
        lines += [f"## {name}: {title}", "", sc.data.get("description", ""), "",
                  "| metric | value |", "| --- | --- |"]  # fmt: skip
        lines += [f"| {key} | {_fmt(v)} |" for key, v in m.items()]
        lines += ["", "| acceptance check | result |", "| --- | --- |"]
        for check in ACCEPTANCE[name]:
            lines.append(f"| {check.label} | {check.result(m)} |")
        lines.append("")
    tmp = out / "metrics.json.tmp"
    tmp.write_text(json.dumps(metrics, indent=2, allow_nan=False))
    tmp.replace(out / "metrics.json")
    (out / "metrics.md").write_text("\n".join(lines))
    (out / "provenance.json").write_text(json.dumps(provenance(resolved), indent=2))
    step(steps, "done")
    return metrics

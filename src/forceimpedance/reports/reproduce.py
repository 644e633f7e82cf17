"""The paper's two simulation cases (Fig. 6): run, plot, measure, report."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path

from forceimpedance.plotting.rcid import fig6_panels, time_panels
from forceimpedance.sim.arm import ArmRun
from forceimpedance.sim.rcid import RCIDRun
from forceimpedance.sim.result import SimulationResult
from forceimpedance.studies.acceptance import ACCEPTANCE
from forceimpedance.studies.metrics import scenario_metrics
from forceimpedance.studies.provenance import provenance
from forceimpedance.studies.scenario import Scenario, load, simulate


def run_case(
    name: str, overrides: Sequence[str] = ()
) -> tuple[Scenario, RCIDRun | ArmRun, SimulationResult, dict]:
    """Run one of the paper's cases and measure it.

    Parameters
    ----------
    name : str
        A registered scenario (``"case1"``, ``"case2"``, ``"arm_case1"``, ...) or a file.
    overrides : sequence of str
        ``--set`` assignments applied to the scenario.

    Returns
    -------
    scenario : Scenario
    run : RCIDRun or ArmRun
    result : SimulationResult
    metrics : dict
        :func:`~forceimpedance.studies.metrics.scenario_metrics` of the run.

    Raises
    ------
    ParameterError
        If the scenario or an override is invalid.
    SimulationError
        If the run stops.
    """
    sc = load(name)
    if overrides:
        sc = sc.with_overrides(list(overrides))
    run = sc.build()
    result = simulate(run)
    return sc, run, result, scenario_metrics(result, run, sc.data.get("metrics", {}))


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, float) and math.isfinite(v) else str(v)


def reproduce(out: str | Path, overrides: Sequence[str] = ()) -> dict:
    """Run both cases of Fig. 6, write its panels, CSVs and the metrics report.

    Writes ``fig6a.png`` .. ``fig6f.png``, ``case<n>_time.png``, ``case<n>.csv``,
    ``metrics.json``, ``metrics.md`` (the metrics and the acceptance lines of
    :data:`forceimpedance.studies.acceptance.ACCEPTANCE`) and ``provenance.json`` (what made
    them: versions, command, the resolved scenarios) into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder (created when missing).
    overrides : sequence of str
        ``--set`` assignments applied to both scenarios.

    Returns
    -------
    dict
        Case name to its metrics (with ``wall_time_s`` and ``simulated_s`` [s]).

    Raises
    ------
    ParameterError
        If a scenario or an override is invalid.
    SimulationError
        If a run stops.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {}
    resolved = []
    lines = ["# Reproduction of the paper's Fig. 6", ""]
    for name, letters, title in (
        ("case1", "abc", "force limited impedance control"),
        ("case2", "def", "position limited force control"),
    ):
        sc, run, res, m = run_case(name, overrides)
        resolved.append(sc)
        fig6_panels(res, out, letters, title)
        time_panels(res, out / f"{name}_time.png", f"{name}: {title}")
        res.to_csv(out / f"{name}.csv", every=2)
        m["wall_time_s"] = res.meta["wall_time_s"]
        m["simulated_s"] = float(res.t[-1] + run.rates.inner_dt)
        metrics[name] = m
        lines += [f"## {name}: {title}", "", sc.data.get("description", ""), "",
                  "| metric | value |", "| --- | --- |"]  # fmt: skip
        lines += [f"| {k} | {_fmt(v)} |" for k, v in m.items()]
        lines += ["", "| acceptance check | result |", "| --- | --- |"]
        for check in ACCEPTANCE[name]:
            lines.append(f"| {check.label} | {'pass' if check.passes(m) else 'FAIL'} |")
        lines.append("")
    tmp = out / "metrics.json.tmp"
    tmp.write_text(json.dumps(metrics, indent=2, allow_nan=False))
    tmp.replace(out / "metrics.json")
    (out / "metrics.md").write_text("\n".join(lines))
    (out / "provenance.json").write_text(json.dumps(provenance(resolved), indent=2))
    return metrics

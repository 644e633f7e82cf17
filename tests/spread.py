"""How much a simulation metric moves under perturbations that should not matter.

A test that asserts a simulated number (a peak, a settling time, a time over the cap, a
steady force, an RMS) holds only as well as that number is defined: the RCID's 16-bit DAC
and its quantised sensors make dead bands where the settled force depends on the path, so a
change in the last bit of anything upstream (another CPU's rounding, another numpy) moves a
peak by a fraction of a newton and makes a one-sample cap violation appear or vanish. This
module measures that spread, so that a tolerance can be set from it (at least 3x, said in a
comment beside the assertion) and re-checked (``tests/test_tolerances.py``, marked slow).

The perturbations, each a list of ``--set``-style overrides of a scenario:

- ``seed``: other noise seeds of the sensors;
- ``ulp``: one ulp of the surface's stiffness (``numpy.nextafter`` up and down), the
  smallest change of a parameter there is;
- ``half_step``: the plant step halved (the integration's own accuracy).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

Overrides = tuple[str, ...]


@dataclasses.dataclass(frozen=True)
class Spread:
    """The metrics of a base run and of its perturbed runs.

    Attributes
    ----------
    base : dict
        Metric name -> value of the unperturbed run.
    runs : dict
        Perturbation label -> (metric name -> value).
    """

    base: dict
    runs: dict

    def of(self, key: str) -> float:
        """The largest ``|perturbed - base|`` of metric ``key`` over the perturbations
        (inf when a perturbed run has it undefined and the base does not, or the reverse)."""
        b = self.base[key]
        worst = 0.0
        for metrics in self.runs.values():
            v = metrics[key]
            if b is None or v is None or not (math.isfinite(b) and math.isfinite(v)):
                if b != v:
                    return math.inf
                continue
            worst = max(worst, abs(v - b))
        return worst

    def range(self, key: str) -> tuple[float, float]:
        """The smallest and largest value of ``key`` over the base and perturbed runs."""
        values = [self.base[key], *(m[key] for m in self.runs.values())]
        return min(values), max(values)

    def table(self, keys: Sequence[str] | None = None) -> str:
        """One line per metric: base value, spread and range (for notes and comments)."""
        keys = list(self.base) if keys is None else list(keys)
        lines = []
        for key in keys:
            lo, hi = self.range(key)
            lines.append(f"{key}: base {self.base[key]:.6g}, spread {self.of(key):.3g} "
                         f"(range {lo:.6g} .. {hi:.6g})")  # fmt: skip
        return "\n".join(lines)


def stiffness_ulps(stiffness: float) -> list[Overrides]:
    """One ulp of the surface stiffness up and down, as overrides."""
    return [(f"surface.stiffness={float(np.nextafter(stiffness, d))!r}",) for d in (math.inf, 0.0)]


def scenario_perturbations(
    seed: int, stiffness: float, plant_dt: float, seeds: int = 4, half_step: bool = True
) -> dict[str, Overrides]:
    """The standard perturbations of an RCID scenario run: ``seeds`` other noise seeds,
    one ulp of the stiffness up and down, the plant step halved."""
    out = {f"seed={seed + k}": (f"seed={seed + k}",) for k in range(1, seeds + 1)}
    for over in stiffness_ulps(stiffness):
        out[over[0]] = over
    if half_step:
        out["half_step"] = (f"rates.plant_dt={plant_dt / 2!r}",)
    return out


def measure(run: Callable[[Overrides], Mapping[str, float]],
            perturbations: Mapping[str, Overrides]) -> Spread:  # fmt: skip
    """Run ``run(())`` and ``run(overrides)`` for every perturbation and collect the
    metrics.

    Parameters
    ----------
    run : callable
        ``run(overrides) -> {metric: value}``; ``overrides`` are appended to the case's own.
    perturbations : mapping
        Label -> overrides.

    Returns
    -------
    Spread
    """
    base = dict(run(()))
    runs = {label: dict(run(tuple(over))) for label, over in perturbations.items()}
    return Spread(base, runs)


def covers(tolerance: float, spread: float, factor: float = 3.0) -> bool:
    """Whether ``tolerance`` is at least ``factor`` times the measured ``spread``."""
    return tolerance >= factor * spread

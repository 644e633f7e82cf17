"""Simulation results: named signals on a common time base, exportable to CSV."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from forceimpedance.errors import ParameterError, SimulationError


@dataclass(frozen=True)
class SimulationResult:
    """Named signals of one run, all sampled at ``t``.

    Attribute access returns a signal: ``result.fe``. ``units`` maps each name to its unit,
    ``meta`` holds the run's settings (rates, gains) as plain values.
    """

    signals: dict[str, np.ndarray]
    units: dict[str, str]
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = None
        for name, sig in self.signals.items():
            if n is None:
                n = sig.shape[0]
            if sig.shape[0] != n:
                raise SimulationError(f"signal {name} has {sig.shape[0]} samples, expected {n}")
            if not np.all(np.isfinite(sig)):
                raise SimulationError(f"signal {name} holds non-finite values")
            sig.setflags(write=False)

    def __getattr__(self, name):
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    @property
    def names(self) -> list[str]:
        return list(self.signals)

    def __len__(self) -> int:
        return len(self.signals["t"])

    def window(self, t0: float, t1: float) -> SimulationResult:
        """The samples with t0 <= t <= t1."""
        m = (self.t >= t0) & (self.t <= t1)
        return SimulationResult({k: s[m] for k, s in self.signals.items()}, self.units, self.meta)

    def to_csv(self, path, every: int = 1) -> Path:
        """Write one column per signal (header ``name [unit]``), every ``every``-th sample."""
        if int(every) < 1:
            raise ParameterError(f"every must be >= 1, got {every!r}")
        path = Path(path)
        names = self.names
        cols = [self.signals[n][:: int(every)] for n in names]
        tmp = path.with_suffix(path.suffix + ".tmp")
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([f"{n} [{self.units.get(n, '-')}]" for n in names])
            for row in zip(*cols, strict=True):
                w.writerow([repr(float(x)) for x in row])
        tmp.replace(path)
        return path

"""Fault injection: scheduled sensor faults for the simulators (what the tests break)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError

# Bits of the per-sample injection code the compiled loops read.
from forceimpedance.kernels.faults import (
    INJ_FORCE_DROPOUT,
    INJ_FORCE_INF,
    INJ_FORCE_NAN,
    INJ_POSITION_NAN,
)

KINDS = {
    "force_nan": INJ_FORCE_NAN,
    "force_inf": INJ_FORCE_INF,
    "force_dropout": INJ_FORCE_DROPOUT,
    "position_nan": INJ_POSITION_NAN,
}


@strict_kwargs
@dataclass(frozen=True)
class Fault:
    """A sensor fault active for ``start <= t < stop`` [s]: ``kind`` one of force_nan,
    force_inf, force_dropout, position_nan."""

    kind: str
    start: float
    stop: float

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ParameterError(f"fault kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        start = v.nonnegative("fault.start", self.start)
        stop = v.finite("fault.stop", self.stop)
        if not stop > start:
            raise ParameterError(f"fault.stop must be > fault.start ({start!r} s), got {stop!r}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "stop", stop)


def injection(faults, t: np.ndarray) -> np.ndarray:
    """Per-sample injection codes (float array, bits above) at the instants ``t``."""
    codes = np.zeros(t.shape, dtype=np.int64)
    for f in faults or ():
        if not isinstance(f, Fault):
            raise ParameterError(f"faults must hold Fault objects, got {f!r}")
        codes[(t >= f.start) & (t < f.stop)] |= KINDS[f.kind]
    return codes.astype(float)

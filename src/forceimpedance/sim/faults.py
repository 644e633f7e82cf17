"""Fault injection: scheduled sensor faults for the simulators (what the tests break)."""

from __future__ import annotations

from collections.abc import Sequence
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
    """A sensor fault active for ``start <= t < stop``.

    Parameters
    ----------
    kind : {"force_nan", "force_inf", "force_dropout", "position_nan"}
        What the controller receives: a NaN or infinite force reading, no new force sample
        (the driver holds the last one, flagged stale), or NaN position and velocity
        readings (1-dof only).
    start : float
        First instant of the fault [s], >= 0.
    stop : float
        End of the fault [s] (excluded), > ``start``.

    Raises
    ------
    ParameterError
        If ``kind`` is unknown or the times are out of range.

    Examples
    --------
    >>> from forceimpedance import Fault
    >>> Fault("force_dropout", start=0.5, stop=0.6)
    Fault(kind='force_dropout', start=0.5, stop=0.6)
    """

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


def injection(faults: Sequence[Fault] | None, t: np.ndarray) -> np.ndarray:
    """Per-sample injection codes at the instants ``t``.

    Parameters
    ----------
    faults : sequence of Fault, optional
        The injected faults (None or empty: none).
    t : np.ndarray
        Sample instants [s].

    Returns
    -------
    np.ndarray
        The ``INJ_*`` bits of :mod:`forceimpedance.kernels.faults` active at each instant,
        as floats, shaped as ``t``.

    Raises
    ------
    ParameterError
        If an entry of ``faults`` is not a :class:`Fault`.
    """
    codes = np.zeros(t.shape, dtype=np.int64)
    for f in faults or ():
        if not isinstance(f, Fault):
            raise ParameterError(f"faults must hold Fault objects, got {f!r}")
        codes[(t >= f.start) & (t < f.stop)] |= KINDS[f.kind]
    return codes.astype(float)

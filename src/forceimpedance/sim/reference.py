"""Reference profiles: desired position trajectory and force limit, as functions of time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.profile import hermite5_many


class Profile:
    """A scalar signal of time with its first two derivatives."""

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError


@strict_kwargs
@dataclass(frozen=True)
class Constant(Profile):
    """A constant value."""

    value: float

    def __post_init__(self):
        object.__setattr__(self, "value", v.finite("value", self.value))

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        z = np.zeros_like(t)
        return np.full_like(t, self.value), z, z.copy()


@strict_kwargs
@dataclass(frozen=True)
class Waypoints(Profile):
    """Quintic segments through waypoints (:mod:`._profile`), held outside them.

    Parameters
    ----------
    times : sequence of float
        Strictly increasing times [s].
    values : sequence of float
        Values at those times (position [m] or force [N]).
    rates : sequence of float, optional
        Rates at those times (default 0: rest at every waypoint, minimum-jerk moves); the
        first and last must be 0. Equal rates with a consistent distance give a segment
        at constant speed.
    """

    times: tuple
    values: tuple
    rates: tuple | None = None

    def __post_init__(self):
        ts = tuple(v.finite(f"times[{i}]", t) for i, t in enumerate(self.times))
        vs = tuple(v.finite(f"values[{i}]", x) for i, x in enumerate(self.values))
        if len(ts) < 1 or len(ts) != len(vs):
            raise ParameterError(
                f"times and values must have the same length >= 1, got {len(ts)} and {len(vs)}"
            )
        rs = (
            (0.0,) * len(ts)
            if self.rates is None
            else tuple(v.finite(f"rates[{i}]", r) for i, r in enumerate(self.rates))
        )
        if len(rs) != len(ts):
            raise ParameterError(f"rates must have {len(ts)} values, got {len(rs)}")
        if rs[0] != 0.0 or rs[-1] != 0.0:
            raise ParameterError(f"rates must start and end at 0, got {rs[0]!r} and {rs[-1]!r}")
        for i in range(1, len(ts)):
            if ts[i] <= ts[i - 1]:
                raise ParameterError(
                    f"times must increase strictly, got times[{i}]={ts[i]} <= {ts[i - 1]}"
                )
        object.__setattr__(self, "times", ts)
        object.__setattr__(self, "values", vs)
        object.__setattr__(self, "rates", rs)

    def sample(self, t):
        t = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=float)))
        p = np.empty_like(t)
        vel = np.empty_like(t)
        acc = np.empty_like(t)
        hermite5_many(*self.arrays(), t, p, vel, acc)
        return p, vel, acc

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(times, values, rates) as float arrays, for the compiled simulators."""
        return np.array(self.times), np.array(self.values), np.array(self.rates)


@dataclass(frozen=True)
class Step(Profile):
    """``before`` until ``time``, ``after`` from then on (derivatives taken as zero)."""

    time: float
    before: float
    after: float

    def __post_init__(self):
        for name in ("time", "before", "after"):
            object.__setattr__(self, name, v.finite(name, getattr(self, name)))

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        z = np.zeros_like(t)
        return np.where(t < self.time, self.before, self.after), z, z.copy()


def as_profile(name: str, value) -> Profile:
    """Accept a Profile or a number (constant)."""
    if isinstance(value, Profile):
        return value
    return Constant(v.finite(name, value))

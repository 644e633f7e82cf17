"""Reference profiles: desired position trajectory and force limit, as functions of time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.profile import hermite5_many


class Profile:
    """A scalar signal of time with its first two derivatives.

    The base of :class:`Constant`, :class:`Waypoints` and :class:`Step`; a subclass
    implements :meth:`sample`.
    """

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The value and its first two derivatives at time(s) ``t``.

        Parameters
        ----------
        t : float or np.ndarray
            Time(s) [s].

        Returns
        -------
        value, rate, second_derivative : np.ndarray
            In the profile's unit (position [m] or force [N]), per s, per s^2.
        """
        raise NotImplementedError


@strict_kwargs
@dataclass(frozen=True)
class Constant(Profile):
    """A constant value.

    Parameters
    ----------
    value : float
        The value (position [m] or force [N]), finite.

    Raises
    ------
    ParameterError
        If ``value`` is not finite.

    Examples
    --------
    >>> from forceimpedance import Constant
    >>> Constant(100.0).sample([0.0, 1.0])
    (array([100., 100.]), array([0., 0.]), array([0., 0.]))
    """

    value: float

    def __post_init__(self):
        object.__setattr__(self, "value", v.finite("value", self.value))

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The value at time(s) ``t`` [s], derivatives zero (see :meth:`Profile.sample`).

        Parameters
        ----------
        t : float or np.ndarray
            Time(s) [s].

        Returns
        -------
        value, rate, second_derivative : np.ndarray
            Shaped as ``t``.
        """
        t = np.asarray(t, dtype=float)
        z = np.zeros_like(t)
        return np.full_like(t, self.value), z, z.copy()


@strict_kwargs
@dataclass(frozen=True)
class Waypoints(Profile):
    """Quintic segments through waypoints, held outside them.

    Each segment is the quintic Hermite interpolant of the values, rates and zero second
    derivatives at its ends (:func:`forceimpedance.kernels.profile.hermite5_many`).

    Parameters
    ----------
    times : sequence of float
        Strictly increasing times [s].
    values : sequence of float
        Values at those times (position [m] or force [N]).
    rates : sequence of float, optional
        Rates at those times [the values' unit per s] (default 0: rest at every waypoint,
        minimum-jerk moves); the first and last must be 0. Equal rates with a consistent
        distance give a segment at constant speed.

    Raises
    ------
    ParameterError
        If a value is not finite, the lengths differ, the times do not increase strictly,
        or the first or last rate is not 0.

    Examples
    --------
    A minimum-jerk move of 1 mm in 1 s:

    >>> from forceimpedance import Waypoints
    >>> xd = Waypoints(times=(0.0, 1.0), values=(0.0, 1e-3))
    >>> position, velocity, acceleration = xd.sample([0.0, 0.5, 1.0, 2.0])
    >>> position  # [m]
    array([0.    , 0.0005, 0.001 , 0.001 ])
    >>> velocity  # [m/s], 15/8 of the mean speed at mid-move
    array([0.      , 0.001875, 0.      , 0.      ])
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

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, rate and second derivative at time(s) ``t`` (see :meth:`Profile.sample`).

        Parameters
        ----------
        t : float or np.ndarray
            Time(s) [s]; before the first waypoint and after the last the value is held.

        Returns
        -------
        value, rate, second_derivative : np.ndarray
            At least 1-d, shaped as ``t``.
        """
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
    """``before`` until ``time``, ``after`` from then on (derivatives taken as zero).

    Parameters
    ----------
    time : float
        Time of the step [s], finite.
    before, after : float
        Values before and from ``time`` on (position [m] or force [N]), finite.

    Raises
    ------
    ParameterError
        If a value is not finite.

    Examples
    --------
    >>> from forceimpedance import Step
    >>> Step(time=1.0, before=0.0, after=50.0).sample([0.5, 1.0])[0]
    array([ 0., 50.])
    """

    time: float
    before: float
    after: float

    def __post_init__(self):
        for name in ("time", "before", "after"):
            object.__setattr__(self, name, v.finite(name, getattr(self, name)))

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The value at time(s) ``t``, derivatives zero (see :meth:`Profile.sample`).

        Parameters
        ----------
        t : float or np.ndarray
            Time(s) [s].

        Returns
        -------
        value, rate, second_derivative : np.ndarray
            Shaped as ``t``.
        """
        t = np.asarray(t, dtype=float)
        z = np.zeros_like(t)
        return np.where(t < self.time, self.before, self.after), z, z.copy()


def as_profile(name: str, value: Profile | float) -> Profile:
    """Accept a Profile or a number (constant).

    Parameters
    ----------
    name : str
        Name of the argument, for the error message.
    value : Profile or float
        A profile (returned as it is) or a finite number [the profile's unit] (made a
        :class:`Constant`).

    Returns
    -------
    Profile

    Raises
    ------
    ParameterError
        If ``value`` is neither a profile nor a finite number.
    """
    if isinstance(value, Profile):
        return value
    return Constant(v.finite(name, value))

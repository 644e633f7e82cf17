"""Validation helpers: each check raises ParameterError naming the parameter and its value."""

from __future__ import annotations

import functools
import inspect
import math
import os
import sys
from collections.abc import Sequence

import numpy as np

from forceimpedance.errors import ParameterError

MAX_AXES = 6

#: Sample periods of a control loop [s]: between 1 MHz and 1 Hz (no force-control loop runs
#: faster; one slower cannot hold a contact).
PERIOD_RANGE = (1e-6, 1.0)
#: Integration steps of a plant [s]: 1 ns (far below any mechanical time constant) to 1 s.
TIME_STEP_RANGE = (1e-9, 1.0)
#: Contact stiffness of a surface [N/m]: a foam's 1 N/m to 1e12 N/m, beyond any contact
#: (steel on steel over a square centimetre is about 1e9..1e10 N/m).
STIFFNESS_RANGE = (1.0, 1e12)


def _as_float(name: str, value: object) -> float:
    # a boolean or a string is not a number, even when float() would take it ("40", True)
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise ParameterError(f"{name} must be a real number, got {value!r}")
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(out):
        raise ParameterError(f"{name} must be finite, got {out!r}")
    return out


def real(name: str, value: object, unit: str = "", allowed: str = "") -> float:
    """Return ``value`` as a float, requiring a real number; +-inf is one (NaN is not).

    ``unit`` and ``allowed`` (what else the parameter takes) go into the message:
    ``fd must be a real number [N] or a Profile, got [100.0]``.
    """
    unit = f" [{unit}]" if unit else ""
    also = f" or {allowed}" if allowed else ""
    if isinstance(value, (bool, np.bool_, str, bytes)) or np.ndim(value) != 0:
        raise ParameterError(f"{name} must be a real number{unit}{also}, got {value!r}")
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number{unit}{also}, got {value!r}") from None
    if math.isnan(out):
        raise ParameterError(f"{name} must be a real number{unit}{also}, got nan")
    return out


def instance(name: str, value: object, cls: type | tuple[type, ...], what: str) -> object:
    """Return ``value``, requiring an instance of ``cls`` (``what`` names it in the
    message: ``surface must be an ElasticSurface, got float 2000000.0``)."""
    if not isinstance(value, cls):
        raise ParameterError(f"{name} must be {what}, got {type(value).__name__} {value!r}")
    return value


def positive(name: str, value: object) -> float:
    """Return ``value`` as a float, requiring it finite and > 0."""
    out = _as_float(name, value)
    if out <= 0.0:
        raise ParameterError(f"{name} must be > 0, got {out!r}")
    return out


def nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a float, requiring it finite and >= 0."""
    out = _as_float(name, value)
    if out < 0.0:
        raise ParameterError(f"{name} must be >= 0, got {out!r}")
    return out


def finite(name: str, value: object) -> float:
    """Return ``value`` as a float, requiring it finite."""
    return _as_float(name, value)


def in_range(name: str, value: object, low: float, high: float) -> float:
    """Return ``value`` as a float, requiring low <= value <= high."""
    out = _as_float(name, value)
    if not low <= out <= high:
        raise ParameterError(f"{name} must be in [{low}, {high}], got {out!r}")
    return out


def bounded(name: str, value: object, low: float, high: float, unit: str = "",
            why: str = "") -> float:  # fmt: skip
    """Return ``value`` as a float, requiring it > 0 and in the physical range [low, high].

    The message names the unit and ``why`` the range is what it is
    (``Md must be in [0.001, 1e+05] kg (...), got 1e-300``); a value <= 0 keeps the
    message of :func:`positive`.
    """
    out = positive(name, value)
    if not low <= out <= high:
        unit = f" {unit}" if unit else ""
        why = f" ({why})" if why else ""
        raise ParameterError(f"{name} must be in [{low:g}, {high:g}]{unit}{why}, got {out!r}")
    return out


def stiffness(name: str, value: object) -> float:
    """A surface's contact stiffness [N/m], in :data:`STIFFNESS_RANGE`."""
    return bounded(name, value, *STIFFNESS_RANGE, "N/m", "from a foam's to beyond any contact")


def period(name: str, value: object) -> float:
    """A control loop's sample period [s], in :data:`PERIOD_RANGE`."""
    return bounded(name, value, *PERIOD_RANGE, "s", "a sampled control loop runs at 1 Hz to 1 MHz")


def time_step(name: str, value: object) -> float:
    """A plant's integration step [s], in :data:`TIME_STEP_RANGE`."""
    return bounded(name, value, *TIME_STEP_RANGE, "s", "a plant integration step")


def axis_vector(name: str, value: object, check=positive, n: int | None = None) -> np.ndarray:
    """Per-axis values as a read-only float array of 1 to 6 entries.

    ``value`` is a scalar (broadcast to ``n`` axes, or one axis) or a sequence;
    ``check`` validates each entry and names it ``name[i]``.
    """
    if np.isscalar(value) or isinstance(value, (int, float)):
        count = 1 if n is None else n
        arr = np.full(count, check(name, value))
    else:
        seq = list(value) if isinstance(value, (Sequence, np.ndarray)) else None
        if seq is None:
            raise ParameterError(f"{name} must be a number or a sequence of numbers, got {value!r}")
        if not 1 <= len(seq) <= MAX_AXES:
            raise ParameterError(f"{name} must have 1 to {MAX_AXES} axis values, got {len(seq)}")
        if n is not None and len(seq) not in (1, n):
            raise ParameterError(f"{name} must have {n} axis values, got {len(seq)}")
        arr = np.array([check(f"{name}[{i}]", v) for i, v in enumerate(seq)], dtype=float)
        if n is not None and arr.size == 1:
            arr = np.full(n, arr[0])
    arr.setflags(write=False)
    return arr


def whole_multiple(name: str, value: float, base_name: str, base: float) -> int:
    """Return value/base as an int, requiring it whole (to 1e-9 relative)."""
    ratio = value / base
    k = round(ratio)
    if k < 1 or abs(ratio - k) > 1e-9 * max(1.0, ratio):
        raise ParameterError(
            f"{name} ({value!r} s) must be a whole multiple of {base_name} ({base!r} s)"
        )
    return int(k)


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def user_stacklevel() -> int:
    """The ``stacklevel`` for :func:`warnings.warn`, called by the function that warns,
    that points the warning at the first line outside this package: the user's call,
    however many of the package's functions and decorators (:func:`strict_kwargs`'s
    wrapper) lie between (the outermost frame when every frame is the package's)."""
    frame = sys._getframe(1)  # the function calling warnings.warn: its stacklevel 1
    level = 1
    while frame.f_back is not None and frame.f_code.co_filename.startswith(_PACKAGE_DIR):
        frame = frame.f_back
        level += 1
    return level


def strict_kwargs(obj):
    """Decorate a class (its ``__init__``) or a function so that an unknown keyword
    argument raises ParameterError listing the allowed names (instead of a TypeError that
    names none)."""
    target = obj.__init__ if isinstance(obj, type) else obj
    params = inspect.signature(target).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return obj
    allowed = [n for n, p in params.items() if n != "self" and p.kind is not p.VAR_POSITIONAL]
    label = obj.__qualname__

    @functools.wraps(target)
    def wrapper(*args, **kwargs):
        for key in kwargs:
            if key not in allowed:
                raise ParameterError(
                    f"unknown argument {key!r} for {label}; allowed: {', '.join(allowed)}"
                )
        return target(*args, **kwargs)

    if isinstance(obj, type):
        obj.__init__ = wrapper
        return obj
    return wrapper

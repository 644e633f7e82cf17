"""The registry of control laws: a law is registered once, by name, and reached by name.

The simulators, the batch runs, the suite, sweeps, the comparison and the linear analysis
take a law from here (or from the controller object built by it); no module outside a
law's own names it. The package's laws are listed in :data:`BUILTIN` with the module that
defines them, imported on first use (so that listing the names loads no compiler).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import PARAMS_HEADER, STATE_HEADER

#: The package's laws: name -> (module defining it, one-line description).
BUILTIN: dict[str, tuple[str, str]] = {
    "force_impedance": (
        "forceimpedance.laws.force_impedance", "force-impedance controller (Fig. 4)"),
    "force_impedance_adaptive": (
        "forceimpedance.laws.adaptive",
        "force-impedance, stiffness-adaptive force loop, reference feed-forward"),
    "impedance": ("forceimpedance.laws.impedance", "conventional impedance control (Fig. 1)"),
    "hybrid": (
        "forceimpedance.laws.hybrid", "hybrid force/position, contact switch (Raibert-Craig)"),
    "parallel": (
        "forceimpedance.laws.parallel", "parallel force/position (Chiaverini-Sciavicco)"),
    "force_tracking": (
        "forceimpedance.laws.force_tracking",
        "force-tracking impedance, adapted reference (after Seraji-Colbaugh)"),
}  # fmt: skip

#: How many state fields a law may name as its recorded signals (the RCID's record has
#: room for four per axis).
MAX_SIGNALS = 4

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_LAWS: dict[str, Law] = {}


@dataclass(frozen=True)
class LinearRegime:
    """Where a law is affine, for reading its linear maps off its own step
    (:func:`forceimpedance.controllers.linear.linear_maps`).

    Parameters
    ----------
    state : tuple of str
        The state fields of the maps, in order.
    base_state : mapping
        The state (field -> value) about which the step is affine; fields not named are 0.
    base_inputs : mapping
        The inputs (``x v fe xd vd ad fd`` -> value) of that operating point; 0 if not
        named. A unit change of any state or input must keep the law in the regime.
    params : mapping
        Parameter fields set (in a copy) to put the law in the regime, e.g. a clip's
        limit at ``inf`` for the unclipped regime.
    """

    state: tuple[str, ...]
    base_state: Mapping[str, float] = field(default_factory=dict)
    base_inputs: Mapping[str, float] = field(default_factory=dict)
    params: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Law:
    """A control law: its records, its compiled step and how to build its controller.

    Parameters
    ----------
    name : str
        Registered name (lower case, digits, underscores).
    description : str
        One line, for listings.
    params, state : np.dtype
        The law's record layouts (:func:`forceimpedance.controllers.records.layout`).
    step : compiled function
        The per-axis step (:func:`forceimpedance.kernels.jit.law_kernel`).
    build : callable
        ``build(period, free, contact, options) -> Controller``: the controller from a
        scenario's gains (``free``, ``contact``: :class:`~forceimpedance.Impedance`, the
        latter possibly None) and the law's own options (a mapping, e.g. ``KF``); an
        unknown option is refused with a ParameterError.
    options : tuple of str
        The option names ``build`` takes.
    signals : tuple of str
        State fields the simulators record, before each step (at most
        :data:`MAX_SIGNALS`); the results name them as the state does.
    units : mapping of str to str
        The unit of each signal (e.g. ``{"u_push": "m"}``; "" if not given).
    setpoint : bool
        True when ``fd`` is a desired force to track, False when it is a limit.
    task_options : mapping
        Options the RCID's task-space runs give the law, unless the run sets them (e.g.
        the baselines' ``force_axes``: which of the six task axes are force controlled).
    linear : LinearRegime, optional
        The regime in which the linear analysis reads the law (None: not analysed).
    kf_bound : bool
        True when its force loop is Fig. 4's limited push integrator at a fixed gain
        ``KF``, which the KF bounds model (the RCID axis model's pre-run check, the arm's
        position-interface analysis); False: those checks do not apply to it.
    module : str
        The module that registers the law (imported by a process that meets the name
        without the law, e.g. a sweep's worker unpickling a controller).
    """

    name: str
    description: str
    params: np.dtype
    state: np.dtype
    step: Any
    build: Callable
    options: tuple[str, ...] = ()
    signals: tuple[str, ...] = ()
    units: Mapping[str, str] = field(default_factory=dict)
    setpoint: bool = False
    task_options: Mapping[str, Any] = field(default_factory=dict)
    linear: LinearRegime | None = None
    kf_bound: bool = False
    module: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ParameterError(f"law name must be lower case letters, digits and "
                                 f"underscores, got {self.name!r}")  # fmt: skip
        for what, dt, header in (("params", self.params, PARAMS_HEADER),
                                 ("state", self.state, STATE_HEADER)):  # fmt: skip
            if not isinstance(dt, np.dtype) or dt.names is None:
                raise ParameterError(f"law {self.name}: {what} must be a record dtype "
                                     f"(laws.records.layout), got {dt!r}")  # fmt: skip
            if dt.names[: len(header)] != header or any(
                dt.fields[n][0] != np.float64 for n in dt.names
            ):
                raise ParameterError(f"law {self.name}: {what} must be float64 fields "
                                     f"starting with {header}, got {dt.names}")  # fmt: skip
            if (dt.metadata or {}).get("law") != self.name:
                raise ParameterError(f"law {self.name}: {what} must be made for this law "
                                     f"(laws.records.layout({self.name!r}, ...))")  # fmt: skip
        bad = [s for s in self.signals if s not in self.state.names or s in STATE_HEADER]
        if bad or len(self.signals) > MAX_SIGNALS:
            raise ParameterError(f"law {self.name}: signals must be at most {MAX_SIGNALS} of "
                                 f"its state fields {self.state.names[1:]}, got "
                                 f"{self.signals}")  # fmt: skip
        if not callable(self.build):
            raise ParameterError(f"law {self.name}: build must be callable, got {self.build!r}")

    @functools.cached_property
    def _code(self):
        from forceimpedance.kernels.jit import law_address

        return law_address(self.step)

    @property
    def address(self):
        """The address of the law's step as a C-callable function of the one law signature
        (:func:`forceimpedance.kernels.jit.law_address`; compiled, or loaded from the cache,
        on first use): what the compiled loops take, so that each compiles once for every
        law. The code lives as long as the law."""
        return self._code[0]

    @property
    def signal_columns(self) -> np.ndarray:
        """The state columns of :attr:`signals`, padded with -1 to :data:`MAX_SIGNALS`
        (what the compiled loops record)."""
        cols = [self.state.names.index(s) for s in self.signals]
        return np.array(cols + [-1] * (MAX_SIGNALS - len(cols)), dtype=np.int64)


def register(law: Law, replace: bool = False) -> Law:
    """Register ``law`` under its name.

    Parameters
    ----------
    law : Law
        The law.
    replace : bool
        Allow replacing a law registered under the same name (a package law included).

    Returns
    -------
    Law
        ``law``.

    Raises
    ------
    ParameterError
        If ``law`` is not a :class:`Law` or the name is taken and ``replace`` is False.
    """
    if not isinstance(law, Law):
        raise ParameterError(f"register takes a Law, got {type(law).__name__}")
    old = _LAWS.get(law.name)
    taken = old is not None and old is not law and old.module != law.module
    builtin = law.name in BUILTIN and BUILTIN[law.name][0] != law.module
    if (taken or builtin) and not replace:
        raise ParameterError(f"a law named {law.name!r} is registered already (replace=True "
                             f"to replace it)")  # fmt: skip
    _LAWS[law.name] = law
    return law


def names() -> tuple[str, ...]:
    """Every law's name: the package's (in :data:`BUILTIN` order), then those registered
    since."""
    return tuple(BUILTIN) + tuple(n for n in _LAWS if n not in BUILTIN)


def describe(name: str) -> str:
    """The one-line description of a law (a package law's without importing it).

    Parameters
    ----------
    name : str
        A name of :func:`names`.

    Returns
    -------
    str
    """
    if name in _LAWS:
        return _LAWS[name].description
    if name in BUILTIN:
        return BUILTIN[name][1]
    return get(name).description


def get(name: str, module: str = "") -> Law:
    """The law registered as ``name``.

    Parameters
    ----------
    name : str
        A name of :func:`names`.
    module : str, optional
        A module to import if the name is not registered yet (the module a law records,
        :attr:`Law.module`).

    Returns
    -------
    Law

    Raises
    ------
    ParameterError
        If no law of that name is registered.
    """
    law = _LAWS.get(name)
    if law is not None:
        return law
    where = BUILTIN[name][0] if name in BUILTIN else module
    if where:
        if where.endswith(".py"):
            load_file(where)
        else:
            importlib.import_module(where)
        law = _LAWS.get(name)
        if law is not None:
            return law
    raise ParameterError(f"controller must be one of {', '.join(names())}, got {name!r}")


def law_of(records: np.ndarray) -> Law:
    """The law whose record layout ``records`` has (a controller's ``params`` or
    ``state_array``).

    Parameters
    ----------
    records : np.ndarray
        Records of a law's ``PARAMS`` or ``STATE``.

    Returns
    -------
    Law

    Raises
    ------
    ParameterError
        If the records carry no law's name.
    """
    meta = getattr(getattr(records, "dtype", None), "metadata", None) or {}
    if "law" not in meta:
        raise ParameterError("records must be a law's PARAMS or STATE records (a "
                             "controller's params or state_array)")  # fmt: skip
    return get(meta["law"])


_FILES: dict[str, tuple[str, ...]] = {}  # resolved path -> the names its import registered


def load_file(path: str | Path) -> tuple[str, ...]:
    """Import a Python file that registers laws (a law of your own) and return the names
    it registered.

    The laws it registers record the file's path as their :attr:`Law.module`, so that a
    process that meets their name (a sweep's worker) loads the same file. A file is
    imported once per process.

    Parameters
    ----------
    path : str or Path
        The ``.py`` file.

    Returns
    -------
    tuple of str
        The names of the laws the file registered.

    Raises
    ------
    ParameterError
        If the file does not exist, is not a ``.py`` file, fails to import (the error named)
        or registers no law.
    """
    p = Path(path).expanduser()
    if p.suffix != ".py" or not p.is_file():
        raise ParameterError(f"law file must be an existing .py file, got {str(path)!r}")
    key = str(p.resolve())
    if key in _FILES:
        return _FILES[key]
    mod_name = "forceimpedance_law_" + hashlib.sha1(key.encode()).hexdigest()[:12]
    spec = importlib.util.spec_from_file_location(mod_name, key)
    module = importlib.util.module_from_spec(spec)
    before = set(_LAWS)
    sys.modules[mod_name] = module
    try:
        spec.loader.exec_module(module)
    except ParameterError:
        sys.modules.pop(mod_name, None)
        raise
    except Exception as exc:  # the user's file: its error, in one line
        sys.modules.pop(mod_name, None)
        raise ParameterError(f"law file {str(path)!r} failed to import: "
                             f"{type(exc).__name__}: {exc}") from None  # fmt: skip
    # the laws the file registered (not the package's that its imports brought in)
    added = tuple(n for n, law in _LAWS.items() if law.module == mod_name or (
        n not in before and not (n in BUILTIN and law.module == BUILTIN[n][0])))
    if not added:
        raise ParameterError(f"law file {str(path)!r} registered no law "
                             "(forceimpedance.laws.register)")  # fmt: skip
    for n in added:  # the file's path: a process that meets the name loads the same file
        law = _LAWS[n]
        object.__setattr__(law, "module", key)
    _FILES[key] = added
    return added

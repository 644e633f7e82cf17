"""Simulation results: named signals on a common time base, exportable to CSV."""

from __future__ import annotations

import contextlib
import csv
import os
import secrets
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.sim.contact_status import ContactStatus, contact_status


@dataclass(frozen=True)
class SimulationResult:
    """Named signals of one run, all sampled at ``t``.

    Attribute access returns a signal: ``result.fe``. The signals are made read-only.
    :func:`~forceimpedance.sim.onedof.simulate_1dof` records ``t`` [s], ``x``, ``v``, ``a``
    (plant position [m], velocity [m/s], acceleration [m/s^2]), ``xd``, ``vd`` (desired
    position and velocity), ``fe`` (contact force [N]), ``xe`` (surface position [m]),
    ``fd`` (force limit [N], when given), and the controller's ``acc_ref`` [m/s^2],
    ``x_ref``, ``x_delta``, ``u_push``, ``u_pull`` [m], ``fe_meas`` (measured force [N]),
    ``fault`` (fault bits), ``force_integral`` [N] and ``engaged`` (the baselines' switch).

    Parameters
    ----------
    signals : dict of str to np.ndarray
        Signal name to samples; every array has the same first dimension, and ``"t"``
        (time [s]) is one of them. Values must be finite.
    units : dict of str to str
        Signal name to unit (``"m"``, ``"N"``, ``"m/s^2"``, ``"1"`` for a pure number).
    meta : dict
        The run's settings (rates, gains, plant) as plain values.

    Raises
    ------
    SimulationError
        If the signals have different lengths or hold non-finite values (a diverged run).

    Examples
    --------
    >>> import numpy as np
    >>> from forceimpedance import SimulationResult
    >>> r = SimulationResult(
    ...     {"t": np.array([0.0, 0.1, 0.2]), "fe": np.array([0.0, 5.0, 10.0])},
    ...     {"t": "s", "fe": "N"},
    ... )
    >>> r.fe, r.units["fe"]
    (array([ 0.,  5., 10.]), 'N')
    >>> r.names, len(r)
    (['t', 'fe'], 3)
    >>> r.window(0.05, 0.2).t
    array([0.1, 0.2])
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

    @cached_property
    def contact_status(self) -> ContactStatus:
        """Whether the recorded contact force oscillates, grows or was lost (computed on
        first use): :func:`forceimpedance.sim.contact_status.contact_status` of the force
        along the force-controlled axis (``fe``, on the RCID and the arm ``fe_z``) against
        ``fd`` when recorded, with the reference's planned penetration (``xd - xe``; RCID
        and arm: ``xd_z - surface_z``) when recorded. ``result.contact_status.status`` is
        ``"ok"``, ``"chatter"``, ``"limit_cycle"``, ``"diverging"`` or ``"lost"``; a result
        without a force signal is ``"ok"``."""
        sig = self.signals
        force = sig.get("fe", sig.get("fe_z"))
        if force is None or "t" not in sig:
            return ContactStatus("ok")
        depth = None
        if "fe" in sig and "xd" in sig and "xe" in sig:
            depth = sig["xd"] - sig["xe"]
        elif "fe" not in sig and "xd_z" in sig and "surface_z" in sig:
            depth = sig["xd_z"] - sig["surface_z"]
        return contact_status(sig["t"], force, sig.get("fd"), depth)

    @property
    def names(self) -> list[str]:
        """The signal names, in recording order."""
        return list(self.signals)

    def __len__(self) -> int:
        return len(self.signals["t"])

    def window(self, t0: float, t1: float) -> SimulationResult:
        """The samples with t0 <= t <= t1.

        Parameters
        ----------
        t0, t1 : float
            Start and end of the window [s] (both included).

        Returns
        -------
        SimulationResult
            The same signals, units and meta, cut to the window.
        """
        m = (self.t >= t0) & (self.t <= t1)
        return SimulationResult({k: s[m] for k, s in self.signals.items()}, self.units, self.meta)

    def to_csv(self, path: str | Path, every: int = 1) -> Path:
        """Write one column per signal (header ``name [unit]``), every ``every``-th sample.

        The file is written to a temporary name and then renamed (never left half written).

        Parameters
        ----------
        path : str or Path
            The CSV file.
        every : int
            Keep every ``every``-th sample, >= 1.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        ParameterError
            If ``every`` is not an integer >= 1, or ``path`` is a folder or cannot be
            written (a missing folder, no permission); nothing is left behind.
        """
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ParameterError(f"every must be an integer >= 1 (samples), got {every!r}")
        every = int(every)
        try:
            path = Path(path)
        except TypeError:
            raise ParameterError(f"path must be a file path, got {path!r}") from None
        if path.is_dir():
            raise ParameterError(f"path must be a file, got {str(path)!r} (a folder)")
        names = self.names
        cols = [self.signals[n][::every] for n in names]
        # a name of its own beside the file (never a user's file.tmp; two writers apart)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except OSError as exc:
            raise ParameterError(f"path must be a file you may write, got {str(path)!r} "
                                 f"({exc.strerror or exc})") from None  # fmt: skip
        try:
            with open(fd, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow([f"{n} [{self.units.get(n, '-')}]" for n in names])
                for row in zip(*cols, strict=True):
                    w.writerow([repr(float(x)) for x in row])
            os.replace(tmp, path)
        except BaseException as exc:  # a full disk, Ctrl-C: no half-written file is left
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            if isinstance(exc, OSError):
                raise ParameterError(f"path must be a file you may write, got {str(path)!r} "
                                     f"({exc.strerror or exc})") from None  # fmt: skip
            raise
        return path

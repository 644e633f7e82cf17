"""What made a result: written beside it so that a run can be told apart and made again."""

from __future__ import annotations

import datetime
import platform
import sys
from importlib import metadata

from forceimpedance import __version__
from forceimpedance.kernels.jit import HAVE_NUMBA
from forceimpedance.studies.scenario import Scenario, load


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def provenance(scenarios: list[Scenario], argv: list[str] | None = None,
               extra: dict | None = None) -> dict:  # fmt: skip
    """The record of what produced a result.

    Parameters
    ----------
    scenarios : list of Scenario
        The scenarios run, as resolved (after ``--set``): their data hold every value that
        differs from the defaults, the seed included.
    argv : list of str, optional
        The command line (default: this process's).
    extra : dict, optional
        More of what made the result, JSON-ready (a sweep's spec and points, a suite's
        cases), stored under its own keys.

    Returns
    -------
    dict
        ``forceimpedance`` (version), ``python``, ``numpy``, ``numba`` (None: interpreted
        kernels), ``platform``, ``command``, ``created_utc``, ``scenarios`` (per name: its
        source and resolved data) and the keys of ``extra``, JSON-ready.
    """
    out = {
        "forceimpedance": __version__,
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "numba": _version("numba") if HAVE_NUMBA else None,
        "platform": platform.platform(),
        "command": list(sys.argv if argv is None else argv),
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "scenarios": {sc.name: {"source": sc.source, "data": sc.data} for sc in scenarios},
    }
    out.update(extra or {})
    return out


def suite_provenance(cases: list) -> dict:
    """What a comparison ran: each case's data (defaults merged) and, for an RCID case, its
    scenario with the case's overrides, resolved (per case: two cases may modify one
    scenario differently).

    Parameters
    ----------
    cases : list of forceimpedance.studies.compare.Case
        The cases run.

    Returns
    -------
    dict
        Case name to ``plant``, ``data`` and (RCID) ``scenario`` (its ``source`` and
        resolved ``data``), JSON-ready: for :func:`provenance`'s ``extra`` as ``cases``.
    """
    out = {}
    for c in cases:
        out[c.name] = {"plant": c.plant, "data": c.data}
        if c.plant == "rcid":
            sc = load(c.data.get("scenario", ""))
            sets = c.data.get("set", [])
            sc = sc.with_overrides(list(sets)) if sets else sc
            out[c.name]["scenario"] = {"source": sc.source, "data": sc.data}
    return out

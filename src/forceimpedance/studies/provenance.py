"""What made a result: written beside it so that a run can be told apart and made again."""

from __future__ import annotations

import dataclasses
import datetime
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from forceimpedance import __version__
from forceimpedance.kernels.jit import HAVE_NUMBA
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.studies.scenario import Scenario, load


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def _git(*args: str) -> str | None:
    """``git args`` in the package's source tree, stripped; None where that is not a git
    checkout (an installed wheel) or git is missing."""
    try:
        done = subprocess.run(["git", *args], cwd=Path(__file__).resolve().parent,
                              capture_output=True, text=True, timeout=10, check=False)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def source_revision() -> dict:
    """The source the library runs from (the version number alone does not tell two
    checkouts apart).

    Returns
    -------
    dict
        ``commit`` (the checkout's sha) and ``modified`` (whether tracked files differ
        from it); both None outside a git checkout (an installed wheel) or without git.
    """
    commit = _git("rev-parse", "HEAD")
    if commit is None:
        return {"commit": None, "modified": None}
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"commit": commit, "modified": None if status is None else bool(status)}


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
        ``forceimpedance`` (version), ``source`` (:func:`source_revision`), ``python``,
        ``numpy``, ``numba`` (None: interpreted kernels), ``platform``, ``command``,
        ``created_utc``, ``scenarios`` (per name: its source and resolved data),
        ``defaults`` (the values a scenario does not record because it did not set them:
        ``adaptation``, the adaptive controller's StiffnessAdaptation) and the keys of
        ``extra``, JSON-ready.
    """
    out = {
        "forceimpedance": __version__,
        "source": source_revision(),
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "numba": _version("numba") if HAVE_NUMBA else None,
        "platform": platform.platform(),
        "command": list(sys.argv if argv is None else argv),
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "scenarios": {sc.name: {"source": sc.source, "data": sc.data} for sc in scenarios},
        "defaults": {"adaptation": dataclasses.asdict(StiffnessAdaptation())},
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

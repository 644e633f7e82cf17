"""What made a result: written beside it so that a run can be told apart and made again."""

from __future__ import annotations

import datetime
import platform
import sys
from importlib import metadata

from forceimpedance import __version__
from forceimpedance.kernels.jit import HAVE_NUMBA
from forceimpedance.studies.scenario import Scenario


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def provenance(scenarios: list[Scenario], argv: list[str] | None = None) -> dict:
    """The record of what produced a result.

    Parameters
    ----------
    scenarios : list of Scenario
        The scenarios run, as resolved (after ``--set``): their data hold every value that
        differs from the defaults, the seed included.
    argv : list of str, optional
        The command line (default: this process's).

    Returns
    -------
    dict
        ``forceimpedance`` (version), ``python``, ``numpy``, ``numba`` (None: interpreted
        kernels), ``platform``, ``command``, ``created_utc`` and ``scenarios`` (per name: its
        source and resolved data), JSON-ready.
    """
    return {
        "forceimpedance": __version__,
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "numba": _version("numba") if HAVE_NUMBA else None,
        "platform": platform.platform(),
        "command": list(sys.argv if argv is None else argv),
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "scenarios": {sc.name: {"source": sc.source, "data": sc.data} for sc in scenarios},
    }

"""Control laws as plug-ins: each law in its own module, registered once.

A law is a :class:`Law`: its parameter and state records, its compiled per-axis step
(one signature for every law: :func:`forceimpedance.kernels.jit.law_kernel`), how its
controller is built from a scenario's gains, the state it records and the regime its
linear maps are read in. The package's laws (:data:`BUILTIN`) are the modules of this
package, imported on first use; a law of your own, in your own file, is one
:func:`register` call away from every simulator, the comparison, sweeps and the linear
analysis (``examples/plot_07_own_law.py``). The controller classes are defined with their
laws and named here too.
"""

from __future__ import annotations

import importlib

from forceimpedance.controllers.records import index_of, layout
from forceimpedance.controllers.registry import (
    BUILTIN,
    MAX_SIGNALS,
    Law,
    LinearRegime,
    describe,
    get,
    law_of,
    load_file,
    names,
    register,
)

_CLASSES = {
    "AdaptiveForceImpedanceController": "adaptive",
    "StiffnessAdaptation": "adaptation",
    "ForceImpedanceController": "force_impedance",
    "NewImpedanceController": "force_impedance",
    "ImpedanceController": "impedance",
    "HybridController": "hybrid",
    "ParallelController": "parallel",
    "ForceTrackingImpedanceController": "force_tracking",
}


def __getattr__(name: str):
    if name in _CLASSES:
        value = getattr(importlib.import_module(f"{__name__}.{_CLASSES[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "BUILTIN",
    "MAX_SIGNALS",
    "Law",
    "LinearRegime",
    "describe",
    "get",
    "index_of",
    "law_of",
    "layout",
    "load_file",
    "names",
    "register",
    *_CLASSES,
]

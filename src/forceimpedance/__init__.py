"""forceimpedance: force-impedance control of robot manipulators.

The package is layered, and imports run one way (``docs/architecture.md``):

- :mod:`.kernels`: the compiled loops, the guard around every law, contact laws and plant
  models;
- :mod:`.controllers`: the controller object, the gain sets, the factory;
- :mod:`.laws`: the control laws, each a plug-in in its own module, and their registry;
- :mod:`.plants`: the 1-dof plant and the RCID (surface, sensors, inner loop);
- :mod:`.sim`: rates, references, faults, results and the simulators;
- :mod:`.analysis`: transfer functions, stability bounds, the sampled loop, gain design;
- :mod:`.studies`: scenarios, suites and sweeps, metrics, comparison, reproduction;
- :mod:`.plotting`: the figures; :mod:`.cli`: the ``fic`` command line.

The names below are the everyday API.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # what the lazy names below resolve to, for type checkers and readers
    from forceimpedance.controllers.gains import (
        ContactSwitch,
        ForceLoop,
        ForcePI,
        Impedance,
        paper_impedance,
    )
    from forceimpedance.controllers.law_config import LawConfig
    from forceimpedance.errors import (
        ForceImpedanceError,
        ParameterError,
        SimulationError,
        StabilityError,
        StabilityWarning,
        UnstableContactWarning,
    )
    from forceimpedance.laws import (
        AdaptiveForceImpedanceController,
        ForceImpedanceController,
        ForceTrackingImpedanceController,
        HybridController,
        ImpedanceController,
        NewImpedanceController,
        ParallelController,
        StiffnessAdaptation,
    )
    from forceimpedance.plants.onedof import ElasticSurface, ForceSensor, InnerLoop, Surface
    from forceimpedance.sim import (
        Constant,
        Fault,
        Rates,
        SimulationResult,
        Step,
        Waypoints,
        simulate_1dof,
    )

#: the everyday API: name -> the module that defines it. The names are imported on first
#: use (PEP 562), so that ``import forceimpedance`` (and the ``fic`` command line, which
#: imports ``forceimpedance.cli``) loads neither numpy nor numba: the command line's own
#: handlers are in place before those load (a Ctrl-C or a bad NUMBA_* variable during
#: their import is one line, not a traceback).
_LAZY = {
    **dict.fromkeys(("AdaptiveForceImpedanceController", "ForceImpedanceController",
                     "ForceTrackingImpedanceController", "HybridController",
                     "ImpedanceController", "NewImpedanceController", "ParallelController",
                     "StiffnessAdaptation"), "forceimpedance.laws"),
    **dict.fromkeys(("ContactSwitch", "ForceLoop", "ForcePI", "Impedance", "paper_impedance"),
                    "forceimpedance.controllers.gains"),
    "LawConfig": "forceimpedance.controllers.law_config",
    **dict.fromkeys(("ForceImpedanceError", "ParameterError", "SimulationError",
                     "StabilityError", "StabilityWarning", "UnstableContactWarning"),
                    "forceimpedance.errors"),
    **dict.fromkeys(("ElasticSurface", "ForceSensor", "InnerLoop", "Surface"),
                    "forceimpedance.plants.onedof"),
    **dict.fromkeys(("Constant", "Fault", "Rates", "SimulationResult", "Step", "Waypoints",
                     "simulate_1dof"), "forceimpedance.sim"),
}  # fmt: skip
_SUBPACKAGES = ("analysis", "cli", "controllers", "errors", "kernels", "laws", "plants",
                "plotting", "reports", "sim", "spatial", "studies")  # fmt: skip


def __getattr__(name: str):
    """The everyday API's names and the subpackages, imported on first use."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # once: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_SUBPACKAGES})


__version__ = "0.2.0"

__all__ = [
    "AdaptiveForceImpedanceController",
    "Constant",
    "ContactSwitch",
    "ElasticSurface",
    "Fault",
    "ForceImpedanceController",
    "ForceImpedanceError",
    "ForceLoop",
    "ForcePI",
    "ForceSensor",
    "ForceTrackingImpedanceController",
    "HybridController",
    "Impedance",
    "ImpedanceController",
    "InnerLoop",
    "LawConfig",
    "NewImpedanceController",
    "ParallelController",
    "ParameterError",
    "Rates",
    "SimulationError",
    "SimulationResult",
    "StabilityError",
    "StabilityWarning",
    "StiffnessAdaptation",
    "UnstableContactWarning",
    "Step",
    "Surface",
    "Waypoints",
    "paper_impedance",
    "simulate_1dof",
]

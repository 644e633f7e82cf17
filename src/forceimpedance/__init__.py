"""forceimpedance: force-impedance control of robot manipulators.

The package is layered, and imports run one way (``docs/architecture.md``):

- :mod:`.kernels`: compiled control laws, contact laws and plant models;
- :mod:`.controllers`: the controllers over the kernel laws, their gains, the registry;
- :mod:`.plants`: the 1-dof plant and the RCID (surface, sensors, inner loop);
- :mod:`.sim`: rates, references, faults, results and the simulators;
- :mod:`.analysis`: transfer functions, stability bounds, the sampled loop, gain design;
- :mod:`.studies`: scenarios, suites and sweeps, metrics, comparison, reproduction;
- :mod:`.plotting`: the figures; :mod:`.cli`: the ``fic`` command line.

The names below are the everyday API.
"""

from forceimpedance.controllers import (
    ForceImpedanceController,
    ForceTrackingImpedanceController,
    HybridController,
    ImpedanceController,
    NewImpedanceController,
    ParallelController,
)
from forceimpedance.controllers.gains import (
    ContactSwitch,
    ForceLoop,
    ForcePI,
    Impedance,
    paper_impedance,
)
from forceimpedance.errors import (
    ForceImpedanceError,
    ParameterError,
    SimulationError,
    StabilityError,
    StabilityWarning,
    UnstableContactWarning,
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

__version__ = "0.2.0"

__all__ = [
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
    "NewImpedanceController",
    "ParallelController",
    "ParameterError",
    "Rates",
    "SimulationError",
    "SimulationResult",
    "StabilityError",
    "StabilityWarning",
    "UnstableContactWarning",
    "Step",
    "Surface",
    "Waypoints",
    "paper_impedance",
    "simulate_1dof",
]

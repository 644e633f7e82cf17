"""forceimpedance: force-impedance control of robot manipulators.

Controllers (:mod:`.controllers`), plants and environments, simulators, closed-loop
analysis (:mod:`.analysis`) and the ``fic`` command line.
"""

from .controllers import (
    ForceImpedanceController,
    ForceTrackingImpedanceController,
    HybridController,
    ImpedanceController,
    NewImpedanceController,
    ParallelController,
)
from .environment import ElasticSurface
from .errors import ForceImpedanceError, ParameterError, SimulationError, StabilityWarning
from .gains import ContactSwitch, ForceLoop, ForcePI, Impedance, paper_impedance
from .plant import InnerLoop
from .record import SimulationResult
from .sensors import Fault, ForceSensor
from .simulation import Constant, Rates, Step, Waypoints, simulate_1dof

__version__ = "0.1.0"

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
    "StabilityWarning",
    "Step",
    "Waypoints",
    "paper_impedance",
    "simulate_1dof",
]

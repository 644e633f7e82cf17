"""Discrete-time interaction controllers (one kernel, :mod:`._kernel`)."""

from .base import Controller, ControllerOutput, ControllerState
from .baselines import ForceTrackingImpedanceController, HybridController, ParallelController
from .factory import CONTROLLERS, build_controller
from .laws import ForceImpedanceController, ImpedanceController, NewImpedanceController

__all__ = [
    "CONTROLLERS",
    "build_controller",
    "Controller",
    "ControllerOutput",
    "ControllerState",
    "ForceImpedanceController",
    "ForceTrackingImpedanceController",
    "HybridController",
    "ImpedanceController",
    "NewImpedanceController",
    "ParallelController",
]

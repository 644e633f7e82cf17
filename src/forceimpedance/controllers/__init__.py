"""Discrete-time interaction controllers over the one kernel of the laws
(:mod:`forceimpedance.kernels.controller`), their gains and the registry."""

from forceimpedance.controllers.base import Controller, ControllerOutput, ControllerState
from forceimpedance.controllers.baselines import (
    ForceTrackingImpedanceController,
    HybridController,
    ParallelController,
)
from forceimpedance.controllers.factory import CONTROLLERS, build_controller
from forceimpedance.controllers.gains import StiffnessAdaptation
from forceimpedance.controllers.laws import (
    AdaptiveForceImpedanceController,
    ForceImpedanceController,
    ImpedanceController,
    NewImpedanceController,
)

__all__ = [
    "AdaptiveForceImpedanceController",
    "StiffnessAdaptation",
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

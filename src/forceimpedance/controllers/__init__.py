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
from forceimpedance.kernels.controller import (
    F_ACT_SAT,
    F_DROPOUT,
    F_FORCE_SAT,
    F_INVALID,
    F_STALE,
)

__all__ = [
    "F_ACT_SAT",
    "F_DROPOUT",
    "F_FORCE_SAT",
    "F_INVALID",
    "F_STALE",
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

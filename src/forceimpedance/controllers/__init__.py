"""Discrete-time interaction controllers: the controller object over a law, the gain sets,
the registry of laws and the factory (the laws and their controller classes are in
:mod:`forceimpedance.laws`)."""

from forceimpedance.controllers.base import Controller, ControllerOutput, ControllerState
from forceimpedance.controllers.factory import build_controller, controller_names
from forceimpedance.controllers.law_config import LawConfig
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
    "Controller",
    "ControllerOutput",
    "ControllerState",
    "LawConfig",
    "build_controller",
    "controller_names",
]

"""Discrete-time interaction controllers: the controller object over a law, the gain sets,
the registry of laws and the factory (the laws and their controller classes are in
:mod:`forceimpedance.laws`).

The names are imported on first use (PEP 562): importing a submodule that needs no
compiler (:mod:`~forceimpedance.controllers.gains`) loads no kernel, so that the command
line builds its parser without numba.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # what the lazy names resolve to, for type checkers and readers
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

_LAZY = {
    **dict.fromkeys(("Controller", "ControllerOutput", "ControllerState"),
                    "forceimpedance.controllers.base"),
    **dict.fromkeys(("build_controller", "controller_names"),
                    "forceimpedance.controllers.factory"),
    "LawConfig": "forceimpedance.controllers.law_config",
    **dict.fromkeys(("F_ACT_SAT", "F_DROPOUT", "F_FORCE_SAT", "F_INVALID", "F_STALE"),
                    "forceimpedance.kernels.controller"),
}  # fmt: skip


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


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

"""Transducers of the 1-dof simulator (the RCID's are in :mod:`forceimpedance.rcid.sensors`)."""

from .faults import Fault, injection
from .force import ForceSensor

__all__ = ["Fault", "ForceSensor", "injection"]

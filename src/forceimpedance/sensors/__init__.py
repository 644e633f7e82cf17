"""Transducers of the 1-dof simulator (the RCID's are in :mod:`forceimpedance.rcid.sensors`)."""

from .force import ForceSensor

__all__ = ["ForceSensor"]

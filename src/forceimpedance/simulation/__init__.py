"""Simulators, timing and references."""

from .rates import Rates
from .reference import Constant, Profile, Step, Waypoints
from .sim1d import simulate_1dof

__all__ = ["Constant", "Profile", "Rates", "Step", "Waypoints", "simulate_1dof"]

"""Simulators: rates, reference profiles, injected faults, the result object, and the runners
(1-dof, batched 1-dof, RCID single and batched)."""

from forceimpedance.sim.batch import BatchResult, Member, simulate_1dof_batch
from forceimpedance.sim.faults import Fault, injection
from forceimpedance.sim.onedof import simulate_1dof
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.reference import Constant, Profile, Step, Waypoints
from forceimpedance.sim.result import SimulationResult

__all__ = [
    "BatchResult",
    "Constant",
    "Fault",
    "Member",
    "Profile",
    "Rates",
    "SimulationResult",
    "Step",
    "Waypoints",
    "injection",
    "simulate_1dof",
    "simulate_1dof_batch",
]

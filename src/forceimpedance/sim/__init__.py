"""Simulators: rates, reference profiles, injected faults, the result object, and the runners
(1-dof, batched 1-dof, RCID single and batched, the arm), each plant's run a description
that simulates itself (:mod:`forceimpedance.sim.runner`)."""

from forceimpedance.sim.batch import BatchResult, Member, simulate_1dof_batch
from forceimpedance.sim.faults import Fault, injection
from forceimpedance.sim.onedof import OneDofRun, simulate_1dof
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.reference import Constant, Profile, Step, Waypoints
from forceimpedance.sim.result import SimulationResult
from forceimpedance.sim.runner import Run, simulate

__all__ = [
    "BatchResult",
    "Constant",
    "Fault",
    "Member",
    "OneDofRun",
    "Profile",
    "Rates",
    "Run",
    "SimulationResult",
    "Step",
    "Waypoints",
    "injection",
    "simulate",
    "simulate_1dof",
    "simulate_1dof_batch",
]

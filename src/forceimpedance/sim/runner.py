"""One pattern for every plant's runner: a run description that simulates itself.

A run is a frozen description of everything a simulation needs (its plant's parameters,
its surface, its law or controller, its rates, its task) with a ``plant`` name and a
``simulate(rec_every)`` method returning a :class:`~forceimpedance.sim.result.SimulationResult`
with named signals: :class:`~forceimpedance.sim.onedof.OneDofRun` (the 1-dof plant),
:class:`~forceimpedance.sim.rcid.RCIDRun` (the RCID), :class:`~forceimpedance.sim.arm.ArmRun`
(the MuJoCo arm). The callers (scenarios, the reproduction, the command line) call
:func:`simulate` on any of them instead of branching on the plant.
"""

from __future__ import annotations

from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.sim.result import SimulationResult

#: The plants a run can describe.
PLANTS = ("1dof", "rcid", "arm")


@runtime_checkable
class Run(Protocol):
    """What every plant's run description provides.

    Attributes
    ----------
    plant : str
        The plant's name (:data:`PLANTS`).
    """

    plant: ClassVar[str]

    def simulate(self, rec_every: int = 1) -> SimulationResult:
        """Simulate the run.

        Parameters
        ----------
        rec_every : int
            Record every ``rec_every``-th inner-loop tick.

        Returns
        -------
        SimulationResult
        """
        ...


def checked_inject(inject, n_ctrl: int) -> np.ndarray:
    """The acceleration a run's ``simulate`` adds to the controller's task reference (the
    RCID's and the arm's ``inject``), checked: one row of 6 finite values per controller
    step [m/s^2, rad/s^2].

    Parameters
    ----------
    inject : array_like
        The rows.
    n_ctrl : int
        Controller steps of the run.

    Returns
    -------
    np.ndarray
        ``inject`` as a C-contiguous float array of shape ``(n_ctrl, 6)``.

    Raises
    ------
    ParameterError
        If the shape is not ``(n_ctrl, 6)`` or a value is not finite.
    """
    inject = np.ascontiguousarray(inject, dtype=float)
    if inject.shape != (n_ctrl, 6) or not np.all(np.isfinite(inject)):
        raise ParameterError(
            f"inject must be {n_ctrl} x 6 finite values (one row per controller step), "
            f"got shape {inject.shape}"
        )
    return inject


def simulate(run: Run, rec_every: int = 1) -> SimulationResult:
    """Simulate any plant's run.

    Parameters
    ----------
    run : Run
        A run description (:class:`~forceimpedance.sim.onedof.OneDofRun`,
        :class:`~forceimpedance.sim.rcid.RCIDRun`, :class:`~forceimpedance.sim.arm.ArmRun`).
    rec_every : int
        Record every ``rec_every``-th inner-loop tick (the 1-dof plant records every
        plant step: 1 only).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ParameterError
        If ``run`` is not a run description.
    """
    if not isinstance(run, Run) or getattr(run, "plant", None) not in PLANTS:
        raise ParameterError(f"run must be a run description (OneDofRun, RCIDRun, ArmRun), "
                             f"got {type(run).__name__}")  # fmt: skip
    return run.simulate(rec_every=rec_every)

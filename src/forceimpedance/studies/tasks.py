"""Ready-made 1-dof tasks (the demo of the command line)."""

from __future__ import annotations

from forceimpedance.analysis.stability import check_controller_stability
from forceimpedance.controllers.gains import (
    DEFAULT_ALPHA,
    PAPER_KE,
    PAPER_KF,
    Impedance,
    paper_impedance,
)
from forceimpedance.laws import ForceImpedanceController
from forceimpedance.plants.onedof import ElasticSurface, InnerLoop
from forceimpedance.sim import Rates, Waypoints, simulate_1dof
from forceimpedance.sim.result import SimulationResult


def approach_contact_retract(
    Ke: float = PAPER_KE,
    fd: float = 100.0,
    KF: float = PAPER_KF,
    alpha: float = DEFAULT_ALPHA,
    shallow: float = 0.3e-3,
    deep: float = 3e-3,
    start: float = -5e-3,
    impedance: Impedance | None = None,
    contact: Impedance | None = None,
    rates: Rates | None = None,
    inner_loop: InnerLoop | None = None,
    strict: bool = False,
) -> SimulationResult:
    """Approach a surface at xe = 0, press ``shallow`` then ``deep`` into it, retract.

    Times: approach 0-1 s, dwell to 2 s, press deeper 2-3 s, dwell to 4 s, retract 4-5 s,
    dwell to 6 s. With the paper's gains and fd = 100 N the shallow reference penetration
    (0.3 mm, about 50 N through the series stiffness) stays below the limit (impedance
    control) and the deep one (3 mm, about 500 N planned) is capped at fd (force control).
    Before running, ``KF`` is checked against the sampled loop's bound for ``Ke`` at the
    run's rates and inner loop (:func:`~forceimpedance.analysis.check_controller_stability`);
    after it, the result's ``contact_status`` tells whether the force oscillated or the
    contact was lost.

    Parameters
    ----------
    Ke : float
        Surface stiffness [N/m], > 0 (default 2e6, the paper's).
    fd : float
        Force limit [N], >= 0.
    KF : float
        Force-loop integral gain [1/s], > 0.
    alpha : float
        Pulling limit factor [-], >= 0.
    shallow, deep : float
        Reference penetrations of the two presses [m].
    start : float
        Start (and end) of the reference, off the surface [m].
    impedance : Impedance, optional
        Free-space dynamics (default: the paper's, one axis) [kg, N s/m, N/m].
    contact : Impedance, optional
        Contact dynamics of the new impedance structure (default: ``impedance``, the
        conventional case) [kg, N s/m, N/m].
    rates : Rates, optional
        Simulation periods (default 0.1 / 1 / 2 ms).
    inner_loop : InnerLoop, optional
        Inner-loop model (default: ideal).
    strict : bool
        Refuse (StabilityError) instead of warning when ``KF`` is beyond the bound.

    Returns
    -------
    SimulationResult
        6 s of the run (:func:`~forceimpedance.sim.onedof.simulate_1dof`).

    Raises
    ------
    ParameterError
        If a value is out of range.
    SimulationError
        If the run diverges.
    StabilityError
        With ``strict``, if ``KF`` is at or beyond the sampled-loop bound.

    Warns
    -----
    StabilityWarning
        If ``KF`` is at or beyond the sampled-loop bound (without ``strict``).
    UnstableContactWarning
        If the recorded force oscillates or grows, or the contact is lost while the task
        means it.
    """
    rates = rates or Rates()
    inner_loop = inner_loop or InnerLoop("ideal")
    imp = impedance or paper_impedance(1)
    ctrl = ForceImpedanceController(rates.controller_dt, imp, contact or imp, KF=KF,
                                    alpha=alpha)  # fmt: skip
    xd = Waypoints((0.0, 1.0, 2.0, 3.0, 4.0, 5.0), (start, shallow, shallow, deep, deep, start))
    check_controller_stability(ctrl, Ke, inner_loop, inner_dt=rates.inner_dt,
                               on_unstable="raise" if strict else "warn")  # fmt: skip
    return simulate_1dof(
        ctrl, ElasticSurface(Ke, 0.0), xd, fd=fd, duration=6.0, rates=rates, inner_loop=inner_loop
    )

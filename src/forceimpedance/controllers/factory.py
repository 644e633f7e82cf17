"""Build any controller by name, from the gains a scenario holds."""

from __future__ import annotations

from collections.abc import Sequence

from forceimpedance._validate import strict_kwargs
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.baselines import (
    ForceTrackingImpedanceController,
    HybridController,
    ParallelController,
)
from forceimpedance.controllers.gains import (
    DEFAULT_ALPHA,
    PAPER_KF,
    ContactSwitch,
    ForcePI,
    Impedance,
    StiffnessAdaptation,
)
from forceimpedance.controllers.laws import (
    AdaptiveForceImpedanceController,
    ForceImpedanceController,
    ImpedanceController,
)
from forceimpedance.errors import ParameterError

#: name -> (class, one-line description)
CONTROLLERS = {
    "force_impedance": (ForceImpedanceController, "force-impedance controller (Fig. 4)"),
    "force_impedance_adaptive": (
        AdaptiveForceImpedanceController,
        "force-impedance, stiffness-adaptive force loop, reference feed-forward",
    ),
    "impedance": (ImpedanceController, "conventional impedance control (Fig. 1)"),
    "hybrid": (HybridController, "hybrid force/position, contact switch (Raibert-Craig)"),
    "parallel": (ParallelController, "parallel force/position (Chiaverini-Sciavicco)"),
    "force_tracking": (
        ForceTrackingImpedanceController,
        "force-tracking impedance, adapted reference (after Seraji-Colbaugh)",
    ),
}


@strict_kwargs
def build_controller(
    name: str,
    period: float,
    free: Impedance,
    contact: Impedance | None = None,
    KF: float | Sequence[float] = PAPER_KF,
    alpha: float | Sequence[float] = DEFAULT_ALPHA,
    force_pi: ForcePI | None = None,
    switch: ContactSwitch | None = None,
    force_axes: bool | Sequence[bool] = True,
    adaptation: StiffnessAdaptation | None = None,
) -> Controller:
    """The controller ``name`` (a key of :data:`CONTROLLERS`).

    The paper's controllers use ``free``, ``contact``, ``KF``, ``alpha`` (the adaptive one
    ignores ``KF``: it schedules its own, :class:`StiffnessAdaptation`); the conventional
    impedance controller and the baselines use ``free`` as their impedance / position gains,
    and the baselines ``force_pi`` (default: the class's), ``switch`` and ``force_axes``;
    the other arguments are ignored.

    Parameters
    ----------
    name : str
        ``"force_impedance"``, ``"force_impedance_adaptive"``, ``"impedance"``,
        ``"hybrid"``, ``"parallel"`` or ``"force_tracking"``.
    period : float
        Sample period [s], > 0.
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` (the impedance ``Md, Bd, Kd`` of the
        conventional controller, the position gains ``M, B, K`` of the baselines)
        [kg, N s/m, N/m].
    contact : Impedance, optional
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] of the force-impedance controller
        (default: ``free``).
    KF : float or sequence of float
        Force-loop integral gain [1/s], > 0 (force-impedance controller).
    alpha : float or sequence of float
        Pulling limit factor [-], >= 0 (force-impedance controller).
    force_pi : ForcePI, optional
        The baselines' PI force loop (default: the class's).
    switch : ContactSwitch, optional
        The baselines' contact detection (default: :class:`ContactSwitch`'s).
    force_axes : bool or sequence of bool
        The baselines' force-controlled axes (default: every axis).
    adaptation : StiffnessAdaptation, optional
        The adaptive controller's estimate and schedule (default: its defaults); refused
        for the other controllers.

    Returns
    -------
    Controller
        A new controller, at rest.

    Raises
    ------
    ParameterError
        If ``name`` is not a registered controller or a gain is out of range.

    Examples
    --------
    >>> from forceimpedance.controllers import build_controller
    >>> from forceimpedance.controllers.gains import paper_impedance
    >>> build_controller("hybrid", 2e-3, paper_impedance(1))
    HybridController(period=0.002, n_axes=1)
    """
    if name not in CONTROLLERS:
        raise ParameterError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    cls = CONTROLLERS[name][0]
    if adaptation is not None and name != "force_impedance_adaptive":
        raise ParameterError(
            f"adaptation applies to controller force_impedance_adaptive only, got {name!r}"
        )
    if name == "force_impedance":
        return cls(period, free, contact, KF=KF, alpha=alpha)
    if name == "force_impedance_adaptive":
        # KF: scheduled by the kernel
        return cls(period, free, contact, adaptation=adaptation, alpha=alpha)
    if name == "impedance":
        return cls(period, free)
    return cls(period, free, force_pi, force_axes, switch)

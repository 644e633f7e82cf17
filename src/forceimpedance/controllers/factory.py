"""Build any controller by name, from the gains a scenario holds."""

from __future__ import annotations

from forceimpedance._validate import strict_kwargs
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
)
from forceimpedance.controllers.laws import ForceImpedanceController, ImpedanceController
from forceimpedance.errors import ParameterError

#: name -> (class, one-line description)
CONTROLLERS = {
    "force_impedance": (ForceImpedanceController, "force-impedance controller (Fig. 4)"),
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
    KF=PAPER_KF,
    alpha=DEFAULT_ALPHA,
    force_pi: ForcePI | None = None,
    switch: ContactSwitch | None = None,
    force_axes=True,
):
    """The controller ``name`` (a key of :data:`CONTROLLERS`).

    The paper's controllers use ``free``, ``contact``, ``KF``, ``alpha``; the conventional
    impedance controller and the baselines use ``free`` as their impedance / position gains,
    and the baselines ``force_pi`` (default: the class's), ``switch`` and ``force_axes``."""
    if name not in CONTROLLERS:
        raise ParameterError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    cls = CONTROLLERS[name][0]
    if name == "force_impedance":
        return cls(period, free, contact, KF=KF, alpha=alpha)
    if name == "impedance":
        return cls(period, free)
    return cls(period, free, force_pi, force_axes, switch)

"""Build any registered law's controller by name, from the gains a scenario holds."""

from __future__ import annotations

from collections.abc import Mapping

from forceimpedance.controllers import registry
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import Impedance
from forceimpedance.controllers.law_config import LawConfig


def controller_names() -> tuple[str, ...]:
    """Every registered law's name (the package's first)."""
    return registry.names()


def build_controller(name: str, period: float, free: Impedance, contact: Impedance | None = None,
                     options: Mapping | None = None, **more) -> Controller:  # fmt: skip
    """The controller of the law ``name`` (:func:`forceimpedance.laws.names`).

    Parameters
    ----------
    name : str
        A registered law, e.g. ``"force_impedance"``, ``"force_impedance_adaptive"``,
        ``"impedance"``, ``"hybrid"``, ``"parallel"``, ``"force_tracking"`` or one of
        your own.
    period : float
        Sample period [s], in [1e-6, 1].
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` (the impedance ``Md, Bd, Kd`` of the
        conventional controller, the position gains ``M, B, K`` of the baselines)
        [kg, N s/m, N/m].
    contact : Impedance, optional
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m] (default: ``free``; the laws
        without a contact admittance do not use it).
    options : mapping, optional
        The law's own options (:attr:`forceimpedance.laws.Law.options`: ``KF``, ``alpha``
        for ``force_impedance``; ``adaptation``, ``alpha`` for the adaptive law; ``force``,
        ``force_axes``, ``switch`` for the baselines).
    **more
        More options, merged into ``options``.

    Returns
    -------
    Controller
        A new controller, at rest.

    Raises
    ------
    ParameterError
        If ``name`` is not a registered law, an option is not one of the law's, or a gain
        is out of range.

    Examples
    --------
    >>> from forceimpedance.controllers import build_controller
    >>> from forceimpedance.controllers.gains import paper_impedance
    >>> build_controller("hybrid", 2e-3, paper_impedance(1))
    HybridController(period=0.002, n_axes=1)
    """
    return LawConfig(name, options, **more).build(period, free, contact)

"""Build any registered law's controller by name, from the gains a scenario holds."""

from __future__ import annotations

from collections.abc import Mapping

from forceimpedance.controllers import registry
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import Impedance
from forceimpedance.errors import ParameterError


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
    law = registry.get(name)
    opts = dict(options or {})
    opts.update(more)
    unknown = [o for o in opts if o not in law.options]
    if unknown:
        allowed = ", ".join(law.options) or "none"
        raise ParameterError(f"{unknown[0]} does not apply to controller {name} (its options: "
                             f"{allowed})")  # fmt: skip
    return law.build(period, free, contact, opts)


def build_from_fields(name: str, period: float, free: Impedance, contact: Impedance | None,
                      fields: Mapping, given: Mapping = ()) -> Controller:  # fmt: skip
    """The controller of the law ``name`` from a run description's fields: of ``fields``
    (option name -> value), those that are options of the law and not None; every entry
    of ``given`` that is not None must be an option of the law.

    Parameters
    ----------
    name : str
        A registered law.
    period : float
        Sample period [s].
    free, contact : Impedance
        Free-space and contact dynamics (``contact`` may be None).
    fields : mapping
        Candidate options with defaults, e.g. a run's ``KF``, ``alpha``.
    given : mapping
        Options the run sets explicitly (None: not set), e.g. ``adaptation``, ``force``,
        ``switch`` and the run's own ``options``.

    Returns
    -------
    Controller

    Raises
    ------
    ParameterError
        If an entry of ``given`` is not an option of the law.
    """
    law = registry.get(name)
    opts = {k: x for k, x in fields.items() if k in law.options and x is not None}
    for key, value in dict(given).items():
        if value is None:
            continue
        if key not in law.options:
            takers = [n for n in registry.BUILTIN if key in registry.get(n).options]
            where = f"applies to controller {', '.join(takers)}, not" if takers else "is not"
            raise ParameterError(f"{key} {where} an option of controller {name}; allowed: "
                                 f"{', '.join(law.options) or 'none'}")  # fmt: skip
        opts[key] = value
    return law.build(period, free, contact, opts)

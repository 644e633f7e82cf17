"""A run's control law as data: a registered law's name and its own options.

The simulators' run descriptions (:class:`~forceimpedance.sim.rcid.RCIDRun`,
:class:`~forceimpedance.sim.arm.ArmRun`) hold one :class:`LawConfig` instead of a law's name
and the union of every law's options; the run builds the controller from it at its own
period and with its own gains.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from forceimpedance.controllers import registry
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import Impedance
from forceimpedance.errors import ParameterError


def _frozen(value: Any) -> Any:
    """A list (or nested lists) as a tuple, so that the configuration hashes and pickles."""
    if isinstance(value, list | tuple):
        return tuple(_frozen(x) for x in value)
    return value


@dataclass(frozen=True, init=False)
class LawConfig:
    """A registered law and the options its controller is built with.

    Parameters
    ----------
    name : str
        A registered law (:func:`forceimpedance.laws.names`; default the paper's
        ``"force_impedance"``).
    options : mapping or sequence of (str, object) pairs, optional
        The law's own options (:attr:`forceimpedance.laws.Law.options`, e.g. ``KF`` [1/s]
        and ``alpha`` [-] for ``force_impedance``, ``adaptation`` for the adaptive law,
        ``force``, ``force_axes``, ``switch`` for the baselines). Options not given take
        the law's defaults.
    **more
        More options, merged into ``options``.

    Raises
    ------
    ParameterError
        If ``name`` is not a registered law or an option is not one of its options (values
        are checked by the law when the controller is built).

    Examples
    --------
    >>> from forceimpedance.controllers.law_config import LawConfig
    >>> LawConfig("force_impedance", KF=30.0)
    LawConfig(name='force_impedance', options=(('KF', 30.0),))
    >>> LawConfig("hybrid", KF=30.0)
    Traceback (most recent call last):
    ...
    forceimpedance.errors.ParameterError: KF does not apply to controller hybrid (its options: force, force_axes, switch)
    """  # noqa: E501

    name: str
    options: tuple[tuple[str, Any], ...]

    def __init__(self, name: str = "force_impedance",
                 options: Mapping | tuple | None = None, **more) -> None:  # fmt: skip
        if not isinstance(name, str):
            raise ParameterError(f"controller must be a law's name "
                                 f"({', '.join(registry.names())}), got {name!r}")  # fmt: skip
        law = registry.get(name)  # an unknown name: the error lists the registered ones
        opts = dict(options or {})
        opts.update(more)
        unknown = [k for k in opts if k not in law.options]
        if unknown:
            raise ParameterError(f"{unknown[0]} does not apply to controller {name} (its "
                                 f"options: {', '.join(law.options) or 'none'})")  # fmt: skip
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "options",
                           tuple((k, _frozen(opts[k])) for k in sorted(opts)))  # fmt: skip

    @property
    def law(self) -> registry.Law:
        """The registered law."""
        return registry.get(self.name)

    def get(self, key: str, default: Any = None) -> Any:
        """An option as set here.

        Parameters
        ----------
        key : str
            The option's name.
        default : object, optional
            What to return when the option is not set (the law then uses its own default).

        Returns
        -------
        object
        """
        return dict(self.options).get(key, default)

    def with_options(self, **options) -> LawConfig:
        """A copy with more options set.

        Parameters
        ----------
        **options
            Options of the law, replacing those set here.

        Returns
        -------
        LawConfig
        """
        return LawConfig(self.name, {**dict(self.options), **options})

    def build(self, period: float, free: Impedance, contact: Impedance | None,
              defaults: Mapping | None = None) -> Controller:  # fmt: skip
        """The controller, at rest.

        Parameters
        ----------
        period : float
            Sample period [s].
        free, contact : Impedance
            Free-space and contact dynamics [kg, N s/m, N/m] (``contact`` may be None).
        defaults : mapping, optional
            Options a runner gives the law unless set here (e.g. the law's
            :attr:`~forceimpedance.laws.Law.task_options`, the arm's force axes); those
            that are not options of the law are left out.

        Returns
        -------
        Controller
        """
        law = self.law
        opts = {k: x for k, x in dict(defaults or {}).items() if k in law.options}
        opts.update(self.options)
        return law.build(period, free, contact, opts)

"""Multi-rate timing: plant integration step, inner-loop period, controller period."""

from __future__ import annotations

from dataclasses import dataclass

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs


@strict_kwargs
@dataclass(frozen=True)
class Rates:
    """Three nested periods [s], each a whole multiple of the one below.

    Defaults: plant 0.1 ms (10 kHz), inner acceleration loop 1 ms (1 kHz), controller
    2 ms (500 Hz), the rates of the paper's RCID (section 4).

    Parameters
    ----------
    plant_dt : float
        Plant integration step h [s], > 0.
    inner_dt : float
        Inner acceleration loop period Ti [s], a whole multiple of ``plant_dt``.
    controller_dt : float
        Controller period Tc [s], a whole multiple of ``inner_dt``.

    Raises
    ------
    ParameterError
        If a period is not > 0 or not a whole multiple of the one below (the error names
        both).

    Examples
    --------
    >>> from forceimpedance import Rates
    >>> rates = Rates()
    >>> rates.controller_dt, rates.plant_per_inner, rates.inner_per_controller
    (0.002, 10, 2)
    >>> Rates(plant_dt=1e-4, inner_dt=1e-3, controller_dt=2.5e-3)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    forceimpedance.errors.ParameterError: controller_dt (0.0025 s) must be a whole multiple ...
    """

    plant_dt: float = 1e-4
    inner_dt: float = 1e-3
    controller_dt: float = 2e-3

    def __post_init__(self):
        for name in ("plant_dt", "inner_dt", "controller_dt"):
            object.__setattr__(self, name, v.positive(name, getattr(self, name)))
        v.whole_multiple("inner_dt", self.inner_dt, "plant_dt", self.plant_dt)
        v.whole_multiple("controller_dt", self.controller_dt, "inner_dt", self.inner_dt)

    @property
    def plant_per_inner(self) -> int:
        """Plant steps per inner-loop period [-]."""
        return v.whole_multiple("inner_dt", self.inner_dt, "plant_dt", self.plant_dt)

    @property
    def inner_per_controller(self) -> int:
        """Inner-loop periods per controller period [-]."""
        return v.whole_multiple("controller_dt", self.controller_dt, "inner_dt", self.inner_dt)

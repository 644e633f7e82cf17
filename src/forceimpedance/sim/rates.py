"""Multi-rate timing: plant integration step, inner-loop period, controller period, and
the step budget of one run.

**Step budget.** A run may take at most :data:`MAX_PLANT_STEPS` plant steps (``duration /
plant_dt``; 3e7), the MuJoCo arm at most :data:`MAX_ARM_PLANT_STEPS` (2e6): about two
minutes of simulation on one core for each (the compiled RCID loop does about 2.6e5 plant
steps per second, the 1-dof loop over 1e6, the arm's Python loop around MuJoCo about 1.3e4;
measured on the 2-core development machine). The paper's cases take 4.1e5 (RCID, 0.1 ms
steps, 41 s) and 8.2e4 (arm, 0.5 ms, 41 s). A run beyond it is refused before anything is
computed (:meth:`Rates.plant_steps`), as is a run shorter than one controller period.
"""

from __future__ import annotations

from dataclasses import dataclass

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError

#: Most plant steps one run may take (the compiled 1-dof and RCID loops): 3e7, about two
#: minutes of the RCID loop on one core.
MAX_PLANT_STEPS = 30_000_000
#: Most plant (MuJoCo) steps one arm run may take: 2e6, about two and a half minutes of its
#: Python loop on one core.
MAX_ARM_PLANT_STEPS = 2_000_000


@strict_kwargs
@dataclass(frozen=True)
class Rates:
    """Three nested periods [s], each a whole multiple of the one below.

    Defaults: plant 0.1 ms (10 kHz), inner acceleration loop 1 ms (1 kHz), controller
    2 ms (500 Hz), the rates of the paper's RCID (section 4).

    Parameters
    ----------
    plant_dt : float
        Plant integration step h [s], in [1e-9, 1]; a run may take at most 3e7 plant
        steps (``duration / plant_dt``; the arm 2e6).
    inner_dt : float
        Inner acceleration loop period Ti [s], in [1e-6, 1], a whole multiple of
        ``plant_dt``.
    controller_dt : float
        Controller period Tc [s], in [1e-6, 1], a whole multiple of ``inner_dt``; a run
        lasts at least one.

    Raises
    ------
    ParameterError
        If a period is out of its range (``plant_dt`` in [1e-9, 1] s, ``inner_dt`` and
        ``controller_dt`` in [1e-6, 1] s: a sampled control loop runs between 1 MHz and
        1 Hz) or not a whole multiple of the one below (the error names both).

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
        object.__setattr__(self, "plant_dt", v.time_step("plant_dt", self.plant_dt))
        for name in ("inner_dt", "controller_dt"):
            object.__setattr__(self, name, v.period(name, getattr(self, name)))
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

    def plant_steps(self, duration: float, budget: int = MAX_PLANT_STEPS,
                    prefix: str = "") -> int:  # fmt: skip
        """The plant steps of a run of ``duration``, refused beyond ``budget``.

        Parameters
        ----------
        duration : float
            Simulated time [s], > 0 and at least one controller period.
        budget : int
            Most plant steps allowed (default :data:`MAX_PLANT_STEPS`; the arm's runner
            passes :data:`MAX_ARM_PLANT_STEPS`).
        prefix : str
            Put before the key names in the message (``"rates."`` for a scenario).

        Returns
        -------
        int
            ``round(duration / plant_dt)``.

        Raises
        ------
        ParameterError
            If ``duration`` is not > 0 or shorter than one controller period (no control
            step), or the run would take more than ``budget`` plant steps (the message
            gives the count, the budget and what to change).

        Examples
        --------
        >>> from forceimpedance import Rates
        >>> Rates().plant_steps(41.0)
        410000
        >>> Rates(plant_dt=1e-7).plant_steps(41.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        forceimpedance.errors.ParameterError: the run would take 4.1e+08 plant steps ...
        """
        duration = v.positive("duration", duration)
        if duration < self.controller_dt * (1.0 - 1e-9):
            raise ParameterError(
                f"duration ({duration!r} s) must be at least {prefix}controller_dt "
                f"({self.controller_dt!r} s): the run would have no controller step"
            )
        steps = duration / self.plant_dt
        if steps > budget:
            raise ParameterError(
                f"the run would take {steps:.3g} plant steps (duration {duration:g} s / "
                f"{prefix}plant_dt {self.plant_dt:g} s), more than the budget of {budget:.3g} "
                f"plant steps of one run (about two minutes of simulation): use a longer "
                f"{prefix}plant_dt or a shorter duration"
            )
        return int(round(steps))

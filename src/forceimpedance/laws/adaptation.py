"""The configuration of the stiffness-adaptive law (:mod:`forceimpedance.laws.adaptive`)."""

from __future__ import annotations

from dataclasses import dataclass

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs

#: The force noise [N] the law assumes when neither its configuration nor the run's sensor
#: model gives one (the 1-dof sensor's and the RCID's force channel's order).
DEFAULT_FORCE_NOISE = 0.1


@strict_kwargs
@dataclass(frozen=True)
class StiffnessAdaptation:
    """The stiffness-adaptive force loop (controller ``force_impedance_adaptive``).

    An online estimate of the contact compliance ``1/Ke`` (recursive least squares with
    forgetting on the high-passed force and position, :func:`forceimpedance.laws.adaptive.
    _estimate`) and its standard error give the upper and the lower confidence bounds of
    the stiffness. The upper one, ``Ke_s``, schedules the force loop so that its bandwidth
    is the same on every surface, ``KF = bandwidth (1 + Kf / Ke_s) / (1 + Ke_s /
    slow_from)`` (the series stiffness ``Kf Ke / (Kf + Ke)`` divided out); the lower one the
    contact damping, ``Bf max(1, sqrt(Ke_d / damping_from))``; the surface feed-forward and
    the lead act once the estimate excludes a rigid surface. Every threshold of the law is
    in units of the force noise ``force_noise`` (no force threshold of its own): the same
    configuration serves force limits from a few newtons to kilonewtons. The design and its
    analysis are in ``docs/controllers.md`` and ``docs/stability.md`` (section 6).

    Parameters
    ----------
    bandwidth : float
        Force-loop bandwidth lambda [1/s] on soft surfaces, in [1e-3, 1e4].
    ke_min, ke_max : float
        Range of the estimate [N/m], 0 < ke_min < ke_max; ``ke_max`` is also the prior
        (out of contact, and at every new contact).
    damping_from : float
        Stiffness [N/m] above which the contact damping grows, > 0.
    slow_from : float
        Stiffness [N/m] at which the force-loop bandwidth is halved, > 0.
    tau_hp : float
        Time constant [s] of the high-pass filter on position and force (the estimate's
        regression pair), in [1 us, 10 s].
    tau_est : float
        Memory [s] of the estimate: the forgetting factor ``exp(-T / tau_est)`` per
        accepted sample, in [1 us, 10 s].
    force_noise : float or None
        Standard deviation [N] of the measured force's noise, > 0; None (default): the
        sensor model's, which the simulators give the law (the RCID's force channel, the
        arm's F/T sensor, a suite case's noise), else :data:`DEFAULT_FORCE_NOISE`. Contact
        is ``|fe| > 4 force_noise``, the
        estimate takes force changes beyond ``3 force_noise``, the surface feed-forward has
        a dead band of ``4 force_noise`` per period.
    lead : float
        Lead time [s] in [0, 1] of the limited integrators' inputs: they integrate ``fd -
        fe - lead dfe/dt`` (the rate read off the high-pass, ``hf / tau_hp``), a
        proportional part of the force loop, once the estimate is known. 0: off.
    surface_ff : bool
        Feed the surface's estimated motion (the change of ``x - c_hat fe``), once the
        estimate is known, into the active limited integrators (one side only: a push
        integrator follows a surface coming toward the tool while ``fe > fd``).

    Raises
    ------
    ParameterError
        If a value is out of range (the sanity ranges refuse typing errors: stiffnesses in
        [1, 1e12] N/m, time constants in [1 us, 10 s], noise <= 1e3 N).

    Examples
    --------
    >>> from forceimpedance.laws.adaptation import StiffnessAdaptation
    >>> a = StiffnessAdaptation()
    >>> a.bandwidth, a.ke_max
    (25.0, 50000000.0)
    """

    bandwidth: float = 15.0
    ke_min: float = 1e2
    ke_max: float = 5e7
    damping_from: float = 3e5
    slow_from: float = 1e7
    tau_hp: float = 0.05
    tau_est: float = 0.1
    force_noise: float | None = None
    lead: float = 0.02
    surface_ff: bool = True

    def __post_init__(self):
        for name in ("bandwidth", "ke_min", "ke_max", "damping_from", "slow_from", "tau_hp",
                     "tau_est"):  # fmt: skip
            object.__setattr__(self, name, v.positive(name, getattr(self, name)))
        object.__setattr__(self, "lead", v.nonnegative("lead", self.lead))
        if not self.ke_min < self.ke_max:
            raise v.ParameterError(
                f"ke_min must be < ke_max, got ke_min={self.ke_min!r}, ke_max={self.ke_max!r}"
            )
        # sanity ranges (far outside any useful setting: they refuse typing errors, they do
        # not make a setting stable; the frozen-loop margins do, docs/stability.md)
        v.bounded("bandwidth", self.bandwidth, 1e-3, 1e4, "1/s",
                  "from a 1000 s force loop to beyond any sampled one")  # fmt: skip
        for name in ("ke_min", "ke_max", "damping_from", "slow_from"):
            v.stiffness(name, getattr(self, name))
        for name in ("tau_hp", "tau_est"):
            v.bounded(name, getattr(self, name), 1e-6, 10.0, "s", "1 us to 10 s")
        if self.force_noise is not None:
            object.__setattr__(self, "force_noise", v.bounded(
                "force_noise", self.force_noise, 1e-9, 1e3, "N",
                "a force sensor's noise, 1 nN to 1 kN"))  # fmt: skip
        if self.lead > 1.0:
            raise v.ParameterError(
                f"lead must be in [0, 1] s (a lead beyond the loop's own time scale only "
                f"adds the force's noise), got {self.lead!r}"
            )
        if not isinstance(self.surface_ff, bool):
            raise v.ParameterError(f"surface_ff must be True or False, got {self.surface_ff!r}")

    def kf(self, ke: float, Kf: float) -> float:
        """The scheduled force-loop gain ``bandwidth (1 + Kf / ke) / (1 + ke / slow_from)``
        [1/s].

        Parameters
        ----------
        ke : float
            Stiffness estimate [N/m], > 0.
        Kf : float
            Contact stiffness of the controller [N/m].

        Returns
        -------
        float
        """
        return self.bandwidth * (1.0 + Kf / ke) / (1.0 + ke / self.slow_from)

    def damping(self, ke: float, Bf: float) -> float:
        """The scheduled contact damping ``Bf max(1, sqrt(ke / damping_from))`` [N s/m].

        Parameters
        ----------
        ke : float
            Stiffness estimate [N/m], > 0.
        Bf : float
            Contact damping of the controller's gains [N s/m].

        Returns
        -------
        float
        """
        return Bf * max(1.0, (ke / self.damping_from) ** 0.5)

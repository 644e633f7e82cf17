"""The configuration of the stiffness-adaptive law (:mod:`forceimpedance.laws.adaptive`)."""

from __future__ import annotations

from dataclasses import dataclass

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs


@strict_kwargs
@dataclass(frozen=True)
class StiffnessAdaptation:
    """The stiffness-adaptive force loop (controller ``force_impedance_adaptive``).

    An online estimate ``Ke_hat`` of the contact stiffness (from the measured force and
    position, :func:`forceimpedance.laws.adaptive._estimate`) schedules the force loop so
    that its bandwidth is the same on every surface: ``KF = bandwidth (1 + Kf / Ke_hat)``
    (the series stiffness ``Kf Ke / (Kf + Ke)`` divided out), and the contact damping
    ``Bf max(1, sqrt(Ke_hat / damping_from))``. The margins of the defaults are the
    generated tables of ``docs/stability.md`` (section 6); how each default was chosen is in
    ``docs/design-notes.md``.

    Parameters
    ----------
    bandwidth : float
        Force-loop bandwidth lambda [1/s] on soft surfaces, > 0.
    ke_min, ke_max : float
        Range of the estimate [N/m], 0 < ke_min < ke_max; ``ke_max`` is also the prior
        (out of contact, and at every new contact).
    damping_from : float
        Stiffness [N/m] above which the contact damping grows, > 0.
    slow_from : float
        Stiffness [N/m] at which the force-loop bandwidth is halved, > 0.
    tau_hp : float
        Time constant of the high-pass filter on position and force [s], > 0.
    tau_up, tau_down : float
        Time constants [s] (> 0) with which the estimate follows evidence of a stiffer and
        of a softer surface (per accepted sample).
    f_contact : float
        Force magnitude above which an axis is in contact [N], > 0.
    f_gate : float
        Smallest high-passed force change the estimate uses [N], >= 0.
    x_gate : float
        Smallest high-passed position change the estimate uses [m], >= 0.
    feedforward : bool
        Feed the reference's velocity into the active limited integrators (no force
        error under a reference that keeps pressing in).
    surface_ff : float
        Weight [-], 0 to 1, of the surface's estimated motion fed into the active limited
        integrators: each period an active integrator also moves by ``surface_ff`` times
        the change of ``x - fe / Ke_hat``. One side only, and only while the force is
        beyond its limit (a push integrator follows a surface coming toward the tool while
        fe > fd, a pull integrator one going away); off while ``Ke_hat >= 0.9 ke_max``
        and in the first ``ff_after`` of a contact. 0: off.
    ff_after : float
        Time in contact [s] after which the surface feed-forward and the relaxation ramp
        in, linearly over as long again, > 0; also the length of a landing (``lead``,
        ``land_gain``).
    ff_band : float
        Dead band of the surface feed-forward as a force [N], >= 0: surface motion below
        ``ff_band / Ke_hat`` per period is ignored.
    lead : float
        Lead time [s], >= 0, in the limited integrators' inputs: they integrate their
        errors predicted ``lead`` ahead, ``fd - fe - lead d(fe - fd)/dt`` (the pull
        integrator ``-alpha fd - fe - lead d(fe + alpha fd)/dt``), the rates low-passed
        over ``tau_lead``, the lead ramped in over the first ``ff_after`` of contact;
        zero at rest (the static relation of Fig. 3 and free space are the paper's).
        0: off.
    tau_lead : float
        Time constant [s], > 0, of the low-pass on those rates.
    relax : float
        Rate [1/s], >= 0, at which the contact admittance's displacement is moved toward
        its static value ``-fd / Kf`` (the pull side ``alpha fd / Kf``) while that side's
        integrator is active, the integrator taking the difference (the compliant
        reference ``xd + xD + u`` unchanged), only in the direction of the force error;
        ramped in with the surface feed-forward. 0: off.
    land_gain : float
        Factor [-], in (0, 1], on the force-loop gain during a landing (the first
        ``ff_after`` of contact), back to the schedule's gain over ``ff_after`` .. ``2
        ff_after``. 1: off.

    Raises
    ------
    ParameterError
        If a value is out of range, including the sanity ranges that refuse typing errors:
        bandwidth in [1e-3, 1e4] 1/s, relax <= 1e3 1/s, stiffnesses in [1, 1e12] N/m,
        time constants in [1 us, 10 s], lead <= 1 s, forces <= 1e4 N.

    Examples
    --------
    >>> from forceimpedance.laws.adaptation import StiffnessAdaptation
    >>> a = StiffnessAdaptation()
    >>> a.bandwidth, a.ke_max
    (25.0, 50000000.0)
    """

    bandwidth: float = 25.0
    ke_min: float = 1e2
    ke_max: float = 5e7
    damping_from: float = 1e6
    slow_from: float = 1e7
    tau_hp: float = 0.05
    tau_up: float = 0.01
    tau_down: float = 0.05
    f_contact: float = 2.0
    f_gate: float = 1.0
    x_gate: float = 0.0
    feedforward: bool = True
    surface_ff: float = 1.0
    ff_after: float = 0.2
    ff_band: float = 0.5
    lead: float = 0.02
    tau_lead: float = 0.06
    relax: float = 15.0
    land_gain: float = 0.8

    def __post_init__(self):
        for name in ("bandwidth", "ke_min", "ke_max", "damping_from", "slow_from", "tau_hp",
                     "tau_up", "tau_down", "f_contact", "ff_after", "tau_lead"):  # fmt: skip
            object.__setattr__(self, name, v.positive(name, getattr(self, name)))
        for name in ("f_gate", "x_gate", "ff_band", "lead", "relax"):
            object.__setattr__(self, name, v.nonnegative(name, getattr(self, name)))
        if not self.ke_min < self.ke_max:
            raise v.ParameterError(
                f"ke_min must be < ke_max, got ke_min={self.ke_min!r}, ke_max={self.ke_max!r}"
            )
        sff = v.nonnegative("surface_ff", self.surface_ff)
        if sff > 1.0:
            raise v.ParameterError(f"surface_ff must be in [0, 1], got {self.surface_ff!r}")
        object.__setattr__(self, "surface_ff", sff)
        # sanity ranges (far outside any useful setting: they refuse typing errors, they do
        # not make a setting stable; the frozen-loop margins do, docs/stability.md)
        v.bounded("bandwidth", self.bandwidth, 1e-3, 1e4, "1/s",
                  "from a 1000 s force loop to beyond any sampled one")  # fmt: skip
        for name in ("ke_min", "ke_max", "damping_from", "slow_from"):
            v.stiffness(name, getattr(self, name))
        for name in ("tau_hp", "tau_up", "tau_down", "tau_lead", "ff_after"):
            v.bounded(name, getattr(self, name), 1e-6, 10.0, "s", "1 us to 10 s")
        if self.relax > 1e3:
            raise v.ParameterError(
                f"relax must be in [0, 1e3] 1/s (0: off; faster than any sampled contact "
                f"mode beyond), got {self.relax!r}"
            )
        object.__setattr__(self, "land_gain", v.positive("land_gain", self.land_gain))
        if self.land_gain > 1.0:
            raise v.ParameterError(
                f"land_gain must be in (0, 1] (a factor on the force-loop gain during a "
                f"landing; 1: off), got {self.land_gain!r}"
            )
        if self.lead > 1.0:
            raise v.ParameterError(
                f"lead must be in [0, 1] s (a lead beyond the loop's own time scale only "
                f"adds the force's noise), got {self.lead!r}"
            )
        for name in ("f_contact", "f_gate", "ff_band"):
            if getattr(self, name) > 1e4:
                raise v.ParameterError(f"{name} must be at most 1e4 N, got {getattr(self, name)!r}")
        if not isinstance(self.feedforward, bool):
            raise v.ParameterError(f"feedforward must be True or False, got {self.feedforward!r}")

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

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
    position, see :func:`forceimpedance.laws.adaptive._estimate`) schedules the force
    loop so that its bandwidth is the same on every surface:
    ``KF = bandwidth (1 + Kf / Ke_hat)`` (the force error then decays at ``bandwidth``
    whatever the stiffness, the series stiffness ``Kf Ke / (Kf + Ke)`` being divided out),
    and the contact damping ``Bf max(1, sqrt(Ke_hat / damping_from))`` (the contact mode
    of a stiff surface stays damped at the sampling rate). The defaults are checked
    against the sampled loop in ``docs/stability.md`` (paper's gains, 500 Hz).

    Parameters
    ----------
    bandwidth : float
        Force-loop bandwidth lambda [1/s] on soft surfaces, > 0 (default 25: 40 ms time
        constant, half the sampled loop's bound of about 55 1/s at 500 Hz).
    ke_min, ke_max : float
        Range of the estimate [N/m], 0 < ke_min < ke_max; ``ke_max`` is also the prior
        (out of contact, and at every new contact).
    damping_from : float
        Stiffness [N/m] above which the contact damping grows, > 0.
    slow_from : float
        Stiffness [N/m] at which the force-loop bandwidth is halved, > 0 (default 1e7:
        with the surface feed-forward, the lead and the relaxation the frozen loop keeps a
        bandwidth margin >= 1.55 on the 1-dof model and >= 2.58 on the RCID axis model,
        >= 1.08 and >= 1.71 at rest, ``docs/stability.md`` section 6).
    tau_hp : float
        Time constant of the high-pass filter on position and force [s], > 0.
    tau_up, tau_down : float
        Time constants [s] (> 0) with which the estimate follows evidence of a stiffer and
        of a softer surface (per accepted sample).
    f_contact : float
        Force magnitude above which an axis is in contact [N], > 0.
    f_gate : float
        Smallest high-passed force change the estimate uses [N], >= 0 (above the noise).
    x_gate : float
        Smallest high-passed position change the estimate uses [m], >= 0 (above the
        position noise).
    feedforward : bool
        Feed the reference's velocity into the active limited integrators (exact cap
        under a reference that keeps pressing in).
    surface_ff : float
        Weight [-], 0 to 1, of the surface's estimated motion fed into the active limited
        integrators (default 1): each period an active integrator also moves by
        ``surface_ff`` times the change of ``x - fe / Ke_hat`` (the surface's position by
        the estimate), so that a surface moving toward the tool (a hump) leaves no force
        error. One side only, and only while the force is beyond its limit: a push
        integrator follows a surface coming toward the tool while fe > fd, a pull
        integrator one going away (an estimate far too stiff makes the tool's own motion
        look like the surface's); off while ``Ke_hat >= 0.9 ke_max`` (no evidence yet) and
        in the first ``ff_after`` of a contact. 0: the previous law.
    ff_after : float
        Time in contact [s] after which the surface feed-forward ramps in, linearly over
        as long again, > 0 (default 0.2 s: the estimate has left its prior by then).
    ff_band : float
        Dead band of the surface feed-forward as a force [N], >= 0: surface motion below
        ``ff_band / Ke_hat`` per period is ignored (default 0.5 N, 5x the suite's force
        noise: applied on one side, noise would otherwise ratchet the integrator).

    lead : float
        Lead time [s], >= 0, in the limited integrators' inputs (default 0.02 s): they
        integrate their errors predicted ``lead`` ahead, ``fd - fe - lead d(fe - fd)/dt``
        (the pull integrator ``-alpha fd - fe - lead d(fe + alpha fd)/dt``), so a force
        rising onto the limit (the reference pressing in, a surface rising under the
        tool) engages the push integrator that much earlier and the overshoot of the
        transition onto the cap shrinks (case 1's hump on the RCID: 105.1 N without,
        104.2 N with), and a limit that falls is anticipated by as much. The rates are
        the differences of ``fe`` and ``fd`` low-passed over ``tau_lead``; the lead is
        ramped in over the first ``ff_after`` of contact (at once, an impact's force rate
        would engage the integrator; ramped in after ``ff_after``, as first built, a
        reference pressing at 10 mm/s into 3.2e4 N/m reached the cap at 0.2 s without it
        and overshot to 53.5 N, now 51.1 N). At rest it is zero:
        the static relation of Fig. 3 and free space are the paper's; linear, it leaves
        no bias from noise. Its cost: the frozen loop's bandwidth margin on the 1-dof
        model falls from 1.76 to 1.57 with the surface feed-forward acting and from 1.12
        to 1.08 at rest (a twofold underestimate at 1e3 N/m), on the RCID axis model from
        2.99 to 2.61 and from 1.86 to 1.78 (``docs/stability.md`` section 6). 0: off.
    tau_lead : float
        Time constant [s], > 0, of the low-pass on those rates (default 0.06 s: 0.02 s
        gave the same onsets with a margin of 1.18, 0.04 s 1.43).

    relax : float
        Rate [1/s], >= 0, at which the contact admittance's displacement is moved toward
        its static value ``-fd / Kf`` (the pull side ``alpha fd / Kf``) while that side's
        integrator is active, the integrator taking the difference, so the compliant
        reference ``xd + xD + u`` is unchanged by the transfer; only in the direction of
        the force error (under the limit it only unwinds the integrator, over it only
        winds it further). Default 15: ``stiffness_1e7`` settles within 2 % in 0.42 s
        instead of 0.89 s, ``rcid_case2`` is over the cap for 0.21 s instead of 0.26 s.
        Without it the integrator winds back after a landing only as fast as the
        admittance relaxes, whose slow pole ``Kf / Bf'`` is about 3.7 1/s on 1e7 N/m with
        the scheduled damping ``Bf'``, the force error meanwhile ``Kf |xD'| / KF``.
        Ramped in with the surface feed-forward (``ff_after`` .. ``2 ff_after`` of contact: relaxed
        during a landing, it takes a fast impact's compliance off the admittance and the
        tool bounces); at rest in contact ``xD = -fd / Kf`` already, so the static
        relation of Fig. 3 and free space are the paper's. Its cost: the frozen loop's
        smallest margins fall from 1.57 to 1.55 (1-dof) and from 1.78 to 1.71 (RCID axis
        model, at rest; ``docs/stability.md`` section 6). 0: off.
    land_gain : float
        Factor [-], in (0, 1], on the force-loop gain during a landing: the first
        ``ff_after`` of contact, back to the schedule's gain over ``ff_after`` .. ``2
        ff_after`` (default 0.8). A landing starts from the prior and the estimate falls
        only at 0.3x its rate while an integrator is active, so the admittance is still
        heavily damped and acts as a second integrator beside the force loop's: at the
        full gain a landing at 10 mm/s on 3.8e5 .. 5.3e5 N/m bounced (93 N, then 8 N) and
        rose again to 53.9 .. 56.6 N after 0.2 s of contact, over the cap (53.5 N); at 0.8
        at most 51.2 N over 1e3 .. 1e7 N/m (0.9: 54.1 N at 5e5 N/m). 1: off.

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

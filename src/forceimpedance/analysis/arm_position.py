"""Stability of the arm's position interface: the contact loop through the joint servo.

With a position interface the controller's compliant reference ``x_ref = xd + x_delta + u``
(Fig. 2) is what the robot tracks. Along the normal, in contact (the force loop's slow
integrator left out, it acts below 1 rad/s), the loop is

``fe -> x_delta = -fe / (Mf s^2 + Bf s + Kf) -> servo G(s) -> x -> Ke x -> filter F(s),
delay e^{-s tau} -> fe``

with the servo of :mod:`forceimpedance.sim.arm`, computed-torque PID whose task-space
transfer is ``G = (2 zeta wn s^2 + wn^2 s + ki) / (s^3 + 2 zeta wn s^2 + wn^2 s + ki)``,
``ki = servo_integral wn^3``, the F/T low-pass ``1 / (1 + s / (2 pi fc))`` and a delay
``tau`` for sampling: half the controller period (its zero-order hold), one inner period
(the F/T reading of the previous step) and half an inner period (the servo's hold).
The loop gain at DC is ``Ke / Kf`` (11 with the paper's gains on a 2e6 N/m surface), so
the contact admittance's phase at the crossover (about 100 rad/s) decides: with the
paper's ``Bf = 1.2e4 N s/m`` it is -147 deg and every servo lag eats the 33 deg left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from forceimpedance.errors import ParameterError


@dataclass(frozen=True)
class PositionLoopMargins:
    """Margins of the position interface's contact loop.

    Parameters
    ----------
    phase_margin_deg : float
        Phase margin [deg] (negative: unstable).
    gain_margin : float
        Gain margin [-] (below 1: unstable).
    crossover_rad_s : float
        Gain crossover [rad/s].
    delay_s : float
        The loop's total delay used [s].
    """

    phase_margin_deg: float
    gain_margin: float
    crossover_rad_s: float
    delay_s: float

    @property
    def stable(self) -> bool:
        """Both margins on the stable side."""
        return self.phase_margin_deg > 0.0 and self.gain_margin > 1.0


def position_loop(ke: float, mf: float, bf: float, kf: float, servo_bandwidth: float,
                  servo_damping: float, servo_integral: float, filter_hz: float,
                  delay: float):  # fmt: skip
    """The open contact loop of the position interface (module docstring), a
    python-control transfer function with a 3rd-order Pade delay.

    Parameters
    ----------
    ke : float
        Surface stiffness [N/m].
    mf, bf, kf : float
        Contact admittance [kg, N s/m, N/m] (eq. 5).
    servo_bandwidth, servo_damping, servo_integral : float
        Joint servo's wn [rad/s], zeta [-] and integral fraction [-].
    filter_hz : float
        F/T low-pass cut-off [Hz] (inf: none).
    delay : float
        Loop delay [s].

    Returns
    -------
    control.TransferFunction
    """
    for name, val in (("ke", ke), ("mf", mf), ("kf", kf), ("servo_bandwidth", servo_bandwidth),
                      ("servo_damping", servo_damping)):  # fmt: skip
        if not (math.isfinite(val) and val > 0.0):
            raise ParameterError(f"{name} must be finite and > 0, got {val!r}")
    s = ct.tf("s")
    wn, z = servo_bandwidth, servo_damping
    ki = servo_integral * wn**3
    servo = (2 * z * wn * s**2 + wn**2 * s + ki) / (s**3 + 2 * z * wn * s**2 + wn**2 * s + ki)
    loop = ke / (mf * s**2 + bf * s + kf) * servo
    if math.isfinite(filter_hz):
        loop = loop / (s / (2 * math.pi * filter_hz) + 1)
    if delay > 0.0:
        num, den = ct.pade(delay, 3)
        loop = loop * ct.tf(num, den)
    return loop


def position_loop_margins(ke: float, contact, arm, controller_dt: float,
                          inner_dt: float) -> PositionLoopMargins:  # fmt: skip
    """Margins of the normal axis's position-interface loop for a run's settings.

    Parameters
    ----------
    ke : float
        Surface stiffness [N/m].
    contact : Impedance
        The contact admittance (its z axis is used).
    arm : ArmParams
        Servo and F/T filter settings.
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s].

    Returns
    -------
    PositionLoopMargins
    """
    delay = 0.5 * controller_dt + 1.5 * inner_dt
    c = contact.broadcast(3) if contact.n_axes < 3 else contact
    loop = position_loop(
        ke, float(c.M[2]), float(c.B[2]), float(c.K[2]), arm.servo_bandwidth,
        arm.servo_damping, arm.servo_integral, arm.ft_filter_hz, delay,
    )  # fmt: skip
    gm, pm, _, wc = ct.margin(loop)
    gm = float(gm) if np.isfinite(gm) else math.inf
    return PositionLoopMargins(float(pm), gm, float(wc), delay)

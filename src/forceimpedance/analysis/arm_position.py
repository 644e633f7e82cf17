"""Stability of the arm's position interface: the contact loop through the joint servo.

With a position interface the controller's compliant reference ``x_ref = xd + x_delta + u``
(Fig. 2) is what the robot tracks. Along the normal, in contact, ``fe -> x_delta = -fe /
(Mf s^2 + Bf s + Kf)`` (and, with the force at its limit, ``u = (KF / Kf) (fd - fe) / s``)
``-> servo -> tip depth x -> contact -> F/T filter -> fe``.

Two models:

* :func:`position_loop`, :func:`position_loop_margins`: the idealised continuous loop, a
  rigid servo ``x = G(s) x_ref`` (computed-torque PID, ``G = (2 zeta wn s^2 + wn^2 s + ki)
  / (s^3 + 2 zeta wn s^2 + wn^2 s + ki)``), a spring ``fe = Ke x``, the low-pass and a Pade
  delay. Against the simulation it is wrong (docs/arm.md, "Position interface: the model
  against the simulation"): it ignores that the contact force deflects the servoed arm and
  that MuJoCo's soft contact has its own inertia, and it leaves out the force limit's loop.
* :func:`position_stability`, :func:`position_interface_stability`: the stability of the
  loop as :mod:`forceimpedance.sim.arm` runs it, the sampled model of
  :mod:`forceimpedance.analysis.arm_position_model`
  (:func:`~forceimpedance.analysis.arm_position_model.sampled_position_loop`), linear, with
  MuJoCo's contact linearised from the model
  (:func:`~forceimpedance.analysis.arm_position_model.linearise_contact`), the arm's
  effective mass, the servo's and the controller's holds, MuJoCo's time step and the F/T
  sample's age; its step responses are the simulation's within 0.5 % rms and its stability
  boundaries (Bf, KF) the simulation's (``tests/test_arm_position.py``).

The sampled model's names (``ContactLinearisation``, ``LoopSettings``, ``linearise_contact``,
``spring_contact``, ``loop_settings``, ``sampled_position_loop``, ``position_step_response``)
are importable from here as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

# the sampled model's names: importable from here as before
from forceimpedance.analysis.arm_position_model import (  # noqa: F401
    ContactLinearisation,
    LoopSettings,
    linearise_contact,
    loop_settings,
    position_step_response,
    sampled_position_loop,
    spring_contact,
)
from forceimpedance.controllers.gains import PAPER_KF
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
    """The idealised open contact loop of the position interface (module docstring: not
    the simulation's loop), a python-control transfer function with a 3rd-order Pade delay.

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
    """Margins of the idealised loop (:func:`position_loop`) for a run's settings, with a
    delay of half a controller period and 1.5 inner periods. Superseded by
    :func:`position_interface_stability`, which is checked against the simulation.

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


@dataclass(frozen=True)
class PositionStability:
    """Stability of the position interface's normal-axis loop (the sampled model,
    :func:`~forceimpedance.analysis.arm_position_model.sampled_position_loop`), and where
    it ends.

    Parameters
    ----------
    stable : bool
        All closed-loop poles inside the unit circle.
    spectral_radius : float
        Largest closed-loop pole magnitude [-] (per controller period).
    mode_hz : float
        Frequency of the least-damped oscillatory mode [Hz] (nan: none).
    mode_damping : float
        Its damping ratio [-] (negative: growing).
    mode_rate : float
        Its real part [1/s] (positive: growing).
    gain_margin : float
        Factor on the loop gain to the boundary [-] (inf: none).
    phase_margin_deg : float
        The extra phase lag [deg] that brings the loop to the boundary, at the gain
        crossover where the delay margin is smallest (nan: unstable or no crossover).
    delay_margin_s : float
        The extra loop delay [s] that brings it there (inf: no crossover; 0: unstable).
    bf_boundaries : tuple
        Contact damping values [N s/m] in 1e2 .. 1e6 where stability changes, the other
        settings fixed, each with the frequency [Hz] of the mode that crosses there.
    kf_boundaries : tuple
        Likewise for the force-loop gain KF [1/s] in 1 .. 1e4 (``capped`` only; else ()).
    """

    stable: bool
    spectral_radius: float
    mode_hz: float
    mode_damping: float
    mode_rate: float
    gain_margin: float
    phase_margin_deg: float
    delay_margin_s: float
    bf_boundaries: tuple
    kf_boundaries: tuple

    def stable_range(self, name: str, value: float) -> tuple:
        """The interval of ``Bf`` (name ``"bf"``) or ``KF`` (``"kf"``) around ``value``
        bounded by the boundaries found (the search range's ends where none).

        Parameters
        ----------
        name : str
            ``"bf"`` or ``"kf"``.
        value : float
            The setting [N s/m or 1/s].

        Returns
        -------
        tuple
            (low, high) [N s/m or 1/s].
        """
        if name not in ("bf", "kf"):
            raise ParameterError(f"name must be 'bf' or 'kf', got {name!r}")
        bounds = [b for b, _ in (self.bf_boundaries if name == "bf" else self.kf_boundaries)]
        lo, hi = (1e2, 1e6) if name == "bf" else (1.0, 1e4)
        for b in bounds:
            if b <= value:
                lo = b
            elif b < hi:
                hi = b
        return lo, hi


def _closed_loop(lin, st):
    phi, g, _, c = sampled_position_loop(lin, st)
    return phi, g, c, np.linalg.eigvals(phi + np.outer(g, c))


def _gain_margin(phi, g, c) -> float:
    """The smallest factor k > 1 on the loop gain with a closed-loop pole on the unit
    circle (scan over 1 .. 1e3 in 0.5 % steps, then bisection); inf when none."""

    def rho(k):
        return float(np.abs(np.linalg.eigvals(phi + k * np.outer(g, c))).max())

    grid = np.geomspace(1.0, 1e3, 1400)
    for a, b in zip(grid[:-1], grid[1:], strict=True):
        if rho(b) >= 1.0:
            for _ in range(40):
                mid = 0.5 * (a + b)
                a, b = (mid, b) if rho(mid) < 1.0 else (a, mid)
            return 0.5 * (a + b)
    return math.inf


def _delay_margin(phi, g, c, dt) -> tuple:
    """Lag margin and delay margin from the loop's frequency response ``L = -C (zI -
    Phi)^-1 G`` at ``z = exp(j w dt)`` (4000 frequencies up to Nyquist): at each gain
    crossover ``w_i`` the lag to -180 deg, ``p_i`` in [0, 360), and the delay ``p_i / w_i``;
    the smallest delay and its lag."""
    w = np.geomspace(1e-2, math.pi / dt * (1 - 1e-6), 4000)
    eye = np.eye(phi.shape[0])
    resp = np.array([-(c @ np.linalg.solve(np.exp(1j * wi * dt) * eye - phi, g)) for wi in w])
    mag = np.abs(resp)
    best = (math.nan, math.inf)
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)))[0]:
        f = (1.0 - mag[i]) / (mag[i + 1] - mag[i])  # interpolated crossover
        wc = w[i] + f * (w[i + 1] - w[i])
        ph = math.degrees(np.angle(resp[i] + f * (resp[i + 1] - resp[i])))
        lag = (ph + 180.0) % 360.0
        tau = math.radians(lag) / wc
        if tau < best[1]:
            best = (lag, tau)
    return best


def _rho(lin, st) -> float:
    return float(np.abs(_closed_loop(lin, st)[3]).max())


def _dominant(ev, dt):
    """The closed-loop pole of largest magnitude as (frequency [Hz], rate [1/s])."""
    ev = ev[np.abs(ev) > 1e-9]
    i = int(np.argmax(np.abs(ev)))
    s = np.log(ev[i].astype(complex)) / dt
    return abs(s.imag) / (2 * math.pi), s.real


def _boundaries(lin, st, field, lo, hi, n=25):
    import dataclasses

    grid = np.geomspace(lo, hi, n)
    stab = [_rho(lin, dataclasses.replace(st, **{field: float(v)})) < 1.0 for v in grid]
    out = []
    for i in range(n - 1):
        if stab[i] != stab[i + 1]:
            a, b = math.log(grid[i]), math.log(grid[i + 1])
            sa = stab[i]
            for _ in range(40):  # bisection in log, to 1e-12 relative of the bracket
                mid = 0.5 * (a + b)
                if (_rho(lin, dataclasses.replace(st, **{field: math.exp(mid)})) < 1.0) == sa:
                    a = mid
                else:
                    b = mid
            v = math.exp(0.5 * (a + b))
            ev = _closed_loop(lin, dataclasses.replace(st, **{field: v}))[3]
            out.append((v, _dominant(ev, st.controller_dt)[0]))
    return tuple(out)


def position_stability(lin: ContactLinearisation, st: LoopSettings) -> PositionStability:
    """Stability, least-damped mode, margins and the Bf / KF boundaries of the position
    interface's contact loop (the sampled model of the simulation).

    Parameters
    ----------
    lin : ContactLinearisation
        The contact at the operating point
        (:func:`~forceimpedance.analysis.arm_position_model.linearise_contact`, or
        :func:`~forceimpedance.analysis.arm_position_model.spring_contact`).
    st : LoopSettings
        The loop (:func:`~forceimpedance.analysis.arm_position_model.loop_settings`).

    Returns
    -------
    PositionStability
    """
    phi, g, c, ev = _closed_loop(lin, st)
    rho = float(np.abs(ev).max())
    dt = st.controller_dt
    nz = ev[np.abs(ev) > 1e-9]
    s = np.log(nz.astype(complex)) / dt
    osc = s[(s.imag > 1e-6) & (s.imag < math.pi / dt - 1e-6)]
    if osc.size:
        zeta = -osc.real / np.abs(osc)
        j = int(np.argmin(zeta))
        mode = (abs(osc[j].imag) / (2 * math.pi), float(zeta[j]), float(osc[j].real))
    else:
        mode = (math.nan, math.nan, math.nan)
    gm = _gain_margin(phi, g, c) if rho < 1.0 else 0.0
    pm, tau = _delay_margin(phi, g, c, dt) if rho < 1.0 else (math.nan, 0.0)
    kf_b = _boundaries(lin, st, "KF", 1.0, 1e4) if st.capped else ()
    return PositionStability(
        rho < 1.0, rho, *mode, gm, pm, tau, _boundaries(lin, st, "bf", 1e2, 1e6), kf_b
    )


def operating_force(run, capped: bool = False) -> float:
    """The press :func:`position_interface_stability` analyses by default [N]: the run's
    largest force limit fd when ``capped`` (the force at its limit), else 50 N (the arm
    cases' flat part, 49.5 N planned).

    Parameters
    ----------
    run : ArmRun
        The run (its ``task.fd``).
    capped : bool
        The force-limited regime.

    Returns
    -------
    float
    """
    return float(max(run.task.fd.values)) if capped else 50.0


def position_interface_stability(run, force: float | None = None, capped: bool = False,
                                 dx: float = 0.0) -> PositionStability:  # fmt: skip
    """:func:`position_stability` for an arm run's settings, MuJoCo's contact linearised
    at a press of ``force`` on the flat surface at task x = ``dx`` (the guidance ``fic
    stability`` gives for the other plants). The arm's effective mass along the normal
    changes along the path (35 kg at x = 0, 16 kg at 150 mm): check the ends of a path.

    Parameters
    ----------
    run : ArmRun
        The run (:func:`forceimpedance.studies.scenario.Scenario.build`); its surface,
        contact gains, KF, arm and rates are used.
    force : float, optional
        The operating force [N] (default: the run's largest fd when ``capped``, else 50 N).
    capped : bool
        Analyse the force-limited regime (limited integrator active) instead of the
        impedance regime.
    dx : float
        Task-frame x of the operating point [m].

    Returns
    -------
    PositionStability
    """
    import dataclasses

    from forceimpedance.plants.arm import model as am_

    if force is None:
        force = operating_force(run, capped)
    if not (math.isfinite(force) and force > 0.0):
        raise ParameterError(f"force must be finite and > 0, got {force!r}")
    flat = dataclasses.replace(run.surface, hump_height=0.0, incline=0.0, z0=0.0)
    amod = am_.build_arm(run.arm, flat, run.rates.plant_dt)
    lin = linearise_contact(amod, force / run.surface.stiffness, dx)
    kf = run.law.get("KF", PAPER_KF)
    return position_stability(lin, loop_settings(run.contact, kf, run.arm, run.rates, capped))

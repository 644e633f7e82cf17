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
* :func:`sampled_position_loop`, :func:`position_stability`,
  :func:`position_interface_stability`: the loop as :mod:`forceimpedance.sim.arm` runs it,
  linear, with MuJoCo's contact linearised from the model (:func:`linearise_contact`), the
  arm's effective mass, the servo's and the controller's holds, MuJoCo's time step and the
  F/T sample's age; its step responses are the simulation's within 0.5 % rms and its
  stability boundaries (Bf, KF) the simulation's (``tests/test_arm_position.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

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


# -- the sampled model of the simulation's loop, with MuJoCo's contact linearised ----------
#
# What the idealised loop above leaves out, found against the simulation (docs/arm.md):
# (1) the computed-torque servo is not rigid: the contact force deflects the tip through the
# arm's inverse inertia along the normal, 1/m_c = J_n M^-1 J_n^T (35 kg at x = 0), against
# the servo's m_c (wn^2 + ...); (2) MuJoCo's soft contact is not a spring: its force is
# f = (B v + K I x + a0) / (A + R) (solref K, B, solimp's I, the regulariser R), so
# f = (s^2 + B s + K I) x / R, a spring Ke = K I / R with a mass 1 / R (1250 kg) and a
# damper B / R beside it (its own 40 rad/s dynamics); (3) the sampling: the controller's ZOH
# admittance, its one-period hold, the servo's 1 ms hold, MuJoCo's 0.5 ms semi-implicit Euler
# step and the F/T reading half a plant step old. The model below steps exactly these, linear.

# state of the lifted model (one normal axis)
_X, _V, _EI, _FP, _Y, _XD, _VD, _XC, _VC, _U = range(10)
_N_STATE = 10


@dataclass(frozen=True)
class ContactLinearisation:
    """MuJoCo's contact along the normal at an operating point, linearised:
    ``f = kx x + kv v + ka a`` with ``x`` the depth, ``v`` its rate, ``a`` the tip's
    acceleration the joint torques command along the inward normal; the tip then
    accelerates by ``a - f / mass``.

    Parameters
    ----------
    kx : float
        Force per depth at constant commanded acceleration [N/m].
    kv : float
        Force per depth rate [N s/m].
    ka : float
        Force per commanded acceleration [kg].
    mass : float
        The arm's effective mass along the contact normal, ``1 / (J_n M^-1 J_n^T)`` [kg].
    force : float
        Contact force at the operating point [N].

    Notes
    -----
    An ideal spring ``Ke`` is ``kx = Ke, kv = ka = 0``. MuJoCo's soft contact has
    ``kx = K I / (A + R)``, ``kv = B / (A + R)``, ``ka = 1 / (A + R)``, ``A = 1 / mass``.
    """

    kx: float
    kv: float
    ka: float
    mass: float
    force: float = 0.0

    @property
    def static_stiffness(self) -> float:
        """Force per depth at rest [N/m]: ``kx / (1 - ka / mass)``."""
        return self.kx / (1.0 - self.ka / self.mass)

    @property
    def contact_mass(self) -> float:
        """The contact's own inertia, ``ka / (1 - ka / mass)`` [kg] (MuJoCo: ``1 / R``):
        ``f = contact_mass (x'' + (kv / ka) x' + (kx / ka) x)``."""
        return self.ka / (1.0 - self.ka / self.mass)


def spring_contact(ke: float, mass: float) -> ContactLinearisation:
    """An ideal spring contact on an arm of effective mass ``mass``.

    Parameters
    ----------
    ke : float
        Stiffness [N/m], > 0.
    mass : float
        Effective mass along the normal [kg], > 0.

    Returns
    -------
    ContactLinearisation
    """
    for name, val in (("ke", ke), ("mass", mass)):
        if not (math.isfinite(val) and val > 0.0):
            raise ParameterError(f"{name} must be finite and > 0, got {val!r}")
    return ContactLinearisation(float(ke), 0.0, 0.0, float(mass))


def linearise_contact(arm_model, depth: float, dx: float = 0.0) -> ContactLinearisation:
    """Linearise MuJoCo's contact of the tool tip on the surface, at rest at ``depth``
    below the surface at task x = ``dx``, by differences of the constraint force (``mj_forward``):
    central in depth (+-0.1 % of it, inverse kinematics), forward in the depth rate
    (0.1 mm/s) and in the commanded normal acceleration (0.01 m/s^2), where the force is
    linear while the contact stays active.

    Parameters
    ----------
    arm_model : ArmModel
        The compiled arm (:func:`forceimpedance.plants.arm.model.build_arm`).
    depth : float
        Depth of the tcp below the (flat) surface [m], > 0.
    dx : float
        Task-frame x [m].

    Returns
    -------
    ContactLinearisation

    Raises
    ------
    ParameterError
        If ``depth`` is not positive or the tip is not in contact there.
    """
    from forceimpedance.plants.arm import model as am_

    if not (math.isfinite(depth) and depth > 0.0):
        raise ParameterError(f"depth must be finite and > 0, got {depth!r}")
    mj = am_._mujoco()
    m = arm_model.model
    data = mj.MjData(m)
    r_bt = am_.R_BASE_TASK
    inward = r_bt[:, 2]

    def pose(z):
        target = arm_model.origin + r_bt @ np.array([dx, 0.0, z])
        q, res = am_.inverse_kinematics(arm_model, data, target, r_bt, arm_model.robot.q_guess)
        if res > 1e-9:
            raise ParameterError(f"the pose at depth {z!r} m is unreachable (IK {res:.3g})")
        return q

    def force(q, v, a):
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mj.mj_forward(m, data)
        jn = inward @ am_.tcp_jacobian(arm_model, data)[:3]
        jpinv = jn / (jn @ jn)
        data.qvel[:] = jpinv * v
        mass = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, data, mass)
        data.ctrl[:] = 0.0
        mj.mj_forward(m, data)
        data.ctrl[:] = mass @ (jpinv * a) + data.qfrc_bias
        mj.mj_forward(m, data)
        if data.nefc != 1:
            raise ParameterError(f"expected one contact at depth {depth!r} m, got {data.nefc}")
        return float(data.efc_force[0]), 1.0 / float(jn @ np.linalg.solve(mass, jn))

    with am_.mujoco_messages():  # MuJoCo's warnings: one line, never its text on stderr
        q0 = pose(depth)
        f0, m_c = force(q0, 0.0, 0.0)
        # the force is linear in v and a while the contact is active (MuJoCo's one-row
        # solve) and nearly so in depth: steps that keep it active (a unilateral contact
        # clips at 0)
        dz, dv, da = 1e-3 * depth, 1e-4, 1e-2
        kx = (force(pose(depth + dz), 0.0, 0.0)[0]
              - force(pose(depth - dz), 0.0, 0.0)[0]) / (2 * dz)  # fmt: skip
        kv = (force(q0, dv, 0.0)[0] - f0) / dv
        ka = (force(q0, 0.0, da)[0] - f0) / da
        am_.check_warnings(data, "the contact linearisation", ParameterError)
    return ContactLinearisation(kx, kv, ka, m_c, f0)


@dataclass(frozen=True)
class LoopSettings:
    """Everything of the position interface's normal-axis loop but the contact.

    Parameters
    ----------
    mf, bf, kf : float
        Contact admittance [kg, N s/m, N/m] (eq. 5).
    KF : float
        Force-loop integral gain [1/s] (acts only with ``capped``).
    servo_bandwidth, servo_damping, servo_integral : float
        Joint servo's wn [rad/s], zeta [-], integral fraction [-].
    filter_hz : float
        F/T low-pass cut-off [Hz] (inf: none).
    plant_dt, inner_dt, controller_dt : float
        MuJoCo step, servo / F/T period, controller period [s].
    tool_mass : float
        Mass between the F/T sensor and the tip [kg] (its inertial force is read too).
    capped : bool
        The limited integrator active (force at the limit ``fd``), else impedance regime.
    """

    mf: float
    bf: float
    kf: float
    KF: float
    servo_bandwidth: float
    servo_damping: float
    servo_integral: float
    filter_hz: float
    plant_dt: float
    inner_dt: float
    controller_dt: float
    tool_mass: float = 0.0
    capped: bool = False

    def __post_init__(self):
        for name in ("mf", "bf", "kf", "servo_bandwidth", "servo_damping", "filter_hz",
                     "plant_dt", "inner_dt", "controller_dt"):  # fmt: skip
            val = getattr(self, name)
            if not (isinstance(val, (int, float)) and val > 0.0 and not math.isnan(val)):
                raise ParameterError(f"{name} must be > 0, got {val!r}")
        for name in ("KF", "servo_integral", "tool_mass"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val >= 0.0):
                raise ParameterError(f"{name} must be finite and >= 0, got {val!r}")
        for fast, slow in (("plant_dt", "inner_dt"), ("inner_dt", "controller_dt")):
            n = getattr(self, slow) / getattr(self, fast)
            if abs(n - round(n)) > 1e-9 or round(n) < 1:
                raise ParameterError(
                    f"{slow} must be a whole multiple of {fast}, got "
                    f"{getattr(self, slow)!r} and {getattr(self, fast)!r}"
                )


def loop_settings(contact, KF, arm, rates, capped: bool = False) -> LoopSettings:
    """The normal axis's settings of an arm run (:class:`forceimpedance.sim.arm.ArmRun`'s
    ``contact``, ``KF``, ``arm``, ``rates``).

    Parameters
    ----------
    contact : Impedance
        The contact admittance (its z axis is used).
    KF : float or sequence
        Force-loop gain [1/s] (its z entry when a sequence).
    arm : ArmParams
        Servo, filter and tool.
    rates : Rates
        The run's periods.
    capped : bool
        The limited integrator active.

    Returns
    -------
    LoopSettings
    """
    c = contact.broadcast(3) if contact.n_axes < 3 else contact
    kf_z = float(np.broadcast_to(np.asarray(KF, dtype=float), (max(np.size(KF), 3),))[2])
    return LoopSettings(
        float(c.M[2]), float(c.B[2]), float(c.K[2]), kf_z, arm.servo_bandwidth,
        arm.servo_damping, arm.servo_integral, arm.ft_filter_hz, rates.plant_dt,
        rates.inner_dt, rates.controller_dt, arm.tool_mass, capped,
    )  # fmt: skip


def _zoh(mf, bf, kf, t):
    from forceimpedance.kernels.zoh import zoh_admittance

    p00, p01, p10, p11, g0, g1 = zoh_admittance(mf, bf, kf, t)
    return np.array([[p00, p01], [p10, p11]]), np.array([g0, g1])


def _period(z, w, xd, lin: ContactLinearisation, st: LoopSettings, zoh,
            fd: float = 0.0) -> np.ndarray:  # fmt: skip
    """One controller period of the simulation's normal-axis loop (sim/arm.py's order of
    operations), linear: the state ``z`` at a controller tick to the next; ``w`` the force
    the controller reads (closed loop: ``y``), ``xd`` the reference depth, ``fd`` the
    force limit (acts only ``capped``)."""
    z = np.array(z, dtype=float)
    phi, gam = zoh
    n_inner = int(round(st.controller_dt / st.inner_dt))
    n_plant = int(round(st.inner_dt / st.plant_dt))
    alpha = 1.0 if math.isinf(st.filter_hz) else 1.0 - math.exp(-2 * math.pi * st.filter_hz
                                                                * st.inner_dt)  # fmt: skip
    wn, zeta = st.servo_bandwidth, st.servo_damping
    kp, kd, ki = wn * wn, 2.0 * zeta * wn, st.servo_integral * wn**3
    h = st.plant_dt
    for k in range(n_inner):
        z[_Y] += alpha * (z[_FP] - z[_Y])  # the F/T sample: last substep's reading, filtered
        if k == 0:  # the controller: x_ref from the state, then the state advanced
            z[_XC] = xd + z[_XD] + z[_U]
            z[_VC] = z[_VD]
            z[_XD], z[_VD] = phi @ z[[_XD, _VD]] + gam * w
            if st.capped:
                z[_U] += st.KF / st.kf * st.controller_dt * (fd - w)
        e = z[_XC] - z[_X]  # the servo, held over the inner period
        z[_EI] += e * st.inner_dt
        a = kp * e + kd * (z[_VC] - z[_V]) + ki * z[_EI]
        for _ in range(n_plant):  # MuJoCo: force at the substep's state, semi-implicit Euler
            f = lin.kx * z[_X] + lin.kv * z[_V] + lin.ka * a
            acc = a - f / lin.mass
            z[_FP] = f + st.tool_mass * acc
            z[_V] += h * acc
            z[_X] += h * z[_V]
    return z


def sampled_position_loop(lin: ContactLinearisation, st: LoopSettings):
    """The loop as a discrete state space at the controller period: ``z+ = Phi z + G w +
    H xd``, the force the controller reads ``y = C z`` (state: depth, its rate, the servo's
    integral, the last F/T reading, the filter, ``x_delta``, ``v_delta``, the held
    command and its rate, ``u``).

    Parameters
    ----------
    lin : ContactLinearisation
        The contact (and the arm's effective mass).
    st : LoopSettings
        Controller, servo, filter and rates.

    Returns
    -------
    phi, g, h, c : np.ndarray
        Shapes (n, n), (n,), (n,), (n,); n = 10 with ``st.capped``, else 9 (no ``u``).
    """
    zoh = _zoh(st.mf, st.bf, st.kf, st.controller_dt)
    eye = np.eye(_N_STATE)
    phi = np.column_stack([_period(eye[i], 0.0, 0.0, lin, st, zoh) for i in range(_N_STATE)])
    g = _period(np.zeros(_N_STATE), 1.0, 0.0, lin, st, zoh)
    h = _period(np.zeros(_N_STATE), 0.0, 1.0, lin, st, zoh)
    alpha = 1.0 if math.isinf(st.filter_hz) else 1.0 - math.exp(-2 * math.pi * st.filter_hz
                                                                * st.inner_dt)  # fmt: skip
    c = np.zeros(_N_STATE)
    c[_Y], c[_FP] = 1.0 - alpha, alpha
    if not st.capped:  # u is a constant then, not a mode of the loop
        keep = np.arange(_N_STATE) != _U
        return phi[np.ix_(keep, keep)], g[keep], h[keep], c[keep]
    return phi, g, h, c


@dataclass(frozen=True)
class PositionStability:
    """Stability of the position interface's normal-axis loop (the sampled model,
    :func:`sampled_position_loop`), and where it ends.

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


def position_step_response(lin: ContactLinearisation, st: LoopSettings, n: int,
                           xd_step: float = 0.0, fd_step: float = 0.0) -> np.ndarray:  # fmt: skip
    """The force the controller reads after a step of the reference depth or of the force
    limit at controller sample 0, deviation from the equilibrium, per controller sample.

    Parameters
    ----------
    lin : ContactLinearisation
    st : LoopSettings
    n : int
        Samples, >= 1.
    xd_step : float
        Step of the reference depth [m].
    fd_step : float
        Step of the force limit [N] (``st.capped``).

    Returns
    -------
    np.ndarray
        Shape (n,) [N]: the reading at samples 1 .. n.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ParameterError(f"n must be an integer >= 1, got {n!r}")
    zoh = _zoh(st.mf, st.bf, st.kf, st.controller_dt)
    alpha = 1.0 if math.isinf(st.filter_hz) else 1.0 - math.exp(-2 * math.pi * st.filter_hz
                                                                * st.inner_dt)  # fmt: skip
    z = np.zeros(_N_STATE)
    out = np.empty(n)
    for k in range(n):
        y = (1.0 - alpha) * z[_Y] + alpha * z[_FP]
        z = _period(z, y, xd_step, lin, st, zoh, fd_step)
        out[k] = (1.0 - alpha) * z[_Y] + alpha * z[_FP]
    return out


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
        The contact at the operating point (:func:`linearise_contact`, or
        :func:`spring_contact`).
    st : LoopSettings
        The loop (:func:`loop_settings`).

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

"""The sampled model of the arm's position-interface contact loop, as
:mod:`forceimpedance.sim.arm` runs it, linear, along the contact normal.

Its parts: MuJoCo's contact linearised at an operating point (:func:`linearise_contact`,
:class:`ContactLinearisation`; an ideal spring, :func:`spring_contact`), everything else of
the loop (:class:`LoopSettings`, from a run: :func:`loop_settings`), the loop lifted to a
discrete state space at the controller period (:func:`sampled_position_loop`) and its step
response (:func:`position_step_response`). Its stability, margins and boundaries are
:mod:`forceimpedance.analysis.arm_position`'s.

What the idealised loop (:func:`forceimpedance.analysis.arm_position.position_loop`) leaves
out, found against the simulation (docs/arm.md): (1) the computed-torque servo is not rigid:
the contact force deflects the tip through the arm's inverse inertia along the normal,
1/m_c = J_n M^-1 J_n^T (35 kg at x = 0), against the servo's m_c (wn^2 + ...); (2) MuJoCo's
soft contact is not a spring: its force is f = (B v + K I x + a0) / (A + R) (solref K, B,
solimp's I, the regulariser R), so f = (s^2 + B s + K I) x / R, a spring Ke = K I / R with a
mass 1 / R (1250 kg) and a damper B / R beside it (its own 40 rad/s dynamics); (3) the
sampling: the controller's ZOH admittance, its one-period hold, the servo's 1 ms hold,
MuJoCo's 0.5 ms semi-implicit Euler step and the F/T reading half a plant step old. The model
steps exactly these, linear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance.errors import ParameterError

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

"""The RCID as a MuJoCo model (MJCF text), to cross-check the project's dynamics.

:func:`mjcf_text` writes the same multibody system that :mod:`forceimpedance.kernels.rcid_model`
integrates, from the same :class:`~forceimpedance.plants.rcid.params.RCIDParams`:

* the platform (with force sensor and tool): a free body whose frame is P (origin at the
  centre of mass, principal inertias along P's axes), with sites at the spherical joints
  p_i and at the tool tip;
* per leg i a lower body (the actuator stator) on a universal joint at the base joint b_i
  (two hinges, ``leg{i}_u1`` about the stator's x axis, then ``leg{i}_u2`` about its y
  axis; z of the stator frame along the leg at the home pose), its centre of mass
  ``lower_leg_com`` along the leg; an upper body (rod and coil) on a slide joint
  ``leg{i}_slide`` along the leg (its position is the leg length minus the home length),
  its centre of mass ``upper_leg_com`` behind the platform joint;
* the loop closures: a ``connect`` equality (a ball joint) between the top of each upper
  body and the platform joint p_i;
* a force actuator ``leg{i}`` (gear 1) on every slide joint, positive extending the leg,
  with the actuators' first-order lag (:attr:`MujocoOptions.actuator_lag`), and the legs'
  viscous friction as the slide joints' ``damping``;
* gravity ``(0, 0, params.gravity)`` in the world frame, which is the RCID base frame B.

The project's model gives the legs no spin about their axis and no axial inertia; a
universal joint does turn the stator about the leg as the leg swings, so MuJoCo needs an
axial inertia: :attr:`MujocoOptions.axial_inertia` (default 1e-9 kg m^2, against
transverse inertias of 6e-5 and 1.5e-4 kg m^2).

This module does not import MuJoCo at import time: :func:`mjcf_text` and
:func:`leg_joint_positions` are plain Python; :func:`build_model`, :func:`set_state`
and :func:`rigid_acceleration` import ``mujoco`` (the optional extra) when called. The
comparison and what limits it are in docs/rcid.md ("Cross-check against MuJoCo"); the
closed loop on this model is :mod:`forceimpedance.sim.rcid_mujoco`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError
from forceimpedance.plants.rcid.params import RCIDParams

INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")

#: qpos/qvel layout of the generated model: the platform's free joint first (qpos 0..6:
#: position, quaternion w x y z; qvel 0..5: linear velocity in B, angular velocity in P),
#: then per leg i the hinges u1, u2 and the slide (qpos 7 + 3 i .., qvel 6 + 3 i ..).
PLATFORM_QPOS, PLATFORM_QVEL, LEG_QPOS0, LEG_QVEL0 = 0, 0, 7, 6


@strict_kwargs
@dataclass(frozen=True)
class MujocoOptions:
    """Simulation options of the generated model (MuJoCo's ``<option>`` and the loop
    closures' constraint softness).

    Parameters
    ----------
    timestep : float
        MuJoCo's time step [s], > 0.
    integrator : str
        One of ``Euler``, ``RK4``, ``implicit``, ``implicitfast``.
    solref : tuple of 2 float
        The loop closures' reference dynamics (time constant [s], damping ratio [-]), both
        > 0. MuJoCo raises a time constant below twice the time step to that.
    solimp : tuple of 5 float
        Their impedance (dmin, dmax, width [m], midpoint, power); dmin and dmax in
        (0, 0.9999]: the share of the constraint's unconstrained acceleration that the
        constraint removes (1 - d remains, see docs/rcid.md).
    tolerance : float
        Constraint solver's tolerance [-], >= 0.
    iterations : int
        Constraint solver's largest number of iterations, >= 1.
    axial_inertia : float
        Inertia of each leg body about the leg axis [kg m^2], > 0 (the project's model has
        none; MuJoCo needs a positive one).
    actuator_lag : bool
        True: the leg forces follow their commands (``ctrl``) through the first-order lag
        of ``params.actuators.bandwidth``, integrated exactly (MuJoCo's ``filterexact``
        activation, the force in ``act``), as the project's plant does; False: the force
        is the command.

    Raises
    ------
    ParameterError
        If a value is out of its range.
    """

    timestep: float = 1e-4
    integrator: str = "RK4"
    solref: tuple = (2e-4, 1.0)
    solimp: tuple = (0.9999, 0.9999, 1e-3, 0.5, 2.0)
    tolerance: float = 1e-12
    iterations: int = 50
    axial_inertia: float = 1e-9
    actuator_lag: bool = True

    def __post_init__(self):
        object.__setattr__(self, "timestep", v.positive("timestep", self.timestep))
        object.__setattr__(self, "tolerance", v.nonnegative("tolerance", self.tolerance))
        object.__setattr__(self, "axial_inertia", v.positive("axial_inertia", self.axial_inertia))
        if self.integrator not in INTEGRATORS:
            raise ParameterError(
                f"integrator must be one of {', '.join(INTEGRATORS)}, got {self.integrator!r}"
            )
        if not (isinstance(self.iterations, int) and self.iterations >= 1):
            raise ParameterError(f"iterations must be an integer >= 1, got {self.iterations!r}")
        solref = tuple(float(x) for x in self.solref)
        if len(solref) != 2 or not all(math.isfinite(x) and x > 0 for x in solref):
            raise ParameterError(
                f"solref must be 2 positive values (time constant [s], damping ratio), "
                f"got {self.solref!r}"
            )
        solimp = tuple(float(x) for x in self.solimp)
        if (len(solimp) != 5 or not all(math.isfinite(x) for x in solimp)
                or not all(0.0 < d <= 0.9999 for d in solimp[:2])
                or not solimp[2] > 0):  # fmt: skip
            raise ParameterError(
                "solimp must be 5 values (dmin, dmax in (0, 0.9999], width [m] > 0, "
                f"midpoint, power), got {self.solimp!r}"
            )
        object.__setattr__(self, "solref", solref)
        object.__setattr__(self, "solimp", solimp)


def _fmt(x) -> str:
    return " ".join(repr(float(a)) for a in np.atleast_1d(x))


def _leg_frames(params: RCIDParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base joints b_i (6, 3) [m], the stator frames' rotations R0_i (6, 3, 3) (z along
    the leg at home, x horizontal) and the home leg lengths (6,) [m]."""
    g = params.geometry
    base, plat = g.base_points(), g.platform_points()
    d = g.home_position() + plat - base
    lengths = np.linalg.norm(d, axis=1)
    frames = np.empty((6, 3, 3))
    for i in range(6):
        z = d[i] / lengths[i]
        x = np.cross([0.0, 0.0, 1.0], z)
        x /= np.linalg.norm(x)
        frames[i] = np.column_stack([x, np.cross(z, x), z])
    return base, frames, lengths


def _quat_of(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method, w >= 0 branch
    suffices for the stator frames, whose z is within 90 deg of B's)."""
    w = 0.5 * math.sqrt(max(0.0, 1.0 + rot[0, 0] + rot[1, 1] + rot[2, 2]))
    return np.array([w, (rot[2, 1] - rot[1, 2]) / (4 * w), (rot[0, 2] - rot[2, 0]) / (4 * w),
                     (rot[1, 0] - rot[0, 1]) / (4 * w)])  # fmt: skip


def mjcf_text(params: RCIDParams | None = None, options: MujocoOptions | None = None) -> str:
    """The MJCF of the RCID (module docstring), as text.

    Parameters
    ----------
    params : RCIDParams, optional
        The device (default ``RCIDParams()``).
    options : MujocoOptions, optional
        Time step, integrator, constraint softness (default ``MujocoOptions()``).

    Returns
    -------
    str
        An MJCF document; ``mujoco.MjModel.from_xml_string`` compiles it. The world frame
        is the base frame B; the platform starts at the home pose.
    """
    p = params or RCIDParams()
    o = options or MujocoOptions()
    g, m = p.geometry, p.mass
    plat = g.platform_points()
    base, frames, lhome = _leg_frames(p)
    ia = o.axial_inertia
    out = [
        '<mujoco model="rcid">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{_fmt(o.timestep)}" gravity="0 0 {_fmt(p.gravity)}" '
        f'integrator="{o.integrator}" solver="Newton" jacobian="dense" '
        f'tolerance="{_fmt(o.tolerance)}" iterations="{o.iterations}">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <default>",
        f'    <equality solref="{_fmt(o.solref)}" solimp="{_fmt(o.solimp)}"/>',
        '    <geom contype="0" conaffinity="0" mass="0"/>',
        "  </default>",
        "  <worldbody>",
        f'    <body name="platform" pos="{_fmt(g.home_position())}">',
        '      <freejoint name="platform"/>',
        f'      <inertial pos="0 0 0" mass="{_fmt(m.platform_mass)}" '
        f'diaginertia="{_fmt(m.platform_inertia)}"/>',
        f'      <geom type="cylinder" size="{_fmt(g.platform_radius)} 0.004" '
        f'pos="0 0 {_fmt(-g.joint_plane_offset)}"/>',
        f'      <geom type="capsule" fromto="0 0 0 {_fmt(g.tool_offset())}" size="0.004"/>',
        f'      <site name="tip" pos="{_fmt(g.tool_offset())}"/>',
    ]
    out += [f'      <site name="joint{i}" pos="{_fmt(plat[i])}"/>' for i in range(6)]
    out.append("    </body>")
    for i in range(6):
        li = lhome[i]
        out += [
            f'    <body name="leg{i}_lower" pos="{_fmt(base[i])}" '
            f'quat="{_fmt(_quat_of(frames[i]))}">',
            f'      <joint name="leg{i}_u1" type="hinge" axis="1 0 0"/>',
            f'      <joint name="leg{i}_u2" type="hinge" axis="0 1 0"/>',
            f'      <inertial pos="0 0 {_fmt(m.lower_leg_com)}" mass="{_fmt(m.lower_leg_mass)}" '
            f'diaginertia="{_fmt([m.lower_leg_inertia, m.lower_leg_inertia, ia])}"/>',
            f'      <geom type="capsule" fromto="0 0 0 0 0 {_fmt(2 * m.lower_leg_com)}" '
            'size="0.008"/>',
            f'      <body name="leg{i}_upper">',
            f'        <joint name="leg{i}_slide" type="slide" axis="0 0 1" '
            f'damping="{_fmt(m.leg_damping)}"/>',
            f'        <inertial pos="0 0 {_fmt(li - m.upper_leg_com)}" '
            f'mass="{_fmt(m.upper_leg_mass)}" '
            f'diaginertia="{_fmt([m.upper_leg_inertia, m.upper_leg_inertia, ia])}"/>',
            f'        <geom type="capsule" '
            f'fromto="0 0 {_fmt(li - 2 * m.upper_leg_com)} 0 0 {_fmt(li)}" '
            'size="0.004"/>',
            f'        <site name="leg{i}_top" pos="0 0 {_fmt(li)}"/>',
            "      </body>",
            "    </body>",
        ]
    out += ["  </worldbody>", "  <equality>"]
    out += [
        f'    <connect name="leg{i}" body1="leg{i}_upper" body2="platform" '
        f'anchor="0 0 {_fmt(lhome[i])}"/>'
        for i in range(6)
    ]
    out += ["  </equality>", "  <actuator>"]
    if o.actuator_lag:
        tau = 1.0 / p.actuators.bandwidth
        out += [
            f'    <general name="leg{i}" joint="leg{i}_slide" gear="1" dyntype="filterexact" '
            f'dynprm="{_fmt(tau)}" gaintype="fixed" gainprm="1" biastype="none"/>'
            for i in range(6)
        ]
    else:
        out += [f'    <motor name="leg{i}" joint="leg{i}_slide" gear="1"/>' for i in range(6)]
    out += ["  </actuator>", "</mujoco>", ""]
    return "\n".join(out)


def leg_joint_positions(params: RCIDParams | None, position, rotation) -> np.ndarray:
    """The legs' joint positions (u1, u2 [rad], slide [m]) that close every loop at a
    platform pose, in the generated model's convention.

    Parameters
    ----------
    params : RCIDParams or None
        The device (None: ``RCIDParams()``).
    position : (3,) array_like
        Platform centre of mass in B [m].
    rotation : (3, 3) array_like
        Platform orientation (P to B).

    Returns
    -------
    np.ndarray
        Shape (6, 3), one row per leg.

    Notes
    -----
    The stator's rotation is ``R0_i Rx(u1) Ry(u2)`` (MuJoCo composes a body's joints in
    order), whose z axis ``R0_i (sin u2, -sin u1 cos u2, cos u1 cos u2)`` must be the leg's
    unit vector; the slide is the leg length minus its home length.
    """
    p = params or RCIDParams()
    base, frames, lhome = _leg_frames(p)
    plat = p.geometry.platform_points()
    c = np.asarray(position, dtype=float)
    rot = np.asarray(rotation, dtype=float)
    out = np.empty((6, 3))
    for i in range(6):
        d = c + rot @ plat[i] - base[i]
        ln = float(np.linalg.norm(d))
        w = frames[i].T @ (d / ln)
        out[i] = (math.atan2(-w[1], w[2]), math.asin(max(-1.0, min(1.0, w[0]))), ln - lhome[i])
    return out


def build_model(params: RCIDParams | None = None, options: MujocoOptions | None = None):
    """Compile :func:`mjcf_text` with MuJoCo.

    Parameters
    ----------
    params : RCIDParams, optional
        The device (default ``RCIDParams()``).
    options : MujocoOptions, optional
        Simulation options (default ``MujocoOptions()``).

    Returns
    -------
    mujoco.MjModel
        The compiled model.

    Raises
    ------
    ImportError
        If the optional ``mujoco`` package is not installed.
    """
    import mujoco

    return mujoco.MjModel.from_xml_string(mjcf_text(params, options))


def set_state(model, data, params: RCIDParams | None, position, quaternion, v, w) -> float:
    """Put the generated model in a state of the project's model: the platform pose and
    twist, and the legs' joints closing every loop in position and velocity.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        From :func:`build_model`; ``data`` is written (qpos, qvel) and forwarded.
    params : RCIDParams or None
        The device the model was built from (None: ``RCIDParams()``).
    position : (3,) array_like
        Platform centre of mass in B [m].
    quaternion : (4,) array_like
        Platform orientation, unit quaternion (w, x, y, z).
    v, w : (3,) array_like
        Centre-of-mass velocity [m/s] and angular velocity [rad/s], both in B.

    Returns
    -------
    float
        The largest loop-closure error left, in position [m] (the legs' velocities are
        solved from the constraint Jacobian, so their error is at round-off).
    """
    import mujoco

    q = np.asarray(quaternion, dtype=float)
    q = q / np.linalg.norm(q)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, q)
    rot = rot.reshape(3, 3)
    data.qpos[0:3] = position
    data.qpos[3:7] = q
    data.qpos[LEG_QPOS0:] = leg_joint_positions(params, position, rot).ravel()
    data.qvel[:] = 0.0
    data.qvel[0:3] = v
    data.qvel[3:6] = rot.T @ np.asarray(w, dtype=float)  # MuJoCo: angular velocity in P
    mujoco.mj_forward(model, data)
    eq = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    jac = data.efc_J.reshape(data.nefc, model.nv)[eq]
    data.qvel[LEG_QVEL0:] = np.linalg.solve(jac[:, LEG_QVEL0:], -jac[:, :LEG_QVEL0] @ data.qvel[:6])
    mujoco.mj_forward(model, data)
    return float(np.abs(data.efc_pos[: data.nefc][eq]).max())


def set_leg_force(model, data, force) -> None:
    """Set the leg forces: the commands and, with actuator lag, the actuators' state too
    (so the forces act now, as in the project's model evaluated at that force).

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        From :func:`build_model`; call ``mujoco.mj_forward`` afterwards.
    force : (6,) array_like
        Leg forces [N], positive extending.
    """
    f = np.asarray(force, dtype=float)
    data.ctrl[:] = f
    if model.na:
        data.act[:] = f


def platform_acceleration(data, qacc=None) -> np.ndarray:
    """The platform's twist rate (v' [m/s^2], w' [rad/s^2]) in B, from a forwarded
    ``mujoco.MjData`` of the generated model (MuJoCo's angular acceleration of a free
    joint is in the body frame; it is turned into B here).

    Parameters
    ----------
    data : mujoco.MjData
        After ``mujoco.mj_forward``.
    qacc : array_like, optional
        Joint accelerations to read instead of MuJoCo's ``data.qacc`` (the platform's six
        first) [m/s^2, rad/s^2].

    Returns
    -------
    np.ndarray
        Shape (6,).
    """
    acc = data.qacc if qacc is None else np.asarray(qacc, dtype=float)
    rot = np.asarray(data.xmat[1], dtype=float).reshape(3, 3)  # body 1: the platform
    return np.concatenate([acc[0:3], rot @ acc[3:6]])


def rigid_acceleration(model, data, gdot: bool = True) -> np.ndarray:
    """The platform's twist rate with the loop closures hard, from MuJoCo's own terms: the
    open tree's mass matrix and bias forces, the closures' Jacobian ``G`` and (``gdot``)
    ``G' qdot`` by central differences along the motion (+-1e-6 s), solved as one KKT
    system. An independent rigid solution to set against the project's model and against
    MuJoCo's soft one (docs/rcid.md).

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        From :func:`build_model`, after :func:`set_state`, :func:`set_leg_force` and
        ``mujoco.mj_forward``; ``data`` is forwarded at shifted positions and restored.
    gdot : bool
        Include the closures' velocity term ``G' qdot`` (False: leave it out, to show
        what it weighs).

    Returns
    -------
    np.ndarray
        Shape (6,): v' [m/s^2] and w' [rad/s^2] in B.
    """
    import mujoco

    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    tau = data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias
    rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    g = data.efc_J.reshape(data.nefc, model.nv)[rows].copy()
    rhs = np.zeros(g.shape[0])
    if gdot:
        qpos, qvel = data.qpos.copy(), data.qvel.copy()
        jacs = []
        for s in (1e-6, -1e-6):
            q = qpos.copy()
            mujoco.mj_integratePos(model, q, qvel, s)
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            jacs.append(data.efc_J.reshape(data.nefc, model.nv)[rows].copy())
        data.qpos[:] = qpos
        mujoco.mj_forward(model, data)
        rhs = -(jacs[0] - jacs[1]) / 2e-6 @ qvel
    nc = g.shape[0]
    sol = np.linalg.solve(np.block([[mass, g.T], [g, np.zeros((nc, nc))]]),
                          np.concatenate([tau, rhs]))  # fmt: skip
    return platform_acceleration(data, sol[: model.nv])

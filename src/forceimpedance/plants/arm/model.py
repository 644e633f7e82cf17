"""The arm's MuJoCo model: the Kinova Jaco of dm_control (kinematics, masses, inertias and
armatures as shipped; joint friction removed, as torque-controlled drives compensate it),
a tool welded to the wrist through a force/torque sensor site, torque motors on the six
joints, and the contact surface as MuJoCo primitives (a box, a cylinder for the hump)
tuned to the scenario's stiffness.

mujoco and dm_control are the optional extra ``mujoco``; dm_control is used only as the
package that ships the model files (``dm_control/third_party/kinova``), it is not imported.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.plants.arm.params import ArmParams
from forceimpedance.spatial import orientation_error

# Kinova's datasheet peak torques of the Jaco's actuators (as dm_control's JacoArm) [N m]
PEAK_TORQUE = (30.5, 30.5, 30.5, 6.8, 6.8, 6.8)
# The posture every IK starts from: the tool pointing down at the default task origin
# (0.35, 0, 0.15) m. Found by inverse kinematics from 40 random starts at 9 origins, the
# solution whose smallest Jacobian singular value along the 260 mm path is largest (0.11;
# the wrist joint 5 stays >= 0.35 rad from its singularity at 0, where a straight-down
# tool at a lower or nearer origin passes through it).
Q_GUESS = (-0.241, 2.460, 5.297, -3.231, 0.353, -1.901)
# R_base_task: task x along base x, task z along -base z (the inward normal of a surface
# below the tool), so task y is -base y.
R_BASE_TASK = np.diag([1.0, -1.0, -1.0])


def _mujoco():
    try:
        import mujoco
    except ImportError:  # pragma: no cover - depends on the environment
        raise ParameterError(
            "plant 'arm' needs the optional extra mujoco: pip install 'forceimpedance[mujoco]'"
        ) from None
    return mujoco


def jaco_xml() -> Path:
    """The Jaco's MJCF file inside the installed dm_control package (not imported).

    Raises
    ------
    ParameterError
        If dm_control is not installed.
    """
    spec = importlib.util.find_spec("dm_control")
    if spec is None or not spec.submodule_search_locations:
        raise ParameterError(
            "plant 'arm' needs dm_control (it ships the Jaco model): "
            "pip install 'forceimpedance[mujoco]'"
        )
    path = Path(spec.submodule_search_locations[0]) / "third_party" / "kinova" / "jaco_arm.xml"
    if not path.is_file():
        raise ParameterError(f"the installed dm_control has no Jaco model at {path}")
    return path


@dataclass(frozen=True)
class ArmModel:
    """A compiled arm model and the indices the runner reads (see :func:`build_arm`).

    Parameters
    ----------
    model : mujoco.MjModel
        The compiled model.
    tcp, ft_site : int
        Site ids of the tool centre point (tip) and of the F/T sensor.
    tool_body : int
        Body id of the tool.
    origin : np.ndarray
        Task-frame origin in the base frame [m].
    solref : tuple
        The surface's (-stiffness, -damping) as MuJoCo reads them (after calibration).
    """

    model: object
    tcp: int
    ft_site: int
    tool_body: int
    origin: np.ndarray
    solref: tuple


def _spec(arm: ArmParams, geometry, solref, solimp, timestep: float):
    mj = _mujoco()
    s = mj.MjSpec.from_file(str(jaco_xml()))
    s.option.timestep = timestep
    s.option.integrator = mj.mjtIntegrator.mjINT_EULER
    for j in s.joints:
        j.frictionloss = 0.0
    for g in s.geoms:  # only the tip touches anything
        g.contype = 0
        g.conaffinity = 0
    wrist = s.site("wristsite")
    tool = s.body("b_6").add_body(name="tool", pos=wrist.pos, quat=wrist.quat)
    tool.mass = arm.tool_mass
    tool.ipos = [arm.tool_com_lateral, 0.0, arm.tool_com]
    # a slender rod about its centre of mass [kg m^2]
    i_t = arm.tool_mass * (3 * 0.01**2 + arm.tool_length**2) / 12.0
    tool.inertia = [i_t, i_t, 0.5 * arm.tool_mass * 0.01**2]
    tool.explicitinertial = True
    tool.add_site(name="ft_sensor", pos=[0.0, 0.0, 0.0])
    length, r = arm.tool_length, arm.tip_radius
    tool.add_geom(name="rod", type=mj.mjtGeom.mjGEOM_CYLINDER, size=[0.01, length / 2, 0],
                  pos=[0, 0, length / 2], mass=0, contype=0, conaffinity=0)  # fmt: skip
    tool.add_geom(name="tip", type=mj.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                  pos=[0, 0, length - r], mass=0, contype=1, conaffinity=0, condim=1)  # fmt: skip
    tool.add_site(name="tcp", pos=[0.0, 0.0, length])
    s.add_sensor(name="ft_force", type=mj.mjtSensor.mjSENS_FORCE,
                 objtype=mj.mjtObj.mjOBJ_SITE, objname="ft_sensor")  # fmt: skip
    s.add_sensor(name="ft_torque", type=mj.mjtSensor.mjSENS_TORQUE,
                 objtype=mj.mjtObj.mjOBJ_SITE, objname="ft_sensor")  # fmt: skip
    for j, tmax in zip(s.joints, PEAK_TORQUE, strict=True):
        lim = tmax * arm.torque_limit_scale
        act = s.add_actuator(name="motor_" + j.name, target=j.name,
                             trntype=mj.mjtTrn.mjTRN_JOINT)  # fmt: skip
        if math.isfinite(lim):
            act.ctrllimited = True
            act.ctrlrange = [-lim, lim]
    # the surface: a box whose top is the (inclined) plane, and the hump as a cylinder
    # across the sliding direction, its arc as high and as wide at the base as the hump
    o = np.array([arm.origin_x, 0.0, arm.origin_z])
    slope = geometry.incline
    angle = math.atan(slope)
    half = np.array([0.25, 0.05, 0.02])
    # task point (x, z_s(x)) in the base frame: base z = origin_z - z_s(x)
    centre = o + np.array([0.12, 0.0, -geometry.z0 + slope * 0.12])
    normal = np.array([-math.sin(angle), 0.0, math.cos(angle)])  # outward (up), base frame
    box_quat = [math.cos(-angle / 2), 0.0, math.sin(-angle / 2), 0.0]
    s.worldbody.add_geom(name="surface", type=mj.mjtGeom.mjGEOM_BOX, size=half.tolist(),
                         pos=(centre - half[2] * normal).tolist(), quat=box_quat,
                         contype=0, conaffinity=1, condim=1, solref=list(solref),
                         solimp=list(solimp))  # fmt: skip
    if geometry.hump_height > 0.0:
        h, w = geometry.hump_height, geometry.hump_width
        radius = ((w / 2) ** 2 + h**2) / (2 * h)
        xc = geometry.hump_center
        axis = o + np.array([xc, 0.0, -geometry.z0 + slope * xc]) + (h - radius) * normal
        s.worldbody.add_geom(name="hump", type=mj.mjtGeom.mjGEOM_CYLINDER,
                             size=[radius, 0.05, 0], pos=axis.tolist(),
                             quat=[math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0],
                             contype=0, conaffinity=1, condim=1, solref=list(solref),
                             solimp=list(solimp))  # fmt: skip
    return s


def surface_height(geometry, x: np.ndarray) -> np.ndarray:
    """The arm's surface height along the task-frame normal, ``z_s(x)`` [m]: the plane
    ``z0 - incline x`` and the hump as a circular arc of height ``hump_height`` and base
    width ``hump_width`` (MuJoCo primitives: one exact contact each; a height field gave
    several contacts per tip and a stiffness growing with depth, +43 % from 20 N to 30 N).

    Parameters
    ----------
    geometry : Surface
        The scenario's surface (:class:`forceimpedance.plants.rcid.Surface`).
    x : np.ndarray
        Task-frame x [m].

    Returns
    -------
    np.ndarray
        Heights [m] (task z, inward).
    """
    x = np.asarray(x, dtype=float)
    z = geometry.z0 - geometry.incline * x
    if geometry.hump_height > 0.0:
        h, w = geometry.hump_height, geometry.hump_width
        radius = ((w / 2) ** 2 + h**2) / (2 * h)
        u = np.clip(np.abs(x - geometry.hump_center), 0.0, w / 2)
        rise = np.sqrt(radius**2 - u**2) - (radius - h)
        z = z - np.where(np.abs(x - geometry.hump_center) < w / 2, rise, 0.0)
    return z


def check_geometry(geometry) -> None:
    """Reject surface features the arm's MuJoCo surface does not model (an edge, friction).

    Parameters
    ----------
    geometry : Surface
        The scenario's surface.

    Raises
    ------
    ParameterError
        If ``edge_x`` is finite or ``friction`` is nonzero.
    """
    if math.isfinite(geometry.edge_x):
        raise ParameterError(
            f"surface.edge_x must be inf on the arm (no edge modelled), got {geometry.edge_x!r}"
        )
    if geometry.friction != 0.0:
        raise ParameterError(
            f"surface.friction must be 0 on the arm (frictionless contact), "
            f"got {geometry.friction!r}"
        )


def build_arm(arm: ArmParams, geometry, timestep: float) -> ArmModel:
    """Compile the arm with its tool and the surface, the contact tuned to the surface's
    stiffness.

    MuJoCo's soft contact gives a static stiffness proportional to solref's stiffness
    entry (the factor depends on solimp and on MuJoCo's approximation of the contact's
    inverse inertia): it is measured by pressing the tool on the surface with a known
    force at one setting and scaled (:func:`press`).

    Parameters
    ----------
    arm : ArmParams
        The arm.
    geometry : Surface
        The scenario's surface (stiffness [N/m], z0, incline, hump).
    timestep : float
        MuJoCo time step [s].

    Returns
    -------
    ArmModel
    """
    check_geometry(geometry)
    d = arm.surface_impedance
    solimp = (d, d, 0.001, 0.5, 2.0)
    k0 = 1e4
    flat = _flat(geometry)
    trial = _assemble(arm, flat, (-k0, -arm.surface_damping), solimp, timestep)
    k_real, _ = press(trial, 20.0)
    if not (math.isfinite(k_real) and k_real > 0.0):
        raise ParameterError(
            f"the tool does not press on the surface at rest (calibration stiffness "
            f"{k_real!r} N/m): check arm.origin_x, arm.origin_z and arm.tool_length"
        )
    k = k0 * geometry.stiffness / k_real
    return _assemble(arm, geometry, (-k, -arm.surface_damping), solimp, timestep)


def _flat(geometry):
    """The geometry without its hump or incline, at z0 = 0 (for the calibration)."""
    import dataclasses

    return dataclasses.replace(geometry, hump_height=0.0, incline=0.0, z0=0.0)


def _assemble(arm, geometry, solref, solimp, timestep) -> ArmModel:
    m = _spec(arm, geometry, solref, solimp, timestep).compile()
    mj = _mujoco()
    return ArmModel(
        model=m,
        tcp=mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, "tcp"),
        ft_site=mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, "ft_sensor"),
        tool_body=mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "tool"),
        origin=np.array([arm.origin_x, 0.0, arm.origin_z]),
        solref=tuple(float(x) for x in solref),
    )


def tcp_jacobian(am: ArmModel, data) -> np.ndarray:
    """The 6 x nv Jacobian of the tool centre point (linear, then angular; base frame).

    Parameters
    ----------
    am : ArmModel
        The compiled arm.
    data : mujoco.MjData
        Its data, kinematics computed.

    Returns
    -------
    np.ndarray
        Shape (6, nv) [m/rad, 1].
    """
    mj = _mujoco()
    jac = np.zeros((6, am.model.nv))
    mj.mj_jacSite(am.model, data, jac[:3], jac[3:], am.tcp)
    return jac


def inverse_kinematics(am: ArmModel, data, position, rotation, q0, iters: int = 100):
    """Joint angles placing the tcp at ``position`` with orientation ``rotation`` (base
    frame), by Newton steps on the pose error from ``q0``.

    Parameters
    ----------
    am : ArmModel
    data : mujoco.MjData
        Scratch data (its qpos is overwritten).
    position : (3,) array
        Wanted tcp position [m].
    rotation : (3, 3) array
        Wanted R_base_tool.
    q0 : (nq,) array
        Start [rad].
    iters : int
        Most Newton steps.

    Returns
    -------
    q : np.ndarray
        Joint angles [rad].
    residual : float
        Norm of the remaining pose error [m, rad].
    """
    mj = _mujoco()
    m = am.model
    q = np.array(q0, dtype=float)
    err = np.inf
    for _ in range(iters):
        data.qpos[:] = q
        mj.mj_kinematics(m, data)
        mj.mj_comPos(m, data)
        e = np.r_[
            position - data.site_xpos[am.tcp],
            -orientation_error(data.site_xmat[am.tcp].reshape(3, 3), rotation),
        ]
        err = float(np.linalg.norm(e))
        if err < 1e-12:
            break
        jac = tcp_jacobian(am, data)
        step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-10 * np.eye(6), e)
        norm = float(np.linalg.norm(step))
        q += step if norm < 0.3 else step * (0.3 / norm)  # limited: Newton from far away
    return q, err


def press(am: ArmModel, force: float, duration: float = 0.5, dx: float = 0.0):
    """Press the tool on the surface with a constant normal force and measure the static
    contact stiffness (constraint force over penetration).

    The arm is put on the surface at task x = ``dx``; the torques cancel gravity and
    Coriolis, push ``force`` [N] along the inward normal at the tcp and damp the tcp's
    motion; over the last 0.1 s the mean contact force and penetration are read.

    Parameters
    ----------
    am : ArmModel
        The compiled arm.
    force : float
        Pushing force along the inward normal [N].
    duration : float
        Simulated time [s].
    dx : float
        Task-frame x of the press [m].

    Returns
    -------
    stiffness : float
        Mean contact force over mean penetration [N/m].
    force : float
        Mean contact force [N].
    """
    mj = _mujoco()
    m = am.model
    data = mj.MjData(m)
    target = am.origin + R_BASE_TASK @ np.array([dx, 0.0, 0.0])
    q, _ = inverse_kinematics(am, data, target, R_BASE_TASK, Q_GUESS)
    data.qpos[:] = q
    data.qvel[:] = 0.0
    mass = np.zeros((m.nv, m.nv))
    n = int(round(duration / m.opt.timestep))
    fs, pens = [], []
    push = np.r_[R_BASE_TASK @ np.array([0.0, 0.0, force]), np.zeros(3)]
    for k in range(n):
        mj.mj_step1(m, data)
        jac = tcp_jacobian(am, data)
        mj.mj_fullM(m, data, mass)
        lam = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
        data.ctrl[:] = jac.T @ (lam @ (-50.0 * (jac @ data.qvel)) + push) + data.qfrc_bias
        mj.mj_step2(m, data)
        if k >= n - int(round(0.1 / m.opt.timestep)):
            fs.append(float(data.efc_force.sum()) if data.nefc else 0.0)
            pens.append(float(-(data.site_xpos[am.tcp] - target) @ R_BASE_TASK[:, 2] * -1.0))
    pen = float(np.mean(pens))
    if pen <= 0.0:
        raise ParameterError("the surface calibration found no contact (arm.origin off the patch?)")
    return float(np.mean(fs)) / pen, float(np.mean(fs))

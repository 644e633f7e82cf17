"""The arm's MuJoCo model: the Kinova Jaco of dm_control (kinematics, masses, inertias and
armatures as shipped; joint friction removed, as torque-controlled drives compensate it),
a tool welded to the wrist through a force/torque sensor site, torque motors on the six
joints, and the contact surface as MuJoCo primitives (a box, a cylinder for the hump)
tuned to the scenario's stiffness.

mujoco and dm_control are the optional extra ``mujoco``; dm_control is used only as the
package that ships the model files (``dm_control/third_party/kinova``), it is not imported.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass

import numpy as np

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.plants.arm.params import ArmParams
from forceimpedance.plants.arm.robot import RobotDescription, robot
from forceimpedance.spatial import orientation_error

# R_base_task: task x along base x, task z along -base z (the inward normal of a surface
# below the tool, for a base frame with z up), so task y is -base y.
R_BASE_TASK = np.diag([1.0, -1.0, -1.0])
# the inverse kinematics' damping of J J^T: keeps the 6 x 6 system solvable at a singularity
_IK_DAMPING = 1e-10 * np.eye(6)


def _mujoco():
    try:
        import mujoco
    except ImportError:  # pragma: no cover - depends on the environment
        raise ParameterError(
            "plant 'arm' needs the optional extra mujoco: pip install 'forceimpedance[mujoco]'"
        ) from None
    return mujoco


@contextlib.contextmanager
def mujoco_messages():
    """While active, MuJoCo's warning texts are collected instead of printed on stderr
    (and appended to ``MUJOCO_LOG.TXT`` in the working folder); the previous handler is
    put back on exit. Each warning also counts in its ``MjData.warning``, which
    :func:`check_warnings` turns into one-line errors; a text left over (one no data
    counted, or no check read) becomes one ``RuntimeWarning`` line, ``MuJoCo: ...``.

    Yields
    ------
    list of str
        The texts caught so far.
    """
    mj = _mujoco()
    caught: list[str] = []
    previous = mj.get_mju_user_warning()
    mj.set_mju_user_warning(caught.append)
    checked = False
    try:
        yield caught
        checked = True
    finally:
        mj.set_mju_user_warning(previous)
    if checked and caught:  # not after an error, which already said what went wrong
        more = f" (and {len(caught) - 1} more)" if len(caught) > 1 else ""
        warnings.warn(f"MuJoCo: {caught[0]}{more}", RuntimeWarning, stacklevel=3)


def check_warnings(data, when: str, error: type = SimulationError) -> None:
    """Raise when MuJoCo counted a warning in ``data`` (``MjData.warning``: an inertia too
    close to singular, a full contact or constraint buffer, a NaN, infinite or huge
    (> 1e10) position, velocity, acceleration or control). MuJoCo goes on after these
    (it resets the state on a bad position, velocity or acceleration, ignores a bad
    control, drops contacts that do not fit), so nothing after one is the run it was.

    Parameters
    ----------
    data : mujoco.MjData
        The data to check.
    when : str
        What was running, for the message (e.g. ``"arm run stopped at t=0.1230 s"``).
    error : type
        The exception to raise: :class:`SimulationError` during a run (exit status 3),
        :class:`ParameterError` while the model is calibrated or identified (bad input).

    Raises
    ------
    SimulationError or ParameterError
        One line: ``when``, MuJoCo's text and how often it was counted.
    """
    counts = np.asarray(data.warning.number)
    if not counts.any():
        return
    mj = _mujoco()
    kind = int(np.argmax(counts > 0))
    text = mj.mju_warningText(kind, int(data.warning[kind].lastinfo)).rstrip(".")
    raise error(f"{when}: MuJoCo warned: {text} (counted {int(counts[kind])}); the "
                "simulation is not valid from there")  # fmt: skip


def servo_spectral_radius(arm: ArmParams, inner_dt: float, plant_dt: float) -> float:
    """Largest pole magnitude [-] of one joint under the position interface's servo, per
    inner period, in free space: the computed torque cancels the arm's inertia and bias,
    so each joint's error is a double integrator under the PID of ``arm`` held over
    ``inner_dt`` (the integral updated first, as in :mod:`forceimpedance.sim.arm`) and
    integrated by MuJoCo's semi-implicit Euler at ``plant_dt``. Below 1: stable.

    Parameters
    ----------
    arm : ArmParams
        Servo bandwidth, damping and integral fraction.
    inner_dt, plant_dt : float
        Servo period and MuJoCo step [s]; ``inner_dt`` a whole multiple of ``plant_dt``.

    Returns
    -------
    float
    """
    wn, zeta = arm.servo_bandwidth, arm.servo_damping
    kp, kd, ki = wn * wn, 2.0 * zeta * wn, arm.servo_integral * wn**3
    n = max(1, int(round(inner_dt / plant_dt)))
    phi = np.empty((3, 3))
    for j in range(3):  # state: joint error's position, velocity, integral
        x, v, i_e = np.eye(3)[j]
        i_e += -x * inner_dt
        a = kp * -x - kd * v + ki * i_e
        for _ in range(n):
            v += plant_dt * a
            x += plant_dt * v
        phi[:, j] = (x, v, i_e)
    return float(np.abs(np.linalg.eigvals(phi)).max())


def check_servo(arm: ArmParams, inner_dt: float, plant_dt: float) -> None:
    """Refuse a position-interface servo that is unstable at its sampling period even in
    free space (:func:`servo_spectral_radius`), naming the largest stable bandwidth.

    Parameters
    ----------
    arm : ArmParams
        The servo settings.
    inner_dt, plant_dt : float
        Servo period and MuJoCo step [s].

    Raises
    ------
    ParameterError
        If the servo's sampled loop is unstable.
    """
    import dataclasses

    if servo_spectral_radius(arm, inner_dt, plant_dt) < 1.0:
        return
    lo, hi = 1e-3 / inner_dt, arm.servo_bandwidth
    if servo_spectral_radius(dataclasses.replace(arm, servo_bandwidth=lo), inner_dt,
                             plant_dt) >= 1.0:  # fmt: skip
        limit = "no bandwidth is (check arm.servo_damping and arm.servo_integral)"
    else:
        for _ in range(50):  # bisection in log to 1e-6 of the bracket
            mid = math.sqrt(lo * hi)
            stable = servo_spectral_radius(dataclasses.replace(arm, servo_bandwidth=mid),
                                           inner_dt, plant_dt) < 1.0  # fmt: skip
            lo, hi = (mid, hi) if stable else (lo, mid)
        limit = f"stable up to {lo:.4g} rad/s"
    raise ParameterError(
        f"arm.servo_bandwidth must keep the joint servo stable at its {inner_dt * 1e3:g} ms "
        f"period (with servo_damping {arm.servo_damping:g}, servo_integral "
        f"{arm.servo_integral:g}: {limit}), got {arm.servo_bandwidth!r} rad/s"
    )


def check_torque_limits(am: ArmModel, data, arm: ArmParams, where: str) -> None:
    """Refuse joint torque limits that cannot hold the arm and its tool still against
    gravity at the posture in ``data`` (the run would start by falling).

    Parameters
    ----------
    am : ArmModel
        The compiled arm.
    data : mujoco.MjData
        At the posture, at rest (``qvel`` is zeroed, kinematics and bias recomputed).
    arm : ArmParams
        For the message (``torque_limit_scale``).
    where : str
        The posture's name, for the message.

    Raises
    ------
    ParameterError
        If a joint needs more than its limit to hold the posture.
    """
    mj = _mujoco()
    m = am.model
    data.qvel[:] = 0.0
    mj.mj_forward(m, data)
    need = np.abs(np.asarray(data.qfrc_bias[: m.nu]))
    lim = np.where(m.actuator_ctrllimited.astype(bool), m.actuator_ctrlrange[:, 1], np.inf)
    short = need > lim
    if np.any(short):
        j = int(np.argmax(need / np.where(np.isfinite(lim), lim, np.inf)))
        scale_min = float(np.max(need / np.asarray(am.robot.peak_torque)))
        raise ParameterError(
            f"arm.torque_limit_scale must let the joints hold the arm against gravity at "
            f"{where} (joint {j} needs {need[j]:.3g} N m, its limit is {lim[j]:.3g} N m: at "
            f"least {scale_min:.3g} here), got {arm.torque_limit_scale!r}"
        )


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
    robot : RobotDescription
        The robot (its model file, flange, torque limits, start posture, task frame).
    """

    model: object
    tcp: int
    ft_site: int
    tool_body: int
    origin: np.ndarray
    solref: tuple
    robot: RobotDescription


def _spec(arm: ArmParams, geometry, solref, solimp, timestep: float):
    mj = _mujoco()
    desc = robot(arm.robot)
    s = mj.MjSpec.from_file(str(desc.model_path()))
    s.option.timestep = timestep
    s.option.integrator = mj.mjtIntegrator.mjINT_EULER
    joints = list(s.joints)
    if len(joints) != desc.n_joints or any(j.type != mj.mjtJoint.mjJNT_HINGE for j in joints):
        raise ParameterError(f"robot {desc.name}: its model must have exactly its "
                             f"{desc.n_joints} arm joints (hinges, in order), got "
                             f"{[j.name for j in joints]}")  # fmt: skip
    for j in joints:
        # friction loss removed, as torque-controlled drives compensate it (the Jaco ships 2
        # and 1 N m, the FR3 0.25 to 1.14 N m). The viscous damping is kept as shipped (the
        # Jaco's 0.01, the FR3's 0.21 N m s/rad): MuJoCo's Euler integrates it implicitly,
        # the control laws do not model it (as a real drive's viscous friction), and at the
        # scenarios' joint rates (< 0.1 rad/s) it is below 0.03 N m
        j.frictionloss = 0.0
        # no joint-level force clamp (the FR3 ships actuatorfrcrange): the only torque limit
        # is the motors' ctrlrange below, which the loop clips, records and reports
        # (F_ACT_SAT); a clamp MuJoCo applies after it would be neither
        j.actfrclimited = mj.mjtLimited.mjLIMITED_FALSE
    for b in s.bodies:
        # no passive gravity compensation (the FR3 ships gravcomp="1" on every link): the
        # interfaces add MuJoCo's qfrc_bias, gravity included, which would compensate it twice
        b.gravcomp = 0.0
    for a in list(s.actuators):  # the shipped actuators (the FR3's motors): ours replace them
        s.delete(a)
    for key in list(s.keys):  # keyframes are sized for the shipped actuators
        s.delete(key)
    for g in s.geoms:  # only the tip touches anything
        g.contype = 0
        g.conaffinity = 0
    wrist = s.site(desc.flange_site)
    tool = s.body(desc.flange_body).add_body(name="tool", pos=wrist.pos, quat=wrist.quat)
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
    # the tip's solimp: d0 = d1 = 0.99. It inherited the Jaco's default class (0.99, 0.999,
    # width 1 mm), and MuJoCo averages the two geoms' solimp, so the contact's impedance
    # rose from 0.945 to 0.9495 over the first millimetre of depth, and the static stiffness
    # (K I / R, R proportional to (1 - I) / I) with it: +10 % at the 1.8 mm of a 20 N press on
    # 1e4 N/m, against the calibration's 1.5 um. With d0 = d1 the contact's impedance is
    # (d + 0.99) / 2 at every depth (0.945, the shallow value, hence the same dynamics at
    # the scenarios' 2e6 N/m, where 100 N is 50 um deep) and the spring is linear.
    tool.add_geom(name="tip", type=mj.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                  pos=[0, 0, length - r], mass=0, contype=1, conaffinity=0, condim=1,
                  solimp=[0.99, 0.99, 0.001, 0.5, 2.0])  # fmt: skip
    tool.add_site(name="tcp", pos=[0.0, 0.0, length])
    s.add_sensor(name="ft_force", type=mj.mjtSensor.mjSENS_FORCE,
                 objtype=mj.mjtObj.mjOBJ_SITE, objname="ft_sensor")  # fmt: skip
    s.add_sensor(name="ft_torque", type=mj.mjtSensor.mjSENS_TORQUE,
                 objtype=mj.mjtObj.mjOBJ_SITE, objname="ft_sensor")  # fmt: skip
    for j, tmax in zip(joints, desc.peak_torque, strict=True):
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
        The scenario's surface (:class:`forceimpedance.plants.rcid.ProfiledSurface`).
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
    # MuJoCo integrates the contact's damping explicitly: unstable at B dt > 2 (measured at
    # 0.5 ms: holds at 3800 1/s, throws the tool off at 4200 1/s); ArmParams' range (1000 1/s)
    # is a factor 4 below that at 0.5 ms, and so is this bound at any step
    if arm.surface_damping * timestep > 0.5:
        raise ParameterError(
            f"arm.surface_damping x the plant step must be <= 0.5 (MuJoCo's explicit contact "
            f"damping is unstable at 2), got {arm.surface_damping:g} 1/s x {timestep:g} s = "
            f"{arm.surface_damping * timestep:g}: lower arm.surface_damping or "
            f"rates.plant_dt"
        )
    d = arm.surface_impedance
    solimp = (d, d, 0.001, 0.5, 2.0)
    k0 = 1e4
    flat = _flat(geometry)
    trial = _assemble(arm, flat, (-k0, -arm.surface_damping), solimp, timestep)
    with mujoco_messages():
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
        robot=robot(arm.robot),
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
    e = np.empty(6)  # pose error: position [m], then orientation [rad]
    jac = np.zeros((6, m.nv))
    xpos, xmat = data.site_xpos[am.tcp], data.site_xmat[am.tcp].reshape(3, 3)
    for _ in range(iters):
        data.qpos[:] = q
        mj.mj_kinematics(m, data)
        mj.mj_comPos(m, data)
        np.subtract(position, xpos, out=e[:3])
        e[3:] = orientation_error(xmat, rotation)
        np.negative(e[3:], out=e[3:])
        err = math.sqrt(e @ e)
        if err < 1e-12:
            break
        mj.mj_jacSite(m, data, jac[:3], jac[3:], am.tcp)
        step = jac.T @ np.linalg.solve(jac @ jac.T + _IK_DAMPING, e)
        norm = math.sqrt(step @ step)
        q += step if norm < 0.3 else step * (0.3 / norm)  # limited: Newton from far away
    return q, err


def press(am: ArmModel, force: float, duration: float = 0.5, dx: float = 0.0):
    """Press the tool on the surface with a constant normal force and measure the static
    contact stiffness.

    The arm is put on the surface at task x = ``dx``; the torques cancel gravity and
    Coriolis, push ``force`` [N] along the inward normal at the tcp and damp the tcp's
    motion. MuJoCo's soft contact is a spring in parallel with a damper and an inertia,
    ``f = k x + c v + m a`` (``k = K I / R``, ``c = B / R``, ``m = 1 / R``; about 5.3e4
    N s/m and 1242 kg with the default damping, whatever the stiffness), so under a
    constant force the penetration creeps with the time constant ``c / k``: 5.3 ms at 1e7
    N/m, 0.53 s at 1e5 and 5.3 s at 1e4. Force over penetration at the end of a 0.5 s
    press read 1.76 times a 1e5 N/m surface and 12.8 times a 1e4 one; a settled reading
    within 10 % needs 2.4 time constants, 13 s of pressing at 1e4 N/m. The stiffness is
    instead the least-squares fit of the contact force on the tip's penetration, its rate
    and its acceleration along the normal over every sample in contact, which reads the
    spring during the creep: within 1.4e-4 of the configured stiffness from 1e4 to 1e7
    N/m in 0.5 s.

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
        The contact's static stiffness, the fitted ``k`` [N/m].
    force : float
        Mean contact force over the last 0.1 s [N].

    Raises
    ------
    ParameterError
        If the press found no contact, or MuJoCo warned during it.
    """
    mj = _mujoco()
    m = am.model
    data = mj.MjData(m)
    target = am.origin + R_BASE_TASK @ np.array([dx, 0.0, 0.0])
    normal = R_BASE_TASK[:, 2]  # inward, base frame
    q, _ = inverse_kinematics(am, data, target, R_BASE_TASK, am.robot.q_guess)
    data.qpos[:] = q
    data.qvel[:] = 0.0
    mass = np.zeros((m.nv, m.nv))
    n = int(round(duration / m.opt.timestep))
    last = n - int(round(0.1 / m.opt.timestep))
    rows = []  # contact force, penetration, its rate, its acceleration, along the normal
    push = np.r_[R_BASE_TASK @ np.array([0.0, 0.0, force]), np.zeros(3)]
    for k in range(n):
        mj.mj_step1(m, data)
        jac = tcp_jacobian(am, data)
        mj.mj_fullM(m, data, mass)
        lam = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
        data.ctrl[:] = jac.T @ (lam @ (-50.0 * (jac @ data.qvel)) + push) + data.qfrc_bias
        jn = normal @ jac[:3]
        rate = float(jn @ data.qvel)  # of the state the force acts on
        mj.mj_step2(m, data)
        pen = float((data.site_xpos[am.tcp] - target) @ normal)  # site_xpos: that state
        if data.nefc and pen > 0.0:
            # the step's acceleration (qacc of that state; J-dot qdot ~ v^2 / 0.5 m is
            # below 1e-8 m/s^2 at these mm/s)
            acc = float(jn @ data.qacc)
            rows.append((float(data.efc_force.sum()), pen, rate, acc, k >= last))
    check_warnings(data, f"the surface calibration (a {force:g} N press)", ParameterError)
    tail = [r for r in rows if r[4]]
    if len(rows) < 4 or len(tail) < len(range(last, n)):
        raise ParameterError(
            f"the surface calibration found no contact: the {force:g} N press did not stay "
            f"on the surface for {duration:g} s (arm.origin off the patch, or "
            f"arm.surface_damping too high: got {-am.solref[1]!r} 1/s, default 40)"
        )
    rec = np.array([r[:4] for r in rows])
    cols = rec[:, 1:]
    scale = np.abs(cols).max(axis=0)
    scale[scale == 0.0] = 1.0  # a column that never moved (no excitation) fits as zero
    coef = np.linalg.lstsq(cols / scale, rec[:, 0], rcond=None)[0] / scale
    return float(coef[0]), float(np.mean([r[0] for r in tail]))

"""The RCID's MuJoCo model (:mod:`forceimpedance.plants.rcid.mjcf`) as the plant of a
closed loop: the project's force-impedance controller and the RCID's model-based inner loop
acting on MuJoCo's multibody system instead of the project's own model.

This is the closed-loop part of the cross-check of docs/rcid.md ("Cross-check against
MuJoCo"): ``tests/test_rcid_mujoco.py`` asserts its steady force and
``benchmarks/rcid_mujoco_accuracy.py`` measures it over MuJoCo's options. It needs the
optional ``mujoco`` package, imported when :func:`simulate_rcid_on_mujoco` is called.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance.errors import ParameterError
from forceimpedance.plants.rcid import mjcf
from forceimpedance.plants.rcid.device import RCID, platform_pose, wxyz
from forceimpedance.spatial import cross

#: MuJoCo's options for the closed loop: implicitfast (MuJoCo's recommended integrator, the
#: legs' damping implicit), 0.25 ms (the bare contact mode, 976 rad/s, at w h = 0.24), the
#: closures' time constant twice the step (MuJoCo's floor).
LOOP_OPTIONS = mjcf.MujocoOptions(integrator="implicitfast", timestep=2.5e-4, solref=(5e-4, 1.0))

#: Overrides of scenario ``case1`` that keep its start up to the flat part, shortened: the
#: approach from 5 mm above to 0.3 mm into the surface in 0.3 s instead of 2 s, then at rest
#: in contact (no sliding: frictionless, the slide does not change the normal force on the
#: flat part), ideal sensors, 1.3 s in all. The loop's slowest mode (the contact
#: displacement x_delta, Kd/Bd = 15 1/s) has settled to 1e-5 0.8 s after the approach, so
#: the force averaged over the last 0.1 s is the steady one.
SHORT_CASE1 = ("task.z_times=[0.1,0.4,37,39]", "duration=1.3", "sensors.enabled=false")

_PLATFORM = 1  # MuJoCo's body of the platform


def simulate_rcid_on_mujoco(
    run, options: mjcf.MujocoOptions | None = None, duration: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Run an RCID scenario's task with MuJoCo's RCID as the plant.

    The run's controller (``run.law``, a law that takes ``fd`` as a limit, at
    ``run.rates.controller_dt``, the run's gains) and the RCID's model-based inner loop (at
    ``run.rates.inner_dt``: the project's M, h, gravity and J at the true state, the
    reference filter, the device's DAC and force limit), ideal sensors (the true pose, twist
    and contact force), the surface as the same elastic half-space (``Ke delta`` along +z,
    flat at ``run.surface.z0``) applied to the tool tip as an external force at every MuJoCo
    step. The platform starts at home, at rest, the legs holding it against gravity (as
    :func:`forceimpedance.sim.rcid.simulate_rcid`). Only the tasks' x and z references and
    the normal force limit are followed (no hump, incline or friction: case 1's approach and
    flat part).

    Parameters
    ----------
    run : RCIDRun
        The run (``scenario.load("case1").with_overrides(SHORT_CASE1).build()``).
    options : MujocoOptions, optional
        MuJoCo's options (default :data:`LOOP_OPTIONS`); ``inner_dt`` must be a whole
        multiple of ``options.timestep``.
    duration : float, optional
        Simulated time [s] (default the run's).

    Returns
    -------
    times : np.ndarray
        Inner-loop ticks [s].
    force : np.ndarray
        Contact force along the normal at every tick [N] (the F/T reading's z).

    Raises
    ------
    ImportError
        If the optional ``mujoco`` package is not installed.
    ParameterError
        If the run's law tracks ``fd`` as a desired force (the baselines).
    """
    import mujoco

    options = options or LOOP_OPTIONS
    duration = run.task.duration if duration is None else duration
    params, dev = run.device, RCID(run.device)
    rtool = params.geometry.tool_offset()
    model = mjcf.build_model(params, options)
    data = mujoco.MjData(model)
    sigma = params.sensors.force_sigma()  # the force sensor's noise, for a law that takes it
    noise = {"force_noise": sigma} if sigma > 0.0 else {}
    ctrl = run.law.build(run.rates.controller_dt, run.free, run.contact,
                         {**run.law.law.task_options, **noise})  # fmt: skip
    if ctrl.setpoint:
        raise ParameterError(f"controller {run.law.name} tracks fd as a desired force; "
                             "simulate_rcid_on_mujoco runs the laws that take fd as a limit")
    tip_home = params.geometry.home_position() + rtool
    base_z = run.task.z.values[0] - tip_home[2]  # B in W: the tip at home on the reference
    surface = _Surface(rtool, run.surface.stiffness, run.surface.z0 - base_z)
    inner = _InnerLoop(params, dev, run.rates.inner_dt)
    _, _, grav, jac, _ = dev.terms(dev.home, np.zeros(3), np.zeros(3))
    mjcf.set_state(model, data, params, dev.home.position, wxyz(dev.home),
                   np.zeros(3), np.zeros(3))  # fmt: skip
    mjcf.set_leg_force(model, data, np.linalg.solve(jac.T, -grav))
    n_tick = int(round(duration / run.rates.inner_dt))
    m_sub = int(round(run.rates.inner_dt / options.timestep))
    m_ctrl = run.rates.inner_per_controller
    fd = np.array([run.task.fd_tangential] * 2 + [run.task.fd.values[0]]
                  + [run.task.fd_torque] * 3)  # fmt: skip
    acc_ref = np.zeros(6)
    times, force = np.empty(n_tick), np.empty(n_tick)
    for k in range(n_tick):
        t = k * run.rates.inner_dt
        mujoco.mj_forward(model, data)
        f_tool = surface.apply(data)
        rot = data.xmat[_PLATFORM].reshape(3, 3).copy()
        pose = platform_pose(data.qpos[0:3].copy(), data.qpos[3:7])  # MuJoCo: w x y z
        v = data.qvel[0:3].copy()
        w = rot @ data.qvel[3:6]
        rt = rot @ rtool
        fe = np.concatenate([-f_tool, np.zeros(3)])  # the F/T reading: -(force on the tool)
        times[k], force[k] = t, fe[2]
        if k % m_ctrl == 0:
            x, vt = _task_state(pose, v, w, rt, base_z)
            acc_ref = ctrl.step(x, vt, fe, *_references(run.task, t), fd).acc_ref.copy()
        data.ctrl[:] = inner.command(acc_ref, pose, v, w, rt, fe)
        for _ in range(m_sub):  # the contact force at each step's own state
            mujoco.mj_step1(model, data)
            surface.apply(data)
            mujoco.mj_step2(model, data)
    return times, force


class _Surface:
    """The flat elastic half-space under the tool tip: ``Ke delta`` along +z on the tip, as
    an external force (and its moment about the platform's origin) on the platform."""

    def __init__(self, rtool: np.ndarray, ke: float, height: float):
        self.rtool, self.ke, self.height = rtool, ke, height  # height: in B [m]

    def apply(self, data) -> np.ndarray:
        """Set the contact's external wrench on the platform at ``data``'s state; the force
        on the tool [N]."""
        rot = data.xmat[_PLATFORM].reshape(3, 3)
        tip = data.qpos[0:3] + rot @ self.rtool
        f_tool = np.array([0.0, 0.0, -self.ke * max(tip[2] - self.height, 0.0)])
        data.xfrc_applied[_PLATFORM, 0:3] = f_tool
        data.xfrc_applied[_PLATFORM, 3:6] = cross(rot @ self.rtool, f_tool)
        return f_tool


def _references(task, t: float) -> tuple:
    """The task's x and z references at ``t``: position, velocity, acceleration (6 axes)."""
    xd, vd, ad = np.zeros(6), np.zeros(6), np.zeros(6)
    for a, ref in ((0, task.x), (2, task.z)):
        xd[a], vd[a], ad[a] = (float(np.asarray(s).ravel()[0]) for s in ref.sample(t))
    return xd, vd, ad


def _task_state(pose, v: np.ndarray, w: np.ndarray, rt: np.ndarray, base_z: float) -> tuple:
    """The controller's measurements: the tip's pose in W (position, rotation vector) and
    its twist, from the platform's pose and twist (``rt`` the tool offset in W)."""
    rotvec = Rotation.from_quat(pose.quaternion).as_rotvec()
    x = np.concatenate([np.array([0.0, 0.0, base_z]) + pose.position + rt, rotvec])
    vt = np.concatenate([v + cross(w, rt), w])
    return x, vt


class _InnerLoop:
    """The RCID's model-based inner loop at one tick: the platform acceleration wanted for
    the tip's ``acc_ref``, through the reference filter, then the leg forces of
    ``J^T f = M a + h - Q_g - W + J^T c l'`` (the project's M, h, gravity and J at the true
    state), limited and quantised by the device's DAC."""

    def __init__(self, params, dev: RCID, inner_dt: float):
        il, self.act = params.inner_loop, params.actuators
        self.params, self.dev = params, dev
        self.rf = 1.0 - math.exp(-il.reference_filter * inner_dt)
        self.dac = 2.0 * self.act.force_max / 2**self.act.dac_bits
        self.afilt = np.zeros(6)

    def command(self, acc_ref, pose, v, w, rt, fe) -> np.ndarray:
        """The leg forces [N] for the controller's ``acc_ref`` at the platform's state and
        the F/T reading ``fe``."""
        act = self.act
        ades = np.concatenate([acc_ref[0:3] - cross(acc_ref[3:6], rt)
                               - cross(w, cross(w, rt)), acc_ref[3:6]])  # fmt: skip
        self.afilt += self.rf * (ades - self.afilt)
        mass, bias, grav, jac, ldot = self.dev.terms(pose, v, w)
        wrench = np.concatenate([-fe[0:3], -cross(rt, fe[0:3])])
        q = mass @ self.afilt + bias - grav - wrench + jac.T @ (self.params.mass.leg_damping * ldot)
        f = np.clip(np.linalg.solve(jac.T, q), -act.force_max, act.force_max)
        return np.round(f / self.dac) * self.dac

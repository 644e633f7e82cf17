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
    geo = params.geometry
    rtool = geo.tool_offset()
    model = mjcf.build_model(params, options)
    data = mujoco.MjData(model)
    ctrl = run.law.build(run.rates.controller_dt, run.free, run.contact,
                         run.law.law.task_options)  # fmt: skip
    if ctrl.setpoint:
        raise ParameterError(f"controller {run.law.name} tracks fd as a desired force; "
                             "simulate_rcid_on_mujoco runs the laws that take fd as a limit")
    tip_home = geo.home_position() + rtool
    base_z = run.task.z.values[0] - tip_home[2]  # B in W: the tip at home on the reference
    ke = run.surface.stiffness
    surface_b = run.surface.z0 - base_z  # the flat surface's height in B [m]
    il, act = params.inner_loop, params.actuators
    rf = 1.0 - math.exp(-il.reference_filter * run.rates.inner_dt)
    dac = 2.0 * act.force_max / 2**act.dac_bits
    _, _, grav, jac, _ = dev.terms(dev.home, np.zeros(3), np.zeros(3))
    mjcf.set_state(model, data, params, dev.home.position, wxyz(dev.home),
                   np.zeros(3), np.zeros(3))  # fmt: skip
    mjcf.set_leg_force(model, data, np.linalg.solve(jac.T, -grav))
    n_tick = int(round(duration / run.rates.inner_dt))
    m_sub = int(round(run.rates.inner_dt / options.timestep))
    m_ctrl = run.rates.inner_per_controller
    fd = np.array([run.task.fd_tangential] * 2 + [run.task.fd.values[0]]
                  + [run.task.fd_torque] * 3)  # fmt: skip
    xd, vd, ad = np.zeros(6), np.zeros(6), np.zeros(6)
    afilt = np.zeros(6)
    acc_ref = np.zeros(6)
    body = 1  # the platform
    times, force = np.empty(n_tick), np.empty(n_tick)

    def contact():
        rot = data.xmat[body].reshape(3, 3)
        tip = data.qpos[0:3] + rot @ rtool
        f_tool = np.array([0.0, 0.0, -ke * max(tip[2] - surface_b, 0.0)])
        data.xfrc_applied[body, 0:3] = f_tool
        data.xfrc_applied[body, 3:6] = cross(rot @ rtool, f_tool)
        return f_tool

    for k in range(n_tick):
        t = k * run.rates.inner_dt
        mujoco.mj_forward(model, data)
        f_tool = contact()
        rot = data.xmat[body].reshape(3, 3).copy()
        pose = platform_pose(data.qpos[0:3].copy(), data.qpos[3:7])  # MuJoCo: w x y z
        v = data.qvel[0:3].copy()
        w = rot @ data.qvel[3:6]
        rt = rot @ rtool
        fe = np.concatenate([-f_tool, np.zeros(3)])  # the F/T reading: -(force on the tool)
        times[k], force[k] = t, fe[2]
        if k % m_ctrl == 0:
            for a, ref in ((0, run.task.x), (2, run.task.z)):
                xd[a], vd[a], ad[a] = (float(np.asarray(s).ravel()[0]) for s in ref.sample(t))
            rotvec = Rotation.from_quat(pose.quaternion).as_rotvec()
            x = np.concatenate([np.array([0.0, 0.0, base_z]) + pose.position + rt, rotvec])
            vt = np.concatenate([v + cross(w, rt), w])
            acc_ref = ctrl.step(x, vt, fe, xd, vd, ad, fd).acc_ref.copy()
        # inner loop: the platform acceleration wanted, then J^T f = M a + h - Q_g - W + J^T c l'
        ades = np.concatenate([acc_ref[0:3] - cross(acc_ref[3:6], rt)
                               - cross(w, cross(w, rt)), acc_ref[3:6]])  # fmt: skip
        afilt += rf * (ades - afilt)
        mass, bias, grav, jac, ldot = dev.terms(pose, v, w)
        wrench = np.concatenate([-fe[0:3], -cross(rt, fe[0:3])])
        q = mass @ afilt + bias - grav - wrench + jac.T @ (params.mass.leg_damping * ldot)
        f = np.clip(np.linalg.solve(jac.T, q), -act.force_max, act.force_max)
        data.ctrl[:] = np.round(f / dac) * dac
        for _ in range(m_sub):  # the contact force at each step's own state
            mujoco.mj_step1(model, data)
            contact()
            mujoco.mj_step2(model, data)
    return times, force

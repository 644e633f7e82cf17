"""How closely MuJoCo reproduces the project's RCID dynamics, and what sets the gap (a
measurement script, not a test; needs the optional ``mujoco`` package).

Run from the checkout's root: ``python benchmarks/rcid_mujoco_accuracy.py [--quick]``;
prints one JSON object:

* ``instant``: the relative error of the platform's twist rate, MuJoCo's ``mj_forward``
  against :meth:`RCID.acceleration`, worst over 20 random states (poses within the stroke,
  leg forces up to 50 N) at three speeds (0; 0.1 m/s and 1 rad/s; 1 m/s and 10 rad/s),
  for several closure impedances (solimp dmin = dmax), time constants (solref) and time
  steps; and the same from MuJoCo's own terms solved with hard closures (``kkt``), with
  and without the closures' velocity term ``G' qdot`` (``kkt_no_gdot``;
  :func:`forceimpedance.plants.rcid.mjcf.rigid_acceleration`);
* ``trajectory``: 50 ms of free motion from 5 random states (gravity-compensating leg
  forces plus up to 5 N), per integrator, time step and softness: the largest closure
  violation [m], the worst relative acceleration error along MuJoCo's trajectory (the
  project's model evaluated at MuJoCo's platform state), and the platform's position
  difference at 50 ms [m] against the project's model integrated by DOP853 (rtol 1e-11);
* ``flat_force``: case 1's flat-part force with MuJoCo as the plant under the project's
  controller and inner loop (:func:`forceimpedance.sim.rcid_mujoco.simulate_rcid_on_mujoco`),
  relative to the project's own run, for 16- and 32-bit DACs and several MuJoCo options;
* ``mj_step_us``: median cost of one ``mj_step`` (RK4, 0.1 ms) [us].
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from forceimpedance.plants.rcid import mjcf
from forceimpedance.plants.rcid.device import RCID, Pose
from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.sim.rcid_mujoco import SHORT_CASE1, simulate_rcid_on_mujoco
from forceimpedance.studies import scenario

EQ = mujoco.mjtConstraint.mjCNSTR_EQUALITY


def random_state(dev, rng, speed):
    pose = Pose.from_rotvec(
        dev.home.position + rng.uniform(-1, 1, 3) * 8e-3, rng.uniform(-1, 1, 3) * 0.05
    )
    return pose, speed * rng.uniform(-1, 1, 3) * 0.1, speed * rng.uniform(-1, 1, 3)


def rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def instant(dev, options, n, speeds, kkt=False):
    model = mjcf.build_model(dev.params, options)
    data = mujoco.MjData(model)
    out = {}
    for speed in speeds:
        rng = np.random.default_rng(1)
        worst = {"mujoco": 0.0, "kkt": 0.0, "kkt_no_gdot": 0.0}
        for _ in range(n):
            pose, v, w = random_state(dev, rng, speed)
            f = rng.uniform(-1, 1, 6) * 50.0
            mjcf.set_state(model, data, dev.params, pose.position, pose.quaternion, v, w)
            mjcf.set_leg_force(model, data, f)
            mujoco.mj_forward(model, data)
            ours = dev.acceleration(pose, v, w, leg_force=f)
            worst["mujoco"] = max(worst["mujoco"], rel(mjcf.platform_acceleration(data), ours))
            if kkt:
                worst["kkt"] = max(worst["kkt"], rel(mjcf.rigid_acceleration(model, data), ours))
                worst["kkt_no_gdot"] = max(
                    worst["kkt_no_gdot"], rel(mjcf.rigid_acceleration(model, data, False), ours)
                )
        out[f"speed_{speed:g}"] = worst if kkt else worst["mujoco"]
    return out


def project_trajectory(dev, pose, v, w, f, duration):
    def rhs(_, y):
        q = y[3:7] / np.linalg.norm(y[3:7])
        acc = dev.acceleration(Pose(y[0:3], q), y[7:10], y[10:13], leg_force=f)
        wx, wy, wz = y[10:13]
        qd = 0.5 * np.array(
            [
                -wx * q[1] - wy * q[2] - wz * q[3],
                wx * q[0] + wy * q[3] - wz * q[2],
                -wx * q[3] + wy * q[0] + wz * q[1],
                wx * q[2] - wy * q[1] + wz * q[0],
            ]
        )
        return np.concatenate([y[7:10], qd, acc])

    y0 = np.concatenate([pose.position, pose.quaternion, v, w])
    sol = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=1e-11, atol=1e-13)
    return sol.y[0:3, -1]


def trajectory(dev, options, n, duration=0.05):
    model = mjcf.build_model(dev.params, options)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)
    worst = {"closure_m": 0.0, "acc_rel": 0.0, "end_position_m": 0.0}
    for _ in range(n):
        pose, v, w = random_state(dev, rng, 1.0)
        _, _, grav, jac, _ = dev.terms(pose, v, w)
        f = np.linalg.solve(jac.T, -grav) + rng.uniform(-1, 1, 6) * 5.0
        mjcf.set_state(model, data, dev.params, pose.position, pose.quaternion, v, w)
        mjcf.set_leg_force(model, data, f)
        for _ in range(int(round(duration / options.timestep))):
            mujoco.mj_step(model, data)
            mujoco.mj_forward(model, data)  # qacc at the new state
            rot = data.xmat[1].reshape(3, 3)
            p = Pose(data.qpos[0:3].copy(), data.qpos[3:7].copy())
            ours = dev.acceleration(p, data.qvel[0:3], rot @ data.qvel[3:6], leg_force=f)
            worst["acc_rel"] = max(worst["acc_rel"], rel(mjcf.platform_acceleration(data), ours))
            rows = data.efc_type[: data.nefc] == EQ
            worst["closure_m"] = max(
                worst["closure_m"], float(np.abs(data.efc_pos[: data.nefc][rows]).max())
            )
        end = project_trajectory(dev, pose, v, w, f, duration)
        worst["end_position_m"] = max(
            worst["end_position_m"], float(np.linalg.norm(data.qpos[0:3] - end))
        )
    return worst


def flat_force(option_sets):
    out = {}
    for bits in (32, 16):
        run = (
            scenario.load("case1")
            .with_overrides([*SHORT_CASE1, f"actuators.dac_bits={bits}"])
            .build()
        )
        res = simulate_rcid(run)
        ours = float(res.signals["fe_z"][res.signals["t"] >= 1.2].mean())
        row = {"project_N": ours}
        for name, o in option_sets.items():
            times, force = simulate_rcid_on_mujoco(run, o)
            row[name] = float(force[times >= 1.2].mean() / ours - 1.0)
        out[f"dac_{bits}bit"] = row
    return out


def step_cost(dev, repeats=2000):
    model = mjcf.build_model(dev.params, mjcf.MujocoOptions())
    data = mujoco.MjData(model)
    mjcf.set_state(model, data, dev.params, dev.home.position, dev.home.quaternion,
                   np.zeros(3), np.zeros(3))  # fmt: skip
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer states and option sets")
    args = ap.parse_args(argv)
    dev = RCID()
    n = 5 if args.quick else 20
    speeds = (0.0, 1.0, 10.0)
    opt = mjcf.MujocoOptions
    report = {"mujoco": mujoco.__version__, "instant": {}, "trajectory": {}}
    report["instant"]["default"] = instant(dev, opt(), n, speeds, kkt=True)
    for d in (0.9, 0.99, 0.999, 0.9999):
        soft = opt(solimp=(d, d, 1e-3, 0.5, 2.0))
        report["instant"][f"dmax_{d:g}"] = instant(dev, soft, n, speeds)
    report["instant"]["mujoco_default_softness"] = instant(
        dev, opt(solref=(0.02, 1.0), solimp=(0.9, 0.95, 1e-3, 0.5, 2.0)), n, speeds
    )
    for tc in (2e-4, 2e-3, 2e-2):
        report["instant"][f"timeconst_{tc:g}"] = instant(dev, opt(solref=(tc, 1.0)), n, speeds)
    for dt in (1e-5, 1e-3):
        report["instant"][f"timestep_{dt:g}"] = instant(
            dev, opt(timestep=dt, solref=(2 * dt, 1.0)), n, speeds
        )
    ia = (1e-10, 1e-8, 1e-6)
    for a in ia:
        report["instant"][f"axial_inertia_{a:g}"] = instant(
            dev, opt(axial_inertia=a), n, speeds, kkt=True
        )
    nt = 2 if args.quick else 5
    integrators = (
        ("RK4", "implicitfast") if args.quick else ("Euler", "implicitfast", "implicit", "RK4")
    )
    for integ in integrators:
        for dt in (1e-4, 1e-3):
            softness = (
                ("stiff", (2 * dt, 1.0), (0.9999, 0.9999, 1e-3, 0.5, 2.0)),
                ("mujoco_default", (0.02, 1.0), (0.9, 0.95, 1e-3, 0.5, 2.0)),
            )
            for soft, sr, si in softness:
                o = opt(integrator=integ, timestep=dt, solref=sr, solimp=si)
                report["trajectory"][f"{integ}_{dt:g}_{soft}"] = trajectory(dev, o, nt)
    option_sets = {
        "implicitfast_0.25ms": opt(integrator="implicitfast", timestep=2.5e-4, solref=(5e-4, 1.0)),
        "implicitfast_0.1ms": opt(integrator="implicitfast", timestep=1e-4),
        "Euler_0.1ms": opt(integrator="Euler", timestep=1e-4),
        "implicitfast_0.5ms": opt(integrator="implicitfast", timestep=5e-4, solref=(1e-3, 1.0)),
        "implicitfast_0.25ms_mujoco_default_softness": opt(
            integrator="implicitfast",
            timestep=2.5e-4,
            solref=(0.02, 1.0),
            solimp=(0.9, 0.95, 1e-3, 0.5, 2.0),
        ),  # fmt: skip
    }
    if args.quick:
        option_sets = dict(list(option_sets.items())[:1])
    report["flat_force"] = flat_force(option_sets)
    report["mj_step_us"] = step_cost(dev)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()

"""The arm's optimised loop (forceimpedance.sim.arm._loop: MuJoCo's arrays read in place,
preallocated buffers, a Cholesky solve for the operational-space inertia, recording in
preallocated rows) against a straightforward reference written here: every tick's formulas
as the module docstring states them, with fresh arrays, numpy's explicit inverse for
``Lambda``, M^-1 J^T from the full mass matrix, a plain F/T preprocessing and inverse
kinematics. Both run from identical setups (same scenario and seed: the same model,
identification and noise)."""

import math

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("dm_control.third_party", reason="dm_control ships the Jaco model")

from scipy.spatial.transform import Rotation  # noqa: E402

from forceimpedance.kernels.controller import F_ACT_SAT, F_STALE  # noqa: E402
from forceimpedance.kernels.faults import (  # noqa: E402
    INJ_FORCE_DROPOUT,
    INJ_FORCE_INF,
    INJ_FORCE_NAN,
)
from forceimpedance.plants.arm import model as am  # noqa: E402
from forceimpedance.sim import arm as sa  # noqa: E402
from forceimpedance.spatial import orientation_error, wrench_adjoint  # noqa: E402
from forceimpedance.studies.scenario import load  # noqa: E402

R = am.R_BASE_TASK
# the compared signals: true contact force, tip pose, the F/T wrench the controller read,
# its acceleration reference and compliant position, joint angles and torques
SIGNALS = ("fe_x", "fe_y", "fe_z", "tip_x", "tip_y", "tip_z", "rot_x", "rot_y", "rot_z",
           *(f"fe_meas_{a}" for a in sa.AXES), *(f"acc_ref_{a}" for a in sa.AXES),
           *(f"x_ref_{a}" for a in sa.AXES), *(f"q_{i}" for i in range(6)),
           *(f"tau_{i}" for i in range(6)))  # fmt: skip


def ft_step(ft, state: list, reading, r_s):
    """The F/T preprocessing of forceimpedance.plants.arm.ft, plainly: the saturation bit,
    the force channels clipped to the range, minus the bias and the tool's weight w u
    (u the third row of R_base_sensor) and its moment c x (w u), a first-order low-pass
    (started at the first sample). ``state`` holds the filter's output."""
    from forceimpedance.kernels.controller import F_FORCE_SAT

    fr, pl = ft.force_range, ft.payload
    sat = F_FORCE_SAT if np.any(np.abs(reading[:3]) >= fr) else 0
    w = np.r_[np.clip(reading[:3], -fr, fr), reading[3:]]
    if pl is not None:
        g = pl.weight * r_s[2]
        w = w - pl.bias - np.r_[g, np.cross(pl.com, g)]
    state[0] = w if state[0] is None else state[0] + ft.alpha * (w - state[0])
    return state[0], sat


def ik(amod, data, position, rotation, q, iters):
    """Newton steps on the tcp's pose error, each limited to 0.3 rad, none once the error
    is below 1e-12 (as forceimpedance.plants.arm.model.inverse_kinematics); the Jacobian
    at the last pose evaluated."""
    mj = am._mujoco()
    q = q.copy()
    for _ in range(iters):
        data.qpos[:] = q
        mj.mj_kinematics(amod.model, data)
        mj.mj_comPos(amod.model, data)
        e = np.r_[position - data.site_xpos[amod.tcp],
                  -orientation_error(data.site_xmat[amod.tcp].reshape(3, 3), rotation)]
        jac = am.tcp_jacobian(amod, data)
        if np.linalg.norm(e) < 1e-12:  # converged: no step
            break
        step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-10 * np.eye(6), e)
        norm = np.linalg.norm(step)
        q += step if norm < 0.3 else step * (0.3 / norm)
    return q, jac


def reference_loop(s) -> dict:
    """Every tick of ``s`` (a ``_Setup``) the plain way; the SIGNALS per tick."""
    mj = am._mujoco()
    run, amod, data, ctrl, ft = s.run, s.amod, s.data, s.ctrl, s.ft
    m, arm, dt = amod.model, run.arm, run.rates.inner_dt
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    limited = m.actuator_ctrllimited.astype(bool)
    wn, zeta = arm.servo_bandwidth, arm.servo_damping
    kp, kd, ki = wn * wn, 2.0 * zeta * wn, arm.servo_integral * wn**3
    q_cmd, qd_cmd, e_int = s.q0.copy(), np.zeros(6), np.zeros(6)
    d_ik = mj.MjData(m)
    last = np.array(data.sensordata[:6]) + s.bias
    x, v, fe_t, fe_b = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    acc, sat, out = np.zeros(6), 0, ctrl.output
    filtered = [None]
    rows = []
    for k in range(s.n_inner):
        mj.mj_step1(m, data)
        p = data.site_xpos[amod.tcp].copy()
        r_tool = data.site_xmat[amod.tcp].reshape(3, 3).copy()
        jac = am.tcp_jacobian(amod, data)
        qd = data.qvel.copy()
        stale = F_STALE if s.inj[k] & INJ_FORCE_DROPOUT else 0
        if stale:
            reading = last
        else:
            reading = data.sensordata[:6] + s.bias + s.noise[k]
            if s.inj[k] & INJ_FORCE_NAN:
                reading = reading * np.nan
            elif s.inj[k] & INJ_FORCE_INF:
                reading = np.where(np.arange(6) == 2, np.inf, reading)
            last = reading
        r_s = data.site_xmat[amod.ft_site].reshape(3, 3)
        if np.all(np.isfinite(reading)):
            w_s, fsat = ft_step(ft, filtered, reading, r_s)
            fe_t = wrench_adjoint(R.T @ r_s, R.T @ (data.site_xpos[amod.ft_site] - p)) @ w_s
            fe_b = np.r_[R @ fe_t[:3], R @ fe_t[3:]]
        else:
            fe_t, fsat = np.full(6, np.nan), 0
        if k % s.m_ctrl == 0:
            i = k // s.m_ctrl
            tw = jac @ qd
            x = np.r_[R.T @ (p - amod.origin), orientation_error(R.T @ r_tool, np.eye(3))]
            v = np.r_[R.T @ tw[:3], R.T @ tw[3:]]
            ctrl.step(x, v, fe_t, s.xd[i], s.vd[i], s.ad[i], s.fd[i],
                      np.full(6, float(stale | fsat | sat)))  # fmt: skip
            acc = out.acc_ref.copy()
            if arm.interface == "position":
                p_ref = amod.origin + R @ out.x_ref[:3]
                r_ref = R @ Rotation.from_rotvec(out.x_ref[3:]).as_matrix()
                q_cmd, j_ik = ik(amod, d_ik, p_ref, r_ref, q_cmd, 2)
                qd_cmd = np.linalg.solve(j_ik, np.r_[R @ out.v_ref[:3], R @ out.v_ref[3:]])
        jdot = np.zeros((6, 6))
        mj.mj_jacDot(m, data, jdot[:3], jdot[3:], p, amod.tool_body)
        if arm.interface == "position":
            e = q_cmd - data.qpos
            e_int = e_int + e * dt
            servo = np.zeros(6)
            mj.mj_mulM(m, data, servo, kp * e + kd * (qd_cmd - qd) + ki * e_int)
            tau = servo + data.qfrc_bias
        else:
            mass = np.zeros((6, 6))
            mj.mj_fullM(m, data, mass)
            lam = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
            a_b = np.r_[R @ acc[:3], R @ acc[3:]]
            tau = jac.T @ (lam @ (a_b - jdot @ qd) + fe_b) + data.qfrc_bias
        clipped = np.where(limited, np.clip(tau, lo, hi), tau)
        sat = F_ACT_SAT if np.any(clipped != tau) else 0
        data.ctrl[:] = clipped
        mj.mj_step2(m, data)
        for _ in range(s.m_plant - 1):
            mj.mj_step(m, data)
        f = np.zeros(3)
        for c in range(data.ncon):
            n = np.array(data.contact[c].frame[:3])
            f -= data.efc_force[data.contact[c].efc_address] * (n if n[2] > 0.0 else -n)
        tip = R.T @ (data.site_xpos[amod.tcp] - amod.origin)
        meas = fe_t if np.all(np.isfinite(fe_t)) else np.zeros(6)
        rows.append(np.r_[R.T @ f, tip, x[3:], meas, acc, out.x_ref, data.qpos, clipped])
    return dict(zip(SIGNALS, np.array(rows).T, strict=True))


def _press(interface: str, faults: tuple = ()):
    """arm_case1 as a press at x = 0: from 3 mm above at 0.2 s to 0.3 mm in at 0.9 s, held
    to 1.2 s (the impact and the cap's engagement, fd 40 N)."""
    sc = load("arm_case1").with_overrides([
        "duration=1.2", "task.x_times=[0.0]", "task.x=[0.0]", "task.x_rates=[0.0]",
        "task.z_times=[0.2, 0.9]", "task.z=[-0.003, 0.0003]", "task.fd=[40.0]",
        f"arm.interface={interface}",
    ])  # fmt: skip
    run = sc.build()
    if faults:
        import dataclasses

        run = dataclasses.replace(run, faults=faults)
    return run


# the largest difference allowed, relative to the signal's range over the run
# (tolerance: the position interface computes what the reference computes, in the same
# order: bit for bit. The torque interface solves Lambda (a - Jdot qdot) by MuJoCo's
# Cholesky factor of J M^-1 J^T (mju_cholFactor, mju_cholSolve) where the reference
# multiplies by numpy's explicit inverse, and takes M^-1 J^T from mj_solveM where the
# reference solves with the full M: each rounds at about 1e-16 relative, the closed loop
# does not amplify it (measured 2.6e-14 here, 5e-11 over the 41 s case 1 with its hump).
# A changed formula (a sign, a missing term, a frame, a tick's order) moves the signals
# by far more than 1e-10 of their ranges.)
TOLERANCE = {"position": 0.0, "torque": 1e-10}


@pytest.mark.parametrize("interface", ["torque", "position"])
def test_optimised_loop_is_the_reference_loop(interface):
    """Every compared signal of the optimised loop equals the reference's (TOLERANCE) over
    an impact, 0.3 s of pressing, a 4 ms F/T dropout and a NaN reading; in contact."""
    from forceimpedance.sim.faults import Fault

    faults = (Fault("force_dropout", start=1.0, stop=1.004),
              Fault("force_nan", start=1.1, stop=1.102))  # fmt: skip
    run = _press(interface, faults)
    with am.mujoco_messages():
        fast, _, _ = sa._loop(sa._prepare(run, None), 1)
        ref = reference_loop(sa._prepare(run, None))
    assert ref["fe_z"].max() > 20.0  # pressed: the contact force is in the comparison
    for name in SIGNALS:
        got = fast[:, sa.COL[name]]
        span = float(np.ptp(ref[name]))
        err = float(np.max(np.abs(got - ref[name])))
        assert err <= TOLERANCE[interface] * span, f"{name}: {err:.3g} off, range {span:.3g}"
    assert math.isfinite(float(fast.sum()))

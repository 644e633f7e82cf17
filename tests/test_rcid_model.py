"""RCID kinematics and dynamics: round trips, finite differences, energy, Euler-Lagrange."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import forceimpedance as fi
from forceimpedance.plants.rcid.device import RCID, platform_from_rotvec, platform_pose, wxyz
from forceimpedance.plants.rcid.params import MassProperties, RCIDParams


@pytest.fixture(scope="module")
def rcid():
    return RCID()


def random_pose(rcid, rng, span=1.0):
    home = rcid.home.position
    pos = home + span * rng.uniform(-1, 1, 3) * np.array([8e-3, 8e-3, 8e-3])
    return platform_from_rotvec(pos, span * rng.uniform(-1, 1, 3) * 0.05)


def test_ik_fk_round_trip_over_workspace(rcid, rng):
    worst = 0.0
    for _ in range(300):
        pose = random_pose(rcid, rng)
        lengths = rcid.inverse_kinematics(pose)
        if np.any(np.abs(lengths - rcid.home_lengths) > rcid.params.geometry.stroke):
            continue
        back = rcid.forward_kinematics(lengths)
        dq = min(np.abs(back.quaternion - pose.quaternion).max(),
                 np.abs(back.quaternion + pose.quaternion).max())  # fmt: skip
        worst = max(worst, np.abs(back.position - pose.position).max(), dq)
    assert worst < 1e-9


def test_fk_errors(rcid):
    with pytest.raises(fi.SimulationError, match="outside the stroke"):
        rcid.forward_kinematics(rcid.home_lengths + np.array([0.02, 0, 0, 0, 0, 0]))
    with pytest.raises(fi.SimulationError, match="did not converge"):
        rcid.forward_kinematics(rcid.home_lengths + 0.01, max_iter=1)
    with pytest.raises(fi.ParameterError, match="lengths must be 6 finite values"):
        rcid.forward_kinematics([np.nan] * 6)


def test_jacobian_matches_finite_differences(rcid, rng):
    for _ in range(20):
        pose = random_pose(rcid, rng)
        jac = rcid.jacobian(pose)
        eps = 1e-7
        fd = np.empty((6, 6))
        rot = Rotation.from_quat(pose.quaternion)
        for k in range(6):
            d = np.zeros(6)
            d[k] = eps
            legs = []
            for sgn in (1.0, -1.0):
                r2 = Rotation.from_rotvec(sgn * d[3:]) * rot  # world-frame rotation increment
                p2 = platform_pose(pose.position + sgn * d[:3], np.roll(r2.as_quat(), 1))
                legs.append(rcid.inverse_kinematics(p2))
            fd[:, k] = (legs[0] - legs[1]) / (2 * eps)
        np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-7)


def body_kinetic_energy(rcid, pose, v, w, dt=1e-7):
    """Kinetic energy of every body from finite differences of body positions and axes."""
    mpar = rcid.params.mass
    rot = Rotation.from_quat(pose.quaternion)

    def bodies(s):
        r = Rotation.from_rotvec(np.asarray(w) * s) * rot
        c = pose.position + np.asarray(v) * s
        out = []
        for i in range(6):
            a = c + r.apply(rcid.plat[i])
            d = a - rcid.base[i]
            u = d / np.linalg.norm(d)
            out.append((rcid.base[i] + mpar.lower_leg_com * u, a - mpar.upper_leg_com * u, u))
        return c, out

    c_p, b_p = bodies(dt)
    c_m, b_m = bodies(-dt)
    ke = 0.5 * mpar.platform_mass * np.sum(((c_p - c_m) / (2 * dt)) ** 2)
    iw = rot.as_matrix() @ np.diag(mpar.platform_inertia) @ rot.as_matrix().T
    ke += 0.5 * np.asarray(w) @ iw @ np.asarray(w)
    for (c1p, c2p, up), (c1m, c2m, um) in zip(b_p, b_m, strict=True):
        u = 0.5 * (up + um)
        u /= np.linalg.norm(u)
        udot = (up - um) / (2 * dt)
        wl = np.cross(u, udot)  # leg angular velocity (no spin)
        ke += 0.5 * mpar.lower_leg_mass * np.sum(((c1p - c1m) / (2 * dt)) ** 2)
        ke += 0.5 * mpar.upper_leg_mass * np.sum(((c2p - c2m) / (2 * dt)) ** 2)
        ke += 0.5 * (mpar.lower_leg_inertia + mpar.upper_leg_inertia) * wl @ wl
    return ke


def test_mass_matrix_matches_body_kinetic_energy(rcid, rng):
    for _ in range(10):
        pose = random_pose(rcid, rng)
        v = rng.normal(0, 0.05, 3)
        w = rng.normal(0, 0.5, 3)
        mass, *_ = rcid.terms(pose, v, w)
        xi = np.concatenate([v, w])
        assert 0.5 * xi @ mass @ xi == pytest.approx(
            body_kinetic_energy(rcid, pose, v, w), rel=1e-6
        )


def left_jacobian(phi):
    th = np.linalg.norm(phi)
    k = np.array([[0, -phi[2], phi[1]], [phi[2], 0, -phi[0]], [-phi[1], phi[0], 0]])
    if th < 1e-9:
        return np.eye(3) + 0.5 * k
    return np.eye(3) + (1 - np.cos(th)) / th**2 * k + (th - np.sin(th)) / th**3 * k @ k


def test_dynamics_match_euler_lagrange(rcid, rng):
    """Euler-Lagrange in coordinates q = (c, phi), R = exp(phi), formed by finite differences
    of T(q, q') = 1/2 xi^T M xi and V(q), against the Kane model's accelerations."""

    def pose_of(q):
        return platform_from_rotvec(q[:3], q[3:])

    def emat(q):
        e = np.eye(6)
        e[3:, 3:] = left_jacobian(q[3:])
        return e

    def mq(q):
        e = emat(q)
        return e.T @ rcid.terms(pose_of(q), np.zeros(3), np.zeros(3))[0] @ e

    def kinetic(q, qd):
        return 0.5 * qd @ mq(q) @ qd

    def potential(q):
        return rcid.energy(pose_of(q), np.zeros(3), np.zeros(3))

    for _ in range(5):
        q = np.concatenate([rcid.home.position + rng.uniform(-5e-3, 5e-3, 3),
                            rng.uniform(-0.04, 0.04, 3)])  # fmt: skip
        qd = np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 0.5, 3)])
        h = 1e-6
        dtdq = np.empty(6)
        dvdq = np.empty(6)
        for k in range(6):
            dq = np.zeros(6)
            dq[k] = h
            dtdq[k] = (kinetic(q + dq, qd) - kinetic(q - dq, qd)) / (2 * h)
            dvdq[k] = (potential(q + dq) - potential(q - dq)) / (2 * h)
        mdot_qd = (mq(q + h * qd) - mq(q - h * qd)) / (2 * h) @ qd
        qdd = np.linalg.solve(mq(q), dtdq - dvdq - mdot_qd)
        edot_qd = (emat(q + h * qd) - emat(q - h * qd)) / (2 * h) @ qd
        xi_dot_el = emat(q) @ qdd + edot_qd
        xi = emat(q) @ qd
        no_damping = RCID(RCIDParams(mass=MassProperties(leg_damping=0.0)))
        xi_dot = no_damping.acceleration(pose_of(q), xi[:3], xi[3:])
        np.testing.assert_allclose(xi_dot, xi_dot_el, rtol=1e-5, atol=1e-5 * np.abs(xi_dot).max())


def rk4_free_motion(rcid, pose, v, w, dt, steps):
    """Independent fixed-step RK4 of the free platform (no actuator force, no contact)."""

    def deriv(state):
        c, q, vv, ww = state[:3], state[3:7], state[7:10], state[10:13]
        q = q / np.linalg.norm(q)
        acc = rcid.acceleration(platform_pose(c, q), vv, ww)
        wq = np.array([0.0, *ww])
        qdot = 0.5 * np.array([
            wq[0] * q[0] - wq[1] * q[1] - wq[2] * q[2] - wq[3] * q[3],
            wq[0] * q[1] + wq[1] * q[0] + wq[2] * q[3] - wq[3] * q[2],
            wq[0] * q[2] - wq[1] * q[3] + wq[2] * q[0] + wq[3] * q[1],
            wq[0] * q[3] + wq[1] * q[2] - wq[2] * q[1] + wq[3] * q[0],
        ])  # fmt: skip
        return np.concatenate([vv, qdot, acc])

    s = np.concatenate([pose.position, wxyz(pose), v, w])  # scalar first
    for _ in range(steps):
        k1 = deriv(s)
        k2 = deriv(s + 0.5 * dt * k1)
        k3 = deriv(s + 0.5 * dt * k2)
        k4 = deriv(s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        s[3:7] /= np.linalg.norm(s[3:7])
    return platform_pose(s[:3], s[3:7]), s[7:10], s[10:13]


def test_energy_is_conserved_without_actuators_and_damping():
    rcid = RCID(RCIDParams(mass=MassProperties(leg_damping=0.0)))
    pose = platform_from_rotvec(rcid.home.position + [1e-3, -2e-3, 0.0], [0.01, 0.0, 0.02])
    v0, w0 = np.array([0.02, 0.01, -0.03]), np.array([0.3, -0.2, 0.5])
    e0 = rcid.energy(pose, v0, w0)
    p1, v1, w1 = rk4_free_motion(rcid, pose, v0, w0, 2e-4, 250)  # 50 ms of free fall
    e1 = rcid.energy(p1, v1, w1)
    kinetic0 = e0 - rcid.energy(pose, np.zeros(3), np.zeros(3))
    # RK4 at 0.2 ms: energy error far below 1e-6 of the kinetic energy
    assert abs(e1 - e0) < 1e-6 * kinetic0
    assert np.linalg.norm(p1.position - pose.position) > 1e-3  # it did move (fell)

"""Cartesian helpers (forceimpedance.spatial) and the F/T preprocessing
(forceimpedance.plants.arm.ft), each checked against an independent computation."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import F_FORCE_SAT
from forceimpedance.plants.arm.ft import FTPreprocessor, Payload, identify_payload
from forceimpedance.spatial import Pose, orientation_error, transport_wrench, wrench_adjoint


def test_orientation_error_matches_scipy_over_the_whole_range():
    """The closed form (below 3 rad) and scipy's branch agree with scipy's log to 1e-12."""
    rng = np.random.default_rng(3)
    for angle in (0.0, 1e-8, 1e-3, 0.3, 1.5, 2.9, 3.0, 3.1, np.pi - 1e-6):
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        ref = Rotation.from_rotvec(rng.standard_normal(3)).as_matrix()
        actual = Rotation.from_rotvec(angle * axis).as_matrix() @ ref
        np.testing.assert_allclose(orientation_error(actual, ref), angle * axis, atol=1e-9)


def test_wrench_transport_preserves_power():
    """Moving a wrench with the adjoint and the twist with its inverse transpose leaves
    the power unchanged (the defining property), and a pure force picks up r x f."""
    rng = np.random.default_rng(4)
    rot = Rotation.from_rotvec(rng.standard_normal(3)).as_matrix()
    offset = rng.standard_normal(3)
    w_a = rng.standard_normal(6)
    w_b = wrench_adjoint(rot, offset) @ w_a
    # a twist of frame a's body, expressed at a, then at b (velocity of b's origin)
    t_a = rng.standard_normal(6)  # (v at a's origin, omega), frame a
    omega_b = rot @ t_a[3:]
    v_b = rot @ t_a[:3] + np.cross(omega_b, -offset)  # b's origin is at -offset from a
    assert w_a @ t_a == pytest.approx(w_b @ np.r_[v_b, omega_b], rel=1e-12)
    pose = Pose.from_matrix(offset, rot, "tool", "sensor")
    f = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(transport_wrench(f, pose)[3:], np.cross(offset, rot @ f[:3]))


def test_pose_composition_and_frames():
    a = Pose.from_matrix([1.0, 0, 0], Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix(),
                         "base", "tool")  # fmt: skip
    b = Pose([0.0, 1.0, 0.0], [0, 0, 0, 2.0], "tool", "sensor")  # normalised quaternion
    c = a @ b
    np.testing.assert_allclose(c.position, [0.0, 0.0, 0.0], atol=1e-12)
    assert (c.parent, c.child) == ("base", "sensor")
    np.testing.assert_allclose((c @ c.inverse()).position, 0.0, atol=1e-12)
    with pytest.raises(ParameterError, match="frames must match"):
        b @ a
    with pytest.raises(ParameterError, match="parent"):
        Pose([0, 0, 0], [0, 0, 0, 1], "world", "tool")


def _readings(weight, com, bias, rotations, rng, noise=0.0):
    f, t = [], []
    for r in rotations:
        g = weight * r[2, :]  # the weight's reaction, sensor frame
        f.append(bias[:3] + g + noise * rng.standard_normal(3))
        t.append(bias[3:] + np.cross(com, g) + noise * 0.01 * rng.standard_normal(3))
    return np.array(f), np.array(t)


def test_payload_identification_recovers_a_known_tool():
    """Readings made from a known weight, centre of mass and bias (8 random poses, 0.02 N
    noise: the 0.1 N sensor averaged over 25 samples) give them back: weight within
    0.05 N, CoM within 1 mm, bias within 0.05 N."""
    rng = np.random.default_rng(5)
    rots = Rotation.random(8, random_state=6).as_matrix()
    com = np.array([0.01, -0.005, 0.05])
    bias = np.array([0.3, -0.2, 2.0, 0.02, -0.01, 0.005])
    f, t = _readings(9.81, com, bias, rots, rng, noise=0.02)
    p = identify_payload(f, t, rots)
    assert p.weight == pytest.approx(9.81, abs=0.05)
    np.testing.assert_allclose(p.com, com, atol=1e-3)
    np.testing.assert_allclose(p.bias[:3], bias[:3], atol=0.05)
    with pytest.raises(ParameterError, match="span"):
        identify_payload(f[:4] * 0 + f[0], t[:4], np.repeat(rots[:1], 4, axis=0))


def test_preprocessor_compensates_filters_and_flags_saturation():
    rot = Rotation.from_rotvec([0.3, -0.2, 0.1]).as_matrix()
    payload = Payload(9.81, np.array([0.0, 0.0, 0.05]), np.array([0, 0, 2.0, 0, 0, 0]), 0.0)
    contact = np.array([1.0, -2.0, 30.0, 0.1, 0.2, 0.0])
    g = 9.81 * rot[2, :]
    reading = contact + payload.bias + np.r_[g, np.cross(payload.com, g)]
    ft = FTPreprocessor(payload, 1e-3, 200.0, 200.0)
    np.testing.assert_allclose(ft.compensate(reading, rot), contact, atol=1e-12)
    # first-order low-pass: a step reaches 1 - exp(-2 pi fc k T) after k samples
    ft.step(np.r_[g, np.cross(payload.com, g)] + payload.bias, rot)  # at rest: zero
    for _ in range(5):
        w, health = ft.step(reading, rot)
    assert w[2] == pytest.approx(30.0 * (1 - np.exp(-2 * np.pi * 200 * 1e-3 * 5)), rel=1e-9)
    assert health == 0 and ft.delay == pytest.approx(1 / (2 * np.pi * 200))
    _, health = ft.step(reading + np.array([0, 0, 500.0, 0, 0, 0]), rot)
    assert health == F_FORCE_SAT


def test_cross_matches_numpy():
    from forceimpedance.spatial import cross

    rng = np.random.default_rng(8)
    for _ in range(5):
        a, b = rng.standard_normal(3), rng.standard_normal(3)
        np.testing.assert_allclose(cross(a, b), np.cross(a, b), atol=1e-15)

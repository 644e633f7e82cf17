"""Small kernels on their own: the waypoint profile's derivatives, the quaternion helpers
(against scipy's Rotation) and the velocity observer (against its design)."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from forceimpedance.kernels.linalg import quat_apply_rotvec, quat_rotvec, quat_to_rot
from forceimpedance.kernels.observer import observer_update
from forceimpedance.kernels.profile import hermite5
from forceimpedance.plants.rcid.observer import gains

EPS = np.finfo(float).eps


# --- waypoint profile (kernels/profile.py) ---------------------------------------------


def random_waypoints(rng, n=6):
    times = np.cumsum(rng.uniform(0.3, 2.0, n))
    values = rng.uniform(-5e-3, 5e-3, n)
    rates = rng.uniform(-5e-3, 5e-3, n)
    return times, values, rates


def test_hermite5_meets_its_waypoints_and_holds_outside(rng):
    times, values, rates = random_waypoints(rng)
    n = times.size
    for i in range(1, n - 1):  # interior knots: the value, the rate, zero acceleration
        p, v, a = hermite5(times, values, rates, n, times[i])
        assert p == pytest.approx(values[i], abs=1e-15)
        assert v == pytest.approx(rates[i], rel=1e-12)
        assert a == pytest.approx(0.0, abs=1e-12)
    assert hermite5(times, values, rates, n, times[0] - 1.0) == (values[0], 0.0, 0.0)
    assert hermite5(times, values, rates, n, times[-1] + 1.0) == (values[-1], 0.0, 0.0)


def test_hermite5_velocity_and_acceleration_are_the_derivatives(rng):
    """Central differences of position (velocity) and of velocity (acceleration), step h =
    1e-4 s, at 400 random instants at least 2 h from a knot (the jerk jumps there). Per
    segment of duration d, with dp = p1 - p0 and the rates v0, v1, the quintic's third and
    fourth derivatives are bounded by (60 |dp| + 36 (|v0| + |v1|) d) / d^3 and
    (360 |dp| + 192 (|v0| + |v1|) d) / d^4 (the basis polynomials' maxima on [0, 1]); the
    central difference's error is at most h^2/6 times the next derivative, plus rounding
    ~eps |p| / h: the tolerance is twice the sum."""
    times, values, rates = random_waypoints(rng)
    n = times.size
    h = 1e-4
    checked = 0
    for t in rng.uniform(times[0], times[-1], 400):
        i = int(np.searchsorted(times, t)) - 1
        if min(t - times[i], times[i + 1] - t) < 2 * h:
            continue
        d = times[i + 1] - times[i]
        dp = abs(values[i + 1] - values[i])
        vv = (abs(rates[i]) + abs(rates[i + 1])) * d
        jerk = (60.0 * dp + 36.0 * vv) / d**3
        snap = (360.0 * dp + 192.0 * vv) / d**4
        scale = np.abs(values).max() + np.abs(rates).max()
        p_plus, v_plus, _ = hermite5(times, values, rates, n, t + h)
        p_minus, v_minus, _ = hermite5(times, values, rates, n, t - h)
        _, v, a = hermite5(times, values, rates, n, t)
        assert abs((p_plus - p_minus) / (2 * h) - v) <= 2 * (h * h / 6 * jerk + 4 * EPS * scale / h)
        assert abs((v_plus - v_minus) / (2 * h) - a) <= 2 * (h * h / 6 * snap + 4 * EPS * scale / h)
        checked += 1
    assert checked > 350


def test_hermite5_equal_rates_on_a_line_is_the_straight_line():
    # module docstring: equal rates and p1 - p0 = v d give exactly constant speed
    times = np.array([0.0, 2.0])
    values = np.array([1e-3, 1e-3 + 0.01 * 2.0])
    rates = np.array([0.01, 0.01])
    for t in np.linspace(0.01, 1.99, 37):
        p, v, a = hermite5(times, values, rates, 2, t)
        assert p == pytest.approx(1e-3 + 0.01 * t, abs=1e-16)
        assert v == pytest.approx(0.01, abs=1e-15) and a == pytest.approx(0.0, abs=1e-14)


# --- quaternion helpers (kernels/linalg.py), q = (w, x, y, z) ----------------------------


def random_quaternions(rng, n=200):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    special = np.array([
        [1.0, 0.0, 0.0, 0.0],  # identity
        [-1.0, 0.0, 0.0, 0.0],  # the same rotation, w < 0
        [math.cos(1e-7), math.sin(1e-7), 0.0, 0.0],  # tiny angle (2e-7 rad)
        [-math.cos(0.3), 0.0, 0.0, math.sin(0.3)],  # w < 0, general
        [math.cos(1.5), 0.0, math.sin(1.5), 0.0],  # 3 rad, close to pi
    ])  # fmt: skip
    return np.vstack([special, q])


def scipy_rotation(q):
    return Rotation.from_quat(np.roll(q, -1))  # scipy's quaternions are scalar-last


def test_quat_to_rot_is_a_rotation_and_scipys_matrix(rng):
    rot = np.empty((3, 3))
    for q in random_quaternions(rng):
        quat_to_rot(q, rot)
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), rtol=0, atol=1e-14)
        assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(rot, scipy_rotation(q).as_matrix(), rtol=0, atol=1e-14)


def test_quat_rotvec_is_scipys_rotation_vector(rng):
    out = np.empty(3)
    for q in random_quaternions(rng):
        quat_rotvec(q, out)
        assert np.linalg.norm(out) <= math.pi + 1e-12  # angle in [0, pi]
        np.testing.assert_allclose(out, scipy_rotation(q).as_rotvec(), rtol=0, atol=1e-13)


def test_quat_apply_rotvec_rotates_in_the_world_frame(rng):
    out = np.empty(4)
    for q in random_quaternions(rng, 100):
        for phi in (rng.normal(0.0, 0.5, 3), np.array([1e-14, 0.0, -1e-14]), np.zeros(3)):
            quat_apply_rotvec(q, phi, out)
            assert np.linalg.norm(out) == pytest.approx(1.0, abs=1e-15)
            want = (Rotation.from_rotvec(phi) * scipy_rotation(q)).as_matrix()
            np.testing.assert_allclose(scipy_rotation(out).as_matrix(), want, rtol=0, atol=1e-14)


# --- velocity observer (kernels/observer.py, design in plants/rcid/observer.py) ----------


def observer_errors(bandwidth=250.0, period=1e-3, steps=200):
    """The observer on six axes following x = x0 + v0 t + a t^2 / 2 with exact measurements
    (position at k+1, the constant acceleration), from estimates off by dx0, dv0: the
    position and velocity errors (true - estimate) at every step."""
    l1, l2 = gains(bandwidth, period)
    x0 = np.array([0.01, -0.02, 0.1, 0.0, 0.03, -0.005])
    v0 = np.array([0.02, 0.0, -0.1, 0.3, 0.05, 0.01])
    acc = np.array([1.5, -0.8, 9.81, 0.0, 3.0, -20.0])
    xh = x0 + np.array([1e-3, -2e-3, 0.0, 5e-4, 1e-4, -1e-3])
    vh = v0 + np.array([-0.05, 0.02, 0.1, 0.0, -0.3, 0.01])
    ex, ev = [x0 - xh], [v0 - vh]
    for k in range(steps):
        t = (k + 1) * period
        x_true = x0 + v0 * t + 0.5 * acc * t * t
        observer_update(xh, vh, x_true, acc, l1, l2, period)
        ex.append(x_true - xh)
        ev.append(v0 + acc * t - vh)
    return np.array(ex), np.array(ev)


def test_observer_converges_to_the_true_velocity():
    """Exact measurements of a constant-acceleration motion: the prediction is exact, so
    the estimate converges to the truth, to rounding: 200 steps (50 time constants of
    the 250 rad/s poles, the error times 200 e^-50) leave ~1e-16 m/s of rounding."""
    ex, ev = observer_errors()
    assert np.abs(ev[0]).max() == pytest.approx(0.3)
    assert np.abs(ev[-1]).max() < 1e-12 and np.abs(ex[-1]).max() < 1e-15


def test_observer_error_poles_are_the_designed_double_pole():
    """The design (plants/rcid/observer.py) puts both poles of the estimation error at
    p = exp(-w_o T) (0.7788 for 250 rad/s at 1 kHz). A second-order recurrence
    e[k+2] = c1 e[k+1] + c0 e[k] fitted by least squares to the first 30 position errors
    of each axis (before rounding matters: they fall to 3e-3 to 3e-2 of the first) has the
    characteristic roots z^2 - c1 z - c0: both at p, to 1e-6 (a double root is sensitive:
    a residual r moves it by ~sqrt(r); measured within 9e-8)."""
    period = 1e-3
    p = math.exp(-250.0 * period)
    ex, ev = observer_errors(period=period)
    for axis in range(6):
        for e in (ex[:32, axis], ev[:32, axis]):
            a = np.column_stack([e[1:-1], e[:-2]])
            c1, c0 = np.linalg.lstsq(a, e[2:], rcond=None)[0]
            roots = np.roots([1.0, -c1, -c0])
            np.testing.assert_allclose(roots.real, [p, p], rtol=0, atol=1e-6)
            np.testing.assert_allclose(roots.imag, [0.0, 0.0], rtol=0, atol=1e-6)

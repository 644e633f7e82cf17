"""Minimum-jerk waypoint profiles as a compiled kernel, shared by Python and the simulators."""

from __future__ import annotations

from .._jit import kernel


@kernel
def minjerk(times, values, n, t):
    """Value, rate and second derivative at time t of the quintic (minimum-jerk) profile
    through the first n waypoints, at rest at each one and held outside them."""
    if t <= times[0]:
        return values[0], 0.0, 0.0
    if t >= times[n - 1]:
        return values[n - 1], 0.0, 0.0
    i = 0
    while t > times[i + 1]:
        i += 1
    d = times[i + 1] - times[i]
    s = (t - times[i]) / d
    h = values[i + 1] - values[i]
    s2 = s * s
    s3 = s2 * s
    pos = values[i] + h * (10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2)
    vel = h / d * (30.0 * s2 - 60.0 * s3 + 30.0 * s3 * s)
    acc = h / (d * d) * (60.0 * s - 180.0 * s2 + 120.0 * s3)
    return pos, vel, acc


@kernel
def minjerk_many(times, values, t, pos, vel, acc):
    """:func:`minjerk` at every entry of t (arrays written in place)."""
    n = times.shape[0]
    for k in range(t.shape[0]):
        p, v, a = minjerk(times, values, n, t[k])
        pos[k] = p
        vel[k] = v
        acc[k] = a

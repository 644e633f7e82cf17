"""Waypoint profiles as a compiled kernel, shared by Python and the simulators.

Between waypoints i and i+1 (duration d, s = (t - t_i)/d in [0, 1]) the profile is the
quintic Hermite curve with the given values and rates at both ends and zero second
derivative there:

    p = p_i H0 + p_i+1 H2 + d (v_i H1 + v_i+1 H3)
    H0 = 1 - 10 s^3 + 15 s^4 - 6 s^5     H2 = 10 s^3 - 15 s^4 + 6 s^5
    H1 = s - 6 s^3 + 8 s^4 - 3 s^5       H3 = -4 s^3 + 7 s^4 - 3 s^5

With zero rates this is the minimum-jerk rest-to-rest move; with equal rates and
``p_i+1 - p_i = v d`` it is exactly the straight line (constant speed).
"""

from __future__ import annotations

from forceimpedance.kernels.jit import kernel


@kernel
def hermite5(times, values, rates, n, t):
    """Value, rate and second derivative at t; held at the end values outside."""
    if t <= times[0]:
        return values[0], 0.0, 0.0
    if t >= times[n - 1]:
        return values[n - 1], 0.0, 0.0
    # binary search for the segment with times[i] < t <= times[i + 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t > times[mid]:
            lo = mid
        else:
            hi = mid
    i = lo
    d = times[i + 1] - times[i]
    s = (t - times[i]) / d
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    p0, p1 = values[i], values[i + 1]
    v0, v1 = rates[i] * d, rates[i + 1] * d
    h0 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5
    h1 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5
    h2 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5
    h3 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5
    dh0 = -30.0 * s2 + 60.0 * s3 - 30.0 * s4
    dh1 = 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4
    dh3 = -12.0 * s2 + 28.0 * s3 - 15.0 * s4
    ddh0 = -60.0 * s + 180.0 * s2 - 120.0 * s3
    ddh1 = -36.0 * s + 96.0 * s2 - 60.0 * s3
    ddh3 = -24.0 * s + 84.0 * s2 - 60.0 * s3
    pos = p0 * h0 + p1 * h2 + v0 * h1 + v1 * h3
    vel = ((p0 - p1) * dh0 + v0 * dh1 + v1 * dh3) / d  # dH2 = -dH0
    acc = ((p0 - p1) * ddh0 + v0 * ddh1 + v1 * ddh3) / (d * d)
    return pos, vel, acc


@kernel
def hermite5_many(times, values, rates, t, pos, vel, acc):
    """:func:`hermite5` at every entry of t (arrays written in place)."""
    n = times.shape[0]
    for k in range(t.shape[0]):
        p, v, a = hermite5(times, values, rates, n, t[k])
        pos[k] = p
        vel[k] = v
        acc[k] = a

"""Exact zero-order hold of the contact admittance (eq. 5), inside compiled code."""

from __future__ import annotations

from forceimpedance.kernels.jit import inline_kernel


@inline_kernel
def zoh_admittance(mf, bf, kf, t):
    """Exact zero-order-hold coefficients of ``mf xD'' + bf xD' + kf xD = -fe`` over ``t``
    [s]: ``(p00, p01, p10, p11, g0, g1)``, the matrix exponential of the augmented system
    by scaling and squaring of a degree-12 Taylor series (relative error ~1e-15)."""
    # M = [[0, 1, 0], [-kf/mf, -bf/mf, -1/mf], [0, 0, 0]] t = [[0, a01, 0], [a10, a11, b1],
    # [0, 0, 0]], exp(M) = [[A, g], [0, 1]]
    a01 = t
    a10 = -kf / mf * t
    a11 = -bf / mf * t
    b1 = -t / mf
    norm = max(a01, abs(a10) + abs(a11) + abs(b1))
    sq = 0
    while norm > 0.25:
        norm *= 0.5
        sq += 1
    scale = 0.5**sq
    a01 *= scale
    a10 *= scale
    a11 *= scale
    b1 *= scale
    # Horner: P <- I + M P / k, P = [[q00, q01, h0], [q10, q11, h1], [0, 0, 1]]
    q00, q01, q10, q11, h0, h1 = 1.0, 0.0, 0.0, 1.0, 0.0, 0.0
    for k in range(12, 0, -1):
        r = 1.0 / k
        # M P: row 0 = a01 row1(P); row 1 = a10 row0(P) + a11 row1(P) + b1 e3
        m00, m01, m0g = a01 * q10, a01 * q11, a01 * h1
        m10 = a10 * q00 + a11 * q10
        m11 = a10 * q01 + a11 * q11
        m1g = a10 * h0 + a11 * h1 + b1
        q00, q01, h0 = 1.0 + r * m00, r * m01, r * m0g
        q10, q11, h1 = r * m10, 1.0 + r * m11, r * m1g
    for _ in range(sq):
        # [[Q, h], [0, 1]]^2 = [[Q Q, Q h + h], [0, 1]]
        n00 = q00 * q00 + q01 * q10
        n01 = q00 * q01 + q01 * q11
        n10 = q10 * q00 + q11 * q10
        n11 = q10 * q01 + q11 * q11
        g0 = q00 * h0 + q01 * h1 + h0
        g1 = q10 * h0 + q11 * h1 + h1
        q00, q01, q10, q11, h0, h1 = n00, n01, n10, n11, g0, g1
    return q00, q01, q10, q11, h0, h1

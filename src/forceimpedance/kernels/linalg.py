"""Small dense linear algebra for the compiled kernels (no allocation in the hot path)."""

from __future__ import annotations

import math

from forceimpedance.kernels.jit import kernel


@kernel
def cross(a, b, out):
    """out = a x b (3-vectors); out must not alias a or b."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@kernel
def solve_inplace(a, b, n):
    """Solve a x = b for the leading n x n block by Gaussian elimination with partial
    pivoting; a and b are overwritten, the solution is left in b. Returns False when a
    pivot is smaller than 1e-300 (singular)."""
    for col in range(n):
        piv = col
        best = abs(a[col, col])
        for r in range(col + 1, n):
            if abs(a[r, col]) > best:
                best = abs(a[r, col])
                piv = r
        if best < 1e-300:
            return False
        if piv != col:
            for k in range(n):
                tmp = a[col, k]
                a[col, k] = a[piv, k]
                a[piv, k] = tmp
            tmp = b[col]
            b[col] = b[piv]
            b[piv] = tmp
        inv = 1.0 / a[col, col]
        for r in range(col + 1, n):
            f = a[r, col] * inv
            if f != 0.0:
                for k in range(col, n):
                    a[r, k] -= f * a[col, k]
                b[r] -= f * b[col]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for k in range(r + 1, n):
            acc -= a[r, k] * b[k]
        b[r] = acc / a[r, r]
    return True


@kernel
def quat_to_rot(q, rot):
    """Rotation matrix of the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    rot[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    rot[0, 1] = 2.0 * (x * y - w * z)
    rot[0, 2] = 2.0 * (x * z + w * y)
    rot[1, 0] = 2.0 * (x * y + w * z)
    rot[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    rot[1, 2] = 2.0 * (y * z - w * x)
    rot[2, 0] = 2.0 * (x * z - w * y)
    rot[2, 1] = 2.0 * (y * z + w * x)
    rot[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@kernel
def quat_rotvec(q, out):
    """Rotation vector (axis * angle, angle in [0, pi]) of the unit quaternion q."""
    w = q[0]
    s = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if w < 0.0:
        w = -w
        sign = -1.0
    else:
        sign = 1.0
    if s < 1e-12:
        k = 2.0 * sign / max(w, 1e-300)
    else:
        k = 2.0 * math.atan2(s, w) / s * sign
    out[0] = k * q[1]
    out[1] = k * q[2]
    out[2] = k * q[3]


@kernel
def quat_apply_rotvec(q, phi, out):
    """out = exp(phi) * q: the quaternion q rotated by the rotation vector phi (world)."""
    ang = math.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    if ang < 1e-12:
        c = 1.0
        s = 0.5
    else:
        c = math.cos(0.5 * ang)
        s = math.sin(0.5 * ang) / ang
    dw, dx, dy, dz = c, s * phi[0], s * phi[1], s * phi[2]
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0] = dw * w - dx * x - dy * y - dz * z
    out[1] = dw * x + dx * w + dy * z - dz * y
    out[2] = dw * y - dx * z + dy * w + dz * x
    out[3] = dw * z + dx * y - dy * x + dz * w
    n = math.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2 + out[3] ** 2)
    for i in range(4):
        out[i] /= n

"""Kinematics and dynamics of the 6-UPS platform (compiled kernels on plain arrays).

Generalised speeds: the platform twist ``xi = (v, w)`` in the base frame B (v the velocity
of the platform's centre of mass, w the angular velocity). For leg i with base joint b_i and
platform joint a_i = c + R p_i, ``d = a - b = l u``.

Kinematics: ``l_dot = u . (v + w x r)`` with ``r = R p_i``, so the Jacobian row is
``[u, r x u]`` and ``l_dot = J xi``.

Dynamics by Kane's method (projected Newton-Euler, every body):

* platform: mass m, inertia ``I_W = R I_P R^T``: ``m v' ; I_W w' + w x I_W w``;
* each leg: a lower body (mass m1, centre at ``b + e1 u``, transverse inertia I1) pivoting on
  the base universal joint and an upper body (m2, centre at ``a - e2 u``, I2) sliding in it,
  both turning with the leg's angular velocity ``u x u'`` (no spin about the leg axis).

With ``P = (I - u u^T)/l`` the leg kinematics are ``u' = P a'`` and ``u'' = P a'' + beta``,
``beta = -(|u'|^2 u + 2 l' u'/l)``; ``a'' = A xi' + gamma``, ``A = [I, -[r]x]``,
``gamma = w x (w x r)``. The leg's generalised inertia force is ``A^T (N a'' + N1 beta)`` with

    N1 = (m1 e1^2 + I1 + I2) P - m2 e2 (I - e2 P)
    N  = m2 (I - e2 P)^2 + (m1 e1^2 + I1 + I2) P^2       (symmetric)

so ``M(X) xi' + h(X, xi) = Q``: ``M = M_P + sum A^T N A``, ``h = h_P + sum A^T (N gamma + N1 beta)``;
gravity gives ``Q_g = (m g, 0) + sum A^T (m1 e1 P + m2 (I - e2 P)) g``; the leg forces f give
``J^T f``. ``tests/test_rcid_model.py`` checks M against the bodies' kinetic energy by finite
differences and the whole model against Euler-Lagrange equations formed numerically.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel
from .._linalg import cross, quat_apply_rotvec, quat_to_rot, solve_inplace
from .params import MP_E1, MP_E2, MP_I1, MP_I2, MP_IXX, MP_IYY, MP_IZZ, MP_M, MP_M1, MP_M2


@kernel
def leg_vectors(c, rot, base, plat, r, u, lengths):
    """Per leg: r_i = R p_i, unit vector u_i and length l_i (arrays (6,3), (6,3), (6,))."""
    for i in range(6):
        for k in range(3):
            r[i, k] = rot[k, 0] * plat[i, 0] + rot[k, 1] * plat[i, 1] + rot[k, 2] * plat[i, 2]
        d0 = c[0] + r[i, 0] - base[i, 0]
        d1 = c[1] + r[i, 1] - base[i, 1]
        d2 = c[2] + r[i, 2] - base[i, 2]
        ln = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        lengths[i] = ln
        u[i, 0] = d0 / ln
        u[i, 1] = d1 / ln
        u[i, 2] = d2 / ln


@kernel
def jacobian_from_legs(r, u, jac):
    """Rows [u_i, r_i x u_i]: leg rates from the twist (6x6)."""
    for i in range(6):
        jac[i, 0] = u[i, 0]
        jac[i, 1] = u[i, 1]
        jac[i, 2] = u[i, 2]
        jac[i, 3] = r[i, 1] * u[i, 2] - r[i, 2] * u[i, 1]
        jac[i, 4] = r[i, 2] * u[i, 0] - r[i, 0] * u[i, 2]
        jac[i, 5] = r[i, 0] * u[i, 1] - r[i, 1] * u[i, 0]


@kernel
def dynamics_terms(c, rot, v, w, base, plat, mp, g, mass, bias, grav, jac, ldot, work):
    """Mass matrix ``mass`` (6x6), bias ``bias`` (6), gravity force ``grav`` (6), Jacobian
    ``jac`` (6x6) and leg rates ``ldot`` (6) at the state (c, R, v, w) for gravity g (3).

    ``work`` is a scratch array of at least 64 floats."""
    r = np.empty((6, 3))
    u = np.empty((6, 3))
    lengths = np.empty(6)
    leg_vectors(c, rot, base, plat, r, u, lengths)
    jacobian_from_legs(r, u, jac)
    m = mp[MP_M]
    for i in range(6):
        bias[i] = 0.0
        grav[i] = 0.0
        for k in range(6):
            mass[i, k] = 0.0
    # platform
    ib = (mp[MP_IXX], mp[MP_IYY], mp[MP_IZZ])
    for a in range(3):
        mass[a, a] = m
        grav[a] = m * g[a]
        for b in range(3):
            s = 0.0
            for k in range(3):
                s += rot[a, k] * ib[k] * rot[b, k]
            mass[3 + a, 3 + b] = s
    iw = work[0:3]
    for a in range(3):
        iw[a] = mass[3 + a, 3] * w[0] + mass[3 + a, 4] * w[1] + mass[3 + a, 5] * w[2]
    gyro = work[3:6]
    cross(w, iw, gyro)
    bias[3] = gyro[0]
    bias[4] = gyro[1]
    bias[5] = gyro[2]
    # legs
    m1, e1, m2, e2 = mp[MP_M1], mp[MP_E1], mp[MP_M2], mp[MP_E2]
    it = mp[MP_I1] + mp[MP_I2]
    kr = m1 * e1 * e1 + it
    adot = work[6:9]
    wr = work[9:12]
    gam = work[12:15]
    udot = work[15:18]
    beta = work[18:21]
    y = work[21:24]
    yg = work[24:27]
    ry = work[27:30]
    pm = np.empty((3, 3))
    nm = np.empty((3, 3))
    n1 = np.empty((3, 3))
    sn = np.empty((3, 3))
    for i in range(6):
        ri = r[i]
        ui = u[i]
        ln = lengths[i]
        cross(w, ri, wr)
        for k in range(3):
            adot[k] = v[k] + wr[k]
        ld = ui[0] * adot[0] + ui[1] * adot[1] + ui[2] * adot[2]
        ldot[i] = ld
        cross(w, wr, gam)
        ud2 = 0.0
        for k in range(3):
            udot[k] = (adot[k] - ld * ui[k]) / ln
            ud2 += udot[k] * udot[k]
        for k in range(3):
            beta[k] = -(ud2 * ui[k] + 2.0 * ld * udot[k] / ln)
        for a in range(3):
            for b in range(3):
                ident = 1.0 if a == b else 0.0
                pm[a, b] = (ident - ui[a] * ui[b]) / ln
        for a in range(3):
            for b in range(3):
                ident = 1.0 if a == b else 0.0
                p2 = 0.0
                q2 = 0.0
                for k in range(3):
                    ik = 1.0 if a == k else 0.0
                    kb = 1.0 if k == b else 0.0
                    p2 += pm[a, k] * pm[k, b]
                    q2 += (ik - e2 * pm[a, k]) * (kb - e2 * pm[k, b])
                nm[a, b] = m2 * q2 + kr * p2
                n1[a, b] = kr * pm[a, b] - m2 * e2 * (ident - e2 * pm[a, b])
        for a in range(3):
            s = 0.0
            sg = 0.0
            for b in range(3):
                s += nm[a, b] * gam[b] + n1[a, b] * beta[b]
                ident = 1.0 if a == b else 0.0
                sg += (m1 * e1 * pm[a, b] + m2 * (ident - e2 * pm[a, b])) * g[b]
            y[a] = s
            yg[a] = sg
        # A^T y = (y, r x y)
        cross(ri, y, ry)
        for a in range(3):
            bias[a] += y[a]
            bias[3 + a] += ry[a]
        cross(ri, yg, ry)
        for a in range(3):
            grav[a] += yg[a]
            grav[3 + a] += ry[a]
        # A^T N A = [[N, -N S], [S N, -S N S]] with S = [r]x
        for b in range(3):
            col = nm[:, b]
            cross(ri, col, ry)  # column b of S N
            for a in range(3):
                sn[a, b] = ry[a]
        for a in range(3):
            for b in range(3):
                mass[a, b] += nm[a, b]
                mass[3 + a, b] += sn[a, b]
                mass[b, 3 + a] += sn[a, b]  # -N S = (S N)^T
        for a in range(3):
            row = sn[a, :]
            # (-S N S)[a, :] = -(S N) S: row of (S N) times S, negated; x S = -(r x .) ^T
            # (x^T S)_b = (x x r)_b ... computed as -(row . S[:, b])
            for b in range(3):
                sb0 = 0.0
                sb1 = 0.0
                sb2 = 0.0
                if b == 0:
                    sb0, sb1, sb2 = 0.0, ri[2], -ri[1]
                elif b == 1:
                    sb0, sb1, sb2 = -ri[2], 0.0, ri[0]
                else:
                    sb0, sb1, sb2 = ri[1], -ri[0], 0.0
                mass[3 + a, 3 + b] -= row[0] * sb0 + row[1] * sb1 + row[2] * sb2


@kernel
def inverse_kinematics(c, rot, base, plat, lengths):
    """Leg lengths [m] of the pose (c, R)."""
    r = np.empty((6, 3))
    u = np.empty((6, 3))
    leg_vectors(c, rot, base, plat, r, u, lengths)


@kernel
def forward_kinematics(lengths, c, q, base, plat, tol, max_iter):
    """Newton-Raphson on the pose (c, q) from the initial guess in place.

    Returns the iteration count, or -1 when the Jacobian is singular, or -2 when it did not
    converge to ``tol`` [m] in ``max_iter`` iterations."""
    rot = np.empty((3, 3))
    r = np.empty((6, 3))
    u = np.empty((6, 3))
    ln = np.empty(6)
    jac = np.empty((6, 6))
    res = np.empty(6)
    qn = np.empty(4)
    for it in range(max_iter + 1):
        quat_to_rot(q, rot)
        leg_vectors(c, rot, base, plat, r, u, ln)
        err = 0.0
        for i in range(6):
            res[i] = lengths[i] - ln[i]
            err = max(err, abs(res[i]))
        if err <= tol:
            return it
        if it == max_iter:
            break
        jacobian_from_legs(r, u, jac)
        if not solve_inplace(jac, res, 6):
            return -1
        for k in range(3):
            c[k] += res[k]
        quat_apply_rotvec(q, res[3:6], qn)
        for k in range(4):
            q[k] = qn[k]
    return -2


@kernel
def forward_dynamics(c, rot, v, w, base, plat, mp, g, leg_force, wrench, acc, mass, work):
    """Platform acceleration ``acc = (v', w')`` under leg forces and an external wrench
    (force, torque about the platform centre of mass) [N, N m]. Returns False if singular."""
    bias = np.empty(6)
    grav = np.empty(6)
    jac = np.empty((6, 6))
    ldot = np.empty(6)
    dynamics_terms(c, rot, v, w, base, plat, mp, g, mass, bias, grav, jac, ldot, work)
    cl = mp[10]
    for a in range(6):
        s = grav[a] + wrench[a] - bias[a]
        for i in range(6):
            s += jac[i, a] * (leg_force[i] - cl * ldot[i])
        acc[a] = s
    return solve_inplace(mass, acc, 6)

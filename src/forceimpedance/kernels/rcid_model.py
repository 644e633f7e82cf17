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

so ``M(X) xi' + h(X, xi) = Q`` with ``M = M_P + sum A^T N A`` and
``h = h_P + sum A^T (N gamma + N1 beta)``;
gravity gives ``Q_g = (m g, 0) + sum A^T (m1 e1 P + m2 (I - e2 P)) g``; the leg forces f give
``J^T f``. ``tests/test_rcid_model.py`` checks M against the bodies' kinetic energy by finite
differences and the whole model against Euler-Lagrange equations formed numerically.
"""

from __future__ import annotations

import math

from forceimpedance.kernels.jit import kernel
from forceimpedance.kernels.linalg import quat_apply_rotvec, quat_to_rot, solve_inplace

# Columns of the packed mass array (plants.rcid.params.pack_mass): platform mass and
# principal inertias, lower and upper leg mass, centre-of-mass distance and inertia, and the
# legs' viscous damping.
MP_M, MP_IXX, MP_IYY, MP_IZZ, MP_M1, MP_E1, MP_I1, MP_M2, MP_E2, MP_I2, MP_CLEG = range(11)


@kernel
def leg_vectors(c, rot, base, plat, r, u, lengths):
    """Per leg, for the pose (c [m], R) and joints ``base`` b_i (6, 3) in B, ``plat`` p_i
    (6, 3) in P [m]: writes r_i = R p_i [m] into ``r`` (6, 3), the unit vector u_i along
    b_i -> a_i into ``u`` (6, 3) and the length l_i [m] into ``lengths`` (6,)."""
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
    """Writes into ``jac`` (6, 6) the rows [u_i, r_i x u_i] of r, u (6, 3) from
    :func:`leg_vectors`: leg rates [m/s] = jac (v [m/s], w [rad/s])."""
    for i in range(6):
        jac[i, 0] = u[i, 0]
        jac[i, 1] = u[i, 1]
        jac[i, 2] = u[i, 2]
        jac[i, 3] = r[i, 1] * u[i, 2] - r[i, 2] * u[i, 1]
        jac[i, 4] = r[i, 2] * u[i, 0] - r[i, 0] * u[i, 2]
        jac[i, 5] = r[i, 0] * u[i, 1] - r[i, 1] * u[i, 0]


@kernel
def dynamics_terms(c, rot, v, w, base, plat, mp, g, mass, bias, grav, jac, ldot, ws):
    """Writes the terms of ``M xi' + h = Q_g + J^T (f - c_leg ldot) + wrench`` at the state
    (CoM position c [m], rotation R (3, 3), CoM velocity v [m/s], angular velocity w [rad/s],
    all in B), for the joints ``base``, ``plat`` (6, 3) [m], the packed masses ``mp`` (MP_*
    columns) and gravity g (3) [m/s^2]: mass matrix ``mass`` (6, 6) [kg, kg m, kg m^2], bias
    ``bias`` (6) and gravity force ``grav`` (6) [N, N m], Jacobian ``jac`` (6, 6) and leg
    rates ``ldot`` (6) [m/s]. Scratch: ``ws.leg_*`` (:class:`rcid_workspace.Work`).

    Every 3x3 leg matrix is of the form ``alpha I + beta P`` with ``P = (I - u u^T)/l``
    (``P^2 = P/l``), so ``N = nA I - nB u u^T`` with ``nB = (m2 e2^2 + kr)/l^2 - 2 m2 e2/l``,
    ``nA = m2 + nB``, and ``A^T N A = nA A^T A - nB J_i^T J_i`` with the Jacobian row
    ``J_i = [u, r x u]`` and ``A^T A = [[I, -S], [S, |r|^2 I - r r^T]]`` (``S = [r]x``): the
    legs add ``sum nA_i A_i^T A_i - J^T diag(nB) J``."""
    r = ws.leg_r
    u = ws.leg_u
    lengths = ws.leg_len
    leg_vectors(c, rot, base, plat, r, u, lengths)
    jacobian_from_legs(r, u, jac)
    m = mp[MP_M]
    for i in range(6):
        bias[i] = 0.0
        grav[i] = 0.0
        for k in range(6):
            mass[i, k] = 0.0
    # platform: m v' ; I_W w' + w x I_W w
    ixx, iyy, izz = mp[MP_IXX], mp[MP_IYY], mp[MP_IZZ]
    for a in range(3):
        mass[a, a] = m
        grav[a] = m * g[a]
        for b in range(3):
            mass[3 + a, 3 + b] = (
                rot[a, 0] * ixx * rot[b, 0]
                + rot[a, 1] * iyy * rot[b, 1]
                + (rot[a, 2] * izz * rot[b, 2])
            )
    iw0 = mass[3, 3] * w[0] + mass[3, 4] * w[1] + mass[3, 5] * w[2]
    iw1 = mass[4, 3] * w[0] + mass[4, 4] * w[1] + mass[4, 5] * w[2]
    iw2 = mass[5, 3] * w[0] + mass[5, 4] * w[1] + mass[5, 5] * w[2]
    bias[3] = w[1] * iw2 - w[2] * iw1
    bias[4] = w[2] * iw0 - w[0] * iw2
    bias[5] = w[0] * iw1 - w[1] * iw0
    # legs
    m1, e1, m2, e2 = mp[MP_M1], mp[MP_E1], mp[MP_M2], mp[MP_E2]
    kr = m1 * e1 * e1 + mp[MP_I1] + mp[MP_I2]
    c1 = kr + m2 * e2 * e2
    y = ws.leg_inertia
    yg = ws.leg_gravity
    nbs = ws.leg_nb
    sna = snr0 = snr1 = snr2 = 0.0
    sxx = syy = szz = sxy = sxz = syz = 0.0
    for i in range(6):
        rx, ry, rz = r[i, 0], r[i, 1], r[i, 2]
        ux, uy, uz = u[i, 0], u[i, 1], u[i, 2]
        il = 1.0 / lengths[i]
        # a' = v + w x r ; l' = u . a' ; u' = (a' - l' u)/l ; gamma = w x (w x r)
        wrx = w[1] * rz - w[2] * ry
        wry = w[2] * rx - w[0] * rz
        wrz = w[0] * ry - w[1] * rx
        ax, ay, az = v[0] + wrx, v[1] + wry, v[2] + wrz
        ld = ux * ax + uy * ay + uz * az
        ldot[i] = ld
        gx = w[1] * wrz - w[2] * wry
        gy = w[2] * wrx - w[0] * wrz
        gz = w[0] * wry - w[1] * wrx
        udx, udy, udz = (ax - ld * ux) * il, (ay - ld * uy) * il, (az - ld * uz) * il
        ud2 = udx * udx + udy * udy + udz * udz
        # beta = -(|u'|^2 u + 2 l' u'/l); P beta = -2 l' u'/l^2 (u' is normal to u)
        bx = -(ud2 * ux + 2.0 * ld * udx * il)
        by = -(ud2 * uy + 2.0 * ld * udy * il)
        bz = -(ud2 * uz + 2.0 * ld * udz * il)
        k = -2.0 * ld * il * il
        pbx, pby, pbz = k * udx, k * udy, k * udz
        # P gamma
        ug = ux * gx + uy * gy + uz * gz
        pgx, pgy, pgz = (gx - ug * ux) * il, (gy - ug * uy) * il, (gz - ug * uz) * il
        # N = m2 I + cN P, N1 = -m2 e2 I + c1 P
        cn = (m2 * e2 * e2 + kr) * il - 2.0 * m2 * e2
        y[0] = m2 * gx + cn * pgx - m2 * e2 * bx + c1 * pbx
        y[1] = m2 * gy + cn * pgy - m2 * e2 * by + c1 * pby
        y[2] = m2 * gz + cn * pgz - m2 * e2 * bz + c1 * pbz
        # gravity on the leg bodies: (m2 I + (m1 e1 - m2 e2) P) g
        cg = m1 * e1 - m2 * e2
        ugr = ux * g[0] + uy * g[1] + uz * g[2]
        yg[0] = m2 * g[0] + cg * (g[0] - ugr * ux) * il
        yg[1] = m2 * g[1] + cg * (g[1] - ugr * uy) * il
        yg[2] = m2 * g[2] + cg * (g[2] - ugr * uz) * il
        # A^T y = (y, r x y)
        bias[0] += y[0]
        bias[1] += y[1]
        bias[2] += y[2]
        bias[3] += ry * y[2] - rz * y[1]
        bias[4] += rz * y[0] - rx * y[2]
        bias[5] += rx * y[1] - ry * y[0]
        grav[0] += yg[0]
        grav[1] += yg[1]
        grav[2] += yg[2]
        grav[3] += ry * yg[2] - rz * yg[1]
        grav[4] += rz * yg[0] - rx * yg[2]
        grav[5] += rx * yg[1] - ry * yg[0]
        # A^T N A with N = nA I - nB u u^T: the nA part summed in closed form below,
        # the nB part is -nB J_i^T J_i (J_i = [u, r x u], the Jacobian row)
        nb = cn * il
        na = m2 + nb
        nbs[i] = nb
        sna += na
        snr0 += na * rx
        snr1 += na * ry
        snr2 += na * rz
        rr = rx * rx + ry * ry + rz * rz
        sxx += na * (rr - rx * rx)
        syy += na * (rr - ry * ry)
        szz += na * (rr - rz * rz)
        sxy -= na * rx * ry
        sxz -= na * rx * rz
        syz -= na * ry * rz
    # sum_i nA_i A_i^T A_i = [[sum nA I, -[sum nA r]x], [[sum nA r]x, sum nA (|r|^2 I - r r^T)]]
    for a in range(3):
        mass[a, a] += sna
    mass[3, 3] += sxx
    mass[4, 4] += syy
    mass[5, 5] += szz
    mass[3, 4] += sxy
    mass[4, 3] += sxy
    mass[3, 5] += sxz
    mass[5, 3] += sxz
    mass[4, 5] += syz
    mass[5, 4] += syz
    mass[3, 1] -= snr2
    mass[3, 2] += snr1
    mass[4, 0] += snr2
    mass[4, 2] -= snr0
    mass[5, 0] -= snr1
    mass[5, 1] += snr0
    mass[1, 3] -= snr2
    mass[2, 3] += snr1
    mass[0, 4] += snr2
    mass[2, 4] -= snr0
    mass[0, 5] -= snr1
    mass[1, 5] += snr0
    # - J^T diag(nB) J, lower triangle then mirrored
    for a in range(6):
        for b in range(a + 1):
            acc = 0.0
            for i in range(6):
                acc += nbs[i] * jac[i, a] * jac[i, b]
            mass[a, b] -= acc
            if b != a:
                mass[b, a] -= acc


@kernel
def inverse_kinematics(c, rot, base, plat, lengths, ws):
    """Writes into ``lengths`` (6,) the leg lengths [m] of the pose (c [m], R) for the joints
    ``base``, ``plat`` (6, 3) [m]. Scratch: ``ws.leg_r``, ``ws.leg_u``."""
    leg_vectors(c, rot, base, plat, ws.leg_r, ws.leg_u, lengths)


@kernel
def forward_kinematics(lengths, c, q, base, plat, tol, max_iter, ws):
    """Newton-Raphson on the pose (CoM position c [m], unit quaternion q, both updated in
    place from the initial guess) with the leg ``lengths`` (6,) [m], for the joints ``base``,
    ``plat`` (6, 3) [m]. Scratch: ``ws.leg_r``, ``ws.leg_u``, ``ws.leg_len``, ``ws.fk_*``.

    Returns the iteration count, or -1 when the Jacobian is singular, or -2 when it did not
    converge to ``tol`` [m] in ``max_iter`` iterations."""
    rot = ws.fk_rot
    r = ws.leg_r
    u = ws.leg_u
    ln = ws.leg_len
    jac = ws.fk_jac
    res = ws.fk_residual
    qn = ws.fk_quat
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
def forward_dynamics(c, rot, v, w, base, plat, mp, g, leg_force, wrench, acc, mass, ws):
    """Writes the twist rate ``acc = (v' [m/s^2], w' [rad/s^2])`` at the state (c, R, v, w)
    of :func:`dynamics_terms`, under the leg forces ``leg_force`` (6) [N] and an external
    ``wrench`` (6: force, torque about the platform centre of mass) [N, N m]; ``mass`` (6, 6)
    receives M, factorised. Scratch: ``ws.bias`` .. ``ws.ldot`` and those of
    :func:`dynamics_terms`. Returns False if M is singular."""
    bias = ws.bias
    grav = ws.grav
    jac = ws.jac
    ldot = ws.ldot
    dynamics_terms(c, rot, v, w, base, plat, mp, g, mass, bias, grav, jac, ldot, ws)
    cl = mp[MP_CLEG]
    for a in range(6):
        s = grav[a] + wrench[a] - bias[a]
        for i in range(6):
            s += jac[i, a] * (leg_force[i] - cl * ldot[i])
        acc[a] = s
    return solve_inplace(mass, acc, 6)

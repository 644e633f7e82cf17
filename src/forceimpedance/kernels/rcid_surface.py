"""Compiled contact law of the RCID surface (the model is documented in
:mod:`forceimpedance.plants.rcid.surface`): height profile, normal penetration, elastic
normal force and regularised Coulomb friction."""

from __future__ import annotations

import math

from forceimpedance.kernels.jit import kernel

# Columns of the packed surface row (Surface.pack).
SP_KE, SP_CE, SP_MU, SP_Z0, SP_INC, SP_HH, SP_HC, SP_HW, SP_EX, SP_ED, SP_VEPS = range(11)


@kernel
def surface_height(sp, x):
    """Surface height z_s [m] and slope dz_s/dx [1] at x [m] along the surface, for the packed
    surface row ``sp`` (columns SP_*)."""
    z = sp[SP_Z0] - sp[SP_INC] * x
    dz = -sp[SP_INC]
    hw = sp[SP_HW]
    dx = x - sp[SP_HC]
    if sp[SP_HH] > 0.0 and abs(dx) < 0.5 * hw:
        k = 2.0 * math.pi / hw
        z -= sp[SP_HH] * 0.5 * (1.0 + math.cos(k * dx))
        dz += sp[SP_HH] * 0.5 * k * math.sin(k * dx)
    if x > sp[SP_EX]:
        z += sp[SP_ED]
    return z, dz


@kernel
def contact_force(sp, pos, vel, force):
    """Writes into ``force`` (3) the force of the surface ``sp`` (columns SP_*) on the tool
    tip [N] in W, at tip position ``pos`` [m] and velocity ``vel`` [m/s] (3-vectors in W).

    Returns the normal penetration [m] (<= 0 when not in contact)."""
    z, dz = surface_height(sp, pos[0])
    norm = math.sqrt(1.0 + dz * dz)
    nx = -dz / norm
    nz = 1.0 / norm
    delta = (pos[2] - z) / norm
    force[0] = 0.0
    force[1] = 0.0
    force[2] = 0.0
    if delta <= 0.0:
        return delta
    vn = vel[0] * nx + vel[2] * nz
    fn = sp[SP_KE] * delta + sp[SP_CE] * vn
    if fn <= 0.0:
        return delta
    force[0] = -fn * nx
    force[2] = -fn * nz
    mu = sp[SP_MU]
    if mu > 0.0:
        tx = vel[0] - vn * nx
        ty = vel[1]
        tz = vel[2] - vn * nz
        s = math.sqrt(tx * tx + ty * ty + tz * tz + sp[SP_VEPS] ** 2)
        force[0] -= mu * fn * tx / s
        force[1] -= mu * fn * ty / s
        force[2] -= mu * fn * tz / s
    return delta


@kernel
def surface_height_many(sp, x, out):
    """Writes into ``out`` the height z_s [m] of :func:`surface_height` at every entry of
    x [m]."""
    for i in range(x.shape[0]):
        out[i] = surface_height(sp, x[i])[0]

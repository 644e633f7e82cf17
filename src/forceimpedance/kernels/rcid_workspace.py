"""Scratch arrays shared by the compiled RCID kernels (allocated once per run).

Each kernel uses its own fields (``dt_*``: dynamics_terms, ``fk_*``: forward kinematics,
``k*``/``ytmp``/``legf``: the integrator, ``v3*``/``w6``: the plant derivative) so that a
kernel never overwrites the scratch of the one that called it.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from forceimpedance.kernels.jit import kernel

N_Y = 19  # plant state: c (3), quaternion (4), v (3), w (3), leg forces (6)

_FIELDS = {
    "rot": (3, 3), "v3a": 3, "v3b": 3, "v3c": 3, "v3d": 3, "v3e": 3, "v3f": 3, "v3g": 3,
    "v3h": 3, "v3i": 3, "w6": 6, "mass": (6, 6), "bias": 6, "grav": 6, "jac": (6, 6),
    "ldot": 6, "acc": 6, "k1": N_Y, "k2": N_Y, "k3": N_Y, "k4": N_Y, "ytmp": N_Y, "ftip": 3,
    "r6": (6, 3), "u6": (6, 3), "l6": 6, "fk_rot": (3, 3), "fk_jac": (6, 6), "fk_res": 6,
    "fk_q": 4, "legf": 6, "dt_y": 3, "dt_yg": 3, "dt_nb": 6,
}  # fmt: skip

Work = namedtuple("Work", list(_FIELDS))


def make_work() -> Work:
    return Work(*(np.zeros(shape) for shape in _FIELDS.values()))


def make_work_stack(n: int) -> Work:
    """Scratch for n batch members: every field with a leading axis of n."""
    return Work(*(np.zeros((n, *np.atleast_1d(shape))) for shape in _FIELDS.values()))


@kernel
def member_work(stack, k):
    """Member k's scratch (views into the stacked fields)."""
    return Work(
        stack.rot[k],
        stack.v3a[k],
        stack.v3b[k],
        stack.v3c[k],
        stack.v3d[k],
        stack.v3e[k],
        stack.v3f[k],
        stack.v3g[k],
        stack.v3h[k],
        stack.v3i[k],
        stack.w6[k],
        stack.mass[k],
        stack.bias[k],
        stack.grav[k],
        stack.jac[k],
        stack.ldot[k],
        stack.acc[k],
        stack.k1[k],
        stack.k2[k],
        stack.k3[k],
        stack.k4[k],
        stack.ytmp[k],
        stack.ftip[k],
        stack.r6[k],
        stack.u6[k],
        stack.l6[k],
        stack.fk_rot[k],
        stack.fk_jac[k],
        stack.fk_res[k],
        stack.fk_q[k],
        stack.legf[k],
        stack.dt_y[k],
        stack.dt_yg[k],
        stack.dt_nb[k],
    )

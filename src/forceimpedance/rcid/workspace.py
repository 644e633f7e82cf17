"""Scratch arrays shared by the compiled RCID kernels (allocated once per run).

Each kernel uses its own fields (``dt_*``: dynamics_terms, ``fk_*``: forward kinematics,
``k*``/``ytmp``/``legf``: the integrator, ``v3*``/``w6``: the plant derivative) so that a
kernel never overwrites the scratch of the one that called it.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

N_Y = 19  # plant state: c (3), quaternion (4), v (3), w (3), leg forces (6)

_FIELDS = {
    "rot": (3, 3), "v3a": 3, "v3b": 3, "v3c": 3, "v3d": 3, "v3e": 3, "v3f": 3, "v3g": 3,
    "v3h": 3, "v3i": 3, "w6": 6, "mass": (6, 6), "bias": 6, "grav": 6, "jac": (6, 6),
    "ldot": 6, "acc": 6, "k1": N_Y, "k2": N_Y, "k3": N_Y, "k4": N_Y, "ytmp": N_Y, "ftip": 3,
    "r6": (6, 3), "u6": (6, 3), "l6": 6, "fk_rot": (3, 3), "fk_jac": (6, 6), "fk_res": 6,
    "fk_q": 4, "legf": 6, "dt_y": 3, "dt_yg": 3, "dt_u": 3, "dt_q": 3, "dt_r": 3, "dt_nb": 6,
}  # fmt: skip

Work = namedtuple("Work", list(_FIELDS))


def make_work() -> Work:
    return Work(*(np.zeros(shape) for shape in _FIELDS.values()))

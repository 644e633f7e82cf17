"""The controllers' parameter rows for the kernel (:mod:`forceimpedance.kernels.controller`),
with the exact zero-order-hold coefficients of the contact admittance (eq. 5)."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from forceimpedance.kernels.controller import (
    DEFAULT_MAX_AGE,
    FOFF,
    FON,
    KIF,
    KPF,
    N_PARAMS,
    REL,
    SEL,
)


def pack(period, Mx, Bx, Kx, Mf, Bf, Kf, KF, alpha, form, force_pi=None, switch=None,
         max_age=DEFAULT_MAX_AGE):  # fmt: skip
    """Parameter array (n_axes, N_PARAMS) with the ZOH admittance coefficients.

    ``force_pi``: (kp, ki, selection) per-axis arrays of the baselines' force loop;
    ``switch``: (f_on, f_off, release) of their contact switch."""
    n = len(Mx)
    p = np.zeros((n, N_PARAMS))
    for i in range(n):
        a = np.array([[0.0, 1.0], [-Kf[i] / Mf[i], -Bf[i] / Mf[i]]])
        # Augmented exponential gives the state transition and the held-input gain at once.
        aug = np.zeros((3, 3))
        aug[:2, :2] = a
        aug[1, 2] = -1.0 / Mf[i]
        e = expm(aug * period)
        p[i] = (
            Mx[i], Bx[i], Kx[i], Mf[i], Bf[i], Kf[i],
            period * KF[i] / Kf[i], alpha[i],
            e[0, 0], e[0, 1], e[1, 0], e[1, 1], e[0, 2], e[1, 2],
            form, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, max_age,
        )  # fmt: skip
    if force_pi is not None:
        kp, ki, sel = force_pi
        p[:, KPF] = kp
        p[:, KIF] = period * np.asarray(ki)
        p[:, SEL] = sel
        p[:, FON], p[:, FOFF], p[:, REL] = switch
    return p

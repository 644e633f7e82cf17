"""The controllers' parameter records for the kernel (:mod:`forceimpedance.kernels.controller`),
with the exact zero-order-hold coefficients of the contact admittance (eq. 5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.linalg import expm

from forceimpedance.kernels.controller import DEFAULT_MAX_AGE, OUTPUT, PARAMS, STATE


def pack(period: float, Mx: Sequence[float], Bx: Sequence[float], Kx: Sequence[float],
         Mf: Sequence[float], Bf: Sequence[float], Kf: Sequence[float], KF: Sequence[float],
         alpha: Sequence[float], form: int, force_pi: tuple | None = None,
         switch: tuple | None = None, max_age: int = DEFAULT_MAX_AGE,
         adaptation: dict | None = None) -> np.ndarray:  # fmt: skip
    """Per-axis parameter records (``PARAMS``, shape (n_axes,)).

    The values are not validated here (the gain sets and
    :class:`~forceimpedance.controllers.base.Controller` do it).

    Parameters
    ----------
    period : float
        Controller period T [s].
    Mx, Bx, Kx, Mf, Bf, Kf : sequence of float
        Free-space and contact impedance per axis [kg, N s/m, N/m].
    KF, alpha : sequence of float
        Force-loop integral gain [1/s] and pull limit factor [-] per axis.
    form : int
        ``FORM_*`` of :mod:`forceimpedance.kernels.controller`.
    force_pi : tuple, optional
        The baselines' force loop: per-axis (kp, ki [1/s], selection).
    switch : tuple, optional
        The baselines' contact switch: (f_on [N], f_off [N], release [m]).
    max_age : int
        Periods [-] of stale or invalid data ridden through before the safe stop.
    adaptation : dict, optional
        The stiffness-adaptive loop's fields (``FORM_ADAPTIVE``): ``lam`` [1/s],
        ``ke_min``, ``ke_max``, ``ke_damp`` [N/m], ``hp``, ``rate_up``, ``rate_down`` [-],
        ``f_contact``, ``f_gate`` [N], ``x_gate`` [m], ``feedforward`` (1/0); ``period``
        is set from ``period``.

    Returns
    -------
    np.ndarray
        ``PARAMS`` records, shape (n_axes,), with the exact zero-order-hold coefficients of
        the contact admittance ``Mf xD'' + Bf xD' + Kf xD = -fe`` (eq. 5) and the limited
        integrators' gain per period ``T KF / Kf`` (eq. 8).
    """
    n = len(Mx)
    p = np.zeros(n, dtype=PARAMS)
    for i in range(n):
        a = np.array([[0.0, 1.0], [-Kf[i] / Mf[i], -Bf[i] / Mf[i]]])
        # Augmented exponential gives the state transition and the held-input gain at once.
        aug = np.zeros((3, 3))
        aug[:2, :2] = a
        aug[1, 2] = -1.0 / Mf[i]
        e = expm(aug * period)
        r = p[i]
        r["Mx"], r["Bx"], r["Kx"] = Mx[i], Bx[i], Kx[i]
        r["Mf"], r["Bf"], r["Kf"] = Mf[i], Bf[i], Kf[i]
        r["gi"] = period * KF[i] / Kf[i] if KF[i] > 0.0 else 0.0  # KF = 0: no force loop
        r["alpha"] = alpha[i]
        r["p00"], r["p01"], r["p10"], r["p11"] = e[0, 0], e[0, 1], e[1, 0], e[1, 1]
        r["g0"], r["g1"] = e[0, 2], e[1, 2]
    p["form"] = form
    p["max_age"] = max_age
    if force_pi is not None:
        kp, ki, sel = force_pi
        p["kp"] = kp
        p["ki_T"] = period * np.asarray(ki)
        p["force_axis"] = sel
        p["f_on"], p["f_off"], p["release"] = switch
    if adaptation is not None:
        p["period"] = period
        for name, value in adaptation.items():
            p[name] = value
    return p


def new_state(n_axes: int) -> np.ndarray:
    """Zero controller state (``STATE`` records, shape (n_axes,)).

    Parameters
    ----------
    n_axes : int
        Number of axes.

    Returns
    -------
    np.ndarray
    """
    return np.zeros(n_axes, dtype=STATE)


def new_output(n_axes: int) -> np.ndarray:
    """Zero output buffer (``OUTPUT`` records, shape (n_axes,)).

    Parameters
    ----------
    n_axes : int
        Number of axes.

    Returns
    -------
    np.ndarray
    """
    return np.zeros(n_axes, dtype=OUTPUT)

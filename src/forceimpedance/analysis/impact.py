"""Contact transients in the impedance regime: the force the force loop cannot prevent.

The force loop (eq. 8) acts only after the force passes fd, through an integrator: during
an impact (an approach, a re-contact after an edge, a step of the reference into the
surface) the first force peak is the impedance's. In sustained contact with an elastic
surface, an ideal inner loop and the force loop inactive, one axis of the structured
controller (Figs. 2 and 4; with equal dynamics also Fig. 1) is linear::

    states  z = [p, v, xD, vD]   (p = x - xe, the penetration; xD, vD the contact admittance)
    inputs  w = [xd - xe, vd, ad, ve]   (ve: the surface's velocity, for a re-contact)
    p' = v - ve,  xD' = vD
    vD' = (-Ke p - Bf vD - Kf xD) / Mf                                  (eq. 5, fe = Ke p)
    v'  = the controller's acceleration reference (eq. 6), read off its kernel
          (:func:`forceimpedance.controllers.linear.linear_maps`)

:func:`contact_response` integrates it (python-control) for a given reference;
:func:`approach_peak` gives the force peak of an approach at constant speed that stops at a
depth inside the surface: the documented bound of the impact force (tested against the
simulator in ``tests/test_impact.py``; the force loop only lowers it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.closed_loop import _axis
from forceimpedance.controllers.gains import Impedance
from forceimpedance.controllers.linear import linear_maps
from forceimpedance.laws.force_impedance import pack


def contact_model(
    free: Impedance, contact: Impedance, Ke: float, axis: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State space (A, B, C) of one axis in contact (module docstring); output fe [N].

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    Ke : float
        Surface stiffness [N/m], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    a : np.ndarray
        Shape (4, 4), state ``z = [p, v, xD, vD]`` [m, m/s, m, m/s].
    b : np.ndarray
        Shape (4, 4), inputs ``w = [xd - xe, vd, ad, ve]`` [m, m/s, m/s^2, m/s].
    c : np.ndarray
        Shape (1, 4): ``fe = Ke p`` [N].

    Raises
    ------
    ParameterError
        If ``Ke`` is not > 0 or ``axis`` is out of range.
    """
    mx, bx, kx = _axis(free, axis)
    mf, bf, kf = _axis(contact, axis)
    ke = v.positive("Ke", Ke)
    # the acceleration reference is affine in the controller state [xD, vD, u] and the
    # inputs [x, v, fe, xd, vd, ad, fd], and independent of the period (1 ms here)
    p = pack(1e-3, (mx, bx, kx), (mf, bf, kf), [1.0], [0.0])
    _, _, cc, cd = linear_maps(p)
    acc_s, acc_w = cc[0], cd[0]
    # x = p + xe, xd = (xd - xe) + xe: xe cancels (d acc/dx = -d acc/dxd); fe = Ke p
    a = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [acc_w[0] + acc_w[2] * ke, acc_w[1], acc_s[0], acc_s[1]],
        [0.0, 0.0, 0.0, 1.0],
        [-ke / mf, 0.0, -kf / mf, -bf / mf],
    ])  # fmt: skip
    b = np.array([
        [0.0, 0.0, 0.0, -1.0],
        [acc_w[3], acc_w[4], acc_w[5], 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
    ])  # fmt: skip
    c = np.array([[ke, 0.0, 0.0, 0.0]])
    return a, b, c


def contact_response(
    free: Impedance,
    contact: Impedance,
    Ke: float,
    t: np.ndarray,
    xd: np.ndarray,
    vd: np.ndarray,
    ad: np.ndarray,
    z0: Sequence[float],
    ve: np.ndarray | None = None,
    axis: int = 0,
) -> tuple[np.ndarray, float]:
    """Force fe(t) [N] of the linear contact model (:func:`contact_model`) for a reference.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    Ke : float
        Surface stiffness [N/m], > 0.
    t : np.ndarray
        Sample instants [s], increasing.
    xd : np.ndarray
        Desired position relative to the surface, ``xd - xe`` [m], at ``t``.
    vd : np.ndarray
        Desired velocity [m/s] at ``t``.
    ad : np.ndarray
        Desired acceleration [m/s^2] at ``t``.
    z0 : sequence of 4 float
        Initial state ``[p, v, xD, vD]`` [m, m/s, m, m/s].
    ve : np.ndarray, optional
        Surface velocity [m/s] at ``t`` (default 0).
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    fe : np.ndarray
        Predicted contact force [N] at ``t``.
    t_off : float
        The first time the predicted force goes negative [s] (the tool would leave the
        surface: the model holds only before it; inf if never).

    Raises
    ------
    ParameterError
        If ``Ke`` is not > 0 or ``axis`` is out of range.
    """
    a, b, c = contact_model(free, contact, Ke, axis)
    import control as ct  # here: importing the analysis loads no python-control

    sys = ct.ss(a, b, c, np.zeros((1, 4)))
    t = np.asarray(t, float)
    ve = np.zeros_like(t) if ve is None else np.asarray(ve, float)
    u = np.vstack([np.asarray(xd, float), np.asarray(vd, float), np.asarray(ad, float), ve])
    res = ct.forced_response(sys, T=t, U=u, X0=np.asarray(z0, float))
    fe = np.asarray(res.outputs).reshape(-1)
    neg = np.flatnonzero(fe < 0.0)
    return fe, (float(t[neg[0]]) if neg.size else float("inf"))


def approach_peak(free: Impedance, contact: Impedance, Ke: float, speed: float,
                  depth: float, horizon: float = 1.0, axis: int = 0) -> float:  # fmt: skip
    """Largest contact force [N] of an approach at constant speed that stops inside the
    surface.

    The tool touches the surface at ``speed`` on its reference; the reference goes on at
    that speed to ``depth`` inside the surface and stops there. The peak is taken over
    ``horizon`` or until the tool would bounce off (then the peak before it). The force
    loop is inactive in the model: it only lowers the peak.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    Ke : float
        Surface stiffness [N/m], > 0.
    speed : float
        Approach speed [m/s], > 0.
    depth : float
        Final depth of the reference inside the surface [m], > 0.
    horizon : float
        Time after the touch over which the peak is taken [s], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    float
        The peak force [N].

    Raises
    ------
    ParameterError
        If a value is out of range.

    Examples
    --------
    >>> from forceimpedance import paper_impedance
    >>> from forceimpedance.analysis import approach_peak
    >>> imp = paper_impedance(1)
    >>> round(approach_peak(imp, imp, Ke=2e6, speed=0.01, depth=1e-3), 1)  # [N]
    266.4
    """
    speed = v.positive("speed", speed)
    depth = v.positive("depth", depth)
    horizon = v.positive("horizon", horizon)
    t_stop = depth / speed
    n = int(np.ceil(max(horizon, t_stop) / 1e-5)) + 1
    t = np.linspace(0.0, max(horizon, t_stop), n)
    xd = np.minimum(speed * t, depth)
    vd = np.where(t < t_stop, speed, 0.0)
    ad = np.zeros_like(t)
    fe, t_off = contact_response(
        free, contact, Ke, t, xd, vd, ad, [0.0, speed, 0.0, 0.0], axis=axis
    )
    return float(fe[t <= t_off].max())

"""Continuous-time stability of the force loop: the Routh-Hurwitz table, the bound of
eq. 16, its Ke-independent limit, and the general case (different free-space and contact
dynamics, a finite inner loop): the largest stable KF and the closed-loop poles. The sampled
loop is :mod:`forceimpedance.analysis.loop_model`; the check a run makes before it starts,
:mod:`forceimpedance.analysis.stability`."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.closed_loop import (
    closed_loop,
    closed_loop_equal,
    impedance_poly,
    same_axes,
)
from forceimpedance.controllers.gains import Impedance, require_force_limited
from forceimpedance.plants.onedof.inner_loop import InnerLoop


def routh_table(coeffs: Sequence[float] | np.ndarray) -> np.ndarray:
    """Routh array of a polynomial (coefficients highest power first).

    A zero pivot is replaced by a small epsilon (relative to the coefficients), the usual
    device; rows beyond the degree are not produced. Each entry is formed as
    ``a - (b / pivot) c``, dividing first, so that an entry within float range is computed
    even when the product of the cross-multiplied form would overflow (eq. 15's cubic at
    KF = 1e300 1/s: entries of 1e304, products of 1e310).

    Parameters
    ----------
    coeffs : sequence of float
        Polynomial coefficients [any consistent units], highest power first (leading
        zeros are dropped).

    Returns
    -------
    np.ndarray
        Shape (degree + 1, ceil((degree + 1) / 2)).

    Raises
    ------
    ParameterError
        If the polynomial has degree < 1.

    Examples
    --------
    >>> from forceimpedance.analysis import routh_table
    >>> routh_table([1.0, 2.0, 3.0, 4.0])[:, 0]  # s^3 + 2 s^2 + 3 s + 4: stable
    array([1., 2., 1., 4.])
    """
    c = np.trim_zeros(np.asarray(coeffs, dtype=float), "f")
    n = c.size
    if n < 2:
        raise v.ParameterError(f"polynomial must have degree >= 1, got {c.size - 1}")
    width = (n + 1) // 2
    table = np.zeros((n, width))
    table[0, : len(c[0::2])] = c[0::2]
    table[1, : len(c[1::2])] = c[1::2]
    eps = 1e-12 * np.max(np.abs(c))
    for i in range(2, n):
        pivot = table[i - 1, 0]
        if pivot == 0.0:
            pivot = table[i - 1, 0] = eps
        ratio = table[i - 2, 0] / pivot
        for j in range(width - 1):
            table[i, j] = table[i - 2, j + 1] - ratio * table[i - 1, j + 1]
    return table


def routh_stable(coeffs: Sequence[float] | np.ndarray) -> bool:
    """True when the Routh first column has no sign change and no zero.

    Parameters
    ----------
    coeffs : sequence of float
        Polynomial coefficients [any consistent units], highest power first.

    Returns
    -------
    bool
        True when every root has a negative real part.
    """
    col = routh_table(coeffs)[:, 0]
    return bool(np.all(col > 0.0) or np.all(col < 0.0))


def kf_bound_eq16(Md: float, Bd: float, Kd: float, Ke: float) -> float:
    """Eq. 16: ``KF < Bd (Kd + Ke) / (Md Ke)`` [1/s] (equal dynamics, ideal inner loop).

    Routh-Hurwitz on the cubic of eq. 15, ``Md s^3 + Bd s^2 + (Kd + Ke) s + KF Ke``.

    Parameters
    ----------
    Md : float
        Desired inertia [kg], > 0.
    Bd : float
        Desired damping [N s/m], > 0.
    Kd : float
        Desired stiffness [N/m], > 0.
    Ke : float
        Environment stiffness [N/m], > 0.

    Returns
    -------
    float
        The bound on KF [1/s] (the loop is stable strictly below it).

    Raises
    ------
    ParameterError
        If a value is not finite and > 0.

    See Also
    --------
    kf_bound_ke_independent : the bound for every Ke, ``Bd / Md``.
    kf_max : the bound for any dynamics and inner loop.

    Examples
    --------
    The paper's gains against its 2e6 N/m environment:

    >>> from forceimpedance.analysis import kf_bound_eq16
    >>> kf_bound_eq16(Md=200.0, Bd=1.2e4, Kd=1.8e5, Ke=2e6)
    65.4
    """
    Md, Bd, Kd, Ke = (
        v.positive(n, x) for n, x in zip(("Md", "Bd", "Kd", "Ke"), (Md, Bd, Kd, Ke), strict=True)
    )
    return Bd * (Kd + Ke) / (Md * Ke)


def kf_bound_ke_independent(Md: float, Bd: float) -> float:
    """Eq. 16's bound for every Ke > 0: ``KF < Bd / Md`` [1/s].

    Parameters
    ----------
    Md : float
        Desired inertia [kg], > 0.
    Bd : float
        Desired damping [N s/m], > 0.

    Returns
    -------
    float
        ``Bd / Md`` [1/s].

    Raises
    ------
    ParameterError
        If a value is not finite and > 0.
    """
    return v.positive("Bd", Bd) / v.positive("Md", Md)


def _re_im(coeffs_high_first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary parts of p(jw) as polynomials in w (highest power first)."""
    c = np.asarray(coeffs_high_first, dtype=float)[::-1]  # lowest first
    n = c.size
    re = np.zeros(n)
    im = np.zeros(n)
    for k in range(n):
        # (j w)^k = j^k w^k, j^k cycles 1, j, -1, -j
        r = k % 4
        if r == 0:
            re[k] = c[k]
        elif r == 1:
            im[k] = c[k]
        elif r == 2:
            re[k] = -c[k]
        else:
            im[k] = -c[k]
    return re[::-1], im[::-1]


def gaa_polynomials(inner_loop: InnerLoop | None) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of ``Gaa(s)`` (highest power first): the coefficients of
    :meth:`InnerLoop.transfer_function <forceimpedance.plants.onedof.InnerLoop.
    transfer_function>`, without building python-control's transfer function (whose import
    took 2 to 3 s of a ``fic stability``); tests/test_stability.py checks they agree.

    Parameters
    ----------
    inner_loop : InnerLoop or None
        The 1-dof inner-loop model (None: ideal): ``1``, ``w / (s + w)`` or
        ``w^2 / (s^2 + 2 z w s + w^2)``, ``w`` its bandwidth [rad/s], ``z`` its damping
        ratio [-].

    Returns
    -------
    num, den : np.ndarray
        Coefficients in s [s^k-consistent units], highest power first.
    """
    if inner_loop is None or inner_loop.kind == "ideal":
        return np.array([1.0]), np.array([1.0])
    w, z = inner_loop.bandwidth, inner_loop.damping
    if inner_loop.kind == "first_order":
        return np.array([w], dtype=float), np.array([1.0, w])
    return np.array([w**2], dtype=float), np.array([1.0, 2.0 * z * w, w**2])


def characteristic_split(
    free: Impedance,
    contact: Impedance,
    Ke: float,
    axis: int = 0,
    inner_loop: InnerLoop | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``(P0, P1)`` with the closed-loop characteristic polynomial ``QX = P0 + KF P1``.

    With an ideal inner loop this is eq. 14. With ``Gaa = N/D`` (an :class:`InnerLoop`), the
    plant answers ``s^2 X = Gaa s^2 Xr``, so ``A(s)`` on the left of eq. 7 becomes
    ``(Mx s^2 D + (Bx s + Kx) N) / N`` and

    ``QX = Kf s B (Mx s^2 D + (Bx s + Kx) N) + N Kf Ke s A + KF N Kx Ke B``.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    Ke : float
        Environment stiffness [N/m], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.
    inner_loop : InnerLoop, optional
        The 1-dof inner-loop model ``Gaa(s)``
        (:class:`forceimpedance.plants.onedof.InnerLoop`; default: ideal).

    Returns
    -------
    p0, p1 : np.ndarray
        Polynomial coefficients in s, highest power first.

    Raises
    ------
    ParameterError
        If ``Ke`` is not > 0 or ``axis`` is out of range.
    """
    Ke = v.stiffness("Ke", Ke)
    same_axes(free, contact)
    require_force_limited(free, contact, "the force-loop analysis", [axis])
    a = impedance_poly(free, axis)
    b = impedance_poly(contact, axis)
    mx, bx, kx = a
    kf = b[2]
    num, den = gaa_polynomials(inner_loop)
    s = np.array([1.0, 0.0])
    a_tilde = np.polyadd(mx * np.polymul([1.0, 0.0, 0.0], den), np.polymul([bx, kx], num))
    p0 = np.polyadd(
        kf * np.polymul(s, np.polymul(b, a_tilde)), kf * Ke * np.polymul(num, np.polymul(s, a))
    )
    p1 = kx * Ke * np.polymul(num, b)
    return p0, p1


def kf_max_general(
    free: Impedance,
    contact: Impedance,
    Ke: float,
    axis: int = 0,
    inner_loop: InnerLoop | None = None,
) -> float:
    """Largest KF [1/s] keeping the closed loop stable, for any free/contact dynamics.

    ``QX = P0(s) + KF P1(s)`` (:func:`characteristic_split`, eq. 14 for an ideal inner loop)
    is affine in KF, so the stability boundary is where a root crosses the imaginary axis:
    ``P0(jw) + KF P1(jw) = 0`` with KF real and positive. The candidate crossings come from
    ``Im(P0(jw) conj(P1(jw))) = 0``; the bound is the smallest candidate past which QX has a
    root with non-negative real part.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    Ke : float
        Environment stiffness [N/m], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.
    inner_loop : InnerLoop, optional
        The 1-dof inner-loop model ``Gaa(s)``
        (:class:`forceimpedance.plants.onedof.InnerLoop`; default: ideal).

    Returns
    -------
    float
        The largest stable KF [1/s]: ``inf`` when no positive KF destabilises the loop, 0
        when it is unstable already without the force loop.

    Raises
    ------
    ParameterError
        If ``Ke`` is not > 0 or ``axis`` is out of range.
    """
    p0, p1 = characteristic_split(free, contact, Ke, axis, inner_loop)
    r0, i0 = _re_im(p0)
    r1, i1 = _re_im(p1)
    cross = np.polysub(np.polymul(i0, r1), np.polymul(r0, i1))
    candidates = []
    for w in np.roots(cross):
        if abs(w.imag) > 1e-9 * max(1.0, abs(w)) or w.real <= 0.0:
            continue
        wj = 1j * w.real
        gain = -np.polyval(p0, wj) / np.polyval(p1, wj)
        if gain.real > 0.0 and abs(gain.imag) <= 1e-6 * abs(gain):
            candidates.append(gain.real)
    candidates.sort()

    def stable(gain: float) -> bool:
        return bool(np.all(np.roots(np.polyadd(p0, gain * p1)).real < 0.0))

    lo = 0.0
    for gain in candidates:
        if not stable(0.5 * (lo + gain)):
            return lo
        lo = gain
        if not stable(gain * (1.0 + 1e-6)):
            return gain
    return math.inf if stable(2.0 * lo + 1.0) else lo


def kf_max(
    free: Impedance,
    contact: Impedance,
    Ke: float,
    axis: int = 0,
    inner_loop: InnerLoop | None = None,
) -> float:
    """Largest stable KF [1/s]: eq. 16 for equal dynamics and an ideal inner loop, else the
    general numeric test (:func:`kf_max_general`).

    Continuous time: the controller's sampling is not included
    (:mod:`forceimpedance.analysis.discrete` does it).

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    Ke : float
        Environment stiffness [N/m], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.
    inner_loop : InnerLoop, optional
        The 1-dof inner-loop model ``Gaa(s)``
        (:class:`forceimpedance.plants.onedof.InnerLoop`; default: ideal).

    Returns
    -------
    float
        The bound [1/s] (``inf``: every KF > 0 is stable; 0: none is).

    Raises
    ------
    ParameterError
        If ``Ke`` is not > 0, ``axis`` is out of range, or ``free`` and ``contact`` have
        different numbers of axes.

    Examples
    --------
    >>> from forceimpedance import InnerLoop, paper_impedance
    >>> from forceimpedance.analysis import kf_max
    >>> imp = paper_impedance(1)
    >>> kf_max(imp, imp, Ke=2e6)  # eq. 16
    65.4
    >>> bound = kf_max(imp, imp, Ke=2e6, inner_loop=InnerLoop())  # 400 rad/s inner loop
    >>> round(float(bound), 2)
    21.65
    """
    same_axes(free, contact)
    ideal = inner_loop is None or inner_loop.kind == "ideal"
    if ideal and free.same_as(contact):
        return kf_bound_eq16(free.M[axis], free.B[axis], free.K[axis], Ke)
    return kf_max_general(free, contact, Ke, axis, inner_loop)


def closed_loop_poles(
    free: Impedance,
    contact: Impedance,
    KF: float,
    Ke: float,
    axis: int = 0,
    inner_loop: InnerLoop | None = None,
) -> np.ndarray:
    """Poles of the force-controlled closed loop, most unstable first.

    Ideal inner loop: roots of eq. 15's cubic (equal dynamics) or eq. 14's quintic; with an
    ``inner_loop`` model, roots of :func:`characteristic_split`'s polynomial.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    KF : float
        Force-loop integral gain [1/s], > 0.
    Ke : float
        Environment stiffness [N/m], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.
    inner_loop : InnerLoop, optional
        The 1-dof inner-loop model ``Gaa(s)``
        (:class:`forceimpedance.plants.onedof.InnerLoop`; default: ideal).

    Returns
    -------
    np.ndarray
        Complex poles [rad/s], sorted by decreasing real part.

    Raises
    ------
    ParameterError
        If a gain is out of range or ``axis`` is out of range.
    """
    KF = v.positive("KF", KF)
    if inner_loop is not None and inner_loop.kind != "ideal":
        p0, p1 = characteristic_split(free, contact, Ke, axis, inner_loop)
        r = np.roots(np.polyadd(p0, KF * p1))
        return r[np.argsort(-r.real, kind="stable")]
    if free.same_as(contact):
        return closed_loop_equal(free, KF, Ke, axis).poles()
    return closed_loop(free, contact, KF, Ke, axis).poles()

"""Symbolic stability boundary of the general case (eq. 14), with sympy.

With ``s = jw`` the quintic ``QX = q5 s^5 + ... + q0`` splits into
``Re = q0 - q2 W + q4 W^2`` and ``Im / w = q1 - q3 W + q5 W^2`` with ``W = w^2``. A root crosses
the imaginary axis (``w > 0``; ``w = 0`` is impossible since ``q0 = Kx KF Ke Kf > 0``) only
where both quadratics in W share a root, i.e. where their resultant

    R = (q4 q1 - q0 q5)^2 - (q4 q3 - q2 q5)(q2 q1 - q0 q3)

vanishes. Every q_i is affine in KF, so ``R`` is a polynomial in KF whose positive roots
contain the stability boundary (the numeric test in
:mod:`forceimpedance.analysis.stability` picks the right one).

* Equal dynamics: ``R`` has the factor ``Bd (Kd + Ke) - KF Md Ke``, which is eq. 16.
* Ke -> infinity: the leading coefficient of ``R`` in Ke has the factor
  ``Bf Kf Mx - KF Kx Mf^2``: the Ke-independent bound of the general case,
  ``KF < Bf Kf Mx / (Kx Mf^2) = 2 zeta_f w_f^3 / w_x^2`` (``w_f, zeta_f``: contact dynamics,
  ``w_x``: free-space dynamics), which is ``Bd / Md`` when the dynamics are equal. Faster
  free-space dynamics lower it quadratically.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from forceimpedance.controllers.gains import require_force_limited

if TYPE_CHECKING:
    import sympy as sp

    from forceimpedance.controllers.gains import Impedance

SYMBOLS = "M_x B_x K_x M_f B_f K_f K_F K_e"


@functools.cache
def boundary_resultant() -> tuple[sp.Expr, tuple[sp.Symbol, ...]]:
    """The resultant R of the module docstring, built from eq. 14 (cached).

    Returns
    -------
    r : sympy.Expr
        The resultant, expanded.
    symbols : tuple of sympy.Symbol
        ``(Mx, Bx, Kx, Mf, Bf, Kf, KF, Ke)``, all positive.
    """
    import sympy as sp

    mx, bx, kx, mf, bf, kf, kF, ke = syms = sp.symbols(SYMBOLS, positive=True)
    s = sp.Symbol("s")
    a = mx * s**2 + bx * s + kx
    b = mf * s**2 + bf * s + kf
    q = sp.Poly(sp.expand(kf * s * a * b + kf * ke * s * a + kx * kF * ke * b), s)  # eq. 14
    c = [q.coeff_monomial(s**i) for i in range(6)]
    r = (c[4] * c[1] - c[0] * c[5]) ** 2 - (c[4] * c[3] - c[2] * c[5]) * (c[2] * c[1] - c[0] * c[3])
    return sp.expand(r), syms


def equal_dynamics_factor() -> tuple[sp.Expr, tuple[sp.Symbol, ...]]:
    """The factored resultant with Mx=Mf=Md, Bx=Bf=Bd, Kx=Kf=Kd (contains eq. 16).

    Returns
    -------
    r : sympy.Expr
        The factored resultant; one factor is ``Bd (Kd + Ke) - KF Md Ke``.
    symbols : tuple of sympy.Symbol
        ``(Md, Bd, Kd, KF, Ke)``.
    """
    import sympy as sp

    r, (mx, bx, kx, mf, bf, kf, kF, ke) = boundary_resultant()
    md, bd, kd = sp.symbols("M_d B_d K_d", positive=True)
    return sp.factor(r.subs({mx: md, mf: md, bx: bd, bf: bd, kx: kd, kf: kd})), (md, bd, kd, kF, ke)


def ke_infinity_factor() -> tuple[sp.Expr, tuple[sp.Symbol, ...]]:
    """The factored leading coefficient of the resultant in Ke (its KF roots bound KF for
    Ke -> infinity).

    Returns
    -------
    c : sympy.Expr
        The factored coefficient; one factor is ``Bf Kf Mx - KF Kx Mf^2``.
    symbols : tuple of sympy.Symbol
        ``(Mx, Bx, Kx, Mf, Bf, Kf, KF, Ke)``.
    """
    import sympy as sp

    r, syms = boundary_resultant()
    ke = syms[-1]
    return sp.factor(sp.Poly(r, ke).LC()), syms


def kf_bound_ke_infinity(free: Impedance, contact: Impedance, axis: int = 0) -> float:
    """``Bf Kf Mx / (Kx Mf^2)`` [1/s]: the general case's Ke-independent bound (numeric).

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m].
    axis : int
        Axis of the gain sets.

    Returns
    -------
    float
        The bound [1/s]; ``Bd / Md`` with equal dynamics (eq. 16).

    Examples
    --------
    >>> from forceimpedance import paper_impedance
    >>> from forceimpedance.analysis.symbolic import kf_bound_ke_infinity
    >>> imp = paper_impedance(1)
    >>> kf_bound_ke_infinity(imp, imp)  # Bd / Md
    60.0
    """
    require_force_limited(free, contact, "the force-loop analysis", [axis])
    mx, kx = float(free.M[axis]), float(free.K[axis])
    mf, bf, kf = float(contact.M[axis]), float(contact.B[axis]), float(contact.K[axis])
    return bf * kf * mx / (kx * mf * mf)

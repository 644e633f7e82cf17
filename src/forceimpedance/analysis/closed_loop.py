"""Transfer functions of the paper (eqs. 4-15), for one axis, with an ideal inner loop.

Polynomials are numpy coefficient arrays, highest power first. ``A(s) = Mx s^2 + Bx s + Kx``
(free-space dynamics), ``B(s) = Mf s^2 + Bf s + Kf`` (contact dynamics).
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from forceimpedance import _validate as v
from forceimpedance.controllers.gains import Impedance


def _axis(imp: Impedance, axis: int) -> tuple[float, float, float]:
    if not 0 <= axis < imp.n_axes:
        raise v.ParameterError(f"axis must be in 0..{imp.n_axes - 1}, got {axis!r}")
    return float(imp.M[axis]), float(imp.B[axis]), float(imp.K[axis])


def impedance_poly(imp: Impedance, axis: int = 0) -> np.ndarray:
    """``M s^2 + B s + K`` (A(s) or B(s))."""
    m, b, k = _axis(imp, axis)
    return np.array([m, b, k])


def admittance(imp: Impedance, axis: int = 0) -> ct.TransferFunction:
    """``Gf(s) = 1 / (M s^2 + B s + K)``: eq. 4 (Md, Bd, Kd) or eq. 5 (Mf, Bf, Kf)."""
    return ct.tf([1.0], impedance_poly(imp, axis))


def gx(free: Impedance, axis: int = 0) -> ct.TransferFunction:
    """``Gx(s) = Kx / (Mx s^2 + Bx s + Kx)`` (eq. 9)."""
    m, b, k = _axis(free, axis)
    return ct.tf([k], [m, b, k])


@dataclass(frozen=True)
class ClosedLoop:
    """Eq. 10: ``X = (PX Xd + PF Fd + PE Xe) / QX``, force loop active, elastic environment."""

    PX: np.ndarray
    PF: np.ndarray
    PE: np.ndarray
    QX: np.ndarray

    @property
    def from_xd(self) -> ct.TransferFunction:
        return ct.tf(self.PX, self.QX)

    @property
    def from_fd(self) -> ct.TransferFunction:
        return ct.tf(self.PF, self.QX)

    @property
    def from_xe(self) -> ct.TransferFunction:
        return ct.tf(self.PE, self.QX)

    def poles(self) -> np.ndarray:
        """Roots of QX, sorted by real part, most unstable first."""
        r = np.roots(self.QX)
        return r[np.argsort(-r.real, kind="stable")]

    def is_stable(self) -> bool:
        return bool(np.all(self.poles().real < 0.0))


def closed_loop(
    free: Impedance, contact: Impedance, KF: float, Ke: float, axis: int = 0
) -> ClosedLoop:
    """Polynomials of eqs. 11-14 for the general case (quintic QX)."""
    KF = v.positive("KF", KF)
    Ke = v.positive("Ke", Ke)
    a = impedance_poly(free, axis)
    b = impedance_poly(contact, axis)
    kx = a[2]
    kf = b[2]
    s = np.array([1.0, 0.0])
    sab = np.polymul(s, np.polymul(a, b))
    PX = kf * sab  # eq. 11
    PF = KF * kx * b  # eq. 12
    PE = np.polyadd(KF * kx * Ke * b, Ke * kf * np.polymul(s, a))  # eq. 13
    QX = np.polyadd(np.polyadd(kf * sab, kf * Ke * np.polymul(s, a)), kx * KF * Ke * b)  # eq. 14
    return ClosedLoop(PX, PF, PE, QX)


def closed_loop_equal(imp: Impedance, KF: float, Ke: float, axis: int = 0) -> ClosedLoop:
    """Eq. 15: equal free-space and contact dynamics (Fig. 5), cubic denominator."""
    KF = v.positive("KF", KF)
    Ke = v.positive("Ke", Ke)
    m, b, k = _axis(imp, axis)
    q = np.array([m, b, k + Ke, KF * Ke])  # eq. 15 denominator
    px = np.polymul([m, b, k], [1.0, 0.0])
    return ClosedLoop(px, np.array([KF]), np.array([Ke, KF * Ke]), q)


def static_force(displacement, Kd: float, fd: float, alpha: float, Ke: float = np.inf):
    """Static force-displacement relation of Fig. 3 [N].

    ``displacement`` [m] of the reference into the environment; ``Kd`` [N/m] the desired
    stiffness; the force grows with the series stiffness ``Kd Ke / (Kd + Ke)`` (``Kd`` for a
    rigid environment, as in the figure) and saturates at ``fd`` and ``-alpha fd``. The
    negative branch needs a "pulling" (bilateral) environment.
    """
    Kd = v.positive("Kd", Kd)
    fd = v.nonnegative("fd", fd)
    alpha = v.nonnegative("alpha", alpha)
    ks = Kd if np.isinf(Ke) else Kd * v.positive("Ke", Ke) / (Kd + Ke)
    return np.clip(ks * np.asarray(displacement, dtype=float), -alpha * fd, fd)

"""Transfer functions of the paper (eqs. 4-15), for one axis, with an ideal inner loop.

Polynomials are numpy coefficient arrays, highest power first. ``A(s) = Mx s^2 + Bx s + Kx``
(free-space dynamics), ``B(s) = Mf s^2 + Bf s + Kf`` (contact dynamics).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.controllers.gains import Impedance, require_force_limited

if TYPE_CHECKING:  # python-control is imported where a transfer function is built
    import control as ct


def _axis(imp: Impedance, axis: int) -> tuple[float, float, float]:
    if not 0 <= axis < imp.n_axes:
        raise v.ParameterError(f"axis must be in 0..{imp.n_axes - 1}, got {axis!r}")
    return float(imp.M[axis]), float(imp.B[axis]), float(imp.K[axis])


def same_axes(free: Impedance, contact: Impedance) -> None:
    """Require the free-space and contact gain sets of an analysis to have the same number
    of axes (the analysis reads one axis of both: a set of 1 beside a set of 3 is a
    mistake, not a broadcast; ``Impedance.broadcast(n)`` makes one of n).

    Parameters
    ----------
    free, contact : Impedance
        The two gain sets [kg, N s/m, N/m].

    Raises
    ------
    ParameterError
        If their numbers of axes differ (the message names both).
    """
    if free.n_axes != contact.n_axes:
        raise v.ParameterError(
            f"free and contact must have the same number of axes, got free with "
            f"{free.n_axes} and contact with {contact.n_axes} (Impedance.broadcast(n) "
            "gives a set n axes)"
        )


def impedance_poly(imp: Impedance, axis: int = 0) -> np.ndarray:
    """``M s^2 + B s + K`` (A(s) or B(s)) of one axis.

    Parameters
    ----------
    imp : Impedance
        The gain set [kg, N s/m, N/m].
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    np.ndarray
        ``[M, B, K]``, highest power first.

    Raises
    ------
    ParameterError
        If ``axis`` is out of range.
    """
    m, b, k = _axis(imp, axis)
    return np.array([m, b, k])


def admittance(imp: Impedance, axis: int = 0) -> ct.TransferFunction:
    """``Gf(s) = 1 / (M s^2 + B s + K)``: eq. 4 (Md, Bd, Kd) or eq. 5 (Mf, Bf, Kf).

    Parameters
    ----------
    imp : Impedance
        The desired impedance (eq. 4) or the contact dynamics (eq. 5) [kg, N s/m, N/m].
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    control.TransferFunction
        Displacement [m] per force [N].
    """
    import control as ct

    return ct.tf([1.0], impedance_poly(imp, axis))


def gx(free: Impedance, axis: int = 0) -> ct.TransferFunction:
    """``Gx(s) = Kx / (Mx s^2 + Bx s + Kx)`` (eq. 9): how the force loop's ``u`` moves x.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m].
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    control.TransferFunction
        Position [m] per ``u`` [m].
    """
    import control as ct

    m, b, k = _axis(free, axis)
    return ct.tf([k], [m, b, k])


@dataclass(frozen=True)
class ClosedLoop:
    """Eq. 10: ``X = (PX Xd + PF Fd + PE Xe) / QX``, force loop active, elastic environment.

    Polynomials in s as coefficient arrays, highest power first.

    Parameters
    ----------
    PX : np.ndarray
        Numerator from the desired position ``Xd`` (eq. 11).
    PF : np.ndarray
        Numerator from the force limit ``Fd`` (eq. 12), position [m] per force [N].
    PE : np.ndarray
        Numerator from the surface position ``Xe`` (eq. 13).
    QX : np.ndarray
        Characteristic polynomial (eq. 14; eq. 15's cubic with equal dynamics).
    """

    PX: np.ndarray
    PF: np.ndarray
    PE: np.ndarray
    QX: np.ndarray

    @property
    def from_xd(self) -> ct.TransferFunction:
        """``X / Xd = PX / QX`` [m/m]."""
        import control as ct

        return ct.tf(self.PX, self.QX)

    @property
    def from_fd(self) -> ct.TransferFunction:
        """``X / Fd = PF / QX`` [m/N]."""
        import control as ct

        return ct.tf(self.PF, self.QX)

    @property
    def from_xe(self) -> ct.TransferFunction:
        """``X / Xe = PE / QX`` [m/m]."""
        import control as ct

        return ct.tf(self.PE, self.QX)

    def poles(self) -> np.ndarray:
        """Roots of QX, sorted by real part, most unstable first."""
        r = np.roots(self.QX)
        return r[np.argsort(-r.real, kind="stable")]

    def is_stable(self) -> bool:
        """True when every pole has a negative real part."""
        return bool(np.all(self.poles().real < 0.0))


def closed_loop(
    free: Impedance, contact: Impedance, KF: float, Ke: float, axis: int = 0
) -> ClosedLoop:
    """Polynomials of eqs. 11-14 for the general case (quintic QX).

    Different free-space and contact dynamics, an ideal inner loop, the force loop active
    (push integrator off its clamp) and an elastic environment ``fe = Ke (x - xe)``.

    Parameters
    ----------
    free : Impedance
        Free-space dynamics ``Mx, Bx, Kx`` [kg, N s/m, N/m], ``A(s)``.
    contact : Impedance
        Contact dynamics ``Mf, Bf, Kf`` [kg, N s/m, N/m], ``B(s)``.
    KF : float
        Force-loop integral gain [1/s], > 0.
    Ke : float
        Environment stiffness [N/m], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    ClosedLoop

    Raises
    ------
    ParameterError
        If ``KF`` or ``Ke`` is not > 0 or ``axis`` is out of range.

    See Also
    --------
    closed_loop_equal : the cubic of eq. 15 for equal dynamics.

    Examples
    --------
    >>> from forceimpedance import paper_impedance
    >>> from forceimpedance.analysis import closed_loop
    >>> imp = paper_impedance(1)
    >>> cl = closed_loop(imp, imp, KF=40.0, Ke=2e6)
    >>> cl.QX.size - 1, cl.is_stable()  # a quintic
    (5, True)
    >>> closed_loop(imp, imp, KF=70.0, Ke=2e6).is_stable()  # beyond eq. 16's 65.4 1/s
    False
    """
    KF = v.positive("KF", KF)
    Ke = v.positive("Ke", Ke)
    same_axes(free, contact)
    require_force_limited(free, contact, "the force-loop analysis", [axis])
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
    """Eq. 15: equal free-space and contact dynamics (Fig. 5), cubic denominator.

    ``X = [(Md s^2 + Bd s + Kd) s Xd + KF Fd + (KF Ke + s Ke) Xe] /
    [Md s^3 + Bd s^2 + (Kd + Ke) s + KF Ke]`` (ideal inner loop, force loop active).

    Parameters
    ----------
    imp : Impedance
        The dynamics ``Md, Bd, Kd`` [kg, N s/m, N/m] (``Mx = Mf``, ``Bx = Bf``,
        ``Kx = Kf``).
    KF : float
        Force-loop integral gain [1/s], > 0.
    Ke : float
        Environment stiffness [N/m], > 0.
    axis : int
        Axis of the gain sets, 0 .. n_axes - 1.

    Returns
    -------
    ClosedLoop

    Raises
    ------
    ParameterError
        If ``KF`` or ``Ke`` is not > 0 or ``axis`` is out of range.

    Examples
    --------
    >>> from forceimpedance import paper_impedance
    >>> from forceimpedance.analysis import closed_loop_equal
    >>> cl = closed_loop_equal(paper_impedance(1), KF=40.0, Ke=2e6)
    >>> cl.QX  # Md s^3 + Bd s^2 + (Kd + Ke) s + KF Ke
    array([2.00e+02, 1.20e+04, 2.18e+06, 8.00e+07])
    >>> float(cl.from_fd.dcgain()), float(cl.from_xe.dcgain())  # x -> xe + fd / Ke
    (5e-07, 1.0)
    >>> cl.poles().round(2)
    array([-10.18+99.95j, -10.18-99.95j, -39.63 +0.j  ])
    """
    KF = v.positive("KF", KF)
    Ke = v.positive("Ke", Ke)
    m, b, k = _axis(imp, axis)
    q = np.array([m, b, k + Ke, KF * Ke])  # eq. 15 denominator
    px = np.polymul([m, b, k], [1.0, 0.0])
    return ClosedLoop(px, np.array([KF]), np.array([Ke, KF * Ke]), q)


def static_force(
    displacement: float | np.ndarray, Kd: float, fd: float, alpha: float, Ke: float = np.inf
) -> np.ndarray:
    """Static force-displacement relation of Fig. 3 [N].

    The force grows with the series stiffness ``Kd Ke / (Kd + Ke)`` (``Kd`` for a rigid
    environment, as in the figure) and saturates at ``fd`` and ``-alpha fd``. The negative
    branch needs a "pulling" (bilateral) environment.

    Parameters
    ----------
    displacement : float or np.ndarray
        Displacement of the reference into the environment [m].
    Kd : float
        Desired stiffness [N/m], > 0.
    fd : float
        Force limit [N], >= 0.
    alpha : float
        Pulling limit factor [-], >= 0.
    Ke : float
        Environment stiffness [N/m], > 0 (default inf: rigid).

    Returns
    -------
    np.ndarray
        Static contact force [N], shaped as ``displacement``.

    Raises
    ------
    ParameterError
        If a gain is out of range.

    Examples
    --------
    >>> from forceimpedance.analysis import static_force
    >>> static_force([-1e-3, 1e-4, 1e-3], Kd=1.8e5, fd=100.0, alpha=0.25)
    array([-25.,  18., 100.])
    """
    Kd = v.positive("Kd", Kd)
    fd = v.nonnegative("fd", fd)
    alpha = v.nonnegative("alpha", alpha)
    ks = Kd if np.isinf(Ke) else Kd * v.positive("Ke", Ke) / (Kd + Ke)
    return np.clip(ks * np.asarray(displacement, dtype=float), -alpha * fd, fd)

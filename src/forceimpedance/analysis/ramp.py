"""A part that stiffens under a held, capped contact: the force's excess over the cap.

The reference is held at a penetration ``s`` past the surface whose static force exceeds
the limit, so the force loop (eq. 8) holds the force at fd; then the part's stiffness
``Ke(t)`` rises. On the time scale of the force loop (slow against the contact mode, an
ideal inner loop) one axis of the paper's law is quasi-static::

    fe = Ks(t) (s + u),   Ks = Kd Ke / (Kd + Ke)      (the impedance in series with the part)
    u' = (KF / Kd) (fd - fe)                          (the active push integrator)

so the excess ``e = fe - fd`` obeys the first-order equation::

    e' = r (fd + e) - lam e,    r = Ks' / Ks = (Ke' / Ke) Kd / (Kd + Ke),
                                lam = KF Ks / Kd = KF Ke / (Kd + Ke)

``lam`` is the loop's bandwidth [1/s] and ``r`` the relative rate of the series stiffness
[1/s]: the ramp is an input of rate ``r fd`` [N/s] that the loop removes at ``lam``. Its
quasi-steady excess is ``e* = fd r / (lam - r)`` (rate over bandwidth, for ``r << lam``),
which for a rate ``kappa = Ke'`` [N/m/s] is::

    e* = fd kappa Kd / (KF Ke^2 - kappa Kd)            (while KF Ke^2 > kappa Kd)

The bound: from a settled cap (``e = 0``) the excess never exceeds the largest ``e*`` over
the ramp (:func:`ramp_excess_bound`): wherever ``e`` reaches that largest value,
``e' = (lam - r)(e* - e) <= 0``. For a linear or geometric ramp ``e*`` falls as the part
stiffens, so the largest is at the ramp's start.

**Not observable.** With the tool regulated (held still at the cap) a part that stiffens
and a surface that comes toward the tool give the same force and position: ``Ke(t) p`` at
a fixed penetration ``p`` is ``Ke0 (x - xe(t))`` with ``xe(t) = x - p Ke(t) / Ke0``. No law
that reads force and position can tell them apart; the paper's law does not try (it reacts
to the force error alone), so the bound is the same for both readings. The
stiffness-adaptive law (``force_impedance_adaptive``) schedules its integrator on an
estimate of Ke: :func:`ramp_excess_bound` with its bandwidth ``lam`` in place of the
paper's bounds it while the loop is first order in the same way (its feed-forwards of the
surface's motion and the lead are outside this model); ``tests/test_ramp_bound.py``
reports its measured excess against the paper's bound.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.errors import ParameterError


def quasi_steady_excess(
    fd: float, kd: float, KF: float, ke, ke_rate, lam: float | None = None
) -> np.ndarray:
    """The quasi-steady excess ``e* = fd r / (lam - r)`` of a capped contact on a part
    stiffening at ``ke_rate`` (module docstring).

    Parameters
    ----------
    fd : float
        The force limit [N], >= 0.
    kd : float
        The contact stiffness Kd (Kf) of the impedance [N/m], > 0.
    KF : float
        The force loop's integral gain [1/s], > 0 (the paper's law).
    ke : array_like
        The part's stiffness [N/m], > 0.
    ke_rate : array_like
        Its rate dKe/dt [N/m/s], >= 0.
    lam : float, optional
        The force loop's bandwidth [1/s] if not the paper's ``KF Ke / (Kd + Ke)`` (a law
        with another schedule).

    Returns
    -------
    np.ndarray
        The excess over fd [N]; inf where the ramp is at least as fast as the loop
        (``r >= lam``: the loop does not hold the cap).

    Raises
    ------
    ParameterError
        If a gain or stiffness is not > 0, fd or a rate negative.
    """
    fd = v.nonnegative("fd", fd)
    kd = v.stiffness("kd", kd)
    KF = v.positive("KF", KF)
    ke = np.asarray(ke, dtype=float)
    rate = np.asarray(ke_rate, dtype=float)
    if not (np.all(np.isfinite(ke)) and np.all(ke > 0.0)):
        raise ParameterError(f"ke must be > 0 N/m, got {ke!r}")
    if not (np.all(np.isfinite(rate)) and np.all(rate >= 0.0)):
        raise ParameterError(f"ke_rate must be >= 0 N/m/s (a part that stiffens), got {rate!r}")
    r = rate / ke * kd / (kd + ke)
    bw = KF * ke / (kd + ke) if lam is None else np.full_like(ke, v.positive("lam", lam))
    with np.errstate(divide="ignore"):
        return np.where(r < bw, fd * r / np.maximum(bw - r, 1e-300), np.inf)


def ramp_excess_bound(
    fd: float,
    kd: float,
    KF: float,
    ke_of_t: Callable[[np.ndarray], np.ndarray],
    t0: float,
    t1: float,
    n: int = 2001,
    lam: float | None = None,
) -> float:
    """The bound of the force's excess over fd while the part stiffens as ``ke_of_t`` from
    ``t0`` to ``t1``, the cap settled at ``t0``: the largest quasi-steady excess over the
    ramp (:func:`quasi_steady_excess`, module docstring).

    Parameters
    ----------
    fd : float
        The force limit [N].
    kd : float
        The impedance's contact stiffness [N/m].
    KF : float
        The force loop's integral gain [1/s].
    ke_of_t : callable
        ``ke_of_t(t) -> Ke`` [N/m] on an array of times [s], nondecreasing.
    t0, t1 : float
        The ramp's start and end [s].
    n : int
        Samples of the ramp (the rate by central differences).
    lam : float, optional
        The loop's bandwidth [1/s] if not the paper's.

    Returns
    -------
    float
        The bound [N] (inf when the ramp outruns the loop somewhere).

    Raises
    ------
    ParameterError
        If ``t1 <= t0``, the stiffness falls or a parameter is out of range.
    """
    if not t1 > t0:
        raise ParameterError(f"t1 must be > t0, got t0 = {t0!r}, t1 = {t1!r} s")
    t = np.linspace(t0, t1, int(n))
    ke = np.asarray(ke_of_t(t), dtype=float)
    rate = np.gradient(ke, t)
    if np.any(rate < -1e-9 * np.abs(ke).max() / (t1 - t0)):
        raise ParameterError("ke_of_t must not decrease over [t0, t1] (a stiffening part)")
    return float(quasi_steady_excess(fd, kd, KF, ke, np.maximum(rate, 0.0), lam).max())


def linear_ramp_excess_bound(fd: float, kd: float, KF: float, ke0: float,
                             ke_rate: float) -> float:  # fmt: skip
    """The bound for a linear ramp from ``ke0`` at ``ke_rate`` [N/m/s]: the quasi-steady
    excess at its start, ``fd kappa Kd / (KF ke0^2 - kappa Kd)`` (it falls as Ke grows).

    Parameters
    ----------
    fd : float
        The force limit [N].
    kd : float
        The impedance's contact stiffness [N/m].
    KF : float
        The force loop's integral gain [1/s].
    ke0 : float
        The part's stiffness when the ramp starts [N/m].
    ke_rate : float
        dKe/dt [N/m/s], >= 0.

    Returns
    -------
    float
        The bound [N] (inf when ``kappa Kd >= KF ke0^2``).
    """
    return float(quasi_steady_excess(fd, kd, KF, ke0, ke_rate))

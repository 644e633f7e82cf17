"""Stability of the force loop: Routh-Hurwitz table, eq. 16, and the general case."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.closed_loop import (
    closed_loop,
    closed_loop_equal,
    impedance_poly,
    same_axes,
)
from forceimpedance.analysis.discrete import _parts, kf_max_discrete
from forceimpedance.analysis.rcid_axis import _stability as _rcid_stability
from forceimpedance.analysis.rcid_axis import kf_max_rcid
from forceimpedance.controllers.gains import Impedance, require_force_limited
from forceimpedance.errors import ParameterError, StabilityError, StabilityWarning
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.plants.rcid.params import RCIDParams

if TYPE_CHECKING:
    from forceimpedance.controllers.base import Controller

#: Exit status of ``fic stability`` and ``fic design`` when the loop is unstable at the
#: real rates or no stable choice exists (2 is bad input).
EXIT_UNSTABLE = 3

PLANTS = ("1dof", "rcid")
MODELS = ("gaa", "rcid")
ON_UNSTABLE = ("warn", "raise", "ignore")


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
    if inner_loop is None or inner_loop.kind == "ideal":
        num, den = np.array([1.0]), np.array([1.0])
    else:
        tf = inner_loop.transfer_function()
        num = np.asarray(tf.num[0][0], dtype=float)
        den = np.asarray(tf.den[0][0], dtype=float)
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


def _hz(period: float) -> str:
    rate = 1.0 / period
    return f"{rate / 1000:g} kHz" if rate >= 1000 else f"{rate:g} Hz"


@dataclass(frozen=True)
class LoopModel:
    """Where the force loop runs: the rates and the model of what lies under the controller.

    The sampled-loop verdicts (:func:`sampled_kf_max`, :func:`check_controller_stability`,
    :mod:`.verdict`, :mod:`.design`) take one of these; :meth:`for_plant` gives the two
    simulated plants' own.

    Parameters
    ----------
    controller_dt : float
        Controller period Tc [s], in [1e-6, 1], a whole multiple of ``inner_dt`` (default
        2 ms, the paper's 500 Hz).
    inner_dt : float
        Inner acceleration loop period Ti [s], in [1e-6, 1] (default 1 ms, the paper's
        1 kHz).
    inner_loop : InnerLoop
        ``Gaa(s)`` of the 1-dof model (default ideal, the 1-dof suite's); not used by the
        RCID model.
    delay : bool
        One inner period of computation delay (1-dof model only).
    model : {"gaa", "rcid"}
        ``"gaa"``: the inner loop as ``Gaa(s)`` under a double integrator
        (:mod:`.discrete`, the 1-dof plant); ``"rcid"``: one RCID axis with its actuators,
        force feedforward, reference filter and observer (:mod:`.rcid_axis`).
    rcid_params : RCIDParams, optional
        The RCID's parameters for ``model="rcid"`` (default ones).

    Raises
    ------
    ParameterError
        If a period is not in [1e-6, 1] s, ``controller_dt`` is not a whole multiple of
        ``inner_dt``, ``model`` is unknown, or ``delay`` is asked of the RCID model.

    Examples
    --------
    >>> from forceimpedance.analysis.stability import LoopModel
    >>> LoopModel().describe()
    '500 Hz controller, 1 kHz ideal inner loop (1-dof model)'
    >>> LoopModel.for_plant("rcid", controller_dt=1e-3).describe()
    '1 kHz controller, 1 kHz RCID inner loop (RCID axis model)'
    """

    controller_dt: float = 2e-3
    inner_dt: float = 1e-3
    inner_loop: InnerLoop = field(default_factory=lambda: InnerLoop("ideal"))
    delay: bool = False
    model: str = "gaa"
    rcid_params: RCIDParams | None = None

    def __post_init__(self):
        if self.model not in MODELS:
            raise ParameterError(f"model must be one of {', '.join(MODELS)}, got {self.model!r}")
        object.__setattr__(self, "controller_dt", v.period("controller_dt", self.controller_dt))
        object.__setattr__(self, "inner_dt", v.period("inner_dt", self.inner_dt))
        v.whole_multiple("controller_dt", self.controller_dt, "inner_dt", self.inner_dt)
        if not isinstance(self.inner_loop, InnerLoop):
            raise ParameterError(f"inner_loop must be an InnerLoop, got {self.inner_loop!r}")
        if self.model == "rcid" and self.delay:
            raise ParameterError(
                "delay applies to the 1-dof model (model='gaa'); the RCID model has its own "
                "timing (measurement at the tick, actuator lag)"
            )

    @classmethod
    def for_plant(cls, plant: str, controller_dt: float = 2e-3, inner_dt: float = 1e-3,
                  inner_loop: InnerLoop | None = None, delay: bool = False,
                  rcid_params: RCIDParams | None = None) -> LoopModel:  # fmt: skip
        """The model of a simulated plant: ``"1dof"`` (``Gaa(s)``, default ideal) or
        ``"rcid"`` (the RCID axis model).

        Parameters
        ----------
        plant : {"1dof", "rcid"}
            Which plant.
        controller_dt, inner_dt : float
            Controller and inner-loop periods [s] (default 2 ms and 1 ms, both plants').
        inner_loop : InnerLoop, optional
            ``Gaa(s)`` for the 1-dof plant (default ideal).
        delay : bool
            One inner period of computation delay (1-dof only).
        rcid_params : RCIDParams, optional
            The RCID's parameters (default ones).

        Returns
        -------
        LoopModel
            The model.

        Raises
        ------
        ParameterError
            If ``plant`` is unknown or a value is out of range.
        """
        if plant not in PLANTS:
            raise ParameterError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        inner = inner_loop or InnerLoop("ideal")
        model = "gaa" if plant == "1dof" else "rcid"
        return cls(controller_dt, inner_dt, inner, delay, model, rcid_params)

    def with_rates(self, controller_dt: float, inner_dt: float) -> LoopModel:
        """The same model at other rates.

        Parameters
        ----------
        controller_dt, inner_dt : float
            Controller and inner-loop periods [s].

        Returns
        -------
        LoopModel
            A copy with the new periods.
        """
        return LoopModel(controller_dt, inner_dt, self.inner_loop, self.delay, self.model,
                         self.rcid_params)  # fmt: skip

    def describe(self) -> str:
        """One line: the rates and the model."""
        if self.model == "rcid":
            inner, what = "RCID inner loop", "RCID axis model"
        else:
            il = self.inner_loop
            inner = (
                "ideal inner loop"
                if il.kind == "ideal"
                else f"{il.kind.replace('_', ' ')} inner loop at {il.bandwidth:g} rad/s"
            )
            what = "1-dof model" + (", one inner period of delay" if self.delay else "")
        return f"{_hz(self.controller_dt)} controller, {_hz(self.inner_dt)} {inner} ({what})"

    def as_dict(self) -> dict:
        """JSON-ready: periods [s], rates [Hz], the model and the inner loop."""
        return {
            "model": self.model,
            "controller_dt": self.controller_dt,
            "inner_dt": self.inner_dt,
            "controller_rate_hz": 1.0 / self.controller_dt,
            "inner_rate_hz": 1.0 / self.inner_dt,
            "inner_loop": self.inner_loop.kind if self.model == "gaa" else "rcid",
            "inner_bandwidth": self.inner_loop.bandwidth if self.model == "gaa" else None,
            "delay": self.delay,
        }


def sampled_kf_max(free: Impedance, contact: Impedance, Ke: float, loop: LoopModel | None = None,
                   axis: int = 0) -> float:  # fmt: skip
    """Largest stable KF [1/s] of the sampled loop at the real rates.

    :func:`.discrete.kf_max_discrete` (``model="gaa"``) or :func:`.rcid_axis.kf_max_rcid`
    (``model="rcid"``; ``axis`` is then the RCID's task axis, 0..2, of the gain sets).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    Ke : float
        Surface stiffness [N/m], > 0.
    loop : LoopModel, optional
        Rates and model (default: :class:`LoopModel`'s, the 1-dof plant at 500 Hz / 1 kHz).
    axis : int
        Axis of the gain sets.

    Returns
    -------
    float
        The bound [1/s]; 0 when no positive KF is stable.

    Raises
    ------
    ParameterError
        If ``Ke`` is not > 0 or the rates are inconsistent.

    Examples
    --------
    The issue's example: 5e6 N/m, paper gains, ideal inner loop, 1 kHz controller.

    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis.stability import LoopModel, sampled_kf_max
    >>> imp = fi.paper_impedance(1)
    >>> round(sampled_kf_max(imp, imp, 5e6, LoopModel(controller_dt=1e-3)), 1)
    48.2
    """
    loop = loop or LoopModel()
    if loop.model == "rcid":
        rcid_axis = axis if free.n_axes > 1 or contact.n_axes > 1 else 2
        if rcid_axis > 2:
            raise ParameterError(
                f"the RCID axis model covers the translational axes 0..2, got axis {axis}"
            )
        return kf_max_rcid(_one_axis(free, axis), _one_axis(contact, axis), Ke,
                           loop.rcid_params, loop.controller_dt, loop.inner_dt,
                           rcid_axis)  # fmt: skip
    return kf_max_discrete(free, contact, Ke, loop.controller_dt, loop.inner_dt, loop.inner_loop,
                           loop.delay, axis)  # fmt: skip


def _one_axis(imp: Impedance, axis: int) -> Impedance:
    return imp if imp.n_axes == 1 else Impedance(imp.M[axis], imp.B[axis], imp.K[axis])


def sampled_stable(free: Impedance, contact: Impedance, KF: float, Ke: float,
                   loop: LoopModel | None = None, axis: int = 0) -> bool:  # fmt: skip
    """Whether the sampled loop is stable at this KF (one eigenvalue problem; cheaper than
    the bound :func:`sampled_kf_max`).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    KF : float
        Force-loop gain [1/s], > 0.
    Ke : float
        Surface stiffness [N/m], > 0.
    loop : LoopModel, optional
        Rates and model (default :class:`LoopModel`'s).
    axis : int
        Axis of the gain sets (RCID model: its task axis, 0..2).

    Returns
    -------
    bool
        Every closed-loop eigenvalue inside the unit circle.
    """
    loop = loop or LoopModel()
    KF = v.positive("KF", KF)
    if loop.model == "rcid":
        rcid_axis = axis if free.n_axes > 1 or contact.n_axes > 1 else 2
        stable, _ = _rcid_stability(_one_axis(free, axis), _one_axis(contact, axis), Ke,
                                    loop.rcid_params, loop.controller_dt, loop.inner_dt,
                                    rcid_axis)  # fmt: skip
        return stable(KF)
    parts = _parts(free, contact, Ke, loop.controller_dt, loop.inner_dt, loop.inner_loop,
                   loop.delay, axis)  # fmt: skip
    return parts.stable(KF)


def stiffness_grid(Ke, n: int = 9) -> np.ndarray:
    """The stiffnesses a check covers: one value, or ``n`` log-spaced points of a range.

    Parameters
    ----------
    Ke : float or (float, float)
        A stiffness [N/m] or a range ``(ke_min, ke_max)`` [N/m], ``0 < ke_min <= ke_max``.
    n : int
        Points of a range, 2..400.

    Returns
    -------
    np.ndarray
        The stiffnesses [N/m].

    Raises
    ------
    ParameterError
        If a stiffness is not > 0 or the range is inverted.
    """
    if np.ndim(Ke) == 0:
        return np.array([v.positive("Ke", Ke)])
    if len(Ke) != 2:
        raise ParameterError(f"Ke must be a number or a (min, max) pair [N/m], got {Ke!r}")
    lo, hi = v.positive("Ke_min", Ke[0]), v.positive("Ke_max", Ke[1])
    if hi < lo:
        raise ParameterError(f"Ke_max ({hi:g}) must be >= Ke_min ({lo:g})")
    if not 2 <= int(n) <= 400:
        raise ParameterError(f"n must be in 2..400, got {n!r}")
    return np.geomspace(lo, hi, int(n)) if hi > lo else np.array([lo])


AXIS_NAMES = ("x", "y", "z", "rx", "ry", "rz")  # of a 6-axis (task-space) gain set


def check_controller_stability(
    controller: Controller,
    Ke: float | tuple[float, float],
    inner_loop: InnerLoop | None = None,
    stacklevel: int | None = None,
    *,
    inner_dt: float = 1e-3,
    delay: bool = False,
    plant: str = "1dof",
    rcid_params: RCIDParams | None = None,
    sampled: bool = True,
    on_unstable: str = "warn",
    n: int = 9,
    axes: Sequence[int] | None = None,
) -> bool:
    """Check each axis's force-loop gain against the stability bound at the real rates.

    By default the bound is that of the sampled loop (:func:`sampled_kf_max`): the
    controller's own period, the inner loop (``Gaa(s)`` on the 1-dof plant, or the RCID
    axis model) at ``inner_dt``, and the optional computation delay; ``sampled=False``
    uses the continuous-time bound :func:`kf_max` instead (the paper's eq. 16 and its
    general case, which the sampling can only lower). ``Ke`` may be one stiffness or a
    range, checked on ``n`` log-spaced points. This is the one pre-run check: the demo
    task and, through :func:`forceimpedance.studies.stability_check.check_rcid`, every RCID
    run of ``fic run`` and ``fic reproduce`` use it (``--strict``: ``on_unstable="raise"``).

    Parameters
    ----------
    controller : Controller
        Any controller; one without a force loop is not checked.
    Ke : float or (float, float)
        Environment stiffness [N/m], > 0, or a range ``(ke_min, ke_max)``.
    inner_loop : InnerLoop, optional
        The 1-dof inner-loop model (default: ideal).
    stacklevel : int, optional
        Where the warning points, as in :func:`warnings.warn` but counted from the caller:
        1 is the line calling this function, 2 the line calling that caller; default: the
        first line outside forceimpedance (the user's call, through any of its functions).
    inner_dt : float
        Inner-loop period [s] (default 1 ms); the controller's period must be a whole
        multiple of it.
    delay : bool
        One inner period of computation delay (1-dof plant).
    plant : {"1dof", "rcid"}
        Which model of the loop (:meth:`LoopModel.for_plant`); ``"rcid"`` checks the
        translational axes only.
    rcid_params : RCIDParams, optional
        The RCID's parameters (``plant="rcid"``).
    sampled : bool
        True (default): the sampled loop; False: continuous time.
    on_unstable : {"warn", "raise", "ignore"}
        What an axis beyond its bound does: a :class:`~forceimpedance.StabilityWarning`
        per axis (default), a :class:`~forceimpedance.StabilityError` naming every such
        axis (the command line's ``--strict``: exit status 3), or nothing (the return
        value only).
    n : int
        Points of a stiffness range, 2..400.
    axes : sequence of int, optional
        The axes to check (default: every axis; the RCID model: the translational ones).
        An RCID run checks its normal axis only, ``(2,)``: the surface's stiffness acts
        along it.

    Returns
    -------
    bool
        True when every axis is inside its bound at every stiffness checked.

    Raises
    ------
    ParameterError
        If ``Ke``, an axis or an option is out of range.
    StabilityError
        With ``on_unstable="raise"``, if an axis is at or beyond its bound.

    Warns
    -----
    StabilityWarning
        For each axis whose ``KF`` is at or beyond its bound (``on_unstable="warn"``),
        naming the bound, the stiffness and the rates.

    Examples
    --------
    >>> import warnings
    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis import check_controller_stability
    >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    >>> check_controller_stability(ctrl, Ke=2e6)  # 40 < 52.04 1/s at 500 Hz / 1 kHz
    True
    >>> check_controller_stability(ctrl, Ke=2e6, sampled=False)  # 40 < 65.4 1/s (eq. 16)
    True
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     ok = check_controller_stability(ctrl, Ke=2e6, inner_loop=fi.InnerLoop())
    >>> ok, caught[0].category.__name__  # 40 > 6.16 1/s with a 400 rad/s inner loop
    (False, 'StabilityWarning')
    >>> check_controller_stability(ctrl, Ke=(1e3, 1e7), on_unstable="ignore")  # 10.2 at 1e7
    False
    """
    if on_unstable not in ON_UNSTABLE:
        raise ParameterError(
            f"on_unstable must be one of {', '.join(ON_UNSTABLE)}, got {on_unstable!r}"
        )
    grid = stiffness_grid(Ke, n)
    if controller.force_loop is None:
        return True
    loop = LoopModel.for_plant(plant, controller.period, inner_dt, inner_loop, delay, rcid_params)
    if sampled:
        where, kind = loop.describe(), "sampled-loop"
    else:
        inner = loop.inner_loop
        where, kind = "continuous time, " + (
            "ideal inner loop"
            if inner.kind == "ideal"
            else f"{inner.kind} inner loop at {inner.bandwidth:g} rad/s"
        ), "continuous-time"
    n_check = controller.n_axes if not (sampled and loop.model == "rcid") else min(
        3, controller.n_axes)  # fmt: skip
    if axes is None:
        axes = range(n_check)
    for i in axes:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n_check:
            raise ParameterError(f"axes must hold axes 0..{n_check - 1}, got {i!r}")
    problems = []
    for i in axes:
        KF = float(controller.force_loop.KF[i])
        if KF == 0.0:
            continue  # no force loop on this axis: nothing to bound
        worst, ke_worst = math.inf, float(grid[0])
        for ke in grid:
            if sampled:
                bound = sampled_kf_max(controller.free, controller.contact, ke, loop, i)
            else:
                bound = kf_max(controller.free, controller.contact, ke, i, loop.inner_loop)
            if bound < worst:
                worst, ke_worst = bound, float(ke)
        if KF < worst:
            continue
        name = f"axis {i}" + (f" ({AXIS_NAMES[i]})" if controller.n_axes == 6 else "")
        span = (
            f"Ke={ke_worst:g} N/m"
            if grid.size == 1
            else f"Ke={ke_worst:g} N/m (worst of {grid[0]:g}..{grid[-1]:g} N/m)"
        )
        if worst > 0.0:
            problems.append(f"KF={KF:g} 1/s on {name} is at or beyond the {kind} bound "
                            f"{worst:.4g} 1/s for {span} ({where}): the contact will "
                            "oscillate")  # fmt: skip
        else:
            problems.append(f"no positive KF is stable on {name} at {span} ({where}): the "
                            "impedance alone is unstable in contact there")  # fmt: skip
    if problems and on_unstable == "raise":
        raise StabilityError("; ".join(problems) + " (refused: strict checking)")
    if on_unstable == "warn":
        for text in problems:
            level = v.user_stacklevel() if stacklevel is None else stacklevel + 1
            warnings.warn(text, StabilityWarning, stacklevel=level)
    return not problems


def checked_controller(cls, stiffness, *args, on_unstable: str = "warn",
                       check: dict | None = None, **kwargs) -> Controller:  # fmt: skip
    """Build a controller and check it against a stiffness range at once.

    ``checked_controller(ForceImpedanceController, (1e3, 1e7), 2e-3, gains, KF=40.0)`` is
    ``ForceImpedanceController(2e-3, gains, KF=40.0)`` followed by
    :func:`check_controller_stability` over the range; with ``on_unstable="raise"`` a
    controller unstable somewhere in the range is never returned.

    Parameters
    ----------
    cls : type
        A controller class (:data:`forceimpedance.controllers.CONTROLLERS`).
    stiffness : float or (float, float)
        Surface stiffness [N/m], or a range ``(ke_min, ke_max)`` [N/m].
    *args, **kwargs
        The class's own arguments.
    on_unstable : {"warn", "raise", "ignore"}
        As for :func:`check_controller_stability`.
    check : dict, optional
        Its other options (``inner_loop``, ``inner_dt`` [s], ``plant`` ...).

    Returns
    -------
    Controller
        The new controller.

    Raises
    ------
    ParameterError
        If an argument is out of range.
    StabilityError
        If ``on_unstable="raise"`` and an axis is beyond its bound somewhere in the range.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis import checked_controller
    >>> checked_controller(fi.ForceImpedanceController, (1e3, 1e7), 2e-3,
    ...                    fi.paper_impedance(1), KF=40.0, on_unstable="raise")
    Traceback (most recent call last):
    ...
    forceimpedance.errors.StabilityError: KF=40 1/s on axis 0 is at or beyond the ...
    """
    ctrl = cls(*args, **kwargs)
    check_controller_stability(ctrl, stiffness, on_unstable=on_unstable,
                               **(check or {}))  # fmt: skip
    return ctrl

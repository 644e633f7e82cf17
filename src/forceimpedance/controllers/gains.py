"""Gain sets of the controllers: frozen, validated, per-axis (diagonal) parameters.

All values in SI units: translational axes in kg, N s/m, N/m; rotational axes in
kg m^2, N m s/rad, N m/rad. A scalar is broadcast over the axes. Axes 0..2 are
translational (x, y, z), axes 3..5 rotational (about x, y, z); a one-axis set is
translational.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs

#: Physical ranges (low, high, unit) of an impedance's inertia M, damping B and stiffness K
#: per kind of axis, checked by :class:`Impedance`. Translational: inertia from a gram (the
#: moving part of a micro-manipulator) to 1000 t; stiffness up to 1e12 N/m, the stiffest
#: contact the analysis studies (a controller stiffer than any contact means nothing);
#: damping up to 1e10 N s/m, the critical damping of 1000 t on 1e12 N/m (2e9) and more.
#: Rotational: the same at a 0.1 m lever arm (x 0.01 m^2), the inertia from 1 g at 1 cm
#: (1e-7 kg m^2). B > 0 and K >= 0 have no other lower bound. Far beyond these ranges
#: (1e-300 kg, 1e300 N/m) the discretised law overflows and every step reports
#: ``F_INVALID``: such values are refused at construction instead.
GAIN_RANGES = {
    "translational": {"M": (1e-3, 1e6, "kg"), "B": (0.0, 1e10, "N s/m"),
                      "K": (0.0, 1e12, "N/m")},
    "rotational": {"M": (1e-7, 1e4, "kg m^2"), "B": (0.0, 1e8, "N m s/rad"),
                   "K": (0.0, 1e10, "N m/rad")},
}  # fmt: skip
ROTATIONAL_FROM = 3  # axes 0..2 translational, 3..5 rotational
#: The smallest stiffness [N/m, N m/rad] on an axis with a force loop (Kx and Kf): the loop
#: integrates ``fe / Kf`` and acts through Kx, and near the float range's end (1e-308 N/m
#: and below, subnormals) its per-period gain ``Tc KF / Kf`` and the products of the
#: analysis overflow to inf and NaN. The floor keeps 200 decades of room from that, and is
#: far below any physical stiffness; 0 stays the admittance axis without a force limit.
FORCE_LOOP_K_MIN = 1e-100


def axis_kind(axis: int) -> str:
    """``"translational"`` for axes 0..2 (x, y, z), ``"rotational"`` for 3..5.

    Parameters
    ----------
    axis : int
        The axis, 0..5.

    Returns
    -------
    str
    """
    return "rotational" if axis >= ROTATIONAL_FROM else "translational"


def _check_range(label: str, letter: str, values: np.ndarray, given: int) -> None:
    """Every axis of M, B or K inside its kind's physical range (:data:`GAIN_RANGES`);
    ``given``: how many values were given (1: one for every axis)."""
    for i, value in enumerate(values):
        kind = axis_kind(i)
        low, high, unit = GAIN_RANGES[kind][letter]
        if low <= value <= high:
            continue
        where = label if given == 1 else f"{label}[{i}]"
        allowed = f"in [{low:g}, {high:g}] {unit}" if low > 0.0 else f"at most {high:g} {unit}"
        axes = f"; the one value applies to axes 0..{values.size - 1}" if where == label and (
            values.size > 1) else ""  # fmt: skip
        raise v.ParameterError(
            f"{where} must be {allowed} on a {kind} axis (physical range{axes}), got "
            f"{float(value)!r}"
        )


#: The largest force-loop gain KF [1/s] a controller takes: the ceiling of the sampled-loop
#: analysis' search (:func:`forceimpedance.analysis.discrete.largest_stable_gain`), 1000 times
#: the fastest sample rate (1 MHz, :data:`forceimpedance._validate.PERIOD_RANGE`): far
#: beyond every stable gain (tens of 1/s on the paper's loops; a runaway force loop is
#: studied up to 1e8), short of what overflows the law (KF = 1e300 commanded -5e296 m/s^2).
KF_MAX = 1e9


def _gain(name: str, value: object) -> float:
    """A force-loop gain [1/s]: finite, >= 0 (0: no force loop on that axis) and at most
    :data:`KF_MAX`."""
    out = v.finite(name, value)
    if out < 0.0:
        raise v.ParameterError(f"{name} must be >= 0 (0: no force loop on that axis), got {out!r}")
    if out > KF_MAX:
        raise v.ParameterError(
            f"{name} must be at most {KF_MAX:g} 1/s (the force loop's integral gain: the "
            f"sampled-loop analysis' ceiling, 1000 x the fastest sample rate), got {out!r}"
        )
    return out


def _stiffness(name: str, value: object) -> float:
    """A stiffness: finite and >= 0 (0: no stiffness)."""
    out = v.finite(name, value)
    if out < 0.0:
        raise v.ParameterError(f"{name} must be >= 0 (0: no stiffness), got {out!r}")
    return out


@strict_kwargs
@dataclass(frozen=True)
class Impedance:
    """Second-order dynamics ``M s^2 + B s + K`` per axis.

    Used for the desired impedance (Md, Bd, Kd, eq. 1), the free-space error dynamics
    (Mx, Bx, Kx, eq. 6) and the contact admittance (Mf, Bf, Kf, eq. 5).

    Each axis is checked against its kind's physical range (:data:`GAIN_RANGES`; axes 0..2
    translational, 3..5 rotational).

    Parameters
    ----------
    M : float or sequence
        Inertia [kg] or [kg m^2], > 0: 1e-3..1e6 kg on a translational axis,
        1e-7..1e4 kg m^2 on a rotational one.
    B : float or sequence
        Damping [N s/m] or [N m s/rad], > 0: at most 1e10 N s/m, or 1e8 N m s/rad.
    K : float or sequence
        Stiffness [N/m] or [N m/rad], > 0, or 0: no stiffness (free-space dynamics of pure
        damping, an admittance axis; a force-limited axis needs ``Kx > 0`` and ``Kf > 0``,
        checked by the controllers); at most 1e12 N/m, or 1e10 N m/rad.
    name : str
        Suffix used in error messages (``"d"`` gives ``Md``, ``Bd``, ``Kd``); not compared.
    labels : tuple of 3 str, optional
        Names of M, B and K in error messages instead (a controller file's
        ``("[admittance] mass", "[admittance] damping", "[admittance] stiffness")``); not
        compared.

    Raises
    ------
    ParameterError
        If a value is not finite and > 0 (``K``: >= 0) or outside its physical range, or
        ``M``, ``B``, ``K`` have different numbers of axes (other than 1, which is
        broadcast).

    Examples
    --------
    >>> import forceimpedance as fi
    >>> imp = fi.Impedance(M=200.0, B=1.2e4, K=1.8e5)
    >>> imp.n_axes, imp.natural_frequency(), imp.damping_ratio()
    (1, array([30.]), array([1.]))
    >>> fi.Impedance(M=[200.0, 1.0], B=[1.2e4, 40.0], K=[1.8e5, 400.0]).n_axes
    2
    """

    M: np.ndarray
    B: np.ndarray
    K: np.ndarray
    name: str = field(default="d", compare=False)
    labels: tuple | None = field(default=None, compare=False)

    def label(self, letter: str) -> str:
        """How error messages name ``letter`` (``"M"``, ``"B"`` or ``"K"``): ``Md``, or the
        given label.

        Parameters
        ----------
        letter : {"M", "B", "K"}
            The quantity.

        Returns
        -------
        str
        """
        if self.labels is not None:
            return self.labels["MBK".index(letter)]
        return f"{letter}{self.name}"

    def __post_init__(self):
        if self.labels is not None and (
            not isinstance(self.labels, tuple) or len(self.labels) != 3
            or not all(isinstance(t, str) for t in self.labels)
        ):  # fmt: skip
            raise v.ParameterError(f"labels must be 3 strings (M, B, K), got {self.labels!r}")
        sizes = []
        for letter in "MBK":
            raw = getattr(self, letter)
            check = _stiffness if letter == "K" else v.positive
            arr = v.axis_vector(self.label(letter), raw, check)
            object.__setattr__(self, letter, arr)
            sizes.append(arr.size)
        n = max(sizes)
        for letter, size in zip("MBK", sizes, strict=True):
            if size not in (1, n):
                raise v.ParameterError(
                    f"{self.label(letter)} has {size} axis values, expected 1 or {n}"
                )
            if size == 1 and n > 1:
                arr = np.full(n, getattr(self, letter)[0])
                arr.setflags(write=False)
                object.__setattr__(self, letter, arr)
        for letter, size in zip("MBK", sizes, strict=True):
            _check_range(self.label(letter), letter, getattr(self, letter), size)

    @property
    def n_axes(self) -> int:
        """Number of axes [-] (1..6)."""
        return int(self.M.size)

    def broadcast(self, n: int) -> Impedance:
        """The same dynamics on ``n`` axes (only from a one-axis set).

        Parameters
        ----------
        n : int
            Number of axes, 1..6.

        Returns
        -------
        Impedance
            ``self`` when it has ``n`` axes already, else a new set.

        Raises
        ------
        ParameterError
            If this set has several axes, but not ``n``.
        """
        if n == self.n_axes:
            return self
        if self.n_axes != 1:
            raise v.ParameterError(
                f"{self.name!r} impedance has {self.n_axes} axes, cannot use it on {n}"
            )
        return Impedance(
            np.full(n, self.M[0]), np.full(n, self.B[0]), np.full(n, self.K[0]), self.name,
            self.labels,
        )

    def natural_frequency(self) -> np.ndarray:
        """Undamped natural frequency ``sqrt(K/M)`` [rad/s], per axis (0 where K = 0)."""
        return np.sqrt(self.K / self.M)

    def damping_ratio(self) -> np.ndarray:
        """Damping ratio ``B / (2 sqrt(K M))`` [-], per axis (inf where K = 0)."""
        with np.errstate(divide="ignore"):
            return self.B / (2.0 * np.sqrt(self.K * self.M))

    def require_stiffness(self, what: str, axes=None) -> None:
        """Raise unless ``K >= FORCE_LOOP_K_MIN`` (> 0) on the given axes (the force loop
        acts through it; :data:`FORCE_LOOP_K_MIN`).

        Parameters
        ----------
        what : str
            What needs it (for the message), e.g. ``"the force loop"``.
        axes : sequence of int, optional
            The axes to check (default: all).

        Raises
        ------
        ParameterError
            If an axis has zero stiffness, or one so small the force loop overflows.
        """
        idx = range(self.n_axes) if axes is None else axes
        for i in idx:
            value = float(self.K[i if self.n_axes > 1 else 0])  # a one-axis set: every axis
            k = self.label("K")
            if value == 0.0:
                raise v.ParameterError(
                    f"{k}[{i}] = 0 (no stiffness) but {what} needs {k} > 0 "
                    "there: a zero-stiffness axis is an admittance axis without force limit"
                )
            if value < FORCE_LOOP_K_MIN:
                raise v.ParameterError(
                    f"{k}[{i}] must be >= {FORCE_LOOP_K_MIN:g} for {what}, got {value!r}: the "
                    "force loop integrates fe / Kf and acts through Kx, and its gains overflow "
                    "the float range below that (0 there: an admittance axis without force limit)"
                )

    def same_as(self, other: Impedance) -> bool:
        """True when ``other`` has the same axes and values (the name is not compared).

        Parameters
        ----------
        other : Impedance
            The set to compare with.

        Returns
        -------
        bool
        """
        return (
            self.n_axes == other.n_axes
            and np.array_equal(self.M, other.M)
            and np.array_equal(self.B, other.B)
            and np.array_equal(self.K, other.K)
        )


# The paper's gains (section 4): three translational, then three rotational axes.
PAPER_MD = (200.0, 200.0, 200.0, 1.0, 1.0, 1.0)  # kg; kg m^2
PAPER_BD = (1.2e4, 1.2e4, 1.2e4, 40.0, 40.0, 40.0)  # N s/m; N m s/rad
PAPER_KD = (1.8e5, 1.8e5, 1.8e5, 400.0, 400.0, 400.0)  # N/m; N m/rad
PAPER_KF = 40.0  # 1/s, force-loop integral gain on all axes
PAPER_KE = 2e6  # N/m, environment stiffness of the paper's simulations

# The paper gives no pulling limit; alpha = 0.25 lets the controller pull with a quarter
# of the push limit (enough to free a tool from an adhesive contact) and no more.
DEFAULT_ALPHA = 0.25


def paper_impedance(n_axes: int = 6, name: str = "d") -> Impedance:
    """The paper's desired impedance on the first ``n_axes`` axes (section 4).

    ``Md = diag(200, 200, 200, 1, 1, 1)`` [kg; kg m^2], ``Bd = diag(1.2e4 x3, 40 x3)``
    [N s/m; N m s/rad], ``Kd = diag(1.8e5 x3, 400 x3)`` [N/m; N m/rad]: critically damped,
    30 rad/s in translation and 20 rad/s in rotation.

    Parameters
    ----------
    n_axes : int
        Number of axes, 1..6: three translational, then three rotational.
    name : str
        Suffix of the gains in error messages (default ``"d"``).

    Returns
    -------
    Impedance

    Raises
    ------
    ParameterError
        If ``n_axes`` is not in 1..6.

    Examples
    --------
    >>> from forceimpedance import paper_impedance
    >>> imp = paper_impedance(1)
    >>> imp.M, imp.B, imp.K
    (array([200.]), array([12000.]), array([180000.]))
    >>> paper_impedance(6).natural_frequency()
    array([30., 30., 30., 20., 20., 20.])
    """
    n = int(n_axes)
    if not 1 <= n <= 6:
        raise v.ParameterError(f"n_axes must be in 1..6, got {n_axes!r}")
    return Impedance(PAPER_MD[:n], PAPER_BD[:n], PAPER_KD[:n], name)


def require_force_limited(free: Impedance, contact: Impedance, what: str, axes) -> None:
    """Raise unless ``Kx > 0`` and ``Kf > 0`` on ``axes``: the force limit acts through Kx
    (Fig. 4) and integrates ``fe / Kf`` (eq. 8).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m].
    what : str
        What needs it (for the message).
    axes : sequence of int
        The force-limited axes.

    Raises
    ------
    ParameterError
        If one of them has zero stiffness there.
    """
    free.require_stiffness(what, axes)
    contact.require_stiffness(what, axes)


@strict_kwargs
@dataclass(frozen=True)
class ForceLoop:
    """The limited-integrator force loop of Fig. 4 (eq. 8).

    ``u_push' = (KF/Kf) (fd - fe)`` clamped to ``u_push <= 0`` and
    ``u_pull' = (KF/Kf) (-alpha fd - fe)`` clamped to ``u_pull >= 0``; ``u = u_push + u_pull``
    moves the position reference through ``Kx``.

    Parameters
    ----------
    KF : float or sequence of float
        Integral gain [1/s], in (0, :data:`KF_MAX`], applied to the force error divided by
        Kf; 0 on an axis: no force loop there (no force limit, e.g. a zero-stiffness
        admittance axis).
    alpha : float or sequence of float
        Pulling limit factor [-], >= 0: the pull integrator limits the force at -alpha*fd
        (default 0.25; the paper gives no value).

    Raises
    ------
    ParameterError
        If a value is out of range.

    Examples
    --------
    >>> from forceimpedance import ForceLoop
    >>> loop = ForceLoop(KF=40.0)
    >>> loop.KF, loop.alpha
    (array([40.]), array([0.25]))
    >>> loop.broadcast(3).KF
    array([40., 40., 40.])
    """

    KF: np.ndarray
    alpha: np.ndarray = DEFAULT_ALPHA

    def __post_init__(self):
        KF = v.axis_vector("KF", self.KF, _gain)
        if not np.any(KF > 0.0):
            raise v.ParameterError(
                f"KF must be > 0 (on at least one axis; 0 on an axis: no force loop there), "
                f"got {KF.tolist() if KF.size > 1 else float(KF[0])!r}"
            )
        object.__setattr__(self, "KF", KF)
        object.__setattr__(self, "alpha", v.axis_vector("alpha", self.alpha, v.nonnegative))

    def broadcast(self, n: int) -> ForceLoop:
        """The same loop on ``n`` axes.

        Parameters
        ----------
        n : int
            Number of axes, 1..6.

        Returns
        -------
        ForceLoop

        Raises
        ------
        ParameterError
            If a gain has neither 1 nor ``n`` axis values.
        """
        for name in ("KF", "alpha"):
            size = getattr(self, name).size
            if size not in (1, n):
                raise v.ParameterError(f"{name} has {size} axis values, expected 1 or {n}")
        return ForceLoop(np.broadcast_to(self.KF, n).copy(), np.broadcast_to(self.alpha, n).copy())


@strict_kwargs
@dataclass(frozen=True)
class ForcePI:
    """The PI force loop of the baselines: ``kp (fd - fe) + ki integral(fd - fe)`` [N].

    Parameters
    ----------
    kp : float or sequence of float
        Proportional gain [-], >= 0 (force error to commanded force; default 0).
    ki : float or sequence of float
        Integral gain [1/s], >= 0 (default 40 1/s).

    Raises
    ------
    ParameterError
        If a gain is negative or not finite.

    Examples
    --------
    >>> from forceimpedance import ForcePI
    >>> pi = ForcePI(kp=1.0, ki=40.0)
    >>> pi.kp, pi.ki
    (array([1.]), array([40.]))
    """

    kp: np.ndarray = 0.0
    ki: np.ndarray = PAPER_KF

    def __post_init__(self):
        object.__setattr__(self, "kp", v.axis_vector("kp", self.kp, v.nonnegative))
        object.__setattr__(self, "ki", v.axis_vector("ki", self.ki, v.nonnegative))

    def broadcast(self, n: int) -> ForcePI:
        """The same loop on ``n`` axes.

        Parameters
        ----------
        n : int
            Number of axes, 1..6.

        Returns
        -------
        ForcePI

        Raises
        ------
        ParameterError
            If a gain has neither 1 nor ``n`` axis values.
        """
        for name in ("kp", "ki"):
            size = getattr(self, name).size
            if size not in (1, n):
                raise v.ParameterError(f"{name} has {size} axis values, expected 1 or {n}")
        return ForcePI(np.broadcast_to(self.kp, n).copy(), np.broadcast_to(self.ki, n).copy())


@strict_kwargs
@dataclass(frozen=True)
class ContactSwitch:
    """Contact detection of the baselines, with hysteresis.

    Parameters
    ----------
    f_on : float
        ``|fe|`` at or above which contact is declared [N], > 0.
    f_off : float
        ``|fe|`` below which contact is declared lost [N], 0 < f_off < f_on.
    release : float
        On an axis with fd > 0, the force loop is also released when the reference has
        withdrawn more than this behind the measured position [m], > 0 (the plan leaves the
        surface).

    Raises
    ------
    ParameterError
        If a value is not > 0 or ``f_off >= f_on``.

    Examples
    --------
    >>> from forceimpedance import ContactSwitch
    >>> ContactSwitch(f_on=10.0, f_off=2.0)
    ContactSwitch(f_on=10.0, f_off=2.0, release=0.001)
    """

    f_on: float = 5.0
    f_off: float = 1.0
    release: float = 1e-3

    def __post_init__(self):
        object.__setattr__(self, "f_on", v.positive("f_on", self.f_on))
        object.__setattr__(self, "f_off", v.positive("f_off", self.f_off))
        object.__setattr__(self, "release", v.positive("release", self.release))
        if not self.f_off < self.f_on:
            raise v.ParameterError(
                f"f_off must be < f_on (hysteresis), got f_off={self.f_off!r}, f_on={self.f_on!r}"
            )

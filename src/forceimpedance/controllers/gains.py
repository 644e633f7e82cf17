"""Gain sets of the controllers: frozen, validated, per-axis (diagonal) parameters.

All values in SI units: translational axes in kg, N s/m, N/m; rotational axes in
kg m^2, N m s/rad, N m/rad. A scalar is broadcast over the axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs


@strict_kwargs
@dataclass(frozen=True)
class Impedance:
    """Second-order dynamics ``M s^2 + B s + K`` per axis.

    Used for the desired impedance (Md, Bd, Kd, eq. 1), the free-space error dynamics
    (Mx, Bx, Kx, eq. 6) and the contact admittance (Mf, Bf, Kf, eq. 5).

    Parameters
    ----------
    M : float or sequence
        Inertia [kg] or [kg m^2], > 0.
    B : float or sequence
        Damping [N s/m] or [N m s/rad], > 0.
    K : float or sequence
        Stiffness [N/m] or [N m/rad], > 0.
    name : str
        Prefix used in error messages (``"d"`` gives ``Md``, ``Bd``, ``Kd``).
    """

    M: np.ndarray
    B: np.ndarray
    K: np.ndarray
    name: str = field(default="d", compare=False)

    def __post_init__(self):
        sizes = []
        for letter in "MBK":
            raw = getattr(self, letter)
            arr = v.axis_vector(f"{letter}{self.name}", raw)
            object.__setattr__(self, letter, arr)
            sizes.append(arr.size)
        n = max(sizes)
        for letter, size in zip("MBK", sizes, strict=True):
            if size not in (1, n):
                raise v.ParameterError(
                    f"{letter}{self.name} has {size} axis values, expected 1 or {n}"
                )
            if size == 1 and n > 1:
                arr = np.full(n, getattr(self, letter)[0])
                arr.setflags(write=False)
                object.__setattr__(self, letter, arr)

    @property
    def n_axes(self) -> int:
        return int(self.M.size)

    def broadcast(self, n: int) -> Impedance:
        """The same dynamics on ``n`` axes (only from a one-axis set)."""
        if n == self.n_axes:
            return self
        if self.n_axes != 1:
            raise v.ParameterError(
                f"{self.name!r} impedance has {self.n_axes} axes, cannot use it on {n}"
            )
        return Impedance(
            np.full(n, self.M[0]), np.full(n, self.B[0]), np.full(n, self.K[0]), self.name
        )

    def natural_frequency(self) -> np.ndarray:
        """sqrt(K/M) [rad/s]."""
        return np.sqrt(self.K / self.M)

    def damping_ratio(self) -> np.ndarray:
        """B / (2 sqrt(K M)) [-]."""
        return self.B / (2.0 * np.sqrt(self.K * self.M))

    def same_as(self, other: Impedance) -> bool:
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
    """The paper's desired impedance on the first ``n_axes`` axes (1..6)."""
    n = int(n_axes)
    if not 1 <= n <= 6:
        raise v.ParameterError(f"n_axes must be in 1..6, got {n_axes!r}")
    return Impedance(PAPER_MD[:n], PAPER_BD[:n], PAPER_KD[:n], name)


@strict_kwargs
@dataclass(frozen=True)
class ForceLoop:
    """The limited-integrator force loop of Fig. 4 (eq. 8).

    Parameters
    ----------
    KF : float or sequence
        Integral gain [1/s], > 0, applied to the force error divided by Kf.
    alpha : float or sequence
        Pulling limit factor [-], >= 0: the pull integrator limits the force at -alpha*fd.
    """

    KF: np.ndarray
    alpha: np.ndarray = DEFAULT_ALPHA

    def __post_init__(self):
        object.__setattr__(self, "KF", v.axis_vector("KF", self.KF))
        object.__setattr__(self, "alpha", v.axis_vector("alpha", self.alpha, v.nonnegative))

    def broadcast(self, n: int) -> ForceLoop:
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
    kp : float or sequence
        Proportional gain [-], >= 0 (force error to commanded force).
    ki : float or sequence
        Integral gain [1/s], >= 0.
    """

    kp: np.ndarray = 0.0
    ki: np.ndarray = PAPER_KF

    def __post_init__(self):
        object.__setattr__(self, "kp", v.axis_vector("kp", self.kp, v.nonnegative))
        object.__setattr__(self, "ki", v.axis_vector("ki", self.ki, v.nonnegative))

    def broadcast(self, n: int) -> ForcePI:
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
        |fe| at or above which contact is declared [N], > 0.
    f_off : float
        |fe| below which contact is declared lost [N], 0 < f_off < f_on.
    release : float
        On an axis with fd > 0, the force loop is also released when the reference has
        withdrawn more than this behind the measured position [m], > 0 (the plan leaves the
        surface).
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

"""Elastic contact surface along one axis (eq. 7's environment)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.onedof import contact_force_many


@strict_kwargs
@dataclass(frozen=True)
class Surface:
    """Spring (optionally with damper, optionally under a softer pad) acting while penetrated.

    The surface lies at ``position`` (plus ``offset(t)`` when given) and is approached from
    below (x < xe). With the penetration ``p = x - xe``, the force exerted on the end
    effector, positive pushing back, is ``fe = max(0, Ke p + Ce p')`` while ``p > 0`` and 0
    otherwise: the damper cannot pull, so the tool separates freely. A ``bilateral`` surface
    bonds to the tool at the first sampled contact (glued part, suction cup) and from then
    on gives ``fe = Ke p + Ce p'`` on both sides: it pulls back when the tool withdraws.

    A ``pad_thickness`` d0 > 0 lays a pad of stiffness ``pad_stiffness`` k1 over the part
    (a rubber or foam layer on steel): the spring is then bilinear in the penetration,
    ``k1 p`` while ``p < d0`` and ``k1 d0 + Ke (p - d0)`` once the pad is pressed through,
    continuous at ``p = d0`` (the damper acts as before, ``+ Ce p'``). The part's surface,
    where contact starts, is the pad's top at ``xe``; the part beneath lies at ``xe + d0``.
    Bonded and pulled, the pad stretches (``k1 p`` for ``p < 0``). Without a pad (the
    default) the force is computed exactly as for the plain spring.

    Parameters
    ----------
    stiffness : float
        Ke [N/m], > 0.
    position : float
        xe [m].
    damping : float
        Ce [N s/m], >= 0.
    bilateral : bool
        Bonds at first contact, then pulls as well as pushes.
    offset : Profile, optional
        Motion of the surface along the axis over time [m] (added to ``position``): a hump
        the tool slides over appears as a bump in time, an edge as a step away. Any object
        with a ``sample(t)`` method, as :class:`forceimpedance.sim.reference.Profile`.
    pad_thickness : float
        d0 [m], >= 0: thickness of a pad over the part (0, the default: no pad).
    pad_stiffness : float
        k1 [N/m]: the pad's stiffness, in the range of ``stiffness`` when there is a pad
        (usually below it: a stiffening contact), 0 without one.

    Raises
    ------
    ParameterError
        If ``stiffness`` is not > 0, ``damping`` < 0, ``position`` not finite,
        ``bilateral`` not a bool, ``offset`` not a profile, ``pad_thickness`` < 0 or not
        finite, or ``pad_stiffness`` not a stiffness with a pad or not 0 without one.

    Examples
    --------
    >>> from forceimpedance import ElasticSurface
    >>> surface = ElasticSurface(stiffness=2e6, position=0.0)
    >>> surface.force([-1e-3, 0.0, 1e-4], vel=0.0)  # fe = Ke (x - xe) while x > xe [N]
    array([  0.,   0., 200.])

    A 2 mm pad of 1e4 N/m on steel of 1e7 N/m: 10 N at 1 mm, 20 N through the pad, then
    the steel's 1e7 N/m (1 um more: 10 N more).

    >>> pad = ElasticSurface(stiffness=1e7, pad_thickness=2e-3, pad_stiffness=1e4)
    >>> pad.force([1e-3, 2e-3, 2.001e-3], vel=0.0).round(6)
    array([10., 20., 30.])
    """

    stiffness: float
    position: float = 0.0
    damping: float = 0.0
    bilateral: bool = False
    offset: object = None
    pad_thickness: float = 0.0
    pad_stiffness: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "stiffness", v.stiffness("Ke", self.stiffness))
        object.__setattr__(self, "position", v.finite("xe", self.position))
        object.__setattr__(self, "damping", v.nonnegative("Ce", self.damping))
        if not isinstance(self.bilateral, bool):
            raise ParameterError(f"bilateral must be true or false, got {self.bilateral!r}")
        if self.offset is not None and not callable(getattr(self.offset, "sample", None)):
            raise ParameterError(
                f"offset must be a Profile (position over time), got {self.offset!r}"
            )
        d0 = v.real("pad_thickness", self.pad_thickness, "m")
        if not (math.isfinite(d0) and d0 >= 0.0):
            raise ParameterError(f"pad_thickness must be a finite thickness >= 0 m (0: no pad), "
                                 f"got {d0!r}")  # fmt: skip
        object.__setattr__(self, "pad_thickness", d0)
        if d0 > 0.0:
            k1 = v.real("pad_stiffness", self.pad_stiffness, "N/m")
            if not k1 > 0.0:
                raise ParameterError(f"pad_stiffness must be > 0 N/m with a pad (pad_thickness "
                                     f"{d0!r} m), got {k1!r}")  # fmt: skip
            k1 = v.stiffness("pad_stiffness", k1)
        else:
            k1 = v.real("pad_stiffness", self.pad_stiffness, "N/m")
            if k1 != 0.0:
                raise ParameterError(f"pad_stiffness must be 0 without a pad (pad_thickness "
                                     f"0 m), got {k1!r} N/m")  # fmt: skip
        object.__setattr__(self, "pad_stiffness", k1)

    def position_at(self, t: float | np.ndarray) -> np.ndarray:
        """Surface position xe(t) [m] at time(s) t.

        Parameters
        ----------
        t : float or np.ndarray
            Time(s) [s].

        Returns
        -------
        np.ndarray
            ``position`` plus the offset's value, shaped as ``t``.
        """
        t = np.asarray(t, dtype=float)
        if self.offset is None:
            return np.full(t.shape, self.position)
        return self.position + self.offset.sample(t)[0]

    def force(
        self,
        x: float | np.ndarray,
        vel: float | np.ndarray,
        t: float | np.ndarray | None = None,
        bonded: bool | np.ndarray | None = None,
    ) -> np.ndarray:
        """Contact force on the end effector, positive pushing back (eq. 7's environment).

        Evaluated by the simulators' kernel
        (:func:`forceimpedance.kernels.onedof.contact_force`).

        Parameters
        ----------
        x : float or np.ndarray
            Position(s) of the end effector [m].
        vel : float or np.ndarray
            Velocity(ies) [m/s], broadcast to ``x``.
        t : float or np.ndarray, optional
            Time(s) [s], needed only with an ``offset`` (default: the surface at
            ``position``).
        bonded : bool or np.ndarray, optional
            Marks the samples where a bilateral surface is bonded (default: none).

        Returns
        -------
        np.ndarray
            Contact force(s) [N], one per entry of ``x``.
        """
        x = np.ascontiguousarray(np.atleast_1d(np.asarray(x, dtype=float)))
        vel = np.ascontiguousarray(np.broadcast_to(np.asarray(vel, dtype=float), x.shape))
        xe = np.full(x.shape, self.position) if t is None else self.position_at(t)
        xe = np.ascontiguousarray(np.broadcast_to(xe, x.shape), dtype=float)
        if bonded is None or not self.bilateral:
            bonded = np.zeros(x.shape, dtype=bool)
        bonded = np.ascontiguousarray(np.broadcast_to(np.asarray(bonded, dtype=bool), x.shape))
        out = np.empty(x.shape)
        contact_force_many(self.pack(), xe, x, vel, bonded, out)
        return out

    def pack(self) -> np.ndarray:
        """The row the compiled loops read (``SURF_*`` columns of
        :mod:`forceimpedance.kernels.onedof`): Ke [N/m], Ce [N s/m], bilateral (1/0), pad
        thickness d0 [m] (0: none), pad stiffness k1 [N/m].

        Returns
        -------
        np.ndarray
            Shape (5,).
        """
        return np.array([self.stiffness, self.damping, 1.0 if self.bilateral else 0.0,
                         self.pad_thickness, self.pad_stiffness])  # fmt: skip


ElasticSurface = Surface  # the name of the paper's environment (eq. 7), kept for users

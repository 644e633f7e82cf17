"""Elastic contact surface along one axis (eq. 7's environment)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as v


@dataclass(frozen=True)
class ElasticSurface:
    """Spring (optionally with damper) acting only while penetrated.

    The surface lies at ``position`` and is approached from below (x < xe). With the
    penetration ``p = x - xe``, the force exerted on the end effector, positive pushing back,
    is ``fe = max(0, Ke p + Ce p')`` while ``p > 0`` and 0 otherwise: the damper cannot pull,
    so the tool separates freely.

    Parameters
    ----------
    stiffness : float
        Ke [N/m], > 0.
    position : float
        xe [m].
    damping : float
        Ce [N s/m], >= 0.
    """

    stiffness: float
    position: float = 0.0
    damping: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "stiffness", v.positive("Ke", self.stiffness))
        object.__setattr__(self, "position", v.finite("xe", self.position))
        object.__setattr__(self, "damping", v.nonnegative("Ce", self.damping))

    def force(self, x, vel):
        """Contact force [N] at position(s) ``x`` [m] and velocity(ies) ``vel`` [m/s]."""
        p = np.asarray(x, dtype=float) - self.position
        f = self.stiffness * p + self.damping * np.asarray(vel, dtype=float)
        return np.where(p > 0.0, np.maximum(f, 0.0), 0.0)

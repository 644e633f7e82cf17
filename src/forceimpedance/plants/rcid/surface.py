"""The contact surface of the RCID scenarios: an elastic half-space with a profile.

In the task frame W (z along the inward normal, x the sliding direction) the surface height
is ``z_s(x) = z0 - incline x - hump(x) + edge(x)``:

* ``hump``: raised cosine of height ``hump_height`` and base width ``hump_width`` centred at
  ``hump_center``, protruding toward the tool: ``H (1 + cos(2 pi (x - xc)/w))/2`` inside;
* ``edge``: the surface drops away by ``edge_drop`` for ``x > edge_x`` (contact loss);
* ``incline``: a planar slope (a surface model error for the planned trajectory).

Penetration is measured along the local normal ``n = (-z_s', 0, 1)/|.|`` (inward), as
``delta = (z - z_s(x)) / |(-z_s', 0, 1)|``. The force on the tool is
``F = -(Ke delta + Ce delta') n`` (never pulling), plus optional Coulomb friction
``-mu |F_n| v_t / sqrt(|v_t|^2 + v_eps^2)`` against the tangential velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.kernels.rcid_surface import surface_height_many


@strict_kwargs
@dataclass(frozen=True)
class ProfiledSurface:
    """Elastic half-space with a profile (hump, edge, incline), in the task frame W.

    Parameters
    ----------
    stiffness : float
        Normal stiffness Ke [N/m], > 0 (default 2e6, the paper's).
    damping : float
        Normal damping Ce [N s/m], >= 0.
    friction : float
        Coulomb friction coefficient mu [-], >= 0.
    z0 : float
        Height of the flat surface along W's z [m], finite.
    incline : float
        Slope dz/dx of a planar incline [-] (positive: rises toward the tool with x), finite.
    hump_height : float
        Height H of the raised-cosine hump [m], >= 0 (0: no hump).
    hump_center : float
        Its centre xc along x [m], finite.
    hump_width : float
        Its base width w [m], > 0.
    edge_x : float
        Position along x beyond which the surface drops [m] (inf: no edge).
    edge_drop : float
        Depth of the drop [m], >= 0.

    Raises
    ------
    ParameterError
        If a value is out of its range.

    Examples
    --------
    >>> from forceimpedance.plants.rcid import ProfiledSurface
    >>> surface = ProfiledSurface(hump_height=2e-3, hump_center=0.05, hump_width=0.03)
    >>> surface.height([0.0, 0.05])  # the hump protrudes toward the tool (-z) [m]
    array([ 0.   , -0.002])
    """

    stiffness: float = 2e6  # N/m
    damping: float = 0.0  # N s/m
    friction: float = 0.0  # Coulomb coefficient
    z0: float = 0.0  # m, height of the flat surface along W's z
    incline: float = 0.0  # dz/dx of a planar slope (positive: rises toward the tool with x)
    hump_height: float = 0.0  # m
    hump_center: float = 0.0  # m along x
    hump_width: float = 0.03  # m, base width
    edge_x: float = math.inf  # m; surface drops for x > edge_x
    edge_drop: float = 0.0  # m

    def __post_init__(self):
        object.__setattr__(self, "stiffness", v.stiffness("surface.stiffness", self.stiffness))
        for name in ("damping", "friction", "hump_height", "edge_drop"):
            object.__setattr__(self, name, v.nonnegative(name, getattr(self, name)))
        for name in ("z0", "incline", "hump_center"):
            object.__setattr__(self, name, v.finite(name, getattr(self, name)))
        object.__setattr__(self, "hump_width", v.positive("hump_width", self.hump_width))
        ex = float(self.edge_x)
        if math.isnan(ex):
            raise v.ParameterError("edge_x must be a number or inf, got nan")
        object.__setattr__(self, "edge_x", ex)

    def pack(self) -> np.ndarray:
        """The row the compiled surface model reads
        (:mod:`forceimpedance.kernels.rcid_surface`).

        Returns
        -------
        np.ndarray
            Shape (11,): the fields in order (an infinite ``edge_x`` as 1e300), then the
            friction's velocity regularisation v_eps = 1e-4 m/s.
        """
        return np.array(
            [self.stiffness, self.damping, self.friction, self.z0, self.incline,
             self.hump_height, self.hump_center, self.hump_width,
             self.edge_x if math.isfinite(self.edge_x) else 1e300, self.edge_drop, 1e-4]
        )  # fmt: skip

    def height(self, x: float | np.ndarray) -> np.ndarray:
        """Surface height z_s [m] at positions x along the surface (module docstring).

        Parameters
        ----------
        x : float or np.ndarray
            Position(s) along the surface [m].

        Returns
        -------
        np.ndarray
            Height(s) along W's z [m], one per entry of ``x`` (at least 1-d).
        """
        x = np.ascontiguousarray(np.atleast_1d(np.asarray(x, dtype=float)))
        out = np.empty_like(x)
        surface_height_many(self.pack(), x, out)
        return out

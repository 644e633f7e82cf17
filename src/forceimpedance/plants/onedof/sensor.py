"""A force sensor along one axis: seeded white noise, quantisation, measuring range."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs
from forceimpedance.errors import ParameterError


@strict_kwargs
@dataclass(frozen=True)
class ForceSensor:
    """Measured force ``clip(q(fe + noise * n_k), -range, range)``.

    Parameters
    ----------
    noise : float
        Standard deviation of the white noise [N], >= 0 (``n_k`` standard normal, one draw
        per controller sample from ``numpy.random.default_rng(seed)``).
    resolution : float
        Quantisation step [N], >= 0 (0: none).
    range : float
        Measuring range [N], > 0 (inf: none); a saturated reading equals +-range.
    seed : int
        Seed of the noise, >= 0.

    Raises
    ------
    ParameterError
        If a value is out of its range.

    Examples
    --------
    >>> from forceimpedance import ForceSensor
    >>> sensor = ForceSensor(noise=0.1, resolution=0.05, range=500.0, seed=3)
    >>> sensor.row()  # resolution, range [N]
    array([5.e-02, 5.e+02])
    >>> sensor.noise_samples(3).round(3)  # the same seed gives the same draws
    array([ 0.204, -0.256,  0.042])
    """

    noise: float = 0.0
    resolution: float = 0.0
    range: float = math.inf
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "noise", v.nonnegative("force_sensor.noise", self.noise))
        object.__setattr__(
            self, "resolution", v.nonnegative("force_sensor.resolution", self.resolution)
        )
        r = self.range
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not r > 0:
            raise ParameterError(f"force_sensor.range must be > 0 (inf: none), got {r!r}")
        object.__setattr__(self, "range", float(r))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"force_sensor.seed must be an integer >= 0, got {self.seed!r}")

    def noise_samples(self, n: int) -> np.ndarray:
        """The noise of ``n`` successive samples [N] (zeros without noise: no draws).

        Parameters
        ----------
        n : int
            Number of controller samples.

        Returns
        -------
        np.ndarray
            Shape (n,), ``noise`` times standard normal draws of ``default_rng(seed)``.
        """
        if self.noise == 0.0:
            return np.zeros(n)
        return np.random.default_rng(self.seed).standard_normal(n) * self.noise

    def row(self) -> np.ndarray:
        """The row the compiled loops read (``SENS_*`` columns of
        :mod:`forceimpedance.kernels.onedof`): resolution [N], range [N].

        Returns
        -------
        np.ndarray
            Shape (2,).
        """
        return np.array([self.resolution, self.range])

    def pack(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(:meth:`noise_samples` of n samples [N], :meth:`row`) for the compiled loops.

        Parameters
        ----------
        n : int
            Number of controller samples.

        Returns
        -------
        noise : np.ndarray
            Shape (n,) [N].
        row : np.ndarray
            Shape (2,): resolution [N], range [N].
        """
        return self.noise_samples(n), self.row()

"""Velocity observer fed by position and measured acceleration (one per task axis).

Per sample T: predict with the measured acceleration a_m,
``x- = x + v T + a_m T^2/2``, ``v- = v + a_m T``, then correct with the measured position
``x+ = x- + l1 (x_m - x-)``, ``v+ = v- + (l2/T)(x_m - x-)``. The estimation error obeys
``z^2 - (2 - l1 - l2) z + (1 - l1) = 0``; both poles are put at ``p = exp(-w_o T)``:
``l1 = 1 - p^2``, ``l2 = (1 - p)^2``. Acceleration noise enters the velocity estimate
integrated, position noise differentiated at the bandwidth w_o, so w_o trades the two.
"""

from __future__ import annotations

import math

from .._jit import kernel


def gains(bandwidth: float, period: float) -> tuple[float, float]:
    p = math.exp(-bandwidth * period)
    return 1.0 - p * p, (1.0 - p) ** 2


@kernel
def observer_update(xh, vh, xm, am, l1, l2, period):
    """Advance the estimates xh, vh (arrays, in place) with measurements xm, am."""
    for i in range(xh.shape[0]):
        xp = xh[i] + vh[i] * period + 0.5 * am[i] * period * period
        vp = vh[i] + am[i] * period
        r = xm[i] - xp
        xh[i] = xp + l1 * r
        vh[i] = vp + l2 / period * r

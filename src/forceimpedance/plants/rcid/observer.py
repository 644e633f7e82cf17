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


def gains(bandwidth: float, period: float) -> tuple[float, float]:
    """Observer gains ``(l1, l2)`` placing both error poles at ``exp(-bandwidth period)``.

    Parameters
    ----------
    bandwidth : float
        Observer bandwidth w_o [rad/s].
    period : float
        Sample period T [s].

    Returns
    -------
    l1, l2 : float
        ``1 - p^2`` and ``(1 - p)^2`` [-] (module docstring).

    Examples
    --------
    >>> from forceimpedance.plants.rcid.observer import gains
    >>> [round(g, 4) for g in gains(250.0, 1e-3)]
    [0.3935, 0.0489]
    """
    p = math.exp(-bandwidth * period)
    return 1.0 - p * p, (1.0 - p) ** 2

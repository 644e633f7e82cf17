"""Compiled velocity observer update (the design is in
:mod:`forceimpedance.plants.rcid.observer`)."""

from __future__ import annotations

from forceimpedance.kernels.jit import kernel


@kernel
def observer_update(xh, vh, xm, am, l1, l2, period):
    """Advance the position estimates ``xh`` [m or rad] and velocity estimates ``vh``
    [m/s or rad/s] (arrays (n,), in place) by one sample period ``period`` [s], with the
    measured positions ``xm`` and accelerations ``am`` [m/s^2 or rad/s^2] (n,) and the gains
    l1, l2 [1] of :func:`forceimpedance.plants.rcid.observer.gains`."""
    for i in range(xh.shape[0]):
        xp = xh[i] + vh[i] * period + 0.5 * am[i] * period * period
        vp = vh[i] + am[i] * period
        r = xm[i] - xp
        xh[i] = xp + l1 * r
        vh[i] = vp + l2 / period * r

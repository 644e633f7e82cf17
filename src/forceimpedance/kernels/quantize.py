"""Quantisation of a transducer's reading (shared by the 1-dof and the RCID sensors)."""

from __future__ import annotations

import numpy as np

from forceimpedance.kernels.jit import kernel


@kernel
def quantize(x, step):
    """Round x to a multiple of step (step 0: unchanged)."""
    if step <= 0.0:
        return x
    return np.floor(x / step + 0.5) * step

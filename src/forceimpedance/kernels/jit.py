"""Optional compilation of the numeric kernels.

The kernels are plain Python on numpy arrays, written in the subset numba compiles.
With numba installed (the ``fast`` extra) they are compiled on first use and cached;
without it the very same functions run in the interpreter. Either way there is one
copy of every control law and model. ``FORCEIMPEDANCE_NO_JIT=1`` forces the interpreter.
"""

from __future__ import annotations

import os
import threading

try:  # pragma: no cover - depends on the environment
    if os.environ.get("FORCEIMPEDANCE_NO_JIT", "") not in ("", "0"):
        raise ImportError("compilation disabled by FORCEIMPEDANCE_NO_JIT")
    import numba as _numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    _numba = None
    HAVE_NUMBA = False


def kernel(func):
    """Compile ``func`` in nopython mode when numba is available, else return it."""
    if HAVE_NUMBA:
        return _numba.njit(cache=True, nogil=True, error_model="numpy")(func)
    return func


def inline_kernel(func):
    """Like :func:`kernel`, inlined into its callers at numba's IR level (a helper of a hot
    loop that takes records or arrays: an out-of-line call would cost a reference count
    per argument)."""
    if HAVE_NUMBA:
        return _numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(func)
    return func


def parallel_kernel(func):
    """Like :func:`kernel`, with ``prange`` loops run on all cores."""
    if HAVE_NUMBA:
        return _numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)(func)
    return func


prange = _numba.prange if HAVE_NUMBA else range


def _law_signature():
    """The one signature of a law's per-axis step (see :mod:`.controller`)."""
    from numba import types

    vec = types.float64[::1]
    f8 = types.float64
    return types.int64(vec, vec, f8, f8, f8, f8, f8, f8, f8, types.boolean, vec)


def law_kernel(func):
    """Compile a control law's per-axis step to a C-callable function of the one law
    signature (:data:`forceimpedance.kernels.controller.LAW_SIGNATURE`), else return it.

    Every law compiles to the same function type, so a compiled loop that takes a law as
    an argument (the simulators, :func:`~forceimpedance.kernels.controller.controller_step`)
    compiles once for every law, a user's own included, and calls the law through its
    address."""
    if HAVE_NUMBA:
        return _numba.cfunc(_law_signature(), cache=True, error_model="numpy")(func)
    return func


_LAUNCH_LOCK = threading.Lock()


def launch(kernel, *args):
    """Call a parallel kernel. numba's fallback threading layer (workqueue, used when
    neither OpenMP nor TBB is available) must not be entered from two threads at once (a
    Dask worker runs tasks in threads), so launches are then serialised."""
    layer = "none"
    if HAVE_NUMBA:
        try:
            layer = _numba.threading_layer()
        except ValueError:  # no parallel launch yet
            layer = "unknown"
    if layer in ("omp", "tbb", "none"):
        return kernel(*args)
    with _LAUNCH_LOCK:
        return kernel(*args)

"""The guard of :func:`forceimpedance.kernels.controller.controller_step` called on raw
addresses, for :meth:`forceimpedance.controllers.base.Controller.realtime_step`.

``controller_step`` takes numpy arrays; numba unboxes each array argument of a call from
Python into a fresh reference-counting record (48 bytes from the interpreter's raw
allocator, freed on return: 11 per step, measured with tracemalloc). :func:`step_at`
takes the same tables as integer addresses and runs the same guard and law on them, so a
call from Python allocates nothing. Without numba the real-time path calls
``controller_step`` itself (the interpreter allocates anyway).
"""

from __future__ import annotations

from forceimpedance.kernels.controller import _guard
from forceimpedance.kernels.jit import HAVE_NUMBA, as_law, kernel

if HAVE_NUMBA:  # pragma: no branch - depends on the environment
    from numba.core import types as _types
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _f8_pointer(typingctx, address):
        """The int64 ``address`` as a pointer to float64 (borrowed: the memory's owner
        must outlive its use)."""

        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

        return _types.CPointer(_types.float64)(_types.int64), codegen

    @kernel
    def step_at(law, p, s, out, n, n_p, n_s, x, v, fe, xd, vd, ad, fd, health):
        """One period of every axis of the law at address ``law``: ``controller_step`` on
        the addresses of its tables (``p``, ``s``: ``n`` rows of ``n_p``, ``n_s`` float64;
        ``out``: ``n`` rows of 4) and of its ``n``-vectors ``x`` [m], ``v`` [m/s], ``fe``
        [N], ``xd`` [m], ``vd`` [m/s], ``ad`` [m/s^2], ``fd`` [N], ``health`` [-]."""
        _guard(as_law(law), _f8_pointer(p), _f8_pointer(s), _f8_pointer(out), n, n_p, n_s,
               _f8_pointer(x), _f8_pointer(v), _f8_pointer(fe), _f8_pointer(xd),
               _f8_pointer(vd), _f8_pointer(ad), _f8_pointer(fd), _f8_pointer(health))  # fmt: skip

else:  # pragma: no cover - without numba
    step_at = None

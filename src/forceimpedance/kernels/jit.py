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


def _call_signature():
    """The one signature every law is called through (see :func:`law_address`): the
    parameter, state and output tables as pointers with their sizes, then the axis, its
    measurements and references, and ``freeze``."""
    from numba import types

    ptr = types.CPointer(types.float64)
    i8, f8 = types.int64, types.float64
    return types.int64(ptr, ptr, ptr, i8, i8, i8, i8, f8, f8, f8, f8, f8, f8, f8, types.boolean)


def law_kernel(func):
    """Compile a control law's per-axis step when numba is available, else return it.

    The step's signature (:mod:`forceimpedance.kernels.controller`) is
    ``step(p, s, i, x, v, fe, xd, vd, ad, fd, freeze, out) -> int``, ``p``, ``s``, ``out``
    the float64 tables of every axis and ``i`` the axis. It is compiled inlined into its
    C-callable entry (:func:`law_address`), through which every compiled loop calls it."""
    _document_step(func)
    if HAVE_NUMBA:
        return _numba.njit(inline="always", cache=True, nogil=True, error_model="numpy")(func)
    return func


#: What each argument of a law's step is, by position.
_STEP_ARGS = (
    ("np.ndarray", "The parameter table, one row per axis (the law's ``PARAMS`` fields)."),
    ("np.ndarray", "The state table, one row per axis, advanced in place on axis ``i``."),
    ("int", "The axis [-] (the row)."),
    ("float", "Measured position [m]."),
    ("float", "Measured velocity [m/s]."),
    ("float", "Measured contact force [N], positive pushing back."),
    ("float", "Desired position [m]."),
    ("float", "Desired velocity [m/s]."),
    ("float", "Desired acceleration [m/s^2]."),
    ("float", "Force limit (or desired force) [N], >= 0."),
    ("bool", "An actuator at its limit: integrators hold."),
    ("np.ndarray", "The output table (``OUTPUT``: acc_ref [m/s^2], x_ref [m], v_ref [m/s], "
     "fault), written on row ``i``."),
)


def _document_step(func) -> None:
    """Give a law's step the numpydoc sections of the one step signature (its own
    docstring says what the law does)."""
    import inspect

    names = list(inspect.signature(func).parameters)
    if len(names) != len(_STEP_ARGS) or "Parameters\n" in (func.__doc__ or ""):
        return
    pad = "    "  # a docstring's own indentation
    lines = [(func.__doc__ or "").rstrip(), "", pad + "Parameters", pad + "----------"]
    for name, (typ, text) in zip(names, _STEP_ARGS, strict=True):
        lines += [f"{pad}{name} : {typ}", f"{pad}    {text}"]
    lines += ["", pad + "Returns", pad + "-------", pad + "int", pad + "    0 with the outputs "
              "and state written, 1 (nothing written) when finite inputs overflow the law."]
    func.__doc__ = "\n".join(lines)


def entry_point(func, args):
    """The compiled version of the kernel ``func`` for the types of ``args``, called
    directly: numba's dispatch types every argument at every call (a few microseconds for
    a dozen arguments), its entry point only unboxes them. Compiles (or loads from the
    cache) without running; without numba, ``func``.

    Parameters
    ----------
    func : kernel
        A :func:`kernel`.
    args : tuple
        Arguments of the types later calls pass.

    Returns
    -------
    callable
    """
    if not HAVE_NUMBA:
        return func
    sig = tuple(_numba.typeof(a) for a in args)
    func.compile(sig)
    return func.overloads[sig].entry_point


_ENTRY = """def {name}(pp, sp, op, n, n_p, n_s, i, x, v, fe, xd, vd, ad, fd, freeze):
    return step(carray(pp, (n, n_p)), carray(sp, (n, n_s)), i, x, v, fe, xd, vd, ad, fd,
                freeze, carray(op, (n, 4)))
"""


def law_address(step):
    """The address of the law ``step`` (of :func:`law_kernel`) as a C-callable function of
    one signature for every law, and the object that owns its code (keep it alive while the
    address is used).

    The entry takes the tables as pointers and makes arrays of them that own nothing, with
    the law inlined: a compiled loop takes the address (an integer), compiles once for
    every law, a user's own included, and calls the law through it (:func:`as_law`). Array
    arguments at a C boundary cost their reference counting at every call (measured 100 ns
    per call for the paper's law, against 15 ns in all this way). The entry is written as
    source beside the law (the law's own file, as numba's cache requires), so that numba
    caches it with the law. Without numba, a Python function of the same arguments.
    """
    if not HAVE_NUMBA:

        def entry(pp, sp, op, n, n_p, n_s, i, x, v, fe, xd, vd, ad, fd, freeze):
            return step(pp.reshape(n, n_p), sp.reshape(n, n_s), i, x, v, fe, xd, vd, ad, fd,
                        freeze, op.reshape(n, 4))  # fmt: skip

        return entry, entry
    f = step.py_func
    name = f.__name__ + "_entry"
    scope = {"step": step, "carray": _numba.carray}
    exec(compile(_ENTRY.format(name=name), f.__code__.co_filename, "exec"), scope)
    g = scope[name]
    g.__qualname__ = f.__qualname__ + "_entry"
    g.__module__ = f.__module__
    code = _numba.cfunc(_call_signature(), cache=True, error_model="numpy")(g)
    return code.address, code


if HAVE_NUMBA:  # the law's address to a callable, and an array's data pointer
    from llvmlite import ir as _ir
    from numba.core import cgutils as _cgutils
    from numba.core import types as _types
    from numba.extending import intrinsic as _intrinsic

    _LAW_TYPE = _types.FunctionType(_call_signature())

    @_intrinsic
    def as_law(typingctx, address):
        """The law at ``address`` (an int64 of :func:`law_address`) as a callable."""

        def codegen(context, builder, signature, args):
            fn = _cgutils.create_struct_proxy(_LAW_TYPE)(context, builder)
            vp = context.get_value_type(_types.voidptr)
            fn.c_addr = builder.inttoptr(args[0], vp)
            fn.py_addr = _ir.Constant(vp, None)
            fn.jit_addr = _ir.Constant(vp, None)
            return fn._getvalue()

        return _LAW_TYPE(_types.int64), codegen

    @_intrinsic
    def data_pointer(typingctx, array):
        """The data pointer of a C-contiguous float64 array (borrowed: the array must
        outlive its use)."""

        def codegen(context, builder, signature, args):
            ary = _cgutils.create_struct_proxy(signature.args[0])(context, builder,
                                                                  value=args[0])  # fmt: skip
            return ary.data

        return _types.CPointer(array.dtype)(array), codegen

else:

    def as_law(address):
        """Without numba the "address" is the law's entry, a Python function."""
        return address

    def data_pointer(array):
        """Without numba the "pointer" is a flat view of the array (the same memory)."""
        return array.reshape(-1)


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

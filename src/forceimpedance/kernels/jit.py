"""Optional compilation of the numeric kernels.

The kernels are plain Python on numpy arrays, written in the subset numba compiles.
With numba installed (the ``fast`` extra) they are compiled on first use and cached;
without it the very same functions run in the interpreter. Either way there is one
copy of every control law and model. ``FORCEIMPEDANCE_NO_JIT=1`` forces the interpreter.

numba itself (about half a second to import) loads when a kernel first runs, not when a
module of kernels is imported: the decorators below return a :class:`LazyKernel` until
then, and the first call of any kernel (or :func:`entry_point`, :func:`law_address`)
loads numba, makes every pending kernel a numba dispatcher and puts the dispatchers in
place of the placeholders in the kernels' own namespaces (and the package's modules), so
that numba compiles each caller against its callees' dispatchers as if they had been
decorated at import. The analysis, which reads the laws' Python source
(:mod:`forceimpedance.controllers.linear`, through ``py_func``), never loads numba.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import os
import sys
import threading

from forceimpedance.errors import EnvironmentProblem

#: numba is installed and not disabled (it is imported when a kernel first runs).
HAVE_NUMBA = (os.environ.get("FORCEIMPEDANCE_NO_JIT", "") in ("", "0")
              and importlib.util.find_spec("numba") is not None)  # fmt: skip

_numba = None  # the numba module, once a kernel has run
_LOAD_LOCK = threading.RLock()
_PENDING: list[LazyKernel] = []  # kernels decorated before numba was loaded
_REAL: dict[int, object] = {}  # id(placeholder) -> what numba puts in its place


class LazyKernel:
    """A kernel decorated before numba is loaded: calls go to its numba dispatcher, made
    (with numba loaded) on the first call of any kernel. ``py_func`` is the Python
    function, as on a dispatcher.

    Parameters
    ----------
    func : callable
        The kernel's Python function.
    options : dict
        ``numba.njit``'s options for it.
    """

    def __init__(self, func, options: dict):
        functools.update_wrapper(self, func)
        self.py_func = func
        self._options = options
        self._dispatcher = None

    def dispatcher(self):
        """The numba dispatcher (numba loaded, every pending kernel made, on first use)."""
        if self._dispatcher is None:
            _load_numba()
        return self._dispatcher

    def __call__(self, *args, **kwargs):
        return self.dispatcher()(*args, **kwargs)

    def __getattr__(self, name):  # compile, overloads, signatures, ...: the dispatcher's
        if name.startswith("__") or name in ("_dispatcher", "_options", "py_func"):
            raise AttributeError(name)
        return getattr(self.dispatcher(), name)

    def __reduce__(self):  # pickled by name, as a module-level function
        return _by_name, (self.__module__, self.__qualname__)

    def __repr__(self) -> str:
        return f"<kernel {self.__module__}.{self.__qualname__}>"


def _by_name(module: str, qualname: str):
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def _decorate(func, **options):
    if not HAVE_NUMBA:
        return func
    options = {"cache": True, "nogil": True, "error_model": "numpy", **options}
    with _LOAD_LOCK:
        if _numba is not None:
            return _numba.njit(**options)(func)
        lazy = LazyKernel(func, options)
        _PENDING.append(lazy)
        return lazy


def dispatcher(func):
    """``func``'s numba dispatcher (a :class:`LazyKernel`'s, numba loaded), or ``func``."""
    return func.dispatcher() if isinstance(func, LazyKernel) else func


def _load_numba() -> None:
    """Load numba, make every pending kernel's dispatcher and replace the placeholders
    (pending kernels, :data:`prange`, :func:`as_law`, :func:`data_pointer`) in the
    kernels' namespaces and closures and in the package's loaded modules."""
    global _numba
    with _LOAD_LOCK:
        if _numba is not None:
            return
        try:
            import numba
        except ImportError as exc:
            raise ImportError(f"numba is installed but cannot be imported ({exc}); "
                              "FORCEIMPEDANCE_NO_JIT=1 runs the kernels in the "
                              "interpreter") from exc  # fmt: skip
        except Exception as exc:  # noqa: BLE001 - numba refusing its environment variables
            found = [f"{k}={v!r}" for k, v in sorted(os.environ.items())
                     if k.startswith("NUMBA_")]  # fmt: skip
            raise EnvironmentProblem(
                f"numba refuses this environment ({', '.join(found) or 'no NUMBA_ variable'}):"
                f" {exc}") from None  # fmt: skip
        _REAL[id(_prange_py)] = numba.prange
        _REAL.update(_intrinsics(numba))
        for lazy in _PENDING:
            lazy._dispatcher = numba.njit(**lazy._options)(lazy.py_func)
            _REAL[id(lazy)] = lazy._dispatcher
        spaces = {id(lazy.py_func.__globals__): lazy.py_func.__globals__ for lazy in _PENDING}
        top = __package__.split(".")[0]
        spaces.update((id(m.__dict__), m.__dict__) for name, m in list(sys.modules.items())
                      if name.split(".")[0] == top and m is not None)  # fmt: skip
        for space in spaces.values():
            for name, value in list(space.items()):
                if id(value) in _REAL and _is_placeholder(value):
                    space[name] = _REAL[id(value)]
        for lazy in _PENDING:
            for cell in lazy.py_func.__closure__ or ():
                try:
                    value = cell.cell_contents
                except ValueError:  # an empty cell
                    continue
                if id(value) in _REAL and _is_placeholder(value):
                    cell.cell_contents = _REAL[id(value)]
        _PENDING.clear()
        _numba = numba


def _is_placeholder(value) -> bool:
    return isinstance(value, LazyKernel) or any(
        value is p for p in (_prange_py, _as_law_py, _data_pointer_py))


def kernel(func):
    """Compile ``func`` in nopython mode when numba is available, else return it."""
    return _decorate(func)


def inline_kernel(func):
    """Like :func:`kernel`, inlined into its callers at numba's IR level (a helper of a hot
    loop that takes records or arrays: an out-of-line call would cost a reference count
    per argument)."""
    return _decorate(func, inline="always")


def parallel_kernel(func):
    """Like :func:`kernel`, with ``prange`` loops run on all cores."""
    return _decorate(func, parallel=True)


def prange(*args):
    """``range`` in the interpreter; ``numba.prange`` in a compiled kernel."""
    return range(*args)


_prange_py = prange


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
    return _decorate(func, inline="always")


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
    func = dispatcher(func)
    _load_numba()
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
    step = dispatcher(step)
    _load_numba()
    f = step.py_func
    name = f.__name__ + "_entry"
    scope = {"step": step, "carray": _numba.carray}
    exec(compile(_ENTRY.format(name=name), f.__code__.co_filename, "exec"), scope)
    g = scope[name]
    g.__qualname__ = f.__qualname__ + "_entry"
    g.__module__ = f.__module__
    code = _numba.cfunc(_call_signature(), cache=True, error_model="numpy")(g)
    return code.address, code


def _intrinsics(numba) -> dict[int, object]:
    """The compiled :func:`as_law` and :func:`data_pointer` (numba intrinsics), by the
    placeholders' ids."""
    import numba.extending
    from llvmlite import ir as _ir
    from numba.core import cgutils as _cgutils
    from numba.core import types as _types

    law_type = _types.FunctionType(_call_signature())

    @numba.extending.intrinsic
    def as_law(typingctx, address):
        """The law at ``address`` (an int64 of :func:`law_address`) as a callable."""

        def codegen(context, builder, signature, args):
            fn = _cgutils.create_struct_proxy(law_type)(context, builder)
            vp = context.get_value_type(_types.voidptr)
            fn.c_addr = builder.inttoptr(args[0], vp)
            fn.py_addr = _ir.Constant(vp, None)
            fn.jit_addr = _ir.Constant(vp, None)
            return fn._getvalue()

        return law_type(_types.int64), codegen

    @numba.extending.intrinsic
    def data_pointer(typingctx, array):
        """The data pointer of a C-contiguous float64 array (borrowed: the array must
        outlive its use)."""

        def codegen(context, builder, signature, args):
            ary = _cgutils.create_struct_proxy(signature.args[0])(context, builder,
                                                                  value=args[0])  # fmt: skip
            return ary.data

        return _types.CPointer(array.dtype)(array), codegen

    return {id(_as_law_py): as_law, id(_data_pointer_py): data_pointer}


def as_law(address):
    """The law at ``address`` (:func:`law_address`) as a callable: in a compiled kernel a
    numba intrinsic; without numba the "address" is the law's entry, a Python function."""
    return address


def data_pointer(array):
    """The data pointer of a C-contiguous float64 array in a compiled kernel (borrowed:
    the array must outlive its use); without numba a flat view of the array (the same
    memory)."""
    return array.reshape(-1)


_as_law_py, _data_pointer_py = as_law, data_pointer


_LAUNCH_LOCK = threading.Lock()


def launch(kernel, *args):
    """Call a parallel kernel. numba's fallback threading layer (workqueue, used when
    neither OpenMP nor TBB is available) must not be entered from two threads at once (a
    Dask worker runs tasks in threads), so launches are then serialised."""
    layer = "none"
    if HAVE_NUMBA:
        _load_numba()
        try:
            layer = _numba.threading_layer()
        except ValueError:  # no parallel launch yet
            layer = "unknown"
    if layer in ("omp", "tbb", "none"):
        return kernel(*args)
    with _LAUNCH_LOCK:
        return kernel(*args)

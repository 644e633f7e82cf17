"""A real-time check of the Python controller step: CPU time per step and allocations.

For every registered law (:func:`forceimpedance.laws.names`) and for 1 and 6 axes the
controller's zero-allocation path (:meth:`~forceimpedance.controllers.base.Controller.
realtime_step`) is stepped over the measured inputs of a contact: a 1-dof run of the
paper's law (approach at 10 mm/s, a reference 3 mm into a 2e6 N/m surface, pressing
against the 50 N limit, retract; an ideal inner loop) with a noisy force sensor; its
position, velocity, measured force and references at each controller step, the 6 axes
the same record shifted in time by a sixth of its length per axis. Every law is given the
same inputs (an open loop: the timing of the step, not a closed loop of each law).

What is measured, and what is not:

* **CPU time** of each step, ``time.thread_time_ns`` before and after it (the thread's
  own CPU clock: time spent running, not waiting). Its median, 99th and 99.9th
  percentiles and maximum. This is not wall-clock jitter: a real-time loop's deadlines
  depend on the scheduler, interrupts and the other processes, which this check does
  not measure (on the 2-core machine the package is developed on, a 1 kHz Python loop
  showed 8-22 ms at the 99.9th percentile of its wall-clock period, with or without
  SCHED_FIFO: such a machine cannot validate deadlines). The clock's own cost (two calls
  back to back) is reported apart and included in every figure.
* **Allocations** with :mod:`tracemalloc` (Python's allocators, numba's runtime records
  included) over a loop that only feeds and steps: the bytes still held after the loop
  and the peak above the start; both are the figures of the same loop with a stepper
  that does nothing subtracted. Zero peak means not one block was allocated during any
  step.
* The **garbage collector** frozen and disabled during the timed loop
  (``gc.collect(); gc.freeze(); gc.disable()``): a collection is triggered by container
  allocations anywhere in the process (a real loop allocates around the step: logging,
  I/O, messages), and a full (generation-2) collection walks every tracked object: with
  numpy, numba and this package loaded, :attr:`RTCheck.gc_full_ms` measures one, tens of
  milliseconds against a 1 or 2 ms period. ``gc.freeze`` moves every object alive into a
  permanent generation that collections skip; ``gc.disable`` stops automatic collections.
* The **C step** beside it (:func:`c_step_times`): the same law, gains and inputs stepped by
  the laws' C99 core (``c/`` of a source checkout, built with ``-O3 -ffp-contract=off``),
  timed in bulk inside C (blocks of 1000 steps, the thread's CPU time
  ``CLOCK_THREAD_CPUTIME_ID`` around each block, the median of the blocks' time per step:
  a single C step is shorter than the clock's own cost). The core is built on demand with
  cmake into a cache folder named by a hash of ``c/``'s files (built once, rebuilt when
  they change, never a stale library), or found in a given build folder; without cmake, a
  C compiler, cffi or the sources, the check runs without the column and says why. (A
  build folder per version of ``c/``: old ones stay in the cache until deleted.)
"""

from __future__ import annotations

import functools
import gc
import hashlib
import os
import shutil
import statistics
import subprocess
import time
import tracemalloc
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from forceimpedance.controllers import registry
from forceimpedance.controllers.factory import build_controller
from forceimpedance.controllers.gains import paper_impedance
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.jit import HAVE_NUMBA

#: Steps timed per law and axis count by default.
DEFAULT_STEPS = 1_000_000
#: Steps of the allocation check (at most ``steps``): every frame of the record many times.
ALLOC_STEPS = 100_000
#: The axis counts checked.
AXES = (1, 6)
#: The inputs, in the order of their rows in a frame.
INPUTS = ("x", "v", "fe", "xd", "vd", "ad", "fd", "health")
#: The controller period of the check [s].
PERIOD = 2e-3
#: What the inputs are (for the report).
INPUTS_NOTE = (
    "the measured inputs of a 1-dof contact run of force_impedance (approach at 10 mm/s, "
    "reference 3 mm into a 2e6 N/m surface, 50 N limit, retract; ideal inner loop, force "
    "sensor noise 0.5 N rms), 1500 controller steps cycled; 6 axes: the record shifted by "
    "250 steps per axis; every law the same inputs"
)


@dataclass(frozen=True)
class StepCheck:
    """One law at one axis count.

    Parameters
    ----------
    law : str
        The registered law.
    n_axes : int
        Axes stepped together.
    steps : int
        Steps timed.
    median_ns, p99_ns, p999_ns, max_ns, mean_ns : float
        CPU time per step [ns] (``time.thread_time_ns``; the clock's own cost included).
    alloc_steps : int
        Steps of the allocation check.
    alloc_retained_bytes : int
        Bytes the steps left allocated [B] (0: nothing kept).
    alloc_peak_bytes : int
        The largest allocation outstanding during the steps [B] (0: not one block).
    """

    law: str
    n_axes: int
    steps: int
    median_ns: float
    p99_ns: float
    p999_ns: float
    max_ns: float
    mean_ns: float
    alloc_steps: int
    alloc_retained_bytes: int
    alloc_peak_bytes: int

    @property
    def zero_alloc(self) -> bool:
        """True when the steps allocated nothing (no block kept, none outstanding)."""
        return self.alloc_retained_bytes == 0 and self.alloc_peak_bytes == 0


@dataclass(frozen=True)
class CStepCheck:
    """The C core's step of one law at one axis count (:func:`c_step_times`).

    Parameters
    ----------
    law : str
        The registered law (the C table's name).
    n_axes : int
        Axes stepped together.
    steps : int
        Steps timed (``blocks * block_len``).
    block_len : int
        Steps per timed block.
    median_ns : float
        Median over the blocks of the CPU time per step [ns] (the clock's cost, one call
        pair per block, spread over the block).
    """

    law: str
    n_axes: int
    steps: int
    block_len: int
    median_ns: float


@dataclass(frozen=True)
class RTCheck:
    """The real-time check of every law (:func:`run`).

    Parameters
    ----------
    checks : tuple of StepCheck
        One per law and axis count.
    clock : str
        The clock timing each step (``"thread_time_ns"``: the thread's CPU time).
    clock_resolution_ns : float
        Its resolution as the system reports it [ns].
    clock_overhead_ns : float
        Median of two calls of the clock back to back [ns], part of every figure.
    gc_full_ms : float
        One full (generation-2) collection of this process before the check [ms]: the
        pause the frozen, disabled collector keeps out of the loop.
    gc_tracked_objects : int
        Objects the collector tracked then.
    compiled : bool
        numba compiled the kernels (False: the interpreter runs them, and the path
        allocates).
    inputs : str
        What the inputs are.
    plain_step_alloc_peak_bytes : int
        For comparison: the peak allocation of the plain :meth:`Controller.step` of the
        paper's law, 6 axes, given the same preallocated arrays [B].
    c_checks : tuple of CStepCheck
        The C core's step of the same laws and axis counts (empty when not timed).
    c_note : str
        One line: how the C step was timed, or why it was not.
    """

    checks: tuple[StepCheck, ...]
    clock: str
    clock_resolution_ns: float
    clock_overhead_ns: float
    gc_full_ms: float
    gc_tracked_objects: int
    compiled: bool
    inputs: str
    plain_step_alloc_peak_bytes: int
    c_checks: tuple[CStepCheck, ...] = ()
    c_note: str = ""

    def c_median_ns(self, law: str, n_axes: int) -> float | None:
        """The C step's median of ``law`` at ``n_axes``.

        Parameters
        ----------
        law : str
            A registered law's name.
        n_axes : int
            Axis count [-].

        Returns
        -------
        float or None
            The median [ns], None when the C step was not timed.
        """
        for c in self.c_checks:
            if c.law == law and c.n_axes == n_axes:
                return c.median_ns
        return None

    @property
    def zero_alloc(self) -> bool:
        """True when every law's path allocated nothing."""
        return all(c.zero_alloc for c in self.checks)

    def as_dict(self) -> dict:
        """Plain values (JSON): the fields, ``zero_alloc``, and ``checks`` as a list of
        dicts with their ``zero_alloc``; times in ns, the collection in ms."""
        d = asdict(self)
        d["checks"] = [{**asdict(c), "zero_alloc": c.zero_alloc} for c in self.checks]
        d["c_checks"] = [asdict(c) for c in self.c_checks]
        d["zero_alloc"] = self.zero_alloc
        return d


def contact_frames(n_axes: int) -> np.ndarray:
    """The inputs of the check: one frame per controller step, the rows of
    :data:`INPUTS` (x [m], v [m/s], fe [N], xd [m], vd [m/s], ad [m/s^2], fd [N],
    health [-]) for each axis.

    Parameters
    ----------
    n_axes : int
        1..6.

    Returns
    -------
    np.ndarray
        float64, shape ``(1500, 8, n_axes)``, C-contiguous (a new array).
    """
    one = _contact_record()  # (8, steps)
    shift = one.shape[1] // 6
    axes = [np.roll(one, -j * shift, axis=1) for j in range(n_axes)]
    return np.ascontiguousarray(np.stack(axes, axis=-1).transpose(1, 0, 2))


@functools.cache
def _contact_record() -> np.ndarray:
    """The 1-dof contact run's inputs at its controller steps, one row per input of
    :data:`INPUTS` (read-only, computed once)."""
    from forceimpedance.laws import ForceImpedanceController
    from forceimpedance.plants.onedof import ElasticSurface, InnerLoop
    from forceimpedance.plants.onedof.sensor import ForceSensor
    from forceimpedance.sim import Rates, Waypoints, simulate_1dof

    rates = Rates()
    ctrl = ForceImpedanceController(rates.controller_dt, paper_impedance(1), KF=40.0)
    xd = Waypoints((0.0, 0.5, 1.5, 2.0, 3.0), (-2e-3, 3e-3, 3e-3, -2e-3, -2e-3))
    res = simulate_1dof(ctrl, ElasticSurface(2e6, 0.0), xd, fd=50.0, duration=3.0,
                        rates=rates, inner_loop=InnerLoop("ideal"),
                        force_sensor=ForceSensor(noise=0.5, seed=1))  # fmt: skip
    per = round(rates.controller_dt / rates.plant_dt)
    sig = res.signals
    vd = sig["vd"][::per]
    rows = [sig["x"][::per], sig["v"][::per], sig["fe_meas"][::per], sig["xd"][::per], vd,
            np.gradient(vd, rates.controller_dt), sig["fd"][::per], np.zeros_like(vd)]  # fmt: skip
    one = np.stack(rows)
    one.setflags(write=False)
    return one


def _plan(frames: Sequence[np.ndarray], steps: int) -> list:
    """``steps`` frames as a list of chunks of ``frames`` (the whole record, then the
    part of it the last cycle takes), built before a measured loop."""
    full, rest = divmod(steps, len(frames))
    return [frames] * full + ([frames[:rest]] if rest else [])


def _feed_loop(step: Callable[[], None], plan: list, cur: np.ndarray) -> None:
    """One period per frame of ``plan``: the frame copied into ``cur`` (the arrays the
    stepper is bound to), then one step; nothing else. The loop's own objects (an
    iterator over the chunks and one over the frames) are the same at every step, so a
    step's own allocation always adds to the loop's peak."""
    copyto = np.copyto
    for chunk in plan:
        for frame in chunk:
            copyto(cur, frame)
            step()


def _traced(step, frames, cur, steps) -> tuple[int, int]:
    """(bytes kept, peak bytes above the start) of :func:`_feed_loop` under tracemalloc
    (started here if it is not running, stopped after)."""
    warm, plan = _plan(frames, min(steps, 2 * len(frames))), _plan(frames, steps)
    started = not tracemalloc.is_tracing()
    if started:
        tracemalloc.start()
    try:
        _feed_loop(step, warm, cur)  # freelists and caches filled
        tracemalloc.reset_peak()
        before = tracemalloc.get_traced_memory()
        _feed_loop(step, plan, cur)
        after = tracemalloc.get_traced_memory()
    finally:
        if started:
            tracemalloc.stop()
    return after[0] - before[0], after[1] - before[0]


#: Runs of the allocation check; its figures are the least over them.
ALLOC_REPEATS = 3


def measure_allocations(step: Callable[[], None], frames: np.ndarray, cur: np.ndarray,
                        steps: int) -> tuple[int, int]:  # fmt: skip
    """Allocations of ``step`` fed with ``frames``, with the collector frozen.

    Parameters
    ----------
    step : callable
        A stepper bound to the rows of ``cur`` (e.g. ``Controller.realtime_step``).
    frames : np.ndarray
        The inputs, one ``cur``-shaped frame per step (cycled).
    cur : np.ndarray
        The arrays the stepper reads, written with each frame before each step.
    steps : int
        Steps checked.

    Returns
    -------
    tuple of int
        Bytes kept after the steps and the peak outstanding during them [B], each less
        the same loop's with a stepper that does nothing (0, 0: nothing allocated), each
        the least of :data:`ALLOC_REPEATS` runs.
    """
    views = list(frames)

    def idle() -> None:
        return None

    with _frozen_gc(collect=False):  # no collection can run: it would free blocks
        # each the least of REPEATS runs: tracemalloc also counts what other threads of the
        # process allocate meanwhile (a test's leftover worker, a log handler), which is
        # not in every run; a step's own allocation is
        runs = [(_traced(idle, views, cur, steps), _traced(step, views, cur, steps))
                for _ in range(ALLOC_REPEATS)]  # fmt: skip
    base = tuple(min(r[0][k] for r in runs) for k in (0, 1))
    got = tuple(min(r[1][k] for r in runs) for k in (0, 1))
    return max(0, got[0] - base[0]), max(0, got[1] - base[1])


def time_steps(step: Callable[[], None], frames: np.ndarray, cur: np.ndarray,
               steps: int) -> np.ndarray:  # fmt: skip
    """CPU time of each of ``steps`` calls of ``step`` [ns], fed with ``frames``
    (cycled), the collector frozen and disabled.

    Parameters
    ----------
    step, frames, cur, steps
        As :func:`measure_allocations`.

    Returns
    -------
    np.ndarray
        int64, one per step [ns] (``time.thread_time_ns`` after minus before).
    """
    views = list(frames)
    n = len(views)
    out = np.empty(steps, dtype=np.int64)
    clock, copyto = time.thread_time_ns, np.copyto
    _feed_loop(step, _plan(views, min(steps, 2 * n)), cur)  # warm
    with _frozen_gc():
        for i in range(steps):
            copyto(cur, views[i % n])
            t0 = clock()
            step()
            out[i] = clock() - t0
    return out


class _frozen_gc:
    """``gc.collect(); gc.freeze(); gc.disable()`` for the block (``collect=False``:
    without the collection); after it the collector is enabled again if it was, and the
    frozen objects go back to the oldest generation."""

    def __init__(self, collect: bool = True):
        self.collect = collect

    def __enter__(self):
        self.enabled = gc.isenabled()
        if self.collect:
            gc.collect()
        gc.freeze()
        gc.disable()
        return self

    def __exit__(self, *exc):
        gc.unfreeze()
        if self.enabled:
            gc.enable()
        return False


def check_law(name: str, n_axes: int, steps: int = DEFAULT_STEPS, alloc_steps: int = ALLOC_STEPS,
              frames: np.ndarray | None = None) -> StepCheck:  # fmt: skip
    """Time and check the allocations of one law's real-time path.

    Parameters
    ----------
    name : str
        A registered law.
    n_axes : int
        1..6.
    steps : int
        Steps timed, >= 100.
    alloc_steps : int
        Steps of the allocation check (at most ``steps``), >= 1.
    frames : np.ndarray, optional
        The inputs (default :func:`contact_frames`).

    Returns
    -------
    StepCheck
    """
    frames = contact_frames(n_axes) if frames is None else frames
    ctrl = build_controller(name, PERIOD, paper_impedance(n_axes))
    ctrl.warmup()
    cur = np.zeros(frames.shape[1:])
    step = ctrl.realtime_step(*cur)
    ctrl.reset()
    alloc_steps = min(alloc_steps, steps)
    kept, peak = measure_allocations(step, frames, cur, alloc_steps)
    ctrl.reset()
    t = time_steps(step, frames, cur, steps)
    q = np.percentile(t, [50.0, 99.0, 99.9])
    return StepCheck(name, n_axes, steps, float(q[0]), float(q[1]), float(q[2]),
                     float(t.max()), float(t.mean()), alloc_steps, kept, peak)  # fmt: skip


def _clock_overhead_ns(samples: int = 5001) -> float:
    clock = time.thread_time_ns
    d = []
    for _ in range(samples):
        t0 = clock()
        d.append(clock() - t0)
    return float(statistics.median(d))


def _full_collection() -> tuple[float, int]:
    """One full collection's wall time [ms] and the objects tracked then."""
    tracked = len(gc.get_objects())
    t0 = time.perf_counter()
    gc.collect(2)
    return (time.perf_counter() - t0) * 1e3, tracked


# -- the C core's step ------------------------------------------------------------------
#: The C99 core's sources (a source checkout's ``c/``).
C_DIR = Path(__file__).resolve().parents[3] / "c"
#: Steps per timed block of the C step.
C_BLOCK = 1000
#: The C declarations rt-check uses (c/tests/fic_testing.h).
_C_DECLS = """
int fict_find(const char *name);
int fict_n_params(int k);
int fict_bench_cpu(int k, int n_axes, const double *params, long n_inputs,
                   const double *inputs, long n_blocks, long block_len, double *block_ns);
"""


def _c_sources_hash(src: Path) -> str:
    """A hash of what the C build reads (CMakeLists.txt, include/, src/, tests/)."""
    h = hashlib.sha256()
    files = [src / "CMakeLists.txt"] + [p for d in ("include", "src", "tests")
                                        for p in (src / d).rglob("*") if p.is_file()]  # fmt: skip
    for path in sorted(files):
        h.update(str(path.relative_to(src)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _cache_root() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "forceimpedance"


def c_core_library(build_dir: str | Path | None = None) -> tuple[Path | None, str]:
    """The C core's test library (``libfic_testing.so``), built if need be.

    Parameters
    ----------
    build_dir : str or Path, optional
        A build folder of ``c/`` holding the library (e.g. ``cmake -S c -B build/c``), used
        as it is if the library is there, else built into it. Default: a folder of the user's
        cache (``$XDG_CACHE_HOME/forceimpedance`` or ``~/.cache/forceimpedance``) named by
        a hash of ``c/``'s files, built there on first use.

    Returns
    -------
    tuple
        ``(path, how)``: the library and how it was had, or ``(None, why not)``.
    """
    given = build_dir is not None
    if given and (Path(build_dir) / "libfic_testing.so").is_file():
        return Path(build_dir) / "libfic_testing.so", f"the build in {build_dir}"
    if not (C_DIR / "CMakeLists.txt").is_file():
        return None, "the C core's sources (c/ of a source checkout) are not here"
    missing = [t for t, found in (("cmake", shutil.which("cmake")),
                                  ("a C compiler", shutil.which("gcc") or shutil.which("cc")))
               if found is None]  # fmt: skip
    if missing:
        return None, f"{' and '.join(missing)} not found (the C core is built with cmake)"
    where = Path(build_dir) if given else _cache_root() / f"c-core-{_c_sources_hash(C_DIR)}"
    lib = where / "libfic_testing.so"
    if lib.is_file():
        return lib, f"built in {where}"
    where.mkdir(parents=True, exist_ok=True)
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    with open(where / ".lock", "w") as lock:
        import fcntl

        fcntl.flock(lock, fcntl.LOCK_EX)  # one build at a time into the folder
        if not lib.is_file():
            configure = ["cmake", "-S", str(C_DIR), "-B", str(where), *gen,
                         "-DCMAKE_BUILD_TYPE=Release", "-DFIC_SANITIZE=OFF"]  # fmt: skip
            compile_ = ["cmake", "--build", str(where), "--target", "fic_testing", "-j", "2"]
            for cmd in (configure, compile_):
                proc = subprocess.run(cmd, capture_output=True, text=True)
                if proc.returncode != 0:
                    tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or [""]
                    return None, f"the C core's build failed ({' '.join(cmd[:2])}: {tail[0]})"
    return lib, f"built on demand in {where}"


def c_step_times(laws: Sequence[str], axes: Sequence[int], steps: int,
                 build_dir: str | Path | None = None
                 ) -> tuple[tuple[CStepCheck, ...], str]:  # fmt: skip
    """The C core's step time of each law at each axis count, with the gains and inputs of
    :func:`check_law` (the controller of :func:`build_controller` at :data:`PERIOD` with
    the paper's gains, :func:`contact_frames`).

    Each: ``steps // C_BLOCK`` blocks of :data:`C_BLOCK` steps (fewer steps: one block of
    ``steps``) timed inside C with the thread's CPU clock; the median of the blocks' time
    per step.

    Parameters
    ----------
    laws : sequence of str
        Registered laws (one the C core has not: left out, and said in the note).
    axes : sequence of int
        Axis counts, 1..6.
    steps : int
        Steps per law and axis count.
    build_dir : str or Path, optional
        As :func:`c_core_library`.

    Returns
    -------
    tuple
        ``(checks, note)``: the times (empty when the C core is not available) and one line
        saying how they were taken or why not.
    """
    lib_path, how = c_core_library(build_dir)
    if lib_path is None:
        return (), f"C step: not timed: {how}."
    try:
        import cffi
    except ImportError:
        return (), "C step: not timed: cffi is not installed (the core extra: pip install " \
                   "'forceimpedance[core]')."  # fmt: skip
    ffi = cffi.FFI()
    ffi.cdef(_C_DECLS)
    try:
        lib = ffi.dlopen(str(lib_path))
    except OSError as exc:
        return (), f"C step: not timed: {lib_path} does not load ({exc})."
    block = min(C_BLOCK, steps)
    blocks = max(1, steps // block)
    out, absent = [], []
    for n in axes:
        frames = np.ascontiguousarray(contact_frames(n))
        for name in laws:
            k = lib.fict_find(name.encode())
            ctrl = build_controller(name, PERIOD, paper_impedance(n))
            p_rows = np.ascontiguousarray(ctrl.params.view(np.float64).reshape(n, -1))
            if k < 0 or lib.fict_n_params(k) != p_rows.shape[1]:
                absent.append(name)
                continue
            ns = np.zeros(blocks)
            rc = lib.fict_bench_cpu(k, n, ffi.from_buffer("double[]", p_rows), frames.shape[0],
                                    ffi.from_buffer("double[]", frames), blocks, block,
                                    ffi.from_buffer("double[]", ns))  # fmt: skip
            if rc != 0:
                absent.append(name)
                continue
            out.append(CStepCheck(name, n, blocks * block, block, float(np.median(ns))))
    note = (f"C step: the C99 core (c/, -O3 -ffp-contract=off, {how}), the same law, gains and "
            f"inputs, timed inside C in blocks of {block} steps (the thread's CPU time, "
            f"CLOCK_THREAD_CPUTIME_ID); the median of the blocks' time per step.")  # fmt: skip
    if absent:
        note += f" Not in the C core: {', '.join(sorted(set(absent)))}."
    return tuple(out), note


def run(laws: Sequence[str] | None = None, steps: int = DEFAULT_STEPS,
        axes: Sequence[int] = AXES, progress=None, c_core: bool = True,
        c_build: str | Path | None = None) -> RTCheck:  # fmt: skip
    """The real-time check of ``laws`` at each axis count of ``axes``.

    Parameters
    ----------
    laws : sequence of str, optional
        Registered laws (default: every one, :func:`forceimpedance.laws.names`).
    steps : int
        Steps timed per law and axis count, an integer in [100, 1e8] (default 1e6).
    axes : sequence of int
        Axis counts, each 1..6 (default 1 and 6).
    progress : callable, optional
        ``progress(done, total, text)`` after each law and axis count.
    c_core : bool
        Also time the C core's step (:func:`c_step_times`; default True).
    c_build : str or Path, optional
        The C core's build folder (default: built on demand in the user's cache).

    Returns
    -------
    RTCheck

    Raises
    ------
    ParameterError
        If a law is not registered, ``steps`` or an axis count is out of range.
    """
    steps = _steps(steps)
    known = registry.names()
    laws = tuple(known if laws is None else laws)
    for name in laws:
        if name not in known:
            raise ParameterError(f"law must be one of {', '.join(known)}, got {name!r}")
    axes = tuple(axes)
    for n in axes:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= 6:
            raise ParameterError(f"axes must be integers in 1..6, got {n!r}")
    gc_ms, tracked = _full_collection()
    overhead = _clock_overhead_ns()
    checks = []
    total = len(laws) * len(axes)
    for n in axes:
        frames = contact_frames(n)
        for name in laws:
            checks.append(check_law(name, n, steps, ALLOC_STEPS, frames))
            if progress is not None:
                progress(len(checks), total, f"{name}, {n} axes")
    if c_core:
        c_checks, c_note = c_step_times(laws, axes, steps, c_build)
    else:
        c_checks, c_note = (), "C step: not timed (not asked for)."
    return RTCheck(tuple(checks), "thread_time_ns",
                   time.get_clock_info("thread_time").resolution * 1e9, overhead, gc_ms,
                   tracked, HAVE_NUMBA, INPUTS_NOTE, _plain_step_peak(), c_checks,
                   c_note)  # fmt: skip


def _plain_step_peak(steps: int = 1000) -> int:
    """Peak allocation of the plain ``Controller.step`` (the paper's law, 6 axes) on
    preallocated float64 arrays [B]."""
    frames = contact_frames(6)[:steps]
    ctrl = build_controller("force_impedance", PERIOD, paper_impedance(6))
    ctrl.warmup()
    cur = np.zeros(frames.shape[1:])
    rows = tuple(cur)

    def plain() -> None:
        ctrl.step(*rows)

    return measure_allocations(plain, frames, cur, steps)[1]


def _steps(steps) -> int:
    """``steps`` checked: an integer in [100, 1e8] (a float that is one is accepted)."""
    ok = not isinstance(steps, bool) and isinstance(steps, (int, float, np.integer, np.floating))
    if not ok or not np.isfinite(steps) or steps != int(steps) or not 100 <= steps <= 1e8:
        raise ParameterError(f"steps must be an integer in [100, 1e8], got {steps!r}")
    return int(steps)

"""Parameter sweeps over scenarios: a grid or Monte Carlo draws, run on all local cores or on
a Dask cluster, one tidy CSV row per run, resumable, every file written atomically.

Spec (TOML)::

    scenario = "case2"           # registered name or a scenario file (path from the spec's folder)
    mode = "grid"                # or "monte_carlo"
    samples = 50                 # monte_carlo: number of draws
    seed = 7                     # monte_carlo: seed of the draws
    [parameters]                 # dotted scenario keys
    "surface.stiffness" = [2e5, 2e6, 2e7]               # grid: the values
    "gains.KF" = {log_uniform = [5.0, 60.0]}            # monte_carlo: a distribution
    "seed" = {integers = [0, 1000]}                     # (uniform, log_uniform, integers)

Each point's row is written to ``points/NNNNN_<hash>.json`` as soon as it is done (write to a
temporary file, then rename), so an interrupted sweep loses nothing and a rerun computes
only the missing points; ``results.csv`` is assembled (also atomically) at the end. Files are
written under new names of their own (``tempfile``) and renamed into place: a symbolic link
planted in ``points/`` is replaced, never written through.

A worker process that dies (killed, crashed) breaks the local pool: the points that were in
flight are run again, each in a process of its own, and the pool rebuilt for the rest; a point
whose own process dies too is a row with that error (``status``), not stored (a rerun
computes it again). The sweep goes on either way.

Several sweeps may share one output folder (two terminals, two machines on a shared disk):
before computing a point a sweep claims it, ``points/NNNNN_<hash>.claim``, by an exclusive
lock on that file (``flock``), and writes its process id and host into it. A point claimed by
another live sweep is not computed again: this sweep waits for its row. The kernel releases a
lock when its holder dies, however it dies (SIGKILL included), so the claim of a killed sweep
is taken over at once, with no guessing from process ids (which the system reuses). A claim
file is removed, under its lock, once the point's row is stored. (Without ``fcntl``, off
POSIX systems, the claims are written but not exclusive.)
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import multiprocessing
import multiprocessing.connection
import os
import signal
import socket
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable
from concurrent.futures import ALL_COMPLETED, FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from forceimpedance._validate import user_stacklevel
from forceimpedance.errors import ForceImpedanceError, ParameterError, UnstableContactWarning
from forceimpedance.studies import metric_registry
from forceimpedance.studies.metrics import scenario_metrics, status_metrics
from forceimpedance.studies.scenario import load, simulate
from forceimpedance.studies.sweep_spec import SweepSpec, literal, point_key

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: claims are not exclusive there
    fcntl = None


def run_point(scenario: str, index: int, point: dict) -> dict:
    """Run one point; a failing run (divergence, bad value) is a row with its error.

    Parameters
    ----------
    scenario : str
        The scenario (registered name or file).
    index : int
        The point's index (the row's ``point``).
    point : dict
        Dotted key to value, applied as ``--set`` overrides.

    Returns
    -------
    dict
        ``point``, the parameters, the scenario's metrics
        (:func:`~forceimpedance.studies.metrics.scenario_metrics`, ``contact_status``
        included: an unstable contact is a column, not a warning) and ``status`` (``"ok"``
        or ``"error: ..."``).
    """
    row = {"point": index, **point}
    try:
        sc = load(scenario).with_overrides([f"{k}={literal(v)}" for k, v in point.items()])
        run = sc.build()
        with warnings.catch_warnings():  # the row says it (contact_status), once per point
            warnings.simplefilter("ignore", UnstableContactWarning)
            res = simulate(run)  # the scenario's plant: RCID or arm
        row.update(scenario_metrics(res, run, sc.data.get("metrics", {})))
        row.update(status_metrics(res))
        row["status"] = "ok"
    except ForceImpedanceError as exc:
        row["status"] = f"error: {exc}"
    except Exception as exc:  # noqa: BLE001 - one failing point must not end the sweep
        row["status"] = f"error: {type(exc).__name__}: {exc}"
    return row


def _follow_parent(parent: int) -> None:
    """In a worker process: exit when the sweep's main process is gone (killed, even by
    SIGKILL), instead of running on with the pipes held. Ctrl-C is the main process's to
    handle (it reaches the whole process group): a worker ignores SIGINT and is terminated by
    the main process (:func:`_stop_workers`), instead of printing a traceback of its own."""
    with contextlib.suppress(ValueError, OSError):  # ValueError: not the main thread
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _atomic_write(path: Path, text: str) -> None:
    """``text`` into ``path`` whole or not at all: written into a new file of an
    unpredictable name beside it (created exclusively: never through a link planted there),
    then renamed onto ``path`` (a symbolic link there is replaced, not written through)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def _read_text(path: Path) -> str:
    """A stored file's text, never through a symbolic link (OSError for one)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, encoding="utf-8") as f:
        return f.read()


def _stored_row(path: Path, index: int) -> dict | None:
    """The row stored for point ``index``, or None when the file is missing or unreadable
    (truncated, empty, not a row of this point): then the point is computed again."""
    if not os.path.lexists(path):
        return None
    try:
        row = json.loads(_read_text(path))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        row = None
    if not isinstance(row, dict) or row.get("point") != index or "status" not in row:
        warnings.warn(f"{path.name} is not a stored point row; computing point {index} again",
                      stacklevel=user_stacklevel())  # fmt: skip
        return None
    return row


def _progress(done: int, total: int, label: str = "", stream=sys.stderr) -> None:
    width = 30
    filled = int(width * done / max(total, 1))
    stream.write(f"\rsweep [{'#' * filled}{'.' * (width - filled)}] {done}/{total}")
    if done == total:
        stream.write("\n")
    stream.flush()


POLL_S = 0.2  # s, how often a sweep looks for the rows of points another sweep computes


class _Claim:
    """An exclusive claim on one point: an ``flock`` on its ``.claim`` file (see the module
    docstring). ``take`` returns None when another live process holds it."""

    def __init__(self, path: Path, fd: int):
        self.path, self.fd = path, fd

    @classmethod
    def take(cls, path: Path) -> _Claim | None:
        while True:
            try:  # never through a link planted there: a sweep makes none, so it goes
                fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
            except OSError as exc:
                if exc.errno != errno.ELOOP:
                    raise
                path.unlink()
                continue
            if fcntl is None:
                return cls(path, fd)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    return None
                raise
            try:  # the holder we waited on may have removed the file: lock the one there
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
                return cls(path, fd)
            os.close(fd)

    def release(self) -> None:
        """Remove the claim file (under the lock) and unlock it (once: a second call does
        nothing)."""
        if self.fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            fd, self.fd = self.fd, None
            os.close(fd)


def _alone(conn, parent: int, scenario: str, index: int, point: dict) -> None:
    """In a process of its own: run one point and send its row through ``conn``."""
    _follow_parent(parent)
    conn.send(run_point(scenario, index, point))
    conn.close()


def _died_row(index: int, point: dict, exitcode: int | None) -> dict:
    """The row of a point whose worker process died while running it, alone too."""
    if exitcode is not None and exitcode < 0:
        try:
            how = f"killed by signal {-exitcode}, {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"killed by signal {-exitcode}"
    else:
        how = f"exit status {exitcode}"
    return {"point": index, **point,
            "status": f"error: its worker process died, in the pool and alone ({how}); not "
                      "stored, a rerun computes it again"}  # fmt: skip


def _stop_workers(procs) -> None:
    """Terminate the worker processes ``procs`` (SIGTERM, then SIGKILL after 5 s) and reap
    them: an interrupted sweep stops at once instead of waiting for the points they run (their
    rows are lost: a rerun computes them)."""
    procs = [p for p in procs if p is not None]
    for p in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            p.terminate()
    deadline = time.monotonic() + 5.0
    for p in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
            p.join(max(deadline - time.monotonic(), 0.0))
            if p.is_alive():
                p.kill()
                p.join(1.0)


def _run_alone(ctx, n: int, scenario: str, points: list[tuple[int, dict]]) -> list[tuple]:
    """The rows of ``points``, each run in a process of its own (``n`` at a time), so that a
    worker that dies is that point's: its row says so (:func:`_died_row`). Returns
    ``(row, ran)`` per point, ``ran`` False for a row of a worker that died. Interrupted
    (Ctrl-C, SIGTERM), it terminates the processes running before it lets the interrupt on."""
    rows, queue, running = {}, list(points), {}
    try:
        _alone_loop(ctx, n, scenario, rows, queue, running)
    except BaseException:
        _stop_workers([proc for proc, _, _ in running.values()])
        raise
    return [rows[i] for i, _ in points]


def _alone_loop(ctx, n: int, scenario: str, rows: dict, queue: list, running: dict) -> None:
    while queue or running:
        while queue and len(running) < n:
            i, p = queue.pop(0)
            recv, send = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_alone, args=(send, os.getpid(), scenario, i, p),
                               daemon=True)  # fmt: skip
            proc.start()
            send.close()  # the child holds the other end: EOF here when it dies
            running[recv] = (proc, i, p)
        for recv in multiprocessing.connection.wait(list(running)):
            proc, i, p = running.pop(recv)
            try:
                row = recv.recv()
            except EOFError:
                row = None
            recv.close()
            proc.join()
            rows[i] = (row, True) if row is not None else (_died_row(i, p, proc.exitcode), False)


def _in_pool(ctx, n: int, scenario: str, queue: list, take, store) -> list[tuple]:
    """Run the points of ``queue`` (popped as they are submitted) on a pool of ``n``
    workers until all are done or a worker dies (the pool is then unusable).

    ``take(i, p)`` is this sweep's claim on a point (None: not to run here), ``store(row,
    claim)`` keeps a row. Returns the ``(index, point, claim)`` of the points in flight
    when the pool broke (empty when it did not): one of them killed its worker, or was
    running in the one killed.

    Interrupted (Ctrl-C, SIGTERM, SIGHUP: a KeyboardInterrupt here), it cancels the points
    not started, terminates the workers (the points they run are lost, their claims freed)
    and lets the interrupt on: it does not wait for the points in flight.
    """
    broken = []
    pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_follow_parent,
                               initargs=(os.getpid(),))  # fmt: skip
    try:
        pending = {}  # future -> (i, p, claim); at most 2 n in flight (one open claim each)
        while queue or pending:
            while queue and len(pending) < 2 * n and not broken:
                i, p = queue.pop(0)
                c = take(i, p)
                if c is None:
                    continue
                try:
                    pending[pool.submit(run_point, scenario, i, p)] = (i, p, c)
                except BrokenProcessPool:
                    broken.append((i, p, c))
            if not pending:
                break
            finished, _ = wait(pending, return_when=ALL_COMPLETED if broken else FIRST_COMPLETED)
            for fut in finished:
                i, p, c = pending.pop(fut)
                try:
                    row = fut.result()
                except BrokenProcessPool:
                    broken.append((i, p, c))
                    continue
                store(row, c)
            if broken and not pending:
                break
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        _stop_workers(procs)
        pool.shutdown(wait=True)  # the pool's threads end once its workers are gone
        raise
    pool.shutdown(wait=True)
    return broken


def run_sweep(spec: SweepSpec, out: str | Path, workers: int | None = None,
              scheduler: str | None = None,
              progress: bool | Callable[[int, int, str], object] = True,
              write_results: bool = True) -> dict:  # fmt: skip
    """Run the missing points, write ``results.csv``.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    out : str or Path
        Output folder: ``points/`` (one JSON file per finished point) and
        ``results.csv``; points already there are reused, not run again; points another
        sweep is computing into the same folder are waited for, not run again. A symbolic
        link in ``points/`` is replaced, never written through; ``points`` itself must not
        be one.
    workers : int, optional
        Local worker processes (default: one per core; 1: in this process). When a worker
        dies (killed, crashed), the points that were in flight are run again, each in a
        process of its own; one whose process dies again is a row with its error (not
        stored: a rerun computes it again), and the pool is rebuilt for the rest.
    scheduler : str, optional
        Address of a Dask scheduler to run the points on instead (needs the
        ``distributed`` extra). A point Dask fails to run (its workers died) is a row with
        the error, not stored.
    progress : bool or callable
        True: draw a progress bar on stderr; a callable is called as
        ``progress(done, total, label)``; False: nothing.
    write_results : bool
        Write ``results.csv`` (False: the caller writes the returned rows, e.g. with
        :func:`write_table`; ``fic sweep`` stages it with its figures and provenance).

    Returns
    -------
    dict
        Counts ``points``, ``computed`` (by this sweep), ``reused`` (stored before it
        started), ``elsewhere`` (computed meanwhile by another sweep on the same folder),
        ``failed``, ``unstable`` (``contact_status`` not ok) and the ``rows``.

    Raises
    ------
    ParameterError
        If ``scheduler`` is given without dask installed, or ``out/points`` is a symbolic
        link.
    """
    out = Path(out)
    pts_dir = out / "points"
    if pts_dir.is_symlink():
        raise ParameterError(f"--out must not hold a symbolic link as points/, got "
                             f"{str(pts_dir)!r} -> {os.readlink(pts_dir)!r} (a sweep writes "
                             "its rows there)")  # fmt: skip
    pts_dir.mkdir(parents=True, exist_ok=True)
    base = load(spec.scenario).data
    files = [pts_dir / f"{i:05d}_{point_key(p, base)}.json" for i, p in enumerate(spec.points)]
    ledger = _Ledger(files, _progress if progress is True else (progress or None))
    todo = [(i, p) for i, p in enumerate(spec.points) if ledger.stored[i] is None]
    reused = len(spec.points) - len(todo)
    ledger.done = reused
    if ledger.report:
        ledger.report(ledger.done, len(spec.points), "sweep")
    try:
        if todo and scheduler:
            _run_on_dask(spec, todo, ledger, scheduler)
        elif todo:
            _run_locally(spec, todo, ledger, workers or os.cpu_count() or 1)
        _wait_for_others(spec, ledger)
    except BaseException:  # interrupted: the claims of the points not stored are given up
        for c in ledger.held:
            with contextlib.suppress(OSError):
                c.release()
        raise
    rows = [ledger.stored[i] for i in range(len(files))]
    if write_results:
        write_table(rows, spec.names, out / "results.csv")
    return {"points": len(spec.points), "computed": ledger.computed, "reused": reused,
            "elsewhere": ledger.elsewhere,
            "failed": sum(1 for r in rows if r["status"] != "ok"),
            "unstable": sum(1 for r in rows if r.get("contact_status", "ok") != "ok"),
            "rows": rows}  # fmt: skip


class _Ledger:
    """A sweep's book of its points: the rows stored (reused, computed here or by another
    sweep), the claims this sweep holds, the points another sweep holds, the counts and
    the progress report."""

    def __init__(self, files: list[Path], report) -> None:
        self.files = files
        self.report = report
        self.stored = {i: _stored_row(f, i) for i, f in enumerate(files)}
        self.held = []  # the claims this sweep took: given up if it is interrupted
        self.waiting = []  # points another sweep holds
        self.done = self.computed = self.elsewhere = 0

    def store(self, row, claim, keep=True):
        """Keep a finished row (``keep``: also in points/) and give up its claim."""
        self.stored[row["point"]] = row
        try:
            if keep:
                _atomic_write(self.files[row["point"]], json.dumps(row))
        finally:
            claim.release()
        self.done += 1
        self.computed += 1
        if self.report:
            self.report(self.done, len(self.files), f"point {row['point']}")

    def claim(self, i):
        """This sweep's claim on point i, or None (another sweep holds it, or has just
        stored its row: then the row is taken)."""
        c = _Claim.take(self.files[i].with_suffix(".claim"))
        if c is None:
            return None
        self.held.append(c)
        row = _stored_row(self.files[i], i)
        if row is None:
            return c
        c.release()  # finished by another sweep between the scan and the claim
        self.stored[i] = row
        self.elsewhere += 1
        self.done += 1
        return None

    def take(self, i, p):
        """The claim on point i to run it here, or None (waited for when another holds it)."""
        c = self.claim(i)
        if c is None and self.stored[i] is None:
            self.waiting.append((i, p))
        return c


def _run_on_dask(spec: SweepSpec, todo: list, ledger: _Ledger, scheduler: str) -> None:
    """Run the points ``todo`` on the Dask scheduler at ``scheduler``; a point Dask fails
    to run is a row with the error, not stored."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise ParameterError("--scheduler needs the 'distributed' extra (dask)") from None
    try:
        client = Client(scheduler)
    except (ValueError, TypeError, OSError) as exc:
        raise ParameterError(f"--scheduler {scheduler!r}: {exc}") from None
    with client:
        futures = {}  # future -> (i, p, claim)
        for i, p in todo:
            c = ledger.take(i, p)
            if c is not None:
                fut = client.submit(run_point, spec.scenario, i, p, pure=False)
                futures[fut] = (i, p, c)
        for fut in dask_completed(list(futures)):
            i, p, c = futures.pop(fut)
            try:
                ledger.store(fut.result(), c)
            except Exception as exc:  # noqa: BLE001 - run_point returns its errors:
                # this is Dask's (a worker died), for this point only
                status = (f"error: {type(exc).__name__}: {exc} (not stored, a rerun "
                          "computes it again)")  # fmt: skip
                ledger.store({"point": i, **p, "status": status}, c, keep=False)


def _run_locally(spec: SweepSpec, todo: list, ledger: _Ledger, n: int) -> None:
    """Run the points ``todo`` in this process (``n`` = 1) or in a pool of ``n`` spawned
    workers, each point of a dead worker again in a process of its own."""
    if n == 1:
        for i, p in todo:
            c = ledger.take(i, p)
            if c is not None:
                ledger.store(run_point(spec.scenario, i, p), c)
        return
    # spawned, not forked: a fork after numba's OpenMP threads have started (the RCID
    # runs in a parallel kernel) can leave the child's thread pool unusable
    ctx = multiprocessing.get_context("spawn")
    queue = list(todo)
    while True:
        broken = _in_pool(ctx, n, spec.scenario, queue, ledger.take, ledger.store)
        alone = _run_alone(ctx, n, spec.scenario, [(i, p) for i, p, _ in broken])
        for (_, _, c), (row, ran) in zip(broken, alone, strict=True):
            ledger.store(row, c, keep=ran)
        if not queue:
            break


def _wait_for_others(spec: SweepSpec, ledger: _Ledger) -> None:
    """The rows another sweep computes: wait for them, or take a point over when that
    sweep died."""
    while ledger.waiting:
        still = []
        for i, p in ledger.waiting:
            c = ledger.claim(i)  # free once the other sweep stored the row (taken) or died
            if c is not None:
                ledger.store(run_point(spec.scenario, i, p), c)
            elif ledger.stored[i] is None:
                still.append((i, p))
            elif ledger.report:
                ledger.report(ledger.done, len(spec.points), f"point {i} (another sweep)")
        ledger.waiting = still
        if ledger.waiting:
            time.sleep(POLL_S)


def write_table(rows: list[dict], names: list[str], path: Path) -> None:
    """One row per point: the point index, its parameters, the metrics (in the metrics
    registry's order, then any others by name), the status.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`run_point`.
    names : list of str
        The swept keys.
    path : Path
        The CSV file (written atomically).
    """
    metric_names = metric_registry.order({k for r in rows for k in r} - set(names)
                                         - {"point", "status"})  # fmt: skip
    header = ["point", *names, *metric_names, "status"]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    for r in rows:
        w.writerow([_cell(r.get(h, "")) for h in header])
    _atomic_write(path, buf.getvalue())


def _cell(v):
    if isinstance(v, float):
        return repr(v)
    return v

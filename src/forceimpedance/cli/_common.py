"""Options and helpers shared by the command groups."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
from pathlib import Path

from forceimpedance import _validate as v
from forceimpedance.controllers.gains import (
    PAPER_BD,
    PAPER_KD,
    PAPER_KE,
    PAPER_KF,
    PAPER_MD,
    Impedance,
)
from forceimpedance.errors import ParameterError
from forceimpedance.plants.onedof import InnerLoop

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locks
    fcntl = None

INNER_CHOICES = ("ideal", "first_order", "second_order")


def add_gains(p: argparse.ArgumentParser, loop_options: bool = True) -> None:
    """The impedance options; with ``loop_options`` also --KF and --Ke."""
    g = p.add_argument_group("gains (one axis, SI units; default: the paper's translational axis)")
    g.add_argument(
        "--Md",
        type=float,
        default=PAPER_MD[0],
        help="desired inertia Md [kg] (default %(default)g)",
    )
    g.add_argument(
        "--Bd",
        type=float,
        default=PAPER_BD[0],
        help="desired damping Bd [N s/m] (default %(default)g)",
    )
    g.add_argument(
        "--Kd",
        type=float,
        default=PAPER_KD[0],
        help="desired stiffness Kd [N/m] (default %(default)g)",
    )
    for letter, unit in (("M", "kg"), ("B", "N s/m"), ("K", "N/m")):
        g.add_argument(
            f"--{letter}x",
            type=float,
            default=None,
            help=f"free-space {letter}x [{unit}] (default: {letter}d)",
        )
        g.add_argument(
            f"--{letter}f",
            type=float,
            default=None,
            help=f"contact {letter}f [{unit}] (default: {letter}d)",
        )
    if not loop_options:
        return
    g.add_argument(
        "--KF",
        type=float,
        default=PAPER_KF,
        help="force-loop integral gain KF [1/s] (default %(default)g)",
    )
    g.add_argument(
        "--Ke",
        type=float,
        default=PAPER_KE,
        help="environment stiffness Ke [N/m] (default %(default)g)",
    )


def add_inner(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--inner-loop",
        choices=INNER_CHOICES,
        default=default,
        help="inner acceleration loop model Gaa(s) (default %(default)s)",
    )
    p.add_argument(
        "--inner-bandwidth",
        type=float,
        default=400.0,
        help="inner-loop bandwidth [rad/s] (default %(default)g)",
    )
    p.add_argument(
        "--inner-damping",
        type=float,
        default=2.0**-0.5,
        help="second-order inner-loop damping ratio (default %(default).4g)",
    )


def inner_loop(args):
    return InnerLoop(args.inner_loop, args.inner_bandwidth, args.inner_damping)


def dynamics(args) -> tuple[Impedance, Impedance]:
    """The free-space and contact dynamics of the gain options (``--Mx`` ... ``--Kf``,
    each defaulting to its ``--*d``), for the force-impedance loop.

    The force loop acts through both stiffnesses (its limit through Kx, its integrator on
    ``fe / Kf``), so Kx and Kf must be > 0; the message names the option the value came
    from (``--Kd`` when Kx or Kf defaults to it), for zero and negative values alike. A
    ``--Kd`` that neither takes keeps the desired impedance's own check (>= 0).
    """

    def pick(name, fallback):
        val = getattr(args, name)
        return fallback if val is None else val

    for name in ("Kx", "Kf"):
        given = getattr(args, name) is not None
        source = name if given else "Kd"
        value = v.finite(source, pick(name, args.Kd))
        if value <= 0.0:
            defaults = [k for k in ("Kx", "Kf") if getattr(args, k) is None]
            also = (f"{' and '.join(defaults)} default{'s' if len(defaults) == 1 else ''} to "
                    "it; " if source == "Kd" else "")  # fmt: skip
            raise v.ParameterError(
                f"{source} must be > 0 ({also}the force loop needs Kx > 0 and Kf > 0: its "
                f"limit acts through Kx, it integrates fe / Kf), got {value!r}"
            )
    Impedance(args.Md, args.Bd, args.Kd, "d")  # validate the desired impedance first
    free = Impedance(pick("Mx", args.Md), pick("Bx", args.Bd), pick("Kx", args.Kd), "x")
    contact = Impedance(pick("Mf", args.Md), pick("Bf", args.Bd), pick("Kf", args.Kd), "f")
    return free, contact


def out_folder(text: str) -> Path:
    """An ``--out`` value: a non-empty folder path (an empty one would mean the current
    folder without saying so)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("--out must name a folder, got an empty string")
    return Path(text)


def check_out(path: str | Path) -> Path:
    """Before a command runs: can ``--out`` be a folder it writes in?

    The folder, or the nearest of its parents that exists, must be a folder the user may
    write in; otherwise a one-line ParameterError naming ``--out`` (before a run of minutes,
    not after it).
    """
    out = Path(path)
    probe = out
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    where = "" if probe == out else f"its parent {str(probe)!r} "
    if probe.exists() and not probe.is_dir():
        raise ParameterError(f"--out must be a folder, got {str(out)!r} ({where or 'a '}"
                             f"{'is a ' if where else ''}file)")  # fmt: skip
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ParameterError(f"--out must be a folder you may write in, got {str(out)!r} "
                             f"({where or 'it '}is read-only or not permitted)")  # fmt: skip
    # the system's own word (root passes os.access; /proc and /sys refuse anyway): make the
    # missing folders and a file in them, then remove what was made
    made = [out, *out.parents[: len(out.parents) - len(probe.parents) - 1]] if probe != out else []
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise ParameterError(f"--out must be a folder you may write in, got {str(out)!r} "
                             f"({exc.strerror or exc})") from None  # fmt: skip
    finally:
        for folder in made:  # deepest first; only the empty ones this made
            with contextlib.suppress(OSError):
                folder.rmdir()
    return out


PARTIAL = ".fic-partial-"  # staging folders: .fic-partial-<random>, one per writer
KEPT = ".fic-kept-"  # a staging folder whose earlier files could not be put back
LOCK, NEW, OLD = "lock", "new", "old"  # inside a staging folder
HELD_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP")
                     if hasattr(signal, n))  # fmt: skip


class Staged:
    """Results written into a hidden folder inside ``out`` and made visible in one step
    (:func:`staged`).

    Attributes
    ----------
    out : Path
        The folder the results are for (``--out``).
    root : Path
        The staging folder, ``out/.fic-partial-<random>``: its ``lock`` (held by the writer
        while it lives), ``new/`` (the results) and ``old/`` (the files they replace, while
        the results are moved in).
    path : Path
        Where the block writes the results (``root/new``), subfolders included.
    replaced : int
        Files of an earlier run the results replaced (after the block).
    kept : int
        Other files beside them (in ``out`` and in the subfolders written into) that are not
        this run's (after the block).
    """

    def __init__(self, out: Path, root: Path):
        self.out, self.root, self.path = out, root, root / NEW
        self.replaced, self.kept = 0, 0
        self.beside: list[tuple[Path, Path, str]] = []  # (staged file, destination, option)

    def write_beside(self, dest: str | Path, text: str, option: str) -> None:
        """Stage ``text`` for the file ``dest`` outside ``out`` (``fic compare --doc``): it
        is written now into a new file of an unpredictable name in ``dest``'s folder and
        moved onto ``dest`` with the results, or not at all.

        Parameters
        ----------
        dest : str or Path
            The file to write (a symbolic link there is replaced, never written through).
        text : str
            Its content.
        option : str
            The option that named ``dest``, for the message.

        Raises
        ------
        ParameterError
            If the file cannot be written there (nothing is left behind).
        """
        dest = Path(dest)
        try:
            fd, name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".fic-partial",
                                        dir=dest.parent)  # fmt: skip
        except OSError as exc:
            raise ParameterError(f"{option} must be a file in a folder you may write in, got "
                                 f"{str(dest)!r} ({exc.strerror or exc})") from None  # fmt: skip
        self.beside.append((Path(name), dest, option))  # removed by staged() unless moved in
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
        except OSError as exc:
            raise ParameterError(f"{option} {str(dest)!r} could not be written "
                                 f"({exc.strerror or exc})") from None  # fmt: skip


def _last(rel: Path) -> tuple:
    # the files that say a run is complete are moved in last
    return ("provenance" in rel.name or rel.name == "metrics.json", str(rel))


@contextlib.contextmanager
def staged(out: str | Path):
    """A command's results, all or none.

    The block writes into ``Staged.path``. When it ends normally the results are made
    visible in ``out`` in one step (:func:`_commit`): under a lock on ``out`` (two commands
    writing into one folder do not interleave) and with SIGINT, SIGTERM and SIGHUP held
    until it is over, the files they replace are moved aside into the staging folder and
    the new ones moved in (the provenance and ``metrics.json`` last); on any failure the
    earlier files are put back and a one-line ParameterError says why. When the block fails
    or is interrupted (Ctrl-C) nothing is moved. Either way ``out`` then holds either the
    whole result or what it held before, and the staging folder is removed. Symbolic links
    in ``out`` are replaced, never written through.

    Parameters
    ----------
    out : str or Path
        The output folder (created if missing; removed again when the block fails and it is
        left empty).

    Yields
    ------
    Staged
        Where to write; after the block, what was replaced.
    """
    out = Path(out)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    with _locked(out):  # an owner's folder has its lock before any other writer looks
        _remove_orphans(out)
        root, lock = _new_stage(out)
    stage = Staged(out, root)
    done = False
    try:
        yield stage
        with _locked(out), _signals_held():
            _commit(stage)
            done = True
    finally:
        for name, *_ in stage.beside:
            with contextlib.suppress(OSError):
                name.unlink()  # gone already when moved in
        shutil.rmtree(root, ignore_errors=True)
        if lock is not None:
            os.close(lock)
        if created and not done:
            with contextlib.suppress(OSError):  # only when empty: the folder it made
                out.rmdir()


def _new_stage(out: Path) -> tuple[Path, int | None]:
    """A new staging folder in ``out`` (unpredictable name) and the open, locked file
    descriptor of its ``lock`` (None without ``fcntl``): held while this process lives, it
    tells the other writers that the folder's owner is alive."""
    root = Path(tempfile.mkdtemp(prefix=PARTIAL, dir=out))
    (root / NEW).mkdir()
    if fcntl is None:  # pragma: no cover - not POSIX
        return root, None
    fd = os.open(root / LOCK, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return root, fd


def _remove_orphans(out: Path) -> None:
    """Delete the staging folders in ``out`` whose owner is provably gone (a writer killed
    outright, SIGKILL or a power cut, leaves its folder; errors and Ctrl-C clean up).

    A folder's owner holds an ``flock`` on its ``lock`` file while it lives (the system
    releases it however the process ends, in any process-id namespace and on any host
    sharing the lock). Called under the lock on ``out``, under which every folder gets its
    lock before any other writer looks: a folder whose lock can be taken, or that has no
    lock file, has no owner and is removed; one whose lock is held, or cannot be opened, is
    kept. Without ``fcntl`` nothing is removed.
    """
    if fcntl is None:  # pragma: no cover - not POSIX
        return
    for folder in out.glob(PARTIAL + "*"):
        if folder.is_symlink() or not folder.is_dir():
            continue
        try:
            fd = os.open(folder / LOCK, os.O_RDWR | os.O_NOFOLLOW)
        except FileNotFoundError:
            shutil.rmtree(folder, ignore_errors=True)
            continue
        except OSError:
            continue  # another user's, or not a lock file: keep
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue  # held: its owner is alive
        else:
            shutil.rmtree(folder, ignore_errors=True)
        finally:
            os.close(fd)


@contextlib.contextmanager
def _locked(folder: Path):
    """An exclusive lock on ``folder`` (flock on the folder itself: no lock file; released
    by the system if the holder dies); no lock where flock is missing."""
    if fcntl is None:  # pragma: no cover - not POSIX
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


@contextlib.contextmanager
def _signals_held():
    """SIGINT, SIGTERM and SIGHUP held while the block runs, delivered when it ends.

    Blocked in this thread (``pthread_sigmask``: they stay pending); one the system
    delivers to another thread (numba's, a progress bar's) is caught and raised again at
    the end. Only in the main thread (elsewhere Python cannot change the handlers).
    """
    main = threading.current_thread() is threading.main_thread()
    if not (main and HELD_SIGNALS and hasattr(signal, "pthread_sigmask")):
        yield
        return
    caught = []
    handlers = {s: signal.signal(s, lambda signum, _frame: caught.append(signum))
                for s in HELD_SIGNALS}  # fmt: skip
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, HELD_SIGNALS)
    try:
        yield
    finally:
        for s, handler in handlers.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # the pending ones arrive now
        for s in dict.fromkeys(caught):
            signal.raise_signal(s)


def _refuse(stage: Staged, rels: list[Path]) -> None:
    """A ParameterError before anything moves when ``out`` holds a folder where a result
    file goes, or a file where a result folder goes."""
    def stop(path: Path, what: str):
        raise ParameterError(f"--out cannot take the results: {str(path)!r} is {what} "
                             f"({str(stage.out)!r} was left as it was)")  # fmt: skip

    for rel in rels:
        for depth in range(1, len(rel.parts)):
            part = stage.out.joinpath(*rel.parts[:depth])
            if os.path.lexists(part) and not part.is_symlink() and not part.is_dir():
                stop(part, "a file where the run writes a folder")
        dest = stage.out / rel
        if dest.is_dir() and not dest.is_symlink():
            stop(dest, "a folder where the run writes a file")
    for _, dest, option in stage.beside:
        if dest.is_dir() and not dest.is_symlink():
            raise ParameterError(f"{option} must name a file, got {str(dest)!r} (a folder; "
                                 f"{str(stage.out)!r} was left as it was)")  # fmt: skip


def _commit(stage: Staged) -> None:
    """Make the staged results visible: each file they replace (a symbolic link too, and a
    link where a subfolder goes) is moved aside into ``stage.root/old``, then the new file
    moved in; the files staged beside ``out`` last. On any failure every step is undone in
    reverse and a one-line ParameterError raised (``out`` as it was); if even that fails,
    the staging folder is kept as ``.fic-kept-*`` and the message names it."""
    files = sorted((f.relative_to(stage.path) for f in stage.path.rglob("*") if f.is_file()),
                   key=_last)  # fmt: skip
    _refuse(stage, files)
    old = stage.root / OLD
    steps = []  # ("aside", path, where it went), ("made", folder), ("in", path)

    def aside(path: Path, where: Path | None = None) -> None:
        if os.path.lexists(path):
            where = where or old / str(len(steps))
            os.replace(path, where)
            steps.append(("aside", path, where))

    written = []
    try:
        old.mkdir()
        for rel in files:
            for depth in range(1, len(rel.parts)):
                folder = stage.out.joinpath(*rel.parts[:depth])
                if folder.is_symlink():
                    aside(folder)
                if not os.path.lexists(folder):
                    folder.mkdir()
                    steps.append(("made", folder))
            dest = stage.out / rel
            stage.replaced += os.path.lexists(dest)
            aside(dest)
            os.rename(stage.path / rel, dest)
            steps.append(("in", dest))
            written.append(dest)
        for name, dest, _ in stage.beside:
            fd, spare = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".fic-old",
                                         dir=dest.parent)  # fmt: skip
            os.close(fd)
            steps.append(("spare", Path(spare)))
            aside(dest, Path(spare))
            os.rename(name, dest)
            steps.append(("in", dest))
    except OSError as exc:
        _undo(stage, steps, exc)
    for step in steps:
        if step[0] == "spare":
            with contextlib.suppress(OSError):
                step[1].unlink()
    folders = {stage.out} | {d.parent for d in written}
    mine = set(written)
    stage.kept = sum(1 for d in folders for f in d.iterdir() if f.is_file() and f not in mine)


def _undo(stage: Staged, steps: list[tuple], exc: OSError) -> None:
    """Undo the steps of :func:`_commit` in reverse after ``exc``; raise the one-line
    ParameterError that says what happened."""
    where = f" {str(exc.filename)!r}" if exc.filename else ""
    why = f"the results could not be moved in ({exc.strerror or exc}{where})"
    try:
        for step in reversed(steps):
            if step[0] == "in":
                os.unlink(step[1])
            elif step[0] == "made":
                os.rmdir(step[1])
            elif step[0] == "aside":
                os.replace(step[2], step[1])
            else:
                step[1].unlink(missing_ok=True)
    except OSError as again:
        kept = stage.out / (KEPT + stage.root.name[len(PARTIAL):])
        with contextlib.suppress(OSError):
            os.rename(stage.root, kept)
        raise ParameterError(f"--out {str(stage.out)!r}: {why}, and the earlier files could "
                             f"not all be put back ({again.strerror or again}); those not "
                             f"back are in {str(kept / OLD)!r}") from None  # fmt: skip
    raise ParameterError(f"--out {str(stage.out)!r}: {why}; it was left as it was") from None


def replaced_note(args, stage: Staged) -> None:
    """Say (stderr, not with -q) that results of an earlier run in ``--out`` were replaced,
    and how many files there are not this run's (an earlier run's that this one did not
    write, e.g. case 1's beside a reproduction of case 2 alone): never silently."""
    if verbosity(args) < 0 or not (stage.replaced or stage.kept):
        return
    def files(n, other=""):
        return f"{n} {other}file{'s' if n > 1 else ''}"

    parts = []
    if stage.replaced:
        parts.append(f"replaced {files(stage.replaced)} of an earlier run in {stage.out}")
    if stage.kept:
        where = (f"{files(stage.kept, 'other ')} there" if stage.replaced
                 else f"{files(stage.kept)} in {stage.out}")  # fmt: skip
        parts.append(f"{where} {'are' if stage.kept > 1 else 'is'} not from this run")
    print(f"fic: {'; '.join(parts)}", file=sys.stderr)


def positive_int(text: str) -> int:
    """An option that counts something: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value}")
    return value


def json_safe(obj):
    """``obj`` with every non-finite float replaced by None (JSON has no inf or NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


# -- exit statuses, verbosity and progress ------------------------------------------------
EXIT_OK = 0
EXIT_PIPE = 1  # the reader of stdout went away
EXIT_BAD_INPUT = 2  # a bad value, file or option: nothing was (or could be) run
EXIT_UNSTABLE = 3  # the contact is unstable: predicted (--strict), detected, or the run stopped
EXIT_FORCE = 4  # the contact force went over the hard limit the user gave (--max-force)
EXIT_INTERNAL = 70  # a bug (sysexits EX_SOFTWARE): one line, the traceback with -v
EXIT_INTERRUPTED = 130


def add_verbosity(p: argparse.ArgumentParser, default=0) -> None:
    """``-q``/``--quiet`` and ``-v``/``--verbose`` (counted) on a parser; a command's
    parser gets them with ``default=argparse.SUPPRESS`` so that ``fic -v run`` and
    ``fic run -v`` mean the same."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="count", default=default,
                   help="no progress and no informational lines (errors, warnings and "
                   "requested data still print)")  # fmt: skip
    g.add_argument("-v", "--verbose", action="count", default=default,
                   help="more detail: the stability check's bounds, timings, progress "
                   "lines also when stderr is not a terminal")  # fmt: skip


def verbosity(args) -> int:
    """-1 quiet, 0 normal, 1 or more verbose."""
    return -1 if getattr(args, "quiet", 0) else int(getattr(args, "verbose", 0) or 0)


def say(args, text: str, level: int = 0) -> None:
    """Print an informational line on stdout when the verbosity is at least ``level``."""
    if verbosity(args) >= level:
        print(text)


class _Bar:
    """A progress bar on a terminal (tqdm), fed ``(done, total, label)``."""

    def __init__(self, stream):
        self.stream = stream
        self.bar = None

    def __call__(self, done: int, total: int, label: str) -> None:
        if self.bar is None:
            from tqdm import tqdm

            fmt = "{desc} {bar} {n_fmt}/{total_fmt} [{elapsed}<{remaining}]"
            self.bar = tqdm(total=total, file=self.stream, leave=False, dynamic_ncols=True,
                            bar_format=fmt)  # fmt: skip
        self.bar.set_description_str(label[:40], refresh=False)
        self.bar.update(done - self.bar.n)
        self.bar.refresh()  # a step is seconds long: show its label now
        if done >= total:
            self.bar.close()


class _Lines:
    """Progress as plain lines (for a log file), fed ``(done, total, label)``."""

    def __init__(self, stream):
        self.stream = stream

    def __call__(self, done: int, total: int, label: str) -> None:
        print(f"fic: [{done}/{total}] {label}", file=self.stream, flush=True)


def progress(args, stream=None):
    """The progress reporter a command uses, or None.

    On a terminal a bar (tqdm) unless ``-q``; not on a terminal (a pipe, a log file, CI)
    nothing by default, one line per step with ``-v``.
    """
    stream = stream or sys.stderr
    level = verbosity(args)
    if level < 0:
        return None
    tty = hasattr(stream, "isatty") and stream.isatty()
    if tty:
        return _Bar(stream)
    return _Lines(stream) if level > 0 else None

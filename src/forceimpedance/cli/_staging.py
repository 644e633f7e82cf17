"""A command's results, all or none: the staging of ``--out`` (:func:`staged`).

A command writes its results into a hidden staging folder inside ``--out``; when it ends
normally they are moved in under a lock on the folder and with the interrupting signals
held, and on a failure the earlier files are put back. What is here: the staging folder and
its writer (:class:`Staged`, :func:`staged`), its lock and the removal of folders whose
writer is gone, the signals held while the files move, and the moves and their undoing.
What a run says about the files it replaced is
:func:`forceimpedance.cli._common.replaced_note`'s.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import tempfile
import threading
from pathlib import Path

from forceimpedance.errors import ParameterError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locks
    fcntl = None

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

"""The ``fic`` command line: one module per command group (:mod:`.analysis`,
:mod:`.simulate`, :mod:`.studies`). Errors of the library and of the file system are printed
as one line, ``fic: error: ...``; warnings as ``fic: warning: ...``. Exit statuses: 0 done;
1 the output could not be written (its reader went away: a closed pipe; standard output
closed); 2 bad input or a bad environment (nothing was run); 3 unstable contact (a gain
beyond the sampled-loop bound with ``--strict``, a sustained force oscillation or growth
found in the run, or a run stopped as diverged or out of the device's limits); 4 the
contact force went over ``--max-force``; 70 an internal error (a bug: one line, the
traceback with ``-v``); 130 interrupted (Ctrl-C), 128 + the signal's number for SIGTERM
(143) and SIGHUP (129).

This module imports the standard library only: :func:`main` puts its handlers (signals,
output streams, errors) in place before it loads numpy, numba, matplotlib and the command
modules, so that nothing that happens from the first line of :func:`main` on is a bare
traceback.

A SIGTERM or SIGHUP raises :class:`Interrupted`, a :class:`KeyboardInterrupt`: whatever
cleans up after Ctrl-C (the staging folders of :func:`~forceimpedance.cli._staging.staged`)
cleans up after them too; a second one of them ends the process at once (the default
action).
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import sys
import threading
import warnings

from forceimpedance import __version__
from forceimpedance.errors import EnvironmentProblem

# the exit statuses (forceimpedance.cli._common has the same names and values; it loads the
# library, this module must not before main's handlers are in place)
_EXIT_PIPE = 1
_EXIT_BAD_INPUT = 2
_EXIT_UNSTABLE = 3
_EXIT_INTERNAL = 70
_EXIT_INTERRUPTED = 130

# Each line runs as it stands (tests/test_cli.py runs them), from a checkout's root.
EXAMPLES = """\
examples:
  fic stability --KF 40 --Ke 2e6           # KF bound and closed-loop poles of one axis
  fic demo --out out/demo                  # 1-dof approach, contact, retract: PNG + CSV
  fic scenarios --show case2               # a scenario's TOML, a start for your own
  fic run case2 --set surface.stiffness=5e5 --every 10 --out out/case2   # any value set
  fic reproduce --case 2 --out out/paper   # the paper's case 2 (Fig. 6d-f) and metrics
  fic sweep examples/sweep_kf.toml --out out/sweep_kf --workers 1   # KF into chatter

exit status: 0 done; 1 output pipe closed (or standard output closed); 2 bad input or
environment; 3 unstable contact (predicted with --strict, detected in the run's force, or
the run stopped as diverged); 4 force over --max-force; 70 internal error (a bug; -v
shows the traceback); 130 interrupted (Ctrl-C; 143 SIGTERM, 129 SIGHUP: cleaned up the
same way).
"""

#: the signals that interrupt a command like Ctrl-C (their cleanup runs), exit 128 + number
INTERRUPTING = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))


class Interrupted(KeyboardInterrupt):
    """A command stopped by a signal (SIGTERM, SIGHUP; ``signum``), raised by the handler
    :func:`main` installs: a :class:`KeyboardInterrupt`, so that the cleanup of Ctrl-C runs
    (a ``finally`` or ``except KeyboardInterrupt`` sees it the same way)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        """The signal's name, e.g. ``"SIGTERM"``."""
        try:
            return signal.Signals(self.signum).name
        except ValueError:  # pragma: no cover - every signal installed has a name
            return f"signal {self.signum}"



def _say(text: str) -> None:
    """One line on stderr, never an error (stderr closed, a pipe gone, a terminal hung up)."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        print(text, file=sys.stderr, flush=True)


class _Sink(io.TextIOBase):
    """What stands for a closed standard stream: takes every write and remembers that
    there was one (``lost``)."""

    def __init__(self, name: str):
        self.name = name
        self.lost = False

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self.lost = self.lost or bool(text)
        return len(text)

    def isatty(self) -> bool:
        return False


class OutputError(Exception):
    """Standard output could not be written (a full disk under ``fic ... > file``, a
    terminal gone): exit status 1, as for a closed pipe."""


class _Guarded:
    """A standard stream whose write errors are :class:`OutputError` (stdout: the command
    stops, exit status 1) or nothing at all (stderr: the line is lost, the command's status
    stands); a closed pipe stays a :class:`BrokenPipeError` on stdout. Everything else is
    the stream's own."""

    def __init__(self, stream, fail: bool):
        self._stream = stream
        self._fail = fail

    def _guard(self, method, *args):
        try:
            return method(*args)
        except (OSError, ValueError) as exc:  # ValueError: the stream closed under us
            if not self._fail:
                return None
            if isinstance(exc, BrokenPipeError):
                raise
            raise OutputError(f"cannot write the standard output: "
                              f"{getattr(exc, 'strerror', None) or exc}") from None  # fmt: skip

    def write(self, text: str) -> int:
        written = self._guard(self._stream.write, text)
        return len(text) if written is None else written

    def flush(self) -> None:
        self._guard(self._stream.flush)

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _occupy(fd: int) -> None:
    """Put /dev/null on the closed descriptor ``fd`` (0, 1 or 2): else the next file opened
    gets it, and whatever writes to the standard descriptor (a C library, a child process)
    would write into that file."""
    try:
        os.fstat(fd)
        return
    except OSError:
        pass
    null = os.open(os.devnull, os.O_RDWR)
    if null != fd:
        os.dup2(null, fd)
        os.close(null)


@contextlib.contextmanager
def _standard_streams():
    """Standard streams that cannot make a command fail: a closed stdout or stderr (``fic
    ... >&-``: Python's ``sys.stdout`` is None) is replaced by a :class:`_Sink` (its
    descriptor by /dev/null); text the streams' encoding cannot hold (a non-ASCII path with
    ``PYTHONIOENCODING=ascii``) is written with backslash escapes. Yields the stdout sink
    (or None): the caller says when output was lost. Restores the streams after."""
    saved = {}
    for fd, name in ((0, "stdin"), (1, "stdout"), (2, "stderr")):
        if getattr(sys, name) is None:
            _occupy(fd)
            saved[name] = None
            if name != "stdin":
                setattr(sys, name, _Sink(f"<{name}>"))
    errors = {}
    for name in ("stdout", "stderr"):
        stream = getattr(sys, name)
        if isinstance(stream, io.TextIOWrapper) and stream.errors == "strict":
            with contextlib.suppress(Exception):  # a stream that cannot: left as it is
                stream.reconfigure(errors="backslashreplace")
                errors[name] = stream
    sink = sys.stdout if isinstance(sys.stdout, _Sink) else None
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _Guarded(sys.stdout, True), _Guarded(sys.stderr, False)
    try:
        yield sink
    finally:
        sys.stdout, sys.stderr = streams
        for stream in errors.values():
            with contextlib.suppress(Exception):
                stream.reconfigure(errors="strict")
        for name, value in saved.items():
            setattr(sys, name, value)


#: The signal that interrupted this process (SIGTERM, SIGHUP), once one has.
_SIGNALLED: int | None = None


def _interrupt_behind(exc: BaseException) -> int | None:
    """The interrupt an exception comes from: a signal received (its number), or Ctrl-C
    (``signal.SIGINT``) in the exception's chain. An interrupt that lands inside a C
    extension's import reaches the command as that import's ImportError (numpy's)."""
    seen = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, KeyboardInterrupt):
            return getattr(e, "signum", None) or signal.SIGINT
        e = e.__cause__ or e.__context__
    return _SIGNALLED


@contextlib.contextmanager
def _interrupting_signals():
    """SIGTERM and SIGHUP raise :class:`Interrupted` (unless the process was started with
    them ignored, as under nohup); a second one takes the default action. Ctrl-C raises
    KeyboardInterrupt as Python's handler does, and is remembered. Only in the main
    thread; the previous handlers are restored after."""
    previous = {}

    def handler(signum, frame):
        global _SIGNALLED
        _SIGNALLED = signum
        for s in previous:  # asked twice: the default action (the process ends now)
            signal.signal(s, signal.SIG_DFL)
        raise Interrupted(signum)

    def ctrl_c(signum, frame):  # Python's own, remembered (see _interrupt_behind)
        global _SIGNALLED
        _SIGNALLED = signum
        raise KeyboardInterrupt

    ctrl_c_before = None
    if threading.current_thread() is threading.main_thread():
        for s in INTERRUPTING:
            old = signal.getsignal(s)
            if old is not signal.SIG_IGN:
                previous[s] = old
                signal.signal(s, handler)
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            ctrl_c_before = signal.signal(signal.SIGINT, ctrl_c)
    try:
        yield
    finally:
        for s, old in previous.items():
            signal.signal(s, old if old is not None else signal.SIG_DFL)
        if ctrl_c_before is not None:
            signal.signal(signal.SIGINT, ctrl_c_before)


def _environment_vars(prefixes: tuple[str, ...]) -> str:
    found = [f"{k}={v!r}" for k, v in sorted(os.environ.items()) if k.startswith(prefixes)]
    return f" ({', '.join(found)})" if found else ""


def _load(module: str, prefixes: tuple[str, ...]):
    """Import ``module``; an error of its own (not a missing module) is the environment's
    (:class:`EnvironmentProblem`, naming the variables that start with ``prefixes``)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise
    except Exception as exc:  # noqa: BLE001 - a library refusing its environment variables
        raise EnvironmentProblem(
            f"{module} refuses this environment{_environment_vars(prefixes)}: {exc}"
        ) from None


def _matplotlib_ready() -> None:
    """matplotlib loaded (a bad ``MPLBACKEND`` raises on import) and drawing into files."""
    matplotlib = _load("matplotlib", ("MPL",))
    try:
        matplotlib.use("Agg")  # figures go to files; no window
    except Exception as exc:  # noqa: BLE001 - as above
        found = _environment_vars(("MPL",))
        raise EnvironmentProblem(f"matplotlib refuses the Agg backend{found}: {exc}") from None


def _parser_class():
    import argparse

    class _Parser(argparse.ArgumentParser):
        """An argument parser whose errors are one line, ``fic: error: ...``, exit status 2."""

        def error(self, message: str):
            _say(f"fic: error: {message} (see fic {self._command()}--help)")
            sys.exit(_EXIT_BAD_INPUT)

        def _command(self) -> str:
            words = self.prog.split()[1:]
            return " ".join(words) + " " if words else ""

    return _Parser


def build_parser():
    """The ``fic`` argument parser with every command (an :class:`argparse.ArgumentParser`;
    building it loads the library, not the analysis, the plots or matplotlib)."""
    import argparse

    from forceimpedance.cli import analysis, realtime, simulate, studies
    from forceimpedance.cli._common import add_verbosity

    p = _parser_class()(
        prog="fic",
        description="Force-impedance control: analysis and simulation.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"fic {__version__}")
    add_verbosity(p)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    analysis.add_parsers(sub)
    simulate.add_parsers(sub)
    studies.add_parsers(sub)
    realtime.add_parsers(sub)
    for command in sub.choices.values():  # fic -v run ... and fic run -v ... alike
        add_verbosity(command, default=argparse.SUPPRESS)
    return p


def _stdout_failed() -> int:
    """stdout cannot be written (its reader went away, a full disk): stop quietly; stdout
    is pointed at /dev/null so that the interpreter's final flush does not fail again."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    return _EXIT_PIPE


def main(argv: list[str] | None = None) -> int:
    """Run ``fic`` with ``argv`` (default: the process arguments); returns the exit status."""
    global _SIGNALLED
    _SIGNALLED = None
    with _standard_streams() as sink, _interrupting_signals():
        status = _main(argv)
        if sink is not None and sink.lost and status == 0:
            _say("fic: error: standard output is closed: the command's report was lost")
            status = _EXIT_PIPE
    return status


#: OpenBLAS's threads for the command line, unless the environment sets them: every matrix
#: the commands factor is a dozen rows at most, and a pool of threads only adds its start
#: and hand-offs (fic design: 1.26 -> 1.09 s, medians of 5 on this 2-core machine; each
#: 3x3 exponential about 10 ms under load with the default pool). Read when numpy loads.
BLAS_THREADS = "1"


def _main(argv: list[str] | None) -> int:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", BLAS_THREADS)  # before numpy loads
    args = None
    words = sys.argv[1:] if argv is None else list(argv)
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        _say(f"fic: warning: {message}")

    try:
        parser = build_parser()  # loads no kernel: fic --help and a parser error stay light
        args = parser.parse_args(argv)
        figures = getattr(args, "figures", True)  # a command without figures says so
        if figures(args) if callable(figures) else figures:
            _matplotlib_ready()
        warnings.showwarning = show
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at exit
        return status
    except BrokenPipeError:
        # the reader went away (fic scenarios | head -1)
        return _stdout_failed()
    except OutputError as exc:
        _say(f"fic: error: {exc}")
        return _stdout_failed()
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", None)
        if signum is None:
            _say("fic: interrupted")
            return _EXIT_INTERRUPTED
        _say(f"fic: interrupted ({exc.name})")
        return 128 + signum
    except EnvironmentProblem as exc:
        _say(f"fic: error: {exc}")
        return _EXIT_BAD_INPUT
    except Exception as exc:  # noqa: BLE001 - the last resort: never a bare traceback
        signum = _interrupt_behind(exc)
        if signum == signal.SIGINT:
            _say("fic: interrupted")
            return _EXIT_INTERRUPTED
        if signum is not None:
            _say(f"fic: interrupted ({Interrupted(signum).name})")
            return 128 + signum
        return _report(exc, args, words)
    finally:
        warnings.showwarning = previous


def _report(exc: Exception, args, words: list[str]) -> int:
    """The exit status and the one line of an error out of a command."""
    from forceimpedance.errors import ForceImpedanceError, SimulationError, StabilityError

    if isinstance(exc, (StabilityError, SimulationError)):
        _say(f"fic: error: {exc}")
        return _EXIT_UNSTABLE
    if isinstance(exc, (ForceImpedanceError, OSError)):
        _say(f"fic: error: {exc}")
        return _EXIT_BAD_INPUT
    if _verbosity(args, words) > 0:
        import traceback

        with contextlib.suppress(OSError, ValueError, AttributeError):
            traceback.print_exception(exc, file=sys.stderr)
    _say(f"fic: internal error: {type(exc).__name__}: {exc} (a bug: please report the "
         "command; -v shows the traceback)")  # fmt: skip
    return _EXIT_INTERNAL


def _verbosity(args, words: list[str]) -> int:
    if args is not None:
        from forceimpedance.cli._common import verbosity

        return verbosity(args)
    return 1 if any(w in ("-v", "--verbose") or (w.startswith("-v") and set(w[1:]) == {"v"})
                    for w in words) else 0  # fmt: skip


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

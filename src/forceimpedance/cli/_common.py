"""Options and helpers shared by the command groups.

The gain and inner-loop options and the dynamics they give, the checks of ``--out`` before a
run and the note of what a run replaced there, the counting option type, JSON without inf or
NaN, the exit statuses, the verbosity options and the progress reporters. The staging of
``--out`` (results all or none: :func:`staged`, :class:`Staged`) is
:mod:`forceimpedance.cli._staging`'s; its names are importable from here as before.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import tempfile
from pathlib import Path

from forceimpedance import _validate as v

# the staging of --out, all or none, is cli/_staging.py's; the commands take it from here
from forceimpedance.cli._staging import (  # noqa: F401
    HELD_SIGNALS,
    KEPT,
    LOCK,
    NEW,
    OLD,
    PARTIAL,
    Staged,
    staged,
)
from forceimpedance.controllers.gains import (
    PAPER_BD,
    PAPER_KD,
    PAPER_KE,
    PAPER_KF,
    PAPER_MD,
    Impedance,
)
from forceimpedance.errors import ParameterError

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


class Default(float):
    """An option's default value: argparse keeps a default that is not a string as it is,
    and converts a value typed on the command line to a plain float, so that
    :func:`given` tells them apart whatever the value."""


def given(args, name: str) -> bool:
    """Whether option ``name`` (its dest) was given on the command line (its default is a
    :class:`Default`)."""
    value = getattr(args, name, None)
    return value is not None and not isinstance(value, Default)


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
        default=Default(400.0),
        help="inner-loop bandwidth [rad/s] (default %(default)g)",
    )
    p.add_argument(
        "--inner-damping",
        type=float,
        default=Default(2.0**-0.5),
        help="second-order inner-loop damping ratio (default %(default).4g)",
    )


def check_inner_loop_options(args) -> None:
    """``--inner-bandwidth`` and ``--inner-damping`` given for an ``--inner-loop`` kind that
    does not read them (whatever the value): refused (one line), never ignored."""
    if args.inner_loop == "ideal" and given(args, "inner_bandwidth"):
        raise v.ParameterError(f"--inner-bandwidth applies to --inner-loop first_order or "
                               f"second_order, got {args.inner_bandwidth:g} rad/s with "
                               f"--inner-loop ideal")  # fmt: skip
    if args.inner_loop != "second_order" and given(args, "inner_damping"):
        raise v.ParameterError(f"--inner-damping applies to --inner-loop second_order, got "
                               f"{args.inner_damping:g} with --inner-loop "
                               f"{args.inner_loop}")  # fmt: skip


def inner_loop(args):
    """The ``Gaa(s)`` of the inner-loop options (:func:`check_inner_loop_options` first)."""
    from forceimpedance.plants.onedof import InnerLoop  # at use: the parser loads no kernel

    check_inner_loop_options(args)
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

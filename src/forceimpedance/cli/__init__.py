"""The ``fic`` command line: one module per command group (:mod:`.analysis`,
:mod:`.simulate`, :mod:`.studies`). Errors of the library and of the file system are printed
as one line, ``fic: error: ...``, with exit status 2; warnings as ``fic: warning: ...``."""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import matplotlib

from forceimpedance import __version__
from forceimpedance.cli import analysis, simulate, studies
from forceimpedance.errors import ForceImpedanceError


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``fic: error: ...``, exit status 2."""

    def error(self, message: str):
        print(f"fic: error: {message} (see fic {self._command()}--help)", file=sys.stderr)
        sys.exit(2)

    def _command(self) -> str:
        words = self.prog.split()[1:]
        return " ".join(words) + " " if words else ""


def build_parser() -> argparse.ArgumentParser:
    """The ``fic`` argument parser with every command."""
    p = _Parser(prog="fic", description="Force-impedance control: analysis and simulation.")
    p.add_argument("--version", action="version", version=f"fic {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    analysis.add_parsers(sub)
    simulate.add_parsers(sub)
    studies.add_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``fic`` with ``argv`` (default: the process arguments); returns the exit status."""
    matplotlib.use("Agg")  # figures go to files; no window
    parser = build_parser()
    args = parser.parse_args(argv)

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"fic: warning: {message}", file=sys.stderr)

    previous = warnings.showwarning
    warnings.showwarning = show
    try:
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at exit
        return status
    except BrokenPipeError:
        # the reader went away (fic scenarios | head -1): stop quietly; stdout is pointed
        # at /dev/null so that the interpreter's final flush does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print("fic: interrupted", file=sys.stderr)
        return 130
    except (ForceImpedanceError, OSError) as exc:
        print(f"fic: error: {exc}", file=sys.stderr)
        return 2
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

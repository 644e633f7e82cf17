"""The ``fic`` command line: one module per command group (:mod:`.analysis`,
:mod:`.simulate`, :mod:`.studies`). Errors of the library and of the file system are printed
as one line, ``fic: error: ...``; warnings as ``fic: warning: ...``. Exit statuses: 0 done;
1 the reader of the output went away (a closed pipe); 2 bad input (nothing was run); 3
unstable contact (a gain beyond the sampled-loop bound with ``--strict``, a sustained force
oscillation or growth found in the run, or a run stopped as diverged or out of the device's
limits); 70 an internal error (a bug: one line, the traceback with ``-v``); 130 interrupted
(Ctrl-C)."""

from __future__ import annotations

import argparse
import os
import sys
import traceback
import warnings

from forceimpedance import __version__
from forceimpedance.cli import analysis, simulate, studies
from forceimpedance.cli._common import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_PIPE,
    EXIT_UNSTABLE,
    add_verbosity,
    verbosity,
)
from forceimpedance.errors import ForceImpedanceError, SimulationError, StabilityError

# Each line runs as it stands (tests/test_cli.py runs them), from a checkout's root.
EXAMPLES = """\
examples:
  fic stability --KF 40 --Ke 2e6           # KF bound and closed-loop poles of one axis
  fic demo --out out/demo                  # 1-dof approach, contact, retract: PNG + CSV
  fic scenarios --show case2               # a scenario's TOML, a start for your own
  fic run case2 --set surface.stiffness=5e5 --every 10 --out out/case2   # any value set
  fic reproduce --case 2 --out out/paper   # the paper's case 2 (Fig. 6d-f) and metrics
  fic sweep examples/sweep_kf.toml --out out/sweep_kf --workers 1   # KF into chatter

exit status: 0 done; 1 output pipe closed; 2 bad input; 3 unstable contact (predicted with
--strict, detected in the run's force, or the run stopped as diverged); 70 internal error
(a bug; -v shows the traceback); 130 interrupted.
"""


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
    p = _Parser(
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
    for command in sub.choices.values():  # fic -v run ... and fic run -v ... alike
        add_verbosity(command, default=argparse.SUPPRESS)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``fic`` with ``argv`` (default: the process arguments); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    import matplotlib  # here, not at import: fic --help and a parser error stay light

    matplotlib.use("Agg")  # figures go to files; no window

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
        return EXIT_PIPE
    except KeyboardInterrupt:
        print("fic: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (StabilityError, SimulationError) as exc:
        print(f"fic: error: {exc}", file=sys.stderr)
        return EXIT_UNSTABLE
    except (ForceImpedanceError, OSError) as exc:
        print(f"fic: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # noqa: BLE001 - the last resort: never a bare traceback
        if verbosity(args) > 0:
            traceback.print_exc()
        print(f"fic: internal error: {type(exc).__name__}: {exc} (a bug: please report the "
              "command; -v shows the traceback)", file=sys.stderr)  # fmt: skip
        return EXIT_INTERNAL
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""Command ``rt-check``: CPU time and allocations of the Python controller step, and the C
core's step beside it (:mod:`forceimpedance.studies.rt_check`)."""

from __future__ import annotations

import argparse
import json

from forceimpedance.cli._common import json_safe, progress

#: What the figures are and are not, printed under the table.
NOTES = """\
CPU time of each step (time.thread_time_ns before and after it, the clock's own
{overhead:.0f} ns included), not wall-clock jitter: whether a loop meets its deadlines
depends on the scheduler, interrupts and the other processes, which this does not measure
(a 1 kHz Python loop on the 2-core machine this package is developed on showed 8-22 ms at
the 99.9th percentile of its period, with or without SCHED_FIFO).
The garbage collector was frozen and disabled during the loop (gc.collect(); gc.freeze();
gc.disable()): one full collection of this process took {gc_ms:.1f} ms ({tracked} objects
tracked) against a period of 1-2 ms; freeze keeps today's objects out of every later
collection, disable stops automatic ones (collect at a moment of your choosing).
Allocations: tracemalloc over {alloc_steps} steps per row (none: not one block); the plain
Controller.step on the same arrays allocates ({plain} B outstanding at its peak).
Inputs: {inputs}."""


def steps_option(text: str) -> int:
    """``--steps``: an integer in [100, 1e8], written as an integer or a float (2e4)."""
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is None or value != value or value in (float("inf"), float("-inf")) or \
            value != int(value) or not 100 <= value <= 1e8:  # fmt: skip
        raise argparse.ArgumentTypeError(f"must be an integer in [100, 1e8] (steps timed per "
                                         f"law and axis count), got {text!r}")  # fmt: skip
    return int(value)


def laws_option(text: str) -> tuple[str, ...]:
    """``--laws``: comma-separated registered law names (checked when the command runs)."""
    names = tuple(n.strip() for n in text.split(","))
    if not text.strip() or any(not n for n in names):
        raise argparse.ArgumentTypeError(f"must be comma-separated law names, got {text!r}")
    return names


def cmd_rt_check(args) -> int:
    from forceimpedance.studies import rt_check

    result = rt_check.run(args.laws, args.steps, progress=progress(args), c_core=not args.no_c,
                          c_build=args.c_build)  # fmt: skip
    if args.json:
        print(json.dumps(json_safe(result.as_dict())))
        return 0
    print(f"CPU time per controller step [us] ({result.clock}; "
          f"{'numba-compiled' if result.compiled else 'interpreted: numba not used'})")  # fmt: skip
    print(f"{'law':26s} {'axes':>4s} {'steps':>9s} {'median':>7s} {'p99':>7s} {'p99.9':>7s} "
          f"{'max':>8s} {'C median':>8s}  allocations")  # fmt: skip
    for c in result.checks:
        c_ns = result.c_median_ns(c.law, c.n_axes)
        c_col = f"{c_ns / 1e3:8.3f}" if c_ns is not None else f"{'-':>8s}"
        alloc = "none" if c.zero_alloc else (
            f"ALLOCATES: {c.alloc_peak_bytes} B peak, {c.alloc_retained_bytes} B kept"
        )  # fmt: skip
        us = (c.median_ns, c.p99_ns, c.p999_ns)
        print(
            f"{c.law:26s} {c.n_axes:4d} {c.steps:9d} "
            + " ".join(f"{x / 1e3:7.2f}" for x in us)
            + f" {c.max_ns / 1e3:8.2f} {c_col}  {alloc}"
        )
    alloc_steps = sorted({c.alloc_steps for c in result.checks})
    print()
    print(NOTES.format(overhead=result.clock_overhead_ns, gc_ms=result.gc_full_ms,
                       tracked=result.gc_tracked_objects,
                       alloc_steps="/".join(str(s) for s in alloc_steps),
                       plain=result.plain_step_alloc_peak_bytes, inputs=result.inputs))  # fmt: skip
    print(result.c_note)
    return 0


def add_parsers(sub) -> None:
    """Register ``rt-check`` on the subparsers ``sub``."""
    rt = sub.add_parser(
        "rt-check",
        help="CPU time and allocations per controller step, every law, 1 and 6 axes",
        description="Time the controller's zero-allocation step (Controller.realtime_step) "
        "for every registered law and for 1 and 6 axes over the measured inputs of a "
        "contact: CPU time per step (median, 99th and 99.9th percentiles, maximum), the "
        "allocations per step (tracemalloc: none expected), with the garbage collector "
        "frozen and disabled during the loop; beside it the C99 core's step of the same law "
        "and axis count (median CPU time per step, timed in blocks inside C; the core built "
        "on demand with cmake, or the column left out with a note saying why). CPU time, "
        "not wall-clock jitter: this does not validate deadlines.",
    )
    rt.add_argument("--steps", type=steps_option, default=1_000_000,
                    help="steps timed per law and axis count, an integer in [100, 1e8] "
                    "(default 1e6: 1 to 2 minutes in all)")  # fmt: skip
    rt.add_argument("--laws", type=laws_option, default=None, metavar="NAMES",
                    help="comma-separated registered laws (default: every one; an unknown "
                    "name is refused with the list)")  # fmt: skip
    rt.add_argument("--c-build", metavar="DIR", default=None,
                    help="the C core's build folder (cmake -S c -B DIR; its libfic_testing.so "
                    "used if there, else built into it); default: built on demand with "
                    "cmake into the user's cache (~/.cache/forceimpedance), once per "
                    "version of c/")  # fmt: skip
    rt.add_argument("--no-c", action="store_true",
                    help="do not time the C core's step (the 'C median' column)")  # fmt: skip
    rt.add_argument("--json", action="store_true", help="print one JSON object (times in ns)")
    rt.set_defaults(func=cmd_rt_check)

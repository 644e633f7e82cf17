"""Commands of the studies: ``sweep``, ``compare``, ``bench``."""

from __future__ import annotations

import argparse
import json
import os
import shlex
import tempfile
from pathlib import Path

from forceimpedance.cli._common import (
    check_out,
    out_folder,
    positive_int,
    progress,
    replaced_note,
    say,
    staged,
)
from forceimpedance.errors import ParameterError

# The commands import the studies and plots when called (fic --help stays light).


def cmd_sweep(args) -> int:
    from forceimpedance.plotting.sweep import summary_plots
    from forceimpedance.studies import loader
    from forceimpedance.studies.provenance import provenance
    from forceimpedance.studies.scenario import load
    from forceimpedance.studies.sweep import run_sweep, write_table
    from forceimpedance.studies.sweep_spec import load_spec

    spec = load_spec(args.spec)
    out = check_out(args.out)
    counts = run_sweep(spec, out, args.workers, args.scheduler, progress(args) or False,
                       write_results=False)  # fmt: skip
    data, _ = loader.read(Path(args.spec), "sweep spec")
    record = provenance([load(spec.scenario)], extra={
        "sweep_spec": {"source": str(args.spec), "data": data,
                       "scenario": spec.scenario},  # resolved: from the spec's folder
        "points": spec.points})  # fmt: skip
    with staged(out) as stage:  # the table, its figures and provenance: all or none
        write_table(counts["rows"], spec.names, stage.path / "results.csv")
        summary_plots(counts["rows"], spec.names, stage.path)
        (stage.path / "provenance.json").write_text(json.dumps(record, indent=2, default=str))
    replaced_note(args, stage)
    say(args, f"{counts['points']} points: {counts['computed']} computed, {counts['reused']} "
              f"reused, {counts['elsewhere']} by another sweep, {counts['failed']} failed, "
              f"{counts['unstable']} with unstable contact (contact_status); wrote "
              f"{out / 'results.csv'} and provenance.json")  # fmt: skip
    return 0


def cmd_compare(args) -> int:
    from forceimpedance.plotting.compare import plot_compare
    from forceimpedance.studies import compare
    from forceimpedance.studies.provenance import provenance, suite_provenance

    for path in args.law or ():  # laws of one's own join the registered ones
        load_law_file(path)
    controllers = None if args.controllers is None else controller_list(args.controllers)
    cases = compare.load_suite(args.suite)  # a bad suite is refused before any folder
    out = check_out(args.out)
    if args.doc:
        check_doc(args.doc)
    rows = compare.run_suite(args.suite, args.quick, controllers, progress(args))
    md = compare.markdown(rows, cases, compare_command(args, controllers))
    with staged(out) as stage:
        compare.write_csv(rows, stage.path / "compare.csv")
        (stage.path / "compare.md").write_text(md + "\n")
        plot_compare(rows, stage.path)
        ran = [c for c in cases if c.quick] if args.quick else cases
        extra = {"suite": str(args.suite), "quick": args.quick, "cases": suite_provenance(ran),
                 "controllers": sorted({r["controller"] for r in rows})}  # fmt: skip
        (stage.path / "provenance.json").write_text(
            json.dumps(provenance([], extra=extra), indent=2, default=str)
        )
        if args.doc:  # moved in with the results, or neither is
            stage.write_beside(args.doc, md + "\n", "--doc")
    replaced_note(args, stage)
    failed = sum(r["status"] != "ok" for r in rows)
    say(args, f"{len(rows)} runs ({failed} stopped early, see status); wrote {out}/compare.csv, "
              "compare.md, plots and provenance.json")  # fmt: skip
    return 0


def check_doc(text: str) -> Path:
    """The ``--doc`` value, before the suite runs: a file path whose folder exists (it is
    not created) and takes a new file (the system's word: a file is made there and
    removed); an empty path, a folder or a missing or read-only folder is refused."""
    doc = Path(text)
    if not text.strip() or doc.is_dir():
        raise ParameterError(f"--doc must name a file, got {text!r}")
    folder = doc.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise ParameterError(f"--doc must be a file in a folder that exists and you may write "
                             f"in, got {text!r}")  # fmt: skip
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise ParameterError(f"--doc must be a file in a folder that exists and you may write "
                             f"in, got {text!r} ({exc.strerror or exc})") from None  # fmt: skip
    return doc


def load_law_file(path: str) -> tuple[str, ...]:
    """Load a ``--law`` file (:func:`forceimpedance.laws.load_file`); its errors are bad
    input (ParameterError, one line)."""
    from forceimpedance.controllers.registry import load_file

    try:
        return load_file(path)
    except ParameterError as exc:
        raise ParameterError(f"--law: {exc}") from None


def controller_list(text: str) -> list[str]:
    """The ``--controllers`` value: comma-separated keys of
    registered laws (:func:`forceimpedance.laws.names`), each once; an empty list, an empty
    item or an unknown name is bad input (ParameterError)."""
    from forceimpedance.controllers import registry

    known = registry.names()
    allowed = ", ".join(known)
    names = [n.strip() for n in text.split(",")]
    if not any(names):
        raise ParameterError(f"--controllers must name at least one of {allowed}, got {text!r}")
    for n in names:
        if n not in known:
            what = "an empty name" if not n else repr(n)
            raise ParameterError(f"--controllers must be a comma-separated list of {allowed}; "
                                 f"got {what} in {text!r}")  # fmt: skip
    if len(set(names)) != len(names):
        raise ParameterError(f"--controllers names a controller twice: {text!r}")
    return names


def compare_command(args, controllers: list[str] | None) -> str:
    """The ``fic compare`` command line that reproduces this run (compare.md's header):
    every option that changes what runs or where it is written."""
    words = ["fic", "compare"]
    if args.suite != "contact":
        words += ["--suite", str(args.suite)]
    if args.quick:
        words.append("--quick")
    for path in args.law or ():
        words += ["--law", str(path)]
    if controllers is not None:
        words += ["--controllers", ",".join(controllers)]
    words += ["--out", str(args.out)]
    if args.doc:
        words += ["--doc", str(args.doc)]
    return shlex.join(words)


def cmd_bench(args) -> int:
    from forceimpedance.studies import bench

    figures = bench.run(quick=args.quick)
    if args.json:
        print(json.dumps(figures))
    else:
        for k, val in figures.items():
            print(f"{k}: {val:.4g}" if isinstance(val, float) else f"{k}: {val}")
    return 0


def _given(what: str):
    """An option's argparse type: its text as given, refused when empty or blank (an empty
    ``--doc`` or ``--scheduler`` would otherwise mean the option was not given)."""

    def check(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"must name {what}, got {text!r}")
        return text

    return check


def add_parsers(sub) -> None:
    """Register this group's commands on the subparsers ``sub``."""
    sw = sub.add_parser(
        "sweep",
        help="grid or Monte Carlo sweep over scenario parameters",
        description="Run a sweep spec (TOML): a grid or Monte Carlo draws over "
        "scenario parameters, on all local cores or a Dask cluster; one CSV row "
        "per run; an interrupted sweep resumes where it stopped.",
    )
    sw.add_argument("spec", help="sweep spec (TOML), see forceimpedance.studies.sweep")
    sw.add_argument(
        "--out", required=True, type=out_folder, help="output folder (created if missing)"
    )
    where = sw.add_mutually_exclusive_group()  # --workers with --scheduler: refused
    where.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="local processes, >= 1 (default: all cores)",
    )
    where.add_argument(
        "--scheduler",
        type=_given("a scheduler address (host:port)"),
        default=None,
        metavar="ADDRESS",
        help="run on the Dask distributed scheduler at ADDRESS instead (not with --workers)",
    )
    sw.set_defaults(func=cmd_sweep)
    cp = sub.add_parser(
        "compare",
        help="run the contact benchmark suite with every controller",
        description="Every controller (the paper's force-impedance law, its stiffness-"
        "adaptive form force_impedance_adaptive, and the baselines) on every case of a suite; "
        "writes compare.csv, compare.md and plots.",
    )
    cp.add_argument("--out", required=True, type=out_folder, help="output directory")
    cp.add_argument("--suite", default="contact", help="shipped suite name or TOML file")
    cp.add_argument("--quick", action="store_true", help="only the cases marked quick")
    cp.add_argument("--controllers", metavar="NAMES",
                    help="comma-separated subset of the controllers, each once, e.g. "
                    "force_impedance,force_impedance_adaptive (default: all; an unknown name "
                    "is refused "
                    "with the list of valid ones)")  # fmt: skip
    cp.add_argument("--doc", type=_given("a file"),
                    help="also write the Markdown table to this path")
    cp.add_argument("--law", action="append", metavar="FILE", type=_given("a .py file"),
                    help="a Python file that registers a law of your own "
                    "(forceimpedance.laws.register); it joins the controllers compared "
                    "(repeat for more files)")  # fmt: skip
    cp.set_defaults(func=cmd_compare)
    b = sub.add_parser(
        "bench",
        help="performance figures (controller step, RCID real-time factor)",
        description="Median microseconds per controller step for 1 and 6 axes from a Python "
        "loop, and the real-time factor of case 1 on the RCID (first call timed apart).",
    )
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.add_argument("--quick", action="store_true", help="fewer steps (rougher figures)")
    b.set_defaults(func=cmd_bench)

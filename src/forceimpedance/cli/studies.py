"""Commands of the studies: ``sweep``, ``compare``, ``bench``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from forceimpedance.cli._common import out_folder, positive_int
from forceimpedance.plotting.compare import plot_compare
from forceimpedance.plotting.sweep import summary_plots
from forceimpedance.studies import bench, compare
from forceimpedance.studies.sweep import load_spec, run_sweep


def cmd_sweep(args) -> int:
    spec = load_spec(args.spec)
    counts = run_sweep(spec, Path(args.out), args.workers, args.scheduler, not args.quiet)
    summary_plots(counts["rows"], spec.names, Path(args.out))
    print(
        f"{counts['points']} points: {counts['computed']} computed, {counts['reused']} reused, "
        f"{counts['failed']} failed; wrote {Path(args.out) / 'results.csv'}"
    )
    return 0


def cmd_compare(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    controllers = args.controllers.split(",") if args.controllers else None

    def progress(i, n, label):
        print(f"\r[{i}/{n}] {label:<40}", end="", file=sys.stderr, flush=True)

    rows = compare.run_suite(args.suite, args.quick, controllers, progress)
    print(file=sys.stderr)
    cases = compare.load_suite(args.suite)
    compare.write_csv(rows, out / "compare.csv")
    cmd = "fic compare" + (" --quick" if args.quick else "") + f" --out {args.out}"
    cmd += f" --doc {args.doc}" if args.doc else ""
    md = compare.markdown(rows, cases, cmd)
    (out / "compare.md").write_text(md + "\n")
    plot_compare(rows, out)
    if args.doc:
        Path(args.doc).write_text(md + "\n")
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"{len(rows)} runs ({failed} stopped early, see status); wrote {out}/compare.csv, "
          f"compare.md and plots")  # fmt: skip
    return 0


def cmd_bench(args) -> int:
    figures = bench.run(quick=args.quick)
    if args.json:
        print(json.dumps(figures))
    else:
        for k, val in figures.items():
            print(f"{k}: {val:.4g}" if isinstance(val, float) else f"{k}: {val}")
    return 0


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
    sw.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="local processes, >= 1 (default: all cores)",
    )
    sw.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask distributed scheduler at ADDRESS instead",
    )
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.set_defaults(func=cmd_sweep)
    cp = sub.add_parser(
        "compare",
        help="run the contact benchmark suite with every controller",
        description="Every controller (force-impedance and the baselines) on every case of "
        "a suite; writes compare.csv, compare.md and plots.",
    )
    cp.add_argument("--out", required=True, type=out_folder, help="output directory")
    cp.add_argument("--suite", default="contact", help="shipped suite name or TOML file")
    cp.add_argument("--quick", action="store_true", help="only the cases marked quick")
    cp.add_argument("--controllers", help="comma-separated subset of the controllers")
    cp.add_argument("--doc", help="also write the Markdown table to this path")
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

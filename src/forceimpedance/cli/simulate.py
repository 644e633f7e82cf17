"""Commands that simulate: ``demo`` (1-dof), ``scenarios``, ``run``, ``reproduce``,
``inner-loop`` (RCID)."""

from __future__ import annotations

import json
from pathlib import Path

from forceimpedance.cli._common import add_gains, add_inner, dynamics, inner_loop, out_folder
from forceimpedance.controllers.gains import DEFAULT_ALPHA
from forceimpedance.plotting.onedof import plot_1dof
from forceimpedance.plotting.rcid import time_panels
from forceimpedance.reports.reproduce import reproduce, run_case
from forceimpedance.sim import Rates
from forceimpedance.studies import loader
from forceimpedance.studies.bandwidth import measure_inner_loop
from forceimpedance.studies.provenance import provenance
from forceimpedance.studies.scenario import load, registry
from forceimpedance.studies.tasks import approach_contact_retract


def cmd_demo(args) -> int:
    free, contact = dynamics(args)
    rates = Rates(args.plant_dt, args.inner_dt, args.controller_dt)
    res = approach_contact_retract(
        Ke=args.Ke, fd=args.fd, KF=args.KF, alpha=args.alpha, impedance=free,
        rates=rates, inner_loop=inner_loop(args),
    )  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    every = max(1, int(round(1e-3 / rates.plant_dt)))
    csv_path = res.to_csv(out / "demo.csv", every=every)
    png_path = plot_1dof(
        res, out / "demo.png", "1-dof force-impedance control: approach, contact, retract"
    )
    shallow = res.window(1.7, 2.0).fe.mean()
    deep = res.window(3.7, 4.0).fe.mean()
    print(f"force on the shallow dwell: {shallow:.2f} N (impedance regime)")
    print(f"force on the deep dwell:    {deep:.2f} N (limit fd = {args.fd:g} N)")
    print(f"peak contact force:         {res.fe.max():.2f} N")
    print(f"largest x - xd:             {(res.x - res.xd).max() * 1e3:.4f} mm")
    print(f"wrote {csv_path} and {png_path}")
    return 0


def cmd_scenarios(args) -> int:
    if args.show:
        load(args.show)  # validated; printed as written
        path, _ = loader.locate(args.show, "scenario")
        print(path.read_text(encoding="utf-8"), end="")
        return 0
    for name, desc in registry().items():
        print(f"{name:10s} {desc}")
    return 0


def cmd_run(args) -> int:
    sc, run, res, metrics = run_case(args.scenario, args.set or ())
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res.to_csv(out / f"{sc.name}.csv", every=args.every)
    time_panels(res, out / f"{sc.name}.png", sc.name)
    metrics["wall_time_s"] = res.meta["wall_time_s"]
    (out / f"{sc.name}_metrics.json").write_text(json.dumps(metrics, indent=2))
    (out / f"{sc.name}_provenance.json").write_text(json.dumps(provenance([sc]), indent=2))
    for k, val in metrics.items():
        print(f"{k}: {val:.6g}" if isinstance(val, float) else f"{k}: {val}")
    print(f"wrote {out / (sc.name + '.csv')}, {out / (sc.name + '.png')} and the metrics")
    return 0


def cmd_reproduce(args) -> int:
    reproduce(Path(args.out), args.set or ())
    print((Path(args.out) / "metrics.md").read_text())
    return 0


def cmd_inner_loop(args) -> int:
    sc = load(args.scenario)
    if args.set:
        sc = sc.with_overrides(args.set)
    resp = measure_inner_loop(sc.build())
    d = resp.as_dict()
    if args.json:
        print(json.dumps(d))
    else:
        print("axis  bandwidth (rad/s)  cross-coupling (max off-axis/on-axis)")
        for ax in d["bandwidth_rad_s"]:
            print(f"{ax:4s}  {d['bandwidth_rad_s'][ax]:17.1f}  {d['cross_coupling'][ax]:.4f}")
    return 0


def add_parsers(sub) -> None:
    """Register this group's commands on the subparsers ``sub``."""
    d = sub.add_parser(
        "demo",
        help="1-dof approach-contact-retract task: PNG plot and CSV",
        description="Simulate one axis approaching an elastic surface, pressing below "
        "and above the force limit, and retracting; writes demo.png and demo.csv.",
    )
    add_gains(d)
    d.add_argument(
        "--fd", type=float, default=100.0, help="force limit fd [N] (default %(default)g)"
    )
    d.add_argument(
        "--alpha",
        type=float,
        default=DEFAULT_ALPHA,
        help="pulling limit factor alpha (default %(default)g)",
    )
    d.add_argument(
        "--plant-dt",
        type=float,
        default=1e-4,
        help="plant integration step [s] (default %(default)g)",
    )
    d.add_argument(
        "--inner-dt", type=float, default=1e-3, help="inner-loop period [s] (default %(default)g)"
    )
    d.add_argument(
        "--controller-dt",
        type=float,
        default=2e-3,
        help="controller period [s] (default %(default)g)",
    )
    add_inner(d, "ideal")
    d.add_argument(
        "--out", required=True, type=out_folder, help="output folder (created if missing)"
    )
    d.set_defaults(func=cmd_demo)
    sc = sub.add_parser(
        "scenarios",
        help="list the registered scenarios",
        description="List the scenarios shipped with the package, or print one to start from.",
    )
    sc.add_argument(
        "--show", metavar="NAME", help="print this scenario's TOML (a start for your own file)"
    )
    sc.set_defaults(func=cmd_scenarios)
    r = sub.add_parser(
        "run",
        help="run a scenario (name or TOML file)",
        description="Run one RCID scenario; writes its CSV, an overview plot and its metrics.",
    )
    r.add_argument("scenario", help="registered name (see 'fic scenarios') or a TOML file")
    r.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario value, e.g. surface.stiffness=2e5 (repeatable)",
    )
    r.add_argument(
        "--out", required=True, type=out_folder, help="output folder (created if missing)"
    )
    r.add_argument(
        "--every",
        type=int,
        default=1,
        help="write every N-th sample to the CSV (default %(default)s)",
    )
    r.set_defaults(func=cmd_run)
    rp = sub.add_parser(
        "reproduce",
        help="the paper's two cases: Fig. 6 panels and metrics",
        description="Run case 1 and case 2; write fig6a.png ... fig6f.png, "
        "metrics.json and metrics.md (and the runs' CSV files).",
    )
    rp.add_argument(
        "--out", required=True, type=out_folder, help="output folder (created if missing)"
    )
    rp.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a value in both scenarios (repeatable)",
    )
    rp.set_defaults(func=cmd_reproduce)
    il = sub.add_parser(
        "inner-loop",
        help="measure the RCID inner loop's bandwidth",
        description="Multisine measurement of the inner acceleration loop on "
        "the full nonlinear RCID model: per-axis bandwidth and cross-coupling.",
    )
    il.add_argument(
        "--scenario", default="case1", help="scenario supplying the device (default %(default)s)"
    )
    il.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a scenario value (repeatable)"
    )
    il.add_argument("--json", action="store_true", help="print one JSON object")
    il.set_defaults(func=cmd_inner_loop)

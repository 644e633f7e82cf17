"""The ``fic`` command line."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from .errors import ForceImpedanceError
from .gains import DEFAULT_ALPHA, PAPER_BD, PAPER_KD, PAPER_KE, PAPER_KF, PAPER_MD, Impedance

INNER_CHOICES = ("ideal", "first_order", "second_order")


def _add_gains(p: argparse.ArgumentParser, loop_options: bool = True) -> None:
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


def _add_inner(p: argparse.ArgumentParser, default: str) -> None:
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


def _inner(args):
    from .plant import InnerLoop

    return InnerLoop(args.inner_loop, args.inner_bandwidth, args.inner_damping)


def _dynamics(args) -> tuple[Impedance, Impedance]:
    def pick(name, fallback):
        val = getattr(args, name)
        return fallback if val is None else val

    Impedance(args.Md, args.Bd, args.Kd, "d")  # validate the desired impedance first
    free = Impedance(pick("Mx", args.Md), pick("Bx", args.Bd), pick("Kx", args.Kd), "x")
    contact = Impedance(pick("Mf", args.Md), pick("Bf", args.Bd), pick("Kf", args.Kd), "f")
    return free, contact


def cmd_stability(args) -> int:
    from . import _validate as v
    from .analysis import (
        characteristic_split,
        closed_loop_equal,
        closed_loop_poles,
        kf_bound_eq16,
        kf_bound_ke_independent,
        kf_max,
        routh_table,
    )

    free, contact = _dynamics(args)
    KF = v.positive("KF", args.KF)
    Ke = v.positive("Ke", args.Ke)
    inner = _inner(args)
    equal = free.same_as(contact)
    bound = kf_max(free, contact, Ke, 0, inner)
    poles = closed_loop_poles(free, contact, KF, Ke, 0, inner)
    p0, p1 = characteristic_split(free, contact, Ke, 0, inner)
    char = np.polyadd(p0, KF * p1)
    if equal and inner.kind == "ideal":
        char = closed_loop_equal(free, KF, Ke).QX  # eq. 15's cubic
    table = routh_table(char)
    stable = bool(np.all(poles.real < 0.0))
    out = {
        "kf_max": bound,
        "KF": KF,
        "Ke": Ke,
        "stable": stable,
        "equal_dynamics": equal,
        "inner_loop": inner.kind,
        "kf_bound_eq16": kf_bound_eq16(args.Md, args.Bd, args.Kd, Ke) if equal else None,
        "kf_bound_ke_independent": kf_bound_ke_independent(args.Md, args.Bd) if equal else None,
        "poles": [{"re": float(p.real), "im": float(p.imag)} for p in poles],
        "characteristic_polynomial": [float(c) for c in char],
        "routh_first_column": [float(c) for c in table[:, 0]],
    }
    if args.json:
        print(
            json.dumps(out, allow_nan=False, default=str)
            if np.isfinite(bound)
            else json.dumps({**out, "kf_max": None, "kf_max_note": "no finite bound"})
        )
        return 0
    print(
        f"inner loop: {inner.kind}"
        + ("" if inner.kind == "ideal" else f" at {inner.bandwidth:g} rad/s")
    )
    print(f"dynamics: {'equal (Fig. 5, eq. 15)' if equal else 'general (eq. 14)'}; Ke = {Ke:g} N/m")
    print(f"KF bound (largest stable KF): {bound:.6g} 1/s")
    if equal:
        print(f"  eq. 16 bound Bd(Kd+Ke)/(Md Ke): {out['kf_bound_eq16']:.6g} 1/s")
        print(f"  Ke-independent bound Bd/Md:     {out['kf_bound_ke_independent']:.6g} 1/s")
    print(f"KF = {KF:g} 1/s: {'stable' if stable else 'UNSTABLE'}")
    print("closed-loop poles [1/s]:")
    for p in poles:
        wn = abs(p)
        zeta = -p.real / wn if wn > 0 else 1.0
        print(f"  {p.real:12.5g} {p.imag:+12.5g}j   |p| = {wn:9.4g} rad/s, zeta = {zeta:6.3f}")
    print("Routh first column:", " ".join(f"{c:.4g}" for c in table[:, 0]))
    return 0


def cmd_demo(args) -> int:
    from .plots import plot_1dof
    from .simulation import Rates
    from .tasks import approach_contact_retract

    free, contact = _dynamics(args)
    rates = Rates(args.plant_dt, args.inner_dt, args.controller_dt)
    res = approach_contact_retract(
        Ke=args.Ke, fd=args.fd, KF=args.KF, alpha=args.alpha, impedance=free,
        rates=rates, inner_loop=_inner(args),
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
    from .scenario import registry

    for name, desc in registry().items():
        print(f"{name:10s} {desc}")
    return 0


def cmd_run(args) -> int:
    from .plots_rcid import time_panels
    from .reproduce import run_case

    sc, run, res, metrics = run_case(args.scenario, args.set or ())
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    res.to_csv(out / f"{sc.name}.csv", every=args.every)
    time_panels(res, out / f"{sc.name}.png", sc.name)
    metrics["wall_time_s"] = res.meta["wall_time_s"]
    (out / f"{sc.name}_metrics.json").write_text(json.dumps(metrics, indent=2))
    for k, val in metrics.items():
        print(f"{k}: {val:.6g}" if isinstance(val, float) else f"{k}: {val}")
    print(f"wrote {out / (sc.name + '.csv')}, {out / (sc.name + '.png')} and the metrics")
    return 0


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    reproduce(Path(args.out), args.set or ())
    print((Path(args.out) / "metrics.md").read_text())
    return 0


def cmd_inner_loop(args) -> int:
    from .rcid.bandwidth import measure_inner_loop
    from .scenario import load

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


def cmd_design(args) -> int:
    from .analysis.design import design_kf
    from .plots_stability import map_ke_kf, map_ratio_kf
    from .simulation.rates import Rates

    free, contact = _dynamics(args)
    rates = Rates(args.inner_dt, args.inner_dt, args.controller_dt)
    inner = _inner(args)
    d = design_kf(free, contact, args.ke_min, args.ke_max, rates.controller_dt, rates.inner_dt,
                  inner, args.delay, args.gain_margin, args.points, args.model)  # fmt: skip
    out = d.as_dict()
    if args.out:
        folder = Path(args.out)
        folder.mkdir(parents=True, exist_ok=True)
        rr = (rates.controller_dt, rates.inner_dt)
        out["maps"] = [
            str(map_ke_kf(free, contact, (args.ke_min, args.ke_max), rr, inner, args.delay,
                          d.KF, folder / "map_ke_kf.png")),
            str(map_ratio_kf(free, contact, d.ke_worst, rr, inner, args.delay,
                             folder / "map_ratio_kf.png")),
        ]  # fmt: skip
    if args.json:
        print(json.dumps(out))
        return 0
    if d.KF == 0.0:
        print(
            f"no positive KF is stable at Ke = {d.ke_worst:.3g} N/m with these dynamics and "
            "rates: the impedance alone is unstable in contact there"
        )
    else:
        print(
            f"designed KF: {d.KF:.4g} 1/s (worst-case bound {d.kf_worst:.4g} 1/s at "
            f"Ke = {d.ke_worst:.3g} N/m, gain margin {d.gain_margin:g})"
        )
    print(
        f"continuous bound at Ke_max: {d.kf_continuous_worst:.4g} 1/s; "
        f"Ke-independent continuous bound Bf Kf Mx/(Kx Mf^2): {d.kf_ke_infinity:.4g} 1/s"
    )
    print("      Ke (N/m)   KF bound (1/s)   least damped pole (rad/s)   damping")

    def cell(x, fmt):
        width = int(fmt.split(".")[0])
        return f"{'-':>{width}}" if x is None else format(x, fmt)

    for row in out["range"]:
        print(
            f"  {row['Ke']:12.4g}   {cell(row['kf_max'], '14.4g')}   "
            f"{cell(row['pole_rad_s'], '25.4g')}   {cell(row['damping'], '7.3f')}"
        )
    for m in out.get("maps", []):
        print(f"wrote {m}")
    return 0


def cmd_stability_report(args) -> int:
    from .stability_report import write_report

    print(f"wrote {write_report(Path(args.out))}")
    return 0


def cmd_sweep(args) -> int:
    from .sweep import load_spec, run_sweep

    spec = load_spec(args.spec)
    counts = run_sweep(spec, Path(args.out), args.workers, args.scheduler, not args.quiet)
    print(
        f"{counts['points']} points: {counts['computed']} computed, {counts['reused']} reused, "
        f"{counts['failed']} failed; wrote {Path(args.out) / 'results.csv'}"
    )
    return 0


def cmd_compare(args) -> int:
    from . import compare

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
    compare.plot(rows, out)
    if args.doc:
        Path(args.doc).write_text(md + "\n")
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"{len(rows)} runs ({failed} stopped early, see status); wrote {out}/compare.csv, "
          f"compare.md and plots")  # fmt: skip
    return 0


def cmd_bench(args) -> int:
    from . import bench

    figures = bench.run(quick=args.quick)
    if args.json:
        print(json.dumps(figures))
    else:
        for k, val in figures.items():
            print(f"{k}: {val:.4g}" if isinstance(val, float) else f"{k}: {val}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="fic", description="Force-impedance control: analysis and simulation."
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser(
        "stability",
        help="KF stability bound and closed-loop poles of one axis",
        description="Largest stable force-loop gain KF (eq. 16, or the general "
        "case of eq. 14, optionally with an inner-loop model) and the closed-loop poles.",
    )
    _add_gains(s)
    _add_inner(s, "ideal")
    s.add_argument("--json", action="store_true", help="print one JSON object (key kf_max in 1/s)")
    s.set_defaults(func=cmd_stability)

    d = sub.add_parser(
        "demo",
        help="1-dof approach-contact-retract task: PNG plot and CSV",
        description="Simulate one axis approaching an elastic surface, pressing below "
        "and above the force limit, and retracting; writes demo.png and demo.csv.",
    )
    _add_gains(d)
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
    _add_inner(d, "ideal")
    d.add_argument("--out", required=True, help="output folder (created if missing)")
    d.set_defaults(func=cmd_demo)

    sc = sub.add_parser(
        "scenarios",
        help="list the registered scenarios",
        description="List the scenarios shipped with the package.",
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
    r.add_argument("--out", required=True, help="output folder (created if missing)")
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
    rp.add_argument("--out", required=True, help="output folder (created if missing)")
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

    dz = sub.add_parser(
        "design",
        help="largest KF with a margin over a stiffness range, at the real rates",
        description="Design the force-loop gain against an uncertain surface stiffness: the "
        "discrete-time bound over [Ke_min, Ke_max] (controller period, inner-loop model and "
        "period, optional computation delay) divided by a gain margin; the least damped "
        "closed-loop pole across the range; stability maps over (Ke, KF) and (Kx/Kf, KF).",
    )
    _add_gains(dz, loop_options=False)  # KF is the result, Ke a range
    _add_inner(dz, "ideal")
    dz.add_argument(
        "--ke-min", type=float, default=1e4, help="smallest stiffness [N/m] (default %(default)g)"
    )
    dz.add_argument(
        "--ke-max", type=float, default=1e7, help="largest stiffness [N/m] (default %(default)g)"
    )
    dz.add_argument(
        "--controller-dt",
        type=float,
        default=2e-3,
        help="controller period [s] (default %(default)g)",
    )
    dz.add_argument(
        "--inner-dt", type=float, default=1e-3, help="inner-loop period [s] (default %(default)g)"
    )
    dz.add_argument("--delay", action="store_true", help="one inner period of computation delay")
    dz.add_argument(
        "--model",
        choices=("gaa", "rcid"),
        default="gaa",
        help="loop model: inner loop as Gaa(s) (gaa) or the RCID axis with its "
        "actuators, force feedforward and observer (rcid) (default %(default)s)",
    )
    dz.add_argument(
        "--gain-margin",
        type=float,
        default=2.0,
        help="KF = worst-case bound / this (default %(default)g)",
    )
    dz.add_argument(
        "--points", type=int, default=13, help="stiffness grid points (default %(default)s)"
    )
    dz.add_argument(
        "--out", default=None, help="folder for the stability maps (PNG, Gaa model); none: no maps"
    )
    dz.add_argument("--json", action="store_true", help="print one JSON object")
    dz.set_defaults(func=cmd_design)

    sr = sub.add_parser(
        "stability-report",
        help="write docs/stability.md and its figures",
        description="Regenerate the stability page (general case, inner loop, "
        "sampling, design, limit cycles) from the analysis and the simulator.",
    )
    sr.add_argument("--out", default="docs", help="folder (default %(default)s)")
    sr.set_defaults(func=cmd_stability_report)

    sw = sub.add_parser(
        "sweep",
        help="grid or Monte Carlo sweep over scenario parameters",
        description="Run a sweep spec (TOML): a grid or Monte Carlo draws over "
        "scenario parameters, on all local cores or a Dask cluster; one CSV row "
        "per run; an interrupted sweep resumes where it stopped.",
    )
    sw.add_argument("spec", help="sweep spec (TOML), see forceimpedance.sweep")
    sw.add_argument("--out", required=True, help="output folder (created if missing)")
    sw.add_argument(
        "--workers", type=int, default=None, help="local processes (default: all cores)"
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
    cp.add_argument("--out", required=True, help="output directory")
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
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"fic: warning: {message}", file=sys.stderr)

    previous = warnings.showwarning
    warnings.showwarning = show
    try:
        return int(args.func(args) or 0)
    except (ForceImpedanceError, OSError) as exc:
        print(f"fic: error: {exc}", file=sys.stderr)
        return 2
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

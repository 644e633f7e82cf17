"""Commands that simulate: ``demo`` (1-dof), ``scenarios``, ``run``, ``reproduce``,
``inner-loop`` (RCID)."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

import numpy as np

from forceimpedance.cli._common import (
    EXIT_FORCE,
    EXIT_OK,
    EXIT_UNSTABLE,
    add_gains,
    add_inner,
    check_inner_loop_options,
    check_out,
    dynamics,
    given,
    inner_loop,
    out_folder,
    positive_int,
    progress,
    replaced_note,
    say,
    staged,
    verbosity,
)
from forceimpedance.cli.bag import add_mcap, check_mcap, write_bag
from forceimpedance.controllers.gains import DEFAULT_ALPHA, PAPER_KF

# The commands import what they run (the studies, the plots, the reports) when called, so
# that ``fic --help`` and a command's parser do not load python-control, scipy.signal or
# matplotlib (tests/test_cli_conventions.py, benchmarks/bench_cli_startup.py).


#: The shipped scenario that is ``fic demo``'s run (its options are overrides of it).
DEMO_SCENARIO = "demo1dof"


def demo_overrides(args) -> list[str]:
    """``fic demo``'s options as ``--set`` overrides of :data:`DEMO_SCENARIO`: the gains
    (``--Mx`` ... ``--Kf`` only when given: they default to ``--*d``), ``--KF``, ``--alpha``,
    ``--Ke`` (``surface.stiffness``), ``--fd`` (``task.fd``), the rates and the inner loop
    (its bandwidth and damping where the kind reads them; given for a kind that does not
    read them, refused: :func:`~forceimpedance.cli._common.check_inner_loop_options`)."""

    check_inner_loop_options(args)  # the options' own names in the error
    sets = [f"gains.{k}={getattr(args, k)!r}" for k in ("Md", "Bd", "Kd", "KF", "alpha")]
    sets += [f"gains.{k}={getattr(args, k)!r}" for k in ("Mx", "Bx", "Kx", "Mf", "Bf", "Kf")
             if getattr(args, k) is not None]  # fmt: skip
    sets += [f"surface.stiffness={args.Ke!r}", f"task.fd={args.fd!r}"]
    sets += [f"rates.{k}={getattr(args, k)!r}" for k in ("plant_dt", "inner_dt",
                                                        "controller_dt")]  # fmt: skip
    sets.append(f"inner_loop.kind={args.inner_loop!r}".replace("'", '"'))
    if args.inner_loop != "ideal" or given(args, "inner_bandwidth"):
        sets.append(f"inner_loop.bandwidth={float(args.inner_bandwidth)!r}")
    if args.inner_loop == "second_order" or given(args, "inner_damping"):
        sets.append(f"inner_loop.damping={float(args.inner_damping)!r}")
    return sets


def check_1dof(run, strict: bool = False) -> bool:
    """The pre-run stability check of a 1-dof run: its controller's KF against the sampled
    loop's bound at the run's stiffness, rates and inner loop
    (:func:`~forceimpedance.analysis.check_controller_stability`); a law whose force loop
    is not the fixed-KF push integrator the bound models is not checked."""
    from forceimpedance.analysis.stability import check_controller_stability

    ctrl = run.controller
    if not ctrl.law.kf_bound:
        return True
    return check_controller_stability(ctrl, run.surface.stiffness, run.inner_loop,
                                      inner_dt=run.rates.inner_dt,
                                      on_unstable="raise" if strict else "warn")  # fmt: skip


def bound_1dof(run) -> float:
    """The sampled loop's largest stable KF of a 1-dof run [1/s] (at its stiffness, rates
    and inner loop)."""
    from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max

    loop = LoopModel.for_plant("1dof", run.rates.controller_dt, run.rates.inner_dt,
                               run.inner_loop)  # fmt: skip
    ctrl = run.controller
    return sampled_kf_max(ctrl.free, ctrl.contact, run.surface.stiffness, loop)


def describe_1dof(run, data: dict) -> str:
    """One line: a 1-dof run's inner loop and rates, and whether the inner loop is the
    scenario's own or the default (second order at 400 rad/s, the library's)."""
    il = run.inner_loop
    gaa = {"ideal": "ideal (Gaa = 1)",
           "first_order": f"first order, {il.bandwidth:g} rad/s",
           "second_order": f"second order, {il.bandwidth:g} rad/s, damping "
                           f"{il.damping:.4g}"}[il.kind]  # fmt: skip
    given = "the scenario's" if "kind" in data.get("inner_loop", {}) else (
        "the default: the library's, simulate_1dof's")
    r = run.rates
    return (f"plant 1dof: inner loop {gaa} ({given}), sampled every {r.inner_dt * 1e3:g} ms; "
            f"controller every {r.controller_dt * 1e3:g} ms; plant step "
            f"{r.plant_dt * 1e3:g} ms")


def cmd_demo(args) -> int:
    from forceimpedance.plotting.onedof import plot_1dof
    from forceimpedance.sim import Rates
    from forceimpedance.studies.provenance import provenance
    from forceimpedance.studies.scenario import load, simulate

    out = check_out(args.out)
    # the options' own checks first (their messages name the options' quantities)
    free, contact = dynamics(args)
    inner_loop(args)
    rates = Rates(args.plant_dt, args.inner_dt, args.controller_dt)
    sets = demo_overrides(args)
    sc = load(DEMO_SCENARIO).with_overrides(sets)
    run = sc.build()
    check_1dof(run, args.strict)
    res = simulate(run)
    with staged(out) as stage:
        every = max(1, int(round(1e-3 / rates.plant_dt)))
        res.to_csv(stage.path / "demo.csv", every=every)
        plot_1dof(res, stage.path / "demo.png",
                  "1-dof force-impedance control: approach, contact, retract")  # fmt: skip
        demo = {k: getattr(args, k) for k in ("Ke", "fd", "KF", "alpha", "plant_dt", "inner_dt",
                                              "controller_dt", "strict")}  # fmt: skip
        prov = provenance([sc], extra={"demo": {
            **demo, "impedance": [free.M[0], free.B[0], free.K[0]],
            "contact": [contact.M[0], contact.B[0], contact.K[0]],
            "scenario": DEMO_SCENARIO, "set": sets}})  # fmt: skip
        (stage.path / "demo_provenance.json").write_text(json.dumps(prov, indent=2,
                                                                    default=float))  # fmt: skip
    replaced_note(args, stage)
    csv_path, png_path = out / "demo.csv", out / "demo.png"
    shallow = res.window(1.7, 2.0).fe.mean()
    deep = res.window(3.7, 4.0).fe.mean()
    say(args, f"force on the shallow dwell: {shallow:.2f} N (impedance regime)")
    say(args, f"force on the deep dwell:    {deep:.2f} N (limit fd = {args.fd:g} N)")
    say(args, f"peak contact force:         {res.fe.max():.2f} N")
    say(args, f"largest |x - xd|:           {np.abs(res.x - res.xd).max() * 1e3:.4g} mm")
    say(args, f"contact status:             {res.contact_status.status}")
    say(args, f"  {res.contact_status.describe()}", 1)
    say(args, f"  {describe_1dof(run, sc.data)}", 1)
    say(args, f"wrote {csv_path}, {png_path} and demo_provenance.json")
    return hard_limit(args, res, status_code(res.contact_status))


def status_code(*statuses) -> int:
    """Exit status 3 when a run's contact status is not ok (the library has warned)."""
    return EXIT_OK if all(s.ok for s in statuses) else EXIT_UNSTABLE


def positive_force(text: str) -> float:
    """A force option [N]: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a force > 0 [N], got {text!r}") from None
    if not (np.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite force > 0 [N], got {value!r}")
    return value


def add_max_force(p) -> None:
    """--max-force: a hard limit of the normal contact force, checked on the run."""
    p.add_argument(
        "--max-force",
        type=positive_force,
        default=None,
        metavar="N",
        help="hard limit of the normal contact force [N], the impact included: a run whose "
        f"force goes over it says so and exits with status {EXIT_FORCE} (its files are "
        "written: they show what happened)",
    )


def hard_limit(args, res, status: int) -> int:
    """The exit status with --max-force checked on the run's normal contact force
    (``fe_z``, ``fe`` on the 1-dof plant): over the limit, one line on stderr and status
    :data:`EXIT_FORCE` (unless the contact was already unstable, status 3)."""
    if args.max_force is None:
        return status
    fe = res.signals["fe_z"] if "fe_z" in res.names else res.signals["fe"]
    i = int(np.argmax(fe))
    peak, t = float(fe[i]), float(res.t[i])
    if peak <= args.max_force:
        say(args, f"largest contact force {peak:.4g} N, under --max-force {args.max_force:g} N")
        return status
    print(f"fic: error: the contact force reached {peak:.4g} N at t = {t:.4g} s, over "
          f"--max-force {args.max_force:g} N (exit status {EXIT_FORCE})", file=sys.stderr)
    return status if status != EXIT_OK else EXIT_FORCE


def cmd_scenarios(args) -> int:
    from forceimpedance.studies import loader
    from forceimpedance.studies.scenario import load, registry

    if args.show is not None:
        load(args.show)  # validated; printed as written (an empty name is refused)
        path, _ = loader.locate(args.show, "scenario")
        print(path.read_text(encoding="utf-8"), end="")
        return 0
    for name, desc in registry().items():
        print(f"{name:10s} {desc}")
    return 0


def cmd_run(args) -> int:
    from forceimpedance.plotting.rcid import time_panels
    from forceimpedance.reports.reproduce import run_scenario
    from forceimpedance.studies.metrics import format_metric
    from forceimpedance.studies.scenario import load
    from forceimpedance.studies.stability_check import rcid_bound

    out = check_out(args.out)
    check_mcap(args)
    first = load(args.scenario)
    if args.set:
        first = first.with_overrides(list(args.set))
    if first.data.get("plant") == "1dof":
        return _run_1dof(args, out, first)
    sc, run, res, metrics = run_scenario(args.scenario, args.set or (), args.strict)
    law = run.law.law
    if verbosity(args) > 0 and law.kf_bound and run.plant == "rcid":
        say(args, f"stability check: RCID axis model bound {rcid_bound(run):.4g} 1/s at "
                  f"Ke = {run.surface.stiffness:g} N/m, {run.rates.controller_dt * 1e3:g} ms "
                  f"/ {run.rates.inner_dt * 1e3:g} ms")  # fmt: skip
    kf = np.atleast_1d(sc.data.get("gains", {}).get("KF", PAPER_KF))
    if "KF" not in law.options and np.any(kf != PAPER_KF):  # a KF the scenario chose
        warnings.warn(f"gains.KF is ignored by controller {law.name} (not one of its options: "
                      f"{', '.join(law.options) or 'none'})", UserWarning, stacklevel=2)
    if not law.kf_bound:  # the pre-run bound is of the fixed-KF push integrator
        say(args, f"stability check: none before the run for {law.name} (the RCID axis "
                  "model's bound is the paper's law's); the run's contact status judges it",
            1)  # fmt: skip
    _write_run(args, out, sc, res, metrics, time_panels)
    write_bag(args, run, res)
    for k, val in metrics.items():  # an undefined metric (None) says so; never "-0"
        say(args, f"{k}: {format_metric(val)}")
    say(args, f"  {res.contact_status.describe()}", 1)
    say(args, f"wrote {out / (sc.name + '.csv')}, {out / (sc.name + '.png')}, the metrics and "
              "the provenance")  # fmt: skip
    return hard_limit(args, res, status_code(res.contact_status))


def _write_run(args, out, sc, res, metrics, plot) -> None:
    """A run's files, all or none: its CSV, its figure (``plot(result, path, title)``), its
    metrics and its provenance."""
    from forceimpedance.studies.provenance import provenance

    with staged(out) as stage:
        res.to_csv(stage.path / f"{sc.name}.csv", every=args.every)
        plot(res, stage.path / f"{sc.name}.png", sc.name)
        (stage.path / f"{sc.name}_metrics.json").write_text(json.dumps(metrics, indent=2))
        (stage.path / f"{sc.name}_provenance.json").write_text(
            json.dumps(provenance([sc]), indent=2))  # fmt: skip
    replaced_note(args, stage)


def _run_1dof(args, out, sc) -> int:
    """``fic run`` of a 1-dof scenario: its inner loop and rates printed, the pre-run
    stability check (:func:`check_1dof`), the run, its CSV, plot, metrics and provenance."""
    import types

    from forceimpedance.plotting.onedof import plot_1dof
    from forceimpedance.reports.reproduce import run_scenario
    from forceimpedance.studies.metrics import format_metric

    run = sc.build()
    say(args, describe_1dof(run, sc.data))
    law = run.controller.law
    if law.kf_bound:
        say(args, f"stability check: sampled-loop bound {bound_1dof(run):.4g} 1/s at Ke = "
                  f"{run.surface.stiffness:g} N/m (KF = "
                  f"{float(run.controller.force_loop.KF[0]):g} 1/s)", 1)  # fmt: skip
        check_1dof(run, args.strict)
    else:
        say(args, f"stability check: none before the run for {law.name} (the sampled "
                  "bound is the paper's law's); the run's contact status judges it", 1)
    kf = np.atleast_1d(sc.data.get("gains", {}).get("KF", PAPER_KF))
    if "KF" not in law.options and np.any(kf != PAPER_KF):  # a KF the scenario chose
        warnings.warn(f"gains.KF is ignored by controller {law.name} (not one of its options: "
                      f"{', '.join(law.options) or 'none'})", UserWarning, stacklevel=2)
    sc, run, res, metrics = run_scenario(args.scenario, args.set or (), args.strict)
    _write_run(args, out, sc, res, metrics, plot_1dof)
    # the bag's writer reads the law off the run (run.law.law): the 1-dof run's controller
    write_bag(args, types.SimpleNamespace(plant=run.plant, law=run.controller), res)
    for k, val in metrics.items():  # an undefined metric (None) says so; never "-0"
        say(args, f"{k}: {format_metric(val)}")
    say(args, f"  {res.contact_status.describe()}", 1)
    say(args, f"wrote {out / (sc.name + '.csv')}, {out / (sc.name + '.png')}, the metrics and "
              "the provenance")  # fmt: skip
    return hard_limit(args, res, status_code(res.contact_status))


def cmd_reproduce(args) -> int:
    from forceimpedance.reports.reproduce import reproduce

    cases = tuple(dict.fromkeys(f"case{c}" for c in args.case)) if args.case else ("case1", "case2")
    out = check_out(args.out)
    with staged(out) as stage:
        metrics = reproduce(stage.path, args.set or (), cases, args.strict, progress(args))
    replaced_note(args, stage)
    say(args, (out / "metrics.md").read_text())
    bad = [c for c, m in metrics.items() if m["contact_status"] != "ok"]
    return EXIT_UNSTABLE if bad else EXIT_OK


def cmd_inner_loop(args) -> int:
    from forceimpedance.errors import ParameterError
    from forceimpedance.studies.bandwidth import measure_inner_loop
    from forceimpedance.studies.scenario import load

    sc = load(args.scenario)
    if args.set:
        sc = sc.with_overrides(args.set)
    run = sc.build()
    if run.plant != "rcid":  # an arm's joint servo is not the RCID's inner loop
        plant = sc.data.get("plant", "rcid")
        raise ParameterError(f"--scenario must be an RCID scenario (plant = \"rcid\"): the "
                             f"command measures the RCID's inner loop; got {sc.name!r} (plant "
                             f"= {plant!r})")  # fmt: skip
    resp = measure_inner_loop(run)
    d = resp.as_dict()
    if args.json:
        print(json.dumps(d))
    else:
        print("axis  bandwidth (rad/s)  cross-coupling (max off-axis/on-axis)")
        for ax in d["bandwidth_rad_s"]:
            print(f"{ax:4s}  {d['bandwidth_rad_s'][ax]:17.1f}  {d['cross_coupling'][ax]:.4f}")
    return 0


def add_strict(p) -> None:
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse to run (exit 3) a force-loop gain at or beyond the sampled-loop bound "
        "at the run's real rates (default: a warning)",
    )


def add_parsers(sub) -> None:
    """Register this group's commands on the subparsers ``sub``."""
    _add_demo(sub)
    _add_scenarios(sub)
    _add_run(sub)
    _add_reproduce(sub)
    _add_inner_loop(sub)


def _add_demo(sub) -> None:
    """``fic demo``: the 1-dof task's gains, force limit, rates, inner loop and output folder."""
    d = sub.add_parser(
        "demo",
        help="1-dof approach-contact-retract task: PNG plot and CSV",
        description="Simulate one axis approaching an elastic surface, pressing below "
        "and above the force limit, and retracting; writes demo.png and demo.csv. The run is "
        "the shipped scenario demo1dof (fic scenarios --show demo1dof) with the options as "
        "its overrides: fic run demo1dof --set KEY=VALUE runs the same with any key. Before "
        "the run KF is checked against the sampled loop's bound at the real rates; after it "
        "the force is checked for chatter, a limit cycle, growth or contact lost (exit "
        "status 3; a decaying oscillation is ok).",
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
    add_strict(d)
    add_max_force(d)
    d.set_defaults(func=cmd_demo)


def _add_scenarios(sub) -> None:
    """``fic scenarios``: the list of registered scenarios, or one printed (``--show``)."""
    sc = sub.add_parser(
        "scenarios",
        help="list the registered scenarios",
        description="List the scenarios shipped with the package, or print one to start from.",
    )
    sc.add_argument(
        "--show", metavar="NAME", help="print this scenario's TOML (a start for your own file)"
    )
    sc.set_defaults(func=cmd_scenarios)


def _add_run(sub) -> None:
    """``fic run``: the scenario, its overrides, the output folder and the CSV's stride."""
    r = sub.add_parser(
        "run",
        help="run a scenario (name or TOML file)",
        description="Run one scenario (RCID, MuJoCo arm or 1-dof plant); writes its CSV, an "
        "overview plot, its metrics "
        "(with contact_status, wall_time_s and compile_time_s) and its provenance. KF is "
        "checked before against the sampled bound (the RCID axis model's; on the 1-dof "
        "plant Gaa(s)'s, whose inner loop and rates are printed); a run whose force "
        "chatters, cycles, grows or loses the contact it was meant to keep exits with "
        "status 3.",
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
        type=positive_int,
        default=1,
        help="write every N-th sample to the CSV (and the bag), N >= 1 (default %(default)s)",
    )
    add_mcap(r)
    add_strict(r)
    add_max_force(r)
    r.set_defaults(func=cmd_run)


def _add_reproduce(sub) -> None:
    """``fic reproduce``: the output folder, the overrides and the cases."""
    rp = sub.add_parser(
        "reproduce",
        help="the paper's two cases: Fig. 6 panels and metrics",
        description="Run case 1 and case 2 (or one, --case); write fig6a.png ... fig6f.png, "
        "metrics.json, metrics.md, provenance.json and the runs' CSV files. Exit status 3 "
        "when a case's contact is not stable.",
    )
    rp.add_argument(
        "--out", required=True, type=out_folder, help="output folder (created if missing)"
    )
    rp.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a value in every scenario run (repeatable)",
    )
    rp.add_argument(
        "--case",
        type=int,
        choices=(1, 2),
        action="append",
        help="run only this case (1: Fig. 6a-c, 2: Fig. 6d-f; repeatable; default both)",
    )
    add_strict(rp)
    rp.set_defaults(func=cmd_reproduce)


def _add_inner_loop(sub) -> None:
    """``fic inner-loop``: the scenario supplying the RCID and its overrides, ``--json``."""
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

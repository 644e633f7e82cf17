"""Commands of the closed-loop analysis: ``stability``, ``design``, ``stability-report``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis import (
    characteristic_split,
    closed_loop_equal,
    closed_loop_poles,
    kf_bound_eq16,
    kf_bound_ke_independent,
    kf_max,
    routh_table,
)
from forceimpedance.analysis.design import design_kf
from forceimpedance.cli._common import (
    add_gains,
    add_inner,
    dynamics,
    inner_loop,
    json_safe,
    out_folder,
    progress,
    say,
)
from forceimpedance.plotting.stability import map_ke_kf, map_ratio_kf
from forceimpedance.reports.stability_report import write_report
from forceimpedance.sim.rates import Rates


def cmd_stability(args) -> int:
    free, contact = dynamics(args)
    KF = v.positive("KF", args.KF)
    Ke = v.positive("Ke", args.Ke)
    inner = inner_loop(args)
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
        if not np.isfinite(bound):
            out = {**out, "kf_max_note": "no finite bound"}
        # numbers beyond float range (extreme gains) are null, never inf/NaN in JSON
        print(json.dumps(json_safe(out), allow_nan=False, default=str))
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


def cmd_design(args) -> int:
    free, contact = dynamics(args)
    rates = Rates(args.inner_dt, args.inner_dt, args.controller_dt)
    inner = inner_loop(args)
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
    say(args, f"wrote {write_report(Path(args.out), progress(args))}")
    return 0


def add_parsers(sub) -> None:
    """Register this group's commands on the subparsers ``sub``."""
    s = sub.add_parser(
        "stability",
        help="KF stability bound and closed-loop poles of one axis",
        description="Largest stable force-loop gain KF (eq. 16, or the general "
        "case of eq. 14, optionally with an inner-loop model) and the closed-loop poles.",
    )
    add_gains(s)
    add_inner(s, "ideal")
    s.add_argument("--json", action="store_true", help="print one JSON object (key kf_max in 1/s)")
    s.set_defaults(func=cmd_stability)
    dz = sub.add_parser(
        "design",
        help="largest KF with a margin over a stiffness range, at the real rates",
        description="Design the force-loop gain against an uncertain surface stiffness: the "
        "discrete-time bound over [Ke_min, Ke_max] (controller period, inner-loop model and "
        "period, optional computation delay) divided by a gain margin; the least damped "
        "closed-loop pole across the range; stability maps over (Ke, KF) and (Kx/Kf, KF).",
    )
    add_gains(dz, loop_options=False)  # KF is the result, Ke a range
    add_inner(dz, "ideal")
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
        "--out",
        default=None,
        type=out_folder,
        help="folder for the stability maps (PNG, Gaa model); none: no maps",
    )
    dz.add_argument("--json", action="store_true", help="print one JSON object")
    dz.set_defaults(func=cmd_design)
    sr = sub.add_parser(
        "stability-report",
        help="write docs/stability.md and its figures",
        description="Regenerate the stability page (general case, inner loop, "
        "sampling, design, limit cycles) from the analysis and the simulator.",
    )
    sr.add_argument(
        "--out",
        required=True,
        type=out_folder,
        help="folder for stability.md and figures/ (the repository's page: --out docs)",
    )
    sr.set_defaults(func=cmd_stability_report)

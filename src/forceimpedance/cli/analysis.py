"""Commands of the closed-loop analysis: ``stability``, ``design``, ``stability-report``."""

from __future__ import annotations

import json

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.cli._common import (
    EXIT_UNSTABLE,
    add_gains,
    add_inner,
    check_out,
    dynamics,
    json_safe,
    out_folder,
    progress,
    replaced_note,
    say,
    staged,
)
from forceimpedance.cli.arm_stability import ARM_FROM_SCENARIO, ARM_ONLY, arm_stability
from forceimpedance.cli.design import add_design_options, cmd_design
from forceimpedance.cli.loop_args import LOOP_PLANTS, loop_model

# The analysis (python-control, scipy.signal), the plots and the reports are imported by the
# commands that use them, not here: building the parser (fic --help) stays light.


def _continuous(free, contact, KF, Ke, inner, bound) -> dict:
    """The continuous-time loop at ``KF``: poles, characteristic polynomial, Routh column
    (``bound``: its KF bound, computed by the caller; KF-independent)."""
    from forceimpedance.analysis import (
        characteristic_split,
        closed_loop_equal,
        closed_loop_poles,
        kf_bound_eq16,
        kf_bound_ke_independent,
        routh_table,
    )

    equal = free.same_as(contact)
    poles = closed_loop_poles(free, contact, KF, Ke, 0, inner)
    if equal and inner.kind == "ideal":
        char = closed_loop_equal(free, KF, Ke).QX  # eq. 15's cubic
    else:
        p0, p1 = characteristic_split(free, contact, Ke, 0, inner)
        char = np.polyadd(p0, KF * p1)
    table = routh_table(char)
    column = [float(c) for c in table[:, 0]]
    if not (np.all(np.isfinite(char)) and np.all(np.isfinite(column))
            and np.all(np.isfinite(poles))):  # fmt: skip
        raise FloatingPointError("non-finite characteristic polynomial, Routh column or pole")
    M, B, K = float(free.M[0]), float(free.B[0]), float(free.K[0])
    return {
        "kf_max": bound,
        "stable": bool(np.all(poles.real < 0.0)),
        "inner_loop": inner.kind,
        "kf_bound_eq16": kf_bound_eq16(M, B, K, Ke) if equal else None,
        "kf_bound_ke_independent": kf_bound_ke_independent(M, B) if equal else None,
        "poles": [{"re": float(p.real), "im": float(p.imag)} for p in poles],
        "characteristic_polynomial": [float(c) for c in char],
        "routh_first_column": column,
    }


def _continuous_at(free, contact, KF, Ke, inner, sampled_bound) -> dict:
    """:func:`_continuous`, or a ParameterError when ``KF`` is so large that the closed
    loop's polynomial, its Routh column or its roots leave float range (no NaN printed)."""
    from forceimpedance.analysis import kf_max

    bound = kf_max(free, contact, Ke, 0, inner)
    try:
        with np.errstate(over="raise", invalid="raise"):
            return _continuous(free, contact, KF, Ke, inner, bound)
    except (FloatingPointError, np.linalg.LinAlgError):
        raise v.ParameterError(
            f"KF = {KF:g} 1/s is too large to analyse: the closed loop's characteristic "
            f"polynomial, its Routh column or its poles leave float range (1.8e308) at "
            f"Ke = {Ke:g} N/m; {_largest(sampled_bound)} (sampled loop), {_largest(bound)} "
            "(continuous time)"
        ) from None


def _bound_text(bound: float, sampled: bool = False) -> str:
    """A KF bound [1/s] for the table: the number, or why there is none (``sampled``: the
    bisection of :func:`~forceimpedance.analysis.discrete.largest_stable_gain` stops at
    1e9 1/s)."""
    if bound <= 0.0:
        return "none: no KF > 0 is stable"
    if not np.isfinite(bound):
        return ("none found: every KF up to 1e9 1/s is stable" if sampled
                else "none: every KF > 0 is stable (no finite bound)")  # fmt: skip
    return f"{bound:.6g} 1/s"


def _largest(bound: float) -> str:
    """A KF bound [1/s] in words (0: none, inf: no finite bound)."""
    if bound <= 0.0:
        return "no KF > 0 is stable"
    if not np.isfinite(bound):
        return "every KF > 0 is stable (no finite bound)"
    return f"the largest stable KF is {bound:.4g} 1/s"


def cmd_stability(args) -> int:
    adaptive_only = [k for k in ("ke_min", "ke_max") if getattr(args, k) is not None]
    if args.controller == ADAPTIVE:
        if args.plant == "arm":
            raise v.ParameterError(f"--controller {ADAPTIVE} is analysed on --plant 1dof or "
                                   "rcid; the arm's loop is the paper's law only")  # fmt: skip
    elif adaptive_only:
        raise v.ParameterError(f"--{adaptive_only[0].replace('_', '-')} applies to "
                               f"--controller {ADAPTIVE}")  # fmt: skip
    if args.plant == "arm":
        return arm_stability(args)
    given = [k for k in ARM_ONLY if getattr(args, k) not in (None, False, 0.0)]
    if given:
        raise v.ParameterError(f"--{given[0]} applies to --plant arm, got --plant "
                               f"{args.plant or '1dof'}")  # fmt: skip
    if args.controller == ADAPTIVE:
        return _adaptive_stability(args)
    from forceimpedance.analysis.verdict import stability_verdict

    free, contact = dynamics(args)
    KF = v.positive("KF", args.KF)
    Ke = v.stiffness("Ke", args.Ke)
    loop = loop_model(args, dt_options=True)
    # the continuous loop: the 1-dof inner-loop model, or (RCID) an ideal inner loop
    from forceimpedance.plants.onedof import InnerLoop

    inner = loop.inner_loop if loop.model == "gaa" else InnerLoop("ideal")
    equal = free.same_as(contact)
    verdict = stability_verdict(free, contact, KF, Ke, loop)
    cont = _continuous_at(free, contact, KF, Ke, inner, verdict.kf_max)
    status = 0 if verdict.stable else EXIT_UNSTABLE
    if args.json:
        d = verdict.as_dict()
        out = {
            "verdict": "stable" if verdict.stable else "unstable",
            "stable": verdict.stable,
            "kf_max": d["sampled"]["kf_max"],
            "KF": KF,
            "Ke": Ke,
            "equal_dynamics": equal,
            "loop": d["loop"],
            "sampled": d["sampled"],
            "continuous": cont,
            "reason": d["reason"],
            "remedies": d["remedies"],
            "window_rad_s": d["window_rad_s"],
            "proposal": d["proposal"],
            "faster": d["faster"],
            "exit_status": status,
        }
        if not np.isfinite(cont["kf_max"]):
            out["continuous"] = {**cont, "kf_max_note": "no finite bound"}
        # numbers beyond float range (extreme gains) are null, never inf/NaN in JSON
        print(json.dumps(json_safe(out), allow_nan=False, default=str))
        return status
    word = "stable" if verdict.stable else "UNSTABLE"
    print(f"sampled loop: {loop.describe()}; Ke = {Ke:g} N/m")
    print(f"  KF bound (largest stable KF): {_bound_text(verdict.kf_max, sampled=True)}")
    print(
        f"  KF = {KF:g} 1/s: {word} (spectral radius {verdict.spectral_radius:.5g}; least "
        f"damped pole {verdict.pole_rad_s:.4g} rad/s, damping ratio {verdict.pole_damping:.3f})"
    )
    print(
        f"continuous time: inner loop {inner.kind}"
        + ("" if inner.kind == "ideal" else f" at {inner.bandwidth:g} rad/s")
        + f"; dynamics {'equal (Fig. 5, eq. 15)' if equal else 'general (eq. 14)'}"
    )
    print(f"  KF bound (largest stable KF): {_bound_text(cont['kf_max'])}")
    if equal:
        print(f"    eq. 16 bound Bd(Kd+Ke)/(Md Ke): {cont['kf_bound_eq16']:.6g} 1/s")
        print(f"    Ke-independent bound Bd/Md:     {cont['kf_bound_ke_independent']:.6g} 1/s")
    print(f"  KF = {KF:g} 1/s: {'stable' if cont['stable'] else 'UNSTABLE'}")
    print("  closed-loop poles [1/s]:")
    for p in cont["poles"]:
        p = complex(p["re"], p["im"])
        wn = abs(p)
        zeta = -p.real / wn if wn > 0 else 1.0
        print(f"    {p.real:12.5g} {p.imag:+12.5g}j   |p| = {wn:9.4g} rad/s, zeta = {zeta:6.3f}")
    print("  Routh first column:", " ".join(f"{c:.4g}" for c in cont["routh_first_column"]))
    if verdict.stable:
        print(f"verdict: stable at the real rates ({loop.describe()})")
        return 0
    print(f"verdict: UNSTABLE at the real rates (exit status {EXIT_UNSTABLE}): {verdict.reason}")
    print("what to change:")
    for fix in verdict.remedies:
        print(f"  - {fix}")
    return status


ADAPTIVE = "force_impedance_adaptive"
#: the lowest estimate / truth the adaptive law's verdict assumes (docs/stability.md, 6)
ADAPTIVE_FROM = 0.8
FROZEN_NOTE = (
    "a frozen-estimate analysis: each loop has its estimate held; it is not a "
    "proof of stability while the estimate moves (docs/stability.md section 6)"
)


def _ke_grid(args) -> list[float]:
    """The true stiffnesses [N/m] of the adaptive law's table: ``--Ke``, or ``--ke-min``
    .. ``--ke-max`` on a log grid of two points a decade (ends included)."""
    if args.ke_min is None and args.ke_max is None:
        return [v.stiffness("Ke", args.Ke)]
    if args.ke_min is None or args.ke_max is None:
        raise v.ParameterError("give both --ke-min and --ke-max (a stiffness range), or "
                               "neither (--Ke)")  # fmt: skip
    lo, hi = v.stiffness("ke-min", args.ke_min), v.stiffness("ke-max", args.ke_max)
    if not lo < hi:
        raise v.ParameterError(f"--ke-min must be < --ke-max, got {lo:g} and {hi:g}")
    n = max(2, int(np.ceil(2.0 * np.log10(hi / lo) - 1e-9)) + 1)
    return [float(k) for k in np.geomspace(lo, hi, n)]


def adaptive_frozen(params, adaptation, kes, loop, ratios) -> list[dict]:
    """The adaptive law's frozen loops at ``loop``'s rates and inner loop: for each true
    stiffness, the estimate known (``kappa`` 1) and not yet known (0), each estimate ratio
    (None: the prior ``ke_max``; the estimate clipped to [ke_min, ke_max]), the compliance
    estimate at the truth, as docs/stability.md section 6: the bandwidth margin
    (:func:`~forceimpedance.analysis.adaptive.bandwidth_margin`) and the spectral radius of
    the loop at the law's own bandwidth
    (:func:`~forceimpedance.analysis.adaptive.closed_loop`)."""
    from forceimpedance.analysis.adaptive import bandwidth_margin, closed_loop

    plant = "1dof" if loop.model == "gaa" else "rcid"
    kw = dict(plant=plant, controller_dt=loop.controller_dt, inner_dt=loop.inner_dt,
              rcid_params=loop.rcid_params, inner_loop=loop.inner_loop)  # fmt: skip
    a = adaptation
    rows = []
    for ke in kes:
        for kappa in (1.0, 0.0):
            points = []
            for r in ratios:
                kh = a.ke_max if r is None else min(max(r * ke, a.ke_min), a.ke_max)
                m = bandwidth_margin(params, ke, kh, c_hat=1.0 / ke, kappa=kappa, **kw)
                mat = closed_loop(params, ke, kh, c_hat=1.0 / ke, kappa=kappa, **kw)
                rho = float(np.max(np.abs(np.linalg.eigvals(mat))))
                points.append({"ratio": "ke_max" if r is None else r, "ke_hat": kh,
                               "margin": float(m), "spectral_radius": rho,
                               "stable": rho < 1.0})  # fmt: skip
            rows.append({"Ke": ke, "known": kappa == 1.0, "kappa": kappa, "points": points})
    return rows


def _adaptive_stability(args) -> int:
    """``fic stability --controller force_impedance_adaptive``: the frozen-estimate margins
    over estimate ratios at the user's rates and inner loop, and the verdict."""
    from forceimpedance.controllers.gains import PAPER_KF
    from forceimpedance.laws import AdaptiveForceImpedanceController
    from forceimpedance.laws.adaptation import StiffnessAdaptation
    from forceimpedance.reports.adaptive_section import RATIOS

    if args.KF != PAPER_KF:
        raise v.ParameterError(f"--KF does not apply to --controller {ADAPTIVE}: its force-loop "
                               "gain is scheduled on its stiffness estimate")  # fmt: skip
    if args.delay:
        raise v.ParameterError(f"--delay is not modelled for --controller {ADAPTIVE} (its "
                               "frozen loops have no computation delay)")  # fmt: skip
    free, contact = dynamics(args)
    kes = _ke_grid(args)
    loop = loop_model(args, dt_options=True)
    a = StiffnessAdaptation()
    ctrl = AdaptiveForceImpedanceController(loop.controller_dt, free, contact, adaptation=a)
    rows = adaptive_frozen(ctrl.params, a, kes, loop, RATIOS)
    judged = [(p, row) for row in rows for p in row["points"]
              if p["ratio"] == "ke_max" or p["ratio"] >= ADAPTIVE_FROM]  # fmt: skip
    unstable = [(p, row) for p, row in judged if not p["stable"]]
    low = [(p, row) for row in rows for p in row["points"] if p["ratio"] != "ke_max"
           and p["ratio"] < ADAPTIVE_FROM and not p["stable"]]  # fmt: skip
    worst_p, worst_row = min(judged, key=lambda pr: pr[0]["margin"])
    stable = not unstable
    status = 0 if stable else EXIT_UNSTABLE

    def where(p, row):
        r = "the prior ke_max" if p["ratio"] == "ke_max" else f"{p['ratio']:g} x the truth"
        known = "known" if row["known"] else "not yet known"
        return f"Ke = {row['Ke']:g} N/m, estimate {r} ({known})"

    if args.json:
        out = {
            "controller": ADAPTIVE,
            "analysis": "frozen_estimate",
            "verdict": "stable" if stable else "unstable",
            "stable": stable,
            "loop": loop.as_dict(),
            "ratios": ["ke_max" if r is None else r for r in RATIOS],
            "verdict_from_ratio": ADAPTIVE_FROM,
            "rows": rows,
            "smallest_margin": {
                "margin": worst_p["margin"],
                "Ke": worst_row["Ke"],
                "ratio": worst_p["ratio"],
                "known": worst_row["known"],
            },
            "unstable": [
                {"Ke": row["Ke"], "ratio": p["ratio"], "known": row["known"]} for p, row in unstable
            ],
            "note": FROZEN_NOTE,
            "exit_status": status,
        }
        print(json.dumps(json_safe(out), allow_nan=False, default=str))
        return status
    print(f"adaptive force loop ({ADAPTIVE}), frozen estimate: {loop.describe()}")
    print("  margin: the largest factor on the scheduled bandwidth that keeps the frozen loop "
          "stable (0: none; inf: none found up to 1e3); rho: its spectral radius at the law's "
          "own; compliance estimate at the truth")  # fmt: skip
    head = ["Ke_s = ke_max" if r is None else f"Ke_s = {r:g} Ke" for r in RATIOS]
    for known in (True, False):
        print("estimate known (surface feed-forward and lead acting):" if known else
              "estimate not yet known (no surface feed-forward, no lead):")  # fmt: skip
        print(f"  {'Ke [N/m]':>9}  " + "  ".join(f"{h:>17}" for h in head))
        for row in (r for r in rows if r["known"] is known):
            cells = [f"{p['margin']:.3g} (rho {p['spectral_radius']:.4f})" for p in
                     row["points"]]  # fmt: skip
            print(f"  {row['Ke']:>9.3g}  " + "  ".join(f"{c:>17}" for c in cells))
    print(f"smallest margin from {ADAPTIVE_FROM:g} x the truth up: {worst_p['margin']:.3g} "
          f"({where(worst_p, worst_row)})")  # fmt: skip
    for p, row in low if stable else ():  # unstable in range: the verdict says it
        print(f"note: unstable below {ADAPTIVE_FROM:g} x the truth, outside the range the "
              f"verdict assumes: {where(p, row)}")  # fmt: skip
    if stable:
        print(f"verdict: stable: every frozen loop from {ADAPTIVE_FROM:g} x the truth up is "
              f"stable; {FROZEN_NOTE}")  # fmt: skip
        return 0
    print(f"verdict: UNSTABLE (exit status {EXIT_UNSTABLE}): {len(unstable)} frozen loop(s) "
          f"from {ADAPTIVE_FROM:g} x the truth up are unstable, e.g. "
          f"{where(*unstable[0])}; {FROZEN_NOTE}")  # fmt: skip
    return status


def cmd_stability_report(args) -> int:
    from forceimpedance.reports.stability_report import write_report

    out = check_out(args.out)
    with staged(out) as stage:  # the page and its figures all or none (a run of minutes)
        page = write_report(stage.path, progress(args))
    replaced_note(args, stage)
    say(args, f"wrote {out / page.relative_to(stage.path)}")
    return 0


def add_rates(p, arm: bool = False) -> None:
    """The options of the real rates: --plant, --controller-rate, --inner-rate (each with
    its period as an alias, --controller-dt and --inner-dt), --delay (with ``arm`` also
    ``--plant arm``)."""
    g = p.add_argument_group("rates (the sampled loop)")
    g.add_argument(
        "--plant",
        choices=(*LOOP_PLANTS, "arm") if arm else LOOP_PLANTS,
        default=None,
        help="which plant's loop: 1dof (inner loop Gaa(s), --inner-loop) or rcid (the RCID "
        "axis model)"
        + (
            "; arm: the MuJoCo arm's position interface, from a scenario (--scenario, --set; "
            "see the arm options)"
            if arm
            else ""
        )
        + " (default 1dof)",
    )
    g.add_argument(
        "--controller-rate",
        type=float,
        default=None,
        help="controller rate [Hz] (default 500, the paper's)",
    )
    g.add_argument(
        "--inner-rate",
        type=float,
        default=None,
        help="inner acceleration loop rate [Hz] (default 1000, the paper's); the controller "
        "period must be a whole multiple of the inner one",
    )
    g.add_argument(
        "--controller-dt",
        type=float,
        default=None,
        help="alias of --controller-rate as a period [s] (1 / rate; give one of them)",
    )
    g.add_argument(
        "--inner-dt",
        type=float,
        default=None,
        help="alias of --inner-rate as a period [s] (1 / rate; give one of them)",
    )
    g.add_argument(
        "--delay", action="store_true", help="one inner period of computation delay (1dof)"
    )


def add_parsers(sub) -> None:
    """Register this group's commands on the subparsers ``sub``."""
    _add_stability(sub)
    _add_design(sub)
    _add_stability_report(sub)


def _add_stability(sub) -> None:
    """``fic stability``: one axis's gains, inner loop and real rates, the arm's options
    (``--plant arm``), ``--json``."""
    s = sub.add_parser(
        "stability",
        help="is the force loop of one axis stable at the real rates? (exit 3 if not)",
        description="Judge the force loop of one axis at the real rates: the sampled loop "
        "(controller period, inner-loop model and period, optional computation delay; or the "
        "RCID axis model with --plant rcid) decides, the continuous-time analysis (eq. 16, or "
        "the general case of eq. 14) is printed beside it with its poles and Routh column. "
        "When the sampled loop is unstable: the reason and what to change (a lower KF, faster "
        "rates, the stable window of contact dynamics, proposed contact dynamics).",
        epilog=f"exit status: 0 stable at the real rates; {EXIT_UNSTABLE} unstable (also with "
        "--json); 2 bad input.",
    )
    add_gains(s)
    add_inner(s, "ideal")
    add_rates(s, arm=True)
    _add_controller_options(s)
    _add_arm_options(s)
    s.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object: verdict, kf_max [1/s] and stable of the sampled loop, "
        "the sampled and continuous verdicts, reason, remedies (--plant arm: verdict, "
        "margins, the mode and the Bf / KF boundaries)",
    )
    s.set_defaults(func=cmd_stability, figures=False,  # no figure: matplotlib not loaded
                   one_axis_defaults={k: s.get_default(k) for k in ARM_FROM_SCENARIO})  # fmt: skip


def _design_figures(args) -> bool:
    """Whether ``fic design`` draws (its maps, with ``--out``): matplotlib loads only then."""
    return bool(args.out)


def _add_controller_options(s) -> None:
    """``fic stability --controller``: the paper's law or the stiffness-adaptive one, and
    the latter's stiffness range."""
    c = s.add_argument_group("controller")
    c.add_argument("--controller", choices=("force_impedance", ADAPTIVE),
                   default="force_impedance",
                   help="the law: force_impedance (the paper's, default) or "
                   f"{ADAPTIVE} (frozen-estimate margins over estimates from 0.4 to 10 x "
                   "the true stiffness and the prior; stable if every frozen loop from 0.8 "
                   "x the truth up is; not a proof while the estimate moves; KF is its "
                   "schedule's, --delay not modelled)")  # fmt: skip
    c.add_argument("--ke-min", type=float, default=None,
                   help=f"with --controller {ADAPTIVE}: smallest true stiffness [N/m] of a "
                   "range (with --ke-max; two points a decade), instead of --Ke")  # fmt: skip
    c.add_argument("--ke-max", type=float, default=None,
                   help="largest true stiffness [N/m] of the range (with --ke-min)")  # fmt: skip


def _add_arm_options(s) -> None:
    """The options of ``fic stability --plant arm``: the scenario and its operating point."""
    a = s.add_argument_group(
        "arm (--plant arm: the position interface's contact loop along the normal, the "
        "sampled model checked against the MuJoCo simulation; the torque interface is not "
        "modelled)"
    )
    a.add_argument("--scenario", default=None,
                   help="arm scenario, name or TOML file, with arm.interface = position (a "
                   "torque-interface scenario is refused: that loop is not modelled). "
                   "Default: arm_case1 with its interface switched to position (same gains, "
                   "surface, servo and rates; the output says so), unless --set "
                   "arm.interface=... chooses")  # fmt: skip
    a.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario value, e.g. gains.KF=80 (repeatable)")  # fmt: skip
    a.add_argument("--force", type=float, default=None,
                   help="operating force [N] (default: the largest fd with --capped, else "
                   "50)")  # fmt: skip
    a.add_argument("--capped", action="store_true",
                   help="the force-limited regime (limited integrator active; KF acts) "
                   "instead of the impedance regime")  # fmt: skip
    a.add_argument("--dx", type=float, default=0.0,
                   help="task x of the operating point [m] (default 0; the arm's effective "
                   "mass changes along a path)")  # fmt: skip


def _add_design(sub) -> None:
    """``fic design``: the contact dynamics, the stiffness range, the loop model and rates,
    the margins, the maps and the force limit (:func:`_add_force_limit`)."""
    dz = sub.add_parser(
        "design",
        help="contact dynamics and KF stable with a margin over a stiffness range (exit 3: none)",
        description="Design against an uncertain surface stiffness at the real rates: the "
        "largest KF with the given contact dynamics (the sampled bound over [Ke_min, Ke_max] "
        "divided by a gain margin, with the least damped pole across the range), and proposed "
        "contact dynamics (Mf, Bf; Kf kept) with the largest worst-case bound over the range "
        "widened by --ke-margin at the stiff end, or the stiffness bands where no candidate "
        "is stable and the first faster rates that have a design; stability maps over "
        "(Ke, KF) and (Kx/Kf, KF) with --out.",
        epilog=f"exit status: 0 a design exists; {EXIT_UNSTABLE} no choice exists at these "
        "rates (also with --json); 2 bad input.",
    )
    add_gains(dz, loop_options=False)  # KF is the result, Ke a range
    add_inner(dz, "ideal")
    add_rates(dz)
    dz.add_argument(
        "--ke-min", type=float, default=1e4, help="smallest stiffness [N/m] (default %(default)g)"
    )
    dz.add_argument(
        "--ke-max", type=float, default=1e7, help="largest stiffness [N/m] (default %(default)g)"
    )
    dz.add_argument(
        "--model",
        choices=("gaa", "rcid"),
        default=None,
        help="loop model: inner loop as Gaa(s) (gaa, --plant 1dof) or the RCID axis with its "
        "actuators, force feedforward and observer (rcid, --plant rcid) (default gaa)",
    )
    dz.add_argument(
        "--ke-margin",
        type=float,
        default=1.25,
        help="the proposal is checked up to Ke_max x this (default %(default)g: the models' "
        "errors, e.g. the RCID axis model's ~4 %% low bound)",
    )
    dz.add_argument(
        "--kf-only",
        action="store_true",
        help="design KF for the given contact dynamics only (no proposal)",
    )
    dz.add_argument(
        "--gain-margin",
        type=float,
        default=2.0,
        help="KF = worst-case bound / this (default %(default)g)",
    )
    dz.add_argument(
        "--points",
        type=int,
        default=None,
        help="stiffness grid points (default 13 for the KF design, 8 per decade and at least "
        "13 for the proposals; given, it is the KF design's grid and refines the proposals', "
        "never coarser than their default)",
    )
    dz.add_argument(
        "--out",
        default=None,
        type=out_folder,
        help="folder for the stability maps (PNG, Gaa model); none: no maps",
    )
    _add_force_limit(dz)
    dz.add_argument("--json", action="store_true", help="print one JSON object")
    add_design_options(dz)
    dz.set_defaults(func=cmd_design, figures=_design_figures)


def _add_force_limit(dz) -> None:
    """``fic design``'s hard limit of the contact force: the largest approach speed under it."""
    dz.add_argument(
        "--max-force",
        type=float,
        default=None,
        help="hard limit of the contact force [N], the impact included: also find the "
        "largest approach speed that keeps every stiffness of the range under it, by "
        "simulation of the 1-dof plant with the design (gaa model only)",
    )
    dz.add_argument(
        "--fd",
        type=float,
        default=None,
        help="the force limit fd [N] for --max-force, below it (default: --max-force / 1.5)",
    )


def _add_stability_report(sub) -> None:
    """``fic stability-report``: the folder of the regenerated page."""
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

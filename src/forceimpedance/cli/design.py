"""``fic design``: contact dynamics and a force-loop gain for a stiffness range, the
free-space dynamics sized for it, and the adaptive law's force-loop bandwidth."""

from __future__ import annotations

import json
import math
from pathlib import Path

from forceimpedance import _validate as v
from forceimpedance.cli._common import (
    EXIT_UNSTABLE,
    check_out,
    dynamics,
    json_safe,
    replaced_note,
    staged,
)
from forceimpedance.cli.loop_args import loop_model

ADAPTIVE = "force_impedance_adaptive"
#: the free-space options: when none is given, fic design sizes the free-space dynamics and
#: designs the contact dynamics and KF on them too
FREE_OPTIONS = ("Md", "Bd", "Kd", "Mx", "Bx", "Kx")


class _Default(float):
    """A default value that says it was not given (argparse converts a value given on the
    command line to a plain float)."""


def _given(args, name: str) -> bool:
    value = getattr(args, name, None)
    return value is not None and not isinstance(value, _Default)


def add_design_options(dz) -> None:
    """``fic design``'s options of this module (called by the parser's ``_add_design``):
    ``--controller``, and the defaults of the options whose absence matters marked."""
    dz.add_argument(
        "--controller",
        choices=("force_impedance", ADAPTIVE),
        default="force_impedance",
        help="the law: force_impedance (the paper's, default: KF, contact dynamics and "
        f"free-space dynamics) or {ADAPTIVE} (the largest force-loop bandwidth whose "
        "frozen-estimate loops, estimate from 0.8 x the truth up and the prior, are stable "
        "over the range, divided by --gain-margin; its estimate's range is [--ke-min, "
        "--ke-max]; a frozen-estimate analysis, not a proof while the estimate moves; "
        "--kf-only, --ke-margin, --max-force, --fd, --out and --delay do not apply)",
    )
    for name in ("Md", "Bd", "Kd", "ke_margin"):
        dz.set_defaults(**{name: _Default(dz.get_default(name))})
    more = {
        "gain_margin": f"; with --controller {ADAPTIVE}: bandwidth = largest stable / this",
        "points": f"; with --controller {ADAPTIVE}: 4 per decade, at least 5",
    }
    for action in dz._actions:
        if action.dest in more:
            action.help += more[action.dest]
    dz.description += (
        " It also sizes the free-space dynamics for the range, the rates and the inner loop "
        "(docs/sizing.md: natural frequency 0.1 x the loop's limit, the inner loop's "
        "bandwidth and pi/Tc in series; Md putting the contact mode at 0.25 x that limit on "
        "the stiffest surface, doubled until a stable KF exists at every Ke) and, without "
        "--Md/--Bd/--Kd (--Mx/--Bx/--Kx), designs the contact dynamics and KF on them; with "
        "them, the sizing is printed for information (none with --kf-only or --model rcid). "
        f"--controller {ADAPTIVE}: the adaptive law's force-loop bandwidth instead."
    )


def _print_kf_design(d) -> None:
    out = d.as_dict()

    def cell(x, fmt):
        width = int(fmt.split(".")[0])
        return f"{'-':>{width}}" if x is None else format(x, fmt)

    print("      Ke (N/m)   KF bound (1/s)   least damped pole (rad/s)   damping")
    for row in out["range"]:
        print(
            f"  {row['Ke']:12.4g}   {cell(row['kf_max'], '14.4g')}   "
            f"{cell(row['pole_rad_s'], '25.4g')}   {cell(row['damping'], '7.3f')}"
        )


def _print_proposal(p, label: str) -> None:
    c, d = p.contact, p.design
    mf, bf, kf = float(c.M[0]), float(c.B[0]), float(c.K[0])
    zeta = bf / (2.0 * (mf * (kf + p.ke_max)) ** 0.5)
    print(
        f"{label}: Mf = {mf:.4g} kg, Bf = {bf:.4g} N s/m, Kf = {kf:.4g} N/m (contact-mode "
        f"damping ratio {zeta:.3g} at {p.ke_max:.3g} N/m), KF = {d.KF:.4g} 1/s"
    )
    print(
        f"  worst-case bound {d.kf_worst:.4g} 1/s at Ke = {d.ke_worst:.3g} N/m over "
        f"[{p.ke_min:.3g}, {p.ke_max * p.ke_margin:.3g}] N/m (range x{p.ke_margin:g} at the "
        f"stiff end), gain margin {d.gain_margin:g}; {p.loop.describe()}"
    )
    _print_kf_design(d)


def cmd_design(args) -> int:
    from forceimpedance.analysis.design import design_contact, design_kf
    from forceimpedance.sim.rates import Rates

    if getattr(args, "controller", "force_impedance") == ADAPTIVE:
        return _adaptive_design(args)
    free, contact = dynamics(args)
    loop = loop_model(args, dt_options=True)
    Rates(loop.inner_dt, loop.inner_dt, loop.controller_dt)  # the periods' own checks
    _check_max_force(args, loop)
    if args.out:
        check_out(args.out)
    points = 13 if args.points is None else args.points
    if not 2 <= points <= 400:  # the analysis names it n
        raise v.ParameterError(f"--points must be an integer in 2..400, got {points!r}")
    d = design_kf(free, contact, args.ke_min, args.ke_max, loop.controller_dt, loop.inner_dt,
                  loop.inner_loop, loop.delay, args.gain_margin, points, loop.model)  # fmt: skip
    out = d.as_dict()
    out["loop"] = loop.as_dict()
    prop = None
    if not args.kf_only:
        prop = design_contact(free, contact, args.ke_min, args.ke_max, loop, args.gain_margin,
                              args.ke_margin, _proposal_points(args))  # fmt: skip
        out["proposal"] = prop.as_dict()
    free_space = on_free = None
    if not args.kf_only and loop.model == "gaa":  # the sizing rule is the Gaa(s) model's
        free_space, on_free = _free_space(args, loop)
        out["free_space"] = _free_space_dict(args, free_space, on_free)
    elif not args.kf_only:
        out["free_space"] = None
    feasible = prop.feasible if prop is not None else d.KF > 0.0
    if on_free is not None:  # the design on the sized free-space dynamics is a design too
        feasible = feasible or on_free.feasible
    approach = None
    if args.max_force is not None and feasible:
        approach, which = _approach_limit(args, free, contact, d, prop, loop, free_space,
                                          on_free)  # fmt: skip
        out["approach"] = {**_approach_dict(approach), "design": which}
        feasible = approach.speed > 0.0
    status = 0 if feasible else EXIT_UNSTABLE
    out["exit_status"] = status
    if args.out:  # the maps (matplotlib's pyplot, 1 s to import) only when asked for
        from forceimpedance.plotting.stability import map_ke_kf, map_ratio_kf
        from forceimpedance.studies.provenance import provenance

        rr = (loop.controller_dt, loop.inner_dt)
        names = ("map_ke_kf.png", "map_ratio_kf.png")
        out["maps"] = [str(Path(args.out) / name) for name in names]
        with staged(args.out) as stage:  # both maps and their provenance, or none
            map_ke_kf(
                free,
                contact,
                (args.ke_min, args.ke_max),
                rr,
                loop.inner_loop,
                loop.delay,
                d.KF,
                stage.path / names[0],
            )
            map_ratio_kf(free, contact, d.ke_worst, rr, loop.inner_loop, loop.delay,
                         stage.path / names[1])  # fmt: skip
            record = provenance([], extra={"design": json_safe(out)})
            (stage.path / "design_provenance.json").write_text(
                json.dumps(record, indent=2, default=str, allow_nan=False))  # fmt: skip
        replaced_note(args, stage)
    if args.json:
        print(json.dumps(json_safe(out), allow_nan=False))
        return status
    print(f"rates and model: {loop.describe()}")
    if d.KF == 0.0:
        print(
            f"with the given contact dynamics no positive KF is stable at Ke = "
            f"{d.ke_worst:.3g} N/m at these rates: the loop is unstable in contact there "
            "even without the force loop"
        )
    else:
        print(
            f"with the given contact dynamics: KF = {d.KF:.4g} 1/s (worst-case bound "
            f"{d.kf_worst:.4g} 1/s at Ke = {d.ke_worst:.3g} N/m, gain margin {d.gain_margin:g})"
        )
    print(
        f"continuous bound at Ke_max: {d.kf_continuous_worst:.4g} 1/s; "
        f"Ke-independent continuous bound Bf Kf Mx/(Kx Mf^2): {d.kf_ke_infinity:.4g} 1/s"
    )
    _print_kf_design(d)
    if prop is not None:
        if prop.feasible:
            _print_proposal(prop, "proposed contact dynamics")
        else:
            bands = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in prop.infeasible)
            # the free-space dynamics sized below may have a design: then the exit is 0
            tail = (f"exit status {EXIT_UNSTABLE}" if status else "with these free-space "
                    "dynamics; the ones sized below have one")  # fmt: skip
            print(
                f"no choice exists at these rates: none of the {prop.candidates} contact "
                f"dynamics tried has a stable KF for Ke in {bands} N/m ({tail})"
            )
            if prop.alternative is not None:
                _print_proposal(prop.alternative, "at faster rates")
            else:
                print("no design at up to 4x the inner-loop or 2x the controller rate either")
    elif d.KF == 0.0:
        print(f"no choice exists with these contact dynamics (exit status {EXIT_UNSTABLE})")
    if free_space is not None:
        _print_free_space(args, free_space, on_free)
    elif not args.kf_only:
        print("free-space dynamics: not sized for the RCID axis model (the sizing rule is "
              "the 1-dof model's, --model gaa)")  # fmt: skip
    if approach is not None:
        _print_approach(approach, which)
    for m in out.get("maps", []):
        print(f"wrote {m}")
    if args.out:
        print(f"wrote {Path(args.out) / 'design_provenance.json'}")
    return status


def _proposal_points(args) -> int | None:
    """The proposals' grid: --points refines it, never coarsens it below its default (8 per
    decade over the range widened by --ke-margin, at least 13): a proposal checked on 2
    stiffnesses claimed a margin it does not have between them."""
    if args.points is None:
        return None
    lo, hi = float(args.ke_min), float(args.ke_max) * float(args.ke_margin)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
        return args.points  # the analysis refuses the range itself, naming it
    return min(400, max(args.points, 13, math.ceil(8 * math.log10(hi / lo)) + 1))


def _check_max_force(args, loop) -> None:
    """--max-force and --fd: positive, fd below the limit, the 1-dof model; before any
    design runs."""
    if args.max_force is None:
        if args.fd is not None:
            raise v.ParameterError(f"--fd applies with --max-force, got --fd {args.fd!r} alone")
        return
    f_max = v.positive("--max-force", args.max_force)
    fd = f_max / 1.5 if args.fd is None else v.positive("--fd", args.fd)
    if not fd < f_max:
        raise v.ParameterError(f"--fd ({fd:g} N) must be < --max-force ({f_max:g} N): the "
                               "steady force is fd, the transient adds to it")  # fmt: skip
    if loop.model != "gaa":
        raise v.ParameterError(f"--max-force simulates the 1-dof plant (--model gaa), got "
                               f"--model {loop.model}")  # fmt: skip
    args.fd = fd


#: Which design --max-force's approach speed is for, as printed (and --json's
#: ``approach.design``: the key).
APPROACH_DESIGNS = {
    "sized": "the whole design (sized free-space dynamics, contact dynamics and KF on them)",
    "proposal": "the proposed contact dynamics and KF on the given free-space dynamics",
    "given": "the given dynamics and the KF design",
}


def _approach_limit(args, free, contact, d, prop, loop, free_space=None, on_free=None):
    """The largest approach speed under --max-force with the design the command ends on:
    the whole sized design when the free-space dynamics were not given and it exists, else
    the proposal's contact dynamics and KF when there is one, else the given dynamics and
    the KF design; and which (a key of :data:`APPROACH_DESIGNS`)."""
    from forceimpedance.sim.rates import Rates
    from forceimpedance.studies.peak_force import max_approach_speed

    if on_free is not None and on_free.feasible:
        which, free, contact, KF = "sized", free_space.free, on_free.contact, on_free.design.KF
    elif prop is not None and prop.feasible:
        which, contact, KF = "proposal", prop.contact, prop.design.KF
    else:
        which, KF = "given", d.KF
    rates = Rates(loop.inner_dt / 10.0, loop.inner_dt, loop.controller_dt)
    limit = max_approach_speed(args.max_force, args.fd, (args.ke_min, args.ke_max), free,
                               contact, KF, rates=rates, inner_loop=loop.inner_loop)  # fmt: skip
    return limit, which


def _approach_dict(a) -> dict:
    return {"max_force_N": a.f_max, "fd_N": a.fd, "speed_m_s": a.speed,
            "ke_worst": a.ke_worst, "depth_m": a.depth, "checked": a.checked,
            "peak_N": float(a.peaks.max()), "peak_faster_N": float(a.peaks_faster.max()),
            "ramp_bound_m_s": a.ramp_bound}  # fmt: skip


def _print_approach(a, which: str) -> None:
    from forceimpedance.studies.peak_force import FASTER

    if a.speed <= 0.0:
        print(
            f"hard limit {a.f_max:g} N with fd = {a.fd:g} N, with {APPROACH_DESIGNS[which]}: "
            f"no approach speed of the search (down to 0.1 mm/s) keeps the force under it "
            f"(exit status {EXIT_UNSTABLE})"
        )
        return
    print(f"hard limit {a.f_max:g} N with fd = {a.fd:g} N, with {APPROACH_DESIGNS[which]}: "
          f"approach at most "
          f"{a.speed * 1e3:.3g} mm/s, set by Ke = {a.ke_worst:.3g} N/m (peak {a.peaks.max():.4g} N"
          f" over the range; {FASTER:g}x faster: {a.peaks_faster.max():.4g} N); the reference "
          f"pressing on to {a.depth * 1e3:.3g} mm past the surface (the ramp error alone "
          f"allows {a.ramp_bound * 1e3:.3g} mm/s)")  # fmt: skip
    if not a.checked:
        print(
            "  the check did not hold (the peak does not grow with the speed everywhere): "
            "treat the speed as a guess and simulate your task"
        )


def _free_given(args) -> bool:
    """Whether the free-space dynamics were given (any of --Md, --Bd, --Kd, --Mx, --Bx,
    --Kx)."""
    return any(_given(args, name) for name in FREE_OPTIONS)


def _free_space(args, loop):
    """The free-space sizing for the range and rates, and (free-space dynamics not given)
    the contact dynamics and KF designed on it: the contact dynamics start from the sized
    ones, with any of --Mf, --Bf, --Kf given kept."""
    from forceimpedance.analysis.design import design_contact, design_free_space
    from forceimpedance.controllers.gains import Impedance

    fs = design_free_space(args.ke_min, args.ke_max, loop, args.ke_margin,
                           _proposal_points(args))  # fmt: skip
    if _free_given(args) or not fs.feasible:
        return fs, None
    f = fs.free

    def pick(name, fallback):
        value = getattr(args, name)
        return fallback if value is None else value

    start = Impedance(pick("Mf", f.M[0]), pick("Bf", f.B[0]), pick("Kf", f.K[0]), "f")
    on = design_contact(f, start, args.ke_min, args.ke_max, loop, args.gain_margin,
                        args.ke_margin, _proposal_points(args), suggest=False)  # fmt: skip
    return fs, on


def _free_space_dict(args, fs, on) -> dict:
    out = fs.as_dict()
    out["given"] = _free_given(args)
    out["designed_on"] = on is not None
    out["proposal"] = None if on is None else on.as_dict()
    return out


def _print_free_space(args, fs, on) -> None:
    """The free-space sizing: what it chose and why; the design on it, or for information."""
    what = ("free-space dynamics sized for this range, rates and inner loop, for information "
            "(--Md/--Bd/--Kd given: the design above is on yours)" if _free_given(args) else
            "free-space dynamics sized for this range, rates and inner loop")  # fmt: skip
    limit = (f"the inner loop's {fs.inner_bandwidth:g} rad/s and pi/Tc = {fs.nyquist:.4g} rad/s "
             "in series" if fs.inner_bandwidth is not None else
             f"pi/Tc = {fs.nyquist:.4g} rad/s")  # fmt: skip
    tried = ", ".join(f"{m:.4g}" for m in fs.tried)
    if not fs.feasible:
        print(f"{what}: none: with Md = {tried} kg no natural frequency near "
              f"{fs.w_target:.3g} rad/s has a stable KF at every Ke of [{fs.ke_min:.3g}, "
              f"{fs.ke_top:.3g}] N/m at these rates")  # fmt: skip
        return
    f = fs.free
    md, bd, kd = float(f.M[0]), float(f.B[0]), float(f.K[0])
    print(f"{what}: Md = {md:.4g} kg, Bd = {bd:.4g} N s/m, Kd = {kd:.4g} N/m (natural "
          f"frequency {fs.wn:.3g} rad/s, damping ratio {fs.zeta:g})")  # fmt: skip
    from forceimpedance.analysis.design import CONTACT_FRACTION, FREE_FRACTION, ROOM

    why = f"{FREE_FRACTION:g} x the loop's limit {fs.w_limit:.4g} rad/s ({limit})"
    if fs.moved == "slower":
        why += (f" would be {fs.w_target:.3g} rad/s, above the window's top over {ROOM:g}: "
                "slowed")  # fmt: skip
    elif fs.moved == "middle":
        why += f" would be {fs.w_target:.3g} rad/s; the window's middle"
    bw = ("" if fs.inner_bandwidth is None else
          f"{fs.contact_mode / fs.inner_bandwidth:.2g} x the inner loop's bandwidth, ")  # fmt: skip
    doubled = "" if len(fs.tried) == 1 else f", doubled from {fs.tried[0]:.4g} kg (tried {tried})"
    print(f"  why: w = {why}; Md puts the contact mode sqrt((Kd + Ke)/Md) at "
          f"{fs.contact_mode:.3g} rad/s on {fs.ke_top:.3g} N/m ({bw}"
          f"{fs.contact_mode / fs.nyquist:.2g} x pi/Tc; the rule: {CONTACT_FRACTION:g} x "
          f"the limit{doubled}); with Md = {md:.4g} kg a stable KF exists at every Ke of "
          f"[{fs.ke_min:.3g}, {fs.ke_top:.3g}] N/m for w from {fs.window[0]:.3g} to "
          f"{fs.window[1]:.3g} rad/s")  # fmt: skip
    if on is None:
        return
    if not on.feasible:
        bands = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in on.infeasible)
        print(f"  on them no contact dynamics tried has a stable KF for Ke in {bands} N/m")
        return
    _print_proposal(on, "  designed on them: contact dynamics")
    c = on.contact
    mf, bf, kf, gain = float(c.M[0]), float(c.B[0]), float(c.K[0]), on.design.KF
    print(f"  the whole design, as options of fic stability and fic demo (with the same rates "
          f"and inner loop): --Md {md:.6g} --Bd {bd:.6g} --Kd {kd:.6g} --Mf {mf:.6g} --Bf "
          f"{bf:.6g} --Kf {kf:.6g} --KF {gain:.6g}")  # fmt: skip
    soft = gain * fs.ke_min / (kf + fs.ke_min)
    print(f"  on the softest surface the force settles at about KF Ke/(Kf + Ke) = {soft:.3g} "
          f"1/s ({fs.ke_min:.3g} N/m; a smaller --Kf speeds it up and softens the impedance "
          "regime's force)")  # fmt: skip


def _refuse_for_adaptive(args) -> None:
    """The options of the fixed-gain design that do not apply to the adaptive law's: one
    line naming the first one given."""
    why = {
        "kf_only": "the adaptive law has no fixed KF: it schedules its gain on its estimate",
        "ke_margin": "the adaptive design checks the range itself, which is also its "
        "estimate's range",
        "max_force": "the approach-speed search simulates the paper's law with a fixed KF",
        "fd": "it goes with --max-force, which simulates the paper's law with a fixed KF",
        "out": "the stability maps are drawn for a fixed KF",
        "delay": "the adaptive law's frozen loops have no computation delay",
    }
    for name, reason in why.items():
        value = getattr(args, name, None)
        # "is", not "in": --max-force 0 (== False) is given too
        given = _given(args, name) if name == "ke_margin" else (
            value is not None and value is not False)
        if given:
            shown = "" if value is True else f" {value}"
            raise v.ParameterError(f"--{name.replace('_', '-')}{shown} does not apply to "
                                   f"--controller {ADAPTIVE} ({reason})")  # fmt: skip


def _adaptive_design(args) -> int:
    """``fic design --controller force_impedance_adaptive``: the largest frozen-estimate
    stable bandwidth over the range, divided by the gain margin."""
    from forceimpedance.analysis.adaptive import DESIGN_RATIOS, design_bandwidth
    from forceimpedance.cli.analysis import ADAPTIVE_FROM, FROZEN_NOTE
    from forceimpedance.sim.rates import Rates

    _refuse_for_adaptive(args)
    free, contact = dynamics(args)
    loop = loop_model(args, dt_options=True)
    Rates(loop.inner_dt, loop.inner_dt, loop.controller_dt)  # the periods' own checks
    lo, hi = v.stiffness("Ke_min", args.ke_min), v.stiffness("Ke_max", args.ke_max)
    if not lo < hi:
        raise v.ParameterError(
            f"--ke-max ({hi:g}) must be > --ke-min ({lo:g}) with --controller {ADAPTIVE}: "
            "they are its estimate's range"
        )
    if args.points is not None and not 2 <= args.points <= 400:
        raise v.ParameterError(f"--points must be an integer in 2..400, got {args.points!r}")
    plant = "1dof" if loop.model == "gaa" else "rcid"
    # --points refines the grid, never coarsens it below the default (4 per decade, >= 5):
    # a proposal checked on 2 stiffnesses claimed a margin it does not have between them
    floor = max(5, math.ceil(4.0 * math.log10(hi / lo) - 1e-9) + 1)
    n = None if args.points is None else max(args.points, floor)
    d = design_bandwidth(free, contact, lo, hi, plant, loop.controller_dt, loop.inner_dt,
                         loop.rcid_params, loop.inner_loop, args.gain_margin, n)  # fmt: skip
    ok = d.feasible and d.stable
    status = 0 if ok else EXIT_UNSTABLE
    a = d.adaptation
    kf = float(contact.K[0])
    if args.json:
        out = {"controller": ADAPTIVE, "analysis": "frozen_estimate", "loop": loop.as_dict(),
               **d.as_dict(), "verdict_from_ratio": ADAPTIVE_FROM, "ke_min": lo, "ke_max": hi,
               "kf_at_ke_min": a.kf(lo, kf), "kf_at_ke_max": a.kf(hi, kf),
               "note": FROZEN_NOTE, "exit_status": status}  # fmt: skip
        print(json.dumps(json_safe(out), allow_nan=False, default=str))
        return status
    print(f"adaptive force loop ({ADAPTIVE}), frozen estimate: {loop.describe()}")
    ratio = ("the prior ke_max" if d.ratio_worst == "ke_max" else
             f"{d.ratio_worst:g} x the truth")  # fmt: skip
    where = (f"Ke = {d.ke_worst:.3g} N/m, estimate {ratio} "
             f"({'known' if d.known_worst else 'not yet known'})")  # fmt: skip
    ratios = ", ".join(f"{r:g}" for r in DESIGN_RATIOS if r is not None)
    if not d.feasible:
        print(f"no bandwidth is stable: the frozen loop at {where} is unstable for any "
              f"force-loop gain at these rates (exit status {EXIT_UNSTABLE})")  # fmt: skip
        if not _free_given(args):
            print("  these are the default (the paper's) dynamics: fic design without "
                  "--controller sizes free-space dynamics for these rates; give them with "
                  "--Md, --Bd, --Kd")  # fmt: skip
        print(f"note: {FROZEN_NOTE}")
        return status
    print(f"proposed bandwidth = {d.bandwidth:.4g} 1/s: the largest stable bandwidth "
          f"{d.bandwidth_max:.4g} 1/s (set at {where}) divided by the gain margin "
          f"{d.gain_margin:g}; estimate range ke_min = {lo:.3g} N/m, ke_max = {hi:.3g} N/m "
          "(the prior)")  # fmt: skip
    print(
        f"  scheduled KF = bandwidth (1 + Kf/Ke_s) / (1 + Ke_s/{a.slow_from:g}) with Kf = "
        f"{kf:.4g} N/m: {a.kf(lo, kf):.4g} 1/s at ke_min, {a.kf(hi, kf):.4g} 1/s at ke_max"
    )
    print(f"  largest stable bandwidth (1/s) over the estimates {ratios} x the truth "
          "(clipped to the range) and the prior; margin and spectral radius at the "
          "proposal:")  # fmt: skip
    print("      Ke (N/m)   known   not yet known   smallest margin   largest rho")
    by_ke: dict = {}
    for row in d.rows:
        by_ke.setdefault(row["Ke"], {})[row["known"]] = row["points"]
    for ke, rows in by_ke.items():
        known = min(p["bandwidth_max"] for p in rows[True])
        unknown = min(p["bandwidth_max"] for p in rows[False])
        every = rows[True] + rows[False]
        margin = min(p["margin"] for p in every)
        rho = max(p["spectral_radius"] for p in every)
        print(f"  {ke:12.4g}   {known:5.4g}   {unknown:13.4g}   {margin:15.3g}   {rho:11.4f}")
    margin = min(p["margin"] for row in d.rows for p in row["points"])
    if ok:
        print(f"verdict at the proposed bandwidth: stable: every frozen loop from "
              f"{ADAPTIVE_FROM:g} x the truth up is stable, smallest margin {margin:.3g}; "
              f"{FROZEN_NOTE}")  # fmt: skip
    else:
        print(f"verdict at the proposed bandwidth: UNSTABLE (exit status {EXIT_UNSTABLE}): a "
              f"frozen loop's spectral radius is >= 1 although its margin is {margin:.3g} "
              f"(a stable band above an unstable one); {FROZEN_NOTE}")  # fmt: skip
    print(f"  as the law's configuration: StiffnessAdaptation(bandwidth={d.bandwidth:.4g}, "
          f"ke_min={lo:g}, ke_max={hi:g})")  # fmt: skip
    return status

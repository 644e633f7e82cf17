"""``fic design``: contact dynamics and a force-loop gain for a stiffness range."""

from __future__ import annotations

import json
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
                              args.ke_margin, args.points)  # fmt: skip
        out["proposal"] = prop.as_dict()
    feasible = prop.feasible if prop is not None else d.KF > 0.0
    approach = None
    if args.max_force is not None and feasible:
        approach = _approach_limit(args, free, contact, d, prop, loop)
        out["approach"] = _approach_dict(approach)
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
            map_ke_kf(free, contact, (args.ke_min, args.ke_max), rr, loop.inner_loop,
                      loop.delay, d.KF, stage.path / names[0])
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
            print(
                f"no choice exists at these rates: none of the {prop.candidates} contact "
                f"dynamics tried has a stable KF for Ke in {bands} N/m (exit status "
                f"{EXIT_UNSTABLE})"
            )
            if prop.alternative is not None:
                _print_proposal(prop.alternative, "at faster rates")
            else:
                print("no design at up to 4x the inner-loop or 2x the controller rate either")
    elif d.KF == 0.0:
        print(f"no choice exists with these contact dynamics (exit status {EXIT_UNSTABLE})")
    if approach is not None:
        _print_approach(approach)
    for m in out.get("maps", []):
        print(f"wrote {m}")
    if args.out:
        print(f"wrote {Path(args.out) / 'design_provenance.json'}")
    return status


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


def _approach_limit(args, free, contact, d, prop, loop):
    """The largest approach speed under --max-force with the design: the proposal's
    contact dynamics and KF when there is one, else the given dynamics and the KF design."""
    from forceimpedance.sim.rates import Rates
    from forceimpedance.studies.peak_force import max_approach_speed

    if prop is not None and prop.feasible:
        contact, KF = prop.contact, prop.design.KF
    else:
        KF = d.KF
    rates = Rates(loop.inner_dt / 10.0, loop.inner_dt, loop.controller_dt)
    return max_approach_speed(args.max_force, args.fd, (args.ke_min, args.ke_max), free,
                              contact, KF, rates=rates, inner_loop=loop.inner_loop)  # fmt: skip


def _approach_dict(a) -> dict:
    return {"max_force_N": a.f_max, "fd_N": a.fd, "speed_m_s": a.speed,
            "ke_worst": a.ke_worst, "depth_m": a.depth, "checked": a.checked,
            "peak_N": float(a.peaks.max()), "peak_faster_N": float(a.peaks_faster.max()),
            "ramp_bound_m_s": a.ramp_bound}  # fmt: skip


def _print_approach(a) -> None:
    from forceimpedance.studies.peak_force import FASTER

    if a.speed <= 0.0:
        print(f"hard limit {a.f_max:g} N with fd = {a.fd:g} N: no approach speed of the search "
              f"(down to 0.1 mm/s) keeps the force under it (exit status {EXIT_UNSTABLE})")
        return
    print(f"hard limit {a.f_max:g} N with fd = {a.fd:g} N: approach at most "
          f"{a.speed * 1e3:.3g} mm/s, set by Ke = {a.ke_worst:.3g} N/m (peak {a.peaks.max():.4g} N"
          f" over the range; {FASTER:g}x faster: {a.peaks_faster.max():.4g} N); the reference "
          f"pressing on to {a.depth * 1e3:.3g} mm past the surface (the ramp error alone "
          f"allows {a.ramp_bound * 1e3:.3g} mm/s)")  # fmt: skip
    if not a.checked:
        print("  the check did not hold (the peak does not grow with the speed everywhere): "
              "treat the speed as a guess and simulate your task")

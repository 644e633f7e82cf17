"""Commands of the closed-loop analysis: ``stability``, ``design``, ``stability-report``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.cli._common import (
    EXIT_UNSTABLE,
    add_gains,
    add_inner,
    check_out,
    dynamics,
    inner_loop,
    json_safe,
    out_folder,
    progress,
    replaced_note,
    say,
    staged,
)
from forceimpedance.plants.onedof import InnerLoop

# The analysis (python-control, scipy.signal), the plots and the reports are imported by the
# commands that use them, not here: building the parser (fic --help) stays light.

#: the plants of the one-axis sampled loop (analysis.loop_model.PLANTS; a test checks they
#: agree, the parser must not import the analysis to read them)
LOOP_PLANTS = ("1dof", "rcid")


def _rate(args, rate_name: str, dt_name: str | None, default_dt: float) -> float:
    """A period [s] from a ``--*-rate`` option [Hz] (or its ``--*-dt`` twin [s])."""
    rate = getattr(args, rate_name, None)
    dt = getattr(args, dt_name, None) if dt_name else None
    if rate is not None and dt is not None:
        flag = rate_name.replace("_", "-")
        raise v.ParameterError(f"give --{flag} or --{dt_name.replace('_', '-')}, not both")
    if rate is not None:  # the range of v.PERIOD_RANGE, in Hz, one message for any value
        low, high = (1.0 / p for p in reversed(v.PERIOD_RANGE))
        flag = rate_name.replace("_", "-")
        hz = v.finite(flag, rate)
        if not low <= hz <= high:
            raise v.ParameterError(f"{flag} must be in [{low:g}, {high:g}] Hz (a sampled "
                                   f"control loop runs at 1 Hz to 1 MHz), got {hz!r}")  # fmt: skip
        return 1.0 / hz
    return default_dt if dt is None else dt


def loop_model(args, dt_options: bool = False):
    """The :class:`~forceimpedance.analysis.loop_model.LoopModel` of the ``--plant``, rate,
    inner-loop and delay options."""
    from forceimpedance.analysis.loop_model import LoopModel

    given_plant, model = getattr(args, "plant", None), getattr(args, "model", None)
    # --model (fic design) and --plant name the same choice: gaa is the 1dof plant's model
    model_plant = {"gaa": "1dof", "rcid": "rcid"}.get(model)
    if given_plant is not None and model_plant is not None and given_plant != model_plant:
        raise v.ParameterError(f"--model {model} contradicts --plant {given_plant} (--model "
                               f"{model} is --plant {model_plant}: give one of them)")  # fmt: skip
    plant = given_plant or model_plant or "1dof"
    tc = _rate(args, "controller_rate", "controller_dt" if dt_options else None, 2e-3)
    ti = _rate(args, "inner_rate", "inner_dt" if dt_options else None, 1e-3)
    inner = inner_loop(args)
    if plant == "rcid" and inner.kind != "ideal":
        raise v.ParameterError(
            f"--inner-loop {inner.kind} applies to --plant 1dof; the RCID model has its own "
            "inner loop (actuators, force feedforward, reference filter, observer)"
        )
    return LoopModel.for_plant(plant, tc, ti, inner, args.delay)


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


# what --plant arm takes from the scenario instead of the one-axis options (dest -> key)
ARM_FROM_SCENARIO = {
    **{k: f"--set gains.{k}=..." for k in ("Md", "Bd", "Kd", "Mx", "Bx", "Kx", "Mf", "Bf",
                                           "Kf", "KF")},
    "Ke": "--set surface.stiffness=...",
    "inner_loop": "the joint servo instead: --set arm.servo_bandwidth=...",
    "inner_bandwidth": "--set arm.servo_bandwidth=...",
    "inner_damping": "--set arm.servo_damping=...",
    "controller_rate": "--set rates.controller_dt=...",
    "inner_rate": "--set rates.inner_dt=...",
    "delay": "no extra delay: its model has the holds and the F/T sample's age",
}  # fmt: skip
ARM_ONLY = ("scenario", "set", "force", "capped", "dx")
#: m, the largest task x of --dx (the Jaco reaches about 0.9 m; an unreachable pose within it
#: is refused by the inverse kinematics with its residual)
ARM_DX_MAX = 1.0
#: the scenario of ``fic stability --plant arm`` without ``--scenario``; its torque
#: interface is not modelled, so its position interface is analysed (with a note)
DEFAULT_ARM_SCENARIO = "arm_case1"


def _arm_stability(args) -> int:
    """``fic stability --plant arm``: the position interface's normal-axis contact loop of
    an arm scenario (:func:`forceimpedance.analysis.arm_position.position_interface_stability`)."""
    from forceimpedance.analysis.arm_position import (
        loop_settings,
        operating_force,
        position_interface_stability,
    )
    from forceimpedance.sim.arm import ArmRun
    from forceimpedance.studies.scenario import load

    given = [k for k in ARM_FROM_SCENARIO if getattr(args, k) != args.one_axis_defaults[k]]
    if given:
        opt = "--" + given[0].replace("_", "-")
        raise v.ParameterError(
            f"{opt} applies to --plant 1dof or rcid; --plant arm takes its gains, surface, "
            f"servo and rates from the scenario ({ARM_FROM_SCENARIO[given[0]]})"
        )
    sc = load(args.scenario or DEFAULT_ARM_SCENARIO)
    if args.set:
        sc = sc.with_overrides(args.set)
    note = ""
    chosen = any(a.split("=", 1)[0].strip() == "arm.interface" for a in args.set or ())
    interface = (sc.data.get("arm") or {}).get("interface", "torque")
    if args.scenario is None and not chosen and interface != "position":
        # the default scenario: analyse its position interface (same gains, surface, rates)
        sc = sc.with_overrides(["arm.interface=position"])
        note = (f"{DEFAULT_ARM_SCENARIO} runs the {interface} interface, which is not "
                "modelled; analysed: its position interface (arm.interface = position, the "
                "same gains, surface, servo and rates)")  # fmt: skip
    run = sc.build()
    if not isinstance(run, ArmRun):
        raise v.ParameterError(
            f'--plant arm needs an arm scenario (plant = "arm"), got {sc.name!r}'
        )
    if run.arm.interface != "position":
        raise v.ParameterError(
            f"arm.interface must be 'position' for --plant arm, got {run.arm.interface!r}: "
            "the analysis models the position interface only (the torque interface's "
            "operational-space loop is not modelled); add --set arm.interface=position"
        )
    if run.controller != "force_impedance":
        raise v.ParameterError(
            f"controller {run.controller!r} is not modelled by --plant arm: the analysis "
            "models the force-impedance controller with its fixed KF (for the adaptive "
            "one's scheduled loop see docs/stability.md section 6)"
        )
    if args.force is not None:
        v.positive("--force", args.force)
        if args.force > run.arm.ft_range:  # 1e308 N used to ask the IK for a 5e301 m press
            raise v.ParameterError(f"--force must be in (0, {run.arm.ft_range:g}] N (the "
                                   f"F/T sensor's range, arm.ft_range), got "
                                   f"{args.force!r}")  # fmt: skip
    dx = v.finite("--dx", args.dx)
    if abs(dx) > ARM_DX_MAX:  # 1e308 m used to end in an internal error (SVD of NaN)
        raise v.ParameterError(f"--dx must be in [-{ARM_DX_MAX:g}, {ARM_DX_MAX:g}] m (the Jaco's "
                               f"reach), got {dx!r}")  # fmt: skip
    force = operating_force(run, args.capped) if args.force is None else args.force
    st = position_interface_stability(run, force, args.capped, dx)
    regime = "force-limited (limited integrator active)" if args.capped else "impedance"
    status = 0 if st.stable else EXIT_UNSTABLE
    ls = loop_settings(run.contact, run.KF, run.arm, run.rates, args.capped)  # the z axis
    analysed = (
        "the normal axis of the position interface in sustained contact on the flat "
        "surface, linear: controller (ZOH admittance, hold), inverse kinematics taken as "
        "exact, computed-torque PID servo, MuJoCo's contact linearised at the operating "
        "point, the arm's effective mass, F/T low-pass and sample age"
    )
    not_analysed = (
        "the torque interface; the tangential and rotational axes; the first impact and "
        "contact opening (the hump); the arm's mass changing along the path (check the "
        "path's ends with --dx)"
    )
    if args.json:
        out = {
            "verdict": "stable" if st.stable else "unstable",
            "stable": st.stable,
            "plant": "arm",
            "scenario": sc.name,
            "interface": run.arm.interface,
            "regime": "capped" if args.capped else "impedance",
            "force_N": force,
            "dx_m": dx,
            "Ke": run.surface.stiffness,
            "KF": ls.KF,
            "contact_z": {"Mf": ls.mf, "Bf": ls.bf, "Kf": ls.kf},
            "spectral_radius": st.spectral_radius,
            "mode_hz": st.mode_hz,
            "mode_damping": st.mode_damping,
            "gain_margin": st.gain_margin,
            "phase_margin_deg": st.phase_margin_deg,
            "delay_margin_s": st.delay_margin_s,
            "bf_boundaries": [{"Bf": b, "mode_hz": f} for b, f in st.bf_boundaries],
            "kf_boundaries": [{"KF": b, "mode_hz": f} for b, f in st.kf_boundaries],
            "analysed": analysed,
            "not_analysed": not_analysed,
            "note": note or None,
            "exit_status": status,
        }
        print(json.dumps(json_safe(out), allow_nan=False))
        return status
    r = run.rates
    print(f"arm, position interface ({sc.name}): {analysed}")
    print(f"  not analysed: {not_analysed}")
    if note:
        print(f"  note: {note}")
    print(f"  operating point: {force:g} N at task x = {dx:g} m, {regime} regime; Ke = "
          f"{run.surface.stiffness:g} N/m; servo {run.arm.servo_bandwidth:g} rad/s; "
          f"MuJoCo {r.plant_dt * 1e3:g} ms, servo and F/T {r.inner_dt * 1e3:g} ms, "
          f"controller {r.controller_dt * 1e3:g} ms")  # fmt: skip
    print(
        f"  normal axis: Mf = {ls.mf:g} kg, Bf = {ls.bf:g} N s/m, Kf = {ls.kf:g} N/m"
        + (f", KF = {ls.KF:g} 1/s" if args.capped else "")
    )
    word = "stable" if st.stable else "UNSTABLE"
    print(f"  {word}: spectral radius {st.spectral_radius:.5g} per controller period; least "
          f"damped mode {st.mode_hz:.4g} Hz, damping ratio {st.mode_damping:.3f}")  # fmt: skip
    if st.stable:
        print(f"  margins: gain x{st.gain_margin:.3g}, extra lag {st.phase_margin_deg:.3g} deg, "
              f"extra delay {st.delay_margin_s * 1e3:.3g} ms")  # fmt: skip
    print(
        "  Bf boundaries in [1e2, 1e6] N s/m: "
        + (", ".join(f"{b:.4g} ({f:.3g} Hz)" for b, f in st.bf_boundaries) or "none")
    )
    if args.capped:
        print(
            "  KF boundaries in [1, 1e4] 1/s: "
            + (", ".join(f"{b:.4g} ({f:.3g} Hz)" for b, f in st.kf_boundaries) or "none")
        )
    if st.stable:
        print("verdict: stable (position interface, normal axis, at this operating point)")
        return 0
    print(
        f"verdict: UNSTABLE (exit status {EXIT_UNSTABLE}): the {st.mode_hz:.4g} Hz mode grows "
        f"at {st.mode_rate:.3g} 1/s; the loop turns stable across a boundary listed above "
        "(Bf, or KF with --capped), or with a slower servo (arm.servo_bandwidth)"
    )
    return status


def cmd_stability(args) -> int:
    if args.plant == "arm":
        return _arm_stability(args)
    given = [k for k in ARM_ONLY if getattr(args, k) not in (None, False, 0.0)]
    if given:
        raise v.ParameterError(f"--{given[0]} applies to --plant arm, got --plant "
                               f"{args.plant or '1dof'}")  # fmt: skip
    from forceimpedance.analysis.verdict import stability_verdict

    free, contact = dynamics(args)
    KF = v.positive("KF", args.KF)
    Ke = v.stiffness("Ke", args.Ke)
    loop = loop_model(args)
    # the continuous loop: the 1-dof inner-loop model, or (RCID) an ideal inner loop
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
    from forceimpedance.plotting.stability import map_ke_kf, map_ratio_kf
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
    if args.out:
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


def cmd_stability_report(args) -> int:
    from forceimpedance.reports.stability_report import write_report

    out = check_out(args.out)
    with staged(out) as stage:  # the page and its figures all or none (a run of minutes)
        page = write_report(stage.path, progress(args))
    replaced_note(args, stage)
    say(args, f"wrote {out / page.relative_to(stage.path)}")
    return 0


def add_rates(p, dt_twins: bool = False, arm: bool = False) -> None:
    """The options of the real rates: --plant, --controller-rate, --inner-rate, --delay
    (with ``arm`` also ``--plant arm``)."""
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
        "--delay", action="store_true", help="one inner period of computation delay (1dof)"
    )


def add_parsers(sub) -> None:
    """Register this group's commands on the subparsers ``sub``."""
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
    s.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object: verdict, kf_max [1/s] and stable of the sampled loop, "
        "the sampled and continuous verdicts, reason, remedies (--plant arm: verdict, "
        "margins, the mode and the Bf / KF boundaries)",
    )
    s.set_defaults(func=cmd_stability,
                   one_axis_defaults={k: s.get_default(k) for k in ARM_FROM_SCENARIO})  # fmt: skip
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
    add_rates(dz, dt_twins=True)
    dz.add_argument(
        "--ke-min", type=float, default=1e4, help="smallest stiffness [N/m] (default %(default)g)"
    )
    dz.add_argument(
        "--ke-max", type=float, default=1e7, help="largest stiffness [N/m] (default %(default)g)"
    )
    dz.add_argument(
        "--controller-dt",
        type=float,
        default=None,
        help="controller period [s] (default 0.002; or --controller-rate)",
    )
    dz.add_argument(
        "--inner-dt", type=float, default=None, help="inner-loop period [s] (default 0.001)"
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
        "13 for the proposal)",
    )
    dz.add_argument(
        "--out",
        default=None,
        type=out_folder,
        help="folder for the stability maps (PNG, Gaa model); none: no maps",
    )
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

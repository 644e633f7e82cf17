"""``fic stability --plant arm``: the arm's position-interface loop, from an arm scenario."""

from __future__ import annotations

import json

from forceimpedance import _validate as v
from forceimpedance.cli._common import (
    EXIT_UNSTABLE,
    json_safe,
)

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
    "controller_dt": "--set rates.controller_dt=...",
    "inner_dt": "--set rates.inner_dt=...",
    "delay": "no extra delay: its model has the holds and the F/T sample's age",
}  # fmt: skip
ARM_ONLY = ("scenario", "set", "force", "capped", "dx")
#: m, the largest task x of --dx (the Jaco reaches about 0.9 m; an unreachable pose within it
#: is refused by the inverse kinematics with its residual)
ARM_DX_MAX = 1.0
#: the scenario of ``fic stability --plant arm`` without ``--scenario``; its torque
#: interface is not modelled, so its position interface is analysed (with a note)
DEFAULT_ARM_SCENARIO = "arm_case1"


#: what the analysis models (printed with its verdict)
ANALYSED = (
    "the normal axis of the position interface in sustained contact on the flat "
    "surface, linear: controller (ZOH admittance, hold), inverse kinematics taken as "
    "exact, computed-torque PID servo, MuJoCo's contact linearised at the operating "
    "point, the arm's effective mass, F/T low-pass and sample age"
)
#: what it leaves out
NOT_ANALYSED = (
    "the torque interface; the tangential and rotational axes; the first impact and "
    "contact opening (the hump); the arm's mass changing along the path (check the "
    "path's ends with --dx)"
)


def arm_stability(args) -> int:
    """``fic stability --plant arm``: the position interface's normal-axis contact loop of
    an arm scenario (:func:`forceimpedance.analysis.arm_position.position_interface_stability`):
    the scenario and the options checked (:func:`_arm_run`, :func:`_operating_point`), the
    loop analysed, its verdict printed (:func:`_arm_json` or :func:`_print_arm`)."""
    from forceimpedance.analysis.arm_position import loop_settings, position_interface_stability
    from forceimpedance.controllers.gains import PAPER_KF

    sc, run, note = _arm_run(args)
    force, dx = _operating_point(args, run)
    st = position_interface_stability(run, force, args.capped, dx)
    status = 0 if st.stable else EXIT_UNSTABLE
    ls = loop_settings(run.contact, run.law.get("KF", PAPER_KF), run.arm, run.rates,
                       args.capped)  # the z axis
    if args.json:
        out = _arm_json(args, sc, run, note, force, dx, st, ls, status)
        print(json.dumps(json_safe(out), allow_nan=False))
        return status
    _print_arm(args, sc, run, note, force, dx, st, ls)
    return status


def _arm_run(args):
    """The arm run ``fic stability --plant arm`` analyses, as ``(scenario, run, note)``:
    the scenario (``--scenario``, default :data:`DEFAULT_ARM_SCENARIO` switched to its
    position interface, which ``note`` says) with ``--set``; refused: a one-axis option
    (:data:`ARM_FROM_SCENARIO`), a scenario of another plant, the torque interface, a law
    other than the force-impedance controller."""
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
    if not run.law.law.kf_bound:
        raise v.ParameterError(
            f"controller {run.law.name!r} is not modelled by --plant arm: the analysis "
            "models the force-impedance controller with its fixed KF (for the adaptive "
            "one's scheduled loop see docs/stability.md section 6)"
        )
    return sc, run, note


def _operating_point(args, run) -> tuple:
    """The press analysed, ``(force [N], task x [m])``: ``--force`` within the F/T sensor's
    range (default: :func:`~forceimpedance.analysis.arm_position.operating_force`) and
    ``--dx`` within :data:`ARM_DX_MAX`."""
    from forceimpedance.analysis.arm_position import operating_force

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
    return force, dx


def _arm_json(args, sc, run, note, force, dx, st, ls, status) -> dict:
    """``--json``'s object: the verdict, the operating point, the normal axis's settings
    ``ls``, the stability ``st`` (margins, mode, boundaries), what is and is not analysed."""
    return {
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
        "analysed": ANALYSED,
        "not_analysed": NOT_ANALYSED,
        "note": note or None,
        "exit_status": status,
    }


def _print_arm(args, sc, run, note, force, dx, st, ls) -> None:
    """The text report: what is analysed, the operating point, the normal axis, the
    verdict with its mode, margins and boundaries (unstable: what turns it stable)."""
    regime = "force-limited (limited integrator active)" if args.capped else "impedance"
    r = run.rates
    print(f"arm, position interface ({sc.name}): {ANALYSED}")
    print(f"  not analysed: {NOT_ANALYSED}")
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
        return
    print(
        f"verdict: UNSTABLE (exit status {EXIT_UNSTABLE}): the {st.mode_hz:.4g} Hz mode grows "
        f"at {st.mode_rate:.3g} 1/s; the loop turns stable across a boundary listed above "
        "(Bf, or KF with --capped), or with a slower servo (arm.servo_bandwidth)"
    )

"""``fic stability-report``: writes docs/stability.md and its figures from the analysis and
the 1-dof simulator (nothing in that page is typed by hand but the prose)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from forceimpedance.analysis.continuous import kf_max
from forceimpedance.analysis.design import design_contact, design_kf, stable_dynamics_window
from forceimpedance.analysis.discrete import discrete_loop, has_stable_gain, kf_max_discrete
from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max
from forceimpedance.analysis.rcid_axis import effective_mass, has_stable_gain_rcid, kf_max_rcid
from forceimpedance.analysis.symbolic import kf_bound_ke_infinity
from forceimpedance.controllers.gains import Impedance, paper_impedance
from forceimpedance.errors import StabilityWarning
from forceimpedance.laws import ForceImpedanceController
from forceimpedance.plants.onedof import ElasticSurface, InnerLoop
from forceimpedance.plants.rcid.params import RCIDParams
from forceimpedance.plotting.stability import map_ke_kf, map_ratio_kf, plot_kf_bound_vs_ke
from forceimpedance.reports.adaptive_section import adaptive_section
from forceimpedance.sim import Rates, Waypoints, simulate_1dof

KE = 2e6
LOOPS = {
    "ideal": InnerLoop("ideal"),
    "first order 400 rad/s": InnerLoop("first_order", 400.0),
    "second order 400 rad/s": InnerLoop("second_order", 400.0),
}
GENERAL = (Impedance(100.0, 8e3, 2.5e5, "x"), Impedance(200.0, 1.2e4, 1.8e5, "f"))


def _table(rows, header):
    out = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def _g(x):
    return f"{x:.4g}"


#: Relative resolution of the corner table's simulated numbers: below this fraction of the
#: run's own scale (fd for forces, the corner depth for u_push) a value is round-off (it
#: moves with the last bits of Ke, the CPU and numpy) and is printed as a bound.
ROUND_OFF = 1e-9


def _resolved(x: float, scale: float) -> str:
    """``x`` to 4 digits, or ``< r`` when ``|x|`` is below the resolution ``r`` =
    ``ROUND_OFF * scale``."""
    res = ROUND_OFF * abs(scale)
    return f"< {res:.0e}" if abs(x) < res else _g(x)


def corner_limit_cycles(imp: Impedance, rates: Rates, fractions=(0.3, 0.6, 0.9), kes=(2e5, 2e6)):
    """Simulate the saturation corner.

    The reference penetration sweeps slowly across the depth where the push integrator
    starts acting (fd / Ks), back and forth; after the transients, the force's oscillation
    (standard deviation over the last second with the reference at rest on the corner) is
    reported.

    Parameters
    ----------
    imp : Impedance
        Equal free-space and contact dynamics [kg, N s/m, N/m].
    rates : Rates
        Simulation rates (controller and inner-loop periods [s]).
    fractions : sequence of float
        KF as fractions [-] of the discrete bound :func:`kf_max_discrete`.
    kes : sequence of float
        Surface stiffnesses [N/m].

    Returns
    -------
    list of tuple of str
        Per (Ke, fraction): Ke [N/m], KF [1/s], force std [N], force mean [N] and the
        smallest u_push [um], formatted for the table (a std or u_push below
        :data:`ROUND_OFF` of fd or of the corner depth as ``< bound``).
    """
    rows = []
    for ke in kes:
        ks = float(imp.K[0]) * ke / (float(imp.K[0]) + ke)
        fd = 100.0
        corner = fd / ks
        bound = kf_max_discrete(imp, imp, ke, rates.controller_dt, rates.inner_dt)
        for frac in fractions:
            c = ForceImpedanceController(rates.controller_dt, imp, KF=frac * bound)
            xd = Waypoints(
                (0.0, 1.0, 2.0, 3.0, 4.0), (-1e-3, 1.5 * corner, 0.5 * corner, corner, corner)
            )
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", StabilityWarning)
                r = simulate_1dof(
                    c,
                    ElasticSurface(ke),
                    xd,
                    fd=fd,
                    duration=6.0,
                    rates=rates,
                    inner_loop=InnerLoop("ideal"),
                )
            w = r.window(5.0, 6.0)
            rows.append(
                (
                    f"{ke:g}",
                    f"{frac:g} x {bound:.3g}",
                    _resolved(float(w.fe.std()), fd),
                    _g(float(w.fe.mean())),
                    _resolved(float(w.u_push.min() * 1e6), corner * 1e6),
                )
            )
    return rows


def write_report(out: Path, progress=None) -> Path:
    """Write ``stability.md`` and its figures (``figures/*.png``) into a folder.

    Parameters
    ----------
    out : path
        The folder (created if missing).
    progress : callable, optional
        Called as ``progress(done, total, label)`` as each of the page's sections starts
        and once at the end.

    Returns
    -------
    Path
        The page written.
    """
    out = Path(out)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    imp = paper_impedance(1)
    rates = Rates()
    lines = [
        "# Stability beyond the paper",
        "",
        "Generated by `fic stability-report --out docs`; every number and figure below comes "
        "from `forceimpedance.analysis` and the 1-dof simulator.",
        "",
    ]

    # 1. general case
    if progress:
        progress(0, 4, "general case")
    lines += [
        "## 1. The general case (free-space and contact dynamics different)",
        "",
        "`analysis/symbolic.py` forms the resultant of the real and imaginary parts of "
        "eq. 14's quintic at `s = jw`: its KF roots contain every imaginary-axis crossing. "
        "With equal dynamics it has the factor `Bd (Kd + Ke) - KF Md Ke` (eq. 16); as "
        "`Ke -> inf` its leading coefficient has the factor `Bf Kf Mx - KF Kx Mf^2`, so the "
        "**Ke-independent bound of the general case** is",
        "",
        "    KF < Bf Kf Mx / (Kx Mf^2) = 2 zeta_f w_f^3 / w_x^2",
        "",
        "(`w_f, zeta_f`: contact dynamics; `w_x`: free-space dynamics), `Bd/Md` when the "
        "dynamics are equal. Faster free-space dynamics lower it quadratically. The numeric "
        "bound (`kf_max_general`, imaginary-axis crossings) falls with Ke toward it "
        "(ideal inner loop, continuous time):",
        "",
    ]
    sets = [
        ("paper (equal)", imp, imp),
        ("Kx = 0.35 Kf, slower free space", *GENERAL),
        ("Kx = 4 Kf, faster free space", Impedance(200.0, 2.4e4, 7.2e5), imp),
    ]
    rows = []
    for name, fr, co in sets:
        rows.append(
            [name]
            + [_g(kf_max(fr, co, ke)) for ke in (1e4, 1e6, 1e8, 1e12)]
            + [_g(kf_bound_ke_infinity(fr, co))]
        )
    lines += _table(rows, ["gains", "Ke 1e4", "Ke 1e6", "Ke 1e8", "Ke 1e12", "Bf Kf Mx/(Kx Mf^2)"])
    lines += [""]

    # 2. inner loop and sampling
    if progress:
        progress(1, 4, "inner loop and sampling")
    lines += [
        "## 2. Finite inner-loop bandwidth and sampling",
        "",
        "`analysis/discrete.py` builds the loop exactly as the simulator runs it: the "
        "controller's exact-ZOH law at 2 ms, its output held and sampled by the 1 kHz inner "
        "loop (optionally one inner period late), `Gaa(s)` and the double integrator "
        "discretised exactly. Largest stable KF for the paper's gains at Ke = 2e6 N/m:",
        "",
    ]
    rows = []
    for name, loop in LOOPS.items():
        rows.append(
            [
                name,
                _g(kf_max(imp, imp, KE, 0, loop)),
                _g(kf_max_discrete(imp, imp, KE, 2e-3, 1e-3, loop)),
                _g(kf_max_discrete(imp, imp, KE, 2e-3, 1e-3, loop, delay=True)),
            ]
        )
    lines += _table(
        rows, ["inner loop", "continuous", "500 Hz / 1 kHz", "+ 1 ms computation delay"]
    )
    margins = discrete_loop(imp, imp, 40.0, KE).margins()
    lines += [
        "",
        f"At the paper's KF = 40 1/s (ideal inner loop, 500 Hz): gain margin "
        f"{margins['gain_margin']:.3g}, phase margin {margins['phase_margin_deg']:.3g} deg "
        "(python-control on the z-domain loop broken at the integrator). The predictions "
        "agree with the simulated boundary within 5 % (`tests/test_discrete.py`; measured "
        "within 1 %).",
        "",
    ]
    ke = np.geomspace(1e4, 1e8, 40)
    curves = {
        name: (
            [kf_max(imp, imp, k, 0, loop) for k in ke],
            [kf_max_discrete(imp, imp, k, 2e-3, 1e-3, loop) for k in ke],
        )
        for name, loop in LOOPS.items()
    }
    plot_kf_bound_vs_ke(ke, curves, 40.0, fig_dir / "kf_bound_vs_ke.png")
    lines += [
        "![KF bound against Ke](figures/kf_bound_vs_ke.png)",
        "",
        "Sampling at 500 Hz sets a stiffness beyond which even the impedance alone is "
        "unstable in contact (the bound reaches 0): "
        f"{_g(_ke_limit(imp))} N/m for the paper's impedance with an ideal inner loop (the "
        "1-dof plant; the RCID's own limit has another cause, section 5).",
        "",
    ]

    # 2b. fastest dynamics
    rows = []
    for name, loop in LOOPS.items():
        for kmax in (1e6, 1e7):
            lo, hi = stable_dynamics_window(200.0, 1.0, 1e4, kmax, 2e-3, 1e-3, loop)
            rows.append([name, f"[1e4, {kmax:g}]", _g(lo), _g(hi)])
    lines += [
        "### Which desired dynamics stay stable over a stiffness range",
        "",
        "Equal free-space and contact dynamics, M = 200 kg, critically damped, natural "
        "frequency w; the window of w for which a positive stable KF exists at every Ke of "
        "the range (500 Hz / 1 kHz; `analysis.design.stable_dynamics_window`). Too slow, "
        "the contact mode is underdamped and sampling destabilises it on stiff surfaces; "
        "too fast, the inner loop and the sampling do. `nan`: no stable w.",
        "",
    ]
    lines += _table(
        rows, ["inner loop", "Ke range (N/m)", "slowest w (rad/s)", "fastest w (rad/s)"]
    )
    lines += ["", "The paper's 30 rad/s is at the slow edge for surfaces up to 1e7 N/m.", ""]

    # 2c. the RCID axis
    one = imp
    six = paper_impedance(6)
    rows = []
    for ke in (2e5, 2e6, 1e7, 2e7):
        rows.append(
            [
                f"{ke:g}",
                _g(kf_max_discrete(one, one, ke, 2e-3, 1e-3, LOOPS["ideal"])),
                _g(kf_max_discrete(one, one, ke, 2e-3, 1e-3, LOOPS["first order 400 rad/s"])),
                _g(kf_max_rcid(six, six, ke)),
            ]
        )
    lines += [
        "### The RCID is not a `Gaa(s)` loop",
        "",
        "`analysis/rcid_axis.py` models one RCID axis as it is simulated: a 2.18 kg "
        "platform pushed by actuators lagging at 2500 rad/s and by the surface, the "
        "measured contact force fed forward every 1 ms, the reference shaped at 410 rad/s, "
        "the velocity observer, the controller every 2 ms. Its bound agrees with the RCID "
        "simulation within 5 % for a general-case gain set (`tests/test_rcid_stability.py`: "
        "Mx 100 kg, Kx 2.5e5 N/m against the paper's contact impedance; predicted 68.4 1/s "
        "at 2e6 N/m) and is far above the `Gaa(s)` model's with the same measured bandwidth:",
        "",
    ]
    lines += _table(
        rows, ["Ke (N/m)", "Gaa = 1, 500 Hz", "Gaa first order 400 rad/s, 500 Hz", "RCID axis"]
    )
    lines += [
        "",
        "The reason is physical: the compensation of the measured contact force reaches "
        "the light platform late (sampling, actuator lag), and on a 2 kg mass that lag acts "
        "like a large damper across the contact, which the impedance law alone would not "
        "have. The same effect makes the platform lag its compliant reference in contact "
        "(`docs/rcid.md`). The paper's bound eq. 16 is therefore conservative for a device "
        "like this one, and `fic design --plant rcid` designs against the axis model. The 0 "
        "at 2e7 N/m is not the contact impedance's: it is the inner loop's band (section 5).",
        "",
    ]

    # 3. design
    if progress:
        progress(2, 4, "gain design")
    d = design_kf(imp, imp, 1e4, 1e7, 2e-3, 1e-3, None, False, 2.0, 13)
    map_ke_kf(imp, imp, (1e4, 1e7), (2e-3, 1e-3), None, False, d.KF, fig_dir / "map_ke_kf.png")
    map_ratio_kf(imp, imp, 2e6, (2e-3, 1e-3), None, False, fig_dir / "map_ratio_kf.png")
    lines += [
        "## 3. Gain design against an uncertain stiffness (`fic design`)",
        "",
        f"Paper impedance, Ke in [1e4, 1e7] N/m, 500 Hz / 1 kHz, ideal inner loop, gain "
        f"margin 2: **KF = {d.KF:.3g} 1/s** (worst case {d.kf_worst:.3g} 1/s at "
        f"{d.ke_worst:.3g} N/m). The least damped closed-loop pole at that gain:",
        "",
    ]
    rows = [
        [f"{k:.3g}", _g(b), _g(w), f"{z:.3f}"]
        for k, b, w, z in zip(d.ke, d.kf_bound, d.pole_freq, d.pole_damping, strict=True)
    ]
    lines += _table(rows, ["Ke (N/m)", "KF bound (1/s)", "pole (rad/s)", "damping"])
    lines += [
        "",
        "![stability map over Ke and KF](figures/map_ke_kf.png)",
        "",
        "![stability map over Kx/Kf and KF](figures/map_ratio_kf.png)",
        "",
    ]

    # 4. limit cycles
    if progress:
        progress(3, 4, "limit cycles (simulated)")
    rows = corner_limit_cycles(imp, rates)
    lines += [
        "## 4. Limit cycles at the saturation corner",
        "",
        "The push integrator is clamped at 0, so the loop switches between impedance control "
        "(clamped) and force control (active). Simulated (1-dof, ideal inner loop, 500 Hz): the "
        "reference penetration sweeps across the corner `fd / Ks` and back, then rests on "
        "it; the force's standard deviation over the last second (`< r`: below 1e-9 of fd, "
        "or of the corner depth for u_push, where a value is round-off and moves with the "
        "machine):",
        "",
    ]
    lines += _table(
        rows, ["Ke (N/m)", "KF (1/s)", "force std (N)", "force mean (N)", "min u_push (um)"]
    )
    lines += [
        "",
        "No sustained oscillation appears in these runs for gains inside the discrete "
        "bound, where both linear regimes (clamped: impedance control; active: force "
        "control) are stable; this is a simulation finding over the grid above, not a "
        "proof (a describing-function or circle-criterion argument is still open). Beyond "
        "the bound the force-control regime is unstable and its growing oscillation is "
        "bounded by the clamp (the integrator returns to 0 and impedance control takes "
        "over) and by contact loss: a limit cycle, as in the simulations at 1.05-1.1 x the "
        "bound (`tests/test_discrete.py`). So limit cycles at the corner appear exactly "
        "when KF exceeds the sampled-loop bound for the actual Ke.",
        "",
    ]
    lines += _real_rates(imp, six)
    lines += adaptive_section()  # section 6, its own module
    lines += [
        "## Not covered yet",
        "",
        "- The RCID check of a general-case gain set against these predictions: the RCID's "
        "inner loop compensates the measured contact force through fast actuators, which "
        "the `Gaa(s)` model here does not represent (the RCID stays stable at KF = 40 and "
        "2e6 N/m where the second-order model predicts otherwise).",
        "",
    ]
    path = out / "stability.md"
    path.write_text("\n".join(lines))
    if progress:
        progress(4, 4, "done")
    return path


def _press(contact: Impedance, KF: float, Ke: float, fd: float = 50.0):
    """1-dof: approach at 2 mm/s to a depth planning 3 fd, hold eight force-loop time
    constants (at least 3 s); (peak after 0.2 s of contact, mean, std over the last 0.5 s)
    [N] (the test of tests/test_discrete.py)."""
    kf = float(contact.K[0])
    depth = 3.0 * fd * (kf + Ke) / (kf * Ke)
    t_end = 1.0 + (depth / 0.002 if depth < 0.01 else depth / 0.05)
    duration = t_end + max(3.0, 8.0 * kf / (KF * Ke))
    c = ForceImpedanceController(2e-3, paper_impedance(1), contact, KF=KF)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)
        r = simulate_1dof(c, ElasticSurface(Ke), Waypoints((0.0, 1.0, t_end), (-0.002, 0.0, depth)),
                          fd=fd, duration=duration, inner_loop=InnerLoop("ideal"))  # fmt: skip
    t0 = r.t[np.argmax(r.fe > 0.0)]
    last = r.fe[r.t > duration - 0.5]
    return float(r.fe[r.t > t0 + 0.2].max()), float(last.mean()), float(last.std())


def _rcid_band(six: Impedance, inner_dt: float) -> tuple[float, float]:
    """Edges [N/m] of the band around 1.3e7..2.2e7 (1 kHz) where the RCID axis model has no
    stable KF with the paper's gains, bisected in log Ke to 0.1 %."""

    def ok(ke):
        return has_stable_gain_rcid(six, six, ke, None, 2e-3, inner_dt)

    centre = 1.7e7 * (1e-3 / inner_dt) ** 2
    edges = []
    for a, b, inside_high in ((centre / 2, centre, True), (centre, centre * 2, False)):
        while b / a > 1.001:
            mid = (a * b) ** 0.5
            if ok(mid) == inside_high:
                a = mid
            else:
                b = mid
        edges.append(b if inside_high else a)
    return edges[0], edges[1]


def _real_rates(imp: Impedance, six: Impedance) -> list[str]:
    """Section 5: the verdicts at the real rates and the designed contact dynamics."""
    lines = [
        "## 5. Verdicts at the real rates, and designed contact dynamics",
        "",
        "`fic stability` and `analysis.check_controller_stability` judge the **sampled** loop "
        "by default (`analysis.loop_model.LoopModel`: controller period, inner loop and its "
        "period, computation delay; `--plant rcid` the RCID axis model) and print the "
        "continuous-time result beside it; an unstable verdict exits with status 3 (2 is bad "
        "input), with the reason and what to change: a lower KF, faster rates, the stable "
        "window of equal dynamics (`stable_dynamics_window`) and the contact dynamics "
        "`design_contact` proposes. The same check runs over a stiffness range "
        "(`check_controller_stability(ctrl, (1e3, 1e7))`, or "
        "`checked_controller(cls, (1e3, 1e7), ...)` at construction; a warning, an error or "
        "nothing). Paper gains, 1-dof plant, ideal "
        "inner loop:",
        "",
    ]
    rows = []
    for ke, kf, tc in ((5e6, 50.0, 2e-3), (5e6, 50.0, 1e-3), (2e6, 40.0, 2e-3), (1e7, 40.0, 2e-3),
                       (2e7, 40.0, 2e-3)):  # fmt: skip
        cont = kf_max(imp, imp, ke)
        samp = sampled_kf_max(imp, imp, ke, LoopModel(controller_dt=tc))
        rows.append([f"{ke:g}", f"{kf:g}", f"{1 / tc:g} Hz", _g(cont),
                     "stable" if kf < cont else "unstable", _g(samp),
                     "stable" if kf < samp else "**unstable**"])  # fmt: skip
    lines += _table(rows, ["Ke (N/m)", "KF (1/s)", "controller", "continuous bound",
                           "continuous", "sampled bound", "sampled (the verdict)"])  # fmt: skip
    lo1, hi1 = _rcid_band(six, 1e-3)
    lo2, hi2 = _rcid_band(six, 5e-4)
    m = effective_mass(RCIDParams())
    lines += [
        "",
        "### The RCID's limit is its inner loop's",
        "",
        "On the RCID axis model at the paper's rates (500 Hz controller, 1 kHz inner loop) no "
        f"KF is stable for Ke in **[{lo1:.4g}, {hi1:.4g}] N/m**, and above the band the paper's "
        "gains are stable again. The band does not move with the controller's gains: none of "
        "the contact dynamics `design_contact` tries, nor (an exploration outside the "
        "tests) a grid of 2500 more (Mf 0.5..5000 kg, "
        "natural frequency 3..3000 rad/s, damping ratio 0.2..5), has a stable KF at 1.6e7 or "
        "2e7 N/m; the eigenvalue that leaves the unit circle is the same for all. It is the "
        f"platform's bare contact mode sqrt(Ke/m) (m = {m:.3g} kg): the band's upper edge is "
        f"where that mode reaches the inner loop's Nyquist frequency, m (pi/Ti)^2 = "
        f"{m * (np.pi / 1e-3) ** 2:.4g} N/m, and in it the measured contact force, sampled "
        "and fed forward one tick late through the actuators' lag, pushes the mode instead of "
        "damping it. The RCID simulation agrees (case 1, `tests/test_rcid_stability.py`, "
        "`tests/test_rcid_sim.py`): the cap is lost at 1.5e7 and 2e7 N/m with the paper's "
        "gains and with heavier, more damped contact dynamics alike (hump force 496-780 N), "
        "and holds at 2.5e7 N/m with the paper's gains (107.6 N). So the paper's gains keep "
        "the cap up to 1e7 N/m at the paper's rates (docs/rcid.md), and a 2 kHz inner loop "
        f"moves the band to [{lo2:.4g}, {hi2:.4g}] N/m: with it the paper's gains hold the "
        "cap at 2e7 N/m (simulated hump force 106.9 N).",
        "",
        "### Designed contact dynamics (`fic design`)",
        "",
        "`analysis.design.design_contact` keeps the free-space dynamics and Kf (the static "
        "relation of Fig. 3 and the impedance-regime force), tries the given contact "
        "dynamics and Mf = 1 or 2 x M0 with the contact mode's damping ratio on the stiffest "
        "surface 0.1..1, scores each by its worst sampled bound over the range widened to "
        "1.25 Ke_max (the models' errors: the RCID axis model's bound lies ~4 % below the "
        "simulated one), and proposes the best with KF = worst / 2; where no candidate is "
        "stable it names the stiffness bands and the first faster rates that have a design "
        "(exit status 3).",
        "",
    ]
    rows, sims = [], []
    cases = [
        ("1-dof", (1e3, 1e7), LoopModel()),
        ("1-dof", (1e5, 2e7), LoopModel()),
        ("RCID", (1e5, 1e7), LoopModel.for_plant("rcid")),
        ("RCID", (1e5, 2e7), LoopModel.for_plant("rcid")),
    ]
    for plant, (lo, hi), loop in cases:
        d = design_contact(imp, imp, lo, hi, loop, n=13)
        given = "none" if d.given.KF == 0.0 else _g(d.given.KF)
        if d.feasible:
            c, note = d, ""
        else:
            bands = ", ".join(f"[{a:.3g}, {b:.3g}]" for a, b in d.infeasible)
            c, note = d.alternative, f"none in {bands} N/m; at {_hz_pair(d.alternative.loop)}: "
        dyn = (
            f"Mf {float(c.contact.M[0]):.4g}, Bf {float(c.contact.B[0]):.4g}, "
            f"Kf {float(c.contact.K[0]):.4g}"
        )
        worst = f"{_g(c.design.kf_worst)} at {c.design.ke_worst:.3g}"
        rows.append([plant, f"[{lo:g}, {hi:g}]", given, note + dyn, _g(c.design.KF), worst])
        if plant == "1-dof":
            for ke in (max(lo, 1e4), hi):  # 1e3 N/m takes a 60 s run: test_discrete.py
                peak, mean, std = _press(c.contact, c.design.KF, ke)
                sims.append([f"[{lo:g}, {hi:g}]", f"{ke:g}", _g(peak), _g(mean), _g(std)])
    lines += _table(rows, ["plant", "Ke range (N/m)", "KF with the paper's contact dynamics",
                           "proposed contact dynamics (kg, N s/m, N/m)", "KF (1/s)",
                           "worst bound (1/s) at Ke (N/m)"])  # fmt: skip
    paper_peak, paper_mean, paper_std = _press(imp, 40.0, 1e7)
    lines += [
        "",
        "Verified in simulation. 1-dof (ideal inner loop, 500 Hz, noise-free sensor): an "
        "approach at 2 mm/s to a depth planning 3 fd (fd = 50 N), held eight force-loop time "
        "constants; the force after the first 0.2 s of contact (peak) and over the last "
        "0.5 s (mean, std):",
        "",
    ]
    lines += _table(sims, ["design for (N/m)", "Ke (N/m)", "peak (N)", "mean (N)", "std (N)"])
    lines += [
        "",
        f"The paper's gains at 1e7 N/m in the same run: peak {paper_peak:.4g} N, mean "
        f"{paper_mean:.4g} N, std {paper_std:.3g} N (a limit cycle). The peaks are the "
        "approach's overshoot with one KF for the whole range (slow at the soft end); "
        "the cap itself settles exactly. RCID (case 1, `tests/test_rcid_stability.py`): the "
        "design for [1e5, 2e7] N/m (2 kHz inner loop, the paper's contact dynamics, KF = 78 "
        "1/s) gives a hump force of 105.1 N at 2e7 N/m; the design for [1e5, 1e7] N/m at the "
        "paper's rates 104.9 N at 1e7 N/m (the paper's gains: 107.1 N).",
        "",
    ]
    return lines


def _hz_pair(loop: LoopModel) -> str:
    return f"{1 / loop.controller_dt:g} Hz / {1 / loop.inner_dt:g} Hz"


def _ke_limit(imp: Impedance) -> float:
    """Smallest Ke [N/m] (bisection on a log scale) at which no positive KF is stable at
    500 Hz (:func:`has_stable_gain`, i.e. ``kf_max_discrete(...) == 0``)."""
    lo, hi = 1e5, 1e9
    for _ in range(40):
        mid = (lo * hi) ** 0.5
        if has_stable_gain(imp, imp, mid, 2e-3, 1e-3):  # kf_max_discrete(...) > 0
            lo = mid
        else:
            hi = mid
    return hi

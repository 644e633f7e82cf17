"""``fic stability-report``: writes docs/stability.md and its figures from the analysis and
the 1-dof simulator (nothing in that page is typed by hand but the prose)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from forceimpedance.analysis.continuous import kf_max
from forceimpedance.analysis.design import design_kf, stable_dynamics_window
from forceimpedance.analysis.discrete import discrete_loop, has_stable_gain, kf_max_discrete
from forceimpedance.analysis.rcid_axis import kf_max_rcid
from forceimpedance.analysis.symbolic import kf_bound_ke_infinity
from forceimpedance.controllers.gains import Impedance, paper_impedance
from forceimpedance.errors import StabilityWarning
from forceimpedance.laws import ForceImpedanceController
from forceimpedance.plants.onedof import ElasticSurface, InnerLoop
from forceimpedance.plotting.stability import map_ke_kf, map_ratio_kf, plot_kf_bound_vs_ke
from forceimpedance.reports._markdown import g, table
from forceimpedance.reports._rates_section import real_rates_section
from forceimpedance.reports.adaptive_section import adaptive_section
from forceimpedance.sim import Rates, Waypoints, simulate_1dof

KE = 2e6
LOOPS = {
    "ideal": InnerLoop("ideal"),
    "first order 400 rad/s": InnerLoop("first_order", 400.0),
    "second order 400 rad/s": InnerLoop("second_order", 400.0),
}
GENERAL = (Impedance(100.0, 8e3, 2.5e5, "x"), Impedance(200.0, 1.2e4, 1.8e5, "f"))

#: Relative resolution of the corner table's simulated numbers: below this fraction of the
#: run's own scale (fd for forces, the corner depth for u_push) a value is round-off (it
#: moves with the last bits of Ke, the CPU and numpy) and is printed as a bound.
ROUND_OFF = 1e-9


def _resolved(x: float, scale: float) -> str:
    """``x`` to 4 digits, or ``< r`` when ``|x|`` is below the resolution ``r`` =
    ``ROUND_OFF * scale``."""
    res = ROUND_OFF * abs(scale)
    return f"< {res:.0e}" if abs(x) < res else g(x)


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
                    g(float(w.fe.mean())),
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
    six = paper_impedance(6)
    rates = Rates()
    lines = [
        "# Stability beyond the paper",
        "",
        "Generated by `fic stability-report --out docs`; every number and figure below comes "
        "from `forceimpedance.analysis` and the 1-dof simulator.",
        "",
    ]
    if progress:
        progress(0, 4, "general case")
    lines += _general_case(imp)
    if progress:
        progress(1, 4, "inner loop and sampling")
    lines += _inner_loop_and_sampling(imp, fig_dir)
    lines += _dynamics_window()
    lines += _rcid_axis(imp, six)
    if progress:
        progress(2, 4, "gain design")
    lines += _gain_design(imp, fig_dir)
    if progress:
        progress(3, 4, "limit cycles (simulated)")
    lines += _limit_cycles(imp, rates)
    lines += real_rates_section(imp, six)  # section 5, its own module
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


def _general_case(imp: Impedance) -> list[str]:
    """Section 1: the Ke-independent bound of the general case (free-space and contact
    dynamics different) against the numeric bound at growing Ke."""
    lines = [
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
            + [g(kf_max(fr, co, ke)) for ke in (1e4, 1e6, 1e8, 1e12)]
            + [g(kf_bound_ke_infinity(fr, co))]
        )
    lines += table(rows, ["gains", "Ke 1e4", "Ke 1e6", "Ke 1e8", "Ke 1e12", "Bf Kf Mx/(Kx Mf^2)"])
    lines += [""]
    return lines


def _inner_loop_and_sampling(imp: Impedance, fig_dir: Path) -> list[str]:
    """Section 2: the largest stable KF of the sampled loop with each inner loop, the
    margins at the paper's KF, the bound against Ke (a figure) and the stiffness at which
    sampling leaves no stable KF."""
    lines = [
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
                g(kf_max(imp, imp, KE, 0, loop)),
                g(kf_max_discrete(imp, imp, KE, 2e-3, 1e-3, loop)),
                g(kf_max_discrete(imp, imp, KE, 2e-3, 1e-3, loop, delay=True)),
            ]
        )
    lines += table(rows, ["inner loop", "continuous", "500 Hz / 1 kHz", "+ 1 ms computation delay"])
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
        f"{g(_ke_limit(imp))} N/m for the paper's impedance with an ideal inner loop (the "
        "1-dof plant; the RCID's own limit has another cause, section 5).",
        "",
    ]
    return lines


def _dynamics_window() -> list[str]:
    """Section 2, the window of equal desired dynamics' natural frequency that stays stable
    over a stiffness range, for each inner loop."""
    rows = []
    for name, loop in LOOPS.items():
        for kmax in (1e6, 1e7):
            lo, hi = stable_dynamics_window(200.0, 1.0, 1e4, kmax, 2e-3, 1e-3, loop)
            rows.append([name, f"[1e4, {kmax:g}]", g(lo), g(hi)])
    lines = [
        "### Which desired dynamics stay stable over a stiffness range",
        "",
        "Equal free-space and contact dynamics, M = 200 kg, critically damped, natural "
        "frequency w; the window of w for which a positive stable KF exists at every Ke of "
        "the range (500 Hz / 1 kHz; `analysis.design.stable_dynamics_window`). Too slow, "
        "the contact mode is underdamped and sampling destabilises it on stiff surfaces; "
        "too fast, the inner loop and the sampling do. `nan`: no stable w.",
        "",
    ]
    lines += table(rows, ["inner loop", "Ke range (N/m)", "slowest w (rad/s)", "fastest w (rad/s)"])
    lines += ["", "The paper's 30 rad/s is at the slow edge for surfaces up to 1e7 N/m.", ""]
    return lines


def _rcid_axis(one: Impedance, six: Impedance) -> list[str]:
    """Section 2, the RCID axis model's bound against the ``Gaa(s)`` loop's (``one``: the
    1-dof gains, ``six``: the RCID's) and why it is higher."""
    rows = []
    for ke in (2e5, 2e6, 1e7, 2e7):
        rows.append(
            [
                f"{ke:g}",
                g(kf_max_discrete(one, one, ke, 2e-3, 1e-3, LOOPS["ideal"])),
                g(kf_max_discrete(one, one, ke, 2e-3, 1e-3, LOOPS["first order 400 rad/s"])),
                g(kf_max_rcid(six, six, ke)),
            ]
        )
    lines = [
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
    lines += table(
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
    return lines


def _gain_design(imp: Impedance, fig_dir: Path) -> list[str]:
    """Section 3: ``fic design`` against an uncertain stiffness, its least damped poles on
    the range and the two stability maps (figures)."""
    d = design_kf(imp, imp, 1e4, 1e7, 2e-3, 1e-3, None, False, 2.0, 13)
    map_ke_kf(imp, imp, (1e4, 1e7), (2e-3, 1e-3), None, False, d.KF, fig_dir / "map_ke_kf.png")
    map_ratio_kf(imp, imp, 2e6, (2e-3, 1e-3), None, False, fig_dir / "map_ratio_kf.png")
    lines = [
        "## 3. Gain design against an uncertain stiffness (`fic design`)",
        "",
        f"Paper impedance, Ke in [1e4, 1e7] N/m, 500 Hz / 1 kHz, ideal inner loop, gain "
        f"margin 2: **KF = {d.KF:.3g} 1/s** (worst case {d.kf_worst:.3g} 1/s at "
        f"{d.ke_worst:.3g} N/m). The least damped closed-loop pole at that gain:",
        "",
    ]
    rows = [
        [f"{k:.3g}", g(b), g(w), f"{z:.3f}"]
        for k, b, w, z in zip(d.ke, d.kf_bound, d.pole_freq, d.pole_damping, strict=True)
    ]
    lines += table(rows, ["Ke (N/m)", "KF bound (1/s)", "pole (rad/s)", "damping"])
    lines += [
        "",
        "![stability map over Ke and KF](figures/map_ke_kf.png)",
        "",
        "![stability map over Kx/Kf and KF](figures/map_ratio_kf.png)",
        "",
    ]
    return lines


def _limit_cycles(imp: Impedance, rates: Rates) -> list[str]:
    """Section 4: the simulated force oscillation at the saturation corner
    (:func:`corner_limit_cycles`) and what it shows."""
    rows = corner_limit_cycles(imp, rates)
    lines = [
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
    lines += table(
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
    return lines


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

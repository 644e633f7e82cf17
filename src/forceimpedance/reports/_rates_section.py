"""Section 5 of ``docs/stability.md``: the verdicts at the real rates (the sampled bound
against the continuous one), the band of stiffness in which the RCID axis model has no stable
KF (its inner loop's), and the contact dynamics
:func:`~forceimpedance.analysis.design.design_contact` proposes, checked in 1-dof
simulation."""

from __future__ import annotations

import warnings

import numpy as np

from forceimpedance.analysis.continuous import kf_max
from forceimpedance.analysis.design import design_contact
from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max
from forceimpedance.analysis.rcid_axis import effective_mass, has_stable_gain_rcid
from forceimpedance.controllers.gains import Impedance, paper_impedance
from forceimpedance.errors import StabilityWarning
from forceimpedance.laws import ForceImpedanceController
from forceimpedance.plants.onedof import ElasticSurface, InnerLoop
from forceimpedance.plants.rcid.params import RCIDParams
from forceimpedance.reports._markdown import g, table
from forceimpedance.sim import Waypoints, simulate_1dof


def real_rates_section(imp: Impedance, six: Impedance) -> list[str]:
    """Section 5's Markdown lines (tables computed, prose fixed).

    Parameters
    ----------
    imp : Impedance
        The paper's one-axis gains [kg, N s/m, N/m] (the 1-dof plant).
    six : Impedance
        The paper's six-axis gains [kg, N s/m, N/m] (the RCID axis model).

    Returns
    -------
    list of str
    """
    return _verdicts(imp) + _rcid_limit(six) + _designed_contact(imp)


def _verdicts(imp: Impedance) -> list[str]:
    """The verdicts of ``fic stability``: the continuous-time and the sampled bound at a few
    stiffnesses and controller rates, the sampled one deciding."""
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
        rows.append([f"{ke:g}", f"{kf:g}", f"{1 / tc:g} Hz", g(cont),
                     "stable" if kf < cont else "unstable", g(samp),
                     "stable" if kf < samp else "**unstable**"])  # fmt: skip
    lines += table(rows, ["Ke (N/m)", "KF (1/s)", "controller", "continuous bound",
                          "continuous", "sampled bound", "sampled (the verdict)"])  # fmt: skip
    return lines


def _rcid_limit(six: Impedance) -> list[str]:
    """The band of stiffness without a stable KF on the RCID axis model at 1 and 2 kHz inner
    loops, and why it is the platform's contact mode meeting the inner loop's Nyquist
    frequency."""
    lo1, hi1 = _rcid_band(six, 1e-3)
    lo2, hi2 = _rcid_band(six, 5e-4)
    m = effective_mass(RCIDParams())
    return [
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
    ]


def _designed_contact(imp: Impedance) -> list[str]:
    """What ``design_contact`` does, its proposals for four ranges on the 1-dof and RCID
    models, and those of the 1-dof plant simulated at the ends of their range (against the
    paper's gains at 1e7 N/m)."""
    lines = [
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
    rows, sims = _designs(imp)
    lines += table(rows, ["plant", "Ke range (N/m)", "KF with the paper's contact dynamics",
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
    lines += table(sims, ["design for (N/m)", "Ke (N/m)", "peak (N)", "mean (N)", "std (N)"])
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


def _designs(imp: Impedance) -> tuple[list[list[str]], list[list[str]]]:
    """The table of ``design_contact``'s proposals (at faster rates where none exists at
    the paper's) and the 1-dof simulations of each 1-dof proposal (peak, mean, std [N])."""
    rows, sims = [], []
    cases = [
        ("1-dof", (1e3, 1e7), LoopModel()),
        ("1-dof", (1e5, 2e7), LoopModel()),
        ("RCID", (1e5, 1e7), LoopModel.for_plant("rcid")),
        ("RCID", (1e5, 2e7), LoopModel.for_plant("rcid")),
    ]
    for plant, (lo, hi), loop in cases:
        d = design_contact(imp, imp, lo, hi, loop, n=13)
        given = "none" if d.given.KF == 0.0 else g(d.given.KF)
        if d.feasible:
            c, note = d, ""
        else:
            bands = ", ".join(f"[{a:.3g}, {b:.3g}]" for a, b in d.infeasible)
            c, note = d.alternative, f"none in {bands} N/m; at {_hz_pair(d.alternative.loop)}: "
        dyn = (
            f"Mf {float(c.contact.M[0]):.4g}, Bf {float(c.contact.B[0]):.4g}, "
            f"Kf {float(c.contact.K[0]):.4g}"
        )
        worst = f"{g(c.design.kf_worst)} at {c.design.ke_worst:.3g}"
        rows.append([plant, f"[{lo:g}, {hi:g}]", given, note + dyn, g(c.design.KF), worst])
        if plant == "1-dof":
            for ke in (max(lo, 1e4), hi):  # 1e3 N/m takes a 60 s run: test_discrete.py
                peak, mean, std = _press(c.contact, c.design.KF, ke)
                sims.append([f"[{lo:g}, {hi:g}]", f"{ke:g}", g(peak), g(mean), g(std)])
    return rows, sims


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


def _hz_pair(loop: LoopModel) -> str:
    return f"{1 / loop.controller_dt:g} Hz / {1 / loop.inner_dt:g} Hz"

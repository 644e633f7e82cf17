"""Section 6 of ``docs/stability.md``: the stiffness-adaptive force loop's frozen-loop gain
margins on the 1-dof and RCID models (from
:func:`forceimpedance.analysis.adaptive.bandwidth_margin`, feed-forwards included) and the
argument for the loop while its estimate moves."""

from __future__ import annotations

from dataclasses import replace

from forceimpedance.analysis.adaptive import bandwidth_margin
from forceimpedance.controllers.gains import paper_impedance
from forceimpedance.laws import AdaptiveForceImpedanceController
from forceimpedance.laws.adaptation import StiffnessAdaptation

KES = (1e3, 1e4, 1e5, 1e6, 2e6, 5e6, 1e7, 2e7)  # N/m, the 1-dof model's rows
KES_RCID = (1e5, 1e6, 2e6, 5e6, 1e7, 2e7, 3e7)  # N/m, the RCID axis model's rows
RATIOS = (0.5, 1.0, 2.0, 10.0, None)  # estimate / truth; None: the prior ke_max


def margin_table(adaptation: StiffnessAdaptation, plant: str = "1dof", inner_dt: float = 1e-3,
                 kes=KES) -> list[list[str]]:  # fmt: skip
    """Bandwidth margins of the frozen adaptive loop
    (:func:`forceimpedance.analysis.adaptive.bandwidth_margin`).

    Paper's gains, 500 Hz controller; one row per stiffness, one column per estimate of
    :data:`RATIOS`.

    Parameters
    ----------
    adaptation : StiffnessAdaptation
        The schedule and feed-forwards.
    plant : {"1dof", "rcid"}
        The 1-dof model (ideal inner loop) or the RCID axis model.
    inner_dt : float
        Inner-loop period [s].
    kes : sequence of float
        Surface stiffnesses [N/m].

    Returns
    -------
    list of list of str
        Rows ``[Ke, margin, ...]`` formatted with 3 significant digits [N/m, -].
    """
    ctrl = AdaptiveForceImpedanceController(2e-3, paper_impedance(1), adaptation=adaptation)
    a = adaptation
    rows = []
    for ke in kes:
        row = [f"{ke:.0e}"]
        for r in RATIOS:
            kh = a.ke_max if r is None else min(max(r * ke, a.ke_min), a.ke_max)
            m = bandwidth_margin(ctrl.params, ke, kh, plant, 2e-3, inner_dt)
            row.append(f"{m:.3g}")
        rows.append(row)
    return rows


def smallest_of(rows: list[list[str]], skip=()) -> tuple[float, str, float | None]:
    """The smallest margin of a :func:`margin_table`, its stiffness and estimate ratio.

    Parameters
    ----------
    rows : list of list of str
        A :func:`margin_table`.
    skip : sequence of float
        Stiffnesses [N/m] left out.

    Returns
    -------
    tuple
        ``(margin [-], Ke as written, ratio or None for the prior)``.
    """
    vals = [(float(m), r[0], i) for r in rows if float(r[0]) not in skip
            for i, m in enumerate(r[1:])]  # fmt: skip
    m, ke, i = min(vals)
    return m, ke, RATIOS[i]


def _table(rows):
    head = ["Ke [N/m]"] + ["Ke_hat = ke_max" if r is None else f"Ke_hat = {r:g} Ke" for r in RATIOS]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return out + ["| " + " | ".join(r) + " |" for r in rows]


def adaptive_section() -> list[str]:
    """The section's Markdown lines (tables computed, prose fixed).

    Returns
    -------
    list of str
    """
    a = StiffnessAdaptation()
    tables = _margin_tables(a)
    return [
        *_frozen_loops(a),
        *_tables_text(a, tables),
        *_reading(tables),
        *_moving_estimate(a),
        *_not_covered(a),
    ]


def _margin_tables(a: StiffnessAdaptation) -> dict[str, list[list[str]]]:
    """Every :func:`margin_table` the section prints or reads, by name: the default schedule
    and its regimes without the surface feed-forward, the relaxation or the lead, on the
    1-dof and the RCID models (the last also with a 2 kHz inner loop)."""
    return {
        "one": margin_table(a, "1dof"),
        "rest": margin_table(replace(a, surface_ff=0.0), "1dof"),
        "still": margin_table(replace(a, surface_ff=0.0, relax=0.0), "1dof"),
        "bare": margin_table(replace(a, surface_ff=0.0, lead=0.0, relax=0.0), "1dof"),
        "rcid": margin_table(a, "rcid", 1e-3, KES_RCID),
        "rcid_rest": margin_table(replace(a, surface_ff=0.0), "rcid", 1e-3, KES_RCID),
        "rcid_still": margin_table(replace(a, surface_ff=0.0, relax=0.0), "rcid", 1e-3, KES_RCID),
        "no_relax": margin_table(replace(a, relax=0.0), "1dof"),
        "fast": margin_table(a, "rcid", 5e-4, (1e7, 2e7, 3e7)),
        "no_lead": margin_table(replace(a, lead=0.0), "1dof"),
        "no_lead_rcid": margin_table(replace(a, lead=0.0), "rcid", 1e-3, KES_RCID),
    }


def _smallest(rows: list[list[str]], skip=()) -> str:
    """The smallest margin of a table as the prose quotes it: ``margin (Ke N/m, where)``."""
    m, ke, ratio = smallest_of(rows, skip)
    where = "the prior" if ratio is None else f"an estimate {ratio:g} x the truth"
    return f"{m:.3g} ({ke} N/m, {where})"


def _frozen_loops(a: StiffnessAdaptation) -> list[str]:
    """The section's heading and the frozen loops: one step of the adaptive law with its
    estimate held, its feed-forward, lead and relaxation, and what the tables give."""
    return [
        "## 6. The stiffness-adaptive force loop (`force_impedance_adaptive`)",
        "",
        "The controller is described in `docs/controllers.md`; the tables below come from "
        "`forceimpedance.reports.adaptive_section` (`forceimpedance.analysis.discrete`).",
        "",
        "**Frozen loops.** With the estimate held at `Ke_hat`, one step of the adaptive law "
        f"is the Fig. 4 law with `KF = lam (1 + Kf/Ke_hat)`, `lam = {a.bandwidth:g} / "
        f"(1 + Ke_hat/{a.slow_from:g})` 1/s, and `Bf = 1.2e4 max(1, sqrt(Ke_hat/"
        f"{a.damping_from:g}))` N s/m (checked to 1e-9 in `tests/test_adaptive.py`), plus the "
        "surface feed-forward: the active push integrator moves by the change of the "
        "surface estimate `x - fe/Ke_hat` when that estimate comes toward the tool by more "
        "than the dead band (one side only, so the law is piecewise affine: the tables give "
        "the regime with the feed-forward applied, the regime without it, at rest in "
        "contact, where the surface's estimated motion stays in the dead band, and the "
        "first 0.2 s of a contact, before the feed-forward and the lead ramp in), the "
        f"lead: the integrators integrate `fd - fe - {a.lead:g} d(fe - fd)/dt`, the rates "
        f"low-passed over {a.tau_lead:g} s (two more states of the law in the maps, the "
        "filtered force rate and the last force sample; the limit's rate is zero, fd "
        "being held), and the admittance's relaxation: while an integrator is active, `xD` "
        f"moves toward `-fd/Kf` at {a.relax:g} 1/s and the integrator takes the difference, "
        "in the direction of the force error only (another switch of the piecewise-affine "
        "law: the tables have it acting, and clamped where said). In the "
        "coordinates `w = u - x_s,prev` that is a direct "
        "feedthrough of `x - fe/Ke_hat` into the integrator's output, and on an elastic "
        "surface `x - fe/Ke_hat = (1 - Ke/Ke_hat) (x - xe)`: zero when the estimate is right "
        "(the loop is then the Fig. 4 loop, a pure feed-forward of the surface's motion), a "
        "positive position feedback of weight `1 - Ke/Ke_hat` otherwise. With the estimate's "
        "error the continuous equal-dynamics loop becomes `Md s^3 + Bd s^2 + (Kd Ke/Ke_hat + "
        "Ke) s + KF Ke`, with `KF = lam (1 + Kd/Ke_hat)`; Routh gives `lam < Bd/Md` whatever "
        "`Ke` and `Ke_hat`, and quasi-statically the force error decays at `lam` on every "
        "surface and for every estimate; but with `Ke_hat >> Ke` the weight nears 1, the "
        "reference follows the tool and the tool's position has a nearly neutral mode (the "
        "reason for the feed-forward's guards, `docs/controllers.md`). "
        "`forceimpedance.analysis.adaptive` reads the frozen law "
        "(feed-forward included) off the kernel and closes it around the sampled 1-dof and "
        "RCID models; the tables give the largest factor on `lam` that keeps it stable (the "
        "gain margin of the schedule; 0: unstable for every gain) on a surface `Ke`, for "
        "estimates from half to ten times the truth and at the prior "
        f"`ke_max = {a.ke_max:g} N/m` (where the feed-forward is off), 500 Hz controller:",
        "",
    ]


def _tables_text(a: StiffnessAdaptation, t: dict[str, list[list[str]]]) -> list[str]:
    """The margin tables, each with its caption: the 1-dof model's regimes, then the RCID
    axis model's."""
    return [
        "The default schedule, 1-dof model (ideal inner loop at 1 kHz, the benchmark suite's "
        "plant):",
        "",
        *_table(t["one"]),
        "",
        "The same without the surface feed-forward (`surface_ff = 0`, the lead and the "
        "relaxation on: the surface's estimated motion inside the dead band, as after a "
        "landing and at rest in contact):",
        "",
        *_table(t["rest"]),
        "",
        "The same with the relaxation clamped too (`relax = 0`: at rest in contact the "
        "admittance sits at its static value and the relaxation's step changes sign with "
        "the noise, so this regime and the one above alternate):",
        "",
        *_table(t["still"]),
        "",
        "And without any of the three (`surface_ff = 0`, `lead = 0`, `relax = 0`: the start "
        f"of a contact; the lead ramps in over its first {a.ff_after:g} s, the other two "
        f"over the next {a.ff_after:g} s; the columns reproduce `kf_max_discrete / KF`, "
        f"tested). During the landing the law runs at `land_gain` = {a.land_gain:g} of the "
        "scheduled gain, back to it while the other two ramp in: its margins there are this "
        f"table's and, the lead fully in, the one above, divided by {a.land_gain:g}:",
        "",
        *_table(t["bare"]),
        "",
        "The default schedule, RCID axis model (1 kHz inner loop):",
        "",
        *_table(t["rcid"]),
        "",
        "The RCID axis model without the surface feed-forward (the relaxation acting):",
        "",
        *_table(t["rcid_rest"]),
        "",
        "And with the relaxation clamped too:",
        "",
        *_table(t["rcid_still"]),
        "",
        "And with a 2 kHz inner loop:",
        "",
        *_table(t["fast"]),
        "",
    ]


def _reading(t: dict[str, list[list[str]]]) -> list[str]:
    """The reading of the tables: the smallest margins of each regime on both models, and
    those without the lead or the relaxation."""
    soft = [float(m) for r in t["one"][:2] for m in r[1:4]]  # 1e3, 1e4 N/m; within a factor 2
    no_relax = smallest_of(t["no_relax"], (2e7,))
    no_lead = smallest_of(t["no_lead"], (2e7,))
    no_lead_rcid = smallest_of(t["no_lead_rcid"], (2e7,))
    at_2e7 = min(float(m) for m in t["fast"][1][1:])
    one, rest, still, bare = t["one"], t["rest"], t["still"], t["bare"]
    rcid, rcid_rest, rcid_still = t["rcid"], t["rcid_rest"], t["rcid_still"]
    return [
        "Read: on the 1-dof model the feed-forward makes the margin nearly uniform, "
        f"{min(soft):.2g}..{max(soft):.2g} at the soft end (1e3, 1e4 N/m) for any estimate "
        f"within a factor 2, the smallest {_smallest(one, (2e7,))} within the goal's "
        f"1e3..1e7 N/m (without the lead {no_lead[0]:.3g}, without the relaxation "
        f"{no_relax[0]:.3g}); without the feed-forward the smallest is "
        f"{_smallest(rest, (2e7,))} with the relaxation and {_smallest(still, (2e7,))} "
        "without: a twofold underestimate of a soft surface, where the estimate is biased "
        "the other way (+7 % at 1e3 N/m on the suite; without the lead "
        f"{_smallest(bare, (2e7,))}). On the RCID model the "
        "smallest outside the band [1.33e7, 2.15e7] N/m of section 5 is "
        f"{_smallest(rcid, (2e7,))} (without the lead {no_lead_rcid[0]:.3g}), without the "
        f"feed-forward {_smallest(rcid_rest, (2e7,))} (the relaxation's cost: "
        f"{_smallest(rcid_still, (2e7,))} with it clamped); "
        "in the band it is 0 for every estimate and every bandwidth: no schedule holds "
        "the cap at 2e7 N/m with the RCID's 1 kHz inner loop, and with a 2 kHz inner loop "
        f"the frozen loop there has a margin of at least {at_2e7:.3g}.",
        "",
    ]


def _moving_estimate(a: StiffnessAdaptation) -> list[str]:
    """While the estimate moves: the conservative argument (a slowly varying downward drift,
    fast upward moves that only add margin)."""
    return [
        "**While the estimate moves: a conservative argument, not a proof.** Write the closed "
        "loop in contact as `z[k+1] = A(theta_k) z[k]`, `theta = log Ke_hat`, with "
        "`A(theta)` the frozen matrices above, each Schur stable with margin on the set "
        "`Theta = [log(Ke/2), log ke_max]` the biased estimate stays in. Two facts bound how "
        "the estimate moves:",
        "",
        "1. downward (the direction that raises KF) it moves at most a fraction "
        "`1 - exp(-T/tau)` of its log-distance per period, `tau` = "
        f"{1e3 * a.tau_down:g} ms with the integrators at rest and "
        f"{1e3 * a.tau_down / 0.3:.0f} ms with one active: "
        "`|theta[k+1] - theta[k]| <= 0.04 |log(r) - theta|`, a slowly varying parameter. "
        "For a family that is uniformly exponentially stable, `||A(theta)^n|| <= c rho^n`, "
        "the time-varying system is exponentially stable when "
        "`sup ||A(theta[k+1]) - A(theta[k])||` is small enough against `(1 - rho)` and `c` "
        "(the slowly varying systems theorem, e.g. Desoer 1969 in continuous time; Rugh, "
        "*Linear System Theory*, in discrete time); the downward drift is of that kind;",
        f"2. upward moves are fast ({1e3 * a.tau_up:g} ms), but each lowers the integrator's "
        "gain and raises the damping, moving the loop deeper into the table's stable region, "
        "and they stop once `Ke_hat` meets the evidence; between them the slow downward "
        "drift of 1. applies. A jump to the prior only happens out of contact, where no loop "
        "closes through the surface.",
        "",
    ]


def _not_covered(a: StiffnessAdaptation) -> list[str]:
    """What the argument does not cover, and the property tests and counterexamples that
    stand in for it."""
    return [
        "What the argument does not cover, and where the tests stand in: the constants `c`, "
        '`rho` were not computed, so "small enough" is not shown for these rates; the '
        "switching between the clamped and the active integrator (section 4), between the "
        "relaxation acting and clamped (at rest in contact the two alternate, about half the "
        "steps each, with the noise) and contact loss make the loop piecewise: each regime's "
        "frozen loop is stable, which does not prove the switched loop is; the margins scale "
        f"`lam` only (the relaxation's rate stays at {a.relax:g} 1/s); the estimate's "
        "evidence itself depends on the state. "
        "The property tests of `tests/test_adaptive.py` (hypothesis; a few examples in the "
        "default profile, 50 each under `HYPOTHESIS_PROFILE=thorough`) simulate random "
        "stiffness 1e3..1e7 N/m, stiffness steps of up to 10x (the cap again 0.4 s after the "
        "step) and geometric ramps up to a factor 2 per second, contact loss at an edge and "
        "re-contact with a part of another stiffness, and a reference pressing in at 2..10 "
        "mm/s: every command is finite, and the force stays under 1.05 fd + 1 N after 0.2 s "
        "of contact. The one counterexample the thorough profile found was a landing's "
        "(re-contact at 10 mm/s on 4.2e5 N/m after a 1e3 N/m part: the impact bounced the "
        "tool nearly off and the second rise peaked at 54.2 N 0.21 s after contact, over "
        "53.5 N); at the landing gain `land_gain` it peaks at 50.7 N "
        "(`test_recontact_after_a_bounce`). A second one, found since, is not fixed (a "
        "strict xfail, `test_stiffening_ramp_through_the_cap_counterexample`): a part "
        "stiffening at 2x per second from 5.6e3 to 5.6e4 N/m under a held reference; the "
        "estimate, left behind while the force rose without motion, then jumps to 11x the "
        "truth as the ramp's force change is read against the regulated tool's small "
        "motion, and the slowed loop lets the ramp carry the force to 54.8 N. From force "
        "and position alone a part that stiffens cannot be told from a surface that comes "
        "toward the tool (`fe = Ke (x - xe)`): letting a force that rises without the "
        "tool's motion raise the estimate (tried: the residual `hf - Ke_hat hx` over a "
        "0.25 s high-pass, before the cap) holds this ramp at 51.3 N but takes a hump's "
        "estimate to the prior, the surface feed-forward off: the 1-dof hump then peaks at "
        "137 N, case 1's on the RCID at 135 N.",
        "",
    ]

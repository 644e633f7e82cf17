"""Section 6 of ``docs/stability.md``: the stiffness-adaptive force loop's frozen-loop gain
margins on the 1-dof models (ideal and first-order inner loop) and the RCID axis model
(from :func:`forceimpedance.analysis.adaptive.bandwidth_margin`, feed-forwards included),
the growth of the loop while its schedule sweeps
(:func:`forceimpedance.analysis.adaptive.variation_growth`), and the argument they make."""

from __future__ import annotations

from forceimpedance.analysis.adaptive import bandwidth_margin, variation_growth
from forceimpedance.controllers.gains import paper_impedance
from forceimpedance.laws import AdaptiveForceImpedanceController
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.laws.adaptive import LOG_STEP_MAX, N_SE
from forceimpedance.plants.onedof.inner_loop import InnerLoop

KES = (1e3, 1e4, 1e5, 1e6, 2e6, 5e6, 1e7, 2e7)  # N/m, the 1-dof models' rows
KES_RCID = (1e5, 1e6, 2e6, 5e6, 1e7, 2e7)  # N/m, the RCID axis model's rows
RATIOS = (0.4, 0.8, 1.0, 2.0, 10.0, None)  # gain's stiffness / truth; None: the prior
FIRST_ORDER = InnerLoop("first_order", 400.0)


def margin_table(adaptation: StiffnessAdaptation, plant: str = "1dof", inner_dt: float = 1e-3,
                 kes=KES, inner_loop: InnerLoop | None = None,
                 kappa: float = 1.0) -> list[list[str]]:  # fmt: skip
    """Bandwidth margins of the frozen adaptive loop
    (:func:`forceimpedance.analysis.adaptive.bandwidth_margin`).

    Paper's gains, 500 Hz controller; one row per stiffness, one column per gain's
    stiffness of :data:`RATIOS`, the compliance estimate at the truth (the damping's and
    the surface feed-forward's).

    Parameters
    ----------
    adaptation : StiffnessAdaptation
        The schedule and feed-forwards.
    plant : {"1dof", "rcid"}
        The 1-dof model or the RCID axis model.
    inner_dt : float
        Inner-loop period [s].
    kes : sequence of float
        Surface stiffnesses [N/m].
    inner_loop : InnerLoop, optional
        The 1-dof model's inner loop (default: ideal).
    kappa : float
        Weight [-] of the surface feed-forward and the lead (1: the estimate known, 0: not).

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
            m = bandwidth_margin(ctrl.params, ke, kh, plant, 2e-3, inner_dt,
                                 inner_loop=inner_loop, c_hat=1.0 / ke, kappa=kappa)  # fmt: skip
            row.append(f"{m:.3g}")
        rows.append(row)
    return rows


def sweep_table(adaptation: StiffnessAdaptation, kes=KES[:-1],
                inner_loop: InnerLoop | None = FIRST_ORDER) -> list[list[str]]:  # fmt: skip
    """The loop's growth per period while its gain's stiffness sweeps between any two
    points of 0.8 times the truth .. the prior, at ``LOG_STEP_MAX`` and three times it
    (:func:`forceimpedance.analysis.adaptive.variation_growth`), beside the frozen loops'
    slowest mode (the limit of slow sweeps).

    Parameters
    ----------
    adaptation : StiffnessAdaptation
        The schedule and feed-forwards.
    kes : sequence of float
        Surface stiffnesses [N/m].
    inner_loop : InnerLoop, optional
        The 1-dof model's inner loop.

    Returns
    -------
    list of list of str
        Rows ``[Ke, slow, at LOG_STEP_MAX, at 3 LOG_STEP_MAX]`` as ``1 - growth`` with 3
        significant digits [N/m, -] (positive: the loop shrinks every period).
    """
    ctrl = AdaptiveForceImpedanceController(2e-3, paper_impedance(1), adaptation=adaptation)
    rows = []
    for ke in kes:
        hi = adaptation.ke_max / ke
        g = variation_growth(ctrl.params, ke, (0.8, hi), (1e-6, LOG_STEP_MAX, 3 * LOG_STEP_MAX),
                             "1dof", inner_loop=inner_loop, n_grid=17)  # fmt: skip
        rows.append([f"{ke:.0e}", *(f"{1.0 - x:.3g}" for x in g)])
    return rows


def _smallest(rows: list[list[str]], skip=(), low: float = 0.8) -> str:
    """The smallest margin of a :func:`margin_table` over the columns from ``low`` times
    the truth up (the prior included), with where it is."""
    vals = [(float(m), r[0], i) for r in rows if float(r[0]) not in skip
            for i, m in enumerate(r[1:]) if RATIOS[i] is None or RATIOS[i] >= low]  # fmt: skip
    m, ke, i = min(vals)
    ratio = RATIOS[i]
    where = "the prior" if ratio is None else f"a gain's stiffness {ratio:g} x the truth"
    return f"{m:.3g} ({ke} N/m, {where})"


def _table(rows):
    head = ["Ke [N/m]"] + ["Ke_s = ke_max" if r is None else f"Ke_s = {r:g} Ke" for r in RATIOS]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return out + ["| " + " | ".join(r) + " |" for r in rows]


def adaptive_section() -> list[str]:
    """The section's Markdown lines (tables computed, prose fixed).

    Returns
    -------
    list of str
    """
    a = StiffnessAdaptation()
    t = {
        "ideal": margin_table(a, "1dof"),
        "first": margin_table(a, "1dof", inner_loop=FIRST_ORDER),
        "first_unknown": margin_table(a, "1dof", inner_loop=FIRST_ORDER, kappa=0.0),
        "rcid": margin_table(a, "rcid", 1e-3, KES_RCID),
        "fast": margin_table(a, "rcid", 5e-4, (1e7, 2e7)),
    }
    sweeps = sweep_table(a)
    slowest = min(float(r[1]) for r in sweeps)
    moving = min(min(float(x) for x in r[2:]) for r in sweeps)
    return [
        "## 6. The stiffness-adaptive force loop (`force_impedance_adaptive`)",
        "",
        "The law (docs/controllers.md) schedules its integrator gain at the upper confidence "
        "bound `Ke_s = 1 / (c - 2 se)` of its compliance estimate `c` (standard error `se`) and "
        "its contact damping at the lower one: `KF = lam (1 + Kf/Ke_s)`, `lam = "
        f"{a.bandwidth:g} / (1 + Ke_s/{a.slow_from:g})` 1/s, `Bf = 1.2e4 max(1, sqrt(Ke_d/"
        f"{a.damping_from:g}))` N s/m. Frozen (the estimate held, "
        "`forceimpedance.laws.adaptive.FROZEN`), a step of the law is affine in its states "
        "and inputs; `forceimpedance.analysis.adaptive` reads the maps off the kernel (the "
        "surface feed-forward, the lead through the high-pass filter's state and the "
        "reference's feed-forward included) and closes them around the 1-dof model or the "
        "RCID axis model. Without the feed-forward and the lead it is the Fig. 4 law with "
        "the scheduled gains (checked to 1e-9, and its margins against `kf_max_discrete`, "
        "in `tests/test_adaptive.py`). The tables give the largest factor on `lam` that keeps "
        "the frozen loop stable (0: unstable for any force-loop gain), the compliance "
        "estimate at the truth and the gain's stiffness from 0.4 times the truth to the "
        f"prior `ke_max = {a.ke_max:g} N/m`, the paper's gains, 500 Hz controller, 1 kHz "
        "inner loop.",
        "",
        "1-dof model, ideal inner loop (the benchmark suite's), the estimate known (surface "
        "feed-forward and lead acting):",
        "",
        *_table(t["ideal"]),
        "",
        "1-dof model, first-order inner loop at 400 rad/s (the tool of issue 24), known:",
        "",
        *_table(t["first"]),
        "",
        "The same, the estimate not yet known (no surface feed-forward, no lead):",
        "",
        *_table(t["first_unknown"]),
        "",
        "RCID axis model (1 kHz inner loop), known:",
        "",
        *_table(t["rcid"]),
        "",
        "RCID axis model with a 2 kHz inner loop:",
        "",
        *_table(t["fast"]),
        "",
        "**Reading.** Over 1e3..1e7 N/m and gain's stiffnesses from 0.8 times the truth up, "
        f"the smallest margin is {_smallest(t['ideal'], (2e7,))} on the ideal inner loop and "
        f"{_smallest(t['first'], (2e7,))} on the first-order one "
        f"({_smallest(t['first_unknown'], (2e7,))} with the estimate not known); at 0.4 "
        f"times the truth {_smallest(t['first'], (2e7,), 0.4)}. On the RCID "
        f"it is {_smallest(t['rcid'], (2e7,))} below 2e7 N/m (at 0.4 times the truth "
        f"{_smallest(t['rcid'], (2e7,), 0.4)}); at 2e7 N/m no gain is stable "
        "with the 1 kHz inner loop (section 5), with a 2 kHz one the margin is at least "
        f"{min(float(m) for r in t['fast'] for m in r[1:]):.3g}. The schedule's damping "
        f"(`damping_from` {a.damping_from:g} N/m) is what keeps the stiff end stable on the "
        "first-order inner loop: with the damping from 1e6 N/m (the previous law's) the "
        "frozen loop there has no stable gain at 1e7 N/m.",
        "",
        "**While the estimate moves.** The schedule's stiffness moves at most "
        f"`LOG_STEP_MAX` = {LOG_STEP_MAX:g} in log per period (a factor "
        f"{2.718281828 ** LOG_STEP_MAX:.3g}). The loop with its gain's stiffness swept up and "
        "down (a triangle wave in log) between every two points of a grid over 0.8 times "
        "the truth .. the prior, first-order inner loop: the product of the frozen loops "
        "over one wave has a spectral radius whose per-period root is the growth. "
        "`1 - growth` per period (positive: shrinking), slow sweeps (the frozen loops' "
        "slowest mode), at `LOG_STEP_MAX` and at three times it:",
        "",
        "| Ke [N/m] | slow | LOG_STEP_MAX | 3 LOG_STEP_MAX |",
        "|---|---|---|---|",
        *["| " + " | ".join(r) + " |" for r in sweeps],
        "",
        f"Every sweep shrinks (smallest `1 - growth` {moving:.3g} while moving, {slowest:.3g} "
        "for slow sweeps: the slowest frozen mode, the prior's schedule on 1e3 N/m, sets it) "
        "and none grows faster than the frozen loops: no destabilizing variation of the "
        "schedule was found up to three times the rate the law allows "
        "(`tests/test_adaptive.py::test_the_loop_decays_while_its_schedule_moves`; the same "
        "search finds the growth of the RCID at 2e7 N/m, where every frozen loop is "
        "unstable). This is a necessary condition searched over a family of variations, "
        "not a proof for every variation: a common quadratic Lyapunov function over the "
        "range was not found (the Lyapunov matrices of the frozen loops are dominated by "
        "the slow integrator mode at the prior, and the rate bound they give, about 1e-9 in "
        "log per period, says nothing).",
        "",
        "**The range it assumes, and what enforces it.** The margins are read from 0.8 times "
        "the truth up; the law's gain's stiffness is the upper confidence bound "
        f"(`{N_SE:g}` standard errors) of a fit whose regressor is the force, so that noise "
        "and a surface moving under the held tool bias it stiffer, projected onto "
        f"[{a.ke_min:g}, {a.ke_max:g}] N/m. Closed-loop data does read softer: on the RCID's "
        "hump (case 1, 2e6 N/m) the gain's stiffness falls to 0.43 times the truth while the "
        "integrator holds the force (`test_rcid_hump_keeps_the_stiffness_estimate`); the "
        "column at 0.4 shows the RCID's loops keep a margin of 2 or more there. What no "
        "estimator can see: a surface receding while the tool presses in reads softer than "
        "it is, without a bound from force and position alone.",
        "",
    ]

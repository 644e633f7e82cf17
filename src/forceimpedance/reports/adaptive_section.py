"""Section 6 of ``docs/stability.md``: the stiffness-adaptive force loop's frozen-loop gain
margins (from :func:`forceimpedance.analysis.discrete.kf_max_discrete`) and the argument for
the loop while its estimate moves."""

from __future__ import annotations

from forceimpedance.analysis.discrete import kf_max_discrete
from forceimpedance.controllers.gains import Impedance, StiffnessAdaptation, paper_impedance
from forceimpedance.plants.onedof import InnerLoop

KES = (1e3, 1e4, 1e5, 1e6, 2e6, 5e6, 1e7, 2e7)  # N/m
RATIOS = (0.5, 1.0, 2.0, 10.0, None)  # estimate / truth; None: the prior ke_max


def margin_table(inner: InnerLoop, delay: bool) -> list[list[str]]:
    """Gain margins ``kf_max_discrete(Ke) / KF(Ke_hat)`` of the frozen adaptive loop.

    Paper's gains, the default :class:`StiffnessAdaptation`, 500 Hz controller, 1 kHz inner
    loop; one row per stiffness of :data:`KES`, one column per estimate of :data:`RATIOS`.

    Parameters
    ----------
    inner : InnerLoop
        Model of the inner acceleration loop.
    delay : bool
        One inner period of computation delay.

    Returns
    -------
    list of list of str
        Rows ``[Ke, margin, ...]`` formatted with 3 significant digits [N/m, -].
    """
    imp = paper_impedance(1)
    a = StiffnessAdaptation()
    kf, bf = float(imp.K[0]), float(imp.B[0])
    rows = []
    for ke in KES:
        row = [f"{ke:.0e}"]
        for r in RATIOS:
            kh = a.ke_max if r is None else min(max(r * ke, a.ke_min), a.ke_max)
            contact = Impedance(float(imp.M[0]), a.damping(kh, bf), kf)
            kmax = kf_max_discrete(imp, contact, ke, 2e-3, 1e-3, inner, delay)
            row.append(f"{kmax / a.kf(kh, kf):.3g}")
        rows.append(row)
    return rows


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
    lines = [
        "## 6. The stiffness-adaptive force loop (`force_impedance_adaptive`)",
        "",
        "The controller is described in `docs/controllers.md`; the tables below come from "
        "`forceimpedance.reports.adaptive_section` (`forceimpedance.analysis.discrete`).",
        "",
        "**Frozen loops.** With the estimate held at `Ke_hat`, one step of the adaptive law "
        f"is the Fig. 4 law with `KF = lam (1 + Kf/Ke_hat)`, `lam = {a.bandwidth:g} / "
        f"(1 + Ke_hat/{a.slow_from:g})` 1/s, and `Bf = 1.2e4 max(1, sqrt(Ke_hat/"
        f"{a.damping_from:g}))` N s/m (checked to 1e-9 in `tests/test_adaptive.py`), so the "
        "sampled loop of section 2 applies as it is. The gain margin `kf_max_discrete(Ke) / "
        "KF(Ke_hat)` of the frozen loop on a surface of stiffness `Ke` (paper's gains "
        "otherwise, 500 Hz controller, 1 kHz inner loop), for estimates from half to ten "
        f"times the truth and at the prior `ke_max = {a.ke_max:g} N/m`:",
        "",
        "Ideal inner loop, no computation delay (the 1-dof plant of the benchmark suite):",
        "",
        *_table(margin_table(InnerLoop("ideal"), False)),
        "",
        "Second-order inner loop at 400 rad/s with one inner period of delay (0: the frozen "
        "loop is unstable for every KF > 0, i.e. its contact impedance is):",
        "",
        *_table(margin_table(InnerLoop("second_order", 400.0), True)),
        "",
        "Read: on the suite's plant every frozen loop with an estimate at or above the truth "
        "has a gain margin of at least 2.2, growing with the estimate (an overestimate lowers "
        "KF and raises the damping), and even a twofold underestimate is stable (margin >= "
        "1.12). The schedule is therefore designed for an estimate biased upward "
        "(`docs/controllers.md`: faster up than down, back to the prior at contact loss). "
        "With the second-order 400 rad/s model the schedule is stable only up to about 1e6 "
        'N/m: that model is pessimistic for the RCID (section 2, "The RCID is not a '
        "`Gaa(s)` loop\"), but it also says the schedule was not checked on the RCID's loop, "
        "where the adaptive controller loses the 2e7 N/m case (`docs/controllers.md`).",
        "",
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
        "What the argument does not cover, and where the tests stand in: the constants `c`, "
        '`rho` were not computed, so "small enough" is not shown for these rates; the '
        "switching between the clamped and the active integrator (section 4) and contact "
        "loss make the loop piecewise; the estimate's evidence itself depends on the state. "
        "The property tests of `tests/test_adaptive.py` (hypothesis; a few examples in the "
        "default profile, 50 each under `HYPOTHESIS_PROFILE=thorough`) simulate random "
        "stiffness 1e3..1e7 N/m, stiffness steps of up to 10x (the cap again 0.4 s after the "
        "step) and geometric ramps up to a factor 2 per second, contact loss at an edge and "
        "re-contact with a part of another stiffness, and a reference pressing in at 2..10 "
        "mm/s: the force never exceeds 1.05 fd + 1 N after 0.2 s of contact and every "
        "command is finite.",
        "",
    ]
    return lines

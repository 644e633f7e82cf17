"""``fic design --controller force_impedance_adaptive`` (issue 25, item 5): the largest
force-loop bandwidth of the adaptive law whose frozen-estimate loops (estimate from 0.8 x the
truth up, and the prior) are stable over the range, over the gain margin; the margins at
the proposal, a real boundary at 1.2 x, other rates, --json, and the options it refuses."""

import json
import re

import numpy as np
import pytest

from forceimpedance import paper_impedance
from forceimpedance.analysis.adaptive import (
    DESIGN_RATIOS,
    bandwidth_margin,
    closed_loop,
    design_bandwidth,
)
from forceimpedance.cli import main
from forceimpedance.laws import AdaptiveForceImpedanceController
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.plants.onedof.inner_loop import InnerLoop

ADAPTIVE = ["design", "--controller", "force_impedance_adaptive"]
# (command options, range [N/m], controller and inner periods [s], inner loop, gain margin)
CASES = {
    "paper rates": (["--ke-min", "1e5", "--ke-max", "1e7", "--points", "3"], (1e5, 1e7),
                    2e-3, 1e-3, None, 2.0),
    "1 kHz first order": (["--ke-min", "1e4", "--ke-max", "1e6", "--points", "3",
                           "--controller-rate", "1000", "--inner-rate", "2000",
                           "--inner-loop", "first_order", "--gain-margin", "3"], (1e4, 1e6),
                          1e-3, 5e-4, InnerLoop("first_order", 400.0), 3.0),
}  # fmt: skip


@pytest.fixture(scope="module")
def designs():
    """The command's JSON for each case."""
    import contextlib
    import io

    out = {}
    for name, (argv, *_) in CASES.items():
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            status = main([*ADAPTIVE, *argv, "--json"])
        out[name] = (status, json.loads(buf.getvalue()))
    return out


def _loops(d, bandwidth, tc, ti, inner, margins=True):
    """Every frozen loop of the verdict with the law built at ``bandwidth`` [1/s]: (margin
    by bandwidth_margin, or None without ``margins``; spectral radius by closed_loop), the
    estimate's range the design's."""
    a = StiffnessAdaptation(bandwidth=bandwidth, ke_min=d["ke_min"], ke_max=d["ke_max"])
    ctrl = AdaptiveForceImpedanceController(tc, paper_impedance(1), adaptation=a)
    out = []
    for ke in np.geomspace(d["ke_min"], d["ke_max"], len(d["rows"]) // 2):
        for kappa in (1.0, 0.0):
            for r in DESIGN_RATIOS:
                kh = a.ke_max if r is None else min(max(r * ke, a.ke_min), a.ke_max)
                kw = dict(controller_dt=tc, inner_dt=ti, inner_loop=inner, c_hat=1.0 / ke,
                          kappa=kappa)  # fmt: skip
                m = bandwidth_margin(ctrl.params, ke, kh, **kw) if margins else None
                rho = np.max(np.abs(np.linalg.eigvals(closed_loop(ctrl.params, ke, kh, **kw))))
                out.append((m, float(rho)))
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_the_proposal_has_the_margin_and_the_boundary_is_real(designs, name):
    """At the proposed bandwidth every frozen loop has a bandwidth margin >= the gain
    margin (bisected to 1e-3: measured 1.9991 and 2.9987 at the worst loop, 4.4e-4 below,
    so 3e-3 below is allowed) and a spectral radius < 1; at 1.2 x the margin-free
    bandwidth some loop is unstable, at 0.97 x none is (the boundary is where the design
    puts it)."""
    _, _, tc, ti, inner, gm = CASES[name]
    status, d = designs[name]
    assert status == 0 and d["exit_status"] == 0 and d["stable"] is True
    assert d["bandwidth"] == pytest.approx(d["bandwidth_max"] / gm, rel=1e-12)
    at = _loops(d, d["bandwidth"], tc, ti, inner)
    assert min(m for m, _ in at) >= gm * (1.0 - 3e-3)
    assert max(rho for _, rho in at) < 1.0
    beyond = _loops(d, 1.2 * d["bandwidth_max"], tc, ti, inner, margins=False)
    assert max(rho for _, rho in beyond) >= 1.0
    below = _loops(d, 0.97 * d["bandwidth_max"], tc, ti, inner, margins=False)
    assert max(rho for _, rho in below) < 1.0


def test_the_command_is_the_analysis(designs):
    """The JSON is design_bandwidth's, with the estimate's range set from the range."""
    _, (lo, hi), tc, ti, inner, gm = CASES["1 kHz first order"]
    d = designs["1 kHz first order"][1]
    # --points 3 is raised to the default grid (4 per decade, at least 5): 9 over 2 decades
    direct = design_bandwidth(paper_impedance(1), None, lo, hi, "1dof", tc, ti, None, inner,
                              gm, 9).as_dict()  # fmt: skip
    assert {k: d[k] for k in direct} == direct
    assert d["adaptation"]["ke_min"] == lo and d["adaptation"]["ke_max"] == hi
    assert d["analysis"] == "frozen_estimate" and "not a proof" in d["note"]
    assert d["loop"]["controller_dt"] == tc and d["loop"]["inner_loop"] == "first_order"


def test_text_output(capsys):
    assert main([*ADAPTIVE, *CASES["paper rates"][0]]) == 0
    text = capsys.readouterr().out
    assert "proposed bandwidth = " in text and "divided by the gain margin 2" in text
    assert "estimate range ke_min = 1e+05 N/m, ke_max = 1e+07 N/m (the prior)" in text
    assert "verdict at the proposed bandwidth: stable" in text
    assert "frozen-estimate analysis" in text and "not a proof" in text
    assert "StiffnessAdaptation(bandwidth=" in text


def test_no_stable_bandwidth_is_exit_3(capsys):
    """A 50 Hz controller on 1e6..1e7 N/m: the frozen loops are unstable for any gain."""
    argv = [*ADAPTIVE, "--ke-min", "1e6", "--ke-max", "1e7", "--points", "2",
            "--controller-rate", "50"]  # fmt: skip
    assert main(argv) == 3
    text = capsys.readouterr().out
    assert re.search(r"no bandwidth is stable: the frozen loop at Ke = \S+ N/m", text), text
    assert "not a proof" in text and "fic design without --controller sizes" in text
    assert main([*argv, "--Md", "200"]) == 3  # dynamics given: no hint to size them
    assert "sizes free-space dynamics" not in capsys.readouterr().out


@pytest.mark.parametrize("extra, shown", [
    (["--kf-only"], "--kf-only does not apply"),
    (["--ke-margin", "1.5"], "--ke-margin 1.5 does not apply"),
    (["--max-force", "30"], "--max-force 30.0 does not apply"),
    (["--fd", "5"], "--fd 5.0 does not apply"),
    (["--out", "maps"], "--out maps does not apply"),
    (["--delay"], "--delay does not apply"),
    (["--ke-min", "1e6", "--ke-max", "1e6"], "--ke-max (1e+06) must be > --ke-min (1e+06)"),
])  # fmt: skip
def test_options_that_do_not_apply_are_refused(extra, shown, capsys):
    assert main([*ADAPTIVE, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fic: error: ") and shown in err[0], err

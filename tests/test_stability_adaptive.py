"""``fic stability --controller force_impedance_adaptive``: the adaptive law's frozen-estimate
margins at the user's rates and inner loop (docs/stability.md section 6), its verdict and exit
status, ``--json``, and bad input."""

import json

import numpy as np
import pytest

from forceimpedance import paper_impedance
from forceimpedance.analysis.adaptive import bandwidth_margin, closed_loop
from forceimpedance.cli import main
from forceimpedance.laws import AdaptiveForceImpedanceController
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.reports.adaptive_section import RATIOS

ADAPTIVE = ["stability", "--controller", "force_impedance_adaptive"]


def _json(capsys, args, status=0):
    assert main([*ADAPTIVE, *args, "--json"]) == status
    return json.loads(capsys.readouterr().out)


def _direct(Ke, plant, controller_dt, inner_dt, inner_loop=None):
    """The analysis called directly: margins and spectral radii, known then not known."""
    a = StiffnessAdaptation()
    ctrl = AdaptiveForceImpedanceController(controller_dt, paper_impedance(1), adaptation=a)
    out = []
    for kappa in (1.0, 0.0):
        for r in RATIOS:
            kh = a.ke_max if r is None else min(max(r * Ke, a.ke_min), a.ke_max)
            kw = dict(plant=plant, controller_dt=controller_dt, inner_dt=inner_dt,
                      inner_loop=inner_loop, c_hat=1.0 / Ke, kappa=kappa)  # fmt: skip
            rho = np.max(np.abs(np.linalg.eigvals(closed_loop(ctrl.params, Ke, kh, **kw))))
            out.append((bandwidth_margin(ctrl.params, Ke, kh, **kw), float(rho)))
    return out


def _numbers(d):
    return [(p["margin"], p["spectral_radius"]) for row in d["rows"] for p in row["points"]]


@pytest.mark.parametrize(
    "args, Ke, plant, tc, ti, inner",
    [
        ([], 2e6, "1dof", 2e-3, 1e-3, None),  # the paper's rates
        (["--Ke", "1e6", "--controller-rate", "1000", "--inner-rate", "2000", "--inner-loop",
          "first_order"], 1e6, "1dof", 1e-3, 5e-4, InnerLoop("first_order", 400.0)),
        (["--plant", "rcid", "--Ke", "1e7"], 1e7, "rcid", 2e-3, 1e-3, None),
    ],
)  # fmt: skip
def test_the_numbers_are_the_analysis(capsys, args, Ke, plant, tc, ti, inner):
    d = _json(capsys, args)
    assert [row["Ke"] for row in d["rows"]] == [Ke, Ke]
    assert [row["known"] for row in d["rows"]] == [True, False]
    assert d["loop"]["controller_dt"] == pytest.approx(tc)
    assert _numbers(d) == _direct(Ke, plant, tc, ti, inner)


def test_the_default_matches_the_page_and_is_stable(capsys):
    d = _json(capsys, [])
    assert d["verdict"] == "stable" and d["stable"] is True and d["exit_status"] == 0
    assert d["analysis"] == "frozen_estimate" and "not a proof" in d["note"]
    assert d["ratios"] == [0.4, 0.8, 1.0, 2.0, 10.0, "ke_max"]
    known = [float(f"{p['margin']:.3g}") for p in d["rows"][0]["points"]]
    assert known == [2.19, 2.58, 2.73, 3.32, 7.37, 14.8]  # docs/stability.md, 2e6 N/m
    assert d["smallest_margin"] == {"margin": d["rows"][0]["points"][1]["margin"],
                                    "Ke": 2e6, "ratio": 0.8, "known": True}  # fmt: skip
    assert d["unstable"] == []


def test_text_output_and_status(capsys):
    assert main(ADAPTIVE) == 0
    out = capsys.readouterr().out
    assert "verdict: stable" in out and "frozen-estimate analysis" in out
    assert "2.58 (rho" in out
    # the RCID at 2e7 N/m with a 1 kHz inner loop: no gain is stable (docs/stability.md, 6)
    assert main([*ADAPTIVE, "--plant", "rcid", "--Ke", "2e7"]) == 3
    out = capsys.readouterr().out
    assert "verdict: UNSTABLE (exit status 3)" in out and "not a proof" in out


def test_unstable_json_and_a_range(capsys):
    d = _json(capsys, ["--plant", "rcid", "--Ke", "2e7"], 3)
    assert d["verdict"] == "unstable" and d["exit_status"] == 3
    assert all(p["margin"] == 0.0 and not p["stable"] for row in d["rows"]
               for p in row["points"])  # fmt: skip
    # a 2 kHz inner loop makes it stable (the page's last table, the estimate known)
    d = _json(capsys, ["--plant", "rcid", "--Ke", "2e7", "--inner-rate", "2000"])
    assert d["stable"] and d["smallest_margin"]["margin"] > 1
    known = [float(f"{p['margin']:.3g}") for p in d["rows"][0]["points"]]
    assert known == [8.36, 12.2, 14.1, 23.6, 28.4, 28.4]
    d = _json(capsys, ["--ke-min", "1e4", "--ke-max", "1e5"])
    assert sorted({row["Ke"] for row in d["rows"]}) == pytest.approx([1e4, 10**4.5, 1e5])


@pytest.mark.parametrize(
    "args, message",
    [
        (["--KF", "70"], "--KF does not apply to --controller force_impedance_adaptive"),
        (["--delay"], "--delay is not modelled"),
        (["--ke-min", "1e4"], "give both --ke-min and --ke-max"),
        (["--ke-min", "1e6", "--ke-max", "1e5"], "--ke-min must be < --ke-max"),
        (["--plant", "arm"], "--controller force_impedance_adaptive is analysed on"),
        (["--Ke", "-1"], "Ke must"),
        (["--plant", "rcid", "--inner-loop", "first_order"], "--inner-loop first_order applies"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line(capsys, args, message):
    assert main([*ADAPTIVE, *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_range_options_need_the_adaptive_law(capsys):
    assert main(["stability", "--ke-min", "1e4", "--ke-max", "1e5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "applies to --controller force_impedance_adaptive" in err[0]
    with pytest.raises(SystemExit) as exc:
        main(["stability", "--controller", "hybrid"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid choice: 'hybrid'" in err[0], err

"""The command line: stability figures and the demo's files."""

import json

import numpy as np
import pytest

from forceimpedance.cli import main


def test_stability_json_paper_values(capsys):
    assert main(["stability", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["kf_max"] == pytest.approx(65.4)
    assert out["kf_bound_ke_independent"] == pytest.approx(60.0)
    assert out["stable"] is True
    poles = np.array([p["re"] + 1j * p["im"] for p in out["poles"]])
    # the eq. 15 cubic 200 s^3 + 1.2e4 s^2 + 2.18e6 s + 8e7 has exactly these roots
    np.testing.assert_allclose(
        np.sort_complex(poles), np.sort_complex(np.roots([200, 1.2e4, 2.18e6, 8e7])), rtol=1e-9
    )


def test_stability_general_case_and_inner_loop(capsys):
    assert (
        main(
            [
                "stability",
                "--json",
                "--Kx",
                "4e5",
                "--Bx",
                "2e4",
                "--inner-loop",
                "second_order",
                "--KF",
                "5",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["equal_dynamics"] is False and out["kf_bound_eq16"] is None
    assert 5.0 < out["kf_max"] < 65.4
    assert out["stable"] is True


def test_stability_text_reports_instability(capsys):
    assert main(["stability", "--KF", "70"]) == 0
    text = capsys.readouterr().out
    assert "KF bound (largest stable KF): 65.4 1/s" in text
    assert "UNSTABLE" in text


def test_demo_writes_plot_and_csv(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert (tmp_path / "demo.png").stat().st_size > 10_000
    data = np.genfromtxt(tmp_path / "demo.csv", delimiter=",", names=True)
    assert len(data) == 6000  # 6 s at 1 kHz
    fe = data["fe_N"]
    t = data["t_s"]
    # shallow dwell: impedance force Ks * 0.3 mm; deep dwell: capped at fd = 100 N
    ks = 1.8e5 * 2e6 / 2.18e6
    assert fe[(t > 1.7) & (t < 2.0)].mean() == pytest.approx(ks * 0.3e-3, rel=5e-3)
    assert fe[(t > 3.7) & (t < 4.0)].mean() == pytest.approx(100.0, rel=5e-3)
    assert "limit fd = 100 N" in text


def test_demo_warns_when_beyond_the_inner_loop_bound(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--inner-loop", "second_order"]) == 0
    err = capsys.readouterr().err
    assert "fic: warning: KF=40 1/s on axis 0 exceeds the stability bound" in err


def test_scenarios_lists_the_paper_cases(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("case1") and "\ncase2" in out


def test_reproduce_writes_fig6_and_metrics(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    for letter in "abcdef":
        assert (tmp_path / f"fig6{letter}.png").stat().st_size > 10_000
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in (
        "flat_force_N",
        "hump_force_max_N",
        "impact_force_peak_N",
        "free_space_error_after_mm",
    ):
        assert np.isfinite(m["case1"][key])
    for key in (
        "force_rms_error_N",
        "force_rms_error_pct",
        "position_excess_max_mm",
        "impact_force_peak_N",
    ):
        assert np.isfinite(m["case2"][key])
    text = (tmp_path / "metrics.md").read_text()
    assert "| hump force <= 1.15 fd | pass |" in text


def test_run_with_override_and_bad_override(tmp_path, capsys):
    assert (
        main(
            [
                "run",
                "case2",
                "--set",
                "duration=6.0",
                "--set",
                "metrics.force_phase=[5.0, 6.0]",
                "--out",
                str(tmp_path),
                "--every",
                "10",
            ]
        )
        == 0
    )
    data = np.genfromtxt(tmp_path / "case2.csv", delimiter=",", names=True)
    assert len(data) == 600
    assert main(["run", "case2", "--set", "surface.hardness=1", "--out", str(tmp_path)]) == 2
    assert "unknown key 'hardness'" in capsys.readouterr().err


def test_design_json_and_maps(tmp_path, capsys):
    assert (
        main(
            [
                "design",
                "--json",
                "--ke-min",
                "1e5",
                "--ke-max",
                "2e6",
                "--points",
                "4",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    # worst case at the stiffest surface, KF = bound / 2, the bound from the z-domain model
    from forceimpedance.analysis.discrete import kf_max_discrete
    from forceimpedance.controllers.gains import paper_impedance

    imp = paper_impedance(1)
    assert out["ke_worst"] == pytest.approx(2e6)
    assert out["kf_max_worst"] == pytest.approx(kf_max_discrete(imp, imp, 2e6), rel=1e-6)
    assert out["KF"] == pytest.approx(out["kf_max_worst"] / 2.0)
    assert len(out["range"]) == 4 and all(0 < r["damping"] < 1 for r in out["range"])
    assert (tmp_path / "map_ke_kf.png").stat().st_size > 10_000
    assert (tmp_path / "map_ratio_kf.png").stat().st_size > 10_000


def test_design_rejects_an_inverted_range(capsys):
    assert main(["design", "--ke-min", "1e7", "--ke-max", "1e5"]) == 2
    assert "Ke_max (100000) must be >= Ke_min (1e+07)" in capsys.readouterr().err


def test_stability_report_regenerates_the_page(tmp_path, capsys):
    assert main(["stability-report", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "stability.md").read_text()
    assert "KF < Bf Kf Mx / (Kx Mf^2)" in text and "| ideal | 65.4 |" in text
    for name in ("kf_bound_vs_ke.png", "map_ke_kf.png", "map_ratio_kf.png"):
        assert (tmp_path / "figures" / name).exists()

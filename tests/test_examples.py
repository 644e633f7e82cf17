"""Every gallery example (examples/plot_*.py) runs as written, makes its figure, and prints
numbers that agree with the physics they illustrate.

The examples run in this process, shortened (``FORCEIMPEDANCE_EXAMPLES_QUICK=1``: fewer grid
points and draws, shorter runs; the documentation site runs them in full), with matplotlib's
Agg backend. Each example has a check below (a new example without one fails), which reads
the example's own variables and compares them with an independent expectation: a force at
its limit, a fault bit at the period the controller's rules put it, a force predicted by the
impedance in series with the surface, a stable and an unstable gain confirmed in simulation.
"""

from __future__ import annotations

import runpy
import warnings
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("plot_*.py"))


def check_01_own_loop(g):
    T = g["T"]
    # the force loop holds the contact force at its limit; 0.1 N noise averaged over 150
    # periods: 1 N is 10 noise deviations
    assert abs(g["force_pressing"] - 100.0) < 1.0
    assert abs(g["force_end"] - 100.0) < 1.0  # and again after the safe stop
    # at the limit the penetration is fd / Ke (0.05 mm); 2 %: the noise's share
    assert g["log"]["z"][-1] == pytest.approx(100.0 / g["KE"], rel=0.02)
    t, bits = g["log"]["t"], g["log"]["fault"].astype(int)
    # one NaN reading: bit 1 in that period only
    assert t[(bits & 1) != 0].tolist() == pytest.approx([g["NAN_AT"]])
    # stale: the 3 missed samples and the 25 periods of the dropout
    n_drop = round((g["DROPOUT"][1] - g["DROPOUT"][0]) / T)
    assert np.count_nonzero(bits & 2) == 3 + n_drop
    # safe stop once the dropout outlasts max_age = 5 periods: from the 6th stale period
    stop = t[(bits & 16) != 0]
    assert stop[0] == pytest.approx(g["DROPOUT"][0] + 5 * T)
    assert stop.size == n_drop - 5
    # the impact overshoots the 150 N range: bit 4 exactly while the reading is clipped
    clipped = np.abs(g["log"]["fz_meas"]) >= g["F_RANGE"]
    assert np.array_equal((bits & 4) != 0, clipped) and clipped.any()


def check_02_design_kf(g):
    d, fast = g["design"], g["design_fast"]
    assert d.KF == pytest.approx(d.kf_worst / 2.0)  # the gain margin of 2
    assert d.ke_worst == pytest.approx(g["KE_MAX"])  # the stiff end is the worst
    assert fast.KF > 3.0 * d.KF  # faster contact dynamics: a larger stable gain
    stiff = g["KE_MAX"]

    def last(label):
        res = g["runs"][label, stiff]
        return res.fe[res.t > g["DURATION"] - 0.5]

    # the analysis' verdicts, confirmed by the simulator: settled within 1 N of the limit...
    for label in ("designed", "faster contact"):
        assert np.all(np.abs(last(label) - 100.0) < 1.0), label
    # ...and three times the bound is a sustained oscillation (hundreds of N)
    assert np.ptp(last("3x the bound")) > 100.0


def check_03_paper_cases(g):
    m1, m2, soft = g["m1"], g["m2"], g["m_soft"]
    # flat contact below the limit: the desired stiffness in series with the surface
    # (Kd Ke / (Kd + Ke)) times the 0.3 mm depth; 2 %: sensor noise and the observer
    # (measured -0.24 % and -0.25 %, spread 0.54 % over 4 seeds, 1 ulp of Ke and the plant
    # step halved: the 2 % keeps >= 3x)
    for m, ke in ((m1, 2e6), (soft, 2e5)):
        expected = 1.8e5 * ke / (1.8e5 + ke) * 0.3e-3
        assert m["flat_force_N"] == pytest.approx(expected, rel=0.02)
    # over the hump the 100 N limit holds; the paper's Fig. 6a shows a transient of a few
    # N above it; 1.15 fd is the acceptance bound of fic reproduce (studies/acceptance.py).
    # Measured 107.5 N (2e6 N/m) and 107.4 N (2e5 N/m), spread 1.05 and 0.17 N over 4 seeds,
    # 1 ulp of Ke and the plant step halved (range 106.8 .. 108.6 N): 110 N left 2.4x the
    # spread, 115 N leaves 7x
    for m in (m1, soft):
        assert 95.0 < m["hump_force_max_N"] < 115.0
    assert m2["force_rms_error_N"] < 3.0  # tracking the force limit (paper: a few N)


def check_04_monte_carlo_sweep(g):
    s = g["summary"]
    assert s["points"] == g["SAMPLES"] and s["failed"] == 0
    rms, noise = g["rms"], g["noise"]
    assert np.all(np.isfinite(rms)) and np.all(rms > 0.5)
    # more sensor noise, more force error: the noisiest draw against the quietest
    assert rms[np.argmax(noise)] > rms[np.argmin(noise)]
    # an approach, not a crash: the quick draws peak at 48 .. 63 N, moving by up to 7.2 N
    # (that draw's noise is 0.8 N) over 4 other noise seeds, 1 ulp of Ke and the plant step
    # halved: each >= 6x its spread above 20 N
    assert np.all((g["peak"] > 20.0) & (g["peak"] < 200.0))


def check_05_compare_controllers(g):
    rows = {(r["case"], r["controller"]): r for r in g["rows"]}
    assert all(r["status"] == "ok" for r in rows.values())
    # pulled off, the force-impedance controller's pull limit -alpha fd = -12.5 N holds
    # (0.5 N: noise and the settling left in the window); the impedance alone pulls hundreds
    assert rows["pull_off", "force_impedance"]["steady_force_N"] == pytest.approx(-12.5, abs=0.5)
    assert rows["pull_off", "impedance"]["steady_force_N"] < -100.0
    # on the hump the limit caps the force; the impedance alone presses far beyond fd
    assert rows["hump_2mm", "force_impedance"]["overshoot_N"] < 10.0
    assert rows["hump_2mm", "impedance"]["overshoot_N"] > 200.0
    # on the incline only the parallel controller, which controls the whole force
    # vector, slides off along the surface
    assert rows["rcid_incline", "parallel"]["drift_mm"] > 5.0
    assert rows["rcid_incline", "force_impedance"]["drift_mm"] < 1.0


def check_06_arm_mujoco(g):
    # flat contact on the arm, both interfaces: the desired stiffness in series with the
    # MuJoCo surface (calibrated to 2e6 N/m) times the depth; 1 %: as tests/test_arm.py
    # (the F/T noise averaged, the contact's softness, the identified payload's error);
    # quick run: 49.58 N (torque) and 49.54 N (position) against 49.54 N, spread 0.10 and
    # 0.02 N over 4 seeds, 1 ulp of Ke and the plant step halved (tests/test_arm.py): >= 3x
    for interface, (res, flat, metrics) in g["results"].items():
        held = flat.mean() if flat is not None else metrics["flat_force_N"]
        assert held == pytest.approx(g["prediction"], rel=0.01), interface
        # 0.9995 kg, spread 0.0012 kg over 4 seeds: the 0.01 kg keeps >= 3x
        assert res.meta["payload_mass_kg"] == pytest.approx(1.0, rel=0.01)
        if metrics is not None:
            assert metrics["hump_force_max_N"] < 115.0  # issue 13's acceptance: 1.15 fd


def check_07_own_law(g):
    # the law of one's own, registered, ran on the 1-dof plant and was analysed: at rest
    # both settle at 30 N (noise-free runs: 30.0015 N left of the clipped law's decay)
    from forceimpedance import laws

    clipped, paper = g["runs"].values()
    assert g["LAW"] is laws.get("clipped_impedance")
    assert abs(clipped.fe[-1] - 30.0) < 0.3 and abs(paper.fe[-1] - 30.0) < 0.3
    # moving in, the clipped law's damping acts above the clip (80 N measured); the
    # force-impedance limit acts on the whole force (58 N)
    assert clipped.fe.max() > paper.fe.max() > 30.0
    assert g["loop"].is_stable() and clipped.f_cmd.max() > 30.0


def check_08_never_exceed_30n(g):
    # issue 25's goal: the tools' answer holds over the range at the proposed speed, and
    # 1.2x faster goes over somewhere
    limit, f_max = g["limit"], g["F_MAX"]
    d = g["proposal"].design
    assert d.KF == pytest.approx(d.kf_worst / 2.0)  # the gain margin of 2
    assert limit.speed > 0.0 and limit.checked
    assert limit.peaks.max() <= f_max < limit.peaks_faster.max()
    # direct runs on stiffnesses the search did not use, and on its worst one: under the
    # limit at the speed (quick run: at most 26.86 N between the grid's, 29.998 N at 5e6
    # N/m and the worst sampling phase; phase 0 below that), over it 1.2x faster at the
    # worst (31.95 N at the worst phase)
    assert not np.isin(g["others"], limit.stiffnesses).any()
    assert g["peak_at"].max() <= f_max and g["worst"].fe.max() <= f_max
    assert g["worst_faster"].fe.max() > f_max
    # while the reference presses on, the force stands above fd by the ramp error of the
    # force loop's integrator, v Kf / KF (5.55 N; measured 5.549 N just before the stop)
    res, speed = g["worst"], limit.speed
    stop = res.t[np.argmax(res.fe > 0.0)] + limit.depth / speed
    pressing = res.fe[(res.t > stop - 1.0) & (res.t < stop - 0.5)]
    assert pressing.mean() - g["FD"] == pytest.approx(g["ramp_error"], rel=0.01)
    # the guarded approach: under the limit with the part anywhere in its band, sooner
    # than the constant slow approach (17.5 against 56.5 s), where a constant 20 mm/s
    # hits 1454 N
    guarded = g["guarded"]
    assert guarded.holds and guarded.contact_time < 0.5 * guarded.contact_time_slow
    assert guarded.peaks_fast.max() > 10.0 * f_max


CHECKS = {name[6:]: f for name, f in globals().items() if name.startswith("check_")}


def test_every_example_has_a_check():
    assert SCRIPTS, "no examples found"
    assert sorted(p.stem[5:] for p in SCRIPTS) == sorted(CHECKS)


def saved_names(stem: str, n: int) -> list[str]:
    """The files a direct run saves its ``n`` figures in: ``<stem>.png`` for one, else
    ``<stem>_1.png`` .. ``<stem>_<n>.png``."""
    return [f"{stem}.png"] if n == 1 else [f"{stem}_{i}.png" for i in range(1, n + 1)]


#: Examples that are studies (plot_08: a search by simulation, about 25 s of computation
#: even shortened; tests/test_peak_force.py covers its functions in the default run).
SLOW = {"plot_08_never_exceed_30n"}


@pytest.mark.parametrize("script", [
    pytest.param(p, marks=[pytest.mark.slow] if p.stem in SLOW else []) for p in SCRIPTS
], ids=lambda p: p.stem)  # fmt: skip
def test_example_runs_and_makes_its_figure(script, monkeypatch, tmp_path, capsys):
    """Run as ``python examples/plot_*.py`` (outside sphinx-gallery, which captures the
    figures itself), an example saves its figures in the current folder and says where
    (plt.show() alone wrote nothing on a machine without a display)."""
    monkeypatch.setenv("FORCEIMPEDANCE_EXAMPLES_QUICK", "1")
    monkeypatch.chdir(tmp_path)  # whatever an example writes stays out of the checkout
    plt.close("all")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "FigureCanvasAgg is non-interactive")
        g = runpy.run_path(str(script), run_name="__main__")
    figures = [plt.figure(n) for n in plt.get_fignums()]
    assert figures, f"{script.name} made no figure"
    names = saved_names(script.stem, len(figures))
    said = capsys.readouterr().out.splitlines()[-1]
    assert said == "saved the figures in " + ", ".join(str(tmp_path / n) for n in names)
    for name in names:
        assert (tmp_path / name).stat().st_size > 10_000
    for i, fig in enumerate(figures):
        assert fig.axes and all(ax.has_data() for ax in fig.axes if ax.get_label() != "<colorbar>")
        fig.savefig(tmp_path / f"{i}.png")  # the figure draws
        assert (tmp_path / f"{i}.png").stat().st_size > 10_000
    plt.close("all")
    CHECKS[script.stem[5:]](g)

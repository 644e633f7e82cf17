"""The baseline controllers behave as their literature says; the benchmark suite runs."""

import csv
from pathlib import Path

import numpy as np
import pytest

from forceimpedance.cli import main
from forceimpedance.controllers.factory import controller_names
from forceimpedance.controllers.gains import ContactSwitch, ForcePI, paper_impedance
from forceimpedance.errors import ParameterError
from forceimpedance.laws import (
    ForceImpedanceController,
    ForceTrackingImpedanceController,
    HybridController,
    ParallelController,
)
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.plants.onedof.surface import ElasticSurface
from forceimpedance.sim.onedof import simulate_1dof
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.sim.reference import Waypoints
from forceimpedance.studies import compare, scenario

T = 2e-3
IMP = paper_impedance(1)
RATES = Rates(1e-4, 1e-3, T)
IDEAL = InnerLoop("ideal")
# approach from 2 mm before the surface to 1 mm inside it, hold
XD = Waypoints((0.2, 1.7), (-0.002, 0.001))


def run(ctrl, fd=50.0, Ke=2e6, duration=4.0, xd=XD, **kw):
    return simulate_1dof(ctrl, ElasticSurface(Ke, **kw), xd, fd=fd, duration=duration,
                         rates=RATES, inner_loop=IDEAL)  # fmt: skip


@pytest.mark.parametrize("Ke", [1e5, 2e6])
def test_parallel_force_dominates(Ke):
    """Chiaverini-Sciavicco: with the integral force loop the force reaches fd whatever the
    position reference asks; the position error along the force absorbs the difference."""
    r = run(ParallelController(T, IMP), Ke=Ke)
    end = r.t > 3.5
    assert abs(r.fe[end].mean() - 50.0) < 0.25  # 0.5 %: the integral removes the error
    # the reference is 1 mm in; fd needs only 50/Ke of penetration: the tool stays back
    pen = r.x[end].mean()
    assert abs(pen - 50.0 / Ke) < 0.01 * 50.0 / Ke + 1e-7
    assert r.xd[end].mean() - pen > 0.4e-3


def test_parallel_drifts_along_inclined_surface():
    """A desired force along the planned normal, a surface inclined by 0.1: the parallel
    controller's tangential force loop integrates a force it can never reach and slides the
    tool along the surface; the force-impedance controller holds its place."""
    sc = scenario.load("case1").with_overrides(
        ["surface.incline=0.1", "surface.hump_height=0.0", "duration=14.0",
         "task.x=[0.0, 0.0, 0.0, 0.0]", "task.x_rates=[0.0, 0.0, 0.0, 0.0]"]
    )  # fmt: skip
    drift = {}
    for name in ("parallel", "force_impedance"):
        r = simulate_rcid(sc.build(controller=name), rec_every=10)
        m = r.t > 6.0
        drift[name] = np.abs(r.tip_x - r.xd_x)[m]
    assert drift["parallel"][-1] > 3e-3  # mm-scale drift, still growing
    assert drift["parallel"][-1] > drift["parallel"][0] + 1e-3
    assert drift["force_impedance"].max() < 2e-4


def test_hybrid_tracks_force_and_switches_on_contact():
    """Raibert-Craig with a contact switch: position control until |fe| >= f_on, then the
    selected axis regulates the force to fd and ignores the position reference; the
    switch shows as a transient: the force passes fd before settling."""
    sw = ContactSwitch(f_on=5.0, f_off=1.0)
    r = run(HybridController(T, IMP, switch=sw))
    per = 20  # plant steps per controller period
    eng = r.signals["engaged"]  # the switch state before each controller step
    eng_c = eng[::per]
    fe_c = r.signals["fe_meas"][::per]  # what each controller step measured
    k_on = int(np.argmax(eng_c > 0.5)) - 1  # the step that engaged
    assert k_on > 0
    # engaged by the first controller sample whose measured force reached f_on
    assert fe_c[k_on] >= 5.0 and np.all(fe_c[:k_on] < 5.0)
    i_on = (k_on + 1) * per
    # before: position control, the tool on its reference (free space)
    free = (r.t > 0.3) & (r.t < r.t[i_on] - 0.1)
    assert np.abs(r.x - r.xd)[free].max() < 1e-4
    # after: force control at fd, 0.5 %; the position reference (1 mm in) is ignored
    end = r.t > 3.0
    assert abs(r.fe[end].mean() - 50.0) < 0.25
    assert r.xd[end].mean() - r.x[end].mean() > 0.9e-3
    # switching transient: an overshoot above fd after the switch
    assert r.fe[i_on:].max() > 1.2 * 50.0
    assert np.all(eng[end] == 1.0)


def test_hybrid_releases_when_the_plan_withdraws():
    xd = Waypoints((0.2, 1.7, 2.5, 3.0), (-0.002, 0.001, 0.001, -0.004))
    r = run(HybridController(T, IMP), xd=xd, duration=4.0)
    end = r.t > 3.5
    assert np.all(r.signals["engaged"][end] == 0.0)
    assert np.all(r.fe[end] == 0.0)
    assert np.abs(r.x - r.xd)[end].max() < 1e-4


def test_force_tracking_equals_unlimited_force_impedance():
    """With kp = 0 and ki = KF the force-tracking impedance is the force-impedance
    controller (equal dynamics, Fig. 5) without its limits: where the push integrator is
    inside its limit and the switch engaged they give the same run (to rounding)."""
    fi = ForceImpedanceController(T, IMP, KF=40.0, form="fig5")
    ft = ForceTrackingImpedanceController(T, IMP, ForcePI(kp=0.0, ki=40.0),
                                          switch=ContactSwitch(f_on=1e-3, f_off=5e-4))  # fmt: skip
    # start at the impedance's equilibrium for a reference 1 mm in (Kd xd / (Kd + Ke) inside
    # the surface, 165 N): above fd = 50 N from the first sample, so u_push < 0 throughout
    x0 = 1.8e5 * 0.001 / (1.8e5 + 2e6)
    kw = dict(xd=0.001, fd=50.0, duration=2.0, x0=x0, rates=RATES, inner_loop=IDEAL)
    a = simulate_1dof(fi, ElasticSurface(2e6), **kw)
    b = simulate_1dof(ft, ElasticSurface(2e6), **kw)
    assert np.all(b.signals["engaged"][20:] == 1.0)  # engaged by the first step
    assert np.all(a.u_push[20:] < 0.0)  # state before each step: 0 before the first
    assert np.max(np.abs(a.fe - b.fe)) < 1e-6 * 50.0
    assert abs(b.fe[-100:].mean() - 50.0) < 0.25


def test_setpoint_controllers_need_fd():
    with pytest.raises(ParameterError, match="fd must be given"):
        simulate_1dof(HybridController(T, IMP), ElasticSurface(2e6), 0.0, duration=0.1,
                      rates=RATES, inner_loop=IDEAL)  # fmt: skip


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ForcePI(kp=-1.0), "kp must be >= 0"),
        (lambda: ForcePI(ki=float("nan")), "ki must be finite"),
        (lambda: ContactSwitch(f_on=1.0, f_off=2.0), "f_off must be < f_on"),
        (lambda: ContactSwitch(release=0.0), "release must be > 0"),
        (lambda: HybridController(T, IMP, force_axes=[2]), r"force_axes\[0\] must be"),
        (lambda: ParallelController(T, "gains"), "position must be an Impedance"),
        (lambda: ParallelController(-1.0, IMP), "period must be > 0"),
    ],
)
def test_baseline_bad_input(make, match):
    with pytest.raises(ParameterError, match=match):
        make()


def test_suite_rejects_unknown_key(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[[case]]\nname = "a"\nstifness = 1e6\n')
    with pytest.raises(ParameterError, match="unknown key 'stifness'.*allowed: .*stiffness"):
        compare.load_suite(str(p))


def test_metrics_against_hand_computed():
    t = np.arange(0, 1.0, 1e-3)
    fe = np.where(t > 0.2, 60.0, 0.0)
    fe[(t > 0.25) & (t < 0.3)] = 90.0  # one violation of 50 ms, peak 90 N
    fd = np.full_like(t, 50.0)
    x = np.where(t > 0.2, 1e-4, -1e-3)
    xd = np.full_like(t, 0.0)
    m = compare.contact_metrics(t, fe, fd, x, xd, [0.5, 0.9], [0.0, 0.1])
    assert m["impact_peak_N"] == 90.0
    assert m["overshoot_N"] == pytest.approx(40.0)
    assert m["cap_violations"] == 1  # 60 N > 1.05 fd + 1 N as well: one episode from 0.201 s
    assert m["cap_violation_s"] == pytest.approx(0.799, abs=1.5e-3)
    assert m["steady_force_error_N"] == pytest.approx(10.0)
    assert m["chatter_N"] == pytest.approx(0.0, abs=1e-9)
    assert m["beyond_xd_mm"] == pytest.approx(0.1)
    assert m["free_error_mm"] == pytest.approx(1.0)


def test_compare_quick_end_to_end(tmp_path):
    """`fic compare --quick` runs every controller on the quick cases and writes the table;
    on the hump the force-impedance controller keeps the cap the impedance controller
    breaks (the paper's claim, on the 1-dof plant)."""
    doc = tmp_path / "bench.md"
    assert main(["compare", "--quick", "--out", str(tmp_path), "--doc", str(doc)]) == 0
    rows = list(csv.DictReader(open(tmp_path / "compare.csv")))
    quick = [c for c in compare.load_suite() if c.quick]
    assert len(rows) == len(controller_names()) * len(quick)  # every registered controller
    by = {(r["case"], r["controller"]): r for r in rows}
    hump_fi = by[("hump_2mm", "force_impedance")]
    hump_imp = by[("hump_2mm", "impedance")]
    assert float(hump_fi["force_max_N"]) <= 1.15 * 100.0
    assert float(hump_imp["force_max_N"]) > 2.0 * 100.0
    pull = by[("pull_off", "force_impedance")]
    assert abs(float(pull["steady_force_N"]) + 0.25 * 50.0) < 0.5  # the -alpha fd limit
    assert "| force_impedance | ok |" in doc.read_text()
    assert (tmp_path / "force_hump_2mm.png").stat().st_size > 10_000  # a figure, not an empty file


@pytest.mark.slow
def test_full_compare_reproduces_the_benchmark_tables(tmp_path):
    """A study: `fic compare` on the whole suite gives the tables of the committed
    docs/benchmarks.md row for row (every metric of every case and controller; the runs
    are deterministic). The prose is left out: it names code paths, which move."""
    doc = tmp_path / "bench.md"
    assert main(["compare", "--out", str(tmp_path), "--doc", str(doc)]) == 0

    def table_rows(text):
        return [ln for ln in text.splitlines() if ln.startswith("|") or ln.startswith("## ")]

    committed = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"
    got, want = table_rows(doc.read_text()), table_rows(committed.read_text())
    assert len(got) == len(want) > 90
    for a, b in zip(got, want, strict=True):
        assert a == b


def test_compare_rows_carry_the_contact_status(tmp_path):
    # stiffness_1e7 with the paper's KF = 40 1/s is past the sampled bound (10.2 1/s at
    # 500 Hz): its row says so; stiffness_1e5 is well inside (a bound of hundreds of 1/s)
    cases = {c.name: c for c in compare.load_suite("contact")}
    stiff = compare.run_case(cases["stiffness_1e7"], "force_impedance")
    soft = compare.run_case(cases["stiffness_1e5"], "force_impedance")
    assert stiff["contact_status"] in ("chatter", "limit_cycle", "diverging")
    assert soft["contact_status"] == "ok"
    compare.write_csv([stiff, soft], tmp_path / "c.csv")
    header, first, second = (tmp_path / "c.csv").read_text().splitlines()[:3]
    col = header.split(",").index("contact_status")
    assert first.split(",")[col] == stiff["contact_status"] and second.split(",")[col] == "ok"


def test_every_contact_metric_is_registered_once(tmp_path):
    """contact_metrics returns exactly the registered metrics (studies.metrics.CONTACT_METRICS:
    name, unit, heading, definition, which way is better): the comparison's CSV columns, its
    Markdown columns and their legend all read that one list."""
    from forceimpedance.studies.metrics import CONTACT_METRICS, contact_metrics

    t = np.arange(0.0, 2.0, 1e-3)
    fe = np.where(t > 0.5, 50.0, 0.0)
    m = contact_metrics(t, fe, np.full_like(t, 50.0), t * 0.0, t * 0.0, [1.5, 1.9], [0.1, 0.4])
    names = [c.name for c in CONTACT_METRICS]
    assert len(set(names)) == len(names) and set(m) == set(names)
    # every one a score, but for the instant the settling times count from (a quantity of
    # the case's reference, the CSV's settling_start_s, no table column)
    assert all(c.better in ("lower", "higher", "fd", "zero") for c in CONTACT_METRICS
               if c.name != "settling_start_s")  # fmt: skip
    assert not any(c.label for c in CONTACT_METRICS if c.better == "none")
    assert all(c.name.endswith(f"_{c.unit}") for c in CONTACT_METRICS if c.unit)
    row = {"case": "c", "plant": "1dof", "controller": "x", "status": "ok", **m}
    compare.write_csv([row], tmp_path / "c.csv")
    header = (tmp_path / "c.csv").read_text().splitlines()[0].split(",")
    assert header[5:] == names
    md = compare.markdown([], [], "fic compare")
    for c in CONTACT_METRICS:
        if c.label:
            assert f"{c.label} = {c.definition}" in md

"""A law from outside the package (tests/own_law.py: the paper's law written again, with its
own records), registered by one call, runs through every simulator, the comparison, a
sweep and the linear analysis; the package law is the reference, bit for bit (same IEEE
operations in the same order: any difference is the plug-in path's)."""

import csv
import dataclasses
import os
import pickle
from pathlib import Path

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance import laws
from forceimpedance.cli import main
from forceimpedance.errors import ParameterError

LAW_FILE = Path(__file__).with_name("own_law.py")
NAME = "own_force_impedance"


@pytest.fixture(scope="module")
def own():
    names = laws.load_file(LAW_FILE)
    assert names == (NAME,)
    return laws.get(NAME)


def test_registration_is_one_call_and_checked(own):
    assert NAME in laws.names() and laws.describe(NAME).startswith("the paper's law")
    assert laws.load_file(LAW_FILE) == (NAME,)  # a file is imported once
    assert own.module == str(LAW_FILE.resolve())  # a worker process loads the same file
    ctrl = fi.controllers.build_controller(NAME, 2e-3, fi.paper_impedance(1), KF=20.0)
    assert laws.law_of(ctrl.params) is own and ctrl.state.names[-1] == "x_delta"
    with pytest.raises(ParameterError, match="registered already"):  # one name, one law
        laws.register(dataclasses.replace(own, module="another.module"))
    with pytest.raises(ParameterError, match="must be made for this law"):
        laws.Law(name="other", description="", params=own.params, state=own.state,
                 step=own.step, build=own.build)
    with pytest.raises(ParameterError, match="signals must be at most 4"):
        laws.Law(name=NAME, description="", params=own.params, state=own.state,
                 step=own.step, build=own.build, signals=("nope",))
    with pytest.raises(ParameterError, match="f_max does not apply|is not an option"):
        fi.controllers.build_controller(NAME, 2e-3, fi.paper_impedance(1), f_max=1.0)
    with pytest.raises(ParameterError, match="law file must be an existing .py file"):
        laws.load_file(LAW_FILE.with_suffix(".txt"))


def test_controller_pickles_by_law_name(own):
    ctrl = fi.controllers.build_controller(NAME, 2e-3, fi.paper_impedance(1))
    ctrl.step(x=0.0, v=0.0, fe=80.0, xd=1e-3, fd=50.0)
    back = pickle.loads(pickle.dumps(ctrl))
    assert back.law is own
    a = ctrl.step(x=0.0, v=0.0, fe=80.0, xd=1e-3, fd=50.0).copy()
    b = back.step(x=0.0, v=0.0, fe=80.0, xd=1e-3, fd=50.0)
    assert a.acc_ref[0] == b.acc_ref[0] and a.x_ref[0] == b.x_ref[0]


def test_one_dof_run_is_the_package_law(own):
    imp = fi.Impedance(200.0, 1.2e4, 1.8e5)
    xd = fi.Waypoints((0.0, 0.3, 0.9, 1.2), (-1e-3, 2e-3, 2e-3, -1e-3))  # impact, cap, lift
    args = (fi.ElasticSurface(2e5), xd, 60.0, 1.4)
    ref = fi.simulate_1dof(fi.ForceImpedanceController(2e-3, imp, KF=30.0), *args)
    mine = fi.simulate_1dof(own.build(2e-3, imp, None, {"KF": 30.0}), *args)
    assert ref.fe.max() > 60.0 and ref.u_push.min() < -1e-4  # the limit acted
    for name in ("x", "fe", "acc_ref", "x_ref", "x_delta", "u_push", "u_pull"):
        np.testing.assert_array_equal(getattr(mine, name), getattr(ref, name), err_msg=name)
    # its own state, recorded before each step: 699 steps before the last of 700
    assert mine.steps[-1] == round(1.4 / 2e-3) - 1


def test_rcid_run_is_the_package_law(own, tmp_path):
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    base = ["duration=3.0", "metrics.kind=generic"]
    ref = simulate_rcid(scenario.load("case1").with_overrides(base).build(), rec_every=5)
    text = (scenario.scenario_dir() / "case1.toml").read_text()
    path = tmp_path / "mine.toml"
    path.write_text(f'law_file = "{LAW_FILE}"\ncontroller = "{NAME}"\n' + text.replace(
        'controller = "force_impedance"', ""))  # fmt: skip
    mine = simulate_rcid(scenario.load(path).with_overrides(base).build(), rec_every=5)
    assert ref.fe_z.max() > 10.0  # in contact
    for name in ("fe_z", "tip_z", "acc_ref_z", "u_push_z", "x_delta_z", "fault_any"):
        np.testing.assert_array_equal(getattr(mine, name), getattr(ref, name), err_msg=name)
    assert mine.steps_z[-1] > 0.0 and "ke_hat_z" not in mine.names


def test_arm_run_is_the_package_law(own):
    pytest.importorskip("mujoco")
    pytest.importorskip("dm_control.third_party", reason="dm_control ships the Jaco model")
    from forceimpedance.studies.scenario import load, simulate

    sc = load("arm_case1").with_overrides([
        "duration=0.5", "task.x_times=[0.0]", "task.x=[0.0]", "task.x_rates=[0.0]",
        "task.z_times=[0.1, 0.4]", "task.z=[-0.001, 0.0003]", "task.fd=[30.0]",
    ])  # fmt: skip
    ref = simulate(sc.build())
    mine = simulate(sc.build(controller=NAME))
    assert ref.fe_z.max() > 5.0
    for name in ("fe_z", "tip_z", "acc_ref_z", "u_push_z", "tau_0"):
        np.testing.assert_array_equal(getattr(mine, name), getattr(ref, name), err_msg=name)


def test_compare_and_sweep_run_it(own, tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text(
        'name = "tiny"\n[defaults]\nstiffness = 2e6\nsurface_position = 0.0\nstart = -0.002\n'
        "approach_speed = 0.01\ndepth = 0.0005\nfd = 50.0\nnoise = 0.1\nretract_at = 1.0\n"
        "duration = 1.4\nsteady = [0.8, 0.95]\n"
        '[[case]]\nname = "soft"\nstiffness = 2e5\n[[case]]\nname = "stiff"\n'
    )  # fmt: skip
    out = tmp_path / "cmp"
    assert main(["compare", "--suite", str(suite), "--law", str(LAW_FILE), "--controllers",
                 f"force_impedance,{NAME}", "--out", str(out), "-q"]) == 0  # fmt: skip
    rows = list(csv.DictReader(open(out / "compare.csv")))
    by = {(r["case"], r["controller"]): r for r in rows}
    for case in ("soft", "stiff"):
        ref, mine = by[(case, "force_impedance")], by[(case, NAME)]
        assert ref["status"] == "ok" and float(ref["impact_peak_N"]) > 50.0
        assert {k: v for k, v in mine.items() if k != "controller"} == \
            {k: v for k, v in ref.items() if k != "controller"}  # fmt: skip
    assert f"--law {LAW_FILE}" in (out / "compare.md").read_text()
    assert main(["compare", "--suite", str(suite), "--law", str(tmp_path / "no.py"),
                 "--out", str(tmp_path / "x"), "-q"]) == 2  # fmt: skip

    # a sweep over a scenario whose law_file names the law: its worker process loads it
    from forceimpedance.studies import scenario

    text = (scenario.scenario_dir() / "case2.toml").read_text()
    text = text.replace("duration = 20.0", "duration = 3.0").replace(
        "force_phase = [5.0, 13.0]", "force_phase = [2.0, 3.0]")  # fmt: skip
    relative = os.path.relpath(LAW_FILE, tmp_path)  # found from the scenario's folder
    for label, head in (("ref", ""), ("mine", f'law_file = "{relative}"\ncontroller = "{NAME}"\n')):
        body = text if not head else text.replace('controller = "force_impedance"', "")
        (tmp_path / f"{label}.toml").write_text(head + body)
        (tmp_path / f"{label}_spec.toml").write_text(
            f'scenario = "{label}.toml"\n[parameters]\n"gains.KF" = [20.0, 40.0]\n')
        assert main(["sweep", str(tmp_path / f"{label}_spec.toml"), "--out",
                     str(tmp_path / label), "--workers", "1", "-q"]) == 0  # fmt: skip
    tables = [(tmp_path / d / "results.csv").read_text() for d in ("ref", "mine")]
    assert tables[0] == tables[1] and tables[0].count("\n") == 3  # header and two points
    assert ",ok" in tables[0]


def test_linear_analysis_reads_it_off_its_own_step(own):
    from forceimpedance.analysis.discrete import controller_loop, discrete_loop
    from forceimpedance.controllers.linear import linear_maps

    free, contact = fi.paper_impedance(1), fi.Impedance(200.0, 2e4, 1e5)
    ref = fi.ForceImpedanceController(2e-3, free, contact, KF=30.0)
    mine = own.build(2e-3, free, contact, {"KF": 30.0})
    for a, b in zip(linear_maps(mine.params), linear_maps(ref.params), strict=True):
        np.testing.assert_array_equal(a, b)
    poles = np.sort_complex(controller_loop(mine, 2e6, inner_loop=fi.InnerLoop(
        "second_order", 400.0)).poles())
    expect = np.sort_complex(discrete_loop(free, contact, 30.0, 2e6, inner_loop=fi.InnerLoop(
        "second_order", 400.0)).poles())
    # the same loop; discrete_loop forms its matrix as base + KF slope (a cheap gain update),
    # this one at once: the poles differ by round-off, measured 1.4e-11 here
    np.testing.assert_allclose(poles, expect, rtol=0, atol=1e-10)



CLIP_LAW = '''
import numpy as np
from forceimpedance import laws
from forceimpedance.controllers import Controller
from forceimpedance.kernels.controller import O_ACC, O_VREF, O_XREF
from forceimpedance.kernels.jit import law_kernel

PARAMS, STATE = laws.layout("clip_test", params=("Kx", "f_max"), state=("f_cmd",))
MX, BX, KX, F_MAX = laws.index_of(PARAMS, "Mx Bx Kx f_max")

@law_kernel
def step(p, s, i, x, v, fe, xd, vd, ad, fd, freeze, out):
    f = min(max(p[i, KX] * (xd - x), -p[i, F_MAX]), p[i, F_MAX]) + p[i, BX] * (vd - v)
    out[i, O_ACC] = ad + (f - fe) / p[i, MX]
    out[i, O_XREF] = x + (f - fe) / p[i, KX]
    out[i, O_VREF] = vd
    s[i, 1] = f
    return 0

class Clip(Controller):
    def __init__(self, period, imp, f_max=30.0):
        p = np.zeros(imp.n_axes, dtype=PARAMS)
        p["max_age"], p["Mx"], p["Bx"], p["Kx"], p["f_max"] = 5, imp.M, imp.B, imp.K, f_max
        super().__init__(period, LAW, p)

LAW = laws.register(laws.Law(
    name="clip_test", description="spring force clipped", params=PARAMS, state=STATE,
    step=step, build=lambda t, free, contact, o: Clip(t, free, **dict(o)),
    options=("f_max",), signals=("f_cmd",), module=__name__))
'''


def test_a_scenario_names_its_law_file_and_options(tmp_path):
    """A scenario's ``law_file`` and ``[law]`` section reach the law: on the RCID (case 1,
    its hump and noise), a spring force clipped to f_max = 25 N settles at 25 N along the
    normal (mean over 3..6 s: 24.90 .. 25.33 N over seeds 0-3; bound 3.5x that spread)."""
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    (tmp_path / "clip.py").write_text(CLIP_LAW)
    text = (scenario.scenario_dir() / "case1.toml").read_text()
    text = text.replace('controller = "force_impedance"', "")
    path = tmp_path / "s.toml"
    path.write_text('law_file = "clip.py"\ncontroller = "clip_test"\n' + text
                    + "\n[law]\nf_max = 25.0\n")  # fmt: skip
    sc = scenario.load(path).with_overrides(["duration=6.0", "metrics.kind=generic"])
    assert sc.build().law == fi.LawConfig("clip_test", f_max=25.0)
    r = simulate_rcid(sc.build(), rec_every=10)
    assert abs(float(r.fe_z[r.t >= 3.0].mean()) - 25.0) < 1.5
    with pytest.raises(ParameterError, match=r"unknown key 'colour' in \[law\].*allowed: f_max"):
        sc.with_overrides(["law.colour=1"])

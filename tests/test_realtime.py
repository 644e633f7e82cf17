"""The controller in a user's own real-time loop: warm-up, outputs that can be kept, integer
fault bits, zero-stiffness (admittance) axes and axes without a force limit."""

from __future__ import annotations

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.controllers import F_INVALID, F_STALE

T = 2e-3


def six_axis(KF=40.0, K=(1.8e5,) * 6, Kf=None):
    free = fi.Impedance([200.0] * 6, [1.2e4] * 6, list(K), "x")
    contact = fi.Impedance([200.0] * 6, [1.2e4] * 6, list(K if Kf is None else Kf), "f")
    return fi.ForceImpedanceController(T, free, contact, KF=KF)


def test_warmup_leaves_state_and_outputs_and_changes_no_result():
    ctrl, fresh = six_axis(), six_axis()
    ctrl.step(x=1e-4, v=0.0, fe=30.0, xd=2e-3, fd=20.0)
    fresh.step(x=1e-4, v=0.0, fe=30.0, xd=2e-3, fd=20.0)
    state, out = ctrl.state_array.copy(), ctrl.output.copy()
    assert ctrl.warmup() >= 0.0
    assert np.array_equal(ctrl.state_array, state)
    assert np.array_equal(ctrl.output.acc_ref, out.acc_ref)
    # the next steps are bit for bit those of a controller never warmed up
    for i in range(5):
        a = ctrl.step(x=1e-4 * i, v=0.01, fe=25.0, xd=2e-3, fd=20.0).copy()
        b = fresh.step(x=1e-4 * i, v=0.01, fe=25.0, xd=2e-3, fd=20.0)
        assert np.array_equal(a.acc_ref, b.acc_ref) and np.array_equal(a.x_ref, b.x_ref)


def test_outputs_are_views_and_copy_keeps_them():
    ctrl = six_axis()
    first = ctrl.step(x=0.0, v=0.0, fe=0.0, xd=1e-3)
    kept = first.copy()
    ctrl.step(x=0.0, v=0.0, fe=0.0, xd=2e-3)
    assert not np.array_equal(first.acc_ref, kept.acc_ref)  # the view moved on
    assert np.array_equal(kept.acc_ref, np.full(6, 1.8e5 * 1e-3 / 200.0))  # Kx xd / Mx


def test_fault_bits_are_integers():
    ctrl = six_axis()
    out = ctrl.step(x=[0.0, np.nan, 0, 0, 0, 0], v=0.0, fe=0.0, xd=0.0,
                    health=[0, 0, F_STALE, 0, 0, 0])  # fmt: skip
    assert out.fault.dtype == np.int64
    assert (out.fault & F_INVALID).tolist() == [0, 1, 0, 0, 0, 0]
    assert (out.fault & F_STALE).tolist() == [0, 0, 2, 0, 0, 0]


def test_zero_stiffness_axis_is_an_admittance():
    """Kx = Kf = 0 on the rotational axes (no force loop there): under a constant external
    torque the axis moves at the admittance's velocity -fe/Bf and nothing pulls it back;
    the translational axes keep their force cap. Ideal plant x'' = acc_ref."""
    B = 1.2e4
    ctrl = six_axis(KF=[40.0, 40.0, 40.0, 0.0, 0.0, 0.0], K=[1.8e5] * 3 + [0.0] * 3)
    x = np.zeros(6)
    v = np.zeros(6)
    fe = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 6.0])  # 6 N m on the last axis
    for _ in range(5000):  # 10 s, 600 time constants of Mf/Bf
        out = ctrl.step(x=x, v=v, fe=fe, xd=np.zeros(6))
        v = v + out.acc_ref * T
        x = x + v * T
    assert v[5] == pytest.approx(-6.0 / B, rel=1e-6)  # -fe / Bf
    assert x[5] < -0.9 * 10.0 * 6.0 / B  # drifts: no stiffness
    assert np.allclose(v[:5], 0.0, atol=1e-12)


def test_a_force_limit_needs_stiffness_on_its_axis():
    with pytest.raises(fi.ParameterError, match=r"Kx\[3\] = 0 \(no stiffness\) but the force "
                                                r"loop \(KF > 0 on axis \[0, 1, 2, 3\]\)"):
        six_axis(KF=[40.0, 40.0, 40.0, 40.0, 0.0, 0.0], K=[1.8e5] * 3 + [0.0] * 3)
    with pytest.raises(fi.ParameterError, match=r"Kd must be >= 0 \(0: no stiffness\)"):
        fi.Impedance(200.0, 1.2e4, -1.0)
    with pytest.raises(fi.ParameterError, match="KF must be > 0 .on at least one axis"):
        fi.ForceLoop([0.0, 0.0])


def test_an_axis_without_force_limit_follows_its_impedance():
    """fd = inf (the default) on an axis: its integrators stay at 0 whatever the force,
    so it is the new impedance structure alone; the other axis is capped at fd."""
    ctrl = fi.ForceImpedanceController(T, fi.paper_impedance(2), KF=40.0)
    for _ in range(50):
        ctrl.step(x=0.0, v=0.0, fe=[150.0, 150.0], xd=1e-3, fd=[100.0, np.inf])
    state = ctrl.state
    assert state.u_push[1] == 0.0 and state.u_pull[1] == 0.0
    assert state.u_push[0] < 0.0  # the capped axis withdraws its reference


# -- the controller parameter file (ros2_control admittance names) ---------------------------
SIX = """controller = "force_impedance"
period = 0.002
[admittance]
mass = [200, 200, 200, 2, 2, 2]
stiffness = [1.8e5, 1.8e5, 1.8e5, 0, 0, 0]
damping = [1.2e4, 1.2e4, 1.2e4, 40, 40, 40]
[force_limit]
KF = [40, 40, 40, 0, 0, 0]
"""


def test_controller_file_builds_the_controller_it_describes(tmp_path):
    from forceimpedance.studies.controller_file import load_controller

    path = tmp_path / "ctrl.toml"
    path.write_text(SIX)
    ctrl = load_controller(path)
    free = fi.Impedance([200.0] * 3 + [2.0] * 3, [1.2e4] * 3 + [40.0] * 3,
                        [1.8e5] * 3 + [0.0] * 3, "x")  # fmt: skip
    direct = fi.ForceImpedanceController(2e-3, free, free, KF=[40.0] * 3 + [0.0] * 3)
    assert np.array_equal(ctrl.params, direct.params)
    # ros2_control's damping ratio: B = 2 zeta sqrt(M K); zeta = 1 at the paper's Md, Kd
    # gives the paper's Bd = 1.2e4 N s/m (a number of the paper, not of this code)
    path.write_text("[admittance]\nmass = 200\nstiffness = 1.8e5\ndamping_ratio = 1.0\n")
    assert load_controller(path).free.B[0] == pytest.approx(1.2e4, rel=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[admittance]\nmass = 2\nstiffness = 0\ndamping_ratio = 0.7\n",
         r"\[admittance\] damping_ratio gives no damping where stiffness is 0 \(axes \[0\]\)"),
        ("[admittance]\nmass = 2\nstiffness = 1\ndamping = 1\ndamping_ratio = 1\n",
         "gives damping and damping_ratio"),
        ("[admittance]\nmass = 2\nstiffness = 1\ndamping = 1\nspring = 3\n",
         r"unknown key 'spring'.*allowed"),
        ("[admittance]\nmass = 2\nstiffness = 0\ndamping = 1\n",
         r"\[admittance\] stiffness\[0\] = 0 \(no stiffness\) but the force loop"),
        ("controller = 'hybrid'\n[admittance]\nmass = 2\nstiffness = 1\ndamping = 1\n",
         "controller must be one of"),
        ("period = 0.002\n", r"needs an \[admittance\] section"),
    ],
)  # fmt: skip
def test_controller_file_errors_name_the_key(tmp_path, text, message):
    from forceimpedance.studies.controller_file import load_controller

    path = tmp_path / "ctrl.toml"
    path.write_text(text)
    with pytest.raises(fi.ParameterError, match=message):
        load_controller(path)


@pytest.mark.parametrize("key", ['loop = "robot"', 'law_file = "own.py"'])
def test_a_controller_file_refuses_the_scenario_only_keys(tmp_path, key):
    # loop and law_file are a scenario's keys; a controller file once took them, unused
    from forceimpedance.studies.controller_file import load_controller

    path = tmp_path / "ctrl.toml"
    path.write_text(f'controller = "force_impedance"\nperiod = 0.002\n{key}\n'
                    "[admittance]\nmass = 200.0\ndamping = 1.2e4\nstiffness = 1.8e5\n")
    name = key.split(" = ")[0]
    with pytest.raises(fi.ParameterError, match=f"unknown key '{name}'.*allowed: controller, "
                                             "period"):  # fmt: skip
        load_controller(path)

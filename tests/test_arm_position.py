"""The position interface's contact-loop model (analysis.arm_position's sampled model, with
MuJoCo's contact linearised) against the MuJoCo simulation: the step response at the
shipped settings, and the stability boundaries in KF (force at the limit) and in Bf (a fast
servo) from simulations on both sides. The points nearer the boundaries are `slow`
(benchmarks/arm_position_validation.py prints the full table of docs/arm.md)."""

import dataclasses
import functools
import json
import math

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("dm_control.third_party", reason="dm_control ships the Jaco model")

from forceimpedance.analysis import arm_position as ap  # noqa: E402
from forceimpedance.controllers.gains import PAPER_KF  # noqa: E402
from forceimpedance.errors import ParameterError  # noqa: E402
from forceimpedance.plants.arm import model as am  # noqa: E402
from forceimpedance.studies.scenario import load, simulate  # noqa: E402

KE = 2e6  # N/m, the arm scenarios' surface
T_STEP = 0.702  # s, the controller sample at which a stepped reference takes its new value
W600 = "arm.servo_bandwidth=600.0"


def _bf(v):
    return f"gains.Bf=[{v}, {v}, {v}, 40, 40, 40]"


def _press(extra: tuple, capped: bool, step: float):
    """A press at x = 0, position interface, no sensor noise: 0.5 mm above the surface at
    0.1 s to 0.3 mm into it at 0.5 s (49.5 N planned; touching at about 0.35 s), limit 100 N
    (impedance regime) or 20 N (capped); ``step`` added at T_STEP to the reference depth
    [m] or to the limit [N]."""
    if capped:
        prof = ["task.z_times=[0.1, 0.5]", "task.z=[-0.0005, 3e-4]",
                f"task.fd_times=[0.0, {T_STEP - 0.002}, {T_STEP}]",
                f"task.fd=[20.0, 20.0, {20.0 + step}]"]  # fmt: skip
    else:
        prof = [f"task.z_times=[0.1, 0.5, {T_STEP - 0.002}, {T_STEP}]",
                f"task.z=[-0.0005, 3e-4, 3e-4, {3e-4 + step}]", "task.fd=[100.0]"]  # fmt: skip
    run = load("arm_case1").with_overrides([
        "duration=1.0", "task.x_times=[0.0]", "task.x=[0.0]", "task.x_rates=[0.0]", *prof,
        "arm.interface=position", "arm.ft_noise=0.0", "arm.ft_torque_noise=0.0", *extra,
    ]).build()  # fmt: skip
    return run, simulate(run)


@functools.cache
def press(extra: tuple, capped: bool, step: float = 0.0):
    return _press(extra, capped, step)


@functools.cache
def contact(force: float):
    """MuJoCo's contact at a press of ``force`` [N] on the flat surface at x = 0."""
    run = load("arm_case1").build()
    flat = dataclasses.replace(run.surface, hump_height=0.0)
    return ap.linearise_contact(am.build_arm(run.arm, flat, run.rates.plant_dt), force / KE)


def model(run, capped: bool):
    return ap.loop_settings(run.contact, run.law.get("KF", PAPER_KF), run.arm, run.rates, capped)


def measured_step(extra: tuple, capped: bool, step: float, n: int):
    """The simulated step response: the stepped run's F/T reading (what the controller
    read) minus the unstepped run's, at the n controller samples after the step."""
    run, base = press(extra, capped)
    _, stepped = press(extra, capped, step)
    idx = np.searchsorted(base.t, T_STEP + (np.arange(n) + 1) * run.rates.controller_dt - 1e-9)
    return run, stepped.fe_meas_z[idx] - base.fe_meas_z[idx]


def rms_error(sim, pred):
    return float(np.sqrt(np.mean((sim - pred) ** 2) / np.mean(pred**2)))


def contact_opens(r, t0=0.75):
    """The contact force reaches zero after t0 (an oscillation growing to contact loss)."""
    return float(r.fe_z[r.t >= t0].min()) <= 0.0


def main_frequency(r, t0=0.6):
    """The largest FFT line of fe_z after t0 [Hz] (resolution 1 / 0.4 s = 2.5 Hz)."""
    y = r.fe_z[r.t >= t0]
    spec = np.abs(np.fft.rfft(y - y.mean()))
    return float(np.fft.rfftfreq(y.size, r.t[1] - r.t[0])[1 + np.argmax(spec[1:])])


def test_contact_linearisation_is_mujocos_soft_contact():
    """The linearised contact against MuJoCo's own constraint quantities read off the
    model (an independent computation): f = (B v + K I x + a) / (A + R) with solref's K, B,
    solimp's I (efc_KBIP), the regulariser R (efc_R) and A = J M^-1 J^T (efc_J); its static
    stiffness is the 2e6 N/m the surface was calibrated to (by a dynamic press), and its
    own inertia 1 / R. 1e-3: the depth difference's curvature (I varies with depth)."""
    import mujoco

    lin = contact(49.5)
    run = load("arm_case1").build()
    amod = am.build_arm(run.arm, dataclasses.replace(run.surface, hump_height=0.0), 5e-4)
    d = mujoco.MjData(amod.model)
    target = amod.origin + am.R_BASE_TASK @ np.array([0.0, 0.0, 49.5 / KE])
    d.qpos[:], _ = am.inverse_kinematics(amod, d, target, am.R_BASE_TASK, amod.robot.q_guess)
    mujoco.mj_forward(amod.model, d)
    k, b, imp, _ = d.efc_KBIP[0]
    m = np.zeros((6, 6))
    mujoco.mj_fullM(amod.model, d, m)
    jc = d.efc_J[:6]
    a = float(jc @ np.linalg.solve(m, jc))
    r = float(d.efc_R[0])
    assert lin.ka == pytest.approx(1.0 / (a + r), rel=1e-3)
    assert lin.kv == pytest.approx(b / (a + r), rel=1e-3)
    assert lin.kx == pytest.approx(k * imp / (a + r), rel=1e-3)
    assert lin.mass == pytest.approx(1.0 / a, rel=1e-3)
    assert lin.static_stiffness == pytest.approx(KE, rel=5e-3)  # calibration: 2e-3 spread
    assert lin.contact_mass == pytest.approx(1.0 / r, rel=1e-3)


def test_sampled_model_is_the_simulated_step_at_the_shipped_settings():
    """arm_case1/2's position interface (Bf 3e4, servo 150 rad/s), pressing at 49.5 N: a
    20 um step of the reference depth; the simulated force the controller reads follows
    the model's step response within 1 % rms over 0.25 s (measured 0.02 %; what is left
    is the contact's curvature in depth and the two Newton steps of the inverse
    kinematics). The idealised continuous model (rigid servo, spring contact) is
    nowhere near: its closed loop peaks differently."""
    run, sim = measured_step((_bf(3e4),), False, 2e-5, 125)
    pred = ap.position_step_response(contact(49.5), model(run, False), 125, xd_step=2e-5)
    assert rms_error(sim, pred) < 0.01
    # the servo pushes 20 um into a 2e6 N/m surface first (16 N), the admittance withdraws
    assert np.max(sim) == pytest.approx(np.max(pred), rel=0.01) and np.max(sim) > 10.0
    st = ap.position_stability(contact(49.5), model(run, False))
    assert st.stable and st.gain_margin > 5.0  # measured 10.7
    assert st.bf_boundaries == ()  # stable at every Bf in 1e2 .. 1e6 with this servo


def test_kf_boundary_with_the_force_at_its_limit():
    """Force capped at 20 N (the limited integrator active; Bf 3e4, servo 150 rad/s): the
    model puts the KF boundary at 103 1/s, a mode at 80 Hz. KF = 80 (stable side): the
    simulated response to a 2 N step of the limit is the model's within 1 % rms
    (measured 0.05 %), ringing at the model's 74 Hz. KF = 112 (unstable side, 9 % past
    the boundary): the simulation's force oscillates until the contact opens, near the
    model's 81.4 Hz (the limit cycle, with the contact opening each period, runs at
    77.5 Hz: 10 % tolerance, the FFT's lines are 2.5 Hz apart); the shipped KF = 40 is on
    the stable side with a gain margin of 2.2."""
    base = model(press((_bf(3e4),), True)[0], True)
    st = ap.position_stability(contact(20.0), base)
    ((kf_b, f_b),) = st.kf_boundaries
    assert 80.0 < kf_b < 130.0 and st.stable and st.gain_margin > 2.0
    lo, hi = st.stable_range("kf", 40.0)
    assert lo == 1.0 and hi == kf_b
    run, sim = measured_step((_bf(3e4), "gains.KF=80.0"), True, 2.0, 125)
    st80 = ap.position_stability(contact(20.0), model(run, True))
    pred = ap.position_step_response(contact(20.0), model(run, True), 125, fd_step=2.0)
    assert st80.stable and rms_error(sim, pred) < 0.01
    spec = np.abs(np.fft.rfft(sim - sim.mean(), 4096))
    f_sim = np.fft.rfftfreq(4096, run.rates.controller_dt)[np.argmax(spec)]
    assert f_sim == pytest.approx(st80.mode_hz, rel=0.05)  # 74.4 Hz by a fit
    run, r = press((_bf(3e4), "gains.KF=112.0"), True)
    st112 = ap.position_stability(contact(20.0), model(run, True))
    assert not st112.stable and contact_opens(r)
    assert main_frequency(r) == pytest.approx(st112.mode_hz, rel=0.10)
    assert not contact_opens(press((_bf(3e4), "gains.KF=80.0"), True)[1])


def test_bf_boundary_with_a_fast_servo():
    """With a 600 rad/s servo the contact damping matters: the model's boundary is
    Bf = 9.8e3 N s/m, a 47.7 Hz mode. Bf = 1.2e4 (stable side, damping ratio 0.02): the
    contact holds and the approach's ringing decays; Bf = 6e3 (unstable side): the force
    oscillates until the contact opens, at the model's frequency (FFT line within 5 %)."""
    run, stable = press((_bf(1.2e4), W600), False)
    st = ap.position_stability(contact(49.5), model(run, False))
    ((bf_b, f_b),) = st.bf_boundaries
    assert 6e3 < bf_b < 1.2e4 and st.stable
    assert f_b == pytest.approx(47.7, abs=0.5)
    assert not contact_opens(stable)
    y = stable.fe_z
    early = np.ptp(y[(stable.t > 0.6) & (stable.t < 0.7)])
    late = np.ptp(y[(stable.t > 0.9) & (stable.t < 1.0)])
    # the mode decays at 6 1/s: exp(-6 * 0.3) = 0.17 of the early ringing (0.5: margin;
    # measured 0.15, 0.20 with the plant step halved, a spread of 0.05: >= 3x)
    assert late < 0.5 * early
    run, unstable = press((_bf(6e3), W600), False)
    st6 = ap.position_stability(contact(49.5), model(run, False))
    assert not st6.stable and contact_opens(unstable)
    assert main_frequency(unstable) == pytest.approx(st6.mode_hz, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize(("extra", "capped", "stable"), [
    ((_bf(3e4), "gains.KF=95.0"), True, True),
    ((_bf(3e4), "gains.KF=130.0"), True, False),
    ((_bf(1.05e4), W600), False, True),
    ((_bf(9e3), W600), False, False),
])  # fmt: skip
def test_boundaries_near(extra, capped, stable):
    """Near each boundary (KF 95 and 130 about 103; Bf 1.05e4 and 9e3 about 9.8e3): the
    model's verdict is the simulation's; on the stable side the step response is the
    model's within 2 % rms (measured 0.25 and 0.41 %; the fitted modes are the model's,
    -17 and -2 1/s, benchmarks/arm_position_validation.py); on the unstable side the
    contact opens."""
    run, r = press(extra, capped)
    lin = contact(20.0 if capped else 49.5)
    st = ap.position_stability(lin, model(run, capped))
    assert st.stable == stable
    if stable:
        step = 2.0 if capped else 2e-6
        _, sim = measured_step(extra, capped, step, 125)
        kw = {"fd_step": step} if capped else {"xd_step": step}
        pred = ap.position_step_response(lin, model(run, capped), 125, **kw)
        assert rms_error(sim, pred) < 0.02
    else:
        assert contact_opens(r)


@pytest.mark.slow
def test_a_longer_controller_period():
    """Controller at 4 ms instead of 2 ms (a longer hold, more delay), force at the limit:
    the model's mode moves to 41 Hz with a damping ratio of 0.07 and the simulation's
    step response is the model's within 3 % rms (measured 1.9 %: the inverse kinematics'
    two Newton steps now follow twice the motion)."""
    extra = (_bf(3e4), "rates.controller_dt=4e-3")
    run, sim = measured_step(extra, True, 2.0, 63)
    st = model(run, True)
    pred = ap.position_step_response(contact(20.0), st, 63, fd_step=2.0)
    assert rms_error(sim, pred) < 0.03
    assert ap.position_stability(contact(20.0), st).mode_hz == pytest.approx(40.8, abs=0.5)


def test_the_idealised_models_miss_the_arm_and_the_contact():
    """What the sampled model adds, each in turn, at the paper's Bf 1.2e4 with the 150 rad/s
    servo: the idealised continuous model (rigid servo, spring) and the same loop sampled
    both put the loop near its boundary (gain margins 0.91 and 1.09); the arm's 35 kg
    against the servo raises it to 5, MuJoCo's contact inertia to 9.5 (the simulation:
    stable, test above)."""
    from forceimpedance.controllers.gains import Impedance
    from forceimpedance.plants.arm.params import ArmParams

    arm = ArmParams(interface="position")
    old = ap.position_loop_margins(KE, Impedance(200.0, 1.2e4, 1.8e5), arm, 2e-3, 1e-3)
    st = ap.LoopSettings(200.0, 1.2e4, 1.8e5, 40.0, 150.0, 1.0, 0.1, 200.0, 5e-4, 1e-3, 2e-3,
                         1.0)  # fmt: skip
    lin = contact(49.5)
    rigid = ap.position_stability(ap.spring_contact(KE, 1e12), st)
    spring = ap.position_stability(ap.spring_contact(KE, lin.mass), st)
    full = ap.position_stability(lin, st)
    assert old.gain_margin < 1.2 and rigid.gain_margin < 1.2
    assert 3.0 < spring.gain_margin < full.gain_margin


def test_guidance_for_a_scenario():
    """position_interface_stability on the shipped scenarios: both regimes stable, with
    the margins docs/arm.md quotes, and the stable ranges of Bf and KF around them."""
    run = load("arm_case2").with_overrides(["arm.interface=position"]).build()
    imp = ap.position_interface_stability(run)
    cap = ap.position_interface_stability(run, capped=True)
    assert imp.stable and cap.stable
    assert imp.stable_range("bf", 3e4) == (1e2, 1e6)
    lo, hi = cap.stable_range("kf", 40.0)
    assert lo == 1.0 and hi == pytest.approx(103.0, rel=0.02)
    assert cap.gain_margin == pytest.approx(2.25, rel=0.02)
    assert math.isfinite(cap.delay_margin_s) and cap.delay_margin_s > 3e-3  # 4.15 ms


def test_bad_input_is_rejected():
    with pytest.raises(ParameterError, match="depth"):
        ap.linearise_contact(None, -1e-5)
    with pytest.raises(ParameterError, match="bf"):
        ap.LoopSettings(200.0, -1.0, 1.8e5, 40.0, 150.0, 1.0, 0.1, 200.0, 5e-4, 1e-3, 2e-3)
    with pytest.raises(ParameterError, match="controller_dt"):
        ap.LoopSettings(200.0, 1.0, 1.8e5, 40.0, 150.0, 1.0, 0.1, 200.0, 5e-4, 1e-3, 2.5e-3)
    with pytest.raises(ParameterError, match="force"):
        ap.position_interface_stability(load("arm_case1").build(), force=0.0)
    with pytest.raises(ParameterError, match="name"):
        ap.position_stability(contact(49.5), model(load("arm_case1").build(), False)
                              ).stable_range("KF", 40.0)  # fmt: skip


# -- fic stability --plant arm -----------------------------------------------------------

ARM_CLI = ["stability", "--plant", "arm", "--scenario", "arm_case1",
           "--set", "arm.interface=position"]  # fmt: skip


@pytest.mark.parametrize(("kf", "status"), [(80.0, 0), (112.0, 3)])
def test_fic_stability_plant_arm_gives_the_simulations_verdict(kf, status, capsys):
    """The command's verdict on the force-limited press of test_kf_boundary_with_the_force
    _at_its_limit (20 N, Bf 3e4, servo 150 rad/s): KF = 80 stable (exit 0), KF = 112
    unstable (exit 3), as the MuJoCo simulations of the same settings are (the contact
    holds at 80, opens at 112: the cached runs of that test)."""
    from forceimpedance.cli import main

    _, r = press((_bf(3e4), f"gains.KF={kf}"), True)
    assert contact_opens(r) == (status == 3)  # what the simulation did
    code = main([*ARM_CLI, "--set", f"gains.KF={kf}", "--capped", "--force", "20", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == status and out["exit_status"] == status
    assert out["stable"] == (status == 0) and out["regime"] == "capped"
    ((kf_b, _),) = [(b["KF"], b["mode_hz"]) for b in out["kf_boundaries"]]
    assert 80.0 < kf_b < 112.0  # the boundary lies between them (103 1/s)
    assert "torque interface" in out["not_analysed"]


def test_fic_stability_plant_arm_text_says_what_it_analyses(capsys):
    from forceimpedance.cli import main

    assert main(ARM_CLI) == 0  # the shipped settings, impedance regime at 50 N
    text = capsys.readouterr().out
    assert "position interface" in text and "not analysed: the torque interface" in text
    assert text.strip().splitlines()[-1].startswith("verdict: stable")


@pytest.mark.parametrize(("argv", "message"), [
    (["stability", "--plant", "arm", "--scenario", "arm_case1"],  # chosen: no switch
     "arm.interface must be 'position' for --plant arm, "
     "got 'torque'"),
    ([*ARM_CLI, "--KF", "50"], "--KF applies to --plant 1dof or rcid"),
    ([*ARM_CLI, "--controller-rate", "1000"], "--set rates.controller_dt"),
    (["stability", "--plant", "arm", "--scenario", "case1"], "needs an arm scenario"),
    ([*ARM_CLI, "--force", "-3"], "--force must be > 0, got -3.0"),
    (["stability", "--capped"], "--capped applies to --plant arm"),
    (["design", "--plant", "arm"], "invalid choice: 'arm'"),
])  # fmt: skip
def test_fic_stability_plant_arm_bad_input_exits_2(argv, message, capsys):
    from forceimpedance.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:  # the parser's own errors
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err


def test_fic_stability_plant_arm_default_analyses_the_position_interface(capsys):
    """Without --scenario the default arm_case1 (torque interface, not modelled) is
    analysed through its position interface, and the output says so (it was refused)."""
    from forceimpedance.cli import main

    assert main(["stability", "--plant", "arm", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["interface"] == "position" and out["scenario"] == "arm_case1"
    assert "runs the torque interface, which is not modelled" in out["note"]
    assert main(["stability", "--plant", "arm", "--set", "arm.interface=position", "--json"]) == 0
    chosen = json.loads(capsys.readouterr().out)
    assert chosen["note"] is None  # asked for: no note
    assert chosen["spectral_radius"] == out["spectral_radius"]  # the same loop
    assert main(["stability", "--plant", "arm", "--set", "arm.interface=torque"]) == 2
    assert "arm.interface must be 'position'" in capsys.readouterr().err

"""The MuJoCo arm (Kinova Jaco of dm_control): the surface's realised stiffness, the
impedance and the cap against analysis on both interfaces, the F/T identification, what
compensation changes, determinism, and the command line. The full cases are `slow`."""

import functools
import json

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("dm_control.third_party", reason="dm_control ships the Jaco model")

from forceimpedance.cli import main  # noqa: E402
from forceimpedance.errors import ParameterError, SimulationError  # noqa: E402
from forceimpedance.plants.arm import model as am  # noqa: E402
from forceimpedance.plants.arm.params import ArmParams  # noqa: E402
from forceimpedance.plants.rcid.surface import ProfiledSurface  # noqa: E402
from forceimpedance.reports.reproduce import run_scenario  # noqa: E402
from forceimpedance.sim.arm import simulate_arm  # noqa: E402
from forceimpedance.studies.scenario import load, simulate  # noqa: E402

KE, KD = 2e6, 1.8e5  # N/m, the scenarios' surface and the paper's translational Kd
G = 9.81  # m/s^2, MuJoCo's gravity


def _short(interface: str, fd: float, compensate: bool = True, depth: float = 3e-4,
           duration: float = 1.8, extra: tuple = ()):  # fmt: skip
    """arm_case1 reduced to a press at x = 0: down from 3 mm above by 0.9 s, hold."""
    sc = load("arm_case1").with_overrides([
        f"duration={duration}", "task.x_times=[0.0]", "task.x=[0.0]", "task.x_rates=[0.0]",
        "task.z_times=[0.2, 0.9]", f"task.z=[-0.003, {depth}]", f"task.fd=[{fd}]",
        f"arm.interface={interface}", f"arm.compensate={'true' if compensate else 'false'}",
        *extra,
    ])  # fmt: skip
    return sc.build(), simulate(sc.build())


@functools.cache
def short(interface, fd, compensate=True):
    return _short(interface, fd, compensate)


def hold(r, t0=1.3):
    return float(r.fe_z[r.t >= t0].mean())


def test_surface_stiffness_is_tuned_to_2e6():
    """MuJoCo's soft contact, calibrated once at 20 N, is 2e6 N/m at other forces and along
    the path (a static press: mean constraint force over penetration)."""
    a = am.build_arm(ArmParams(), ProfiledSurface(stiffness=KE), 5e-4)
    for force, dx in ((10.0, 0.0), (80.0, 0.15)):
        k, f = am.press(a, force, dx=dx)
        assert f == pytest.approx(force, rel=1e-3)  # at rest: the contact carries the push
        assert k == pytest.approx(KE, rel=2e-3)  # measured spread 1e-4 over 10-40 N, 0-150 mm


def _static_stiffness(a, depth: float) -> float:
    """MuJoCo's own static stiffness of the contact with the tip held ``depth`` [m] into the
    flat surface at x = 0: ``K I / R`` from its constraint row (``efc_KBIP``, ``efc_R``), the
    force per depth at rest. Independent of :func:`press` and of its fit."""
    import mujoco as mj

    data = mj.MjData(a.model)
    target = a.origin + am.R_BASE_TASK @ np.array([0.0, 0.0, depth])
    q, res = am.inverse_kinematics(a, data, target, am.R_BASE_TASK, a.robot.q_guess)
    assert res < 1e-9
    data.qpos[:] = q
    mj.mj_forward(a.model, data)
    assert data.nefc == 1 and data.contact[0].dist == pytest.approx(-depth, rel=1e-6)
    k, _, imp = data.efc_KBIP[0, :3]
    return float(k * imp / data.efc_R[0])


@pytest.mark.parametrize(("ke", "damping"), [
    (1e4, 40.0), (1e5, 40.0), (1e6, 40.0), (1e7, 40.0),
    (1e4, 1000.0),  # the damping range's top: creep 25 times slower than the default's
    (1e5, 0.0),  # no damping: the contact rings through the whole press
])  # fmt: skip
def test_press_reads_soft_and_stiff_surfaces(ke, damping):
    """A 0.5 s, 20 N press reads the surface's configured stiffness from 1e4 to 1e7 N/m.
    Force over penetration at its end read 12.8 times a 1e4 N/m surface and 1.76 times a
    1e5 one: MuJoCo's contact is a spring beside a 5.3e4 N s/m damper (B / R), so under a
    constant force the depth creeps with the time constant 5.3 s at 1e4 N/m; the press now
    fits f = k x + c v + m a over the creep. The reference is MuJoCo's own constraint row
    at a shallow and at the press's depth (the spring is linear since the tip's solimp is
    depth-independent: it rose by 10 % over the 2 mm of a 20 N press on 1e4 N/m), so the
    check does not rest on the press the calibration also uses. 1e-3: measured within
    1.4e-4 over 1e4..1e7 N/m, 5..80 N, x = 0 and 150 mm, damping 0..1000 1/s (the fit
    leaves out J-dot qdot and the tool's tilt)."""
    a = am.build_arm(ArmParams(surface_damping=damping), ProfiledSurface(stiffness=ke), 5e-4)
    depth = 20.0 / ke
    for d in (2e-6, depth):  # the calibration's depth (20 N on 1.3e7 N/m) and the press's
        assert _static_stiffness(a, d) == pytest.approx(ke, rel=1e-3)
    k, f = am.press(a, 20.0)
    assert k == pytest.approx(ke, rel=1e-3)
    assert 0.6 * 20.0 < f < 1.2 * 20.0  # in contact, carrying the push (ringing at 0 1/s)


def test_surface_damping_range_is_where_mujocos_contact_holds():
    """The range's top, 1000 1/s, against the press with the check bypassed: MuJoCo's
    explicit contact damping is unstable at B plant_dt > 2 (4000 1/s at 0.5 ms); at 3800
    1/s the press stays on the surface, at 4200 1/s the contact throws the tool off."""
    arm, flat = ArmParams(), ProfiledSurface(stiffness=2e6)
    solimp = (arm.surface_impedance, arm.surface_impedance, 0.001, 0.5, 2.0)
    for damping, holds in ((3800.0, True), (4200.0, False)):
        a = am._assemble(arm, flat, (-1e3, -damping), solimp, 5e-4)
        if holds:
            assert am.press(a, 20.0)[1] == pytest.approx(20.0, rel=0.01)
        else:
            with pytest.raises(ParameterError, match="found no contact"):
                am.press(a, 20.0)
    ArmParams(surface_damping=1000.0)  # the top of the range is accepted
    for bad in (1000.5, -1.0):
        with pytest.raises(ParameterError, match=rf"arm.surface_damping must be .*got {bad!r}"):
            ArmParams(surface_damping=bad)
    # the same margin at a coarser plant step: 1000 1/s at 1 ms is B dt = 1, refused
    with pytest.raises(ParameterError, match=r"surface_damping x the plant step must be <= 0.5"):
        am.build_arm(ArmParams(surface_damping=1000.0), flat, 1e-3)


@pytest.mark.parametrize("interface", ["torque", "position"])
def test_flat_force_is_the_impedance_prediction(interface):
    """Below the limit (fd 100 N) the held force is Kd Ke / (Kd + Ke) times the reference
    depth: 49.54 N at 0.3 mm. 1 %: the F/T noise (0.1 N) averaged, MuJoCo's contact
    softness (measured 1e-4), the identified payload's error (< 0.02 N)."""
    run, r = short(interface, 100.0)
    prediction = KD * KE / (KD + KE) * 3e-4
    # spread 0.10 N (torque; 0.02 N position) over 4 seeds, 1 ulp of Ke and the plant step
    # halved, measured at 0.04 N from the prediction: the 0.50 N tolerance keeps >= 3x
    assert hold(r) == pytest.approx(prediction, rel=0.01)
    # the identification found the tool and the bias (1 kg; 2 N on the z channel)
    # mass: 0.9995 kg, spread 0.0012 kg over 4 seeds (1 ulp of Ke, half step: none): >= 3x
    assert r.meta["payload_mass_kg"] == pytest.approx(run.arm.tool_mass, rel=0.01)
    # bias: 1.985 N, spread 0.027 N over 4 seeds (1.985 .. 2.012 N; 1 ulp of Ke and the
    # half step move it by nothing): 0.1 N, one noise deviation of a sample, keeps 3x (0.05
    # N left less than 1.3x)
    assert r.meta["ft_bias"][2] == pytest.approx(run.arm.ft_bias, abs=0.1)


@pytest.mark.parametrize("interface", ["torque", "position"])
def test_cap_is_fd_after_taring_and_gravity_compensation(interface):
    """Pressed deeper than fd allows (49.5 N planned, fd 20 N): the limited integrator
    holds the measured force at fd, so after compensation the true force is fd within 1 %."""
    _, r = short(interface, 20.0)
    # 19.98 N (torque) and 19.96 N (position), spread 0.017 and 0.022 N over 4 seeds, 1 ulp
    # of Ke and the plant step halved: the 0.2 N tolerance keeps >= 3x
    assert hold(r) == pytest.approx(20.0, rel=0.01)


def test_without_compensation_the_bias_and_tool_weight_show():
    """Raw readings: the sensor's z (along the tool, pointing down) reads the tool's weight
    as -m g and the bias +2 N, so the limited integrator holds the *measured* force at fd
    and the true force at fd + m g - bias (27.81 N with fd 20 N); compensated, at fd
    (position interface: no force feedforward in the servo). 0.3 N: the noise averaged
    and the integrator's residual over the window."""
    run, raw = short("position", 20.0, compensate=False)
    offset = run.arm.tool_mass * G - run.arm.ft_bias
    assert hold(raw) == pytest.approx(20.0 + offset, abs=0.3)
    assert "payload_mass_kg" not in raw.meta
    _, comp = short("position", 20.0)
    assert hold(raw) - hold(comp) > 7.0


@pytest.mark.parametrize(
    ("name", "interface"), [("arm_case1", "torque"), ("arm_case2", "position")]
)
def test_every_arm_scenario_is_deterministic(name, interface):
    """Same seed, same run, bit for bit (0.6 s: the identification, the approach, every
    signal); each arm scenario, one interface each (both interfaces run in the others)."""
    sc = load(name).with_overrides(["duration=0.6", f"arm.interface={interface}"])
    a, b = simulate(sc.build()), simulate(sc.build())
    for sig in a.names:
        np.testing.assert_array_equal(a.signals[sig], b.signals[sig])


def test_position_loop_model():
    """The position interface's loop (analysis.arm_position): its DC gain is Ke / Kf (the
    servo's integral makes it exact at DC), and the contact damping of the scenarios (3e4)
    has more phase margin than the paper's (1.2e4). Not a validated stability boundary:
    docs/arm.md says where it and the simulation disagree."""
    from forceimpedance.analysis.arm_position import position_loop, position_loop_margins
    from forceimpedance.controllers.gains import Impedance

    loop = position_loop(KE, 200.0, 3e4, KD, 150.0, 1.0, 0.1, 200.0, 2.5e-3)
    assert float(np.real(loop(0.0))) == pytest.approx(KE / KD, rel=1e-9)
    arm = ArmParams(interface="position")
    paper = position_loop_margins(KE, Impedance(200.0, 1.2e4, KD), arm, 2e-3, 1e-3)
    ours = position_loop_margins(KE, Impedance(200.0, 3e4, KD), arm, 2e-3, 1e-3)
    assert ours.phase_margin_deg > paper.phase_margin_deg + 30.0
    _, r = short("position", 100.0)
    assert np.ptp(r.fe_z[r.t >= 1.3]) < 2.0  # held: noise only (0.1 N per sample, filtered)


def test_fault_bits_from_the_sensor_chain():
    """A 4 ms F/T dropout is reported as F_STALE (held sample, within max_age); a NaN
    reading as F_INVALID; a reading beyond arm.ft_range as F_FORCE_SAT. Each bit is read
    off the controller's output (fault_z), where the kernel put it."""
    import dataclasses

    from forceimpedance.kernels.controller import F_FORCE_SAT, F_INVALID, F_STALE
    from forceimpedance.sim.faults import Fault

    run, _ = short("torque", 100.0)
    faulty = dataclasses.replace(run, task=dataclasses.replace(run.task, duration=1.6), faults=(
        Fault("force_dropout", start=1.2, stop=1.204), Fault("force_nan", start=1.4, stop=1.402),
    ))  # fmt: skip
    r = simulate(faulty)
    bits = r.fault_z.astype(int)
    assert np.any(bits[(r.t >= 1.2) & (r.t < 1.21)] & F_STALE)
    assert np.any(bits[(r.t >= 1.4) & (r.t < 1.41)] & F_INVALID)
    assert not np.any(bits[r.t < 1.19])
    # a 30 N range above fd = 25 N (a range below fd is refused: it could not show the
    # limit being passed); the impact of the press overshoots it (about 60 N)
    capped, _ = short("torque", 25.0)
    small = dataclasses.replace(capped, arm=dataclasses.replace(capped.arm, ft_range=30.0))
    r = simulate(small)
    assert np.any(r.fault_z.astype(int) & F_FORCE_SAT)
    with pytest.raises(ParameterError, match=r"arm.ft_range \(30 N\) must exceed the largest fd"):
        simulate(dataclasses.replace(run, arm=dataclasses.replace(run.arm, ft_range=30.0)))


def test_torque_inner_loop_bandwidth_like_the_rcid():
    """The operational-space loop, measured as the RCID's (a multisine on the normal
    axis's acceleration reference, out of contact): with MuJoCo's own mass matrix and
    Jacobians the realised tip acceleration follows the reference within 6 % up to 150 Hz
    (no -3 dB point among the lines) and the other axes respond with under 5 %."""
    from forceimpedance.studies.bandwidth import measure_inner_loop

    resp = measure_inner_loop(load("arm_case1").build(), axes=[2])
    g = resp.gain[2, 2]
    assert np.all(np.abs(g - 1.0) < 0.06)
    assert resp.bandwidth_rad_s[2] == np.inf and resp.coupling[2] < 0.05


def test_arm_options_are_checked():
    with pytest.raises(ParameterError, match="arm.interface"):
        load("arm_case1").with_overrides(["arm.interface=velocity"])
    with pytest.raises(ParameterError, match="does not apply to plant"):
        load("case1").with_overrides(["arm.tool_mass=2.0"])
    with pytest.raises(ParameterError, match="surface.edge_x"):
        simulate(load("arm_case1").with_overrides(["surface.edge_x=0.1"]).build())
    # values beyond the arms' reach and payload used to end in ZeroDivisionError,
    # LinAlgError or a 45 GiB allocation; now one line naming the key
    for assignment in ("arm.tool_length=10", "arm.origin_z=1e3", "arm.tool_com=1e9",
                       "arm.tool_mass=1e30", "arm.ident_samples=1000000000"):  # fmt: skip
        key = assignment.split("=")[0]
        with pytest.raises(ParameterError, match=rf"{key} must be at most .* \(the arms'"):
            load("arm_case2").with_overrides([assignment])


@pytest.mark.parametrize(("assignments", "message"), [
    (["arm.tool_mass=1e-9"], "arm.tool_mass must be at least 0.01 kg (allowed 0.01 to 10 kg"),
    (["arm.tool_mass=1e6"], "arm.tool_mass must be at most 10 kg"),
    # a 1e6 rad/s servo used to print MuJoCo's "WARNING: Nan, Inf or huge value in CTRL"
    (["arm.interface=position", "arm.servo_bandwidth=1e6"],
     "arm.servo_bandwidth must keep the joint servo stable at its 1 ms period"),
    (["arm.torque_limit_scale=1e-6"], "arm.torque_limit_scale must let the joints hold the "
     "arm against gravity at the start pose"),
    (["arm.surface_damping=1e6"], "arm.surface_damping must be in [0, 1000] 1/s (MuJoCo's "
     "contact damping, integrated explicitly: unstable above 2/plant_dt"),
])  # fmt: skip
def test_absurd_arm_inputs_exit_2_with_one_line(assignments, message, tmp_path, capfd):
    """Physically absurd [arm] values through `fic run`: exit 2 (nothing run), one line
    on stderr naming the key, its value and what is allowed, no traceback and none of
    MuJoCo's own text."""
    # generic metrics: a 0.3 s run is too short for case 1's, refused before these checks
    sets = [a for x in ["duration=0.3", 'metrics.kind="generic"', *assignments]
            for a in ("--set", x)]  # fmt: skip
    code = main(["run", "arm_case1", *sets, "--out", str(tmp_path)])
    out, err = capfd.readouterr()
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    value = float(assignments[-1].split("=")[1])
    assert message in lines[0] and f"got {value!r}" in lines[0]
    assert "WARNING" not in out + err and "Traceback" not in err


def test_servo_limit_is_the_simulations(monkeypatch):
    """check_servo's limit (the servo's sampled loop in free space, 895 rad/s at 1 ms)
    against the simulation with the check lifted: 850 rad/s holds the arm 3 mm above the
    surface for 0.3 s, 950 rad/s diverges within it."""
    limit = None
    try:
        am.check_servo(ArmParams(interface="position", servo_bandwidth=1e4), 1e-3, 5e-4)
    except ParameterError as exc:
        limit = float(str(exc).split("stable up to ")[1].split(" rad/s")[0])
    assert limit is not None and 850.0 < limit < 950.0
    monkeypatch.setattr(am, "check_servo", lambda *a: None)  # the simulation's own verdict
    for wn, diverges in ((850.0, False), (950.0, True)):
        run = load("arm_case1").with_overrides([
            "duration=0.3", "arm.interface=position", f"arm.servo_bandwidth={wn}"]).build()
        if diverges:
            with pytest.raises(SimulationError):
                simulate(run)
        else:
            assert np.abs(simulate(run).fe_z).max() == 0.0  # still above the surface


def test_a_mujoco_warning_stops_the_run_in_one_line(capfd):
    """A huge acceleration reference (1e12 m/s^2 from 20 ms, through ``inject``) makes
    MuJoCo warn of a huge control and ignore it; the run stops there with one line, and
    MuJoCo's text reaches neither stderr nor a MUJOCO_LOG.TXT."""
    run = load("arm_case1").with_overrides(["duration=0.1"]).build()
    inject = np.zeros((50, 6))
    inject[10:, 2] = 1e12
    with pytest.raises(SimulationError) as info:
        simulate_arm(run, inject=inject)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("arm run stopped at t=0.0200 s: MuJoCo warned: "
                                               "Nan, Inf or huge value in CTRL")  # fmt: skip
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_a_mujoco_text_nobody_checked_is_one_warning(tmp_path, monkeypatch, capfd):
    import mujoco

    monkeypatch.chdir(tmp_path)
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint name="j"/><geom size="0.1"/></body></worldbody>'
        '<actuator><motor joint="j"/></actuator></mujoco>')  # fmt: skip
    data = mujoco.MjData(model)
    data.ctrl[0] = np.nan
    with pytest.warns(RuntimeWarning, match=r"^MuJoCo: Nan, Inf or huge value in CTRL"):
        with am.mujoco_messages():
            mujoco.mj_step(model, data)
    with pytest.raises(ParameterError, match="here: MuJoCo warned: Nan, Inf or huge value"):
        am.check_warnings(data, "here", ParameterError)
    assert capfd.readouterr() == ("", "") and not list(tmp_path.iterdir())
    assert mujoco.get_mju_user_warning() is None  # the handler put back


def test_fic_run_on_the_arm(tmp_path, capsys):
    """`fic run` on an arm scenario file (plant = "arm", generic metrics): CSV, plot,
    metrics JSON."""
    path = tmp_path / "press.toml"
    path.write_text(
        'plant = "arm"\nduration = 1.2\n[task]\nz_times = [0.2, 1.0]\nz = [-0.002, 3e-4]\n'
        'fd = [100.0]\n[arm]\ninterface = "position"\n'
    )
    assert main(["run", str(path), "--out", str(tmp_path), "--every", "10"]) == 0
    m = json.loads((tmp_path / "press_metrics.json").read_text())
    assert m["force_max_N"] > 20.0  # in contact by the end
    assert (tmp_path / "press.png").stat().st_size > 0


# -- the full cases: the acceptance -------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("interface", ["torque", "position"])
def test_arm_case1_acceptance(interface):
    _, run, _, m = run_scenario("arm_case1", [f"arm.interface={interface}"])
    fd = run.task.fd.values[0]
    assert m["hump_force_max_N"] <= 1.15 * fd
    assert m["flat_force_error_pct"] <= 5.0
    assert abs(m["cap_error_pct"]) <= 1.0
    assert m["orientation_error_max_mrad"] <= 1.0  # the bound docs/arm.md states


@pytest.mark.slow
@pytest.mark.parametrize(("interface", "excess_mm"), [("torque", 0.1), ("position", 0.1)])
def test_arm_case2_acceptance(interface, excess_mm):
    _, _, _, m = run_scenario("arm_case2", [f"arm.interface={interface}"])
    assert m["force_rms_error_pct"] <= 5.0
    assert m["position_excess_max_mm"] <= excess_mm

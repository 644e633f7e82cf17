"""The RCID against MuJoCo: the same multibody system written as MJCF
(:mod:`forceimpedance.plants.rcid.mjcf`), its accelerations and its steady contact force.

Needs the optional ``mujoco`` package (skipped without it). What the figures are and what
limits them: docs/rcid.md, "Cross-check against MuJoCo".
"""

import ast
from pathlib import Path

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.plants.rcid import mjcf
from forceimpedance.plants.rcid.device import RCID, platform_from_rotvec, platform_pose, wxyz
from forceimpedance.plants.rcid.params import MassProperties, RCIDParams
from forceimpedance.sim.rcid_mujoco import LOOP_OPTIONS, SHORT_CASE1, simulate_rcid_on_mujoco

mujoco = pytest.importorskip("mujoco")


def test_generator_imports_mujoco_only_when_compiling():
    # MuJoCo is an optional extra: the module's top level (what ``import`` runs) must not
    # import it, only the functions that compile or drive a model (parsed, not imported:
    # this process has MuJoCo loaded already).
    tree = ast.parse(Path(mjcf.__file__).read_text())
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    names = [a.name for n in top for a in n.names] + [
        n.module for n in top if isinstance(n, ast.ImportFrom)
    ]
    assert not [n for n in names if n and n.split(".")[0] == "mujoco"]
    inside = {f.name for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)
              and any(isinstance(n, ast.Import) and n.names[0].name == "mujoco"
                      for n in ast.walk(f))}  # fmt: skip
    assert inside == {"build_model", "set_state", "rigid_acceleration"}


def test_options_reject_bad_values():
    with pytest.raises(fi.ParameterError, match="integrator must be one of"):
        mjcf.MujocoOptions(integrator="leapfrog")
    with pytest.raises(fi.ParameterError, match="solimp must be 5 values"):
        mjcf.MujocoOptions(solimp=(0.9, 1.0, 1e-3, 0.5, 2.0))
    with pytest.raises(fi.ParameterError, match="solref must be 2 positive values"):
        mjcf.MujocoOptions(solref=(-1.0, 1.0))
    with pytest.raises(fi.ParameterError, match="timestep"):
        mjcf.MujocoOptions(timestep=0.0)


def test_compiled_model_has_the_devices_bodies():
    params = RCIDParams(mass=MassProperties(platform_mass=1.7, upper_leg_com=0.035))
    model = mjcf.build_model(params)
    m = params.mass
    assert (model.nq, model.nv, model.nu, model.neq) == (7 + 18, 6 + 18, 6, 6)
    platform = model.body("platform")
    assert platform.mass[0] == m.platform_mass
    np.testing.assert_allclose(platform.inertia, m.platform_inertia, rtol=1e-12)
    np.testing.assert_allclose(platform.ipos, 0.0, atol=1e-15)  # P's origin is the CoM
    lengths = RCID(params).home_lengths
    for i in range(6):
        lower, upper = model.body(f"leg{i}_lower"), model.body(f"leg{i}_upper")
        assert (lower.mass[0], upper.mass[0]) == (m.lower_leg_mass, m.upper_leg_mass)
        assert lower.ipos[2] == pytest.approx(m.lower_leg_com, abs=1e-15)
        assert upper.ipos[2] == pytest.approx(lengths[i] - m.upper_leg_com, abs=1e-15)
        assert model.joint(f"leg{i}_slide").id == model.actuator(f"leg{i}").trnid[0]
        assert model.dof_damping[model.joint(f"leg{i}_slide").dofadr[0]] == m.leg_damping
    assert model.opt.gravity[2] == params.gravity


@pytest.fixture(scope="module")
def device():
    return RCID()


def random_state(dev, rng, speed=1.0):
    """A pose within the legs' stroke, a twist of up to 0.1 m/s and 1 rad/s per axis times
    ``speed``, and leg forces of up to 50 N."""
    pose = platform_from_rotvec(dev.home.position + rng.uniform(-1, 1, 3) * 8e-3,
                            rng.uniform(-1, 1, 3) * 0.05)  # fmt: skip
    v = speed * rng.uniform(-1, 1, 3) * 0.1
    w = speed * rng.uniform(-1, 1, 3) * 1.0
    return pose, v, w, rng.uniform(-1, 1, 6) * 50.0


def worst_relative_error(dev, params, options, rng, n, speed):
    model = mjcf.build_model(params, options)
    data = mujoco.MjData(model)
    worst = 0.0
    for _ in range(n):
        pose, v, w, f = random_state(dev, rng, speed)
        closure = mjcf.set_state(model, data, params, pose.position, wxyz(pose), v, w)
        assert closure < 1e-12  # the legs' joints close every loop at the pose
        mjcf.set_leg_force(model, data, f)
        mujoco.mj_forward(model, data)
        ours = dev.acceleration(pose, v, w, leg_force=f)
        theirs = mjcf.platform_acceleration(data)
        worst = max(worst, np.linalg.norm(theirs - ours) / np.linalg.norm(ours))
    return worst


@pytest.mark.parametrize("speed", [0.0, 1.0, 10.0])
def test_platform_acceleration_matches_mujoco(device, rng, speed):
    # MuJoCo's loop closures are soft: at a state that satisfies them, its solution keeps
    # (1 - dmax) of the closures' unconstrained acceleration, 1e-4 at the largest impedance
    # MuJoCo allows (0.9999). Measured: 5.6e-5 at every speed (docs/rcid.md), so 1e-4 is
    # the bound of that softness, well inside the 1e-3. Speeds up to 1 m/s and
    # 10 rad/s check the velocity terms (Coriolis, centripetal, the legs' swing).
    worst = worst_relative_error(device, device.params, mjcf.MujocoOptions(), rng, 10, speed)
    assert worst < 1e-4


def test_error_scales_with_constraint_softness(device):
    # The same states at dmax = 0.99 and 0.9999: the error is (1 - dmax) times a factor of
    # the device, so it falls 100-fold (within 2 %: the factor is the same to round-off).
    errs = [
        worst_relative_error(
            device,
            device.params,
            mjcf.MujocoOptions(solimp=(d, d, 1e-3, 0.5, 2.0)),
            np.random.default_rng(7),
            5,
            1.0,
        )  # fmt: skip
        for d in (0.99, 0.9999)
    ]
    assert errs[0] / errs[1] == pytest.approx(100.0, rel=0.02)


def test_exact_constrained_solve_of_mujoco_terms_matches_to_round_off(device, rng):
    # An independent rigid solution from MuJoCo's own multibody terms: its mass matrix and
    # bias forces of the open tree, the closures' Jacobian G and G' qdot by central
    # differences along the motion, solved as one KKT system (hard constraints). What is
    # left is the legs' axial inertia, which the project's model does not have (1e-9 kg m^2
    # gives 9e-10 relative, linear in it): 1e-8 bounds it and the differencing error.
    params = device.params
    model = mjcf.build_model(params)
    data = mujoco.MjData(model)
    for _ in range(5):
        pose, v, w, f = random_state(device, rng, 1.0)
        mjcf.set_state(model, data, params, pose.position, wxyz(pose), v, w)
        mjcf.set_leg_force(model, data, f)
        mujoco.mj_forward(model, data)
        rigid = mjcf.rigid_acceleration(model, data)
        ours = device.acceleration(pose, v, w, leg_force=f)
        assert np.linalg.norm(rigid - ours) / np.linalg.norm(ours) < 1e-8


def test_mass_distribution_of_the_legs_matters(rng):
    # The comparison can fail: MuJoCo with the upper leg's centre of mass moved by 5 mm
    # (40 -> 45 mm behind the platform joint) against the project's model with 40 mm.
    dev = RCID()
    moved = RCIDParams(mass=MassProperties(upper_leg_com=0.045))
    worst = worst_relative_error(dev, moved, mjcf.MujocoOptions(), rng, 5, 1.0)
    assert worst > 1e-3


# -- the steady contact force of case 1's flat part, in closed loop -------------------------


def flat_forces(dac_bits):
    """The steady force of SHORT_CASE1 (case 1 up to its flat part, shortened; at rest in
    contact from 0.4 s, the force averaged over the last 0.1 s of 1.3 s) from the project's
    run and from MuJoCo's plant (:func:`simulate_rcid_on_mujoco`, ``LOOP_OPTIONS``)
    [N], the impedance prediction Kd Ke/(Kd + Ke) 0.3 mm [N], and the run."""
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    run = scenario.load("case1").with_overrides(
        [*SHORT_CASE1, f"actuators.dac_bits={dac_bits}"]).build()  # fmt: skip
    res = simulate_rcid(run)
    ours = res.signals["fe_z"][res.signals["t"] >= 1.2].mean()
    times, force = simulate_rcid_on_mujoco(run, LOOP_OPTIONS)
    theirs = force[times >= 1.2].mean()
    kd, ke = run.contact.K[2], run.surface.stiffness
    return ours, theirs, kd * ke / (kd + ke) * run.task.z.values[1], run


def test_case1_flat_force_on_mujoco_matches_the_project():
    # With a fine DAC (32 bits) the steady state is a static equilibrium, where MuJoCo's
    # soft closures cost nothing but a 1e-9 m stretch: measured 3e-6 relative (the inner
    # loop's residual acceleration, ~1e-6 m/s^2, times Md). 1e-4 (0.01 %, within the
    # issue's 0.5 %) leaves room for the solver's tolerance.
    ours, theirs, prediction, _ = flat_forces(32)
    assert theirs == pytest.approx(ours, rel=1e-4)
    assert ours == pytest.approx(prediction, rel=1e-4)  # 49.54 N


def test_case1_flat_force_with_the_16_bit_dac_lies_in_its_dead_band():
    # The device's 16-bit DAC moves each leg command in steps q = 7.6 mN. At rest the
    # commands are constant, so the acceleration a the inner loop asks for may be anything
    # that moves no command by q/2: |(J^-T M a)_i| <= q/2. The plants hold still all the
    # same, and the controller's virtual mass turns that a into force: the steady force
    # can sit anywhere within Md q/2 sum_i |(M^-1 J^T)_zi| of the prediction (1.8 N here),
    # and where depends on the path. Measured: MuJoCo 0.72 % below the project here, from
    # -0.24 % to +0.24 % with other MuJoCo steps and a slower approach (docs/rcid.md), so
    # the 0.5 % holds only without the dead band (the test above).
    ours, theirs, prediction, run = flat_forces(16)
    dev = RCID(run.device)
    pen = ours / run.surface.stiffness  # the tip below the surface at rest [m]
    pose = platform_pose(dev.home.position + [0.0, 0.0, pen - run.task.z.values[0]],
                         wxyz(dev.home))
    mass, _, _, jac, _ = dev.terms(pose, np.zeros(3), np.zeros(3))
    act = run.device.actuators
    q = 2.0 * act.force_max / 2**act.dac_bits
    band = run.contact.M[2] * q / 2 * np.abs(np.linalg.solve(mass, jac.T)[2]).sum()
    assert 1.0 < band < 3.0  # N, the band is wide (about 1.8 N)
    assert abs(ours - prediction) <= band
    assert abs(theirs - prediction) <= band

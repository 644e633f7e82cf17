"""Batched 1-dof simulation: every member equals the single run, bit for bit."""

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.sim.batch import Member, simulate_1dof_batch


def make_members(rng, n):
    out = []
    for _ in range(n):
        imp = fi.Impedance(200.0, rng.uniform(8e3, 1.6e4), rng.uniform(1e5, 3e5))
        c = fi.ForceImpedanceController(2e-3, imp, KF=rng.uniform(5.0, 40.0))
        ke = 10 ** rng.uniform(4, 6.5)
        depth = rng.uniform(0.1e-3, 3e-3)
        xd = fi.Waypoints((0.0, 0.5, 1.0, 1.4), (-1e-3, depth, depth, -1e-3))
        out.append(Member(c, fi.ElasticSurface(ke, damping=rng.uniform(0, 100)), xd,
                          fd=rng.uniform(20.0, 150.0)))  # fmt: skip
    return out


@pytest.mark.parametrize("inner", [fi.InnerLoop("ideal"), fi.InnerLoop("second_order", 400.0)])
def test_each_member_is_bit_identical_to_the_single_run(rng, inner):
    members = make_members(rng, 12)
    rates = fi.Rates()
    batch = simulate_1dof_batch(members, 1.6, rates, inner)
    per = rates.plant_per_inner * rates.inner_per_controller
    for k, m in enumerate(members):
        m.controller.reset()
        single = fi.simulate_1dof(m.controller, m.surface, m.xd, m.fd, 1.6, rates, inner)
        np.testing.assert_array_equal(batch.x[k], single.x[::per])
        np.testing.assert_array_equal(batch.fe[k], single.fe[::per])
        np.testing.assert_array_equal(batch.acc_ref[k], single.acc_ref[::per])
        np.testing.assert_array_equal(batch.u_push[k], single.u_push[::per])
    assert np.ptp(batch.fe.max(axis=1)) > 10.0  # the members really differ


def test_batch_validates_its_members():
    c = fi.ForceImpedanceController(1e-3, fi.paper_impedance(1))
    with pytest.raises(fi.ParameterError, match=r"members\[0\].controller period"):
        simulate_1dof_batch([Member(c, fi.ElasticSurface(2e6), 0.0)], 0.1)
    with pytest.raises(fi.ParameterError, match="at least one run"):
        simulate_1dof_batch([], 0.1)


def test_rcid_batch_members_equal_single_runs():
    from forceimpedance.sim.rcid import simulate_rcid, simulate_rcid_batch
    from forceimpedance.studies import scenario

    base = scenario.load("case2")
    runs = [
        base.with_overrides(["duration=3.0"] + extra).build()
        for extra in (["seed=1"], ["seed=2", "surface.stiffness=5e5"], ["gains.KF=20.0"])
    ]
    batch = simulate_rcid_batch(runs, rec_every=10)
    for run, got in zip(runs, batch, strict=True):
        single = simulate_rcid(run, rec_every=10)
        assert len(single) == 300
        for name in single.names:
            np.testing.assert_array_equal(got.signals[name], single.signals[name])
    assert not np.array_equal(batch[0].fe_meas_z, batch[1].fe_meas_z)  # other seed, other noise


def test_rcid_batch_needs_shared_rates():
    from forceimpedance.sim.rcid import simulate_rcid_batch
    from forceimpedance.studies import scenario

    a = scenario.load("case2").with_overrides(["duration=1.0"]).build()
    b = scenario.load("case2").with_overrides(["duration=2.0"]).build()
    with pytest.raises(fi.ParameterError, match=r"runs\[1\] differs from runs\[0\] in n_inner"):
        simulate_rcid_batch([a, b])


def test_members_sharing_references_equal_their_single_runs():
    # the batch samples a shared reference once and shares its rows; members mixing shared
    # and own profiles, surface offsets, sensor noise and fd given as a number, a profile or
    # not at all must still each give the single run's bits
    imp = fi.paper_impedance(1)
    shared = fi.Waypoints((0.0, 0.5, 1.0), (-1e-3, 2e-3, 2e-3))
    hump = fi.Waypoints((0.0, 0.6, 0.7, 0.8), (0.0, 0.0, -3e-4, 0.0))
    f_prof = fi.Waypoints((0.0, 0.8), (60.0, 120.0))
    sensor = fi.ForceSensor(noise=0.5, resolution=0.1, range=1e3, seed=4)
    specs = [
        (shared, 100.0, fi.ElasticSurface(2e5), None),
        (shared, 100.0, fi.ElasticSurface(3e5, offset=hump), None),
        (shared, f_prof, fi.ElasticSurface(2e5), sensor),
        (fi.Waypoints((0.0, 1.0), (-1e-3, 1e-3)), f_prof, fi.ElasticSurface(2e5, position=1e-4),
         None),
        (shared, np.inf, fi.ElasticSurface(2e5), sensor),
        (5e-4, 80.0, fi.ElasticSurface(1e6), None),
    ]  # fmt: skip
    members = [Member(fi.ForceImpedanceController(2e-3, imp, KF=20.0), s, x, f, force_sensor=fs)
               for x, f, s, fs in specs]  # fmt: skip
    inner = fi.InnerLoop("ideal")
    batch = simulate_1dof_batch(members, 1.2, inner_loop=inner)
    per = fi.Rates().plant_per_inner * fi.Rates().inner_per_controller
    for k, m in enumerate(members):
        m.controller.reset()
        single = fi.simulate_1dof(m.controller, m.surface, m.xd, m.fd, 1.2, inner_loop=inner,
                                  force_sensor=m.force_sensor)  # fmt: skip
        for name in ("x", "fe_meas", "acc_ref", "x_ref", "u_push"):
            np.testing.assert_array_equal(getattr(batch, name)[k], getattr(single, name)[::per])
        if m.surface.offset is None:
            np.testing.assert_array_equal(batch.fe[k], single.fe[::per])
        else:
            # the single run records the force at the plant's instants, whose times (and so
            # the moving surface's position) differ from the controller instants' in the last
            # bit; the state and what the controller measured are equal above
            np.testing.assert_allclose(batch.fe[k], single.fe[::per], rtol=1e-12, atol=1e-12)
        # the references at the controller instants (the single run records them at the
        # plant's instants, whose times differ in the last bit)
        xd = m.xd if isinstance(m.xd, fi.Waypoints) else fi.Constant(m.xd)
        np.testing.assert_array_equal(batch.xd[k], xd.sample(batch.t)[0])
        fd = m.fd.sample(batch.t)[0] if isinstance(m.fd, fi.Waypoints) else np.full(600, m.fd)
        np.testing.assert_array_equal(batch.fd[k], fd)
    assert batch.xd.shape == batch.fe.shape == (len(members), 600)


def test_batch_names_the_member_with_a_bad_force_limit():
    imp = fi.paper_impedance(1)
    ok = Member(fi.ForceImpedanceController(2e-3, imp), fi.ElasticSurface(2e5), 0.0, 50.0)
    neg = fi.Waypoints((0.0, 0.5), (10.0, -5.0))
    bad = Member(fi.ForceImpedanceController(2e-3, imp), fi.ElasticSurface(2e5), 0.0, neg)
    with pytest.raises(fi.ParameterError, match=r"members\[2\]\.fd must be >= 0, got -"):
        simulate_1dof_batch([ok, ok, bad, bad], 1.0)
    small = Member(fi.ForceImpedanceController(2e-3, imp), fi.ElasticSurface(2e5), 0.0, 50.0,
                   force_sensor=fi.ForceSensor(range=40.0))  # fmt: skip
    with pytest.raises(fi.ParameterError, match=r"members\[1\]\.force_sensor\.range \(40 N\)"):
        simulate_1dof_batch([ok, small], 1.0)

"""Sensor and actuator faults: detected, reported in the fault bits, a documented safe
command held, recovery when valid data returns; on the 1-dof plant and on the RCID."""

import dataclasses

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.errors import ParameterError
from forceimpedance.kernels import controller as k
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.sim.faults import Fault
from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.studies import scenario

T = 2e-3
PER = 20  # plant steps per controller period (0.1 ms plant, 2 ms controller)
RATES = fi.Rates(1e-4, 1e-3, T)
IMP = fi.paper_impedance(1)
FD = 50.0
# approach to 1 mm inside a 2e6 N/m surface: the impedance would press 165 N, fd caps at 50
XD = fi.Waypoints((0.2, 1.0), (-0.002, 0.001))


def run(faults=(), sensor=None, inner=None, fd=FD, duration=3.0, xd=XD):
    c = fi.ForceImpedanceController(T, IMP, KF=40.0)
    return fi.simulate_1dof(c, fi.ElasticSurface(2e6), xd, fd=fd, duration=duration,
                            rates=RATES, inner_loop=inner or fi.InnerLoop("ideal"),
                            force_sensor=sensor, faults=faults)  # fmt: skip


def ctrl(r, name):
    """A signal at the controller instants (held values recorded per plant step)."""
    return r.signals[name][::PER]


@pytest.fixture(scope="module")
def clean():
    return run()


def steps_in(r, t0, t1):
    tc = ctrl(r, "t")
    return np.flatnonzero((tc >= t0 - 1e-9) & (tc < t1 - 1e-9))


def fault_bits(r):
    """Fault bits of each controller step (the record holds them from the step on)."""
    return ctrl(r, "fault").astype(int)


@pytest.mark.parametrize("kind, bit", [("force_nan", k.F_INVALID), ("force_inf", k.F_INVALID),
                                       ("position_nan", k.F_INVALID)])  # fmt: skip
def test_short_invalid_measurement_holds_then_recovers(clean, kind, bit):
    r = run([Fault(kind, 2.0, 2.006)])  # three samples
    bits = fault_bits(r)
    idx = steps_in(r, 2.0, 2.006)
    assert idx.size == 3
    assert np.all(bits[idx] & bit) and not np.any(bits[idx] & k.F_DROPOUT)
    assert np.all(np.delete(bits, idx) == 0)
    acc = ctrl(r, "acc_ref")
    assert np.all(acc[idx] == acc[idx[0] - 1])  # the last valid command, held
    # recovered: the force back at the limit, as without the fault (0.5 %)
    assert abs(r.fe[-1] - clean.fe[-1]) < 0.005 * FD


@pytest.mark.parametrize("kind", ["force_nan", "force_dropout"])
def test_long_fault_is_a_dropout_and_brakes_to_rest(clean, kind):
    r = run([Fault(kind, 2.0, 2.05)])  # 25 samples, more than max_age = 5
    bits = fault_bits(r)
    idx = steps_in(r, 2.0, 2.05)
    first = k.F_INVALID if kind == "force_nan" else k.F_STALE
    assert np.all(bits[idx[:5]] == first)  # ridden through for max_age samples
    assert np.all(bits[idx[5:]] == first + k.F_DROPOUT)  # then the safe stop
    v = ctrl(r, "v")
    acc = ctrl(r, "acc_ref")
    np.testing.assert_allclose(acc[idx[5:]], -(1.2e4 / 200.0) * v[idx[5:]], rtol=1e-12)
    # the force never passes the limit (2 %) while the sensor is out, nor after
    m = r.t >= 2.0
    assert r.fe[m].max() <= 1.02 * FD
    assert np.all(bits[idx[-1] + 1 :] == 0)  # cleared when data return
    assert abs(r.fe[-1] - clean.fe[-1]) < 0.005 * FD


@pytest.mark.parametrize("controller", ["force_impedance", "force_impedance_adaptive"])
def test_a_law_that_keeps_overflowing_reaches_the_safe_stop(controller):
    """Finite inputs so large that the law overflows (x = 1e308 against xd = -1e308: Kx (xd - x)
    is -inf) are F_INVALID with the outputs held, as an invalid input is; held for more than
    max_age periods in a row they are a dropout, the safe stop, like invalid data (before,
    the valid inputs reset the age every period and the held command went on for good);
    valid inputs that the law can take clear it."""
    from forceimpedance.controllers import build_controller

    c = build_controller(controller, T, fi.paper_impedance(1))
    c.step(x=0.0, v=1e-3, fe=0.0, xd=1e-3, fd=FD)
    faults = [int(c.step(x=1e308, v=1e-3, fe=0.0, xd=-1e308, fd=FD).fault[0])
              for _ in range(8)]  # fmt: skip
    assert faults[:5] == [k.F_INVALID] * 5  # ridden through for max_age = 5 periods
    assert all(f == k.F_INVALID + k.F_DROPOUT for f in faults[5:])  # then the safe stop
    assert float(c.output.acc_ref[0]) == pytest.approx(-(1.2e4 / 200.0) * 1e-3, rel=1e-12)
    assert int(c.step(x=0.0, v=0.0, fe=0.0, xd=1e-3, fd=FD).fault[0]) == 0


def test_short_dropout_is_ridden_through(clean):
    r = run([Fault("force_dropout", 2.0, 2.006)])
    bits = fault_bits(r)
    idx = steps_in(r, 2.0, 2.006)
    assert np.all(bits[idx] == k.F_STALE)
    assert np.all(np.delete(bits, idx) == 0)
    assert abs(r.fe[-1] - clean.fe[-1]) < 0.005 * FD


def test_force_sensor_saturation_is_reported():
    """A 60 N sensor on a 50 N limit: the impact passes its range; the clipped reading is
    flagged, the loop keeps withdrawing, the force settles at the limit."""
    xd = fi.Waypoints((0.2, 0.45), (-0.002, 0.001))  # fast approach: an impact above 60 N
    r = run(sensor=ForceSensor(range=60.0), xd=xd)
    bits = fault_bits(r)
    sat = (bits & k.F_FORCE_SAT) != 0
    assert sat.any() and np.all(bits[~sat] == 0)
    assert np.all(ctrl(r, "fe")[sat] >= 60.0 - 1e-9)  # flagged exactly when at the range
    assert abs(r.fe[-1] - FD) < 0.005 * FD


def test_sensor_range_must_exceed_the_limit():
    with pytest.raises(ParameterError, match=r"force_sensor.range \(50 N\) must exceed"):
        run(sensor=ForceSensor(range=50.0))


def test_actuator_saturation_freezes_the_integrators():
    """fd steps from 50 to 20 N: the force loop withdraws faster than 0.05 m/s^2 allows;
    while the actuators saturate the push integrator is frozen (no windup) and the force
    still reaches the new limit."""
    fd = fi.Waypoints((0.0, 1.8, 1.82), (50.0, 50.0, 20.0))
    r = run(inner=fi.InnerLoop("ideal", acc_limit=0.05), fd=fd, duration=5.0)
    bits = fault_bits(r)
    sat = np.flatnonzero(bits & k.F_ACT_SAT)
    assert sat.size > 5
    up = ctrl(r, "u_push")  # state before each step
    # a flagged step does not move the integrator: state after it == state before it
    assert np.all(up[sat[sat + 1 < up.size] + 1] == up[sat[sat + 1 < up.size]])
    assert abs(r.fe[-1] - 20.0) < 0.01 * 20.0


# -- the RCID -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rcid_base():
    return scenario.load("case1").with_overrides(["duration=8.0"]).build()


@pytest.fixture(scope="module")
def rcid_clean(rcid_base):
    return simulate_rcid(rcid_base)


def _end(r):
    return r.fe_z[r.t > 7.5].mean()


@pytest.mark.parametrize(
    "fault, must, must_not",
    [
        (Fault("force_nan", 5.0, 5.006), k.F_INVALID, k.F_DROPOUT),
        (Fault("force_nan", 5.0, 5.05), k.F_INVALID | k.F_DROPOUT, 0),
        (Fault("force_inf", 5.0, 5.006), k.F_INVALID, k.F_DROPOUT),
        (Fault("force_dropout", 5.0, 5.006), k.F_STALE, k.F_DROPOUT),
        (Fault("force_dropout", 5.0, 5.1), k.F_STALE | k.F_DROPOUT, 0),
    ],
)
def test_rcid_sensor_faults(rcid_base, rcid_clean, fault, must, must_not):
    r = simulate_rcid(dataclasses.replace(rcid_base, faults=(fault,)))
    bits = r.fault_any.astype(int)
    during = (r.t >= fault.start) & (r.t < fault.stop + 0.004)
    seen = np.bitwise_or.reduce(bits[during])
    assert seen & must == must and not seen & must_not
    assert np.all(bits[r.t < fault.start] == 0) and np.all(bits[r.t > fault.stop + 0.01] == 0)
    after = r.t >= fault.start
    assert r.fe_z[after].max() <= 1.05 * rcid_clean.fe_z[after].max()
    assert abs(_end(r) - _end(rcid_clean)) < 0.01 * _end(rcid_clean)  # recovered (1 %)


def test_rcid_force_sensor_saturation():
    run = scenario.load("case1").with_overrides(
        ["duration=8.0", "sensors.force_range=42.0", "task.fd=[40.0]"]
    ).build()  # fmt: skip
    r = simulate_rcid(run)
    sat = (r.fault_z.astype(int) & k.F_FORCE_SAT) != 0
    assert sat.any()
    assert abs(_end(r) - 40.0) < 0.01 * 40.0


def test_rcid_actuator_saturation():
    """6 N legs (the platform's weight needs 5.7 N each) and a fast 0.15 s approach: the
    legs saturate braking before the surface; reported, and the contact is as planned."""
    run = scenario.load("case1").with_overrides(
        ["duration=8.0", "actuators.force_max=6.0", "task.z_times=[1.0, 1.15, 37.0, 39.0]"]
    ).build()  # fmt: skip
    r = simulate_rcid(run)
    bits = r.fault_any.astype(int)
    assert np.any(bits & k.F_ACT_SAT)
    planned = 1.8e5 * 2e6 / (1.8e5 + 2e6) * 3e-4
    assert abs(_end(r) - planned) < 0.01 * planned


def test_rcid_rejects_position_nan(rcid_base):
    with pytest.raises(ParameterError, match="position_nan is not available on the RCID"):
        simulate_rcid(dataclasses.replace(rcid_base, faults=(Fault("position_nan", 1, 2),)))

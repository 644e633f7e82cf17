"""The 1-dof simulator against analysis: steady state, transfer functions, stability bound."""

import warnings

import control as ct
import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance import analysis as an

from .conftest import BD, KD, KE, MD

IDEAL = fi.InnerLoop("ideal")
KS = KD * KE / (KD + KE)  # series stiffness of impedance and surface [N/m]


def equilibrium(contact, xd, fd, xe=0.0):
    """Force-controlled equilibrium (fe = fd): plant position, x_delta and u_push."""
    x = xe + fd / KE
    x_delta = -fd / float(contact.K[0])
    return x, x_delta, x - xd - x_delta


def approach(paper_axis, depth, fd=100.0, inner=IDEAL, rates=None, Ke=KE, duration=4.0):
    rates = rates or fi.Rates()
    c = fi.ForceImpedanceController(rates.controller_dt, paper_axis, KF=40.0)
    xd = fi.Waypoints((0.0, 1.0), (-2e-3, depth))
    return fi.simulate_1dof(
        c, fi.ElasticSurface(Ke), xd, fd=fd, duration=duration, rates=rates, inner_loop=inner
    )


# KF = 40 is beyond the bound with a 400 rad/s inner loop at 2e6 N/m
# (test_analysis.py::test_first_order_inner_loop_bound_closed_form), so that pair is left out.
@pytest.mark.parametrize(
    "inner, Ke", [(IDEAL, 2e5), (IDEAL, 2e6), (fi.InnerLoop("second_order", 400.0, 0.5), 2e5)]
)
def test_force_limit_reached(paper_axis, inner, Ke):
    # Planned penetration of 3 mm would give ~500 N; the force settles at fd instead.
    r = approach(paper_axis, 3e-3, inner=inner, Ke=Ke)
    final = r.window(3.5, 4.0).fe
    assert final.mean() == pytest.approx(100.0, rel=5e-3)
    assert np.ptp(final) < 0.5
    # Position limited force control: the position never passes xd. Tolerance 1 um: the
    # sampled tracking error and impact overshoot while xd itself crosses the surface;
    # once xd is 0.1 mm inside the surface, strictly (the closest, 400 rad/s inner loop at
    # 2e5 N/m: 53 nm short of xd, 42 nm with the plant step halved, a spread of 11 nm over
    # that and 1 ulp of Ke; noise-free sensor: the strict bound keeps 4.8x)
    assert np.max(r.x - r.xd) < 1e-6
    deep = r.xd > 1e-4
    assert np.all(r.x[deep] < r.xd[deep])


# At 2e7 N/m the contact mode (~316 rad/s, damping ratio 0.09) is destabilised by 500 Hz
# sampling; the stiff case runs the controller at 5 kHz.
@pytest.mark.parametrize(
    "Ke, rates",
    [(2e5, fi.Rates()), (2e6, fi.Rates()), (2e7, fi.Rates(1e-4, 2e-4, 2e-4))],
)
def test_impedance_regime_below_the_limit(paper_axis, Ke, rates):
    depth = 0.3e-3
    ks = KD * Ke / (KD + Ke)
    r = approach(paper_axis, depth, fd=10 * ks * depth, Ke=Ke, duration=3.0, rates=rates)
    assert r.window(2.5, 3.0).fe.mean() == pytest.approx(ks * depth, rel=5e-3)
    assert np.all(r.u_push == 0.0) and np.all(r.u_pull == 0.0)


def _fd_step_response(free, contact, KF, period, duration=0.4):
    xd, fd0, fd1 = 5e-3, 100.0, 120.0
    x0, x_delta, u = equilibrium(contact, xd, fd0)
    c = fi.ForceImpedanceController(period, free, contact, KF=KF)
    c.reset(x_delta=x_delta, u_push=u)
    rates = fi.Rates(period, period, period)
    r = fi.simulate_1dof(
        c, fi.ElasticSurface(KE), xd, fd=fi.Step(0.0, fd0, fd1), duration=duration,
        rates=rates, inner_loop=IDEAL, x0=x0,
    )  # fmt: skip
    _, y = ct.step_response(an.closed_loop(free, contact, KF, KE).from_fd, T=r.t)
    dx_tf = (fd1 - fd0) * y
    return np.max(np.abs((r.x - x0) - dx_tf)) / np.max(np.abs(dx_tf))


def test_matches_transfer_function_equal_dynamics(paper_axis):
    # eq. 10 (PF/QX): simulated step in fd, ideal inner loop, 0.1 ms period.
    assert _fd_step_response(paper_axis, paper_axis, 40.0, 1e-4) < 0.01


def test_matches_transfer_function_general_case():
    free = fi.Impedance(100.0, 2e4, 4e5)
    contact = fi.Impedance(300.0, 9e3, 1e5)
    KF = 0.5 * an.kf_max_general(free, contact, KE)
    assert _fd_step_response(free, contact, KF, 1e-4) < 0.01


def test_discrete_converges_to_continuous(paper_axis):
    errors = [_fd_step_response(paper_axis, paper_axis, 40.0, T) for T in (1e-3, 1e-4)]
    # first-order convergence: 10x smaller period, about 10x smaller error
    assert errors[1] < errors[0] / 5.0


def _growth(free, KF, inner, period, duration=4.0):
    """Force-error envelope late / early after a 10 N step in fd from equilibrium."""
    xd = 10e-3
    x0, x_delta, u = equilibrium(free, xd, 100.0)
    c = fi.ForceImpedanceController(period, free, KF=KF)
    c.reset(x_delta=x_delta, u_push=u)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fi.StabilityWarning)
        r = fi.simulate_1dof(
            c, fi.ElasticSurface(KE), xd, fd=fi.Step(0.0, 100.0, 110.0), duration=duration,
            rates=fi.Rates(period, period, period), inner_loop=inner, x0=x0,
        )  # fmt: skip
    err = np.abs(r.fe - 110.0)
    return err[r.t > duration - 0.5].max() / err[(r.t > 0.2) & (r.t < 0.5)].max()


def test_eq16_bound_in_simulation(paper_axis):
    bound = an.kf_bound_eq16(MD, BD, KD, KE)
    assert bound == pytest.approx(65.4)
    assert _growth(paper_axis, 0.9 * bound, IDEAL, 1e-4) < 0.01  # decays
    assert _growth(paper_axis, 1.1 * bound, IDEAL, 1e-4) > 10.0  # grows to a limit cycle


def test_inner_loop_bound_in_simulation(paper_axis):
    inner = fi.InnerLoop("second_order", 400.0)
    bound = an.kf_max(paper_axis, paper_axis, KE, 0, inner)
    assert 15.0 < bound < 30.0  # much lower than eq. 16's 65.4 1/s
    assert _growth(paper_axis, 0.9 * bound, inner, 1e-4, 6.0) < 0.1
    assert _growth(paper_axis, 1.1 * bound, inner, 1e-4, 6.0) > 10.0


def test_stability_warning_names_the_bound(paper_axis):
    # continuous time (sampled=False): eq. 16's 65.4 1/s; the default, the sampled loop at
    # the controller's 500 Hz and a 1 kHz ideal inner loop: 52.04 1/s (docs/stability.md)
    c = fi.ForceImpedanceController(2e-3, paper_axis, KF=70.0)
    with pytest.warns(fi.StabilityWarning, match=r"bound 65\.4 1/s"):
        assert not an.check_controller_stability(c, KE, IDEAL, sampled=False)
    with pytest.warns(fi.StabilityWarning, match=r"bound 52\.04 1/s .*500 Hz controller"):
        assert not an.check_controller_stability(c, KE, IDEAL)
    ok = fi.ForceImpedanceController(2e-3, paper_axis, KF=60.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", fi.StabilityWarning)
        assert an.check_controller_stability(ok, KE, IDEAL, sampled=False)
    with pytest.warns(fi.StabilityWarning, match=r"KF=60 1/s on axis 0 is at or beyond"):
        assert not an.check_controller_stability(ok, KE, IDEAL)  # 60 > 52.04


def test_separation_and_recontact(paper_axis):
    c = fi.ForceImpedanceController(2e-3, paper_axis, KF=40.0)
    xd = fi.Waypoints((0.0, 0.5, 1.0, 1.5, 2.0, 2.5), (-1e-3, 1e-3, 1e-3, -1e-3, -1e-3, 1e-3))
    r = fi.simulate_1dof(
        c, fi.ElasticSurface(KE, damping=200.0), xd, fd=100.0, duration=3.5, inner_loop=IDEAL
    )
    assert r.window(0.9, 1.0).fe.mean() == pytest.approx(100.0, rel=0.01)
    assert np.all(r.window(1.7, 2.0).fe == 0.0)  # separated
    assert np.all(r.window(1.7, 2.0).u_push == 0.0)  # integrator unwound: no windup
    assert r.window(3.3, 3.5).fe.mean() == pytest.approx(100.0, rel=0.01)  # contact again
    assert np.all(r.fe >= 0.0)  # the damper never pulls


def test_result_is_deterministic(paper_axis):
    def once():
        return approach(
            paper_axis, 3e-3, inner=fi.InnerLoop("second_order", 400.0, 0.5), Ke=2e5, duration=1.5
        )

    a, b = once(), once()
    for name in a.names:
        np.testing.assert_array_equal(a.signals[name], b.signals[name])


def test_plant_step_does_not_change_controller_samples(paper_axis):
    # The plant is discretised exactly: a finer plant step gives the same trajectory.
    fine = approach(paper_axis, 3e-3, rates=fi.Rates(5e-5, 1e-3, 2e-3), duration=1.5)
    coarse = approach(paper_axis, 3e-3, rates=fi.Rates(1e-4, 1e-3, 2e-3), duration=1.5)
    np.testing.assert_allclose(fine.x[::2], coarse.x, rtol=0, atol=1e-12)


def test_csv_roundtrip(tmp_path, paper_axis):
    r = approach(paper_axis, 3e-3, duration=0.2)
    path = r.to_csv(tmp_path / "run.csv", every=10)
    data = np.genfromtxt(path, delimiter=",", names=True)
    assert len(data) == len(r.t[::10])
    header = path.read_text().splitlines()[0].split(",")
    assert header[0] == "t [s]" and "fe [N]" in header
    np.testing.assert_array_equal(data[data.dtype.names[header.index("fe [N]")]], r.fe[::10])


def test_rates_must_nest():
    with pytest.raises(fi.ParameterError, match=r"inner_dt \(0\.00125 s\).*plant_dt \(0\.0001 s\)"):
        fi.Rates(1e-4, 1.25e-3, 2.5e-3)
    with pytest.raises(fi.ParameterError, match=r"controller_dt \(0\.0015 s\).*inner_dt"):
        fi.Rates(1e-4, 1e-3, 1.5e-3)


def test_controller_period_must_match_rates(paper_axis):
    c = fi.ForceImpedanceController(1e-3, paper_axis)
    with pytest.raises(fi.ParameterError, match="controller_dt"):
        fi.simulate_1dof(c, fi.ElasticSurface(KE), 0.0, duration=0.1)


def test_negative_force_limit_rejected(paper_axis):
    c = fi.ForceImpedanceController(2e-3, paper_axis)
    with pytest.raises(fi.ParameterError, match=r"fd must be >= 0, got -5\.0 N at t=0\.5"):
        fi.simulate_1dof(
            c,
            fi.ElasticSurface(KE),
            0.0,
            fd=fi.Step(0.5, 10.0, -5.0),
            duration=1.0,
            inner_loop=IDEAL,
        )

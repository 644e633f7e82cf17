"""The 1-dof surface with a pad (a soft layer over a hard part): its bilinear force against
the model written out by hand, the simulator's equilibria on it against the static balance
solved by hand, and the pad's validation."""

import warnings

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.errors import ParameterError
from forceimpedance.sim.batch import Member, simulate_1dof_batch

K_PAD, D0, K_PART = 1e4, 2e-3, 1e6  # a 2 mm pad of 1e4 N/m on a part of 1e6 N/m
KD = 1.8e5  # the paper's desired stiffness [N/m]
IDEAL = fi.InnerLoop("ideal")
RATES = fi.Rates(1e-4, 1e-3, 2e-3)


def bilinear(p, v, ce=0.0):
    """The pad's force written out: k1 p in the pad, k1 d0 + Ke (p - d0) beyond, plus the
    damper, never pulling, 0 off the surface."""
    f = np.where(p < D0, K_PAD * p, K_PAD * D0 + K_PART * (p - D0)) + ce * v
    return np.where(p > 0.0, np.maximum(f, 0.0), 0.0)


def pad(**kw):
    return fi.ElasticSurface(stiffness=K_PART, pad_thickness=D0, pad_stiffness=K_PAD, **kw)


def test_force_is_the_bilinear_spring():
    p = np.linspace(-1e-3, 3e-3, 4001)
    v = np.linspace(-0.05, 0.05, p.size)
    np.testing.assert_allclose(pad().force(p, vel=0.0), bilinear(p, 0.0), rtol=1e-12,
                               atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(pad(damping=300.0).force(p, vel=v), bilinear(p, v, 300.0),
                               rtol=1e-12, atol=1e-9)  # fmt: skip
    # by hand: 5 N half-way through the pad, 20 N through it, then 1 N per um of the part
    got = pad().force([1e-3 / 2, D0, D0 + 1e-6, D0 + 1e-3], vel=0.0)
    np.testing.assert_allclose(got, [5.0, 20.0, 21.0, 1020.0], rtol=1e-12)


def test_force_is_continuous_through_the_pad():
    eps = 1e-12  # [m]
    below, at, above = pad().force([D0 - eps, D0, D0 + eps], vel=0.0)
    assert below == pytest.approx(K_PAD * D0, abs=2 * K_PAD * eps + 1e-12)
    assert at == pytest.approx(K_PAD * D0, rel=1e-15)
    assert above - at == pytest.approx(K_PART * eps, rel=1e-3)


def test_a_bonded_pad_stretches_when_pulled():
    s = pad(bilateral=True)
    assert s.force(-1e-3, vel=0.0, bonded=True)[0] == pytest.approx(-K_PAD * 1e-3)
    assert s.force(-1e-3, vel=0.0)[0] == 0.0  # not bonded: no pull


def test_a_pad_as_stiff_as_the_part_is_the_plain_spring():
    p = np.linspace(-1e-3, 3e-3, 401)
    same = fi.ElasticSurface(stiffness=K_PART, pad_thickness=D0, pad_stiffness=K_PART)
    np.testing.assert_allclose(same.force(p, vel=0.0), fi.ElasticSurface(K_PART).force(p, 0.0),
                               rtol=1e-12, atol=1e-9)  # fmt: skip


def _run(ctrl, xd, fd, surface=None, duration=4.0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a contact-status judgement is not the point here
        return fi.simulate_1dof(ctrl, surface or pad(), fi.Waypoints((0.2, 1.2), (-1e-3, xd)),
                                fd=fd, duration=duration, rates=RATES,
                                inner_loop=IDEAL)  # fmt: skip


def test_impedance_rests_where_its_spring_balances_the_pad_and_the_part():
    """The conventional impedance (no force loop) at rest: Kd (xd - x) = fe(x). With xd 2.5 mm
    the pad alone would need x = Kd xd / (Kd + k1) = 2.37 mm > d0, so the tool is on the
    part: Kd (xd - x) = k1 d0 + Ke (x - d0), x = (Kd xd - k1 d0 + Ke d0) / (Kd + Ke)."""
    xd = 2.5e-3
    x_eq = (KD * xd - K_PAD * D0 + K_PART * D0) / (KD + K_PART)
    f_eq = KD * (xd - x_eq)
    ctrl = fi.ImpedanceController(2e-3, fi.paper_impedance(1))
    r = _run(ctrl, xd, np.inf)
    assert r.x[-1] == pytest.approx(x_eq, abs=1e-9)
    assert r.fe[-1] == pytest.approx(f_eq, rel=1e-5)
    # and with xd 1.5 mm, inside the pad: x = Kd xd / (Kd + k1)
    r = _run(fi.ImpedanceController(2e-3, fi.paper_impedance(1)), 1.5e-3, np.inf)
    assert r.x[-1] == pytest.approx(KD * 1.5e-3 / (KD + K_PAD), abs=1e-9)
    # the recorded force at every plant step is the model's at the recorded state
    np.testing.assert_allclose(r.fe, bilinear(r.x, r.v), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(
    "fd, x_end",
    [
        (10.0, 10.0 / K_PAD),  # below the pad's 20 N: held in the pad
        (50.0, D0 + (50.0 - K_PAD * D0) / K_PART),  # pressed through it, on the part
    ],
)
def test_force_impedance_holds_fd_in_the_pad_or_on_the_part(fd, x_end):
    ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    r = _run(ctrl, 3e-3, fd, duration=8.0)
    assert r.fe[-1] == pytest.approx(fd, rel=1e-4)
    assert r.x[-1] == pytest.approx(x_end, rel=1e-4)


def test_a_batch_member_on_a_pad_is_the_single_run():
    ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    xd = fi.Waypoints((0.2, 1.2), (-1e-3, 3e-3))
    single = _run(ctrl, 3e-3, 50.0, duration=2.0)
    ctrl.reset()
    b = simulate_1dof_batch([Member(ctrl, pad(), xd, fd=50.0), Member(ctrl, fi.ElasticSurface(
        K_PART), xd, fd=50.0)], 2.0, rates=RATES, inner_loop=IDEAL)  # fmt: skip
    per = 20  # plant steps per controller period
    np.testing.assert_array_equal(b.fe[0], single.fe[::per])
    assert not np.array_equal(b.fe[1], b.fe[0])


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"pad_thickness": -1e-3, "pad_stiffness": 1e4},
         r"pad_thickness must be a finite thickness >= 0 m \(0: no pad\), got -0.001"),
        ({"pad_thickness": np.inf, "pad_stiffness": 1e4}, "pad_thickness must be a finite"),
        ({"pad_thickness": 2e-3}, "pad_stiffness must be"),  # a pad needs its stiffness
        ({"pad_thickness": 2e-3, "pad_stiffness": -1e4}, "pad_stiffness must be"),
        ({"pad_stiffness": 1e4},
         r"pad_stiffness must be 0 without a pad \(pad_thickness 0 m\), got 10000.0 N/m"),
        ({"pad_thickness": "2 mm", "pad_stiffness": 1e4}, "pad_thickness must be a real"),
    ],
)  # fmt: skip
def test_pad_values_are_checked(kw, match):
    with pytest.raises(ParameterError, match=match):
        fi.ElasticSurface(stiffness=1e7, **kw)

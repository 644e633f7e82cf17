"""The symbolic boundary of the general case reduces to eq. 16 and gives the Ke-independent
bound, which the numeric test confirms."""

import pytest

sp = pytest.importorskip("sympy")

import forceimpedance as fi  # noqa: E402
from forceimpedance.analysis import kf_max_general  # noqa: E402
from forceimpedance.analysis.symbolic import (  # noqa: E402
    equal_dynamics_factor,
    ke_infinity_factor,
    kf_bound_ke_infinity,
)


def test_resultant_reduces_to_eq16():
    factored, (md, bd, kd, kF, ke) = equal_dynamics_factor()
    eq16 = bd * (kd + ke) - kF * md * ke
    factors = [f for f, _ in sp.factor_list(factored)[1]]
    assert any(sp.simplify(f - eq16) == 0 or sp.simplify(f + eq16) == 0 for f in factors)


def test_ke_infinity_factor_is_the_general_bound():
    lead, (mx, bx, kx, mf, bf, kf, kF, ke) = ke_infinity_factor()
    target = bf * kf * mx - kF * kx * mf**2
    factors = [f for f, _ in sp.factor_list(lead)[1]]
    assert any(sp.simplify(f - target) == 0 or sp.simplify(f + target) == 0 for f in factors)
    # equal dynamics: Bd/Md
    md, bd, kd = sp.symbols("M_d B_d K_d", positive=True)
    root = sp.solve(target.subs({mx: md, mf: md, bf: bd, kf: kd, kx: kd}), kF)[0]
    assert sp.simplify(root - bd / md) == 0


@pytest.mark.parametrize(
    "free, contact",
    [
        (fi.Impedance(100.0, 2e4, 4e5), fi.Impedance(300.0, 9e3, 1e5)),
        (fi.Impedance(50.0, 6e3, 1.8e5), fi.Impedance(200.0, 1.2e4, 1.8e5)),
        (fi.Impedance(200.0, 1.2e4, 1.8e5), fi.Impedance(200.0, 1.2e4, 1.8e5)),
    ],
)
def test_numeric_bound_tends_to_the_ke_independent_bound(free, contact):
    limit = kf_bound_ke_infinity(free, contact)
    assert kf_max_general(free, contact, 1e12) == pytest.approx(limit, rel=1e-3)
    # and it is a lower bound over the stiffness range (the bound falls with Ke)
    for ke in (1e4, 1e6, 1e8):
        assert kf_max_general(free, contact, ke) > limit

"""Analysis against closed forms: eq. 16, eq. 15 vs eq. 14, Routh, inner-loop bounds."""

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance import analysis as an

from .conftest import BD, KD, KE, MD


def test_eq16_paper_values():
    # Published figure: Bd (Kd + Ke) / (Md Ke) = 1.2e4 * 2.18e6 / (200 * 2e6) = 65.4 1/s.
    assert an.kf_bound_eq16(MD, BD, KD, KE) == pytest.approx(65.4, rel=1e-12)
    assert an.kf_bound_ke_independent(MD, BD) == pytest.approx(60.0, rel=1e-12)


@pytest.mark.parametrize("Ke", [1e3, 2e5, 2e6, 1e8])
def test_general_bound_reduces_to_eq16(paper_axis, Ke):
    numeric = an.kf_max_general(paper_axis, paper_axis, Ke)
    assert numeric == pytest.approx(an.kf_bound_eq16(MD, BD, KD, Ke), rel=1e-7)
    # and the Ke-independent bound is below it for every Ke
    assert an.kf_bound_ke_independent(MD, BD) < numeric


def test_quintic_factors_into_A_times_cubic(paper_axis):
    # Equal dynamics: QX (eq. 14) = Kd * A(s) * eq. 15's cubic.
    KF = 40.0
    q5 = an.closed_loop(paper_axis, paper_axis, KF, KE).QX
    q3 = an.closed_loop_equal(paper_axis, KF, KE).QX
    expected = KD * np.polymul([MD, BD, KD], q3)
    np.testing.assert_allclose(q5, expected, rtol=1e-12)


def test_static_gains_of_eq10():
    # At s = 0: X = Xe + Fd / Ke whatever the dynamics, and Xd has no static effect.
    free = fi.Impedance(100.0, 2e4, 4e5)
    contact = fi.Impedance(300.0, 9e3, 1e5)
    cl = an.closed_loop(free, contact, 30.0, KE)
    q0 = np.polyval(cl.QX, 0.0)
    assert np.polyval(cl.PX, 0.0) == 0.0
    assert np.polyval(cl.PF, 0.0) / q0 == pytest.approx(1.0 / KE, rel=1e-12)
    assert np.polyval(cl.PE, 0.0) / q0 == pytest.approx(1.0, rel=1e-12)


def largest_stable_kf(p0, p1, hi=1e6):
    """Largest KF with every root of p0(s) + KF p1(s) in the open left half-plane, by
    bisection on numpy's roots (the loop is stable at small KF and unstable at ``hi``)."""

    def stable(kf):
        return bool(np.all(np.roots(np.polyadd(p0, kf * np.asarray(p1))).real < 0.0))

    lo = 1e-6
    assert stable(lo) and not stable(hi)
    while hi - lo > 1e-10 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def test_general_bound_matches_pole_crossing():
    mx, bx, kx, mf, bf, kf = 100.0, 2e4, 4e5, 300.0, 9e3, 1e5
    free = fi.Impedance(mx, bx, kx)
    contact = fi.Impedance(mf, bf, kf)
    kmax = an.kf_max_general(free, contact, KE)
    # eq. 14 written out here: QX = Kf s A B + Kf Ke s A + KF (Kx Ke B), A = Mx s^2 + Bx s
    # + Kx, B = Mf s^2 + Bf s + Kf; the bound where a root of the quintic crosses the axis
    a, b = [mx, bx, kx], [mf, bf, kf]
    p0 = np.polyadd(kf * np.polymul([1.0, 0.0], np.polymul(a, b)),
                    kf * KE * np.polymul([1.0, 0.0], a))  # fmt: skip
    p1 = kx * KE * np.asarray(b)
    assert kmax == pytest.approx(largest_stable_kf(p0, p1), rel=1e-6)  # the bisections' rtol
    assert an.closed_loop(free, contact, 0.99 * kmax, KE).is_stable()
    assert not an.closed_loop(free, contact, 1.01 * kmax, KE).is_stable()


def test_first_order_inner_loop_bound_closed_form(paper_axis):
    # Gaa = w/(s+w) turns eq. 15's cubic into the quartic
    # (Md/w) s^4 + Md s^3 + Bd s^2 + (Kd+Ke) s + KF Ke; Routh (derived by hand) gives
    # KF < (Kd+Ke) (Bd - (Kd+Ke)/w) / (Md Ke).
    w = 400.0
    closed_form = (KD + KE) * (BD - (KD + KE) / w) / (MD * KE)
    numeric = an.kf_max(paper_axis, paper_axis, KE, 0, fi.InnerLoop("first_order", w))
    assert numeric == pytest.approx(closed_form, rel=1e-9)
    assert numeric < 40.0 < an.kf_bound_eq16(MD, BD, KD, KE)  # the paper's KF needs Gaa ~ 1


def test_routh_table_known_cubic():
    # s^3 + 2 s^2 + 3 s + 4: first column 1, 2, (2*3-4)/2 = 1, 4
    t = an.routh_table([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(t[:, 0], [1.0, 2.0, 1.0, 4.0])


def test_routh_agrees_with_roots(rng):
    for _ in range(200):
        deg = int(rng.integers(2, 7))
        c = np.concatenate(([1.0], rng.uniform(0.1, 5.0, deg)))
        by_roots = bool(np.all(np.roots(c).real < 0))
        assert an.routh_stable(c) == by_roots


def test_static_force_relation():
    Kd, fd, alpha = 1.8e5, 100.0, 0.25
    d = np.array([-1e-2, -alpha * fd / Kd / 2, 0.0, fd / Kd / 2, 1e-2])
    f = an.static_force(d, Kd, fd, alpha)
    np.testing.assert_allclose(f, [-alpha * fd, -alpha * fd / 2, 0.0, fd / 2, fd])
    # finite Ke: series stiffness below the limit
    assert an.static_force(1e-4, Kd, fd, alpha, Ke=KE) == pytest.approx(Kd * KE / (Kd + KE) * 1e-4)


def test_admittance_and_gx(paper_axis):
    gf = an.admittance(paper_axis)
    assert float(np.real(gf(0.0))) == pytest.approx(1.0 / KD)
    assert float(np.real(an.gx(paper_axis)(0.0))) == pytest.approx(1.0)

"""Contact surface: profile, normal, separation, edge, friction (against hand computations)."""

import math

import numpy as np
import pytest

import forceimpedance as fi
from forceimpedance.kernels.rcid_surface import contact_force, surface_height
from forceimpedance.plants.rcid.surface import ProfiledSurface


def force(surface, pos, vel=(0.0, 0.0, 0.0)):
    out = np.zeros(3)
    pen = contact_force(surface.pack(), np.array(pos, float), np.array(vel, float), out)
    return pen, out


def test_flat_surface_is_a_spring_that_never_pulls():
    s = ProfiledSurface(2e6, damping=500.0)
    pen, f = force(s, (0.0, 0.0, 1e-4))
    assert pen == pytest.approx(1e-4)
    np.testing.assert_allclose(f, [0.0, 0.0, -200.0])  # pushes the tool back (-z)
    _, f = force(s, (0.0, 0.0, -1e-4))
    assert np.all(f == 0.0)  # not touching
    _, f = force(s, (0.0, 0.0, 1e-6), (0.0, 0.0, -1.0))  # leaving fast: damper would pull
    assert np.all(f == 0.0)


def test_hump_profile_and_normal():
    s = ProfiledSurface(2e6, hump_height=2e-3, hump_center=0.075, hump_width=0.03)
    z, dz = surface_height(s.pack(), 0.075)
    assert z == pytest.approx(-2e-3) and dz == pytest.approx(0.0, abs=1e-12)
    x = 0.075 - 0.0075  # half way up the rising side: slope pi H / w
    z, dz = surface_height(s.pack(), x)
    assert z == pytest.approx(-1e-3)
    assert dz == pytest.approx(-math.pi * 2e-3 / 0.03, rel=1e-9)
    pen, f = force(s, (x, 0.0, z + 1e-4))
    n = np.array([-dz, 0.0, 1.0]) / math.hypot(dz, 1.0)
    assert pen == pytest.approx(1e-4 / math.hypot(dz, 1.0))
    np.testing.assert_allclose(f, -2e6 * pen * n)
    assert f[0] < 0.0  # sliding along +x into the rising side, the tool is pushed back
    assert np.all(s.height([0.0, 0.05, 0.1]) == 0.0)


def test_edge_drops_the_surface_away():
    s = ProfiledSurface(2e6, edge_x=0.1, edge_drop=2e-3)
    assert force(s, (0.099, 0.0, 1e-4))[1][2] < 0.0
    assert np.all(force(s, (0.101, 0.0, 1e-4))[1] == 0.0)


def test_coulomb_friction_opposes_sliding():
    s = ProfiledSurface(2e6, friction=0.3)
    _, f = force(s, (0.0, 0.0, 1e-4), (0.005, 0.0, 0.0))
    assert f[2] == pytest.approx(-200.0)
    # regularised at 0.1 mm/s: at 5 mm/s the friction is within 0.02 % of mu * N
    assert f[0] == pytest.approx(-0.3 * 200.0, rel=2e-4)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"stiffness": 0.0}, "surface.stiffness must be > 0, got 0.0"),
        ({"friction": -0.1}, "friction must be >= 0, got -0.1"),
        ({"hump_width": 0.0}, "hump_width must be > 0, got 0.0"),
        ({"edge_x": float("nan")}, "edge_x must be a number or inf, got nan"),
    ],
)
def test_surface_validation(kwargs, message):
    with pytest.raises(fi.ParameterError, match=message.replace(".", r"\.")):
        ProfiledSurface(**kwargs)

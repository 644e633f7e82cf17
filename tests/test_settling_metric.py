"""The settling metrics count from the later of first contact and the moment the
reference's static force (the impedance in series with the surface) reaches fd (issue 24):
the static force against the surface model's own equilibrium, the metric on a synthetic
run, and the suite's soft cases against their plans."""

import numpy as np
import pytest
from scipy.optimize import brentq

from forceimpedance.plants.onedof.surface import ElasticSurface
from forceimpedance.studies.compare import T_START, load_suite, run_case
from forceimpedance.studies.metrics import contact_metrics, static_force

KD = 1.8e5  # N/m, the paper's Kd: every 1-dof case's


@pytest.mark.parametrize("surface", [
    ElasticSurface(stiffness=1e3), ElasticSurface(stiffness=2e6),
    ElasticSurface(stiffness=1e7, pad_thickness=2e-3, pad_stiffness=1e4),
])  # fmt: skip
def test_static_force_is_the_equilibrium_of_the_impedance_on_the_surface(surface):
    """At rest the impedance's spring Kd (xd - x) balances the surface's force at the tool's
    penetration: solved here with the surface's own force law (brentq, independent of the
    closed form), at penetrations on and through the pad (1e-9 relative)."""
    for s in (1e-5, 1e-3, 2.1e-3, 2.6e-3, 0.06):
        p = brentq(lambda p, s=s: KD * (s - p) - surface.force(np.array([p]), 0.0)[0], 0.0, s,
                   xtol=1e-15, rtol=1e-14)  # fmt: skip
        want = KD * (s - p)
        got = static_force(s, KD, surface.stiffness, surface.pad_thickness,
                           surface.pad_stiffness)  # fmt: skip
        assert got == pytest.approx(want, rel=1e-9)
    assert static_force(-1e-3, KD, 1e6) == 0.0


def _synthetic():
    """A force that ramps from 0 at 0.1 s to 50 N at 1.0 s, swings +-10 N about it (decaying
    at 0.2 s), 1 ms samples to 3 s."""
    t = np.arange(0.0, 3.0, 1e-3)
    fe = np.clip((t - 0.1) / 0.9, 0.0, 1.0) * 50.0
    fe += np.where(t > 1.0, 10.0 * np.exp(-(t - 1.0) / 0.2) * np.cos(30.0 * (t - 1.0)), 0.0)
    return t, fe, np.full_like(t, 50.0)


def test_settling_counts_from_the_static_force_reaching_fd():
    """The same run measured from first contact (no static force: the former metric) and
    from the reference's static force reaching fd at 0.8 s: the last exit from the band is
    after both, so the new settling time is the old less 0.7 s (the start's delay after the
    first contact at 0.1 s); a static force reaching fd before contact, never, or after the
    steady window changes nothing."""
    t, fe, fd = _synthetic()
    zero = t * 0.0

    def metrics(static):
        return contact_metrics(t, fe, fd, zero, zero, [2.5, 2.9], None, None, static)

    old = metrics(None)
    first = t[np.argmax(fe > 0.5)]
    # an independent count: the last sample out of +-5 % of the steady force
    f_ss = fe[(t >= 2.5) & (t <= 2.9)].mean()
    last_out = t[np.flatnonzero((np.abs(fe - f_ss) > 0.05 * max(f_ss, 20.0)) & (t <= 2.9))[-1]]
    assert old["settling_s"] == pytest.approx(last_out + 1e-3 - first, abs=1e-9)
    assert old["settling_start_s"] == 0.0
    new = metrics(np.where(t >= 0.8, 60.0, 40.0))
    assert new["settling_start_s"] == pytest.approx(0.8 - first, abs=1e-9)
    assert new["settling_s"] == pytest.approx(old["settling_s"] - (0.8 - first), abs=1e-9)
    assert new["settling_2pct_s"] == pytest.approx(old["settling_2pct_s"] - (0.8 - first),
                                                   abs=1e-9)  # fmt: skip
    for static in (np.full_like(t, 60.0), np.full_like(t, 40.0), np.where(t > 2.95, 60.0, 0.0)):
        m = metrics(static)
        assert (m["settling_s"], m["settling_start_s"]) == (old["settling_s"], 0.0)


@pytest.mark.parametrize("name, speed, ke", [("stiffness_1e3", 0.05, 1e3),
                                             ("stiffness_1e4", 0.01, 1e4)])  # fmt: skip
def test_soft_cases_count_from_their_reference_reaching_fd(name, speed, ke):
    """On the suite's soft parts the reference's static force reaches fd = 50 N when its
    penetration is fd / Ks, at ``T_START + 0.01 s + (0.002 m - v 0.01 s) / v + fd / (Ks v)``
    by the plan (the 20 ms blend's half-speed start): settling counts from there, 0.996 s
    (1e3 N/m) and 0.523 s (1e4 N/m) after the first contact (the issue quoted 0.985 s and
    0.517 s); to one plant step (0.1 ms)."""
    case = {c.name: c for c in load_suite()}[name]
    ks = KD * ke / (KD + ke)
    crossing = T_START + 0.02 + (0.002 - 0.5 * speed * 0.02) / speed  # the plan at x = 0
    t_reach = crossing + 50.0 / (ks * speed)
    row = run_case(case, "force_impedance")
    t_first = t_reach - row["settling_start_s"]
    assert t_first == pytest.approx(crossing, abs=0.02)  # the tool lags its reference
    trace_t, trace_f, _ = row["_trace"]
    assert t_first == pytest.approx(trace_t[np.argmax(trace_f > 0.5)], abs=1.5e-4)
    assert row["settling_start_s"] == pytest.approx({1e3: 0.996, 1e4: 0.523}[ke], abs=1e-3)

"""The position interface's contact-loop model against the MuJoCo simulation.

A press on the flat surface at task x = 0 (position interface, no sensor noise), run twice:
with and without a small step at t = 1.202 s of the reference depth (+20 um, impedance
regime, 49.5 N) or of the force limit (+2 N on 20 N, capped regime). The difference of the
two runs' F/T reading (what the controller reads, at its samples) is the loop's step
response free of the approach's slow transients; it is compared with the sampled model's
(analysis.arm_position.position_step_response) and fitted with a damped sinusoid on a slow
exponential (scipy's curve_fit, started from the model's least-damped mode).

    python benchmarks/arm_position_validation.py
"""

from __future__ import annotations

import math
import sys

import numpy as np
from scipy.optimize import curve_fit

from forceimpedance.analysis import arm_position as ap
from forceimpedance.controllers.gains import PAPER_KF
from forceimpedance.errors import SimulationError
from forceimpedance.plants.arm import model as am
from forceimpedance.studies.scenario import load, simulate

T_STEP = 0.702  # s, the controller sample where the stepped reference takes its new value
XD_STEP, FD_STEP = 2e-5, 2.0  # m, N


def press(extra: tuple, capped: bool, step: float, duration: float = 1.0):
    """Run the press (touching at about 0.35 s), the step ``step`` [m or N]; returns (run,
    result or None if it diverged, divergence time)."""
    if capped:  # 0.3 mm planned (49.5 N), capped at 20 N
        d = step
        prof = ["task.z_times=[0.1, 0.5]", "task.z=[-0.0005, 3e-4]",
                f"task.fd_times=[0.0, {T_STEP - 0.002}, {T_STEP}]",
                f"task.fd=[20.0, 20.0, {20.0 + d}]"]  # fmt: skip
    else:  # 0.3 mm (49.5 N) below the 100 N limit, then 20 um deeper
        d = step
        prof = [f"task.z_times=[0.1, 0.5, {T_STEP - 0.002}, {T_STEP}]",
                f"task.z=[-0.0005, 3e-4, 3e-4, {3e-4 + d}]", "task.fd=[100.0]"]  # fmt: skip
    sc = load("arm_case1").with_overrides([
        f"duration={duration}", "task.x_times=[0.0]", "task.x=[0.0]", "task.x_rates=[0.0]",
        *prof, "arm.interface=position", "arm.ft_noise=0.0", "arm.ft_torque_noise=0.0",
        *extra,
    ])  # fmt: skip
    run = sc.build()
    try:
        return run, simulate(run), math.nan
    except SimulationError as exc:
        return run, None, float(str(exc).split("t=")[1].split(" ")[0])


def model(run, capped: bool, n: int, step: float):
    """The sampled model at the press's operating point: its stability and step response."""
    force = 20.0 if capped else 49.5
    flat = am.build_arm(run.arm, run.surface, run.rates.plant_dt)
    lin = ap.linearise_contact(flat, force / run.surface.stiffness)
    st = ap.loop_settings(run.contact, run.law.get("KF", PAPER_KF), run.arm, run.rates, capped)
    resp = ap.position_step_response(lin, st, n, xd_step=0.0 if capped else step,
                                     fd_step=step if capped else 0.0)  # fmt: skip
    return ap.position_stability(lin, st), resp


def oscillation(r, t0=0.6):
    """Peak-to-peak [N] and main frequency [Hz] (FFT peak) of fe_z after t0."""
    y = r.fe_z[r.t >= t0]
    dt = r.t[1] - r.t[0]
    spec = np.abs(np.fft.rfft(y - y.mean()))
    freq = np.fft.rfftfreq(y.size, dt)
    return float(np.ptp(y)), float(freq[1 + np.argmax(spec[1:])])


def measured_step(extra: tuple, capped: bool, n: int, step: float):
    """The simulated step response at the controller's samples after T_STEP (n samples)
    and the base run (None if it diverged, with the divergence time)."""
    run, base, t_div = press(extra, capped, 0.0)
    if base is None:
        return run, None, None, t_div
    _, stepped, t_div = press(extra, capped, step)
    if stepped is None:
        return run, None, base, t_div
    dt = run.rates.controller_dt
    idx = [int(np.argmin(np.abs(base.t - (T_STEP + (k + 1) * dt)))) for k in range(n)]
    return run, stepped.fe_meas_z[idx] - base.fe_meas_z[idx], base, math.nan


def fit_mode(t, y, f_hz, rate):
    """Fit c0 + c1 exp(-p t) + A exp(s t) cos(2 pi f t + ph); returns (f, s, rms)."""

    def g(t, c0, c1, p, a, s, f, ph):
        return c0 + c1 * np.exp(-p * t) + a * np.exp(s * t) * np.cos(2 * np.pi * f * t + ph)

    best = None
    for ph in (0.0, 1.5, 3.0, 4.5):
        try:
            p, _ = curve_fit(g, t, y, p0=[y[-1], 0.0, 15.0, np.ptp(y) / 2, rate, f_hz, ph],
                             maxfev=20000)  # fmt: skip
        except RuntimeError:
            continue
        res = float(np.sqrt(np.mean((g(t, *p) - y) ** 2)))
        if best is None or res < best[2]:
            best = (abs(p[5]), p[4], res)
    return best


def compare(label: str, extra: tuple, capped: bool, step: float, n: int = 125):
    run, sim, base, t_div = measured_step(extra, capped, n, step)
    st, pred = model(run, capped, n, step)
    head = (
        f"{label}: model {'stable' if st.stable else 'UNSTABLE'}, {st.mode_hz:.1f} Hz, "
        f"rate {st.mode_rate:+.0f} 1/s, zeta {st.mode_damping:.3f}, gm {st.gain_margin:.2f}, "
        f"lag margin {st.phase_margin_deg:.0f} deg, delay margin "
        f"{1e3 * st.delay_margin_s:.2f} ms"
    )
    if base is None:
        return f"{head} | sim diverged at t = {t_div:.3f} s"
    ptp, f_osc = oscillation(base)
    head += f" | sim (no step) fe_z after 0.6 s: {ptp:.2f} N p-p at {f_osc:.1f} Hz"
    if sim is None or not st.stable:
        return head
    t = (np.arange(n) + 1) * run.rates.controller_dt
    err = float(np.sqrt(np.mean((sim - pred) ** 2)) / np.sqrt(np.mean(pred**2)))
    fit = fit_mode(t, sim, st.mode_hz, st.mode_rate)
    return (
        f"{head} | sim {fit[0]:.1f} Hz, rate {fit[1]:+.0f} 1/s; step response vs model "
        f"{100 * err:.2f} % rms (peak sim {np.max(np.abs(sim)):.2f} N, model "
        f"{np.max(np.abs(pred)):.2f} N)"
    )


def _bf(v):
    return f"gains.Bf=[{v}, {v}, {v}, 40, 40, 40]"


W600 = "arm.servo_bandwidth=600.0"
CASES = [
    ("impedance, Bf 3e4, wn 150 (arm_case1/2)", (_bf(3e4),), False, XD_STEP),
    ("impedance, Bf 1.2e4, wn 150", (_bf(1.2e4),), False, XD_STEP),
    ("impedance, Bf 3e3, wn 150", (_bf(3e3),), False, XD_STEP),
    (
        "impedance, Bf 3e4, wn 150, controller 4 ms",
        (_bf(3e4), "rates.controller_dt=4e-3"),
        False,
        XD_STEP,
    ),
    ("capped, Bf 3e4, KF 40, wn 150 (arm_case1/2)", (_bf(3e4),), True, FD_STEP),
    ("capped, Bf 1.2e4, KF 40, wn 150", (_bf(1.2e4),), True, FD_STEP),
    ("capped, Bf 3e4, KF 80, wn 150", (_bf(3e4), "gains.KF=80.0"), True, FD_STEP),
    ("capped, Bf 3e4, KF 95, wn 150", (_bf(3e4), "gains.KF=95.0"), True, FD_STEP),
    ("capped, Bf 3e4, KF 112, wn 150", (_bf(3e4), "gains.KF=112.0"), True, FD_STEP),
    ("capped, Bf 3e4, KF 130, wn 150", (_bf(3e4), "gains.KF=130.0"), True, FD_STEP),
    (
        "capped, Bf 3e4, KF 40, wn 150, controller 4 ms",
        (_bf(3e4), "rates.controller_dt=4e-3"),
        True,
        FD_STEP,
    ),
    (
        "capped, KF 80, surface_damping 10",
        (_bf(3e4), "gains.KF=80.0", "arm.surface_damping=10.0"),
        True,
        FD_STEP,
    ),
    (
        "capped, KF 80, surface_damping 160",
        (_bf(3e4), "gains.KF=80.0", "arm.surface_damping=160.0"),
        True,
        FD_STEP,
    ),
    (
        "capped, KF 80, filter 100 Hz",
        (_bf(3e4), "gains.KF=80.0", "arm.ft_filter_hz=100.0"),
        True,
        FD_STEP,
    ),
    ("impedance, Bf 3e4, wn 600", (_bf(3e4), W600), False, 2e-6),
    ("impedance, Bf 1.2e4, wn 600", (_bf(1.2e4), W600), False, 2e-6),
    ("impedance, Bf 1.05e4, wn 600", (_bf(1.05e4), W600), False, 2e-6),
    ("impedance, Bf 9e3, wn 600", (_bf(9e3), W600), False, 2e-6),
    ("impedance, Bf 6e3, wn 600", (_bf(6e3), W600), False, 2e-6),
    (
        "impedance, Bf 1.2e4, wn 600, filter 100 Hz",
        (_bf(1.2e4), W600, "arm.ft_filter_hz=100.0"),
        False,
        2e-6,
    ),
]

if __name__ == "__main__":
    for c in CASES:
        print(compare(*c))
        sys.stdout.flush()

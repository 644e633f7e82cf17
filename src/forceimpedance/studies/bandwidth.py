"""Measure the inner acceleration loop on the full nonlinear RCID model.

In free space a multisine (lines at whole hertz, random phases from a seeded generator) is
added to the task acceleration reference of one axis at a time, while the impedance
controller keeps the platform near its home pose. After one period of settling, the DFT at
the excited lines of the true tool-tip acceleration over the next period, divided by that of
the total acceleration reference the inner loop received, gives ``G(jw)`` on every axis.
The bandwidth of an axis is where ``|G|`` first falls below ``1/sqrt(2)`` (log-interpolated
between lines); the cross-coupling is the largest off-axis response relative to the excited
one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.sim.arm import ArmRun
from forceimpedance.sim.rcid import AXES, RCIDRun, RCIDTask
from forceimpedance.sim.reference import Waypoints

LINES_HZ = (4, 7, 11, 16, 22, 30, 38, 46, 54, 60, 66, 72, 80, 90, 105, 125, 150)


@dataclass(frozen=True)
class InnerLoopResponse:
    """The measured inner loop (:func:`measure_inner_loop`).

    Parameters
    ----------
    freqs_rad_s : array
        The excited lines [rad/s].
    gain : (6, 6, n) complex array
        Frequency response from each excited axis's acceleration reference to each axis's
        tool-tip acceleration at the lines.
    bandwidth_rad_s : (6,) array
        -3 dB bandwidth per axis [rad/s].
    coupling : (6,) array
        Per excited axis, the largest off-axis over on-axis gain over the lines.
    """

    freqs_rad_s: np.ndarray  # excited lines [rad/s]
    gain: np.ndarray  # (6 excited, 6 response, n lines) complex G
    bandwidth_rad_s: np.ndarray  # per axis
    coupling: np.ndarray  # per excited axis, max off-axis |G| / on-axis |G| over the lines

    def as_dict(self) -> dict:
        """JSON-ready: ``bandwidth_rad_s`` and ``cross_coupling`` by axis name."""
        return {
            "bandwidth_rad_s": {
                ax: float(b) for ax, b in zip(AXES, self.bandwidth_rad_s, strict=True)
            },
            "cross_coupling": {ax: float(c) for ax, c in zip(AXES, self.coupling, strict=True)},
        }


def _bandwidth(w, mag):
    below = np.flatnonzero(mag < 2**-0.5)
    if below.size == 0:
        return float("inf")
    i = int(below[0])
    if i == 0:
        return float(w[0])
    # log-log interpolation between lines i-1 and i
    x0, x1 = np.log(w[i - 1]), np.log(w[i])
    y0, y1 = np.log(mag[i - 1]), np.log(mag[i])
    return float(np.exp(x0 + (np.log(2**-0.5) - y0) * (x1 - x0) / (y1 - y0)))


def measure_inner_loop(run: RCIDRun | ArmRun, amplitude=(3.0, 3.0, 3.0, 30.0, 30.0, 30.0),
                       seed: int = 7, axes=range(6)) -> InnerLoopResponse:  # fmt: skip
    """Measure the RCID inner loop G(jw) from the task acceleration reference to the
    tool-tip acceleration with a multisine per axis, out of contact.

    Parameters
    ----------
    run : RCIDRun or ArmRun
        Supplies the device (the RCID, or the arm with its torque interface's
        operational-space loop), rates and controller; its task and surface are replaced.
    amplitude : sequence of 6 float
        Multisine amplitude per axis [m/s^2 for x, y, z; rad/s^2 for rx, ry, rz].
    seed : int
        Seed of the multisine phases.
    axes : iterable of int
        The axes to excite (0..5).

    Returns
    -------
    InnerLoopResponse
    """
    period = 1.0  # s, lines at whole hertz
    tc = run.rates.controller_dt
    far = ProfiledSurface(run.surface.stiffness, z0=1.0)  # no contact
    task = RCIDTask(
        x=Waypoints((0.0,), (0.0,)), z=Waypoints((0.0,), (-2e-3,)), fd=Waypoints((0.0,), (0.0,)),
        duration=2.0 * period,
    )  # fmt: skip
    free_run = replace(run, task=task, surface=far)
    lines = np.array(LINES_HZ, dtype=float)
    w = 2 * np.pi * lines
    rng = np.random.default_rng(seed)
    n_ctrl = int(round(2.0 * period / tc))
    t = np.arange(n_ctrl) * tc
    gain = np.full((6, 6, lines.size), np.nan, dtype=complex)
    for ax in axes:
        phases = rng.uniform(0, 2 * np.pi, lines.size)
        u = np.zeros((n_ctrl, 6))
        # equal acceleration amplitude per line, scaled so the multisine stays within amplitude
        per_line = amplitude[ax] / np.sqrt(lines.size)
        u[:, ax] = per_line * np.sin(np.outer(t, w) + phases).sum(axis=1)
        res = free_run.simulate(inject=u)
        m = res.t >= period - 1e-12
        ts = res.t[m]
        ref = res.signals[f"acc_ref_{AXES[ax]}"][m]  # held reference the inner loop used
        names = [f"tip_a{c}" for c in "xyz"] + [f"tip_alpha{c}" for c in "xyz"]
        e = np.exp(-1j * np.outer(w, ts))
        r_in = e @ ref
        for k, name in enumerate(names):
            gain[ax, k] = (e @ res.signals[name][m]) / r_in
    bw = np.array([_bandwidth(w, np.abs(gain[a, a])) if a in axes else np.nan for a in range(6)])
    coup = np.full(6, np.nan)
    for a in axes:
        off = [np.abs(gain[a, k]) for k in range(6) if k != a and ((k < 3) == (a < 3))]
        coup[a] = float(np.max(np.max(off, axis=0) / np.abs(gain[a, a])))
    return InnerLoopResponse(w, gain, bw, coup)

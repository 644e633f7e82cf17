"""Soak: one hour of simulated sliding contact on the RCID (a benchmark-style check, not a
test). The robot slides the tool back and forth over 140 mm at 5 mm/s on a flat 2e6 N/m
surface, the reference 3 mm inside it (force-limited at 100 N, the push integrator active),
noise and quantisation on. Reports the drift of the contact force and of the integrator
between the first and the last ten minutes.

Run: ``python benchmarks/soak_rcid.py [hours]``.
"""

import json
import sys
import time

import numpy as np

import forceimpedance as fi
from forceimpedance import LawConfig
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.sim.rcid import RCIDRun, RCIDTask, simulate_rcid


def soak(hours: float = 1.0) -> dict:
    duration = 3600.0 * hours
    leg = 28.0  # s per 140 mm pass at 5 mm/s (plus 2 s of acceleration and braking)
    times, xs, speeds = [4.0], [0.0], [0.0]
    t, x, direction = 4.0, 0.0, 1.0
    while t + leg + 2.0 < duration - 10.0:
        times += [t + 1.0, t + leg - 1.0, t + leg]
        xs += [x + direction * 0.0025, x + direction * 0.1375, x + direction * 0.14]
        speeds += [direction * 0.005, direction * 0.005, 0.0]
        t += leg
        x += direction * 0.14
        direction = -direction
    task = RCIDTask(
        x=fi.Waypoints(tuple(times), tuple(xs), tuple(speeds)),
        z=fi.Waypoints((1.0, 3.0, duration - 6.0, duration - 4.0), (-5e-3, 3e-3, 3e-3, -5e-3)),
        fd=fi.Waypoints((0.0,), (100.0,)),
        duration=duration,
    )
    imp = fi.paper_impedance(6)
    rates = fi.Rates(1e-3, 1e-3, 2e-3)  # the scenarios' rates
    run = RCIDRun(task, ProfiledSurface(2e6), imp, imp, LawConfig(KF=40.0), rates=rates,
                  seed=11)
    warm = RCIDRun(
        RCIDTask(task.x, task.z, task.fd, duration=0.1), ProfiledSurface(2e6), imp, imp, rates=rates
    )
    simulate_rcid(warm, rec_every=100)  # compilation (or numba's cache) timed apart
    t0 = time.perf_counter()
    r = simulate_rcid(run, rec_every=100)
    wall = time.perf_counter() - t0
    first = (r.t > 10.0) & (r.t < 610.0)
    last = (r.t > duration - 610.0) & (r.t < duration - 10.0)
    return {
        "simulated_s": duration,
        "wall_s": wall,
        "realtime_factor": duration / wall,
        "force_mean_first_10min_N": float(r.fe_z[first].mean()),
        "force_mean_last_10min_N": float(r.fe_z[last].mean()),
        "force_std_last_10min_N": float(r.fe_z[last].std()),
        "force_max_after_impact_N": float(r.fe_z[r.t > 10.0].max()),
        "u_push_mean_first_10min_mm": 1e3 * float(r.u_push_z[first].mean()),
        "u_push_mean_last_10min_mm": 1e3 * float(r.u_push_z[last].mean()),
        "x_delta_mean_last_10min_mm": 1e3 * float(r.x_delta_z[last].mean()),
        "finite": bool(np.all(np.isfinite(r.fe_z))),
    }


if __name__ == "__main__":
    hours = float(sys.argv[1]) if len(sys.argv) > 1 else 1.0
    print(json.dumps(soak(hours), indent=2))

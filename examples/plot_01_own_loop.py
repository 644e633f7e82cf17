"""
The controller in your own loop
===============================

The force-impedance controller is an object with one method, :meth:`step
<forceimpedance.controllers.base.Controller.step>`: give it what the robot's drivers
measured and what the task wants, once per controller period, and it returns the
acceleration reference for the robot's inner loop (and compliant position references for a
robot that takes positions). Nothing else of the package is needed: here it runs a plain
numpy model of a 6-axis manipulator at 500 Hz.

The plant has an ideal inner acceleration loop (each axis follows ``acc_ref`` exactly, the
robot's dynamics and the measured contact force compensated, as in the paper's section 3),
an elastic surface of stiffness 2e6 N/m across the z axis, and a 6-axis force/torque
sensor with noise and a measuring range. The task presses 3 mm into the surface, which
would take 6 kN: the force limit ``fd = 100 N`` caps it, without a mode switch, and the
tool then slides 20 mm along x while the force stays at the limit.

Along the way the drivers misbehave, and the controller says so in its fault bits.
"""

# %%
# The controller
# --------------
# Six axes: the paper's impedance on the translations (Md 200 kg, Bd 1.2e4 N s/m, Kd 1.8e5
# N/m) and on the rotations (1 kg m^2, 40 N m s/rad, 400 N m/rad); the force loop's gain
# KF = 40 1/s and pulling limit alpha = 0.25 on all of them. ``max_age`` is how many
# periods of stale or invalid measurements the controller rides through before it stops
# safely.
import sys

import matplotlib.pyplot as plt
import numpy as np

import forceimpedance as fi
from forceimpedance.kernels.controller import F_DROPOUT, F_FORCE_SAT, F_INVALID, F_STALE

T = 2e-3  # controller period [s] (500 Hz)
ctrl = fi.ForceImpedanceController(T, fi.paper_impedance(6), KF=40.0, alpha=0.25, max_age=5)
print(ctrl)

# %%
# The plant, the sensor and the task
# ----------------------------------
# State: position and velocity of the six task-space axes (translations [m], rotations
# [rad]). The acceleration reference is held over the period, so the update below is exact.
KE = 2e6  # surface stiffness [N/m]
Z_SURFACE = 0.0  # the surface plane, z [m] (the tool approaches along +z)
F_RANGE = 150.0  # measuring range of the force channels [N]
NOISE = 0.1  # standard deviation of the force noise [N]
rng = np.random.default_rng(0)

x = np.zeros(6)
v = np.zeros(6)
x[2] = -2e-3  # start 2 mm before the surface


def contact_wrench(x):
    """The environment's force and torque on the tool [N, N m] (z pushes back)."""
    w = np.zeros(6)
    w[2] = KE * max(x[2] - Z_SURFACE, 0.0)
    return w


# desired position of z and x: approach to 3 mm inside the surface, then slide along x
z_ref = fi.Waypoints((0.2, 1.0), (-2e-3, 3e-3))
x_ref = fi.Waypoints((1.0, 2.5), (0.0, 0.02))
fd = np.array([100.0, 100.0, 100.0, 5.0, 5.0, 5.0])  # force [N] and torque [N m] limits

# %%
# What the drivers do wrong
# -------------------------
# The loop passes the controller a ``health`` word per axis, the bits its drivers know
# about; the controller adds what it finds itself and returns the sum in ``out.fault``, per
# axis (the constants are in :mod:`forceimpedance.kernels.controller`):
#
# ====  ===============  ==========================================================
# bit   name             meaning
# ====  ===============  ==========================================================
# 1     ``F_INVALID``    a measurement or reference is not finite: the outputs of the
#                        last valid step are held, the state does not advance
# 2     ``F_STALE``      (from the driver) no new force sample: the law runs on the last
# 4     ``F_FORCE_SAT``  (from the driver) the reading is at the sensor's range, a lower
#                        bound of the true force
# 8     ``F_ACT_SAT``    (from the driver) an actuator is at its limit: the force loop's
#                        integrators are frozen (no windup)
# 16    ``F_DROPOUT``    stale or invalid for more than ``max_age`` periods in a row:
#                        safe stop, the axis brakes to rest where it is
#                        (``acc_ref = -(Bx/Mx) v``) until valid fresh data returns
# ====  ===============  ==========================================================
#
# Here the force sensor misses 3 samples at 1.5 s (ridden through), delivers one NaN at
# 1.8 s, and stops for 50 ms at 2.2 s (longer than ``max_age``: safe stop).
STALE = (1.5, 1.5 + 3 * T)
NAN_AT = 1.8
DROPOUT = (2.2, 2.25)
DURATION = 3.0

# %%
# The loop
# --------
# This is all a robot program does with the controller: read, step, command.
n = int(round(DURATION / T))
times = T * np.arange(n)
xd_all, vd_all = np.zeros((n, 6)), np.zeros((n, 6))
xd_all[:, 0], vd_all[:, 0], _ = x_ref.sample(times)  # position, velocity, acceleration
xd_all[:, 2], vd_all[:, 2], _ = z_ref.sample(times)
log = {k: np.zeros(n) for k in ("t", "z", "fz", "fz_meas", "zd", "z_ref", "x", "fault")}
reading = np.zeros(6)
for i, t in enumerate(times):
    health = np.zeros(6)
    stale = STALE[0] <= t < STALE[1] or DROPOUT[0] <= t < DROPOUT[1]
    if stale:
        health[:] = F_STALE  # the driver holds its last sample and says so
    else:
        reading = np.clip(contact_wrench(x) + NOISE * rng.standard_normal(6), -F_RANGE, F_RANGE)
        health[np.abs(reading) >= F_RANGE] += F_FORCE_SAT
    fe = reading.copy()
    if abs(t - NAN_AT) < T / 2:
        fe[2] = np.nan  # a corrupted packet
    xd, vd = xd_all[i], vd_all[i]
    out = ctrl.step(x=x, v=v, fe=fe, xd=xd, vd=vd, fd=fd, health=health)
    a = out.acc_ref.copy()  # the outputs are views, overwritten by the next step
    log["t"][i], log["z"][i], log["x"][i] = t, x[2], x[0]
    log["fz"][i], log["fz_meas"][i] = contact_wrench(x)[2], fe[2]
    log["zd"][i], log["z_ref"][i] = xd[2], out.x_ref[2]
    log["fault"][i] = out.fault[2]
    # the plant: the inner loop tracks acc_ref over the period
    x = x + v * T + 0.5 * a * T**2
    v = v + a * T

# %%
# What happened
# -------------
t, fz, fault = log["t"], log["fz"], log["fault"]
pressing = (t > 1.2) & (t < 1.5)
force_pressing = fz[pressing].mean()
force_end = fz[t > 2.8].mean()
print(f"force while pressing: {force_pressing:.1f} N (limit {fd[2]:.0f} N)")
print(f"force at the end:     {force_end:.1f} N, after sliding {1e3 * log['x'][-1]:.1f} mm")
print(f"impact peak:          {fz.max():.0f} N (the reading clips at {F_RANGE:.0f} N)")
print(f"penetration:          {1e3 * log['z'][-1]:.3f} mm (planned: 3 mm)")
for bit, name in ((F_INVALID, "invalid"), (F_STALE, "stale"), (F_FORCE_SAT, "force sat."),
                  (F_DROPOUT, "safe stop")):  # fmt: skip
    hit = t[(fault.astype(int) & bit) != 0]
    when = f"{hit[0]:.3f} .. {hit[-1]:.3f} s" if hit.size else "never"
    print(f"fault bit {bit:2d} ({name}): {hit.size} periods, {when}")

fig, (ax_f, ax_z, ax_b) = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
ax_f.plot(t, fz, label="contact force fz")
ax_f.plot(t, log["fz_meas"], lw=0.5, label="what the controller saw")
ax_f.axhline(fd[2], color="k", ls="--", lw=0.8, label="limit fd")
ax_f.set_ylabel("force [N]")
ax_f.legend(loc="lower right")
ax_z.plot(t, 1e3 * log["zd"], "k--", lw=0.8, label="planned zd")
ax_z.plot(t, 1e3 * log["z_ref"], label="compliant reference x_ref")
ax_z.plot(t, 1e3 * log["z"], label="tool z")
ax_z.axhline(0.0, color="grey", lw=0.5)
ax_z.set_ylabel("z [mm]")
ax_z.legend(loc="upper left")
ax_b.step(t, fault, where="post")
ax_b.set_yticks([0, 1, 2, 4, 16, 18])
ax_b.set_ylabel("fault bits (z)")
ax_b.set_xlabel("time [s]")
fig.suptitle("Force-impedance controller in a user's loop, 6 axes")
fig.tight_layout()
# sphinx_gallery_start_ignore
# Run directly (python examples/<this file>), the example saves its figures in the
# current folder and says where, then shows them if a window can open; sphinx-gallery
# captures the figures itself.
if "sphinx_gallery" not in sys.modules:
    from forceimpedance.plotting import save_script_figures

    save_script_figures(__file__)
# sphinx_gallery_end_ignore

# %%
# The approach at about 6 mm/s hits the surface with a peak above the sensor's range (bit
# 4 while the reading is clipped). The force then settles at the limit although the plan
# asks for 6 kN, and stays there while
# the tool slides. The three stale samples and the NaN leave the force undisturbed (bits
# 2 and 1); the 50 ms dropout sets bit 16 after ``max_age`` = 5 periods, the axes hold
# where they are, and the controller picks up again when the samples return. The compliant
# reference ``x_ref`` is what a position-controlled robot would be sent instead of
# ``acc_ref``.

"""
"Never exceed 30 N": a peak-force guarantee that includes the impact
====================================================================

The task: a 1-axis polishing tool on a robot with a 1 kHz torque loop and a 250 Hz outer
loop, parts from rubber (5e3 N/m) to aluminium (5e6 N/m), and a contact force that must
**never** exceed 30 N, the first impact included. The force limit ``fd`` of the
force-impedance controller is a steady-state cap: the impact on a stiff part overshoots
it, by more the faster the tool arrives. So the answer has two parts, both from the
package's tools:

1. gains that are stable over the whole stiffness range at the real rates
   (:func:`forceimpedance.analysis.design.design_contact`, the library behind
   ``fic design``): contact dynamics and the force-loop gain KF;
2. the largest approach speed for which every stiffness of the range stays under 30 N
   with those gains and ``fd = 20 N`` (:func:`forceimpedance.studies.peak_force.
   max_approach_speed`, behind ``fic design --max-force 30``), found by simulation of
   the 1-dof plant and checked at the boundary: at that speed under 30 N everywhere,
   1.2x faster over it somewhere.

The same answer on the command line, with the paper's free-space dynamics given::

    fic design --max-force 30 --fd 20 --ke-min 5e3 --ke-max 5e6 --controller-rate 250 \\
        --inner-rate 1000 --inner-loop second_order --inner-bandwidth 400 \\
        --Md 200 --Bd 1.2e4 --Kd 1.8e5

(without them ``fic design`` sizes the free-space dynamics too, Md 1800 kg and a stiffer
Kf 1.3e6 N/m, whose larger ramp error ``v Kf / KF`` allows only 0.165 mm/s here).

The tool's 3 kg does not appear: the torque loop carries it, and the 1-dof model is the
tool driven through that loop (``Gaa(s)``, modelled here as the paper's second-order
400 rad/s loop; docs/sizing.md says how to model yours). Below, the design is checked
again by direct simulation on stiffnesses the search did not use.

What the runs show: the reference presses on past the surface at the approach speed
``v``, so while it moves the force sits above ``fd`` by the ramp error ``v Kf / KF``
(5.3 N here); on aluminium the largest force is not the impact but the moment the
reference stops, when that error unwinds through the stiff surface's lightly damped
contact mode. The guarantee covers the whole run, both transients.
"""

# %%
# Gains for the whole range at 250 Hz / 1 kHz
# -------------------------------------------
import os
import sys

import matplotlib.pyplot as plt
import numpy as np

import forceimpedance as fi
from forceimpedance.analysis import LoopModel
from forceimpedance.analysis.design import design_contact
from forceimpedance.sim.rates import Rates
from forceimpedance.studies.peak_force import (
    FASTER,
    approach_reference,
    guarded_approach,
    max_approach_speed,
)

# the test suite sets this to run a shortened version (fewer stiffnesses)
QUICK = os.environ.get("FORCEIMPEDANCE_EXAMPLES_QUICK") == "1"

F_MAX, FD = 30.0, 20.0  # the hard limit and the controller's force limit [N]
KE_MIN, KE_MAX = 5e3, 5e6  # rubber to aluminium [N/m]
CONTROLLER_DT, INNER_DT = 4e-3, 1e-3  # 250 Hz outer loop, 1 kHz torque loop [s]
inner = fi.InnerLoop("second_order", 400.0)
loop = LoopModel.for_plant("1dof", CONTROLLER_DT, INNER_DT, inner)
free = fi.paper_impedance(1)  # free space: Md 200 kg, Bd 1.2e4 N s/m, Kd 1.8e5 N/m

proposal = design_contact(free, free, KE_MIN, KE_MAX, loop)
contact, KF = proposal.contact, proposal.design.KF
print(f"contact dynamics: Mf = {contact.M[0]:.4g} kg, Bf = {contact.B[0]:.4g} N s/m, "
      f"Kf = {contact.K[0]:.4g} N/m; KF = {KF:.4g} 1/s (stable over "
      f"{KE_MIN:.3g}..{KE_MAX * proposal.ke_margin:.3g} N/m, gain margin 2)")  # fmt: skip

# %%
# The largest approach speed under 30 N
# -------------------------------------
rates = Rates(INNER_DT / 10.0, INNER_DT, CONTROLLER_DT)
limit = max_approach_speed(F_MAX, FD, (KE_MIN, KE_MAX), free, contact, KF, rates=rates,
                           inner_loop=inner, n=2 if QUICK else 9)  # fmt: skip
print(f"approach at most {limit.speed * 1e3:.3g} mm/s (set by Ke = {limit.ke_worst:.3g} N/m): "
      f"peak {limit.peaks.max():.5g} N over the range and the sampling phases; {FASTER:g}x "
      f"faster {limit.peaks_faster.max():.4g} N; boundary checked: {limit.checked}")  # fmt: skip

# %%
# Checked again on other stiffnesses
# ----------------------------------
# Direct runs of the 1-dof plant on stiffnesses between the search's, at the proposed
# speed and 1.2x faster: the approach of the search (at rest, then at the speed from
# half a second before the surface, on to ``limit.depth`` past it, held).
# log-spaced from 1.5 x the softest to the stiffest / 1.2: none on the search's grid
others = np.geomspace(1.5 * KE_MIN, KE_MAX / 1.2, 3 if QUICK else 7)


def approach(speed, ke):
    ctrl = fi.ForceImpedanceController(CONTROLLER_DT, free, contact, KF=KF)
    lag = float(free.B[0]) * speed / float(free.K[0])  # the free-space tracking lag
    xd, duration = approach_reference(speed, limit.depth, lag)
    return fi.simulate_1dof(ctrl, fi.ElasticSurface(ke, 0.0), xd, fd=FD, duration=duration,
                            rates=rates, inner_loop=inner)  # fmt: skip


peak_at = np.array([approach(limit.speed, ke).fe.max() for ke in others])
peak_faster = np.array([approach(FASTER * limit.speed, ke).fe.max() for ke in others])
worst = approach(limit.speed, limit.ke_worst)
worst_faster = approach(FASTER * limit.speed, limit.ke_worst)
print(f"other stiffnesses: at the speed at most {peak_at.max():.4g} N, {FASTER:g}x faster "
      f"at most {peak_faster.max():.4g} N")  # fmt: skip

ramp_error = limit.speed * float(contact.K[0]) / KF  # [N] above fd while pressing on
print(f"ramp error while the reference presses on: {ramp_error:.3g} N above fd")

fig, (ax_peak, ax_hit, ax_stop) = plt.subplots(1, 3, figsize=(13, 4))
ax_peak.semilogx(limit.stiffnesses, limit.peaks, "o-", label=f"{limit.speed * 1e3:.3g} mm/s")
ax_peak.semilogx(limit.stiffnesses, limit.peaks_faster, "s-",
                 label=f"{FASTER:g}x faster")  # fmt: skip
ax_peak.semilogx(others, peak_at, "k^", label="other stiffnesses")
ax_peak.semilogx(others, peak_faster, "kv")
ax_peak.axhline(F_MAX, color="r", ls="--", label=f"hard limit {F_MAX:g} N")
ax_peak.axhline(FD, color="g", ls=":", label=f"fd {FD:g} N")
ax_peak.set(xlabel="surface stiffness Ke [N/m]", ylabel="peak contact force [N]",
            title="Peak force over the range")  # fmt: skip
ax_peak.legend(fontsize=8)
for res, speed, label in ((worst, limit.speed, "proposed speed"),
                          (worst_faster, FASTER * limit.speed, f"{FASTER:g}x faster")):  # fmt: skip
    hit = res.t[np.argmax(res.fe > 0.0)]  # first contact
    stop = hit + limit.depth / speed  # the reference reaches its depth and stops
    near = (res.t > hit - 0.2) & (res.t < hit + 1.5)
    ax_hit.plot(res.t[near] - hit, res.fe[near], label=label)
    near = (res.t > stop - 1.0) & (res.t < stop + 1.5)
    ax_stop.plot(res.t[near] - stop, res.fe[near], label=label)
for ax, title, xlabel in ((ax_hit, "the impact", "time from first contact [s]"),
                          (ax_stop, "the reference stops", "time from the stop [s]")):  # fmt: skip
    ax.axhline(F_MAX, color="r", ls="--")
    ax.axhline(FD, color="g", ls=":")
    ax.set(xlabel=xlabel, ylabel="contact force [N]",
           title=f"Ke = {limit.ke_worst:.3g} N/m: {title}")  # fmt: skip
    ax.legend(fontsize=8)
fig.tight_layout()

# %%
# Faster where the part cannot be: a guarded approach
# ---------------------------------------------------
# 0.26 mm/s all the way is slow. The peak is set by the speed at which the tool meets the
# part, so the reference may run fast (here 20 mm/s) where the part cannot be and slow
# down to the guaranteed speed before the nearest position the part may have (here it
# lies anywhere from 0 to 3 mm): early enough that the tool itself runs at that speed for
# half a second before it (``studies.peak_force.guarded_approach``, checked with the
# part at both ends of that band, on the range and at every sampling phase).
guarded = guarded_approach(limit, 20e-3, (0.0, 3e-3), free, contact, KF, rates=rates,
                           inner_loop=inner)  # fmt: skip
print(f"guarded approach: {guarded.fast * 1e3:g} mm/s, slowed to {guarded.slow * 1e3:.3g} mm/s "
      f"by {guarded.guard * 1e3:.3g} mm: peak {guarded.peaks.max():.5g} N (under "
      f"{F_MAX:g} N: {guarded.holds}); a part 3 mm out met after {guarded.contact_time:.3g} s "
      f"(constant {guarded.slow * 1e3:.3g} mm/s: {guarded.contact_time_slow:.3g} s); at a "
      f"constant 20 mm/s the same gains hit {guarded.peaks_fast.max():.4g} N")  # fmt: skip

# sphinx_gallery_start_ignore
# Run directly (python examples/<this file>), the example saves its figures in the
# current folder and says where, then shows them if a window can open; sphinx-gallery
# captures the figures itself.
if "sphinx_gallery" not in sys.modules:
    from forceimpedance.plotting import save_script_figures

    save_script_figures(__file__)
# sphinx_gallery_end_ignore

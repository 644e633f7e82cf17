"""
Choosing KF and the contact dynamics for an uncertain stiffness
===============================================================

The force loop's gain KF sets how fast the force settles at its limit, and how stiff a
surface the loop stays stable on: with an ideal inner loop eq. 16 of the paper bounds it by
``Bd (Kd + Ke) / (Md Ke)``, and a real inner loop and the 500 Hz sampling shrink the bound
further. When the surface's stiffness is known only to a range, KF must be stable over all
of it. :func:`forceimpedance.analysis.design.design_kf` (the library behind ``fic design``)
computes the bound of the sampled loop over the range and divides the worst one by a gain
margin.

Here the stiffness lies anywhere between 1e4 N/m (a rubber pad) and 2e6 N/m (the paper's
surface), the inner loop is a first-order loop of 400 rad/s bandwidth, and we check the
design in simulation at both ends of the range.
"""

# %%
# The bound over the range, and the design
# ----------------------------------------
import os
import sys

import matplotlib.pyplot as plt

import forceimpedance as fi
from forceimpedance import analysis
from forceimpedance.analysis.design import design_kf
from forceimpedance.analysis.symbolic import kf_bound_ke_infinity

# the test suite sets this to run a shortened version (fewer grid points, shorter runs)
QUICK = os.environ.get("FORCEIMPEDANCE_EXAMPLES_QUICK") == "1"

imp = fi.paper_impedance(1)  # Md 200 kg, Bd 1.2e4 N s/m, Kd 1.8e5 N/m
loop = fi.InnerLoop("first_order", 400.0)
KE_MIN, KE_MAX = 1e4, 2e6  # [N/m]
design = design_kf(imp, imp, KE_MIN, KE_MAX, inner_loop=loop, gain_margin=2.0,
                   n=7 if QUICK else 25)  # fmt: skip
print(f"worst sampled-loop bound: {design.kf_worst:.1f} 1/s at Ke = {design.ke_worst:.3g} N/m")
print(f"designed KF (margin 2):   {design.KF:.1f} 1/s")
print(f"eq. 16 at Ke_max (ideal inner loop): "
      f"{analysis.kf_bound_eq16(200.0, 1.2e4, 1.8e5, KE_MAX):.1f} 1/s")  # fmt: skip

# %%
# Faster contact dynamics raise the bound
# ---------------------------------------
# The bound grows with the contact dynamics' speed: for a very stiff surface it tends to
# ``Bf Kf Mx / (Kx Mf^2)`` (the Ke-independent bound, ideal inner loop,
# :func:`forceimpedance.analysis.symbolic.kf_bound_ke_infinity`). Doubling the contact
# damping and stiffness (Bf 2.4e4 N s/m, Kf 3.6e5 N/m) keeps the free-space behaviour and
# raises what KF may be fourfold.
faster = fi.Impedance(200.0, 2.4e4, 3.6e5)
design_fast = design_kf(imp, faster, KE_MIN, KE_MAX, inner_loop=loop, gain_margin=2.0,
                        n=7 if QUICK else 25)  # fmt: skip
print(f"faster contact dynamics: worst bound {design_fast.kf_worst:.1f} 1/s, "
      f"designed KF {design_fast.KF:.1f} 1/s")  # fmt: skip
print(f"Ke-independent bound, paper / faster: {kf_bound_ke_infinity(imp, imp):.1f} / "
      f"{kf_bound_ke_infinity(imp, faster):.1f} 1/s")  # fmt: skip

# %%
# Checking the choice in simulation
# ---------------------------------
# The 1-dof plant with the same inner loop is sent 20 mm into the surface (at 20 mm/s)
# against a 100 N limit, at both ends of the stiffness range: with the designed KF, with three times
# the worst bound, and with the faster contact dynamics and their own design.
DURATION = 3.0 if QUICK else 6.0  # [s]
reference = fi.Waypoints((0.2, 1.2), (-1e-3, 20e-3))


def press(KF, ke, contact=imp):
    ctrl = fi.ForceImpedanceController(2e-3, imp, contact, KF=KF)
    return fi.simulate_1dof(ctrl, fi.ElasticSurface(ke), reference, fd=100.0,
                            duration=DURATION, inner_loop=loop)  # fmt: skip


runs = {}
cases = (("designed", design.KF, imp), ("3x the bound", 3.0 * design.kf_worst, imp),
         ("faster contact", design_fast.KF, faster))  # fmt: skip
for label, gain, contact in cases:
    for ke in (KE_MIN, KE_MAX):
        res = press(gain, ke, contact)
        late = res.t > DURATION - 0.5
        runs[label, ke] = res
        print(f"{label:14s} KF {gain:5.1f} 1/s, Ke {ke:.0e} N/m: last 0.5 s "
              f"{res.fe[late].min():6.1f} .. {res.fe[late].max():6.1f} N")  # fmt: skip

# %%
# The figure: the bound over the range with both designs, and the force traces.
fig, (ax_b, ax_f) = plt.subplots(1, 2, figsize=(11, 4.2))
ax_b.loglog(design.ke, design.kf_bound, label="bound, paper contact dynamics")
ax_b.loglog(design_fast.ke, design_fast.kf_bound, label="bound, faster contact dynamics")
ax_b.axhline(design.KF, color="C0", ls="--", lw=0.8, label=f"designed KF {design.KF:.1f}")
ax_b.axhline(design_fast.KF, color="C1", ls="--", lw=0.8,
             label=f"designed KF {design_fast.KF:.1f}")  # fmt: skip
ax_b.set_xlabel("surface stiffness Ke [N/m]")
ax_b.set_ylabel("largest stable KF [1/s]")
ax_b.legend(fontsize=8)
for (label, ke), res in runs.items():
    color = {"designed": "C0", "3x the bound": "C3", "faster contact": "C1"}[label]
    ls = "-" if ke == KE_MAX else "--"
    alpha = 0.35 if label == "3x the bound" else 1.0
    ax_f.plot(res.t, res.fe, ls, color=color, lw=1, alpha=alpha,
              label=f"{label}, Ke {ke:.0e} N/m")  # fmt: skip
ax_f.axhline(100.0, color="k", lw=0.5)
ax_f.set_ylim(-20, 300)
ax_f.set_xlabel("time [s]")
ax_f.set_ylabel("contact force [N]")
ax_f.legend(fontsize=8)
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
# With the designed gain the force settles at 100 N on both surfaces, slowly on the soft
# one: there the force loop moves the reference at a rate of about ``KF Ke / (Kf + Ke)``
# (0.6 1/s at 1e4 N/m), on the stiff one at nearly ``KF``. Three times the
# worst bound oscillates on the stiff surface. The faster contact dynamics allow a gain
# four times larger, and the force settles correspondingly faster. ``fic design --ke-min
# 1e4 --ke-max 2e6 --inner-loop first_order --out out/design`` prints the same design and
# draws the stability maps.

"""
The paper's two cases on the RCID, and changing one parameter
=============================================================

Section 4 of the paper simulates the force-impedance controller on the RCID, a 6-dof
Gough-Stewart mini-manipulator carried by an industrial robot, in two cases:

1. *force limited impedance control*: the tool presses 0.3 mm into a flat surface (about
   50 N by the impedance), slides along it at 5 mm/s and meets a 2 mm hump the plan does not
   know of; the force limit of 100 N caps what the hump would press (about 400 N);
2. *position limited force control*: planned from a wrong surface model, the tool tracks a
   force profile while sliding; the position reference is deep enough for the force limit
   always to be reached, and the controller tracks the limit.

Both are shipped scenarios (TOML files, ``fic scenarios``): a scenario is data, and
:meth:`~forceimpedance.studies.scenario.Scenario.with_overrides` changes any key of it the
way ``fic run case1 --set surface.stiffness=2e5`` does.
"""

# %%
# Run both cases
# --------------
import sys

import matplotlib.pyplot as plt

from forceimpedance.sim.rcid import simulate_rcid
from forceimpedance.studies.metrics import scenario_metrics
from forceimpedance.studies.scenario import load, registry

for name, description in registry().items():
    print(f"{name}: {description}")

results = {}
for name in ("case1", "case2"):
    scenario = load(name)
    run = scenario.build()  # every value validated; an RCIDRun
    res = simulate_rcid(run)
    results[name] = res, scenario_metrics(res, run, scenario.data["metrics"])

m1, m2 = results["case1"][1], results["case2"][1]
print(f"case 1: flat force {m1['flat_force_N']:.1f} N "
      f"(the impedance predicts {m1['impedance_prediction_N']:.1f} N), "
      f"over the hump at most {m1['hump_force_max_N']:.1f} N (limit 100 N)")  # fmt: skip
print(f"case 2: force error {m2['force_rms_error_N']:.2f} N RMS, "
      f"{m2['force_error_max_N']:.2f} N at most, while tracking the limit")  # fmt: skip

# %%
# Change one parameter
# --------------------
# The same case 1 on a surface ten times softer (2e5 N/m). Along the flat part the force is
# what the desired stiffness Kd in series with the surface's gives for the 0.3 mm the
# reference goes in, ``Kd Ke / (Kd + Ke) d``; the hump still meets the 100 N limit.
soft = load("case1").with_overrides(["surface.stiffness=2e5"])
soft_run = soft.build()
soft_res = simulate_rcid(soft_run)
m_soft = scenario_metrics(soft_res, soft_run, soft.data["metrics"])
kd, ke, depth = 1.8e5, 2e5, 0.3e-3
print(f"soft surface: flat force {m_soft['flat_force_N']:.1f} N, "
      f"Kd Ke / (Kd + Ke) d = {kd * ke / (kd + ke) * depth:.1f} N; "
      f"over the hump at most {m_soft['hump_force_max_N']:.1f} N")  # fmt: skip

# %%
# The normal force and the normal position of the tool tip, as in the paper's Fig. 6.
fig, axes = plt.subplots(2, 2, sharex="col", figsize=(11, 6))
for col, (name, title) in enumerate((("case1", "case 1: over a hump"),
                                     ("case2", "case 2: tracking the force limit"))):  # fmt: skip
    res = results[name][0]
    ax_f, ax_z = axes[0, col], axes[1, col]
    ax_f.plot(res.t, res.fe_z, label="contact force")
    ax_f.plot(res.t, res.fd, "k--", lw=0.8, label="force limit fd")
    if name == "case1":
        ax_f.plot(soft_res.t, soft_res.fe_z, lw=1, label="softer surface (2e5 N/m)")
    ax_f.set_ylabel("normal force [N]")
    ax_f.set_title(title)
    ax_f.legend(fontsize=8)
    ax_z.plot(res.t, 1e3 * res.xd_z, "k--", lw=0.8, label="planned z")
    ax_z.plot(res.t, 1e3 * res.tip_z, label="tool tip z")
    ax_z.plot(res.t, 1e3 * res.surface_z, color="grey", lw=0.8, label="surface under the tip")
    ax_z.set_ylabel("z [mm] (into the surface: +)")
    ax_z.set_xlabel("time [s]")
    ax_z.legend(fontsize=8)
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
# ``fic reproduce --out out/paper`` runs both cases, writes the six panels of Fig. 6 and
# checks the numbers against the paper (``metrics.md``).

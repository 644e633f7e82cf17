"""
The controller on a robot arm in MuJoCo: torque and position interfaces
=======================================================================

The same force-impedance controller (the same object and compiled law as on the RCID) drives
a Kinova Jaco arm simulated in MuJoCo (optional extra ``mujoco``; the model ships with
dm_control). A 1 kg tool hangs on a wrist force/torque sensor with a 2 N bias and 0.1 N
noise; before the run the arm identifies the bias and the tool's mass and centre of mass by
least squares from static poses, and the controller sees the tared, gravity-compensated
wrench. Two interfaces reach the arm:

* **torque**: a 1 kHz operational-space inner loop turns the controller's acceleration
  reference into joint torques (MuJoCo's mass matrix and Jacobians);
* **position**: the controller's compliant position reference ``x_ref`` goes through inverse
  kinematics to a joint position servo, as on an industrial robot or a ros2_control position
  interface.

The scenario ``arm_case1`` is the paper's case 1 on the arm (``fic run arm_case1 --set
arm.interface=position``). Here the flat-contact force is compared with the impedance's
prediction ``Kd Ke / (Kd + Ke) d`` on both interfaces, and (in the full run) the hump meets
the 100 N limit.
"""

# %%
# Run case 1 on both interfaces
# -----------------------------
import os
import sys

import matplotlib.pyplot as plt

from forceimpedance.studies.metrics import scenario_metrics
from forceimpedance.studies.scenario import load, simulate

QUICK = os.environ.get("FORCEIMPEDANCE_EXAMPLES_QUICK") == "1"
# the quick run (the tests) only presses at x = 0 and holds; the full run is the whole case
SHORT = ["duration=1.8", "task.x_times=[0.0]", "task.x=[0.0]", "task.x_rates=[0.0]",
         "task.z_times=[0.2, 0.9]", "task.z=[-0.003, 0.0003]"]  # fmt: skip

KD, KE, DEPTH = 1.8e5, 2e6, 3e-4  # N/m, N/m, m: the paper's Kd, the surface, the depth
prediction = KD * KE / (KD + KE) * DEPTH  # [N]
results = {}
for interface in ("torque", "position"):
    scenario = load("arm_case1").with_overrides(
        [f"arm.interface={interface}", *(SHORT if QUICK else [])]
    )
    run = scenario.build()
    res = simulate(run)
    flat = res.fe_z[(res.t > 1.3) & (res.t < 1.8)] if QUICK else None
    metrics = None if QUICK else scenario_metrics(res, run, scenario.data["metrics"])
    results[interface] = res, flat, metrics
    held = flat.mean() if QUICK else metrics["flat_force_N"]
    print(f"{interface:8s}: flat force {held:.2f} N (prediction {prediction:.2f} N), "
          f"identified tool {res.meta['payload_mass_kg']:.4f} kg, "
          f"bias {res.meta['ft_bias'][2]:.3f} N")  # fmt: skip
    if not QUICK:
        print(f"          hump force max {metrics['hump_force_max_N']:.1f} N (limit 100 N)")

# %%
# The normal force on both interfaces
# -----------------------------------
fig, ax = plt.subplots(figsize=(7, 3.5))
for interface, (res, _, _) in results.items():
    ax.plot(res.t, res.fe_z, label=f"{interface} interface")
ax.axhline(prediction, color="k", ls=":", label="impedance prediction")
ax.axhline(100.0, color="r", ls="--", label="force limit fd")
ax.set_xlabel("time [s]")
ax.set_ylabel("normal force [N]")
ax.legend(loc="best")
fig.tight_layout()
# sphinx_gallery_start_ignore
# Run directly (python examples/<this file>), the example saves its figures in the
# current folder and says where, then shows them if a window can open; sphinx-gallery
# captures the figures itself.
if "sphinx_gallery" not in sys.modules:
    from forceimpedance.plotting import save_script_figures

    save_script_figures(__file__)
# sphinx_gallery_end_ignore

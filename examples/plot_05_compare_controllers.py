"""
Comparing the controllers on the contact suite
==============================================

``fic compare`` runs the force-impedance controller and four baselines on a suite of
contact cases (the suite is a TOML file, format in :doc:`/formats`; the shipped one is
``contact``) and writes ``docs/benchmarks.md``. The baselines:

- ``impedance``: conventional impedance control (the paper's Fig. 1, eq. 2), no force loop;
- ``hybrid``: hybrid force/position control with a contact switch (after Raibert and Craig);
- ``parallel``: parallel force/position control (after Chiaverini and Sciavicco);
- ``force_tracking``: impedance about a reference adapted to track the force.

For the force-impedance controller ``fd`` is a *limit*; for the baselines it is the force
to track. Here are four of the cases: a slow approach, a surface that rises 2 mm under the
tool, a part bonded to the tool that is pulled off, and the RCID pressing on a surface
inclined by 0.1 that the plan takes as flat.
"""

# %%
# Run the cases with every controller
# -----------------------------------
import sys

import matplotlib.pyplot as plt

from forceimpedance.controllers import controller_names
from forceimpedance.studies.compare import load_suite, run_case

CASES = ("approach_2mm_s", "hump_2mm", "pull_off", "rcid_incline")
cases = [c for c in load_suite("contact") if c.name in CASES]
rows = [run_case(case, name) for case in cases for name in controller_names()]

# %%
# A few of the metrics (``forceimpedance.studies.metrics.contact_metrics``): the largest
# force after first contact, the largest excess over fd, the mean force of the steady
# window and the largest tangential drift (RCID).
print(f"{'case':16s} {'controller':15s} {'impact':>8s} {'over fd':>8s} {'steady':>8s} "
      f"{'drift':>7s}")  # fmt: skip
print(f"{'':16s} {'':15s} {'[N]':>8s} {'[N]':>8s} {'[N]':>8s} {'[mm]':>7s}")


def cell(value, width=8, digits=1):
    """A metric, or '-' where it is undefined (no contact, no window, no tangential axis)."""
    return f"{value:{width}.{digits}f}" if value is not None else f"{'-':>{width}s}"


for r in rows:
    print(f"{r['case']:16s} {r['controller']:15s} {cell(r['impact_peak_N'])} "
          f"{cell(r['overshoot_N'])} {cell(r['steady_force_N'])} "
          f"{cell(r['drift_mm'], 7, 2)}")  # fmt: skip

# %%
# The force of every controller in each case. Approaching, the baselines and the
# force-impedance controller settle at fd = 50 N, the impedance alone at what its stiffness
# and the 0.5 mm reference give. On the hump (fd = 100 N, the reference 0.3 mm deep) the
# force-impedance controller presses about 50 N as an impedance, and the limit caps what the
# rising surface adds; the baselines track 100 N throughout, and the impedance alone
# presses almost 400 N. Pulled off, the controllers pull as hard as their stiffness
# demands, while the force-impedance controller's pull limit ``-alpha fd`` (-12.5 N) holds.
# On the inclined surface the parallel controller, which controls the whole force vector,
# slides along the incline.
fig, axes = plt.subplots(2, 2, figsize=(11, 7))
for ax, case in zip(axes.flat, cases, strict=True):
    for r in rows:
        if r["case"] == case.name and r["_trace"] is not None:
            t, fe, fd = r["_trace"]
            ax.plot(t, fe, lw=1, label=r["controller"])
    ax.plot(t, fd, "k--", lw=0.8, label="fd")
    ax.set_title(f"{case.name} ({case.plant})", fontsize=10)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("contact force [N]")
axes[0, 0].legend(fontsize=8)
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
# ``fic compare --out out/compare --doc docs/benchmarks.md`` runs all the cases of the
# suite (``--quick``: the marked subset) and writes the tables of :doc:`/benchmarks`.

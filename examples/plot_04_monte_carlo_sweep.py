"""
A Monte Carlo sweep of case 2 over stiffness and sensor noise
=============================================================

How well does the force-impedance controller track the force limit of the paper's case 2
when the surface's stiffness and the force sensor's noise are not what was assumed? A
sweep draws both at random, runs the scenario once per draw and tabulates its metrics.
The sweep is data too (a TOML *spec*, format in :doc:`/formats`); ``fic sweep SPEC --out
DIR`` runs it on all local cores or on a Dask cluster, resumably. Here it runs in this
process through :mod:`forceimpedance.studies.sweep`.
"""

# %%
# The spec
# --------
# Monte Carlo draws of the surface stiffness (log-uniform over 1e5 .. 2e6 N/m), the noise of
# the force channels (log-uniform, standard deviation 0.01 .. 2 N) and the noise seed.
import os
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from forceimpedance.studies.sweep import run_sweep
from forceimpedance.studies.sweep_spec import load_spec

# the test suite sets this to run a shortened version (fewer draws)
QUICK = os.environ.get("FORCEIMPEDANCE_EXAMPLES_QUICK") == "1"
SAMPLES = 5 if QUICK else 40

SPEC = f"""
scenario = "case2"
mode = "monte_carlo"
samples = {SAMPLES}
seed = 7

[parameters]
"surface.stiffness" = {{log_uniform = [1e5, 2e6]}}
"sensors.force_noise" = {{log_uniform = [0.01, 2.0]}}
"seed" = {{integers = [0, 1000]}}
"""

# %%
# Run it
# ------
# ``load_spec`` validates every point against the scenario before anything runs;
# ``run_sweep`` writes one file per finished point and ``results.csv`` at the end (a rerun
# on the same folder computes only what is missing).
with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "sweep_case2_mc.toml"
    path.write_text(SPEC)
    spec = load_spec(path)
    summary = run_sweep(spec, Path(tmp) / "out", workers=1, progress=False)
    print((Path(tmp) / "out" / "results.csv").read_text().splitlines()[0])

rows = [r for r in summary["rows"] if r["status"] == "ok"]
print(f"{summary['points']} points, {summary['failed']} failed")
ke = np.array([r["surface.stiffness"] for r in rows])
noise = np.array([r["sensors.force_noise"] for r in rows])
rms = np.array([r["force_rms_error_N"] for r in rows])
peak = np.array([r["impact_force_peak_N"] for r in rows])
for name, values in (("RMS force error [N]", rms), ("impact peak [N]", peak)):
    print(f"{name}: median {np.median(values):.2f}, range {values.min():.2f} .. {values.max():.2f}")

# %%
# The RMS error of the force-controlled phase against both parameters. Below about 0.1 N
# of noise the error is that of tracking the profile itself (about 1.2 N, the case's own
# figure); above, it grows in proportion to the noise, to several times its standard
# deviation: the measured force enters the acceleration reference through the contact
# admittance (``-fe / Mf``), and the tool's resulting jitter against the surface is a
# force. Over this range the stiffness matters far less than the noise.
fig, (ax_s, ax_n) = plt.subplots(1, 2, figsize=(11, 4.2))
sc = ax_s.scatter(ke, noise, c=rms, cmap="viridis")
ax_s.set_xscale("log")
ax_s.set_yscale("log")
ax_s.set_xlabel("surface stiffness [N/m]")
ax_s.set_ylabel("force sensor noise (std) [N]")
fig.colorbar(sc, ax=ax_s, label="RMS force error [N]")
ax_n.loglog(noise, rms, "o")
ax_n.set_xlabel("force sensor noise (std) [N]")
ax_n.set_ylabel("RMS force error, 5 .. 13 s [N]")
fig.suptitle(f"Case 2, {len(rows)} Monte Carlo draws")
fig.tight_layout()
# sphinx_gallery_start_ignore
# Run directly (python examples/<this file>), the example saves its figures in the
# current folder and says where, then shows them if a window can open; sphinx-gallery
# captures the figures itself.
if "sphinx_gallery" not in sys.modules:
    from forceimpedance.plotting import save_script_figures

    save_script_figures(__file__)
# sphinx_gallery_end_ignore

"""
Your own control law, in one file
=================================

A control law is a plug-in (:mod:`forceimpedance.laws`): its parameter and state records,
one compiled step, a controller class and one :func:`~forceimpedance.laws.register` call.
Registered, it runs through every simulator (``simulate_1dof``, the RCID, the arm), the
comparison (``fic compare --law FILE --controllers NAME``), sweeps (a scenario's
``law_file`` key) and the linear analysis.

The law here is a baseline the suite lacks: impedance control whose spring force is
clipped to ``f_max`` (the idea of KUKA's ``setMaxControlForce``), per axis::

    F = clip(Kx (xd - x), -f_max, f_max) + Bx (vd - v)
    Mx (a - ad) = -fe + F

At rest in contact ``fe = F``: the force settles at or below ``f_max`` on any surface; in
free space the clip limits the approach's acceleration too. The damping stays outside the
clip: clipping the whole spring-damper force leaves a saturated axis undamped (200 kg on
the part bounces). Nothing caps the impact's transient. (On a position-interface robot its
compliant reference is the one-step target ``x + (F - fe) / Kx``.)
"""

# %%
# The law
# -------
# Records: every field float64, after the shared header ``max_age, Mx, Bx``
# (``Mx``, ``Bx`` are also what the safe stop brakes with). The step gets every axis's rows
# and the axis ``i``, reads them by column constants and returns 0 (written) or 1
# (overflow: the guard holds the outputs).
import sys

import numpy as np

from forceimpedance import laws
from forceimpedance.controllers import Controller
from forceimpedance.kernels.controller import DEFAULT_MAX_AGE, O_ACC, O_VREF, O_XREF
from forceimpedance.kernels.jit import law_kernel

NAME = "clipped_impedance"
PARAMS, STATE = laws.layout(NAME, params=("Kx", "f_max"), state=("f_cmd",))
MX, BX, KX, F_MAX = laws.index_of(PARAMS, "Mx Bx Kx f_max")
(F_CMD,) = laws.index_of(STATE, "f_cmd")


@law_kernel
def step(p, s, i, x, v, fe, xd, vd, ad, fd, freeze, out):
    """Impedance with its spring force clipped to f_max (fd is not used)."""
    f = min(max(p[i, KX] * (xd - x), -p[i, F_MAX]), p[i, F_MAX]) + p[i, BX] * (vd - v)
    acc = ad + (f - fe) / p[i, MX]
    if not np.isfinite(acc):
        return 1
    out[i, O_ACC] = acc
    out[i, O_XREF] = x + (f - fe) / p[i, KX]
    out[i, O_VREF] = vd
    s[i, F_CMD] = f
    return 0


class ClippedImpedanceController(Controller):
    """Impedance control with the spring force clipped to ``f_max`` [N] per axis."""

    def __init__(self, period, impedance, f_max=30.0):
        p = np.zeros(impedance.n_axes, dtype=PARAMS)
        p["max_age"] = DEFAULT_MAX_AGE
        p["Mx"], p["Bx"], p["Kx"] = impedance.M, impedance.B, impedance.K
        p["f_max"] = f_max
        super().__init__(period, LAW, p)


LAW = laws.register(laws.Law(
    name=NAME, description="impedance, spring force clipped to f_max (setMaxControlForce)",
    params=PARAMS, state=STATE, step=step,
    build=lambda period, free, contact, options: ClippedImpedanceController(
        period, free, **dict(options)),
    options=("f_max",), signals=("f_cmd",), units={"f_cmd": "N"},
    # affine where the clip does not act: read with f_max = inf
    linear=laws.LinearRegime(state=(), params={"f_max": np.inf}),
    module=__name__,
))  # fmt: skip

# %%
# Run it against the paper's law
# ------------------------------
# The same task for both: a 1-dof tool pressing 2 mm into a 1e5 N/m part, limit 30 N.
import matplotlib.pyplot as plt  # noqa: E402

import forceimpedance as fi  # noqa: E402
from forceimpedance.analysis.discrete import controller_loop  # noqa: E402

imp = fi.paper_impedance(1)
ramp = fi.Waypoints([0.0, 1.0], [-1e-3, 2e-3])  # from 1 mm above the part to 2 mm into it
runs = {
    "clipped_impedance (f_max 30 N)": fi.simulate_1dof(
        ClippedImpedanceController(2e-3, imp, f_max=30.0), fi.ElasticSurface(1e5), ramp,
        duration=2.0),
    "force_impedance (fd 30 N)": fi.simulate_1dof(
        fi.ForceImpedanceController(2e-3, imp), fi.ElasticSurface(1e5), ramp, fd=30.0,
        duration=2.0),
}  # fmt: skip
for label, r in runs.items():
    print(f"{label:32s} peak {r.fe.max():6.1f} N, final {r.fe[-1]:6.2f} N")

# %%
# Both settle at 30 N. While the reference moves into the part, the clipped law presses
# harder than ``f_max``: its damping term ``Bx (vd - v)`` acts on top of the clip (Bx vd =
# 36 N at the ramp's 3 mm/s), where the force-impedance controller's limit acts on the
# whole force.
#
# The linear analysis reads the law off its own step: the sampled loop's poles on the
# part, unclipped (the 1 kHz inner loop ideal, controller at 500 Hz).
loop = controller_loop(ClippedImpedanceController(2e-3, imp), Ke=1e5)
print(f"spectral radius {loop.spectral_radius():.4f} (stable: {loop.is_stable()})")

fig, ax = plt.subplots(figsize=(7, 3.5))
for label, r in runs.items():
    ax.plot(r.t, r.fe, label=label)
ax.axhline(30.0, color="k", lw=0.8, ls=":")
ax.set_xlabel("t [s]")
ax.set_ylabel("contact force [N]")
ax.legend()
fig.tight_layout()
# sphinx_gallery_start_ignore
# Run directly (python examples/<this file>), the example saves its figures in the
# current folder and says where, then shows them if a window can open; sphinx-gallery
# captures the figures itself.
if "sphinx_gallery" not in sys.modules:
    from forceimpedance.plotting import save_script_figures

    save_script_figures(__file__)
# sphinx_gallery_end_ignore

"""The stiffness-adaptive force loop frozen at an estimate, on both plants' sampled models.

With its estimate ``Ke_hat`` held (the estimate's update rates set to zero in a copy of the
parameters), one step of :func:`forceimpedance.kernels.controller.controller_step` in the
adaptive form, push integrator active and the surface feed-forward fully on, is affine in
``[x_delta, v_delta, w, f_rate, f_prev]`` (the last two: the lead's filtered force rate
and the last force sample) and the inputs, where ``w = u_push - c s_prev`` is the push
integrator less the weighted surface estimate ``s = x - fe / Ke_hat`` of the previous
step (``c`` the feed-forward's weight; 0 while ``Ke_hat >= FF_EVIDENCE ke_max``, where the
kernel leaves the feed-forward off). The kernel applies the feed-forward on one side
only (a push integrator follows a surface coming toward the tool while the force is over
the limit, beyond a dead band), so
the law is piecewise affine: these maps are its regime with the feed-forward applied; the
other regime is the law with ``surface_ff = 0``. Likewise the admittance's relaxation
(``relax``) acts in the direction of the force error only: these maps have it acting, the
law with ``relax = 0`` is the regime where it is clamped. In the first regime the feed-forward then
is a direct feedthrough of
``c s(x, fe)`` into the integrator's output and ``w`` integrates ``gi (fd - fe)`` only. The
maps are read off the kernel (as :mod:`forceimpedance.controllers.linear` does for the
other forms) and closed around the 1-dof model (:mod:`.discrete`) or the RCID axis model
(:mod:`.rcid_axis`). On an elastic surface with ``Ke_hat = Ke`` the feedthrough is zero
(``x - Ke x / Ke = 0``) and the loop is the Fig. 4 loop with the scheduled gains.
"""

from __future__ import annotations

import functools

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.discrete import _assemble, _plant_blocks, largest_stable_gain
from forceimpedance.analysis.rcid_axis import U as RCID_U
from forceimpedance.analysis.rcid_axis import _period_parts
from forceimpedance.controllers.linear import step_once
from forceimpedance.controllers.registry import law_of
from forceimpedance.laws.adaptive import FF_EVIDENCE, FROZEN
from forceimpedance.laws.adaptive import LAW as ADAPTIVE
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.plants.rcid.params import RCIDParams

INPUTS = ("x", "v", "fe", "xd", "vd", "ad", "fd")


def _frozen_params(params: np.ndarray, lam_scale: float) -> np.ndarray:
    """A copy of the first axis's parameters in the law's frozen regime
    (:data:`forceimpedance.laws.adaptive.FROZEN`), its bandwidth scaled by ``lam_scale``."""
    p = np.ascontiguousarray(params[:1]).copy()
    if law_of(p) is not ADAPTIVE:
        raise v.ParameterError(f"params must be an adaptive controller's ({ADAPTIVE.name})")
    for name, value in FROZEN.params.items():
        p[0][name] = value
    p[0]["lam"] = p[0]["lam"] * lam_scale
    return p


def _step(p, ke_hat, state3, w):
    """One kernel step in the coordinates ``[x_delta, v_delta, w, f_rate, f_prev]`` about
    the law's frozen regime (``f_prev`` about the regime's; the lead is linear in
    ``f_rate``, taken about 0)."""
    base = FROZEN.base_state
    f0, xp = base["f_prev"], base["x_prev"]
    # the kernel's feed-forward is off while the estimate is within 10 % of its prior
    c = float(p[0]["surface_ff"]) if ke_hat < FF_EVIDENCE * float(p[0]["ke_max"]) else 0.0
    f_prev = f0 + state3[4]
    state = {
        **base, "x_delta": state3[0], "v_delta": state3[1], "ke_hat": ke_hat,
        "f_prev": f_prev, "f_rate": state3[3], "u_push": state3[2] + c * (xp - f_prev / ke_hat),
    }  # fmt: skip
    s, y = step_once(p, state, w)
    w_next = s["u_push"] - c * (w[0] - w[2] / ke_hat)
    nxt = np.array([s["x_delta"], s["v_delta"], w_next, s["f_rate"], s["f_prev"] - f0])
    return nxt, y


def frozen_maps(params: np.ndarray, ke_hat: float, lam_scale: float = 1.0):
    """(A, B, C, D) of the adaptive law frozen at ``ke_hat``, state ``[x_delta, v_delta, w,
    f_rate, f_prev]`` (the low-passed force rate of the integrators' lead and the last
    force sample: the lead's filter).

    Parameters
    ----------
    params : np.ndarray
        ``PARAMS`` records of an adaptive controller (its ``params``); the first axis.
    ke_hat : float
        The held estimate [N/m], > 0.
    lam_scale : float
        Factor on the force-loop bandwidth ``lam`` [-] (1: the controller's own).

    Returns
    -------
    a : (5, 5) array
    b : (5, 7) array
        Inputs ``[x, v, fe, xd, vd, ad, fd]`` to next state (the ``fd`` column is a unit
        step of the limit from a baseline whose last limit was 0, so it also carries the
        lead's response to that step through ``r_rate``, which is not a state of these
        maps; the margins use fd held and do not read this column).
    c : (3, 5) array
        State to outputs ``[acc_ref, x_ref, v_ref]``.
    d : (3, 7) array
    """
    ke_hat = v.positive("ke_hat", ke_hat)
    p = _frozen_params(params, lam_scale)
    # the regime's baseline (the kernel clamps the relaxation's step at 0 on the other
    # side; relax = 0 in the parameters: that regime); w about u_push's, f_prev about its
    base = FROZEN.base_state
    s0 = np.array([base["x_delta"], 0.0, base["u_push"], 0.0, 0.0])
    w0 = np.array([float(FROZEN.base_inputs.get(n, 0.0)) for n in INPUTS])
    n0, y0 = _step(p, ke_hat, s0, w0)
    a, c = np.zeros((5, 5)), np.zeros((3, 5))
    for j in range(5):
        sj = s0.copy()
        sj[j] += 1.0
        n1, y1 = _step(p, ke_hat, sj, w0)
        a[:, j], c[:, j] = n1 - n0, y1 - y0
    b, d = np.zeros((5, 7)), np.zeros((3, 7))
    for j in range(7):
        wj = w0.copy()
        wj[j] += 1.0
        n1, y1 = _step(p, ke_hat, s0, wj)
        b[:, j], d[:, j] = n1 - n0, y1 - y0
    return a, b, c, d


def _closed(maps, Ke, plant, controller_dt, inner_dt, rcid_params):
    m = v.whole_multiple("controller_dt", controller_dt, "inner_dt", inner_dt)
    if plant == "1dof":
        phi, g_new, g_old, n = _plant_blocks(InnerLoop("ideal"), inner_dt, m, False)
        return _assemble(maps, phi, g_new, g_old, n, Ke, False), n + 2
    t0, fwd = _period_parts(maps, Ke, rcid_params or RCIDParams(), inner_dt, m, 2)
    for _ in range(m - 1):
        t0 = fwd @ t0
    return t0, RCID_U


@functools.lru_cache(maxsize=4096)
def _parts(key, params_bytes, ke_hat, Ke, plant, controller_dt, inner_dt, rcid_params):
    params = np.frombuffer(params_bytes, dtype=key)
    m0 = frozen_maps(params, ke_hat, 0.0)
    m1 = frozen_maps(params, ke_hat, 1.0)
    base, iw = _closed(m0, Ke, plant, controller_dt, inner_dt, rcid_params)
    top, _ = _closed(m1, Ke, plant, controller_dt, inner_dt, rcid_params)
    return base, top - base, iw


def bandwidth_margin(params: np.ndarray, Ke: float, ke_hat: float, plant: str = "1dof",
                     controller_dt: float = 2e-3, inner_dt: float = 1e-3,
                     rcid_params: RCIDParams | None = None) -> float:  # fmt: skip
    """Largest factor on the scheduled bandwidth that keeps the frozen loop stable.

    The loop on a surface of stiffness ``Ke`` with the estimate held at ``ke_hat``: the
    adaptive law (its schedule, contact damping and surface feed-forward, read off the
    kernel) closed around the 1-dof model (ideal inner loop, the benchmark suite's) or
    the RCID axis model at the given rates. A value above 1 is the gain margin of the
    schedule there; 0 means unstable for any force-loop gain.

    Parameters
    ----------
    params : np.ndarray
        ``PARAMS`` records of an adaptive controller (first axis used).
    Ke : float
        True surface stiffness [N/m], > 0.
    ke_hat : float
        Held estimate [N/m], > 0.
    plant : {"1dof", "rcid"}
        Which model.
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s].
    rcid_params : RCIDParams, optional
        The RCID (default parameters).

    Returns
    -------
    float
        The factor [-].

    Raises
    ------
    ParameterError
        If a value is out of range or ``params`` is not the adaptive form's.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.laws import AdaptiveForceImpedanceController
    >>> from forceimpedance.analysis.adaptive import bandwidth_margin
    >>> ctrl = AdaptiveForceImpedanceController(2e-3, fi.paper_impedance(1))
    >>> bandwidth_margin(ctrl.params, 1e5, 1e5) > 1.5
    True
    """
    if plant not in ("1dof", "rcid"):
        raise v.ParameterError(f"plant must be '1dof' or 'rcid', got {plant!r}")
    Ke = v.positive("Ke", Ke)
    ke_hat = v.positive("ke_hat", ke_hat)
    p = np.ascontiguousarray(params[:1])
    base, slope, iw = _parts(p.dtype, p.tobytes(), float(ke_hat), float(Ke), plant,
                             float(controller_dt), float(inner_dt), rcid_params)  # fmt: skip

    def stable(scale):
        return float(np.max(np.abs(np.linalg.eigvals(base + scale * slope)))) < 1.0

    keep = [i for i in range(base.shape[0]) if i != iw]
    impedance_only = float(np.max(np.abs(np.linalg.eigvals(base[np.ix_(keep, keep)])))) < 1.0
    return largest_stable_gain(stable, impedance_only, rtol=1e-3, start=0.05, cap=1e3)

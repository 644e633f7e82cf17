"""The stiffness-adaptive force loop frozen at an estimate, on both plants' sampled models.

With its estimate held (the law's frozen regime,
:data:`forceimpedance.laws.adaptive.FROZEN`: no information gain, no prediction error, so
the confidence is 1 and the schedule's stiffness ``1 / c_hat``), one step of the adaptive
law, push integrator active and the surface feed-forward acting, is affine in ``[x_delta,
v_delta, w, mf]`` and the inputs, where ``w = u_push - s_prev`` is the push integrator less
the surface estimate ``s = x - c_hat fe`` of the previous step and ``mf`` the high-pass
filter's low-passed force (the lead reads the force's rate as ``(fe - mf) / tau_hp``). The
kernel applies the feed-forward on one side only (a push integrator follows a surface coming
toward the tool while the force is over the limit, beyond a dead band), so the law is
piecewise affine: these maps are its regime with the feed-forward applied; the other regime
is the law with ``surface_ff = False``. In the first regime the feed-forward is a direct
feedthrough of ``s(x, fe)`` into the integrator's output and ``w`` integrates ``gi (fd - fe
- lead)`` only. The maps are read off the kernel (as :mod:`forceimpedance.controllers.linear`
does for the other forms) and closed around the 1-dof model (:mod:`.discrete`, with any
inner-loop model) or the RCID axis model (:mod:`.rcid_axis`). On an elastic surface with
``c_hat = 1/Ke`` the feedthrough is zero (``x - Ke x / Ke = 0``) and the loop is the Fig. 4
loop with the scheduled gains and the lead.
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
from forceimpedance.laws.adaptive import FROZEN
from forceimpedance.laws.adaptive import LAW as ADAPTIVE
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.plants.rcid.params import RCIDParams

INPUTS = ("x", "v", "fe", "xd", "vd", "ad", "fd")


def _frozen_params(params: np.ndarray, lam_scale: float, kappa: float) -> np.ndarray:
    """A copy of the first axis's parameters in the law's frozen regime
    (:data:`forceimpedance.laws.adaptive.FROZEN`), its bandwidth scaled by ``lam_scale``
    and its surface feed-forward and lead weighed by the confidence ``kappa``."""
    p = np.ascontiguousarray(params[:1]).copy()
    if law_of(p) is not ADAPTIVE:
        raise v.ParameterError(f"params must be an adaptive controller's ({ADAPTIVE.name})")
    for name, value in FROZEN.params.items():
        p[0][name] = value
    p[0]["lam"] = p[0]["lam"] * lam_scale
    p[0]["surface_ff"] = p[0]["surface_ff"] * kappa
    p[0]["lead"] = p[0]["lead"] * kappa
    return p


def _step(p, ke_hat, c, state4, w):
    """One kernel step in the coordinates ``[x_delta, v_delta, w, mf]`` about the law's
    frozen regime (``mf`` about the regime's)."""
    base = FROZEN.base_state
    s_prev = p[0]["surface_ff"] * (base["x_prev"] - c * base["f_prev"])
    state = {
        **base, "x_delta": state4[0], "v_delta": state4[1], "ke_hat": ke_hat, "c_hat": c,
        "u_push": state4[2] + s_prev, "mf": base["mf"] + state4[3],
    }  # fmt: skip
    s, y = step_once(p, state, w)
    w_next = s["u_push"] - p[0]["surface_ff"] * (w[0] - c * w[2])
    nxt = np.array([s["x_delta"], s["v_delta"], w_next, s["mf"] - base["mf"]])
    return nxt, y


def frozen_maps(params: np.ndarray, ke_hat: float, lam_scale: float = 1.0,
                c_hat: float | None = None, kappa: float = 1.0):  # fmt: skip
    """(A, B, C, D) of the adaptive law frozen at ``ke_hat``, state ``[x_delta, v_delta, w,
    mf]`` (``mf`` the high-pass filter's low-passed force, through which the lead acts).

    Parameters
    ----------
    params : np.ndarray
        ``PARAMS`` records of an adaptive controller (its ``params``); the first axis.
    ke_hat : float
        The held estimate [N/m], > 0 (the schedule's stiffness and the inverse of the
        compliance estimate).
    lam_scale : float
        Factor on the force-loop bandwidth ``lam`` [-] (1: the controller's own).
    c_hat : float, optional
        The held compliance estimate [m/N] of the surface feed-forward (default
        ``1 / ke_hat``).
    kappa : float
        The held confidence [-] in [0, 1], the weight of the surface feed-forward and of
        the lead.

    Returns
    -------
    a : (4, 4) array
    b : (4, 7) array
        Inputs ``[x, v, fe, xd, vd, ad, fd]`` to next state.
    c : (3, 4) array
        State to outputs ``[acc_ref, x_ref, v_ref]``.
    d : (3, 7) array
    """
    ke_hat = v.positive("ke_hat", ke_hat)
    comp = 1.0 / ke_hat if c_hat is None else v.positive("c_hat", c_hat)
    if not 0.0 <= kappa <= 1.0:
        raise v.ParameterError(f"kappa must be in [0, 1], got {kappa!r}")
    p = _frozen_params(params, lam_scale, kappa)
    base = FROZEN.base_state
    s0 = np.array([base["x_delta"], 0.0, base["u_push"], 0.0])
    w0 = np.array([float(FROZEN.base_inputs.get(n, 0.0)) for n in INPUTS])
    n0, y0 = _step(p, ke_hat, comp, s0, w0)
    k = len(s0)
    a, c = np.zeros((k, k)), np.zeros((3, k))
    for j in range(k):
        sj = s0.copy()
        sj[j] += 1.0
        n1, y1 = _step(p, ke_hat, comp, sj, w0)
        a[:, j], c[:, j] = n1 - n0, y1 - y0
    b, d = np.zeros((k, 7)), np.zeros((3, 7))
    for j in range(7):
        wj = w0.copy()
        wj[j] += 1.0
        n1, y1 = _step(p, ke_hat, comp, s0, wj)
        b[:, j], d[:, j] = n1 - n0, y1 - y0
    return a, b, c, d


def _closed(maps, Ke, plant, controller_dt, inner_dt, rcid_params, inner_loop):
    m = v.whole_multiple("controller_dt", controller_dt, "inner_dt", inner_dt)
    if plant == "1dof":
        phi, g_new, g_old, n = _plant_blocks(inner_loop, inner_dt, m, False)
        return _assemble(maps, phi, g_new, g_old, n, Ke, False), n + 2
    t0, fwd = _period_parts(maps, Ke, rcid_params or RCIDParams(), inner_dt, m, 2)
    for _ in range(m - 1):
        t0 = fwd @ t0
    return t0, RCID_U


@functools.lru_cache(maxsize=4096)
def _parts(key, params_bytes, ke_hat, Ke, plant, controller_dt, inner_dt, rcid_params,
           inner_loop, c_hat, kappa):  # fmt: skip
    params = np.frombuffer(params_bytes, dtype=key)
    m0 = frozen_maps(params, ke_hat, 0.0, c_hat, kappa)
    m1 = frozen_maps(params, ke_hat, 1.0, c_hat, kappa)
    args = (Ke, plant, controller_dt, inner_dt, rcid_params, inner_loop)
    base, iw = _closed(m0, *args)
    top, _ = _closed(m1, *args)
    return base, top - base, iw


def bandwidth_margin(params: np.ndarray, Ke: float, ke_hat: float, plant: str = "1dof",
                     controller_dt: float = 2e-3, inner_dt: float = 1e-3,
                     rcid_params: RCIDParams | None = None,
                     inner_loop: InnerLoop | None = None, c_hat: float | None = None,
                     kappa: float = 1.0) -> float:  # fmt: skip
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
    inner_loop : InnerLoop, optional
        The 1-dof model's inner acceleration loop (default: ideal, the benchmark suite's).
    c_hat : float, optional
        The compliance estimate [m/N] of the surface feed-forward (default ``1 / ke_hat``).
    kappa : float
        The confidence [-], 0 to 1, that weighs the surface feed-forward and the lead.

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
                             float(controller_dt), float(inner_dt), rcid_params,
                             inner_loop or InnerLoop("ideal"), c_hat, float(kappa))  # fmt: skip

    def stable(scale):
        return float(np.max(np.abs(np.linalg.eigvals(base + scale * slope)))) < 1.0

    keep = [i for i in range(base.shape[0]) if i != iw]
    impedance_only = float(np.max(np.abs(np.linalg.eigvals(base[np.ix_(keep, keep)])))) < 1.0
    return largest_stable_gain(stable, impedance_only, rtol=1e-3, start=0.05, cap=1e3)


def closed_loop(params: np.ndarray, Ke: float, ke_hat: float, plant: str = "1dof",
                controller_dt: float = 2e-3, inner_dt: float = 1e-3,
                rcid_params: RCIDParams | None = None, inner_loop: InnerLoop | None = None,
                c_hat: float | None = None, kappa: float = 1.0) -> np.ndarray:  # fmt: skip
    """The frozen closed loop's state matrix over one controller period.

    The adaptive law frozen with its gain's stiffness at ``ke_hat`` and its compliance
    estimate at ``c_hat`` (:func:`frozen_maps`), closed around the 1-dof model or the RCID
    axis model on a surface of stiffness ``Ke`` (as :func:`bandwidth_margin`, at the
    controller's own bandwidth).

    Parameters
    ----------
    params : np.ndarray
        ``PARAMS`` records of an adaptive controller (first axis used).
    Ke : float
        True surface stiffness [N/m], > 0.
    ke_hat : float
        The gain's stiffness [N/m], > 0.
    plant : {"1dof", "rcid"}
        Which model.
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s].
    rcid_params : RCIDParams, optional
        The RCID (default parameters).
    inner_loop : InnerLoop, optional
        The 1-dof model's inner loop (default: ideal).
    c_hat : float, optional
        The compliance estimate [m/N] (the surface feed-forward's and the damping's;
        default ``1 / ke_hat``).
    kappa : float
        Weight [-], 0 to 1, of the surface feed-forward and the lead.

    Returns
    -------
    np.ndarray
        The square state matrix (plant and law states) from one controller sample to the
        next.
    """
    if plant not in ("1dof", "rcid"):
        raise v.ParameterError(f"plant must be '1dof' or 'rcid', got {plant!r}")
    maps = frozen_maps(params, v.positive("ke_hat", ke_hat), 1.0, c_hat, kappa)
    return _closed(maps, v.positive("Ke", Ke), plant, float(controller_dt), float(inner_dt),
                   rcid_params, inner_loop or InnerLoop("ideal"))[0]  # fmt: skip


def variation_growth(params: np.ndarray, Ke: float, ratios: tuple, rates: tuple,
                     plant: str = "1dof", inner_loop: InnerLoop | None = None,
                     n_grid: int = 49, **kwargs) -> np.ndarray:  # fmt: skip
    """Growth of the loop while the gain's stiffness moves: the largest mean growth rate
    per period over periodic variations of the estimate.

    The gain's stiffness ``ke_hat`` sweeps, up and down in log at a constant rate, between
    two points of a grid over ``Ke ratios[0] .. Ke ratios[1]`` (every pair of grid points,
    a triangle wave), the compliance estimate held at the truth (``c_hat = 1 / Ke``, the
    feed-forward and the lead at full weight): the loop is the product of the frozen
    closed loops (:func:`closed_loop`) along one period of the wave, and its spectral
    radius to the power of one over the wave's length is its growth per controller period.
    Below 1 for every wave is necessary for stability under such variations (it is not
    sufficient for every variation; docs/stability.md section 6).

    Parameters
    ----------
    params : np.ndarray
        ``PARAMS`` records of an adaptive controller (first axis used).
    Ke : float
        True surface stiffness [N/m], > 0.
    ratios : (float, float)
        The range of ``ke_hat / Ke`` [-], 0 < low < high.
    rates : sequence of float
        The sweep rates [-], each > 0: the change of ``ln ke_hat`` per controller period
        (rounded to a whole number of grid steps, at least one).
    plant : {"1dof", "rcid"}
        Which model.
    inner_loop : InnerLoop, optional
        The 1-dof model's inner loop (default: ideal).
    n_grid : int
        Points of the grid [-], >= 3.
    **kwargs
        ``controller_dt``, ``inner_dt``, ``rcid_params`` of :func:`closed_loop`.

    Returns
    -------
    np.ndarray
        For each rate, the largest growth per period [-] over the waves (the frozen loops'
        own spectral radii are the limit of slow waves).
    """
    lo, hi = (v.positive("ratios", r) for r in ratios)
    if not lo < hi:
        raise v.ParameterError(f"ratios must be (low, high) with low < high, got {ratios!r}")
    n_grid = int(n_grid)
    if n_grid < 3:
        raise v.ParameterError(f"n_grid must be >= 3, got {n_grid!r}")
    th = np.linspace(np.log(Ke * lo), np.log(Ke * hi), n_grid)
    mats = [closed_loop(params, Ke, float(np.exp(t)), plant, inner_loop=inner_loop,
                        c_hat=1.0 / Ke, **kwargs) for t in th]  # fmt: skip
    h = th[1] - th[0]
    out = []
    for rate in rates:
        step = max(1, round(v.positive("rate", rate) / h))
        worst = 0.0
        for ia in range(n_grid - 1):
            for ib in range(ia + step, n_grid, step):
                idx = list(range(ia, ib + 1, step))
                idx = idx + idx[-2:0:-1]
                phi = np.eye(mats[0].shape[0])
                log_scale = 0.0
                for k in idx:
                    phi = mats[k] @ phi
                    nrm = np.linalg.norm(phi)
                    phi /= nrm
                    log_scale += np.log(nrm)
                rho = float(np.max(np.abs(np.linalg.eigvals(phi))))
                g = np.exp((np.log(rho) + log_scale) / len(idx)) if rho > 0.0 else 0.0
                worst = max(worst, g)
        out.append(worst)
    return np.array(out)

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

import dataclasses
import functools
import math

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


#: The estimate / truth ratios of the adaptive design's verdict (None: the prior ``ke_max``):
#: those of ``fic stability --controller force_impedance_adaptive`` from 0.8 x the truth up
#: (docs/stability.md section 6)
DESIGN_RATIOS = (0.8, 1.0, 2.0, 10.0, None)


@dataclasses.dataclass(frozen=True)
class AdaptiveDesign:
    """A force-loop bandwidth for the adaptive law over a stiffness range
    (:func:`design_bandwidth`).

    Parameters
    ----------
    bandwidth : float
        The proposed bandwidth lambda [1/s]: ``bandwidth_max / gain_margin`` (0: none).
    bandwidth_max : float
        The largest bandwidth [1/s] for which every frozen loop of the verdict is stable
        (0: none; inf: no bound found up to 1e3 x the reference bandwidth).
    gain_margin : float
        The requested factor [-] between ``bandwidth_max`` and ``bandwidth``.
    ke_worst, ratio_worst, known_worst
        Where ``bandwidth_max`` is set: the true stiffness [N/m], the estimate's ratio to
        it (``"ke_max"``: the prior) and whether the estimate is known.
    adaptation : StiffnessAdaptation
        The law's configuration with the proposal: ``bandwidth`` (``bandwidth_max`` when
        there is no proposal), ``ke_min``, ``ke_max`` the range; the rest as given.
    ke : np.ndarray
        The true stiffnesses checked [N/m].
    rows : tuple of dict
        Per true stiffness and confidence (``Ke``, ``known``, ``kappa``): ``points``, one
        per ratio of :data:`DESIGN_RATIOS`: ``ratio``, ``ke_hat`` [N/m],
        ``bandwidth_max`` [1/s], ``margin`` [-] and ``spectral_radius`` [-] at the proposed
        bandwidth, ``stable``.
    stable : bool
        Whether every frozen loop is stable at the proposed bandwidth (spectral radius
        < 1).
    """

    bandwidth: float
    bandwidth_max: float
    gain_margin: float
    ke_worst: float
    ratio_worst: object
    known_worst: bool
    adaptation: object
    ke: np.ndarray
    rows: tuple
    stable: bool

    @property
    def feasible(self) -> bool:
        """Whether a positive bandwidth is proposed."""
        return self.bandwidth > 0.0

    def as_dict(self) -> dict:
        """JSON-ready (undefined numbers as None): ``bandwidth``, ``bandwidth_max``,
        ``gain_margin``, ``worst`` (``Ke``, ``ratio``, ``known``), ``adaptation``
        (``bandwidth``, ``ke_min``, ``ke_max``, ``slow_from``, ``damping_from``),
        ``stable``, ``ratios`` and ``rows``."""

        def num(x):
            return None if not np.isfinite(x) else float(x)

        a = self.adaptation
        return {
            "bandwidth": num(self.bandwidth),
            "bandwidth_max": num(self.bandwidth_max),
            "gain_margin": self.gain_margin,
            "worst": {
                "Ke": self.ke_worst,
                "ratio": self.ratio_worst,
                "known": self.known_worst,
            },  # fmt: skip
            "adaptation": {
                "bandwidth": num(a.bandwidth),
                "ke_min": a.ke_min,
                "ke_max": a.ke_max,
                "slow_from": a.slow_from,
                "damping_from": a.damping_from,
            },  # fmt: skip
            "stable": self.stable,
            "ratios": ["ke_max" if r is None else r for r in DESIGN_RATIOS],
            "rows": [
                {
                    **row,
                    "points": [
                        {k: (num(x) if isinstance(x, float) else x) for k, x in p.items()}
                        for p in row["points"]
                    ],
                }
                for row in self.rows
            ],  # fmt: skip
        }


def design_bandwidth(free, contact, ke_min: float, ke_max: float, plant: str = "1dof",
                     controller_dt: float = 2e-3, inner_dt: float = 1e-3,
                     rcid_params: RCIDParams | None = None,
                     inner_loop: InnerLoop | None = None, gain_margin: float = 2.0,
                     n: int | None = None, adaptation=None) -> AdaptiveDesign:  # fmt: skip
    """The largest force-loop bandwidth of the adaptive law stable over a stiffness range,
    divided by a gain margin.

    The law's estimate ranges over ``[ke_min, ke_max]`` (the prior ``ke_max``). At each
    true stiffness of the range, the estimate known (``kappa`` 1) and not yet known (0),
    each estimate of :data:`DESIGN_RATIOS` times the truth (clipped to the range) and the
    prior, the compliance estimate at the truth: the largest stable bandwidth is
    :func:`bandwidth_margin` times the reference bandwidth (the frozen loop is affine in the
    bandwidth, so it does not depend on that reference). ``bandwidth_max`` is the smallest
    over them, and the proposal ``bandwidth_max / gain_margin``: every frozen loop has a
    margin >= ``gain_margin`` there, and its spectral radius is checked < 1 (the verdict of
    ``fic stability --controller force_impedance_adaptive``). A frozen-estimate analysis: not
    a proof of stability while the estimate moves (docs/stability.md section 6).

    Parameters
    ----------
    free, contact : Impedance
        Free-space and contact dynamics [kg, N s/m, N/m] (axis 0).
    ke_min, ke_max : float
        Stiffness range [N/m], ``1 <= ke_min < ke_max <= 1e12``.
    plant : {"1dof", "rcid"}
        Which model.
    controller_dt, inner_dt : float
        Controller and inner-loop periods [s].
    rcid_params : RCIDParams, optional
        The RCID (default parameters).
    inner_loop : InnerLoop, optional
        The 1-dof model's inner loop (default: ideal).
    gain_margin : float
        Factor [-] between the largest stable bandwidth and the proposal, in [1, 1e6].
    n : int, optional
        True stiffnesses checked, log-spaced, 2..400 (default: 4 per decade, ends
        included, at least 5).
    adaptation : StiffnessAdaptation, optional
        The law's other settings (default :class:`StiffnessAdaptation`'s); its
        ``bandwidth``, ``ke_min`` and ``ke_max`` are replaced.

    Returns
    -------
    AdaptiveDesign
        The bandwidths [1/s], where the bound is set, the margins and spectral radii.

    Raises
    ------
    ParameterError
        If a value is out of range.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis.adaptive import design_bandwidth
    >>> d = design_bandwidth(fi.paper_impedance(1), None, 1e5, 1e6, n=2)
    >>> d.stable, round(d.bandwidth_max / d.bandwidth, 6)
    (True, 2.0)
    """
    from forceimpedance.laws import AdaptiveForceImpedanceController
    from forceimpedance.laws.adaptation import StiffnessAdaptation

    if plant not in ("1dof", "rcid"):
        raise v.ParameterError(f"plant must be '1dof' or 'rcid', got {plant!r}")
    ke_min = v.stiffness("ke_min", ke_min)
    ke_max = v.stiffness("ke_max", ke_max)
    if not ke_min < ke_max:
        raise v.ParameterError(f"ke_min must be < ke_max (the estimate's range), got "
                               f"{ke_min:g} and {ke_max:g} N/m")  # fmt: skip
    gain_margin = v.in_range("gain_margin", gain_margin, 1.0, 1e6)
    if n is None:
        n = max(5, math.ceil(4.0 * math.log10(ke_max / ke_min) - 1e-9) + 1)
    if not 2 <= int(n) <= 400:
        raise v.ParameterError(f"n must be in 2..400, got {n!r}")
    base_a = adaptation or StiffnessAdaptation()
    ref = dataclasses.replace(base_a, ke_min=ke_min, ke_max=ke_max)  # its own bandwidth
    ctrl = AdaptiveForceImpedanceController(controller_dt, free, contact, adaptation=ref)
    p = np.ascontiguousarray(ctrl.params[:1])
    il = inner_loop or InnerLoop("ideal")
    kes = np.geomspace(ke_min, ke_max, int(n))
    found = []  # (row, ratio, ke_hat, lam_max, base, slope)
    for ke in kes:
        for kappa in (1.0, 0.0):
            for r in DESIGN_RATIOS:
                kh = ke_max if r is None else min(max(r * ke, ke_min), ke_max)
                m = bandwidth_margin(ctrl.params, ke, kh, plant, controller_dt, inner_dt,
                                     rcid_params, il, 1.0 / ke, kappa)  # fmt: skip
                base, slope, _ = _parts(p.dtype, p.tobytes(), float(kh), float(ke), plant,
                                        float(controller_dt), float(inner_dt), rcid_params,
                                        il, 1.0 / ke, float(kappa))  # fmt: skip
                found.append(((float(ke), kappa), r, kh, m * ref.bandwidth, base, slope))
    i = int(np.argmin([f[3] for f in found]))
    lam_max = found[i][3]
    lam = 0.0 if lam_max <= 0.0 else min(lam_max / gain_margin, 1e4)
    rows, stable = [], lam > 0.0
    for j, ((ke, kappa), r, kh, top, base, slope) in enumerate(found):
        if j % len(DESIGN_RATIOS) == 0:
            rows.append({"Ke": ke, "known": kappa == 1.0, "kappa": kappa, "points": []})
        rho = (float(np.max(np.abs(np.linalg.eigvals(base + (lam / ref.bandwidth) * slope))))
               if lam > 0.0 else float("nan"))  # fmt: skip
        stable = stable and rho < 1.0
        rows[-1]["points"].append({
            "ratio": "ke_max" if r is None else r, "ke_hat": float(kh),
            "bandwidth_max": float(top), "margin": float(top / lam) if lam > 0 else 0.0,
            "spectral_radius": rho, "stable": bool(rho < 1.0)})  # fmt: skip
    (ke_w, kappa_w), r_w = found[i][0], found[i][1]
    proposal = dataclasses.replace(ref, bandwidth=lam if lam > 0.0 else ref.bandwidth)
    return AdaptiveDesign(float(lam), float(lam_max), gain_margin, ke_w,
                          "ke_max" if r_w is None else r_w, kappa_w == 1.0, proposal, kes,
                          tuple(rows), bool(stable))  # fmt: skip

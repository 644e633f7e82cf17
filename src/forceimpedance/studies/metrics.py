"""Metrics computed from result objects (never inside the simulator loop): the scenarios'
(case 1, case 2, any run, the arm's, the contact status), registered in
:mod:`~forceimpedance.studies.metric_registry` beside the comparison's
(:mod:`~forceimpedance.studies.comparison_metrics`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.sim.rcid import RCIDRun
from forceimpedance.sim.result import SimulationResult
from forceimpedance.studies.comparison_metrics import (
    CONTACT_METRICS,
    contact_metrics,
    settle_start,
    static_force,
)
from forceimpedance.studies.metric_registry import (
    CAP_GRACE,
    CAP_MARGIN,
    CHATTER_WINDOW,
    CONTACT_N,
    FREE_DELAY,
    SCENARIO_IMPACT_WINDOW,
    SETTLE_BAND,
    SETTLE_BAND_FINE,
    Metric,
    clean,
    format_metric,
    percent_of,
    register,
)


def tracking_error(r: SimulationResult) -> np.ndarray:
    """Norm of the tool-tip position error ``|x - xd|`` [m] (Fig. 6b/e).

    Parameters
    ----------
    r : SimulationResult
        An RCID run (:func:`forceimpedance.sim.rcid.simulate_rcid`): signals ``t`` [s],
        ``fe_z`` [N], ``tip_*``, ``xd_*`` [m].

    Returns
    -------
    np.ndarray
        The error norm at every sample [m].
    """
    return np.sqrt((r.tip_x - r.xd_x) ** 2 + (r.tip_y - r.xd_y) ** 2 + (r.tip_z - r.xd_z) ** 2)


def _contact_span(r: SimulationResult):
    idx = np.flatnonzero(r.fe_z > CONTACT_N)
    if idx.size == 0:
        return None, None
    return r.t[idx[0]], r.t[idx[-1]]


def impact_peak(r: SimulationResult, window: float = SCENARIO_IMPACT_WINDOW) -> float:
    """Largest normal force in the first ``window`` s after first contact [N].

    Parameters
    ----------
    r : SimulationResult
        An RCID run (:func:`forceimpedance.sim.rcid.simulate_rcid`): signals ``t`` [s],
        ``fe_z`` [N], ``tip_*``, ``xd_*`` [m].
    window : float
        Length of the window after the first contact (force above ``CONTACT_N``) [s].

    Returns
    -------
    float
        The peak [N]; 0 without contact.
    """
    t0, _ = _contact_span(r)
    if t0 is None:
        return 0.0
    m = (r.t >= t0) & (r.t <= t0 + window)
    return float(r.fe_z[m].max())


def free_space_error_after(r: SimulationResult, delay: float = FREE_DELAY) -> float:
    """Largest tracking error from ``delay`` s after the last contact to the end [m].

    Parameters
    ----------
    r : SimulationResult
        An RCID run (:func:`forceimpedance.sim.rcid.simulate_rcid`): signals ``t`` [s],
        ``fe_z`` [N], ``tip_*``, ``xd_*`` [m].
    delay : float
        Time after the last contact when the free-space window starts [s].

    Returns
    -------
    float
        The largest error norm [m] (over the whole run without contact).

    Raises
    ------
    ParameterError
        When the run ends less than ``delay`` after the last contact (the metric is then
        undefined).
    """
    _, t1 = _contact_span(r)
    if t1 is None:
        return float(tracking_error(r).max())
    m = r.t >= t1 + delay
    if not m.any():
        raise ParameterError(
            f"the run ends less than {delay:g} s after the last contact: no free-space error"
        )
    return float(tracking_error(r)[m].max())


def _optional(name: str, func, out: dict, scale: float = 1.0) -> None:
    """Add ``name`` to ``out`` when the metric is defined for this run."""
    try:
        out[name] = scale * func()
    except ParameterError:
        pass


def at_cap(force: float, fd: float) -> bool:
    """Whether ``force`` is at the force limit ``fd``: within the cap band below it (5 % of
    fd + 1 N, :data:`~forceimpedance.studies.metric_registry.CAP_MARGIN`, the band of a cap
    violation above it) or beyond. There the force loop, not the impedance, sets the force.

    Parameters
    ----------
    force : float
        A force [N] (a flat's mean force, or the impedance prediction).
    fd : float
        The force limit [N], >= 0 (inf: none, never at the cap).

    Returns
    -------
    bool
        True when ``force >= fd - (0.05 fd + 1 N)``.
    """
    rel, absolute = CAP_MARGIN
    return force >= fd - (rel * fd + absolute)


def case1_metrics(r: SimulationResult, run: RCIDRun) -> dict:
    """Force limited impedance control over a hump.

    Flat parts: tool tip 30 to 5 mm before the hump's base and 5 to 30 mm after it, while
    the normal reference is at its contact depth. The impedance prediction is
    ``Kd Ke / (Kd + Ke)`` times the reference penetration below the flat surface.

    Parameters
    ----------
    r : SimulationResult
        An RCID run (:func:`forceimpedance.sim.rcid.simulate_rcid`): signals ``t`` [s],
        ``fe_z`` [N], ``tip_*``, ``xd_*`` [m].
    run : RCIDRun
        The run's description (surface, gains, task).

    Returns
    -------
    dict
        ``flat_force_N`` (and ``_before_N``, ``_after_N``), ``impedance_prediction_N``,
        ``flat_force_error_pct``, ``hump_force_max_N``, ``force_limit_N``,
        ``impact_force_peak_N``, ``position_error_max_mm`` and, when defined,
        ``free_space_error_after_mm``. ``flat_force_error_pct`` [%] is the largest
        deviation from the prediction of the flats whose force is not at the cap (neither
        the flat's mean force nor the prediction :func:`at_cap` of the smallest fd over
        the flat): None (undefined) when both are, the force then being fd's, not the
        impedance's.

    Raises
    ------
    ParameterError
        If the tool does not slide over the flat parts and the hump at the contact depth.
    """
    s = run.surface
    kd = float(run.contact.K[2])
    ke = s.stiffness
    depth = max(run.task.z.values)
    on_depth = np.abs(r.xd_z - depth) < 1e-9
    before, hump, after = (on_depth & (r.tip_x > lo) & (r.tip_x < hi)
                           for _, lo, hi in _case1_windows(run))  # fmt: skip
    pen_ref = depth - s.z0
    prediction = kd * ke / (kd + ke) * pen_ref
    if not (before.any() and after.any() and hump.any()):
        missed = [w for w, m in zip(_case1_windows(run), (before, hump, after), strict=True)
                  if not m.any()]  # fmt: skip
        raise ParameterError(_case1_need(run, missed, f"this run (0 to {r.t[-1]:g} s)"))
    f_before = float(r.fe_z[before].mean())
    f_after = float(r.fe_z[after].mean())
    # a flat's deviation from the impedance prediction, where its force is not at the cap
    free = [abs(f - prediction) for f, m in ((f_before, before), (f_after, after))
            if not at_cap(max(f, prediction), float(r.fd[m].min()))]  # fmt: skip
    out = {
        "flat_force_N": 0.5 * (f_before + f_after),
        "flat_force_before_N": f_before,
        "flat_force_after_N": f_after,
        "impedance_prediction_N": prediction,
        "flat_force_error_pct": percent_of(max(free), prediction) if free else None,
        "hump_force_max_N": float(r.fe_z[hump].max()),
        "force_limit_N": float(r.fd.max()),
        "impact_force_peak_N": impact_peak(r),
        "position_error_max_mm": 1e3 * float(tracking_error(r).max()),
    }
    _optional("free_space_error_after_mm", lambda: free_space_error_after(r), out, 1e3)
    return out


def _case1_windows(run) -> list[tuple[str, float, float]]:
    """Where case 1's metrics read the force: (name, x_min, x_max) of the tool tip [m]
    along the surface, with the reference at the contact depth."""
    s = run.surface
    half = 0.5 * s.hump_width
    c = s.hump_center
    return [("the flat before the hump", c - half - 0.030, c - half - 0.005),
            ("the hump", c - half, c + half),
            ("the flat after it", c + half + 0.005, c + half + 0.030)]  # fmt: skip


def _case1_first(run) -> list[float]:
    """For each window of :func:`_case1_windows`, the first time [s] the task's reference
    is at the contact depth inside it (inf: never), sampled at the controller period. The
    tool tip follows the reference within a millimetre (the windows keep 5 mm from the
    hump), so a run that long has samples in the window."""
    task = run.task
    end = max(task.x.times[-1], task.z.times[-1])
    t = np.arange(0.0, end + run.rates.controller_dt, run.rates.controller_dt)
    x, z = task.x.sample(t)[0], task.z.sample(t)[0]
    on_depth = np.abs(z - max(task.z.values)) < 1e-9
    first = []
    for _, lo, hi in _case1_windows(run):
        inside = np.flatnonzero(on_depth & (x > lo) & (x < hi))
        first.append(float(t[inside[0]]) if inside.size else math.inf)
    return first


def _case1_time_needed(run) -> float:
    """The time [s] by which the reference has been in every window (inf: never)."""
    return max(_case1_first(run))


def _case1_need(run, missed, what: str) -> str:
    """The message of a run case 1's metrics cannot measure: what they need, what
    ``what`` missed, and the two ways out."""
    depth = max(run.task.z.values)
    where = ", ".join(f"{n} (x {lo * 1e3:g}..{hi * 1e3:g} mm)" for n, lo, hi in
                      _case1_windows(run))  # fmt: skip
    need = _case1_time_needed(run)
    when = (f"the task's reference is in all of them by t = {need:.4g} s (set duration > "
            f"{need:.4g})" if math.isfinite(need)
            else "the task's reference never is in all of them")  # fmt: skip
    return (
        f"metrics.kind = \"case1\" needs the tool at the contact depth (z reference "
        f"{depth * 1e3:g} mm) sliding over {where}; {what} misses "
        f"{', '.join(n for n, _, _ in missed)}: {when}; or --set metrics.kind=generic for "
        "the metrics any run has (impact peak, largest force, largest tracking error)"
    )


def check_metrics(run, metrics_spec: dict) -> None:
    """Before a run: can its scenario's ``[metrics]`` be measured on a run this long?

    Case 1 needs the reference at the contact depth over both flats and the hump
    (:func:`case1_metrics`), case 2 the force-controlled phase inside the run
    (:func:`case2_metrics`); other kinds need nothing.

    Parameters
    ----------
    run : RCIDRun or ArmRun
        The run's description (task, surface, rates, duration [s]).
    metrics_spec : dict
        The scenario's ``[metrics]`` section.

    Raises
    ------
    ParameterError
        If the run is too short for them (the message says what they need, and
        ``--set metrics.kind=generic``).
    """
    kind = metrics_spec.get("kind", "")
    if getattr(run, "plant", None) == "1dof":
        return  # the generic metrics only (the scenario refuses the cases' kinds)
    duration = run.task.duration
    if kind == "case1":
        need = _case1_time_needed(run)
        if need > duration:
            missed = [w for w, t in zip(_case1_windows(run), _case1_first(run), strict=True)
                      if t > duration]  # fmt: skip
            raise ParameterError(_case1_need(run, missed, f"duration = {duration:g} s"))
    elif kind == "case2" and "force_phase" in metrics_spec:
        t0, t1 = (float(x) for x in metrics_spec["force_phase"])
        if t1 > duration + PHASE_TOL:
            raise ParameterError(_case2_need(t0, t1, duration))


#: s, how far a force phase may end past the run's duration (rounding of a period count)
PHASE_TOL = 1e-9


def _case2_need(t0: float, t1: float, duration: float) -> str:
    """The message of a run shorter than case 2's force phase."""
    return (
        f"metrics.kind = \"case2\" measures the force over metrics.force_phase "
        f"[{t0:g}, {t1:g}] s, which needs duration >= {t1:g} s, got duration = "
        f"{duration:g} s; set a longer duration, a phase inside the run "
        "(--set metrics.force_phase=[t0, t1]), or --set metrics.kind=generic for the "
        "metrics any run has (impact peak, largest force, largest tracking error)"
    )


def case2_metrics(r: SimulationResult, run: RCIDRun, force_phase: Sequence[float]) -> dict:
    """Position limited force control: force tracking over the force-controlled phase and
    the largest excursion beyond xd along the normal while in contact (the position limit
    the force loop guarantees); ``position_excess_any_max_mm`` also counts the free-space
    transient after the tool leaves the surface.

    Parameters
    ----------
    r : SimulationResult
        An RCID run (:func:`forceimpedance.sim.rcid.simulate_rcid`): signals ``t`` [s],
        ``fe_z`` [N], ``tip_*``, ``xd_*`` [m].
    run : RCIDRun
        The run's description (its duration [s]).
    force_phase : sequence of 2 float
        ``[t0, t1]``, the force-controlled phase [s].

    Returns
    -------
    dict
        ``force_rms_error_N``, ``force_rms_error_pct``, ``force_error_max_N``,
        ``mean_desired_force_N``, ``position_excess_max_mm``,
        ``position_excess_any_max_mm``, ``impact_force_peak_N`` and, when defined,
        ``free_space_error_after_mm``; ``force_rms_error_pct`` is None (undefined) when
        the mean desired force is 0 N (a zero limit: touch nothing).

    Raises
    ------
    ParameterError
        If the phase ends after the run or holds no sample of it.
    """
    t0, t1 = (float(x) for x in force_phase)
    if t1 > run.task.duration + PHASE_TOL:  # a phase cut short would be measured in part
        raise ParameterError(_case2_need(t0, t1, run.task.duration))
    m = (r.t >= t0) & (r.t <= t1)
    if not m.any():
        raise ParameterError(
            f"metrics.force_phase [{t0:g}, {t1:g}] s lies outside the run (0 to {r.t[-1]:g} s)"
        )
    err = r.fe_z[m] - r.fd[m]
    rms = float(np.sqrt(np.mean(err**2)))
    mean_fd = float(r.fd[m].mean())
    contact = r.fe_z > CONTACT_N
    if not contact.any():
        contact = np.ones_like(contact)
    out = {
        "force_rms_error_N": rms,
        "force_rms_error_pct": percent_of(rms, mean_fd),  # undefined for fd = 0
        "force_error_max_N": float(np.abs(err).max()),
        "mean_desired_force_N": mean_fd,
        "position_excess_max_mm": 1e3 * float(np.max((r.tip_z - r.xd_z)[contact])),
        "position_excess_any_max_mm": 1e3 * float(np.max(r.tip_z - r.xd_z)),
        "impact_force_peak_N": impact_peak(r),
    }
    _optional("free_space_error_after_mm", lambda: free_space_error_after(r), out, 1e3)
    return out


def scenario_metrics(r: SimulationResult, run: RCIDRun, metrics_spec: dict) -> dict:
    """The metrics a scenario's ``[metrics]`` section asks for.

    Parameters
    ----------
    r : SimulationResult
        An RCID run (:func:`forceimpedance.sim.rcid.simulate_rcid`): signals ``t`` [s],
        ``fe_z`` [N], ``tip_*``, ``xd_*`` [m].
    run : RCIDRun, ArmRun or OneDofRun
        The run's description (a 1-dof run: :func:`onedof_metrics`, the generic ones).
    metrics_spec : dict
        The ``[metrics]`` section: ``kind`` ``"case1"`` (:func:`case1_metrics`),
        ``"case2"`` (:func:`case2_metrics`, with ``force_phase`` [s]) or none (impact peak,
        largest force, largest tracking error).

    Returns
    -------
    dict
        Metric name (with its unit as suffix: ``_N``, ``_mm``, ``_pct``) to value (the
        contact status apart: :func:`status_metrics`).

    Raises
    ------
    ParameterError
        If the metric is undefined for this run.
    """
    kind = metrics_spec.get("kind", "")
    if getattr(run, "plant", None) == "1dof":
        return clean(onedof_metrics(r))
    extra = arm_metrics(r, run, kind) if r.meta.get("plant") == "arm" else {}
    if kind == "case1":
        out = {**case1_metrics(r, run), **extra}
    elif kind == "case2":
        out = {**case2_metrics(r, run, metrics_spec.get("force_phase", (0.0, r.t[-1]))),
               **extra}  # fmt: skip
    else:
        out = {
            **extra,
            "impact_force_peak_N": impact_peak(r),
            "force_max_N": float(r.fe_z.max()),
            "position_error_max_mm": 1e3 * float(tracking_error(r).max()),
        }
    return clean(out)


def onedof_metrics(r: SimulationResult, window: float = SCENARIO_IMPACT_WINDOW) -> dict:
    """The generic metrics of a 1-dof run, read off its signals ``t``, ``fe``, ``x``,
    ``xd`` (the RCID's ``fe_z``, ``tip_*``, ``xd_*`` on its one axis).

    Parameters
    ----------
    r : SimulationResult
        A 1-dof run (:func:`forceimpedance.sim.onedof.simulate_1dof`): ``t`` [s], ``fe``
        [N], ``x``, ``xd`` [m].
    window : float
        Length of the impact window after the first contact (force above ``CONTACT_N``)
        [s].

    Returns
    -------
    dict
        ``impact_force_peak_N`` (the largest force in ``window`` after the first contact;
        None, undefined, in a run that never touches the surface: there is no impact, and
        0 N would read as a perfect one), ``force_max_N`` (the largest contact force over
        the run) and ``position_error_max_mm`` (the largest ``|x - xd|``).
    """
    idx = np.flatnonzero(r.fe > CONTACT_N)
    if idx.size:
        t0 = r.t[idx[0]]
        impact = float(r.fe[(r.t >= t0) & (r.t <= t0 + window)].max())
    else:
        impact = None
    return {
        "impact_force_peak_N": impact,
        "force_max_N": float(r.fe.max()),
        "position_error_max_mm": 1e3 * float(np.abs(r.x - r.xd).max()),
    }


def status_metrics(r: SimulationResult) -> dict:
    """The run's contact status (:attr:`SimulationResult.contact_status
    <forceimpedance.sim.result.SimulationResult.contact_status>`) as metrics.

    Parameters
    ----------
    r : SimulationResult
        Any run with a force signal.

    Returns
    -------
    dict
        ``contact_status`` (``"ok"``, ``"chatter"``, ``"limit_cycle"``, ``"diverging"`` or
        ``"lost"``)
        and ``force_oscillation_N`` (the largest block amplitude the detector measured
        [N]).
    """
    s = r.contact_status
    return {"contact_status": s.status, "force_oscillation_N": s.amplitude_N}


CAP_HALF_WIDTH = 1e-3  # m, the hump's top: where its slope is below 7 % of its largest


def arm_metrics(r: SimulationResult, run, kind: str) -> dict:
    """The arm's extra metrics: orientation error while in contact, the force on the
    hump's top (case 1: the cap, where the surface under the sliding tool is momentarily
    still, so the limited integrator's ramp lag vanishes), and the identified payload.

    Parameters
    ----------
    r : SimulationResult
        An arm run (:func:`forceimpedance.sim.arm.simulate_arm`).
    run : ArmRun
        Its description.
    kind : str
        The scenario's metrics kind (``"case1"`` adds the cap).

    Returns
    -------
    dict
        ``orientation_error_max_mrad`` (largest norm of the rotation vector in contact),
        ``cap_force_N`` and ``cap_error_pct`` (case 1), ``payload_mass_kg``,
        ``ft_bias_z_N`` (when compensated).
    """
    contact = r.fe_z > CONTACT_N
    rot = np.sqrt(r.rot_x**2 + r.rot_y**2 + r.rot_z**2)
    out = {"orientation_error_max_mrad": 1e3 * float(rot[contact].max()) if contact.any()
           else 0.0}  # fmt: skip
    if kind == "case1":
        depth = max(run.task.z.values)
        top = (np.abs(r.xd_z - depth) < 1e-9) & (
            np.abs(r.tip_x - run.surface.hump_center) < CAP_HALF_WIDTH
        )
        if top.any():
            cap = float(r.fe_z[top].mean())
            out["cap_force_N"] = cap
            out["cap_error_pct"] = percent_of(cap - float(r.fd.max()), float(r.fd.max()))
    if "payload_mass_kg" in r.meta:
        out["payload_mass_kg"] = float(r.meta["payload_mass_kg"])
        out["ft_bias_z_N"] = float(r.meta["ft_bias"][2])
    return out


def _kinds(*kinds: str) -> dict:
    return {"kinds": kinds}


for _m in (
    Metric("impact_force_peak_N", "N", "", "largest normal force in the "
           f"{SCENARIO_IMPACT_WINDOW:g} s after first contact (on the 1-dof plant undefined "
           "when the run never touches the surface)", **_kinds("case1", "case2", "generic")),
    Metric("position_error_max_mm", "mm", "", "largest norm of the tool-tip position error "
           "|x - xd|", **_kinds("case1", "generic")),
    Metric("flat_force_N", "N", "", "mean force on the two flats (the tool 30 to 5 mm before "
           "the hump's base and 5 to 30 mm after it, the reference at its contact depth)",
           "none", **_kinds("case1")),
    Metric("flat_force_before_N", "N", "", "the same on the flat before the hump", "none",
           **_kinds("case1")),
    Metric("flat_force_after_N", "N", "", "the same on the flat after it", "none",
           **_kinds("case1")),
    Metric("impedance_prediction_N", "N", "", "Kd Ke / (Kd + Ke) times the reference's "
           "penetration below the flat surface", "none", **_kinds("case1")),
    Metric("flat_force_error_pct", "%", "", "largest deviation of a flat's mean force from "
           "the impedance prediction, relative to it, over the flats whose force is not at "
           "the cap (the mean force and the prediction below the flat's smallest fd by more "
           "than 5 % of it + 1 N); undefined when both flats are capped", **_kinds("case1")),
    Metric("hump_force_max_N", "N", "", "largest force over the hump, the reference at its "
           "contact depth", **_kinds("case1")),
    Metric("force_limit_N", "N", "", "largest force limit fd of the run", "none",
           **_kinds("case1")),
    Metric("force_rms_error_N", "N", "", "RMS of fe - fd over the force phase "
           "(metrics.force_phase)", **_kinds("case2")),
    Metric("force_rms_error_pct", "%", "", "the same relative to the mean fd over the phase "
           "(undefined for fd = 0)", **_kinds("case2")),
    Metric("force_error_max_N", "N", "", "largest |fe - fd| over the force phase",
           **_kinds("case2")),
    Metric("mean_desired_force_N", "N", "", "mean fd over the force phase", "none",
           **_kinds("case2")),
    Metric("position_excess_max_mm", "mm", "", "largest excursion of the tool tip beyond xd "
           "along the normal while in contact (the position limit)", **_kinds("case2")),
    Metric("position_excess_any_max_mm", "mm", "", "the same over the whole run (the "
           "free-space transient after the tool leaves the surface included)",
           **_kinds("case2")),
    Metric("free_space_error_after_mm", "mm", "", f"largest |x - xd| from {FREE_DELAY:g} s "
           "after the last contact to the end (defined when the run lasts that long)",
           **_kinds("case1", "case2")),
    Metric("orientation_error_max_mrad", "mrad", "", "largest norm of the tool's "
           "orientation error (rotation vector) while in contact", **_kinds("arm")),
    Metric("cap_force_N", "N", "", f"mean force on the hump's top (within "
           f"{CAP_HALF_WIDTH * 1e3:g} mm of its centre), the reference at its contact depth "
           "(case 1)", "fd", **_kinds("arm")),
    Metric("cap_error_pct", "%", "", "cap_force_N minus fd, relative to fd (case 1)", "zero",
           **_kinds("arm")),
    Metric("payload_mass_kg", "kg", "", "the tool's mass found by the static identification",
           "none", **_kinds("arm")),
    Metric("ft_bias_z_N", "N", "", "the F/T sensor's bias along z found by the "
           "identification", "none", **_kinds("arm")),
    Metric("contact_status", "", "", "the run's contact status: ok, chatter, limit_cycle, "
           "diverging or lost (forceimpedance.sim.contact_status)", "none",
           **_kinds("status")),
    Metric("force_oscillation_N", "N", "", "the largest block amplitude of the force "
           "oscillation the contact-status detector measured", **_kinds("status")),
    Metric("wall_time_s", "s", "", "wall time of the simulation (compilation apart)",
           **_kinds("run")),
    Metric("compile_time_s", "s", "", "wall time of the warm-up run that compiles the kernels "
           "or loads them from numba's cache (an arm run's: the whole warm-up call, MuJoCo's "
           "model building included)", **_kinds("run")),
    Metric("simulated_s", "s", "", "simulated time (fic reproduce)", "none", **_kinds("run")),
):
    register(_m)
del _m

__all__ = [
    "CAP_GRACE", "CAP_MARGIN", "CHATTER_WINDOW", "CONTACT_METRICS", "CONTACT_N",
    "SETTLE_BAND", "SETTLE_BAND_FINE", "Metric", "arm_metrics", "case1_metrics",
    "case2_metrics", "check_metrics", "clean", "contact_metrics", "format_metric",
    "free_space_error_after", "impact_peak", "onedof_metrics", "percent_of",
    "scenario_metrics", "settle_start", "static_force",
    "status_metrics", "tracking_error",
]  # fmt: skip

"""Metrics computed from result objects (never inside the simulator loop)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.sim.rcid import RCIDRun
from forceimpedance.sim.result import SimulationResult

CONTACT_N = 0.5  # N, a force above this counts as contact (5x the force sensor noise)
CAP_MARGIN = (0.05, 1.0)  # a cap violation: fe > fd (1 + 5 %) + 1 N (noise, quantisation)
SETTLE_BAND = 0.05  # settled: within 5 % of the steady force (at least +-1 N)
SETTLE_BAND_FINE = 0.02  # settling_2pct_s: within 2 % of the steady force (at least 0.4 N)
CAP_GRACE = 0.2  # s after the first contact not counted by cap_violation_after_s
CHATTER_WINDOW = 0.02  # s, moving mean removed before the chatter RMS


@dataclass(frozen=True)
class Metric:
    """One metric of :func:`contact_metrics`: what the comparison's CSV, its Markdown
    tables and their definitions read.

    Parameters
    ----------
    name : str
        The key in the metrics dict (its unit's suffix included, ``impact_peak_N``).
    unit : str
        The unit [``N``, ``s``, ``mm``; ``""``: a count].
    label : str
        The short column heading, without the unit (``impact``); empty: not in the tables.
    definition : str
        What it measures, one clause (the report's legend).
    better : str
        Which way is better: ``"lower"``, ``"higher"`` or ``"fd"`` (closer to the force
        limit).
    """

    name: str
    unit: str
    label: str
    definition: str
    better: str = "lower"

    @property
    def heading(self) -> str:
        """The column heading with its unit, ``impact [N]``."""
        return f"{self.label} [{self.unit}]" if self.unit else self.label


_CAP = f"fe > {1 + CAP_MARGIN[0]:g} fd + {CAP_MARGIN[1]:g} N"

#: The metrics of :func:`contact_metrics`, in the order of the comparison's CSV; those with
#: a label are the Markdown tables' columns, in this order.
CONTACT_METRICS = (
    Metric("impact_peak_N", "N", "impact", "largest force in the 0.3 s after first contact"),
    Metric("overshoot_N", "N", "over fd", "largest excess over fd"),
    Metric("cap_violation_s", "s", "cap viol.", f"time with {_CAP}"),
    Metric("cap_violation_after_s", "s", "viol. >0.2 s",
           f"the same from {CAP_GRACE:g} s after first contact on"),
    Metric("settling_s", "s", "settle",
           f"first contact to the last exit from the +-{SETTLE_BAND * 100:g} % band"),
    Metric("settling_2pct_s", "s", "settle 2 %", f"the same with +-{SETTLE_BAND_FINE * 100:g} %"),
    Metric("steady_force_N", "N", "steady f", "mean force in the steady window", "fd"),
    Metric("chatter_N", "N", "chatter",
           f"RMS of the force about its {CHATTER_WINDOW * 1e3:g} ms mean there"),
    Metric("beyond_xd_mm", "mm", "beyond xd",
           "largest overshoot of the position reference while in contact"),
    Metric("drift_mm", "mm", "drift", "largest tangential error (RCID)"),
    Metric("free_error_mm", "mm", "free err",
           "tracking error in the free-space window after contact"),
    Metric("cap_violations", "", "", f"episodes with {_CAP}"),
    Metric("steady_force_error_N", "N", "", "mean force minus fd in the steady window", "fd"),
    Metric("force_max_N", "N", "", "largest force"),
    Metric("force_min_N", "N", "", "smallest force", "higher"),
)  # fmt: skip


def percent_of(value: float, reference: float) -> float | None:
    """``100 value / reference`` [%], or None (undefined) when ``reference`` is zero: a
    metric relative to a force limit of 0 N ("touch nothing") or a prediction of 0 N has
    no value, and is never a division by zero or a NaN.

    Parameters
    ----------
    value : float
        The quantity [its unit].
    reference : float
        What it is relative to [the same unit].

    Returns
    -------
    float or None
        The percentage [%], None when undefined.
    """
    if reference == 0.0 or not math.isfinite(reference):
        return None
    return 100.0 * value / reference


def clean(metrics: dict) -> dict:
    """``metrics`` with each negative zero made 0.0 (a metric that is zero prints ``0``, not
    ``-0``) and each non-finite number made None: undefined (a metric is a number or None,
    never NaN or inf, which JSON cannot hold).

    Parameters
    ----------
    metrics : dict
        Metric name to value.

    Returns
    -------
    dict
        The same dict, changed in place.
    """
    for key, value in metrics.items():
        if isinstance(value, float):
            metrics[key] = value + 0.0 if math.isfinite(value) else None  # -0.0 + 0.0 = 0.0
    return metrics


def format_metric(value, spec: str = ".6g") -> str:
    """How a table shows a metric: a float with ``spec``, None as ``undefined``, anything
    else as it is (``-0`` never appears: :func:`clean`).

    Parameters
    ----------
    value : float, int, str or None
        The metric [its unit, the suffix of its name: ``_N``, ``_mm``, ``_pct``].
    spec : str
        The format of a float (default ``.6g``).

    Returns
    -------
    str
    """
    if value is None:
        return "undefined"
    if isinstance(value, float):
        return format(value + 0.0, spec)
    return str(value)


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


def impact_peak(r: SimulationResult, window: float = 0.5) -> float:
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


def free_space_error_after(r: SimulationResult, delay: float = 1.0) -> float:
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
        ``free_space_error_after_mm``.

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
    out = {
        "flat_force_N": 0.5 * (f_before + f_after),
        "flat_force_before_N": f_before,
        "flat_force_after_N": f_after,
        "impedance_prediction_N": prediction,
        "flat_force_error_pct": percent_of(
            max(abs(f_before - prediction), abs(f_after - prediction)), prediction
        ),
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
    run : RCIDRun
        The run's description.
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


# -- contact metrics of any run (the comparison's) --------------------------------------
def _window(t, w, name):
    if w is None:
        return None
    if not (isinstance(w, list) and len(w) == 2):
        raise ParameterError(f"{name} must be [t0, t1] in s, got {w!r}")
    m = (t >= float(w[0])) & (t <= float(w[1]))
    if not m.any():
        raise ParameterError(f"{name} [{w[0]}, {w[1]}] s holds no sample of the run")
    return m


def contact_metrics(
    t: np.ndarray,
    fe: np.ndarray,
    fd: np.ndarray,
    x: np.ndarray,
    xd: np.ndarray,
    steady: list[float],
    free: list[float] | None = None,
    drift: np.ndarray | None = None,
) -> dict:
    """Metrics of one run (arrays at a common rate; ``x`` along the force axis, inward).

    impact_peak_N: largest force in the 0.3 s after first contact; overshoot_N: largest
    excess of the force over fd; cap_violations / cap_violation_s: episodes and total time
    with fe > fd (1 + 5 %) + 1 N; cap_violation_after_s: that time counted only from 0.2 s
    after the first contact on; settling_s: from first contact to the last exit from the
    +-5 % (>= 1 N) band about the steady force, taken up to the end of the steady window;
    settling_2pct_s: the same with a +-2 % (>= 0.4 N) band;
    steady_force_N, steady_force_error_N: mean fe and mean (fe - fd) over the steady
    window; chatter_N: RMS of the force minus its 20 ms moving mean over the steady window;
    beyond_xd_mm: largest (x - xd) in contact; drift_mm: largest tangential error over the
    steady window (RCID); free_error_mm: largest ``|x - xd|`` over the free window;
    force_max_N, force_min_N: extremes of fe. Undefined metrics are None.

    Parameters
    ----------
    t : np.ndarray
        Sample instants [s], evenly spaced.
    fe : np.ndarray
        Contact force [N].
    fd : np.ndarray
        Force limit (or desired force) [N].
    x, xd : np.ndarray
        Position along the force axis and its reference [m].
    steady : list of 2 float
        Steady window ``[t0, t1]`` [s].
    free : list of 2 float, optional
        Free-space window ``[t0, t1]`` [s] (default: none, ``free_error_mm`` is None).
    drift : np.ndarray, optional
        Tangential tracking error [m] (RCID; default: none).

    Returns
    -------
    dict
        Metric name to value.

    Raises
    ------
    ParameterError
        If a window is not ``[t0, t1]`` or holds no sample.
    """
    dt = float(t[1] - t[0])
    ms = _window(t, steady, "steady")
    mf = _window(t, free, "free")
    contact = fe > CONTACT_N
    out: dict = {}
    if contact.any():
        i0 = int(np.argmax(contact))
        t0 = t[i0]
        out["impact_peak_N"] = float(fe[(t >= t0) & (t <= t0 + 0.3)].max())
        out["beyond_xd_mm"] = 1e3 * float(np.max((x - xd)[contact]))
    else:
        out["impact_peak_N"] = 0.0
        out["beyond_xd_mm"] = None
    out["force_max_N"] = float(fe.max())
    out["force_min_N"] = float(fe.min())
    out["overshoot_N"] = max(0.0, float(np.max(fe - fd)))
    over = fe > fd * (1.0 + CAP_MARGIN[0]) + CAP_MARGIN[1]
    out["cap_violations"] = int(np.count_nonzero(over[1:] & ~over[:-1]) + int(over[0]))
    out["cap_violation_s"] = float(np.count_nonzero(over) * dt)
    if contact.any():
        late = t >= t[int(np.argmax(contact))] + CAP_GRACE
        out["cap_violation_after_s"] = float(np.count_nonzero(over & late) * dt)
    else:
        out["cap_violation_after_s"] = 0.0
    f_ss = float(fe[ms].mean())
    out["steady_force_N"] = f_ss
    out["steady_force_error_N"] = float(np.mean(fe[ms] - fd[ms]))
    if contact.any():
        end = int(np.flatnonzero(ms)[-1])
        band = SETTLE_BAND * max(abs(f_ss), 20.0)
        outside = np.flatnonzero(np.abs(fe[i0 : end + 1] - f_ss) > band)
        out["settling_s"] = float(outside[-1] + 1) * dt if outside.size else 0.0
        fine = SETTLE_BAND_FINE * max(abs(f_ss), 20.0)
        outside = np.flatnonzero(np.abs(fe[i0 : end + 1] - f_ss) > fine)
        out["settling_2pct_s"] = float(outside[-1] + 1) * dt if outside.size else 0.0
    else:
        out["settling_s"] = None
        out["settling_2pct_s"] = None
    n = max(1, int(round(CHATTER_WINDOW / dt)))
    seg = fe[ms]
    if seg.size > n:
        smooth = np.convolve(seg, np.ones(n) / n, mode="valid")
        lo = (n - 1) // 2
        out["chatter_N"] = float(np.sqrt(np.mean((seg[lo : lo + smooth.size] - smooth) ** 2)))
    else:
        out["chatter_N"] = None
    out["drift_mm"] = None if drift is None else 1e3 * float(drift[ms].max())
    out["free_error_mm"] = None if mf is None else 1e3 * float(np.abs(x - xd)[mf].max())
    return clean(out)

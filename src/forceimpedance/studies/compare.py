"""`fic compare`: every controller on every case of a contact benchmark suite.

A suite (TOML, shipped in ``forceimpedance/studies/suites/``) lists cases on the 1-dof plant
(built here from a few keys) and on the RCID (a registered scenario with overrides). Each case
runs with each controller of :func:`forceimpedance.laws.names`; the metrics come
from the result objects (:func:`forceimpedance.studies.metrics.contact_metrics`). A run that
stops (a leg off its stroke, a penetration beyond the limit) is a result too: its status says
why, its metrics are empty.
"""

from __future__ import annotations

import csv
import math
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from forceimpedance.controllers import build_controller, registry
from forceimpedance.controllers.gains import paper_impedance
from forceimpedance.errors import ParameterError, SimulationError, StabilityWarning
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.plants.onedof.surface import ElasticSurface
from forceimpedance.sim.contact_status import contact_status
from forceimpedance.sim.onedof import simulate_1dof
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.reference import Waypoints
from forceimpedance.studies import loader, metric_registry, scenario, schema
from forceimpedance.studies.metrics import contact_metrics, static_force

# the allowed keys, from the one table of keys (which the format reference is made of)
CASE_KEYS_1DOF = schema.SUITE_CASE_1DOF.names() | {"steady", "free"}
CASE_KEYS_COMMON = schema.SUITE_CASE.names()
CASE_KEYS_RCID = schema.SUITE_CASE_RCID.names()
SUITE_KEYS = schema.SUITE_TOP.names()
T_START = 0.2  # s, when the approach starts
RETRACT_SPEED = 0.01  # m/s


@dataclass(frozen=True)
class Case:
    """One case of a suite (see :func:`load_suite`).

    Parameters
    ----------
    name : str
        Unique name within the suite.
    plant : {"1dof", "rcid", "arm"}
        The plant the case runs on.
    data : dict
        The case's keys (for the 1-dof plant merged over the suite's ``[defaults]``):
        ``stiffness`` [N/m], ``surface_position`` [m], ``approach_speed`` [m/s], ``depth``
        [m], ``fd`` [N] (a number, or a list of values at ``fd_times`` [s]), ``noise`` [N],
        ``retract_at`` [s], ``duration`` [s], ``start`` [m], windows ``steady`` and
        ``free`` ([t0, t1] in s), ``surface_damping`` [N s/m], ``pad_thickness`` [m],
        ``pad_stiffness`` [N/m], ...; for the RCID ``scenario`` and ``set`` (overrides).
    description : str
        One line for the report.
    quick : bool
        True: part of the quick subset (``fic compare --quick``).
    """

    name: str
    plant: str
    data: dict
    description: str = ""
    quick: bool = False


def load_suite(name: str | Path = "contact") -> list[Case]:
    """The cases of a suite (a shipped name or a TOML file), defaults merged, keys checked.

    Parameters
    ----------
    name : str or Path
        A shipped suite's name (default ``"contact"``) or the path of a TOML file.

    Returns
    -------
    list of Case

    Raises
    ------
    ParameterError
        If the file is missing or invalid, a key is unknown, a case name repeats, or there
        is no case.
    """
    data, label = loader.read(name, "suite")
    loader.check_keys(data, SUITE_KEYS, label)
    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise ParameterError(f"defaults in {label} must be a table, got {defaults!r}")
    loader.check_keys(defaults, CASE_KEYS_1DOF, f"[defaults] of {label}")
    raw_cases = data.get("case", [])
    if not isinstance(raw_cases, list) or not all(isinstance(c, dict) for c in raw_cases):
        raise ParameterError(f"case in {label} must be an array of tables ([[case]])")
    cases = []
    seen = set()
    for i, raw in enumerate(raw_cases):
        plant = loader.string(f"case[{i}].plant", raw.get("plant", "1dof"),
                              ("1dof", "rcid", "arm"))  # fmt: skip
        # a scenario (its own file: RCID, arm, or 1-dof), or the suite's own 1-dof case
        own = plant == "1dof" and "scenario" not in raw
        allowed = CASE_KEYS_COMMON | (CASE_KEYS_1DOF if own else CASE_KEYS_RCID)
        loader.check_keys(raw, allowed, f"case[{i}] of {label} ({plant})")
        name = loader.file_stem(f"case[{i}].name", raw.get("name"))
        if name in seen:
            raise ParameterError(f"case[{i}].name must be new, got {name!r} again")
        seen.add(name)
        quick = loader.boolean(f"case {name}: quick", raw.get("quick", False))
        merged = {**defaults, **raw} if own else dict(raw)
        case = Case(name, plant, merged, str(raw.get("description", "")), quick)
        if own:  # every number a run reads, before the first case runs
            for key in NUMBERS_1DOF:
                if key != "fd":  # a number or a profile: force_limit_1dof
                    _num(case, key)
            _seed(case)
            force_limit_1dof(case)
            surface_1dof(case)
            _retract_speed(case)
        cases.append(case)
    if not cases:
        raise ParameterError(f"{label} defines no [[case]]")
    return cases


# -- 1-dof cases ---------------------------------------------------------------------------
#: The numbers every 1-dof case needs (in the case or the suite's [defaults]).
NUMBERS_1DOF = ("stiffness", "surface_position", "start", "approach_speed", "depth",
                "retract_at", "fd", "noise", "duration")  # fmt: skip


def _seed(case: Case) -> int:
    """The seed of a 1-dof case's force-sensor noise (1 unless the case sets one)."""
    return loader.integer(f"case {case.name}: seed", case.data.get("seed", 1), minimum=0)


def _num(case: Case, key: str) -> float:
    if key not in case.data:  # said "must be a number, got None"
        raise ParameterError(f"case {case.name}: {key} is missing (a number, in the case or "
                             "in the suite's [defaults])")  # fmt: skip
    return loader.number(f"case {case.name}: {key}", case.data[key])


def _retract_speed(case: Case) -> float:
    """The withdrawal's speed [m/s] (``retract_speed``, default 10 mm/s), > 0."""
    return loader.positive(f"case {case.name}: retract_speed",
                           case.data.get("retract_speed", RETRACT_SPEED))  # fmt: skip


def force_limit_1dof(case: Case) -> float | Waypoints:
    """The force limit of a 1-dof case: ``fd`` [N], a number (constant) or a list of values
    at ``fd_times`` [s] (with ``fd_rates`` [N/s], default rest: quintic blends between
    the waypoints, held before the first and after the last), as the RCID scenarios' task.

    Parameters
    ----------
    case : Case
        A 1-dof case.

    Returns
    -------
    float or Waypoints
        The force limit [N]: a number when ``fd`` is one (the run is then the one of a
        constant limit), else its profile.

    Raises
    ------
    ParameterError
        If ``fd`` is missing, negative, not a number or a list of numbers; ``fd_times`` or
        ``fd_rates`` is given with a number ``fd``; or the lists differ in length, the times
        do not increase strictly or an end rate is not 0.
    """
    d, label = case.data, f"case {case.name}"
    if not isinstance(d.get("fd"), list):
        for key in ("fd_times", "fd_rates"):
            if key in d:
                raise ParameterError(f"{label}: {key} needs fd as a list (its value at each "
                                     f"time), got fd = {d.get('fd')!r}")  # fmt: skip
        fd = _num(case, "fd")
        if fd < 0.0:
            raise ParameterError(f"{label}: fd must be >= 0 N, got {fd!r}")
        return fd
    values = loader.number_list(f"{label}: fd", d["fd"])
    times = loader.number_list(f"{label}: fd_times", d.get("fd_times", []))
    rates = d.get("fd_rates")
    rates = None if rates is None else loader.number_list(f"{label}: fd_rates", rates)
    if not values:
        raise ParameterError(f"{label}: fd must be a number or a list of at least one value, "
                             "got []")  # fmt: skip
    if len(times) != len(values):
        raise ParameterError(f"{label}: fd_times must hold one time [s] per value of fd "
                             f"({len(values)}), got {times!r}")  # fmt: skip
    if min(values) < 0.0:
        raise ParameterError(f"{label}: fd must be >= 0 N at every time, got {values!r}")
    try:
        return Waypoints(tuple(times), tuple(values), None if rates is None else tuple(rates))
    except ParameterError as exc:
        raise ParameterError(f"{label}: fd_times, fd, fd_rates: {exc}") from None


def surface_1dof(case: Case) -> ElasticSurface:
    """The surface of a 1-dof case: ``stiffness`` [N/m] at ``surface_position`` [m], with
    ``surface_damping`` [N s/m] (default 0), ``bilateral``, the ``offset`` profile [m] at
    ``offset_times`` [s], and a pad of ``pad_thickness`` [m] and ``pad_stiffness`` [N/m]
    over the part (default none; :class:`~forceimpedance.plants.onedof.surface.Surface`).

    Parameters
    ----------
    case : Case
        A 1-dof case.

    Returns
    -------
    ElasticSurface

    Raises
    ------
    ParameterError
        Naming the case and the key, if a value is not a number or out of range.
    """
    d, label = case.data, f"case {case.name}"
    offset = None
    if "offset" in d:
        offset = Waypoints(tuple(d.get("offset_times", ())), tuple(d["offset"]))
    extra = {}  # the keys a case may add; absent, the surface is built as it always was
    for key, field in (("surface_damping", "damping"), ("pad_thickness", "pad_thickness"),
                       ("pad_stiffness", "pad_stiffness")):  # fmt: skip
        if key in d:
            extra[field] = loader.number(f"{label}: {key}", d[key])
    if extra.get("damping", 0.0) < 0.0:
        raise ParameterError(f"{label}: surface_damping must be >= 0 N s/m, got "
                             f"{extra['damping']!r}")  # fmt: skip
    try:
        return ElasticSurface(_num(case, "stiffness"), _num(case, "surface_position"),
                              bilateral=d.get("bilateral", False), offset=offset,
                              **extra)  # fmt: skip
    except ParameterError as exc:
        raise ParameterError(f"{label}: {exc}") from None


def reference_1dof(case: Case) -> Waypoints:
    """Approach at constant speed to the depth, hold, withdraw to the start.

    The approach starts at 0.2 s from ``start`` at ``approach_speed`` (20 ms quintic
    blends at both ends), holds at ``depth`` until ``retract_at`` and withdraws at
    ``retract_speed`` (default 10 mm/s).

    Parameters
    ----------
    case : Case
        A 1-dof case (keys ``approach_speed`` [m/s], ``depth`` [m], ``retract_at`` [s],
        ``start`` [m], ``retract_speed`` [m/s]).

    Returns
    -------
    Waypoints
        The desired position [m].

    Raises
    ------
    ParameterError
        If a key is missing, ``start >= depth``, the speed is not > 0, or the retraction
        comes before the approach ends.
    """
    speed = _num(case, "approach_speed")
    depth = _num(case, "depth")
    t_retract = _num(case, "retract_at")
    start = _num(case, "start")
    if not start < depth:
        raise ParameterError(f"case {case.name}: start ({start!r} m) must be < depth ({depth!r})")
    if speed <= 0:
        raise ParameterError(f"case {case.name}: approach_speed must be > 0, got {speed!r}")
    # constant-speed segment with 20 ms quintic blends at both ends
    blend = 0.02
    t1 = T_START + blend
    t2 = T_START + (depth - start) / speed
    t3 = t2 + blend
    t_back = (depth - start) / _retract_speed(case)
    if not t3 < t_retract:
        raise ParameterError(
            f"case {case.name}: retract_at ({t_retract:g} s) must come after the approach "
            f"ends at {t3:g} s"
        )
    x1 = start + 0.5 * speed * blend
    x2 = depth - 0.5 * speed * blend
    return Waypoints(
        (T_START, t1, t2, t3, t_retract, t_retract + t_back),
        (start, x1, x2, depth, depth, start),
        (0.0, speed, speed, 0.0, 0.0, 0.0),
    )


def run_1dof_case(
    case: Case, controller: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, None, np.ndarray]:
    """Run a 1-dof case with one controller (paper gains, ideal inner loop, 500 Hz).

    Parameters
    ----------
    case : Case
        A 1-dof case.
    controller : str
        A registered law (:func:`forceimpedance.laws.names`).

    Returns
    -------
    t, fe, fd, x, xd : np.ndarray
        Time [s], contact force [N], force limit [N], position and desired position [m]
        at every plant step.
    drift : None
        No tangential axis on the 1-dof plant.
    surface : np.ndarray
        Surface position [m] (``xd - surface`` is the reference's planned penetration).

    Raises
    ------
    ParameterError
        If a key of the case is missing or out of range.
    SimulationError
        If the run stops (divergence, penetration limit).
    """
    rates = Rates(1e-4, 1e-3, 2e-3)
    imp = paper_impedance(1)
    # the sensor's noise, for a law that takes it (the adaptive law's thresholds)
    noise = {"force_noise": _num(case, "noise")} if _num(case, "noise") > 0.0 else {}
    options = {k: x for k, x in noise.items() if k in registry.get(controller).options}
    ctrl = build_controller(controller, rates.controller_dt, imp, imp, options)
    surface = surface_1dof(case)
    sensor = ForceSensor(noise=_num(case, "noise"), seed=_seed(case))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StabilityWarning)
        r = simulate_1dof(
            ctrl, surface, reference_1dof(case), fd=force_limit_1dof(case),
            duration=_num(case, "duration"), rates=rates, inner_loop=InnerLoop("ideal"),
            force_sensor=sensor,
        )  # fmt: skip
    return r.t, r.fe, r.signals["fd"], r.x, r.xd, None, r.xe


def run_rcid_case(
    case: Case, controller: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run a scenario case (its scenario with its overrides: the RCID, the arm, or the
    1-dof plant) with one controller.

    Parameters
    ----------
    case : Case
        A case with keys ``scenario``, ``set``.
    controller : str
        A registered law (:func:`forceimpedance.laws.names`).

    Returns
    -------
    t, fe, fd, x, xd : np.ndarray
        Time [s], normal contact force [N], force limit [N], normal tool-tip position and
        its reference [m], every other controller sample.
    drift : np.ndarray
        Tangential tracking error ``|tip_x - xd_x|`` [m].
    surface : np.ndarray
        Surface height under the tool along the normal [m].

    Raises
    ------
    ParameterError
        If the scenario or an override is invalid.
    SimulationError
        If the run stops (a leg off its stroke, divergence, penetration limit).
    """
    sc = scenario.load(case.data.get("scenario", ""))
    sets = case.data.get("set", [])
    if not isinstance(sets, list):
        raise ParameterError(f"case {case.name}: set must be a list of key=value, got {sets!r}")
    if sets:
        sc = sc.with_overrides(list(sets))
    # the case's KF, alpha and [adaptation] go to the laws that take them
    run = sc.build(controller=controller)
    if (run.plant == "1dof") != (case.plant == "1dof"):
        raise ParameterError(f"case {case.name}: plant {case.plant!r}, but its scenario "
                             f"{sc.name!r} is on plant {run.plant!r}")  # fmt: skip
    if run.plant == "1dof":  # the 1-dof plant records every plant step
        r = scenario.simulate(run, rec_every=1)
        return r.t, r.fe, r.signals["fd"], r.x, r.xd, None, r.xe

    r = scenario.simulate(run, rec_every=2)
    drift = np.abs(r.tip_x - r.xd_x)
    return r.t, r.fe_z, r.fd, r.tip_z, r.xd_z, drift, r.surface_z


def reference_static_force(case: Case, controller: str,
                           penetration: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """The reference's static force of a case's run (where settling counts from:
    :func:`~forceimpedance.studies.comparison_metrics.settle_start`): the impedance's
    stiffness along the force axis in series with the surface, times the reference's
    penetration (:func:`~forceimpedance.studies.comparison_metrics.static_force`).

    The suite's own 1-dof cases: the paper's Kd (1.8e5 N/m, the gains every 1-dof case
    runs with) and the case's surface (its stiffness, and its pad). A scenario case on the
    RCID or the arm: the scenario's contact stiffness along the normal (``gains.Kd[2]``)
    and its surface's stiffness; an incline or a hump moves the surface under the tool
    (``penetration`` is taken there), the normal's tilt is neglected.

    Parameters
    ----------
    case : Case
        The case.
    controller : str
        The law the case ran with (a scenario is built for it).
    penetration : np.ndarray
        The reference's penetration past the surface at every sample, ``xd - xe`` [m].

    Returns
    -------
    np.ndarray or None
        The static force at every sample [N]; None for a 1-dof scenario case (its contact
        stiffness is the law's, not read here): its settling counts from first contact.
    """
    if case.plant == "1dof" and "scenario" not in case.data:
        s = surface_1dof(case)
        kd = float(paper_impedance(1).K[0])
        return static_force(penetration, kd, s.stiffness, s.pad_thickness, s.pad_stiffness)
    if case.plant == "1dof":
        return None
    sc = scenario.load(case.data.get("scenario", ""))
    if case.data.get("set"):
        sc = sc.with_overrides(list(case.data["set"]))
    run = sc.build(controller=controller)
    return static_force(penetration, float(run.contact.K[2]), float(run.surface.stiffness))


def _metrics() -> tuple:
    """The metrics of a row, in the CSV's order: the registry's contact metrics, read when
    a table is written (a metric registered after import is in it)."""
    return metric_registry.metrics("contact")


def run_case(case: Case, controller: str) -> dict:
    """One row of the table: case, controller, status and metrics.

    A run that stops is a row too: its status says why, its metrics are None.

    Parameters
    ----------
    case : Case
        The case.
    controller : str
        A registered law (:func:`forceimpedance.laws.names`).

    Returns
    -------
    dict
        ``case``, ``plant``, ``controller``, ``status`` (``"ok"`` or the reason), the
        contact metrics (:func:`~forceimpedance.studies.metrics.contact_metrics`),
        ``contact_status`` (:func:`~forceimpedance.sim.contact_status.contact_status`) and
        ``_trace`` (``(t, fe, fd)`` for the plots, None when the run stopped).

    Raises
    ------
    ParameterError
        If the case is invalid.
    """
    row = {"case": case.name, "plant": case.plant, "controller": controller}
    try:
        own = case.plant == "1dof" and "scenario" not in case.data
        run = run_1dof_case if own else run_rcid_case
        t, fe, fd, x, xd, drift, surface = run(case, controller)
    except SimulationError as exc:
        row["status"] = str(exc).split(": ", 1)[-1]
        row.update(dict.fromkeys(m.name for m in _metrics()))
        row["contact_status"] = None
        row["_trace"] = None
        return row
    row["status"] = "ok"
    static = reference_static_force(case, controller, xd - surface)
    row.update(contact_metrics(t, fe, fd, x, xd, case.data.get("steady"), case.data.get("free"),
                               drift, static))  # fmt: skip
    row["contact_status"] = contact_status(t, fe, fd, xd - surface).status
    row["_trace"] = (t, fe, fd)
    return row


def run_suite(suite: str | Path = "contact", quick: bool = False,
              controllers: Iterable[str] | None = None,
              progress: Callable[[int, int, str], object] | None = None) -> list[dict]:  # fmt: skip
    """Every case of a suite with every controller (:func:`run_case` rows).

    Parameters
    ----------
    suite : str or Path
        A shipped suite's name (default ``"contact"``) or a TOML file.
    quick : bool
        Only the cases marked ``quick``.
    controllers : iterable of str, optional
        Keys of :func:`forceimpedance.laws.names` (default: all).
    progress : callable, optional
        Called as ``progress(done, total, label)`` after each run.

    Returns
    -------
    list of dict
        One row per case and controller.

    Raises
    ------
    ParameterError
        If the suite is invalid or a controller unknown.
    """
    cases = load_suite(suite)
    if quick:
        cases = [c for c in cases if c.quick]
    names = list(registry.names()) if controllers is None else list(controllers)
    for n in names:
        registry.get(n)  # an unknown name is refused with the list of the registered ones
    rows = []
    for c in cases:
        for n in names:
            rows.append(run_case(c, n))
            if progress:
                progress(len(rows), len(cases) * len(names), f"{c.name} / {n}")
    return rows


# -- output --------------------------------------------------------------------------------
def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ParameterError(f"non-finite metric {v!r}")
        return f"{v:.4g}"
    return str(v)


def write_csv(rows: list[dict], path: Path) -> None:
    """Write the rows' case, plant, controller, status and contact metrics (the registry's,
    in its order) as CSV.

    Numbers with 4 significant digits, undefined metrics empty; written to a temporary file
    and renamed.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`run_suite`.
    path : Path
        The CSV file.

    Raises
    ------
    ParameterError
        If a metric is not finite.
    """
    cols = ["case", "plant", "controller", "status", "contact_status",
            *(m.name for m in _metrics())]  # fmt: skip
    tmp = path.with_suffix(".csv.part")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r.get(c)) for c in cols])
    tmp.replace(path)


def _md_columns() -> tuple:
    """The Markdown tables' columns: (metric, heading) of the contact metrics with a
    label."""
    return tuple((m.name, m.heading) for m in _metrics() if m.label)


def markdown(rows: list[dict], cases: list[Case], command: str) -> str:
    """The comparison as a Markdown report: the metrics' definitions, one table per case.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`run_suite`.
    cases : list of Case
        The cases, in report order.
    command : str
        The command that generated the report (named in its header).

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        If a metric is not finite.
    """
    ran = {r["controller"] for r in rows}  # the header lists the controllers that ran
    lines = [
        "# Contact benchmarks",
        "",
        f"Generated by `{command}`; do not edit by hand.",
        "",
        "Every case runs with every controller on the same plant, sensors and references. "
        "fd is the force limit of the force-impedance controller and the desired force of "
        "the baselines (hybrid, parallel, force-tracking). Metrics (the metrics registry, "
        "`forceimpedance.studies.metric_registry`; the site's metrics page): "
        + "; ".join(f"{m.label} = {m.definition}" for m in _metrics() if m.label)
        + ". Empty: undefined (no contact, no window). A status "
        "in brackets is the run's contact status when it is not ok "
        "(`forceimpedance.sim.contact_status`: chatter, limit_cycle, diverging, lost).",
        "",
        "The runs are seeded and deterministic, but the tables are reproduced digit for digit "
        "only with the versions of `constraints.txt` (README, \"Pinned versions\"): the "
        "RCID's 16-bit DAC leaves a dead band where the settled force depends on the path, "
        "so a last-bit change upstream (another CPU, another numpy) moves its rows, a hump "
        "peak by up to about 1 N and a settling time that ends on a band's edge by seconds "
        "(`tests/spread.py` measures these spreads). The 1-dof rows did not move with the "
        "versions tried.",
        "",
        "Controllers: " + "; ".join(f"`{k}`: {registry.describe(k)}" for k in registry.names()
                                    if k in ran) + ".",  # fmt: skip
        "",
    ]
    by_case: dict = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    for c in cases:
        if c.name not in by_case:
            continue
        lines.append(f"## {c.name} ({c.plant})")
        lines.append("")
        if c.description:
            lines += [c.description, ""]
        columns = _md_columns()
        lines.append("| controller | status | " + " | ".join(h for _, h in columns) + " |")
        lines.append("|---|---|" + "---|" * len(columns))
        for r in by_case[c.name]:
            cells = [_fmt(r.get(k)) or "-" for k, _ in columns]
            status = r["status"]
            if r.get("contact_status") not in (None, "ok"):
                status += f" ({r['contact_status']})"  # the run's contact status, if not ok
            lines.append(f"| {r['controller']} | {status} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)

"""Scenarios as data: TOML files, a registry, validation and ``--set`` overrides.

A scenario runs on the RCID (``plant = "rcid"``, the default), the MuJoCo arm (``"arm"``)
or the 1-dof plant (``"1dof"``: :class:`~forceimpedance.sim.onedof.OneDofRun`, the
arguments of :func:`~forceimpedance.sim.onedof.simulate_1dof` as data; its sections are
:data:`forceimpedance.studies.schema.SCENARIO_SECTIONS_1DOF`). A scenario file has top-level
keys (``name``, ``description``, ``plant``, ``duration``,
``seed``, ``penetration_limit``, ``controller``: the force-impedance controller by default,
or another registered law, :func:`forceimpedance.laws.names`) and sections; every key
is checked, an unknown one is an error listing the allowed names. Dotted overrides
(``surface.stiffness=2e5``) are parsed as TOML values and go through the same checks.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

from forceimpedance import _validate as v
from forceimpedance.controllers import registry as laws
from forceimpedance.controllers.gains import (
    DEFAULT_ALPHA,
    PAPER_BD,
    PAPER_KD,
    PAPER_KE,
    PAPER_KF,
    PAPER_MD,
    ForceLoop,
    Impedance,
)
from forceimpedance.controllers.law_config import LawConfig
from forceimpedance.errors import ParameterError
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.plants.arm.params import ArmParams
from forceimpedance.plants.onedof.inner_loop import (
    BANDWIDTH_RANGE,
    DAMPING_RANGE,
    INNER_LOOP_KINDS,
    InnerLoop,
)
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.plants.onedof.surface import Surface
from forceimpedance.plants.rcid.params import RCIDParams
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.robots.mujoco import RobotArmRun
from forceimpedance.robots.safety import SafetyConfig
from forceimpedance.sim import runner
from forceimpedance.sim.arm import ArmRun
from forceimpedance.sim.onedof import (
    OneDofRun,
    check_sensor_range,
    controller_times,
    sample_references,
)
from forceimpedance.sim.rates import MAX_ARM_PLANT_STEPS, Rates
from forceimpedance.sim.rcid import RCIDRun, RCIDTask
from forceimpedance.sim.reference import Waypoints
from forceimpedance.studies import loader, schema

# the allowed keys, from the one table of keys (which the format reference is made of)
TOP_KEYS = schema.SCENARIO_TOP.names()
GAIN_KEYS = schema.SCENARIO_GAINS.names()
TASK_KEYS = schema.SCENARIO_TASK.names()
METRIC_KEYS = schema.SCENARIO_METRICS.names()
DEVICE_SECTIONS = schema.DEVICE_SECTIONS
SECTIONS = {name: table.names() for name, table in schema.SCENARIO_SECTIONS.items()}
#: The sections of a 1-dof scenario and their keys (plant = "1dof").
SECTIONS_1DOF = {name: table.names() for name, table in schema.SCENARIO_SECTIONS_1DOF.items()}
#: "arm" and its alias "mujoco": the Kinova Jaco in MuJoCo (optional extra mujoco); "1dof":
#: one axis through its inner acceleration loop (forceimpedance.simulate_1dof)
PLANTS = ("rcid", "arm", "mujoco", "1dof")
ARM_PLANTS = ("arm", "mujoco")
# sections that belong to one plant only
RCID_ONLY = set(DEVICE_SECTIONS)
ARM_ONLY = {"arm", "safety"}
#: The arm's loops (top-level key ``loop``): its own, or through the robot protocol.
LOOPS = ("plant", "compiled", "robot")


def scenario_dir() -> Path:
    """The folder of the registered scenarios (shipped with the package)."""
    return loader.shipped_dir("scenario")


def registry() -> dict[str, str]:
    """Registered scenario names and their one-line descriptions."""
    return {
        name: str(loader.parse(path.read_bytes(), path.name).get("description", ""))
        for name, path in loader.shipped("scenario").items()
    }


def sections(plant: object) -> dict[str, set[str]]:
    """The sections a scenario on ``plant`` takes and their keys.

    Parameters
    ----------
    plant : object
        The scenario's ``plant`` (absent: ``"rcid"``).

    Returns
    -------
    dict of str to set of str
        :data:`SECTIONS_1DOF` for ``"1dof"``, :data:`SECTIONS` otherwise.
    """
    return SECTIONS_1DOF if plant == "1dof" else SECTIONS


def _not_for_plant(section: str, plant: object, where: str) -> ParameterError:
    """The error of a section that exists for another plant than ``plant``."""
    return ParameterError(f"section [{section}] does not apply to plant {plant!r} ({where}); "
                          f"allowed: {', '.join(sorted(sections(plant)))}")  # fmt: skip


def _check_keys(data: dict, source: str) -> None:
    plant = data.get("plant", "rcid")
    allowed = sections(plant)
    for key, value in data.items():
        if isinstance(value, dict):
            if key not in allowed:
                if plant == "1dof" and key in SECTIONS:
                    raise _not_for_plant(key, plant, source)
                raise ParameterError(
                    f"unknown section [{key}] in {source}; allowed: {', '.join(sorted(allowed))}"
                )
            if key != "law":  # [law] holds the law's own options: the law checks them
                where = f"[{key}] of {source}" + (" (plant 1dof)" if plant == "1dof" else "")
                loader.check_keys(value, allowed[key], where)
        else:
            loader.check_keys({key: value}, TOP_KEYS, source)


def _check_types(data: dict, source: str) -> None:
    """Every value of the type its key's table gives (``KF = "40"`` and ``KF = true`` are
    errors naming the key; ``--set gains.KF=40`` is parsed as TOML first, a number)."""
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    schema.SCENARIO_TOP.check_types(top, source)
    tables = schema.scenario_sections(data.get("plant", "rcid"))
    for key, value in data.items():
        if isinstance(value, dict) and key in tables:
            tables[key].check_types(value, f"[{key}] of {source}")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the TOML data (nested dict) and where it came from.

    Made by :func:`load`; :meth:`build` turns it into the run it describes.

    Parameters
    ----------
    data : dict
        The TOML document: top-level keys and sections (module docstring).
    source : str
        Where it came from (a file name, with " (with --set)" after overrides).
    """

    data: dict
    source: str

    @property
    def name(self) -> str:
        """The ``name`` key, else the stem of the source file (a safe file name: it names
        the run's output files)."""
        return loader.file_stem("name", self.data.get("name", Path(self.source).stem))

    def with_overrides(self, assignments: list[str]) -> Scenario:
        """A copy with dotted ``key=value`` assignments applied (``--set``), validated.

        Parameters
        ----------
        assignments : list of str
            ``"section.key=value"`` or ``"key=value"`` (top-level key); the value is parsed
            as a TOML value (a bare word is taken as a string).

        Returns
        -------
        Scenario
            The modified scenario (this one is left as it is).

        Raises
        ------
        ParameterError
            If an assignment has no ``=``, names an unknown section or key, or gives a value
            the scenario's checks reject.

        Examples
        --------
        >>> from forceimpedance.studies.scenario import load
        >>> sc = load("case1").with_overrides(["surface.stiffness=2e5", "duration=1.0"])
        >>> sc.data["surface"]["stiffness"], sc.data["duration"]
        (200000.0, 1.0)
        """
        data = copy.deepcopy(self.data)
        for item in assignments:
            if "=" not in item:
                raise ParameterError(f"--set expects key=value, got {item!r}")
            key, text = item.split("=", 1)
            key = key.strip()
            value = loader.toml_value(text.strip())
            plant = data.get("plant", "rcid")
            allowed = sections(plant)
            if "." in key:
                section, sub = key.split(".", 1)
                if section not in allowed:
                    if plant == "1dof" and section in SECTIONS:
                        raise _not_for_plant(section, plant, f"--set {key}")
                    raise ParameterError(
                        f"unknown section '{section}' in --set {key}; allowed: "
                        f"{', '.join(sorted(allowed))}"
                    )
                if sub not in allowed[section] and section != "law":
                    raise ParameterError(
                        f"unknown key '{sub}' in --set {key}; allowed in [{section}]: "
                        f"{', '.join(sorted(allowed[section]))}"
                    )
                data.setdefault(section, {})[sub] = value
            else:
                if key in allowed:
                    raise ParameterError(
                        f"--set {key}=...: [{key}] is a section; set one of its keys, "
                        f"--set {key}.KEY=VALUE (keys: {', '.join(sorted(allowed[key]))})"
                    )
                if key not in TOP_KEYS:
                    raise ParameterError(
                        f"unknown key '{key}' in --set; allowed top-level keys: "
                        f"{', '.join(sorted(TOP_KEYS))}"
                    )
                data[key] = value
        out = Scenario(data, self.source + " (with --set)")
        if "plant" in data:  # a plant set by --set: every section must be one it takes
            _check_keys(data, out.source)
        out.build()  # validate now
        _ = out.name
        return out

    def build(self, controller: str | None = None) -> RCIDRun | ArmRun | OneDofRun:
        """The run this scenario describes (all values validated).

        Parameters
        ----------
        controller : str, optional
            A registered law to run instead of the scenario's ``controller``: it takes the
            scenario's ``KF``, ``alpha`` and [adaptation] where they are its options; the
            scenario's [law] section (its own law's options) is left out.

        Returns
        -------
        RCIDRun, ArmRun or OneDofRun
            An :class:`~forceimpedance.sim.arm.ArmRun` when ``plant`` is ``"arm"`` (or
            ``"mujoco"``), a :class:`~forceimpedance.sim.onedof.OneDofRun` when it is
            ``"1dof"`` (its controller built at rest).

        Raises
        ------
        ParameterError
            If the plant is unknown or a value is out of range or of the wrong type (a
            string or a boolean where a number is expected: the message names the key).
        """
        d = self.data
        _check_types(d, self.source)
        plant = d.get("plant", "rcid")
        if plant not in PLANTS:
            raise ParameterError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        if plant == "1dof":
            _check_keys(d, self.source)  # a description made in Python too: no key unread
            if "loop" in d:
                raise ParameterError(f"{self.source}: key loop does not apply to plant "
                                     "'1dof' (the arm's loop)")  # fmt: skip
            try:
                return _build_1dof(d, controller)
            except TypeError as exc:
                raise ParameterError(f"{self.source}: {exc}") from None
        if "loop" in d and plant not in ARM_PLANTS:
            raise ParameterError(f"{self.source}: key loop does not apply to plant {plant!r} "
                                 "(the arm's loop)")  # fmt: skip
        wrong = (RCID_ONLY if plant in ARM_PLANTS else ARM_ONLY) & set(d)
        if wrong:
            raise ParameterError(
                f"{self.source}: section [{sorted(wrong)[0]}] does not apply to plant {plant!r}"
            )
        try:
            build = _build_arm if plant in ARM_PLANTS else _build_rcid
            return build(d, controller)
        except TypeError as exc:  # wrong value type reaching a constructor
            raise ParameterError(f"{self.source}: {exc}") from None


def _waypoints(task: dict, key: str, default_value: float, section: str = "task") -> Waypoints:
    times = task.get(f"{key}_times", [0.0])
    values = task.get(key, [default_value])
    rates = task.get(f"{key}_rates")
    # a single number is the one-waypoint list (task.fd=60: a constant 60 N; its rate too)
    times, values = ([x] if loader.is_number(x) else x for x in (times, values))
    rates = [rates] if loader.is_number(rates) else rates
    times = loader.number_list(f"{section}.{key}_times", times)
    values = loader.number_list(f"{section}.{key}", values)
    rates = None if rates is None else loader.number_list(f"{section}.{key}_rates", rates)
    try:
        return Waypoints(tuple(times), tuple(values), None if rates is None else tuple(rates))
    except ParameterError as exc:  # name the keys: task.fd_times / task.fd / task.fd_rates
        raise ParameterError(f"{section}.{key}_times, {section}.{key}, {section}.{key}_rates: "
                             f"{exc}") from None  # fmt: skip


def _gains(d: dict, defaults: tuple = (list(PAPER_MD), list(PAPER_BD), list(PAPER_KD)),
           g: dict | None = None):
    g = d.get("gains", {}) if g is None else g
    md, bd, kd = (
        g.get("Md", defaults[0]),
        g.get("Bd", defaults[1]),
        g.get("Kd", defaults[2]),
    )
    Impedance(md, bd, kd, "d")
    free = Impedance(g.get("Mx", md), g.get("Bx", bd), g.get("Kx", kd), "x")
    contact = Impedance(g.get("Mf", md), g.get("Bf", bd), g.get("Kf", kd), "f")
    force_loop = ForceLoop(g.get("KF", PAPER_KF), g.get("alpha", DEFAULT_ALPHA))
    return free, contact, force_loop


def _gains_1dof(d: dict):
    """[gains] of a 1-dof scenario: one axis, every value a number (or a list of one),
    the defaults the translational axis's paper values."""
    g = {}
    for key, value in d.get("gains", {}).items():
        if isinstance(value, (list, tuple)):
            if len(value) != 1:
                raise ParameterError(f"gains.{key} must be a number on plant '1dof' (one "
                                     f"axis), got a list of {len(value)}: {value!r}")  # fmt: skip
            value = value[0]
        g[key] = value
    return _gains(d, (PAPER_MD[0], PAPER_BD[0], PAPER_KD[0]), g)


def _task(d: dict) -> RCIDTask:
    task_d = d.get("task", {})
    duration = loader.number("duration", d.get("duration", 10.0))
    task = RCIDTask(
        x=_waypoints(task_d, "x", 0.0),
        z=_waypoints(task_d, "z", 0.0),
        fd=_waypoints(task_d, "fd", 100.0),
        z_tip_home=(
            None
            if "z_tip_home" not in task_d
            else loader.number("task.z_tip_home", task_d["z_tip_home"])
        ),
        fd_tangential=loader.nonnegative("task.fd_tangential", task_d.get("fd_tangential", 100.0)),
        fd_torque=loader.nonnegative("task.fd_torque", task_d.get("fd_torque", 5.0)),
        duration=duration,
    )
    return task


def _adaptation(d: dict, controller: str, override: bool) -> StiffnessAdaptation | None:
    """The [adaptation] section: the adaptive controller's StiffnessAdaptation (its defaults
    without the section), None for the other controllers (the section is refused there,
    unless ``override``: the scenario's own law is replaced by another)."""
    takes = "adaptation" in laws.get(controller).options
    if not takes:
        if "adaptation" in d and not override:
            users = [n for n in laws.BUILTIN if "adaptation" in laws.get(n).options]
            raise ParameterError(
                f"[adaptation] applies to controller {', '.join(users)} only, got "
                f"controller {controller!r}"
            )
        return None
    try:
        return StiffnessAdaptation(**d.get("adaptation", {}))
    except ParameterError as exc:
        raise ParameterError(f"[adaptation] {exc}") from None


def _law(d: dict, force_loop: ForceLoop, controller: str | None = None) -> LawConfig:
    """The run's law: ``controller`` (with ``law_file``, the file that registers it) and
    the options the scenario gives it: ``KF`` and ``alpha`` from [gains] and [adaptation]
    where the law takes them, and [law]. ``controller`` given: that law instead of the
    scenario's, with the scenario's sections for the options it does not take left out."""
    own = _controller(d.get("controller", "force_impedance"), d.get("law_file"))
    name = own if controller is None else _controller(controller)
    takes = laws.get(name).options
    options = {k: tuple(x) for k, x in (("KF", force_loop.KF), ("alpha", force_loop.alpha))
               if k in takes}  # fmt: skip
    adaptation = _adaptation(d, name, override=name != own)
    if adaptation is not None:
        options["adaptation"] = adaptation
    if name == own:
        options.update(_law_options(d.get("law", {}), name))
    return LawConfig(name, options)


def _run_fields(d: dict, task: RCIDTask, gains: tuple, controller: str | None) -> dict:
    """The fields an RCID run and an arm run share: task, surface, gains (``_gains(d)``,
    read first by the builders so that its errors come first), seed, penetration limit,
    and the law (:func:`_law`)."""
    free, contact, force_loop = gains
    return dict(
        task=task,
        surface=ProfiledSurface(**d.get("surface", {})),
        free=free,
        contact=contact,
        seed=loader.integer("seed", d.get("seed", 0), minimum=0),
        penetration_limit=loader.positive("penetration_limit", d.get("penetration_limit", 5e-3)),
        law=_law(d, force_loop, controller),
    )


def _build_arm(d: dict, controller: str | None = None) -> ArmRun:
    _check_metrics(d.get("metrics", {}))
    gains = _gains(d)
    arm = ArmParams(**d.get("arm", {}))
    rates = Rates(**{"plant_dt": 5e-4, **d.get("rates", {})})
    task = _task(d)
    rates.plant_steps(task.duration, MAX_ARM_PLANT_STEPS, prefix="rates.")  # step budget
    loop = loader.string("loop", d.get("loop", "plant"), LOOPS)
    fields = dict(**_run_fields(d, task, gains, controller), rates=rates, arm=arm)
    if loop == "robot":
        return RobotArmRun(**fields, safety=SafetyConfig(**d.get("safety", {})))
    if "safety" in d:
        raise ParameterError('section [safety] applies to loop = "robot" (the arm through '
                             f'the robot protocol), got loop = "{loop}"')  # fmt: skip
    if loop == "compiled" and arm.interface != "torque":
        raise ParameterError('loop = "compiled" runs the torque interface (arm.interface = '
                             f'"torque"), got arm.interface = "{arm.interface}"')  # fmt: skip
    return ArmRun(**fields, compiled=loop == "compiled")


def _build_rcid(d: dict, controller: str | None = None) -> RCIDRun:
    _check_metrics(d.get("metrics", {}))
    gains = _gains(d)
    task = _task(d)
    device = RCIDParams(**{k: c(**d.get(k, {})) for k, c in DEVICE_SECTIONS.items()})
    rates = Rates(**d.get("rates", {}))
    rates.plant_steps(task.duration, prefix="rates.")  # the step budget, MAX_PLANT_STEPS
    return RCIDRun(**_run_fields(d, task, gains, controller), rates=rates, device=device)


def _surface_1dof(s: dict) -> Surface:
    """[surface] of a 1-dof scenario: the elastic surface, its pad and its motion."""
    offset = None
    if any(k in s for k in ("offset", "offset_times", "offset_rates")):
        if "offset" not in s:
            raise ParameterError("surface.offset_times and surface.offset_rates need "
                                 "surface.offset (the surface's displacement at those "
                                 "times) [m]")  # fmt: skip
        offset = _waypoints(s, "offset", 0.0, "surface")
    ke = v.stiffness("surface.stiffness", loader.number("surface.stiffness",
                                                        s.get("stiffness", PAPER_KE)))
    fields = dict(
        stiffness=ke,
        position=loader.number("surface.z0", s.get("z0", 0.0)),
        damping=loader.nonnegative("surface.damping", s.get("damping", 0.0)),
        bilateral=loader.boolean("surface.bilateral", s.get("bilateral", False)),
        offset=offset,
        pad_thickness=loader.nonnegative("surface.pad_thickness", s.get("pad_thickness", 0.0)),
        pad_stiffness=loader.nonnegative("surface.pad_stiffness", s.get("pad_stiffness", 0.0)),
    )
    try:
        return Surface(**fields)
    except ParameterError as exc:  # the pad's pair: "pad_stiffness must be > 0 ..."
        raise ParameterError(f"surface.{exc}") from None


#: Which [inner_loop] keys each kind of Gaa(s) reads (the others are refused, not ignored).
INNER_KEYS = {"ideal": (), "first_order": ("bandwidth",),
              "second_order": ("bandwidth", "damping")}  # fmt: skip


def _inner_loop_1dof(il: dict) -> InnerLoop:
    """[inner_loop] of a 1-dof scenario (its defaults: :class:`InnerLoop`'s own)."""
    base = InnerLoop()
    kind = loader.string("inner_loop.kind", il.get("kind", base.kind), INNER_LOOP_KINDS)
    for key in ("bandwidth", "damping"):
        if key in il and key not in INNER_KEYS[kind]:
            users = [k for k, keys in INNER_KEYS.items() if key in keys]
            raise ParameterError(f"inner_loop.{key} does not apply to inner_loop.kind = "
                                 f"{kind!r}; it is read by kind {' and '.join(users)} only "
                                 f"(got {il[key]!r})")  # fmt: skip
    w = v.bounded("inner_loop.bandwidth",
                  loader.number("inner_loop.bandwidth", il.get("bandwidth", base.bandwidth)),
                  *BANDWIDTH_RANGE, "rad/s", "an acceleration loop of 0.16 Hz to 1.6 MHz")
    z = v.bounded("inner_loop.damping",
                  loader.number("inner_loop.damping", il.get("damping", base.damping)),
                  *DAMPING_RANGE, "", "a damping ratio, from nearly undamped to overdamped")
    acc = loader.number("inner_loop.acc_limit", il.get("acc_limit", base.acc_limit),
                        finite=False)  # fmt: skip
    if not acc > 0.0:
        raise ParameterError(f"inner_loop.acc_limit must be > 0 [m/s^2] (inf: no limit), "
                             f"got {acc!r}")  # fmt: skip
    return InnerLoop(kind=kind, bandwidth=w, damping=z, acc_limit=acc)


def _sensor_1dof(sd: dict, seed: int, fd_samples) -> ForceSensor:
    """[sensors] of a 1-dof scenario: the force sensor (exact by default), seeded by
    ``seed``; its range must exceed the largest force limit (``fd_samples`` [N], at the
    controller instants)."""
    noise = loader.nonnegative("sensors.force_noise", sd.get("force_noise", 0.0))
    res = loader.nonnegative("sensors.force_resolution", sd.get("force_resolution", 0.0))
    rng = loader.number("sensors.force_range", sd.get("force_range", float("inf")),
                        finite=False)  # fmt: skip
    if not rng > 0.0:
        raise ParameterError(f"sensors.force_range must be > 0 [N] (inf: none), got {rng!r}")
    check_sensor_range(rng, fd_samples, "sensors.force_range")
    return ForceSensor(noise=noise, resolution=res, range=rng, seed=seed)


def _build_1dof(d: dict, controller: str | None = None) -> OneDofRun:
    """The 1-dof run of a scenario: ``simulate_1dof``'s arguments from its sections."""
    spec = d.get("metrics", {})
    _check_metrics(spec)
    kind = spec.get("kind", "generic")
    if kind != "generic":
        raise ParameterError(f"metrics.kind = {kind!r} applies to the RCID and arm tasks (the "
                             "paper's cases: a hump, a force phase on the RCID task); plant "
                             "'1dof' has the generic metrics: kind = \"generic\" or "
                             "none")  # fmt: skip
    free, contact, force_loop = _gains_1dof(d)
    rates = Rates(**d.get("rates", {}))
    duration = loader.positive("duration", d.get("duration", 10.0))
    rates.plant_steps(duration, prefix="rates.")  # the step budget, MAX_PLANT_STEPS
    task = d.get("task", {})
    xd = _waypoints(task, "z", 0.0)
    fd = _waypoints(task, "fd", 100.0)
    # the references as the run samples them: a negative or too large fd refused now, with
    # simulate_1dof's own message ("fd must be >= 0, got -10.0 N at t=0 s")
    fd_samples = sample_references(xd, fd, controller_times(duration, rates))[3]
    seed = loader.integer("seed", d.get("seed", 0), minimum=0)
    sensor = _sensor_1dof(d.get("sensors", {}), seed, fd_samples)
    law = _law(d, force_loop, controller)
    # the sensor's noise, for a law that takes it (the adaptive law's thresholds)
    noise = {"force_noise": sensor.noise} if sensor.noise > 0.0 else {}
    ctrl = law.build(rates.controller_dt, free, contact, noise)
    return OneDofRun(
        controller=ctrl,
        surface=_surface_1dof(d.get("surface", {})),
        xd=xd,
        fd=fd,
        duration=duration,
        rates=rates,
        inner_loop=_inner_loop_1dof(d.get("inner_loop", {})),
        force_sensor=sensor,
        penetration_limit=loader.positive("penetration_limit",
                                          d.get("penetration_limit", 5e-3)),
    )  # fmt: skip


METRIC_KINDS = ("case1", "case2", "generic")  # no kind, or "generic": the generic metrics


def _check_metrics(spec: dict) -> None:
    if "kind" in spec:
        loader.string("metrics.kind", spec["kind"], METRIC_KINDS)
    if "force_phase" in spec:
        phase = loader.number_list("metrics.force_phase", spec["force_phase"])
        if len(phase) != 2 or not phase[0] < phase[1]:
            raise ParameterError(
                f"metrics.force_phase must be [t0, t1] in s with t0 < t1, got {phase!r}"
            )


#: The law options a scenario sets in its own sections, not in [law].
RUN_OPTIONS = ("KF", "alpha", "adaptation", "force", "force_axes", "switch")


def _law_options(section: dict, controller: str) -> tuple:
    """The [law] section: the controller's own options (its law's ``options``), as
    (name, value) pairs (lists as tuples); a key the law does not take is refused here,
    a value by the law when the run builds its controller. The options the other sections
    set (:data:`RUN_OPTIONS`: ``KF``, ``alpha`` from [gains], [adaptation] ...) are not
    [law]'s."""
    allowed = [o for o in laws.get(controller).options if o not in RUN_OPTIONS]
    for key in section:
        if key not in allowed:
            raise ParameterError(f"unknown key '{key}' in [law]: controller {controller} "
                                 f"takes no such option; allowed: "
                                 f"{', '.join(allowed) or 'none'}")  # fmt: skip
    return tuple((k, tuple(x) if isinstance(x, list) else x) for k, x in sorted(section.items()))


def _controller(name, law_file=None) -> str:
    if law_file is not None:  # a law of one's own: its file registers it
        laws.load_file(loader.string("law_file", law_file))
    if not isinstance(name, str):
        raise ParameterError(f"controller must be a law's name ({', '.join(laws.names())}), "
                             f"got {name!r}")  # fmt: skip
    laws.get(name)  # an unknown name is refused with the list of the registered ones
    return name


def simulate(run: RCIDRun | ArmRun | OneDofRun, rec_every: int = 1):
    """Simulate a built scenario on its plant: the run's own ``simulate``
    (:func:`forceimpedance.sim.runner.simulate`).

    Parameters
    ----------
    run : RCIDRun, ArmRun or OneDofRun
        What :meth:`Scenario.build` returned.
    rec_every : int
        Record every ``rec_every``-th inner-loop tick (the 1-dof plant: 1, every plant
        step).

    Returns
    -------
    SimulationResult
    """
    return runner.simulate(run, rec_every=rec_every)


def load(name_or_path: str | Path) -> Scenario:
    """A registered scenario by name, or a TOML file by path (keys and values checked).

    Parameters
    ----------
    name_or_path : str or Path
        A name of :func:`registry` (``"case1"``) or the path of a TOML file.

    Returns
    -------
    Scenario

    Raises
    ------
    ParameterError
        If the file does not exist or is not valid TOML, defines nothing (empty, only
        comments or empty sections: most likely the wrong file, and running the defaults
        would hide it), a key is unknown, or a value is rejected.
    """
    data, source = loader.read(name_or_path, "scenario")
    if not any(not isinstance(v, dict) or v for v in data.values()):
        raise ParameterError(
            f"{source} defines nothing (no key with a value): a scenario file sets at least "
            "one value (the rest takes its defaults); `fic scenarios --show case1` prints one "
            "to start from"
        )
    _check_keys(data, source)
    given = Path(str(name_or_path))
    if isinstance(data.get("law_file"), str) and given.is_file():
        # a relative law file is found beside the scenario file, whatever the current folder
        # (stored absolute: a sweep's workers read it from any folder)
        data["law_file"] = str((given.parent / Path(data["law_file"]).expanduser()).resolve())
    sc = Scenario(data, source)
    sc.build()
    _ = sc.name
    return sc

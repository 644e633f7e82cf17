"""The keys of the data files, in one table: scenario, compare suite and sweep spec.

Every table of a data file is a :class:`~forceimpedance.studies.schema_keys.Table` of
:class:`~forceimpedance.studies.schema_keys.Key` entries (name, type, unit, default,
meaning), the terms of :mod:`forceimpedance.studies.schema_keys` (importable from here too).
The readers take their allowed keys from here
(:mod:`forceimpedance.studies.scenario`, :mod:`forceimpedance.studies.compare`), and the file
format reference of the documentation is generated from it (:func:`markdown`), so the two
cannot drift. The sections that build a parameter object (``[rates]``, ``[surface]`` and the
RCID's device sections) are read off that object's dataclass: its fields are the keys, its
defaults the defaults, and its numpydoc ``Parameters`` section gives each key's type, unit (the
``[...]`` of the description) and meaning.
"""

from __future__ import annotations

import math

from forceimpedance.controllers.gains import (
    DEFAULT_ALPHA,
    PAPER_BD,
    PAPER_KD,
    PAPER_KE,
    PAPER_KF,
    PAPER_MD,
)
from forceimpedance.controllers.registry import BUILTIN
from forceimpedance.laws.adaptation import StiffnessAdaptation
from forceimpedance.plants.arm.params import ArmParams
from forceimpedance.plants.rcid.params import (
    AccelerationLoop,
    Actuators,
    Geometry,
    MassProperties,
    Observer,
    Sensors,
)
from forceimpedance.plants.rcid.surface import ProfiledSurface
from forceimpedance.robots.safety import SafetyConfig
from forceimpedance.sim.rates import MAX_ARM_PLANT_STEPS, MAX_PLANT_STEPS, Rates
from forceimpedance.studies.schema_keys import (  # noqa: F401 - importable from here as before
    Derived,
    Key,
    Required,
    Table,
    from_dataclass,
    parameter_docs,
)

# -- scenario ------------------------------------------------------------------------------
_SIX = "list of 6 float, or float"
_AXES = " (6 axes: x, y, z, then the rotations about them; a number applies to all)"
SCENARIO_TOP = Table(
    "top level",
    "Keys outside any section.",
    (
        Key("name", "string", "-", Derived("the file's name without .toml"),
            "Names the run's output files: 1-100 letters, digits, '.', '_' or '-'."),
        Key("description", "string", "-", "", "One line shown by `fic scenarios`."),
        Key("plant", "string", "-", "rcid",
            "The simulated plant: `rcid`, `arm` (alias `mujoco`: the Kinova Jaco in "
            "MuJoCo, optional extra `mujoco`), or `1dof` (one axis through its inner "
            "acceleration loop, `forceimpedance.simulate_1dof`: the sections marked "
            "plant = \"1dof\")."),
        Key("duration", "float", "s", 10.0, "Simulated time."),
        Key("seed", "integer", "-", 0, "Seed of the sensor noise, >= 0."),
        Key("penetration_limit", "float", "m", 5e-3,
            "Penetration beyond which the run stops as diverged, > 0."),
        Key("law_file", "string", "-", Derived("none"),
            "A Python file that registers a law of your own (`forceimpedance.laws.register`),"
            " loaded before `controller` is read; a relative path is found beside the "
            "scenario file (with `--set`, from the current folder)."),
        Key("loop", "string", "-", "plant",
            "The arm's loop (plant `arm`): `plant`, the arm plant's own "
            "(`forceimpedance.sim.arm`); `compiled`, the same loop compiled (the torque "
            "interface only: one numba kernel calling MuJoCo's C functions, within 1e-10 of "
            "each signal's range of `plant`'s, about 12x faster; docs/arm.md); or `robot`, "
            "through the robot backend protocol with its safety layer "
            "(`forceimpedance.robots`, section [safety]): the MuJoCo arm run as a robot is "
            "run."),
        Key("controller", "string", "-", "force_impedance",
            "The controller's law: " + ", ".join(f"`{k}`" for k in BUILTIN)
            + ", or a law of your own (registered, `forceimpedance.laws.register`)."),
    ),
)  # fmt: skip
SCENARIO_GAINS = Table(
    "[gains]",
    "The controller's gains (paper values by default)" + _AXES + ". Plant `1dof`: one "
    "axis, a number (or a list of one), default the translational axis's value (Md 200 kg, "
    "Bd 1.2e4 N s/m, Kd 1.8e5 N/m, KF 40 1/s, alpha 0.25).",
    (
        Key("Md", _SIX, "kg; kg m^2", list(PAPER_MD), "Desired inertia of eq. 2, > 0."),
        Key("Bd", _SIX, "N s/m; N m s/rad", list(PAPER_BD), "Desired damping, > 0."),
        Key("Kd", _SIX, "N/m; N m/rad", list(PAPER_KD), "Desired stiffness, > 0."),
        Key("Mx", _SIX, "kg; kg m^2", Derived("the value of Md"),
            "Free-space inertia (eq. 6)."),
        Key("Bx", _SIX, "N s/m; N m s/rad", Derived("the value of Bd"), "Free-space damping."),
        Key("Kx", _SIX, "N/m; N m/rad", Derived("the value of Kd"), "Free-space stiffness."),
        Key("Mf", _SIX, "kg; kg m^2", Derived("the value of Md"),
            "Contact inertia (eq. 5)."),
        Key("Bf", _SIX, "N s/m; N m s/rad", Derived("the value of Bd"), "Contact damping."),
        Key("Kf", _SIX, "N/m; N m/rad", Derived("the value of Kd"), "Contact stiffness."),
        Key("KF", _SIX, "1/s", PAPER_KF, "Force-loop integral gain (eq. 8), > 0."),
        Key("alpha", _SIX, "-", DEFAULT_ALPHA,
            "Pulling limit factor: the pulling force is limited to -alpha fd, >= 0."),
    ),
)  # fmt: skip
_PROFILE = "a list of numbers, or one number (a one-waypoint list)"
SCENARIO_TASK = Table(
    "[task]",
    "The references, as waypoint profiles (`forceimpedance.Waypoints`): the value is held "
    "before the first time and after the last, and moves between waypoints along quintic "
    "blends that reach the listed rates (default: rest). x runs along the surface, z along "
    "its inward normal (a pushing force is positive).",
    (
        Key("x_times", _PROFILE, "s", [0.0], "Waypoint times of the tangential reference."),
        Key("x", _PROFILE, "m", [0.0], "Tangential tool-tip reference at those times."),
        Key("x_rates", _PROFILE, "m/s", Derived("rest at every waypoint"),
            "Its rates at the waypoints."),
        Key("z_times", _PROFILE, "s", [0.0], "Waypoint times of the normal reference."),
        Key("z", _PROFILE, "m", [0.0], "Normal tool-tip reference (into the surface: +)."),
        Key("z_rates", _PROFILE, "m/s", Derived("rest at every waypoint"),
            "Its rates at the waypoints."),
        Key("fd_times", _PROFILE, "s", [0.0], "Waypoint times of the force limit."),
        Key("fd", _PROFILE, "N", [100.0],
            "Normal force limit (the baselines: the desired force), >= 0."),
        Key("fd_rates", _PROFILE, "N/s", Derived("rest at every waypoint"),
            "Its rates at the waypoints."),
        Key("z_tip_home", "float", "m", Derived("the z reference at t = 0"),
            "Height of the tip with the RCID at home (the robot carries the base there)."),
        Key("fd_tangential", "float", "N", 100.0, "Force limit of the tangential axes, >= 0."),
        Key("fd_torque", "float", "N m", 5.0, "Torque limit of the rotational axes, >= 0."),
    ),
)  # fmt: skip
SCENARIO_METRICS = Table(
    "[metrics]",
    "Which metrics `fic run`, `fic reproduce` and `fic sweep` compute.",
    (
        Key("kind", "string", "-", Derived("the generic metrics"),
            "`case1` or `case2`: the metrics of the paper's case (and its acceptance "
            "checks); `generic`: impact peak, largest force and tracking error (for a "
            "shortened or modified run: `--set metrics.kind=generic`)."),
        Key("force_phase", "list of 2 float", "s", Derived("none"),
            "[t0, t1], t0 < t1: the force-controlled phase of the RMS force error."),
    ),
)  # fmt: skip
DEVICE_SECTIONS = {
    "geometry": Geometry,
    "mass": MassProperties,
    "actuators": Actuators,
    "sensors": Sensors,
    "inner_loop": AccelerationLoop,
    "observer": Observer,
}
_SECTION_DOCS = {
    "rates": "The three nested periods of the run (each a whole multiple of the one below). "
    f"The step budget: a run may take at most {MAX_PLANT_STEPS:.0e} plant steps (duration / "
    f"plant_dt), on the arm {MAX_ARM_PLANT_STEPS:.0e}, about two minutes of simulation; "
    "beyond it, or shorter than one controller period, it is refused.",
    "surface": "The elastic contact surface and its profile, in the task frame.",
    "geometry": "The RCID's Gough-Stewart geometry.",
    "mass": "The RCID's masses and inertias.",
    "actuators": "The voice-coil leg actuators.",
    "sensors": "Noise (standard deviation) and resolution of the RCID's transducers.",
    "inner_loop": "The 1 kHz model-based acceleration loop.",
    "observer": "The velocity observer.",
    "arm": "The Kinova Jaco arm in MuJoCo (plant `arm`): interface, tool, sensor, servo.",
    "safety": "The safety layer between the law and the robot (`loop = \"robot\"` only; "
    "`forceimpedance.robots.safety.SafetyConfig`, `docs/on-your-robot.md`).",
    "adaptation": "The stiffness-adaptive force loop (`controller = "
    '"force_impedance_adaptive"` only; `forceimpedance.laws.adaptation.'
    "StiffnessAdaptation`, `docs/controllers.md`): the estimate, the schedule, the "
    "feed-forwards and the lead.",
}
SCENARIO_SECTIONS: dict[str, Table] = {
    "rates": from_dataclass(Rates, "[rates]", _SECTION_DOCS["rates"]),
    "gains": SCENARIO_GAINS,
    "surface": from_dataclass(ProfiledSurface, "[surface]", _SECTION_DOCS["surface"]),
    "task": SCENARIO_TASK,
    "metrics": SCENARIO_METRICS,
    **{k: from_dataclass(c, f"[{k}]", _SECTION_DOCS[k]) for k, c in DEVICE_SECTIONS.items()},
    "arm": from_dataclass(ArmParams, "[arm]", _SECTION_DOCS["arm"]),
    "safety": from_dataclass(SafetyConfig, "[safety]", _SECTION_DOCS["safety"]),
    "adaptation": from_dataclass(StiffnessAdaptation, "[adaptation]",
                                 _SECTION_DOCS["adaptation"]),  # fmt: skip
    # the law's own options: open (any key), checked by the law (its Law.options)
    "law": Table("[law]", "The controller's own options, for a law that takes more than "
                 "the gains and the force limit (its `Law.options`, e.g. `f_max` of the "
                 "example `plot_07_own_law`); the law refuses a key it does not take.", ()),
}

# -- scenario, plant = "1dof" ---------------------------------------------------------------
_ONE = 'plant = "1dof"'
SCENARIO_SURFACE_1DOF = Table(
    f"[surface], {_ONE}",
    "The elastic surface of the 1-dof plant (`forceimpedance.ElasticSurface`): a spring, "
    "optionally with a damper and a softer pad over it, acting while the tool is beyond "
    "`z0` (the axis points into the surface, as the RCID's z); the same names as the "
    "RCID's [surface] for the same quantities.",
    (
        Key("stiffness", "float", "N/m", PAPER_KE, "Surface stiffness Ke, in [1, 1e12]."),
        Key("damping", "float", "N s/m", 0.0,
            "Surface damping Ce, >= 0: fe = Ke p + Ce p' while penetrated (p > 0), never "
            "pulling (unless bilateral)."),
        Key("z0", "float", "m", 0.0,
            "Where the surface is along the axis (the result's `xe`): contact for a "
            "position beyond it."),
        Key("bilateral", "boolean", "-", False,
            "The surface bonds to the tool at first contact (pulls as well as pushes)."),
        Key("pad_thickness", "float", "m", 0.0,
            "A pad over the part, >= 0 (0: none): the force is `pad_stiffness` p while the "
            "penetration p is below it, then `pad_stiffness pad_thickness + stiffness (p - "
            "pad_thickness)`."),
        Key("pad_stiffness", "float", "N/m", 0.0,
            "The pad's stiffness: > 0 with a pad, 0 without one."),
        Key("offset_times", _PROFILE, "s", Derived("[0.0] (with `offset`)"),
            "Waypoint times of the surface's motion along the axis (its profile); given "
            "without `offset`, refused."),
        Key("offset", _PROFILE, "m", Derived("no offset"),
            "The surface's displacement from `z0` at those times (a hump passing under the "
            "tool appears as a bump in time, an edge as a step away; - : toward the tool)."),
        Key("offset_rates", _PROFILE, "m/s", Derived("rest at every waypoint"),
            "Its rates at the waypoints."),
    ),
)  # fmt: skip
SCENARIO_TASK_1DOF = Table(
    f"[task], {_ONE}",
    "The references of the one axis, as waypoint profiles (as the RCID's [task]: held "
    "before the first time and after the last, quintic blends between, at the listed "
    "rates). The axis is the surface's normal, so its reference is `z` (the result's `xd`); "
    "a tangential reference (`x`) or a tangential or torque limit has no axis here.",
    (
        Key("z_times", _PROFILE, "s", [0.0], "Waypoint times of the reference."),
        Key("z", _PROFILE, "m", [0.0],
            "Tool reference along the axis (into the surface: +); the tool starts at its "
            "value at t = 0, at rest."),
        Key("z_rates", _PROFILE, "m/s", Derived("rest at every waypoint"),
            "Its rates at the waypoints."),
        Key("fd_times", _PROFILE, "s", [0.0], "Waypoint times of the force limit."),
        Key("fd", _PROFILE, "N", [100.0],
            "Force limit (the baselines: the desired force), >= 0."),
        Key("fd_rates", _PROFILE, "N/s", Derived("rest at every waypoint"),
            "Its rates at the waypoints."),
    ),
)  # fmt: skip
SCENARIO_INNER_1DOF = Table(
    f"[inner_loop], {_ONE}",
    "The closed inner acceleration loop Gaa(s) (`forceimpedance.InnerLoop`), sampled and "
    "held every `rates.inner_dt`. It makes the plant an acceleration-tracking one: the "
    "tool's acceleration follows the controller's acceleration reference through Gaa, so "
    "the 1-dof model has no mass of its own (the tool's mass, and how well the robot's "
    "torque loop moves it, are in the choice of Gaa and its bandwidth: docs/sizing.md). "
    "The default is the library's (`simulate_1dof`'s: second order at 400 rad/s); `fic "
    "demo`'s scenario `demo1dof` sets `ideal`.",
    (
        Key("kind", "string", "-", "second_order",
            "`second_order` (w^2 / (s^2 + 2 z w s + w^2)), `first_order` (w / (s + w)) or "
            "`ideal` (Gaa = 1)."),
        Key("bandwidth", "float", "rad/s", 400.0,
            "w of the first- and second-order models, in [1, 1e7] (refused for `ideal`)."),
        Key("damping", "float", "-", 2.0**-0.5,
            "Damping ratio z of the second-order model, in [1e-3, 100] (refused for the "
            "others)."),
        Key("acc_limit", "float", "m/s^2", float("inf"),
            "What the actuators deliver, > 0 (inf: no limit): the acceleration reference is "
            "clipped to +-acc_limit and the controller told."),
    ),
)  # fmt: skip
SCENARIO_SENSORS_1DOF = Table(
    f"[sensors], {_ONE}",
    "The force sensor (`forceimpedance.ForceSensor`): clip(q(fe + noise n_k), -range, "
    "range), one reading per controller sample, the noise seeded by the top-level `seed`; "
    "the RCID's [sensors] names. Exact by default (the library's). The 1-dof sensor has no "
    "delay and no filter: the controller reads the force at its sampling instant.",
    (
        Key("force_noise", "float", "N", 0.0,
            "Standard deviation of the white noise, >= 0."),
        Key("force_resolution", "float", "N", 0.0, "Quantisation step, >= 0 (0: none)."),
        Key("force_range", "float", "N", float("inf"),
            "Measuring range, > 0 (inf: none), above the largest finite fd."),
    ),
)  # fmt: skip
#: The sections of a scenario on the 1-dof plant: [rates], [gains], [metrics],
#: [adaptation] and [law] as for the other plants, its own [surface], [task],
#: [inner_loop] and [sensors].
SCENARIO_SECTIONS_1DOF: dict[str, Table] = {
    "rates": SCENARIO_SECTIONS["rates"],
    "gains": SCENARIO_GAINS,
    "surface": SCENARIO_SURFACE_1DOF,
    "task": SCENARIO_TASK_1DOF,
    "metrics": SCENARIO_METRICS,
    "inner_loop": SCENARIO_INNER_1DOF,
    "sensors": SCENARIO_SENSORS_1DOF,
    "adaptation": SCENARIO_SECTIONS["adaptation"],
    "law": SCENARIO_SECTIONS["law"],
}


def scenario_sections(plant: object) -> dict[str, Table]:
    """The sections a scenario on ``plant`` takes.

    Parameters
    ----------
    plant : object
        The scenario's ``plant`` value (absent: ``"rcid"``).

    Returns
    -------
    dict of str to Table
        :data:`SCENARIO_SECTIONS_1DOF` for ``"1dof"``, :data:`SCENARIO_SECTIONS` (the RCID's
        and the arm's) otherwise.
    """
    return SCENARIO_SECTIONS_1DOF if plant == "1dof" else SCENARIO_SECTIONS


# -- compare suite -------------------------------------------------------------------------
_WINDOW = "list of 2 float"
SUITE_TOP = Table(
    "top level",
    "Keys outside any case.",
    (
        Key("name", "string", "-", Derived("none"), "The suite's name (for the report)."),
        Key("description", "string", "-", Derived("none"), "One line for the report."),
        Key("defaults", "table", "-", {}, "Values of the 1-dof case keys for every 1-dof case "
            "that does not set them (any key of a 1-dof [[case]] but name, description, plant "
            "and quick)."),
        Key("case", "array of tables", "-", Required(), "The cases, `[[case]]`, at least one."),
    ),
)  # fmt: skip
SUITE_CASE = Table(
    "[[case]], every plant",
    "Keys of every case.",
    (
        Key("name", "string", "-", Required(),
            "Unique in the suite; names the case's files (letters, digits, '.', '_', '-')."),
        Key("description", "string", "-", "", "One line for the report."),
        Key("plant", "string", "-", "1dof",
            "`1dof`, `rcid`, or `arm` (a scenario on the MuJoCo arm)."),
        Key("quick", "boolean", "-", False, "Part of the quick subset (`fic compare --quick`)."),
        Key("steady", _WINDOW, "s", Derived("no steady window"),
            "[t0, t1]: the window of the steady-force and chatter metrics."),
        Key("free", _WINDOW, "s", Derived("no free-space window"),
            "[t0, t1]: the window of the free-space tracking error."),
    ),
)  # fmt: skip
_IN_DEFAULTS = "here or in [defaults]"
SUITE_CASE_1DOF = Table(
    "[[case]], plant = \"1dof\"",
    "The 1-dof plant with an ideal inner loop, the paper's gains, a 500 Hz controller and a "
    "force sensor with white noise. The reference starts at `start`, approaches from 0.2 s "
    "at `approach_speed` to `depth`, holds, and withdraws to `start` at `retract_speed` "
    "from `retract_at`. The metrics read the force limit at each sample (a profile too).",
    (
        Key("stiffness", "float", "N/m", Required(_IN_DEFAULTS), "Surface stiffness Ke, > 0."),
        Key("surface_position", "float", "m", Required(_IN_DEFAULTS),
            "Where the surface is (contact for x beyond it)."),
        Key("start", "float", "m", Required(_IN_DEFAULTS),
            "Start of the reference, < depth."),
        Key("approach_speed", "float", "m/s", Required(_IN_DEFAULTS),
            "Speed of the approach, > 0."),
        Key("depth", "float", "m", Required(_IN_DEFAULTS), "Where the reference holds."),
        Key("fd", "float or list of float", "N", Required(_IN_DEFAULTS),
            "Force limit (the baselines: desired force), >= 0: a number (constant), or a "
            "list of its values at `fd_times` (a profile: limit steps and ramps)."),
        Key("fd_times", "list of float", "s", Derived("none: fd is a number"),
            "Waypoint times of the force limit when `fd` is a list, one per value, strictly "
            "increasing; held before the first and after the last, quintic blends between "
            "(as the RCID task's `fd_times`)."),
        Key("fd_rates", "list of float", "N/s", Derived("rest at every waypoint"),
            "The limit's rates at its waypoints (first and last 0; a constant-rate ramp: its "
            "rate at the inner waypoints)."),
        Key("noise", "float", "N", Required(_IN_DEFAULTS),
            "Standard deviation of the force sensor noise, >= 0."),
        Key("seed", "integer", "-", 1, "Seed of the force sensor's noise, >= 0."),
        Key("retract_at", "float", "s", Required(_IN_DEFAULTS),
            "When the withdrawal starts (after the approach)."),
        Key("retract_speed", "float", "m/s", 0.01, "Speed of the withdrawal, > 0."),
        Key("duration", "float", "s", Required(_IN_DEFAULTS), "Simulated time."),
        Key("offset_times", "list of float", "s", [], "Waypoint times of the surface offset."),
        Key("offset", "list of float", "m", Derived("no offset"),
            "The surface position's displacement at those times (a moving surface, an edge)."),
        Key("bilateral", "boolean", "-", False,
            "The surface bonds to the tool at first contact (pulls as well as pushes)."),
        Key("surface_damping", "float", "N s/m", 0.0,
            "Surface damping Ce, >= 0: a viscoelastic (Kelvin-Voigt) surface, fe = Ke p + "
            "Ce p' while penetrated, never pulling."),
        Key("pad_thickness", "float", "m", 0.0,
            "A pad over the part (a soft layer on steel), >= 0 (0: none): the force is "
            "`pad_stiffness` p while the penetration p is below it, then "
            "`pad_stiffness pad_thickness + stiffness (p - pad_thickness)` (bilinear, "
            "continuous)."),
        Key("pad_stiffness", "float", "N/m", 0.0,
            "The pad's stiffness (`stiffness` is the part's beneath it): > 0 with a pad, 0 "
            "without one."),
    ),
)  # fmt: skip
SUITE_CASE_RCID = Table(
    "[[case]], plant = \"rcid\" or \"arm\", or \"1dof\" with a scenario",
    "A scenario on the full RCID simulator, on the MuJoCo arm, or on the 1-dof plant (a "
    "1-dof case that names a scenario takes these keys instead of the 1-dof ones below; "
    "the scenario's plant must be the case's).",
    (
        Key("scenario", "string", "-", Required(), "A registered scenario or a scenario file."),
        Key("set", "list of string", "-", [],
            "Overrides `section.key=value`, as `fic run --set`."),
    ),
)  # fmt: skip

# -- sweep spec ----------------------------------------------------------------------------
SWEEP_DISTRIBUTIONS = {
    "uniform": "uniform on [low, high]",
    "log_uniform": "log-uniform on [low, high], both > 0",
    "integers": "integers low..high, both included",
}
SWEEP_SPEC = Table(
    "top level",
    "A parameter sweep of `fic sweep` over one scenario.",
    (
        Key("scenario", "string", "-", Required(), "A registered scenario or a scenario file."),
        Key("mode", "string", "-", "grid", "`grid` (every combination of the listed values) "
            "or `monte_carlo` (seeded random draws)."),
        Key("samples", "integer", "-", Required("monte_carlo"),
            "Number of draws (`monte_carlo`), >= 1."),
        Key("seed", "integer", "-", 0, "Seed of the draws (`monte_carlo`), >= 0."),
        Key("parameters", "table", "-", Required(),
            "Dotted scenario keys (`\"surface.stiffness\"`, `\"seed\"`) to a non-empty list of "
            "values (`grid`) or to one distribution `{kind = [low, high]}` (`monte_carlo`): "
            + "; ".join(f"`{k}`: {v}" for k, v in SWEEP_DISTRIBUTIONS.items()) + "."),
    ),
)  # fmt: skip

# -- controller parameter file ------------------------------------------------------------
_AXES = "float or list of 1..6 float"
CONTROLLER_TOP = Table(
    "top level",
    "The controller and its period.",
    (
        Key("controller", "string", "-", "force_impedance",
            "`force_impedance` or `impedance` (the conventional impedance, eq. 2: reads "
            "only [admittance])."),
        Key("period", "float", "s", 2e-3, "Sample period of the controller, > 0."),
    ),
)  # fmt: skip
CONTROLLER_FREE = Table(
    "[admittance]",
    "Free-space dynamics Mx, Bx, Kx (eq. 6; the conventional controller's Md, Bd, Kd), per "
    "axis, under the names of ros2_control's admittance_controller (`admittance.mass`, "
    "`admittance.damping_ratio`, `admittance.stiffness`). Give `damping_ratio` or `damping`.",
    (
        Key("mass", _AXES, "kg", Required(), "Mx (kg m^2 on rotational axes), > 0."),
        Key("stiffness", _AXES, "N/m", Required(),
            "Kx (N m/rad on rotational axes), >= 0; 0: no stiffness (an admittance axis, "
            "which has no force limit: KF = 0 there)."),
        Key("damping_ratio", _AXES, "-", Derived("from damping"),
            "zeta: Bx = 2 zeta sqrt(Mx Kx) (as ros2_control; no damping where Kx = 0, give "
            "`damping` there)."),
        Key("damping", _AXES, "N s/m", Derived("from damping_ratio"),
            "Bx (N m s/rad on rotational axes), > 0."),
    ),
)  # fmt: skip
CONTROLLER_CONTACT = Table(
    "[contact]",
    "Contact dynamics Mf, Bf, Kf (eq. 5), the same keys as [admittance]; not read by "
    "`impedance`.",
    (
        Key("mass", _AXES, "kg", Derived("[admittance] mass"), "Mf, > 0."),
        Key("stiffness", _AXES, "N/m", Derived("[admittance] stiffness"), "Kf, >= 0."),
        Key("damping_ratio", _AXES, "-", Derived("[admittance] damping"),
            "Bf = 2 zeta sqrt(Mf Kf)."),
        Key("damping", _AXES, "N s/m", Derived("[admittance] damping"), "Bf, > 0."),
    ),
)  # fmt: skip
CONTROLLER_FORCE_LIMIT = Table(
    "[force_limit]",
    "The limited-integrator force loop (eq. 8) of `force_impedance`; no ros2_control "
    "counterpart.",
    (
        Key("KF", _AXES, "1/s", PAPER_KF,
            "Force-loop gain, >= 0 per axis (0: no force limit on that axis), > 0 on one."),
        Key("alpha", _AXES, "-", DEFAULT_ALPHA, "Pull limit factor: the pull limit is "
            "-alpha fd, >= 0."),
    ),
)  # fmt: skip

FORMATS: dict[str, tuple[str, list[Table]]] = {
    "scenario": (
        "A run on the RCID, the MuJoCo arm or the 1-dof plant (`fic run`, `fic scenarios "
        "--show case1`, `fic scenarios --show demo1dof`). Sections are optional; "
        "every key is checked and an unknown one is an error naming the allowed keys, as is a "
        "value not of the key's type (`KF = \"40\"` or `KF = true` where a number is "
        "expected). A file that defines nothing (empty, or only comments) is refused. "
        "`fic run NAME --set section.key=value` overrides any key.",
        [SCENARIO_TOP, *SCENARIO_SECTIONS.values(), SCENARIO_SURFACE_1DOF, SCENARIO_TASK_1DOF,
         SCENARIO_INNER_1DOF, SCENARIO_SENSORS_1DOF],
    ),
    "suite": (
        "The contact benchmark suite of `fic compare` (shipped: `contact`): every case runs "
        "with every controller.",
        [SUITE_TOP, SUITE_CASE, SUITE_CASE_1DOF, SUITE_CASE_RCID],
    ),
    "sweep spec": (
        "`fic sweep SPEC --out DIR`: one row of `results.csv` per point (example: "
        "`examples/sweep_case2.toml`).",
        [SWEEP_SPEC],
    ),
    "controller file": (
        "A controller for your own loop "
        "(`forceimpedance.studies.controller_file.load_controller`); the free-space keys "
        "use the names of ros2_control's admittance_controller (docs/controllers.md).",
        [CONTROLLER_TOP, CONTROLLER_FREE, CONTROLLER_CONTACT, CONTROLLER_FORCE_LIMIT],
    ),
}


def _default_text(value: object) -> str:
    if isinstance(value, (Required, Derived)):
        return repr(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    if isinstance(value, str):
        return f'"{value}"' if value else '""'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_default_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{}"
    return repr(value)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown(title: str = "File formats") -> str:
    """The file format reference: one table of keys per table of every data file.

    Parameters
    ----------
    title : str
        The page's title.

    Returns
    -------
    str
        Markdown (MyST) text: per format a heading, and per table its keys with type,
        unit, default and meaning.
    """
    lines = [
        f"# {title}",
        "",
        "Generated from `forceimpedance.studies.schema`, the tables the readers check every "
        "key against; do not edit by hand. Units are SI; `-` marks a dimensionless value "
        "or one that is not a quantity. Six-axis values list x, y, z and then the "
        "rotations (units after the `;`).",
        "",
    ]
    for fmt, (doc, tables) in FORMATS.items():
        lines += [f"## {fmt[0].upper() + fmt[1:]}", "", doc, ""]
        for table in tables:
            lines += [f"### {fmt}: {table.name}", "", table.doc, ""]
            if not table.keys:  # an open table: its keys are its reader's (a law's options)
                continue
            lines.append("| key | type | unit | default | meaning |")
            lines.append("| --- | --- | --- | --- | --- |")
            for k in table.keys:
                cells = (f"`{k.name}`", k.type, k.unit, _default_text(k.default), k.doc)
                lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
            lines.append("")
    return "\n".join(lines)

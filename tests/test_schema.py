"""The table of keys (studies/schema.py) is what the readers accept and what they default to.

The file format reference of the documentation is generated from the schema, so these
tests are what keeps the reference true: (1) the set of keys each reader accepts, read off
the reader's own error for an unknown key (not off the schema's constants), equals the
schema's table; (2) leaving out a key builds the same run as giving the default the schema
documents; (3) every key has a type, a unit and a meaning, and the generated page lists it.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from forceimpedance import laws
from forceimpedance.controllers.base import Controller
from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import rows
from forceimpedance.studies import compare, schema, sweep_spec
from forceimpedance.studies.scenario import RUN_OPTIONS, Scenario, load

ALLOWED = re.compile(r"allowed(?: in \[\w+\]| top-level keys)?: (.*)$")


def accepted(func, *args) -> set[str]:
    """The allowed names listed by the error the reader raises for an unknown key."""
    with pytest.raises(ParameterError) as info:
        func(*args)
    m = ALLOWED.search(str(info.value))
    assert m, f"no list of allowed keys in: {info.value}"
    return set(m.group(1).split(", "))


def write(tmp_path, text: str):
    path = tmp_path / "x.toml"
    path.write_text(text)
    return path


def test_scenario_keys_are_the_schema(tmp_path):
    top = accepted(load, write(tmp_path, "colour = 1\n"))
    assert top == schema.SCENARIO_TOP.names()
    sections = accepted(load, write(tmp_path, "[colour]\na = 1\n"))
    assert sections == set(schema.SCENARIO_SECTIONS)
    for name, table in schema.SCENARIO_SECTIONS.items():
        # [law] is open: the controller's law checks it against its own options
        own = [o for o in laws.get("force_impedance").options if o not in RUN_OPTIONS]
        keys = (set(own) or {"none"}) if name == "law" else table.names()
        got = accepted(load, write(tmp_path, f"[{name}]\ncolour = 1\n"))
        assert got == keys, name
        # the --set path checks against the same set
        got = accepted(load("case1").with_overrides, [f"{name}.colour=1"])
        assert got == keys, name


def test_suite_keys_are_the_schema(tmp_path):
    ok_case = '[[case]]\nname = "a"\nplant = "rcid"\nscenario = "case1"\n'
    assert accepted(compare.load_suite, write(tmp_path, "colour = 1\n" + ok_case)) == (
        schema.SUITE_TOP.names()
    )
    one_dof = schema.SUITE_CASE.names() | schema.SUITE_CASE_1DOF.names()
    rcid = schema.SUITE_CASE.names() | schema.SUITE_CASE_RCID.names()
    got = accepted(compare.load_suite, write(tmp_path, '[[case]]\nname = "a"\ncolour = 1\n'))
    assert got == one_dof
    text = '[[case]]\nname = "a"\nplant = "rcid"\ncolour = 1\n'
    assert accepted(compare.load_suite, write(tmp_path, text)) == rcid
    # [defaults] takes the 1-dof case keys except the ones that describe a case itself
    got = accepted(compare.load_suite, write(tmp_path, "[defaults]\ncolour = 1\n" + ok_case))
    assert got == schema.SUITE_CASE_1DOF.names() | {"steady", "free"}


def test_suite_case_defaults(tmp_path):
    # the numbers a 1-dof case requires (checked when the suite is loaded) from [defaults]
    required = [k.name for k in schema.SUITE_CASE_1DOF.keys
                if isinstance(k.default, schema.Required)]  # fmt: skip
    assert sorted(required) == sorted(compare.NUMBERS_1DOF)
    numbers = "".join(f"{k} = 1.0\n" for k in required)
    (case,) = compare.load_suite(write(tmp_path, f'[defaults]\n{numbers}[[case]]\nname = "a"\n'))
    for key, got in (("plant", case.plant), ("quick", case.quick),
                     ("description", case.description)):  # fmt: skip
        assert got == schema.SUITE_CASE.key(key).default, key


def test_sweep_spec_keys_are_the_schema(tmp_path):
    got = accepted(sweep_spec.load_spec, write(tmp_path, 'scenario = "case2"\ncolour = 1\n'))
    assert got == schema.SWEEP_SPEC.names()
    text = 'scenario = "case2"\nmode = "monte_carlo"\nsamples = 2\n'
    text += '[parameters]\n"seed" = {x = [0, 1]}\n'
    with pytest.raises(ParameterError) as info:
        sweep_spec.load_spec(write(tmp_path, text))
    found = set(re.findall(r"(\w+) = \[low, high\]", str(info.value)))
    assert found == set(schema.SWEEP_DISTRIBUTIONS)


def canon(obj):
    """A built run as plain nested data (arrays as lists), comparable with ==."""
    if isinstance(obj, Controller):  # a 1-dof run holds its controller, built at rest
        return {"law": obj.law.name, "period": obj.period, "params": rows(obj.params).tolist(),
                "free": canon(obj.free), "contact": canon(obj.contact)}  # fmt: skip
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: canon(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (list, tuple)):
        return [canon(x) for x in obj]
    return obj


def constant_defaults():
    tables = {"": schema.SCENARIO_TOP, **schema.SCENARIO_SECTIONS}
    for section, table in tables.items():
        for key in table.keys:
            if not isinstance(key.default, (schema.Required, schema.Derived)):
                yield section, key


@pytest.mark.parametrize(
    ("section", "key"), list(constant_defaults()), ids=lambda x: getattr(x, "name", x)
)
def test_scenario_default_is_what_the_reader_uses(section, key):
    # the [arm] section belongs to the arm plant, [safety] to its robot loop, [adaptation] to
    # the adaptive controller;
    # every other one to the RCID (the default) and the paper's controller
    top = {"plant": "arm"} if section == "arm" or key.name == "loop" else {}
    if section == "safety":  # the arm through the robot protocol
        top = {"plant": "arm", "loop": "robot"}
    if section == "adaptation":
        top = {"controller": "force_impedance_adaptive"}
    base = canon(Scenario(top, "defaults").build())
    data = {key.name: key.default} if not section else {section: {key.name: key.default}}
    assert canon(Scenario({**top, **data}, "given").build()) == base
    if section == "" and key.name == "description":
        return  # not part of the run
    # and the comparison can fail: a different value builds a different run
    other = _other(key.default)
    data = {key.name: other} if not section else {section: {key.name: other}}
    data = {**top, **data}
    try:
        changed = canon(Scenario(data, "changed").build())
    except ParameterError:
        return  # the other value is out of range: the key is read all the same
    assert changed != base


def _other(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return value * 1.5 + 1e-3 if np.isfinite(value) else 1.0
    if isinstance(value, str):
        return "impedance" if value == "force_impedance" else value + "_x"
    if isinstance(value, (list, tuple)):
        return [_other(x) for x in value]
    raise AssertionError(f"no other value for {value!r}")


def test_1dof_scenario_keys_are_the_schema(tmp_path):
    """A scenario on the 1-dof plant takes the sections of SCENARIO_SECTIONS_1DOF and their
    keys, from a file and through --set; the RCID's own sections are refused by name."""
    one = 'plant = "1dof"\n'
    sections = accepted(load, write(tmp_path, one + "[colour]\na = 1\n"))
    assert sections == set(schema.SCENARIO_SECTIONS_1DOF)
    own = [o for o in laws.get("force_impedance").options if o not in RUN_OPTIONS]
    for name, table in schema.SCENARIO_SECTIONS_1DOF.items():
        keys = (set(own) or {"none"}) if name == "law" else table.names()
        assert accepted(load, write(tmp_path, one + f"[{name}]\ncolour = 1\n")) == keys, name
        assert accepted(load("demo1dof").with_overrides, [f"{name}.colour=1"]) == keys, name
    for name in ("geometry", "observer", "arm", "safety"):
        with pytest.raises(ParameterError, match=rf"section \[{name}\] does not apply to "
                           "plant '1dof'"):  # fmt: skip
            load(write(tmp_path, one + f"[{name}]\na = 1\n"))


def constant_defaults_1dof():
    tables = {"": schema.SCENARIO_TOP, **schema.SCENARIO_SECTIONS_1DOF}
    for section, table in tables.items():
        for key in table.keys:
            if key.name == "loop" or section == "adaptation":  # the arm's; the adaptive law's
                continue
            if not isinstance(key.default, (schema.Required, schema.Derived)):
                yield section, key


def _default_1dof(section, key):
    """The default a 1-dof scenario documents: [gains] one axis, the translational value."""
    if section == "gains" and isinstance(key.default, list):
        return key.default[0]
    return key.default


@pytest.mark.parametrize(
    ("section", "key"), list(constant_defaults_1dof()), ids=lambda x: getattr(x, "name", x)
)
def test_1dof_scenario_default_is_what_the_reader_uses(section, key):
    # as for the RCID: leaving a key out builds the run that giving its default builds, and
    # another value another run (or is refused); the inner loop's bandwidth and damping are
    # read by the second-order kind, the scenario default
    top = {"plant": "1dof"}
    base = canon(Scenario(top, "defaults").build())
    default = _default_1dof(section, key)
    if section == "" and key.name == "plant":
        return  # the plant itself: plant = "rcid" builds another kind of run
    data = {key.name: default} if not section else {section: {key.name: default}}
    assert canon(Scenario({**top, **data}, "given").build()) == base
    if section == "" and key.name == "description":
        return  # not part of the run
    other = _other(default)
    if section == "inner_loop" and key.name == "kind":
        other = "first_order"
    data = {key.name: other} if not section else {section: {key.name: other}}
    if section == "surface" and key.name.startswith("pad_"):  # the pad's pair, together
        data = {"surface": {"pad_thickness": 1e-3, "pad_stiffness": 1e4}}
    if section == "sensors" and key.name == "force_range":
        other = 150.0  # above the default fd (100 N)
        data = {"sensors": {"force_range": other}}
    try:
        changed = canon(Scenario({**top, **data}, "changed").build())
    except ParameterError:
        return  # the other value is out of range: the key is read all the same
    assert changed != base


def test_derived_gain_defaults():
    # Mx..Kf default to Md..Kd: the same run as giving them explicitly
    g = schema.SCENARIO_GAINS
    explicit = {n: g.key(n[0] + "d").default for n in ("Mx", "Bx", "Kx", "Mf", "Bf", "Kf")}
    assert canon(Scenario({"gains": explicit}, "x").build()) == canon(Scenario({}, "x").build())


def test_every_key_is_documented():
    for _fmt, (_doc, tables) in schema.FORMATS.items():
        for table in tables:
            for key in table.keys:
                assert key.type and key.unit and key.doc, (table.name, key)
    # a dataclass-backed float key has a unit in its docstring unless it is dimensionless
    dimensionless = {"friction", "incline", "feedforward", "enabled", "dac_bits",
                     "surface_impedance", "servo_damping", "servo_integral", "torque_limit_scale",
                     "surface_ff"}
    for table in schema.SCENARIO_SECTIONS.values():
        for key in table.keys:
            if key.name not in dimensionless and key.type == "float":
                assert key.unit != "-", (table.name, key.name)


def test_reference_lists_every_key():
    page = schema.markdown()
    for fmt, (_doc, tables) in schema.FORMATS.items():
        for table in tables:
            section = page.split(f"### {fmt}: {table.name}\n", 1)[1].split("\n### ", 1)[0]
            rows = re.findall(r"^\| `([^`]+)` \|", section, re.M)
            assert rows == [k.name for k in table.keys], table.name


def test_force_profile_rates_are_read():
    # task.fd_rates shapes the force limit's blend between waypoints (it used to be refused)
    task = {"fd_times": [0.0, 1.0, 2.0], "fd": [0.0, 50.0, 100.0]}
    rest = Scenario({"task": task}, "rest").build()
    moving = Scenario({"task": {**task, "fd_rates": [0.0, 50.0, 0.0]}}, "moving").build()
    assert canon(rest) != canon(moving)


_SUITE = ("[defaults]\nstiffness = 1e5\nsurface_position = 0.0\nstart = -0.002\n"
          "approach_speed = 0.002\ndepth = 0.001\nfd = 50.0\nnoise = 0.1\nretract_at = 3.0\n"
          "duration = 4.5\n")  # fmt: skip
_SUITE_KEYS_WITH_A_DEFAULT = ("retract_speed", "surface_damping", "pad_thickness",
                              "pad_stiffness")  # fmt: skip


def _one_dof_case(tmp_path, keys: str = ""):
    (case,) = compare.load_suite(write(tmp_path, _SUITE + '[[case]]\nname = "a"\n' + keys))
    ref = compare.reference_1dof(case)
    built = (compare.surface_1dof(case), ref.times, ref.values, compare.force_limit_1dof(case))
    return canon(built)


@pytest.mark.parametrize("name", _SUITE_KEYS_WITH_A_DEFAULT)
def test_suite_1dof_default_is_what_the_reader_uses(tmp_path, name):
    """Leaving out a 1-dof key with a default builds the case's surface, reference and
    limit as giving the schema's default does; another value builds another one."""
    key = schema.SUITE_CASE_1DOF.key(name)
    base = _one_dof_case(tmp_path)
    assert _one_dof_case(tmp_path, f"{name} = {key.default!r}\n") == base
    other = {"retract_speed": "0.05", "surface_damping": "2e3",
             "pad_thickness": "0.002\npad_stiffness = 1e4",
             "pad_stiffness": "1e4\npad_thickness = 0.002"}[name]  # fmt: skip
    assert _one_dof_case(tmp_path, f"{name} = {other}\n") != base


def test_suite_1dof_keys_reach_the_run(tmp_path):
    """A force-limit profile, the withdrawal's speed, the damping and the pad of a 1-dof
    case are those of the run: the limit steps from 80 to 20 N, the withdrawal from 1 mm to
    -2 mm at 50 mm/s takes 60 ms, the surface carries the damping and the pad."""
    text = (_SUITE + '[[case]]\nname = "a"\nfd_times = [1.0, 1.002]\nfd = [80.0, 20.0]\n'
            "retract_speed = 0.05\nsurface_damping = 2e3\npad_thickness = 0.002\n"
            "pad_stiffness = 1e4\nstiffness = 1e7\nduration = 3.2\n")  # fmt: skip
    (case,) = compare.load_suite(write(tmp_path, text))
    assert compare.reference_1dof(case).times[-1] == pytest.approx(3.0 + 0.003 / 0.05)
    s = compare.surface_1dof(case)
    assert (s.stiffness, s.damping, s.pad_thickness, s.pad_stiffness) == (1e7, 2e3, 2e-3, 1e4)
    t, fe, fd, *_ = compare.run_1dof_case(case, "force_impedance")
    assert set(fd[t < 1.0]) == {80.0} and set(fd[t >= 1.002]) == {20.0}
    # a number stays a constant limit (the run of a scalar fd, as before the profiles)
    (plain,) = compare.load_suite(write(tmp_path, _SUITE + '[[case]]\nname = "b"\n'))
    assert compare.force_limit_1dof(plain) == 50.0

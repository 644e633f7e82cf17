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
from forceimpedance.errors import ParameterError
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
    # the [arm] section belongs to the arm plant, [adaptation] to the adaptive controller;
    # every other one to the RCID (the default) and the paper's controller
    top = {"plant": "arm"} if section == "arm" else {}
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
                     "surface_ff", "land_gain"}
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

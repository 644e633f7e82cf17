"""The one loader of scenarios, suites and sweep specs: the same checks, the same errors."""

import pytest

from forceimpedance.errors import ParameterError
from forceimpedance.studies import loader
from forceimpedance.studies.compare import load_suite
from forceimpedance.studies.scenario import load
from forceimpedance.studies.sweep_spec import load_spec

READERS = {"scenario": load, "suite": load_suite, "sweep spec": load_spec}


@pytest.mark.parametrize("kind", list(READERS))
def test_not_utf8_is_one_clear_error(tmp_path, kind):
    f = tmp_path / "bad.toml"
    f.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ParameterError, match=r"bad\.toml is not UTF-8 text"):
        READERS[kind](f)


@pytest.mark.parametrize("kind", list(READERS))
def test_not_toml_is_one_clear_error(tmp_path, kind):
    f = tmp_path / "bad.toml"
    f.write_text("this is = = not toml\n")
    with pytest.raises(ParameterError, match=r"bad\.toml is not valid TOML"):
        READERS[kind](f)


@pytest.mark.parametrize("kind", list(READERS))
def test_missing_file_names_the_kind(tmp_path, kind):
    with pytest.raises(ParameterError, match=f"{kind} file .* does not exist"):
        READERS[kind](tmp_path / "nowhere.toml")


@pytest.mark.parametrize(
    "kind, text",
    [
        ("scenario", "colour = 1\n"),
        ("suite", "colour = 1\n[[case]]\nname = 'a'\n"),
        ("sweep spec", "colour = 1\nscenario = 'case1'\n[parameters]\nseed = [1]\n"),
    ],
)
def test_unknown_key_has_one_format(tmp_path, kind, text):
    f = tmp_path / "x.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=r"^unknown key 'colour' in .*x\.toml; allowed: "):
        READERS[kind](f)


def test_typed_readers():
    assert loader.number("a", 3) == 3.0 and isinstance(loader.number("a", 3), float)
    for bad in (True, "3", None, [3]):
        with pytest.raises(ParameterError, match="a must be a number"):
            loader.number("a", bad)
    with pytest.raises(ParameterError, match="a must be finite, got inf"):
        loader.number("a", float("inf"))
    assert loader.number("a", float("inf"), finite=False) == float("inf")
    with pytest.raises(ParameterError, match="n must be an integer >= 1, got 0"):
        loader.integer("n", 0, minimum=1)
    with pytest.raises(ParameterError, match="n must be an integer, got 2.0"):
        loader.integer("n", 2.0)
    with pytest.raises(ParameterError, match="q must be true or false, got 1"):
        loader.boolean("q", 1)
    with pytest.raises(ParameterError, match=r"p must be one of a, b, got 'c'"):
        loader.string("p", "c", ("a", "b"))
    assert loader.number_list("v", [1, 2.5]) == [1.0, 2.5]
    with pytest.raises(ParameterError, match=r"v\[1\] must be a number"):
        loader.number_list("v", [1, "x"])
    assert loader.toml_value("[1, 2]") == [1, 2] and loader.toml_value("abc") == "abc"


def test_registered_names_resolve_to_shipped_files():
    assert {"case1", "case2"} <= set(loader.shipped("scenario"))
    assert "contact" in loader.shipped("suite")
    registered = "unknown scenario 'case9'; registered: .*case1, case2"
    with pytest.raises(ParameterError, match=registered):
        load("case9")


def test_monte_carlo_bounds_are_checked(tmp_path):
    f = tmp_path / "mc.toml"
    f.write_text("scenario = 'case2'\nmode = 'monte_carlo'\nsamples = 2\n"
                 "[parameters]\n'gains.KF' = {uniform = [60.0, 5.0]}\n")  # fmt: skip
    with pytest.raises(ParameterError, match=r"uniform must have low <= high, got \[60.0, 5.0\]"):
        load_spec(f)
    f.write_text("scenario = 'case2'\nmode = 'monte_carlo'\nsamples = 2\n"
                 "[parameters]\n'gains.KF' = {uniform = ['a', 5.0]}\n")  # fmt: skip
    with pytest.raises(ParameterError, match=r"uniform\[0\] must be a number, got 'a'"):
        load_spec(f)


@pytest.mark.parametrize(
    "text", ["case = 1\n", "case = [1, 2]\n", "defaults = 3\n[[case]]\nname = 'a'\n"]
)
def test_a_suite_of_the_wrong_shape_is_one_error(tmp_path, text):
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=r"(case|defaults) in .*s\.toml must be"):
        load_suite(f)


SUITE_1DOF = ("[defaults]\nstiffness = 1e5\nsurface_position = 0.0\nstart = -0.002\n"
              "approach_speed = 0.002\ndepth = 0.001\nfd = 50.0\nnoise = 0.1\nretract_at = 3.0\n"
              "duration = 4.5\n[[case]]\nname = 'a'\n")  # fmt: skip


@pytest.mark.parametrize(
    "keys, message",
    [
        ("fd = -5", "fd must be >= 0 N, got -5.0"),
        ("fd = '50'", "fd must be a number, got '50'"),
        ("fd = []", r"fd must be a number or a list of at least one value, got \[\]"),
        ("fd = [80, -20]\nfd_times = [1.0, 2.0]",
         r"fd must be >= 0 N at every time, got \[80.0, -20.0\]"),
        ("fd = [80, 'x']\nfd_times = [1.0, 2.0]", r"fd\[1\] must be a number, got 'x'"),
        ("fd = [80, 20]\nfd_times = [1.0]",
         r"fd_times must hold one time \[s\] per value of fd \(2\), got \[1.0\]"),
        ("fd = [80, 20]\nfd_times = [2.0, 1.0]",
         r"fd_times, fd, fd_rates: times must increase strictly, got times\[1\]=1.0 <= 2.0"),
        ("fd = [80, 20]\nfd_times = [1.0, 2.0]\nfd_rates = [0.0, 5.0]",
         "fd_times, fd, fd_rates: rates must start and end at 0, got 0.0 and 5.0"),
        ("fd_times = [1.0]", r"fd_times needs fd as a list \(its value at each time\), got "
                             "fd = 50.0"),
        ("retract_speed = 0.0", "retract_speed must be > 0, got 0.0"),
        ("retract_speed = 'fast'", "retract_speed must be a number, got 'fast'"),
        ("surface_damping = -1.0", "surface_damping must be >= 0 N s/m, got -1.0"),
        ("surface_damping = true", "surface_damping must be a number, got True"),
        ("pad_thickness = -0.001\npad_stiffness = 1e4",
         r"pad_thickness must be a finite thickness >= 0 m \(0: no pad\), got -0.001"),
        ("pad_thickness = 0.002",
         r"pad_stiffness must be > 0 N/m with a pad \(pad_thickness 0.002 m\), got 0.0"),
        ("pad_thickness = 0.002\npad_stiffness = 1e13",
         r"pad_stiffness must be in \[1, 1e\+12\] N/m .*, got 10000000000000.0"),
        ("pad_stiffness = 1e4",
         r"pad_stiffness must be 0 without a pad \(pad_thickness 0 m\), got 10000.0 N/m"),
    ],
)  # fmt: skip
def test_a_bad_1dof_case_value_is_one_line_naming_the_key(tmp_path, keys, message):
    """The force-limit profile, withdrawal, damping and pad keys of a 1-dof case: refused
    when the suite is loaded (before any case runs), in one line that names the case, the
    key, the value and what is allowed."""
    f = tmp_path / "s.toml"
    f.write_text(SUITE_1DOF + keys + "\n")
    with pytest.raises(ParameterError, match=r"^case a: " + message + "$") as info:
        load_suite(f)
    assert "\n" not in str(info.value)

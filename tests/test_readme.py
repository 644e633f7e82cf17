"""The README's library example runs as written (in a scratch folder: it writes run.csv)."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import forceimpedance as fi

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_library_example_runs_as_written(tmp_path, monkeypatch):
    text = README.read_text()
    block = re.search(r"```python\n(.*?)```", text[text.index("## Library"):], re.S).group(1)
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error", fi.StabilityWarning)  # the example claims none
        exec(compile(block, "README.md", "exec"), ns)  # noqa: S102 - our own documentation
    assert (tmp_path / "run.csv").stat().st_size > 0
    assert ns["kept"].fault.dtype == np.int64
    assert ns["analysis"].kf_bound_eq16(200, 1.2e4, 1.8e5, 2e6) == pytest.approx(65.4, abs=0.05)


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_ci_runs_the_readme_test_command_with_the_pins():
    """`.ci/run` runs the README's test command as written, and that command installs with
    constraints.txt (the versions behind the committed tables)."""
    text = README.read_text()
    block = re.search(r"\*\*Tests\*\*.*?```sh\n(.*?)\n```", text, re.S).group(1).strip()
    assert "-c constraints.txt" in block
    ci = (README.parent / ".ci" / "run").read_text()
    assert block in ci


def test_constraints_pin_every_dependency_of_the_test_and_fast_extras():
    """constraints.txt gives an exact version (==) for the library's dependencies and those of
    its test and fast extras; pyproject.toml keeps ranges (no ==), so the library installs
    beside other stacks."""
    import tomllib

    project = tomllib.loads((README.parent / "pyproject.toml").read_text())["project"]
    wanted = [*project["dependencies"], *project["optional-dependencies"]["test"],
              *project["optional-dependencies"]["fast"]]  # fmt: skip
    pins = {}
    for line in (README.parent / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not an exact pin"
            pins[_norm(name)] = version
    for req in wanted:
        assert "==" not in req, f"pyproject.toml pins {req!r}: keep a range"
        name = _norm(re.match(r"[A-Za-z0-9_.-]+", req).group(0))
        assert name in pins, f"{name} is not pinned in constraints.txt"

"""The documentation site: the API reference shows exactly the modules whose docstrings
tests/test_docstrings.py checks, and the whole site builds with warnings as errors.

The build test is marked ``docs`` and ``slow`` (out of the default run, ``-m "not slow"``;
run it with ``python -m pytest -m docs``) and needs the ``docs`` extra.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import forceimpedance
from forceimpedance.studies import schema
from tests.test_docstrings import module_names

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
AUTOMODULE = re.compile(r"^\.\. automodule:: (\S+)", re.M)


def reference_modules() -> list[str]:
    """Every module an ``automodule`` directive of docs/api shows."""
    return [
        m for p in sorted((DOCS / "api").glob("*.rst")) for m in AUTOMODULE.findall(p.read_text())
    ]


def test_reference_shows_exactly_the_checked_modules():
    shown = reference_modules()
    assert len(shown) == len(set(shown)), "a module is documented twice"
    assert set(shown) == set(module_names())


def test_reference_lists_the_everyday_api():
    index = (DOCS / "api" / "index.rst").read_text()
    listed = re.findall(r":py:(?:class|func):`fi\.(\w+) <([\w.]+)>`", index)
    assert sorted(n for n, _ in listed) == sorted(forceimpedance.__all__)
    for name, target in listed:
        obj = getattr(forceimpedance, name)
        assert target == f"{obj.__module__}.{obj.__qualname__}", name


@pytest.mark.slow
@pytest.mark.docs
def test_site_builds_without_warnings(tmp_path):
    pytest.importorskip("sphinx", reason="the docs extra: pip install -e '.[docs]'")
    pytest.importorskip("sphinx_gallery")
    env = {**os.environ, "FORCEIMPEDANCE_DOCS_RERUN": "1", "MPLBACKEND": "Agg"}
    env.pop("FORCEIMPEDANCE_EXAMPLES_QUICK", None)
    out = tmp_path / "html"
    cmd = [sys.executable, "-m", "sphinx", "-W", "-E", "-q", "-b", "html",
           "-d", str(tmp_path / "doctrees"), str(DOCS), str(out)]  # fmt: skip
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    # the pages the site is made of
    for page in ("index", "controllers", "rcid", "stability", "benchmarks", "formats",
                 "architecture", "api/index", "auto_examples/index"):  # fmt: skip
        assert (out / f"{page}.html").is_file(), page
    # every example ran and made its figure
    for script in sorted((ROOT / "examples").glob("plot_*.py")):
        html = (out / "auto_examples" / f"{script.stem}.html").read_text()
        assert re.search(rf"sphx_glr_{script.stem}_\d+\.png", html), script.name
    # the reference documents the controller's step with its units
    api = (out / "api" / "controllers.html").read_text()
    assert "ForceImpedanceController" in api and "Force-loop integral gain" in api
    # the file formats page lists every key of the schema
    formats = (out / "formats.html").read_text()
    cell = '<td><p><code class="docutils literal notranslate"><span class="pre">{}</span>'
    for _doc, tables in schema.FORMATS.values():
        for table in tables:
            for key in table.keys:
                assert cell.format(key.name) in formats, key.name

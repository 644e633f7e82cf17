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

"""The one reader of the package's data files: scenarios, compare suites and sweep specs.

Every file goes through :func:`read`: found by path or by its registered (shipped) name,
decoded as UTF-8, parsed as TOML. Every table is checked by :func:`check_keys`, every value
by the typed readers (:func:`number`, :func:`integer`, :func:`number_list`, ...). Errors are
:class:`~forceimpedance.errors.ParameterError` with one format: where the value is
(``case1.toml [surface]``), its name, what was found and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable
from importlib import resources
from pathlib import Path

from forceimpedance.errors import ParameterError

PACKAGE_DIRS = {"scenario": "scenarios", "suite": "suites"}


def shipped_dir(kind: str) -> Path:
    """The folder of the files shipped with the package for ``kind`` ("scenario", "suite")."""
    return Path(str(resources.files("forceimpedance.studies") / PACKAGE_DIRS[kind]))


def shipped(kind: str) -> dict[str, Path]:
    """The files shipped with the package for ``kind`` ("scenario" or "suite"), by name."""
    folder = shipped_dir(kind)
    return {
        p.name[:-5]: p
        for p in sorted(folder.iterdir(), key=lambda p: p.name)
        if p.name.endswith(".toml")
    }


def locate(name_or_path: str | Path, kind: str) -> tuple[Path, str]:
    """(path, label) of a data file given by path, or by name among the shipped ones."""
    text = str(name_or_path)
    path = Path(text)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ParameterError(f"{kind} file {text!r} does not exist")
        return path, text
    if kind not in PACKAGE_DIRS:
        raise ParameterError(f"{kind} file {text!r} does not exist")
    names = shipped(kind)
    if text not in names:
        raise ParameterError(f"unknown {kind} {text!r}; registered: {', '.join(names)}")
    return names[text], f"{text}.toml"


def parse(text: bytes | str, label: str) -> dict:
    """The TOML document in ``text`` (bytes must be UTF-8)."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ParameterError(f"{label} is not UTF-8 text ({exc.reason} at byte "
                                 f"{exc.start})") from None  # fmt: skip
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{label} is not valid TOML: {exc}") from None


def read(name_or_path: str | Path, kind: str) -> tuple[dict, str]:
    """(data, label) of a scenario, suite or sweep spec by path or registered name."""
    path, label = locate(name_or_path, kind)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read {label}: {exc.strerror}") from None
    return parse(raw, label), label


def check_keys(table: dict, allowed: Iterable[str], where: str) -> None:
    """Every key of ``table`` is one of ``allowed``; else the error names the first unknown
    key, ``where`` it is and the allowed names."""
    allowed = set(allowed)
    for key in table:
        if key not in allowed:
            raise ParameterError(
                f"unknown key '{key}' in {where}; allowed: {', '.join(sorted(allowed))}"
            )


def number(name: str, value: object, finite: bool = True) -> float:
    """A TOML integer or float as a float (a boolean or a string is an error); ``finite``
    rejects inf and nan."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    out = float(value)
    if finite and not math.isfinite(out):
        raise ParameterError(f"{name} must be finite, got {out!r}")
    return out


def integer(name: str, value: object, minimum: int | None = None) -> int:
    """A TOML integer (>= ``minimum`` when given)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value


def boolean(name: str, value: object) -> bool:
    """A TOML boolean."""
    if not isinstance(value, bool):
        raise ParameterError(f"{name} must be true or false, got {value!r}")
    return value


def string(name: str, value: object, choices: Iterable[str] | None = None) -> str:
    """A TOML string (one of ``choices`` when given)."""
    if not isinstance(value, str):
        raise ParameterError(f"{name} must be a string, got {value!r}")
    if choices is not None:
        choices = list(choices)
        if value not in choices:
            raise ParameterError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return value


def number_list(name: str, value: object) -> list[float]:
    """A TOML array of numbers as floats."""
    if not isinstance(value, list):
        raise ParameterError(f"{name} must be a list of numbers, got {value!r}")
    return [number(f"{name}[{i}]", x) for i, x in enumerate(value)]


def toml_value(text: str):
    """A ``--set`` value: parsed as a TOML value, else taken as a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text

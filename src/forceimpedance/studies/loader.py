"""The one reader of the package's data files: scenarios, compare suites and sweep specs.

Every file goes through :func:`read`: found by path or by its registered (shipped) name,
decoded as UTF-8, parsed as TOML. Every table is checked by :func:`check_keys`, every value
by the typed readers (:func:`number`, :func:`integer`, :func:`number_list`, ...). Errors are
:class:`~forceimpedance.errors.ParameterError` with one format: where the value is
(``case1.toml [surface]``), its name, what was found and what is allowed.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Iterable
from importlib import resources
from pathlib import Path

from forceimpedance import _validate as v
from forceimpedance.errors import ParameterError

PACKAGE_DIRS = {"scenario": "scenarios", "suite": "suites"}


def shipped_dir(kind: str) -> Path:
    """The folder of the files shipped with the package for ``kind``.

    Parameters
    ----------
    kind : {"scenario", "suite"}
        The kind of data file.

    Returns
    -------
    Path
    """
    return Path(str(resources.files("forceimpedance.studies") / PACKAGE_DIRS[kind]))


def shipped(kind: str) -> dict[str, Path]:
    """The files shipped with the package for ``kind``, by name.

    Parameters
    ----------
    kind : {"scenario", "suite"}
        The kind of data file.

    Returns
    -------
    dict of str to Path
        File name without ``.toml`` to path, sorted by name.
    """
    folder = shipped_dir(kind)
    return {
        p.name[:-5]: p
        for p in sorted(folder.iterdir(), key=lambda p: p.name)
        if p.name.endswith(".toml")
    }


def locate(name_or_path: str | Path, kind: str) -> tuple[Path, str]:
    """(path, label) of a data file given by path, or by name among the shipped ones.

    Parameters
    ----------
    name_or_path : str or Path
        A path (anything ending in ``.toml`` or existing) or a shipped name.
    kind : str
        ``"scenario"``, ``"suite"`` (both shipped) or another kind (path only, named in
        the errors: ``"sweep spec"``).

    Returns
    -------
    path : Path
    label : str
        How the errors name the file.

    Raises
    ------
    ParameterError
        If the file does not exist or the name is not registered.
    """
    text = str(name_or_path)
    if not text.strip():  # Path("") is the current folder
        what = f"a registered {kind} name or " if kind in PACKAGE_DIRS else ""
        raise ParameterError(f"{kind} must be {what}a TOML file, got {text!r}")
    path = Path(text)
    if path.suffix == ".toml" or path.exists():
        if path.is_dir():
            raise ParameterError(f"{kind} file {text!r} is a folder, not a TOML file")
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
    """The TOML document in ``text`` (bytes must be UTF-8).

    Parameters
    ----------
    text : bytes or str
        The document.
    label : str
        How the errors name it.

    Returns
    -------
    dict

    Raises
    ------
    ParameterError
        If the bytes are not UTF-8, the text is not valid TOML, or its arrays and tables
        nest more than :data:`MAX_DEPTH` levels deep.
    """
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ParameterError(f"{label} is not UTF-8 text ({exc.reason} at byte "
                                 f"{exc.start})") from None  # fmt: skip
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{label} is not valid TOML: {exc}") from None
    except RecursionError:  # tomllib parses nested arrays and tables recursively
        raise ParameterError(_too_deep(label)) from None
    if _depth(data) > MAX_DEPTH:
        raise ParameterError(_too_deep(label))
    return data


#: how deep arrays and tables may nest in a scenario, suite, sweep spec or ``--set`` value
#: (the deepest the schema has is 3: a table's array of arrays; this leaves room, and keeps
#: everything that walks the data, the JSON of the provenance included, far from Python's
#: recursion limit)
MAX_DEPTH = 32


def _too_deep(label: str) -> str:
    return (f"{label} nests arrays or tables more than {MAX_DEPTH} levels deep (no value of a "
            "scenario, suite or sweep spec nests more than a few)")  # fmt: skip


def _depth(value: object) -> int:
    """How deep lists and dicts nest in ``value`` (0: a plain value); without recursion."""
    deepest, todo = 0, [(value, 0)]
    while todo:
        item, level = todo.pop()
        if isinstance(item, (list, dict)):
            level += 1
            deepest = max(deepest, level)
            if level > MAX_DEPTH:
                return level
            todo.extend((v, level) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def read(name_or_path: str | Path, kind: str) -> tuple[dict, str]:
    """(data, label) of a scenario, suite or sweep spec by path or registered name.

    Parameters
    ----------
    name_or_path : str or Path
        As :func:`locate`.
    kind : str
        As :func:`locate`.

    Returns
    -------
    data : dict
        The parsed TOML document.
    label : str
        How the errors name the file.

    Raises
    ------
    ParameterError
        If the file cannot be found or read, or is not UTF-8 TOML.
    """
    path, label = locate(name_or_path, kind)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read {label}: {exc.strerror}") from None
    return parse(raw, label), label


def check_keys(table: dict, allowed: Iterable[str], where: str) -> None:
    """Every key of ``table`` is one of ``allowed``; else the error names the first unknown
    key, ``where`` it is and the allowed names.

    Parameters
    ----------
    table : dict
        A TOML table.
    allowed : iterable of str
        The allowed keys.
    where : str
        Where the table is (``"[surface] of case1.toml"``).

    Raises
    ------
    ParameterError
        If a key is not allowed.
    """
    allowed = set(allowed)
    for key in table:
        if key not in allowed:
            raise ParameterError(
                f"unknown key '{key}' in {where}; allowed: {', '.join(sorted(allowed))}"
            )


def number(name: str, value: object, finite: bool = True) -> float:
    """A TOML integer or float as a float (a boolean or a string is an error).

    Parameters
    ----------
    name : str
        The value's name in the errors.
    value : object
        The TOML value.
    finite : bool
        Reject inf and nan.

    Returns
    -------
    float

    Raises
    ------
    ParameterError
        If ``value`` is not a number (or not finite when required).
    """
    if not is_number(value):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    out = float(value)
    if finite and not math.isfinite(out):
        raise ParameterError(f"{name} must be finite, got {out!r}")
    return out


def is_number(value: object) -> bool:
    """Whether ``value`` is a TOML integer or float (a boolean is not).

    Parameters
    ----------
    value : object
        The TOML value.
    """
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def positive(name: str, value: object) -> float:
    """:func:`number`, finite and > 0.

    Parameters
    ----------
    name : str
        The value's name, for the error.
    value : object
        The TOML value.
    """
    return v.positive(name, number(name, value))  # the package's one check of "> 0"


def nonnegative(name: str, value: object) -> float:
    """:func:`number`, finite and >= 0.

    Parameters
    ----------
    name : str
        The value's name, for the error.
    value : object
        The TOML value.
    """
    out = number(name, value)
    if out < 0.0:
        raise ParameterError(f"{name} must be >= 0, got {out!r}")
    return out


def integer(name: str, value: object, minimum: int | None = None) -> int:
    """A TOML integer (>= ``minimum`` when given).

    Parameters
    ----------
    name : str
        The value's name in the errors.
    value : object
        The TOML value.
    minimum : int, optional
        Smallest allowed value.

    Returns
    -------
    int

    Raises
    ------
    ParameterError
        If ``value`` is not an integer (a boolean is not) or is below ``minimum``.
    """
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value


def boolean(name: str, value: object) -> bool:
    """A TOML boolean.

    Parameters
    ----------
    name : str
        The value's name in the errors.
    value : object
        The TOML value.

    Returns
    -------
    bool

    Raises
    ------
    ParameterError
        If ``value`` is not a boolean.
    """
    if not isinstance(value, bool):
        raise ParameterError(f"{name} must be true or false, got {value!r}")
    return value


def string(name: str, value: object, choices: Iterable[str] | None = None) -> str:
    """A TOML string (one of ``choices`` when given).

    Parameters
    ----------
    name : str
        The value's name in the errors.
    value : object
        The TOML value.
    choices : iterable of str, optional
        The allowed strings.

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        If ``value`` is not a string or not one of ``choices``.
    """
    if not isinstance(value, str):
        raise ParameterError(f"{name} must be a string, got {value!r}")
    if choices is not None:
        choices = list(choices)
        if value not in choices:
            raise ParameterError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return value


def number_list(name: str, value: object) -> list[float]:
    """A TOML array of numbers as floats.

    Parameters
    ----------
    name : str
        The value's name in the errors (entries are named ``name[i]``).
    value : object
        The TOML value.

    Returns
    -------
    list of float

    Raises
    ------
    ParameterError
        If ``value`` is not a list of finite numbers.
    """
    if not isinstance(value, list):
        raise ParameterError(f"{name} must be a list of numbers, got {value!r}")
    return [number(f"{name}[{i}]", x) for i, x in enumerate(value)]


_STEM = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")


def file_stem(name: str, value: object) -> str:
    """A name that output files are named after.

    Parameters
    ----------
    name : str
        The value's name, for the error.
    value : object
        1-100 letters, digits, '.', '_' or '-', starting with a letter or digit, without
        '..' (no path separator, nothing hidden, never empty).

    Raises
    ------
    ParameterError
        Naming the value and what is allowed.
    """
    if not isinstance(value, str) or not _STEM.fullmatch(value) or ".." in value:
        raise ParameterError(
            f"{name} must be 1-100 letters, digits, '.', '_' or '-' starting with a letter or "
            f"digit (it names output files), got {value!r}"
        )
    return value


def toml_value(text: str) -> object:
    """A ``--set`` value: parsed as a TOML value, else taken as a bare string.

    Parameters
    ----------
    text : str
        The text after ``=``.

    Returns
    -------
    object
        The TOML value (number, string, boolean, array, table), or ``text`` itself.

    Raises
    ------
    ParameterError
        If the value's arrays or tables nest more than :data:`MAX_DEPTH` levels deep.

    Examples
    --------
    >>> from forceimpedance.studies.loader import toml_value
    >>> toml_value("2e5"), toml_value("[1, 2]"), toml_value("case1")
    (200000.0, [1, 2], 'case1')
    """
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise ParameterError(_too_deep("a --set value")) from None
    if _depth(value) > MAX_DEPTH:
        raise ParameterError(_too_deep("a --set value"))
    return value

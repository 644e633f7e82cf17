"""What a key of a data file is: its entry, its table, its type check, its default.

The schema of the data files (:mod:`forceimpedance.studies.schema`) is written in these
terms: every table of a data file is a :class:`Table` of :class:`Key` entries (name, type,
unit, default, meaning), a default that is not a constant is :class:`Required` or
:class:`Derived`, and a value read is checked against its key's TOML type
(:meth:`Key.check`, :meth:`Table.check_types`). The sections that build a parameter object
are read off that object's dataclass (:func:`from_dataclass`): its fields are the keys, its
defaults the defaults, and its numpydoc ``Parameters`` section (:func:`parameter_docs`)
gives each key's type, unit (the ``[...]`` of the description) and meaning.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from dataclasses import dataclass

from forceimpedance.errors import ParameterError


class Required:
    """The default of a key that must be given (there is none).

    Parameters
    ----------
    where : str
        Where it may be given instead, for the reference (``"or in [defaults]"``).
    """

    def __init__(self, where: str = "") -> None:
        self.where = where

    def __repr__(self) -> str:
        return "required" + (f" ({self.where})" if self.where else "")


class Derived:
    """A default that is not a constant: another key's value, or one computed by the reader.

    Parameters
    ----------
    text : str
        What the default is, for the reference (``"the value of Md"``).
    """

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


@dataclass(frozen=True)
class Key:
    """One key of a table of a data file.

    Parameters
    ----------
    name : str
        The key as written in the file.
    type : str
        Its TOML type (``"float"``, ``"list of float"``, ``"string"``, ...).
    unit : str
        Its SI unit (``"N/m"``; ``"-"``: dimensionless or not a quantity).
    default : object
        The value used when the key is absent: a constant, :class:`Required` or
        :class:`Derived`.
    doc : str
        What it means and the values allowed.
    """

    name: str
    type: str
    unit: str
    default: object
    doc: str

    def kind(self) -> str:
        """What TOML values the key takes, read off :attr:`type`: ``"number"``,
        ``"numbers"`` (a list of numbers), ``"number or numbers"``, ``"integer"``,
        ``"boolean"``, ``"string"``, or ``"other"`` (tables, lists of strings: checked by
        their readers).

        Returns
        -------
        str
        """
        t = self.type
        numeric = "float" in t or "number" in t
        listed = "list" in t or "sequence" in t
        if numeric and listed:  # a dataclass's "sequence of 3 float" also takes one number
            return "number or numbers" if " or " in t or "sequence" in t else "numbers"
        if numeric:
            return "number"
        simple = {"int": "integer", "integer": "integer", "bool": "boolean",
                  "boolean": "boolean", "str": "string", "string": "string"}  # fmt: skip
        return simple.get(t, "other")

    def check(self, value: object, where: str) -> None:
        """Require ``value`` to be of the key's TOML type (a number is an integer or a float,
        never a boolean or a string such as ``"40"``).

        Parameters
        ----------
        value : object
            The value read from the file (or from ``--set``).
        where : str
            Where the key is, for the message (``"[gains] of case1.toml"``).

        Raises
        ------
        ParameterError
            Naming the place, the key, what was found and what is allowed.
        """
        kind = self.kind()

        def number(x):
            return isinstance(x, (int, float)) and not isinstance(x, bool)

        if kind == "number":
            ok = number(value)
        elif kind == "numbers":  # a tuple too: data given from Python rather than TOML
            ok = isinstance(value, (list, tuple)) and all(number(x) for x in value)
        elif kind == "number or numbers":
            ok = number(value) or (
                isinstance(value, (list, tuple)) and all(number(x) for x in value)
            )
        elif kind == "integer":
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif kind == "boolean":
            ok = isinstance(value, bool)
        elif kind == "string":
            ok = isinstance(value, str)
        else:
            return
        if not ok:
            allowed = {"number": "a number", "numbers": "a list of numbers",
                       "number or numbers": "a number or a list of numbers",
                       "integer": "an integer", "boolean": "true or false",
                       "string": "a string"}[kind]  # fmt: skip
            raise ParameterError(
                f"{self.name} in {where} must be {allowed}, got {_toml_text(value)} "
                f"({_toml_kind(value)})"
            )


def _toml_kind(value: object) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, list):
        bad = [x for x in value if isinstance(x, (bool, str, list, dict))]
        return f"a list holding {_toml_kind(bad[0])}" if bad else "a list"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _toml_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace('"', '\\"') + '"'
    return repr(value)


@dataclass(frozen=True)
class Table:
    """A table of a data file and its keys.

    Parameters
    ----------
    name : str
        The table as written in the file (``"[surface]"``; ``"top level"``).
    doc : str
        What the table describes.
    keys : tuple of Key
        Its keys, in the reference's order.
    """

    name: str
    doc: str
    keys: tuple[Key, ...]

    def names(self) -> set[str]:
        """The allowed keys of the table.

        Returns
        -------
        set of str
        """
        return {k.name for k in self.keys}

    def check_types(self, table: dict, where: str) -> None:
        """Require every value of ``table`` whose key the table has to be of its type
        (:meth:`Key.check`; unknown keys are the readers' to report).

        Parameters
        ----------
        table : dict
            The values read.
        where : str
            Where the table is, for the message (``"[gains] of case1.toml"``).

        Raises
        ------
        ParameterError
            On the first value of the wrong type.
        """
        keys = {k.name: k for k in self.keys}
        for name, value in table.items():
            if name in keys:
                keys[name].check(value, where)

    def key(self, name: str) -> Key:
        """The entry of one key.

        Parameters
        ----------
        name : str
            The key.

        Returns
        -------
        Key

        Raises
        ------
        KeyError
            If the table has no such key.
        """
        for k in self.keys:
            if k.name == name:
                return k
        raise KeyError(name)


_UNIT = re.compile(r"\[([^\]]+)\]")


def parameter_docs(cls: type) -> dict[str, tuple[str, str]]:
    """name -> (type, description) of the numpydoc ``Parameters`` section of ``cls``.

    Parameters
    ----------
    cls : type
        A class with a numpydoc docstring (``a, b : float`` entries count for both names).

    Returns
    -------
    dict of str to (str, str)
        The declared type and the description (lines joined by spaces).
    """
    lines = inspect.cleandoc(cls.__doc__ or "").splitlines()
    out: dict[str, tuple[str, str]] = {}
    inside = False
    current: list[str] = []
    for i, line in enumerate(lines):
        nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if line.strip() and nxt and set(nxt) == {"-"}:  # a section header
            inside = line.strip() == "Parameters"
            current = []
            continue
        if not inside or not line.strip() or set(line.strip()) == {"-"}:
            continue
        if not line.startswith(" "):
            names, _, typ = line.partition(" : ")
            current = [n.strip() for n in names.split(",")]
            for n in current:
                out[n] = (typ.strip(), "")
        else:
            for n in current:
                typ, text = out[n]
                out[n] = (typ, (text + " " + line.strip()).strip())
    return out


def from_dataclass(cls: type, name: str, doc: str) -> Table:
    """The table of a section read into the dataclass ``cls`` (keys = its fields).

    Parameters
    ----------
    cls : type
        A dataclass whose docstring documents every field (numpydoc, unit in ``[...]``).
    name : str
        The section as written in the file (``"[surface]"``).
    doc : str
        What the section describes.

    Returns
    -------
    Table
        One key per init field: the declared type, the unit found in the description
        (``"-"`` when there is none), the field's default.
    """
    docs = parameter_docs(cls)
    keys = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        typ, text = docs.get(f.name, ("", ""))
        m = _UNIT.search(text)
        unit = m.group(1) if m else "-"
        text = _UNIT.sub("", text, count=1).replace(" ,", ",").replace(" .", ".").strip()
        default = f.default if f.default is not dataclasses.MISSING else Required()
        if default is None:  # a field left to the reader or the run (its description says)
            default = Derived("none: see the description")
        keys.append(Key(f.name, typ, unit, default, text))
    return Table(name, doc, tuple(keys))

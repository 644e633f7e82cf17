"""Every public function, class and method of the package has a numpydoc docstring that names
its parameters (the python-control model of docs/STYLE): a summary, and a ``Parameters``
section in which each parameter appears (``x, y : float`` groups count for both names).

Checked: every module of ``forceimpedance`` except the compiled kernels (``kernels.*``, plain
functions on records, documented by their layouts), the command line (``cli.*``, documented by
its ``--help``), ``__main__`` modules and private modules (``_validate``); in each, the
functions and classes defined there whose names do not start with ``_``, and the methods and
properties those classes define themselves (not inherited, not dunder). A class's
``__init__`` parameters (or its dataclass fields) are listed in the class docstring.

Units: every parameter whose declared type is a float (``float``, ``sequence of float``,
``float or np.ndarray``, ...) states its unit in brackets, in its type or its description
(``[N/m]``; ``[-]`` when dimensionless). Counts, indices, flags and record arrays are not
quantities and are not checked. The API reference (docs/api) shows exactly the checked
modules: ``tests/test_docs.py`` checks that.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from pathlib import Path

import forceimpedance

PKG = Path(forceimpedance.__file__).parent
EXCLUDED_PACKAGES = ("forceimpedance.kernels", "forceimpedance.cli")

# PENDING: known offenders, by exact qualified name (none today). A name listed here that
# passes fails the test, so the set can only shrink.
PENDING: set[str] = set()

SECTION_NAMES = ("Parameters", "Other Parameters")


def module_names() -> list[str]:
    """Dotted names of the checked modules."""
    out = []
    for path in sorted(PKG.rglob("*.py")):
        parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        name = ".".join(parts)
        if parts[-1] == "__main__" or any(p.startswith("_") for p in parts):
            continue
        if any(name == p or name.startswith(p + ".") for p in EXCLUDED_PACKAGES):
            continue
        out.append(name)
    return out


def own_doc(obj) -> str | None:
    """The docstring written for ``obj`` itself (not inherited, not dataclass-generated)."""
    doc = obj.__dict__.get("__doc__") if inspect.isclass(obj) else getattr(obj, "__doc__", None)
    if not doc or not doc.strip():
        return None
    generated = inspect.isclass(obj) and dataclasses.is_dataclass(obj)
    if generated and doc.startswith(obj.__name__ + "("):
        return None  # the signature dataclasses writes when there is no docstring
    return inspect.cleandoc(doc)


def documented_names(doc: str) -> set[str]:
    """Names listed in the ``Parameters`` (and ``Other Parameters``) sections of ``doc``."""
    lines = doc.splitlines()
    names: set[str] = set()
    i = 0
    while i < len(lines) - 1:
        head, rule = lines[i].strip(), lines[i + 1].strip()
        if head in SECTION_NAMES and rule and set(rule) == {"-"}:
            i += 2
            body = []
            while i < len(lines):
                nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
                if lines[i].strip() and nxt and set(nxt) == {"-"}:
                    break  # the next section's header
                body.append(lines[i])
                i += 1
            indents = [len(x) - len(x.lstrip()) for x in body if x.strip()]
            base = min(indents, default=0)
            for line in body:
                if line.strip() and len(line) - len(line.lstrip()) == base:
                    head = line.split(" :", 1)[0]
                    names.update(n.strip().lstrip("*") for n in head.split(","))
        else:
            i += 1
    return names


def parameters(func, skip_first: bool) -> list[str]:
    """Names of ``func``'s parameters (not self/cls, not *args/**kwargs)."""
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    params = list(sig.parameters.values())
    if skip_first and params:
        params = params[1:]
    varargs = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    return [p.name for p in params if p.kind not in varargs]


def parameter_entries(doc: str) -> dict[str, tuple[str, str]]:
    """name -> (declared type, description) of the ``Parameters`` sections of ``doc``."""
    lines = doc.splitlines()
    out: dict[str, tuple[str, str]] = {}
    inside = False
    current: list[str] = []
    for i, line in enumerate(lines):
        nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if line.strip() and nxt and set(nxt) == {"-"}:
            inside = line.strip() in SECTION_NAMES
            current = []
            continue
        if not inside or not line.strip() or set(line.strip()) == {"-"}:
            continue
        if not line.startswith(" "):
            names, _, typ = line.partition(" :")
            current = [n.strip().lstrip("*") for n in names.split(",")]
            for n in current:
                out[n] = (typ.strip(), "")
        else:
            for n in current:
                typ, text = out[n]
                out[n] = (typ, (text + " " + line.strip()).strip())
    return out


def missing_units(doc: str) -> list[str]:
    """Float-typed parameters of ``doc`` whose type and description name no [unit]."""
    return [
        name
        for name, (typ, text) in parameter_entries(doc).items()
        if "float" in typ and "[" not in typ and "[" not in text
    ]


def check(qualname: str, doc: str | None, params: list[str]) -> list[str]:
    """Problems of one definition, one line each."""
    if doc is None:
        return [f"{qualname}: no docstring"]
    missing = [p for p in params if p not in documented_names(doc)]
    if missing:
        return [f"{qualname}: Parameters section lacks {', '.join(missing)}"]
    unitless = missing_units(doc)
    if unitless:
        return [f"{qualname}: no [unit] for {', '.join(unitless)}"]
    return []


def class_parameters(cls) -> list[str]:
    if dataclasses.is_dataclass(cls):
        return [f.name for f in dataclasses.fields(cls) if f.init]
    if "__init__" in cls.__dict__:
        return parameters(cls.__init__, skip_first=True)
    return []


def methods(cls):
    """(name, function, skip_first) of the public methods and properties ``cls`` defines."""
    for name, attr in cls.__dict__.items():
        if name.startswith("_"):
            continue
        if isinstance(attr, property):
            yield name, attr.fget, True
        elif isinstance(attr, staticmethod):
            yield name, attr.__func__, False
        elif isinstance(attr, classmethod):
            yield name, attr.__func__, True
        elif inspect.isfunction(attr):
            yield name, attr, True


def offenders() -> dict[str, str]:
    """Qualified name -> problem, over every checked module."""
    out: dict[str, str] = {}
    seen: set[int] = set()
    for modname in module_names():
        mod = importlib.import_module(modname)
        for name, obj in vars(mod).items():
            if name.startswith("_") or id(obj) in seen:
                continue
            if getattr(obj, "__module__", None) != modname:
                continue
            if not (inspect.isclass(obj) or callable(obj)):
                continue
            seen.add(id(obj))
            qual = f"{modname}.{getattr(obj, '__qualname__', name)}"
            if inspect.isclass(obj):
                for p in check(qual, own_doc(obj), class_parameters(obj)):
                    out[qual] = p
                for mname, func, skip in methods(obj):
                    mqual = f"{qual}.{mname}"
                    for p in check(mqual, own_doc(func), parameters(func, skip)):
                        out[mqual] = p
            else:
                for p in check(qual, own_doc(obj), parameters(obj, False)):
                    out[qual] = p
    return out


def test_checked_modules_are_found():
    names = module_names()
    assert "forceimpedance.controllers.gains" in names
    assert "forceimpedance.reports.reproduce" in names
    assert not any(n.startswith(("forceimpedance.kernels", "forceimpedance.cli")) for n in names)


def test_section_parser():
    doc = inspect.cleandoc(
        """Summary.

        Parameters
        ----------
        x, y : float
            Two values [m].
        z
            Untyped.
        *args : float
            Extra.

        Returns
        -------
        w : float
            Not a parameter.
        """
    )
    assert documented_names(doc) == {"x", "y", "z", "args"}


def test_checker_flags_what_it_should():
    def undocumented(a, b):
        pass

    def partial(a, *args, b=1, **kwargs):
        """Summary.

        Parameters
        ----------
        a : float
            A value [m].
        """

    @dataclasses.dataclass
    class Record:
        x: float

    assert check("undocumented", own_doc(undocumented), parameters(undocumented, False))
    assert check("partial", own_doc(partial), parameters(partial, False)) == [
        "partial: Parameters section lacks b"
    ]

    def unitless(a, n):
        """Summary.

        Parameters
        ----------
        a : float
            A stiffness.
        n : int
            A count (not a quantity).
        """

    assert check("unitless", own_doc(unitless), parameters(unitless, False)) == [
        "unitless: no [unit] for a"
    ]
    assert own_doc(Record) is None  # the generated signature is not a docstring
    assert class_parameters(Record) == ["x"]


def test_public_api_has_numpydoc_docstrings():
    found = offenders()
    bad = sorted(p for q, p in found.items() if q not in PENDING)
    stale = sorted(PENDING - set(found))
    report = []
    if bad:
        report.append(f"{len(bad)} public definitions without a complete numpydoc docstring:")
        report += [f"  {p}" for p in bad]
    if stale:
        report.append("listed in PENDING but now documented (remove them from PENDING):")
        report += [f"  {q}" for q in stale]
    assert not report, "\n".join(report)

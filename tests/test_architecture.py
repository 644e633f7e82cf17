"""The layering rule of docs/architecture.md, checked on the source: every import of the
package (module level or inside a function) goes from a layer to a lower one, or within a
component; matplotlib only in plotting (and the command line, which selects its backend)."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

import forceimpedance

PKG = Path(forceimpedance.__file__).parent

# component -> layer; a component may import components of lower layers and itself only
LAYERS = {
    "errors": 0,
    "_validate": 0.5,
    "kernels": 1,
    "spatial": 1.5,
    "controllers": 2,
    "plants": 2,
    "laws": 2.5,
    "sim": 3,
    "analysis": 3,
    "robots": 3.5,
    "studies": 4,
    "plotting": 5,
    "reports": 6,
    "cli": 7,
}
ROOT_MAX = 3  # the package's __init__ re-exports the everyday API from layers <= 3
MATPLOTLIB_OK = {"plotting", "cli"}


def _component(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _imports(path: Path, module: str):
    """(line, imported module) for every import of the package in the file."""
    tree = ast.parse(path.read_text(), str(path))
    is_pkg = path.name == "__init__.py"
    base = module.split(".") if is_pkg else module.split(".")[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[: len(base) - (node.level - 1)]
                target = ".".join([*anchor, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            yield node.lineno, target
            for a in node.names:  # from forceimpedance import studies (a module, not a name)
                is_module = (PKG / a.name).is_dir() or (PKG / f"{a.name}.py").is_file()
                if target == "forceimpedance" and is_module:
                    yield node.lineno, f"forceimpedance.{a.name}"


def _modules():
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield path, ".".join(parts)


def test_every_component_has_a_layer():
    comps = {_component(m) for _, m in _modules()} - {""}
    assert comps <= set(LAYERS), comps - set(LAYERS)


def test_imports_run_one_way():
    bad = []
    for path, module in _modules():
        comp = _component(module)
        mine = LAYERS[comp] if comp else ROOT_MAX + 0.5
        for line, target in _imports(path, module):
            if target.split(".")[0] == "matplotlib" and comp not in MATPLOTLIB_OK:
                bad.append(f"{module}:{line} imports matplotlib")
            if not target.startswith("forceimpedance."):
                continue
            other = _component(target)
            if other == comp:
                continue
            theirs = LAYERS[other]
            if not theirs < mine:
                bad.append(f"{module}:{line} ({comp}, layer {mine}) imports {target} "
                           f"({other}, layer {theirs})")  # fmt: skip
    assert not bad, "\n".join(bad)


def test_the_checker_catches_a_violation(tmp_path):
    # the rule is enforced by the code above, so it must flag an upward import
    pkg = tmp_path / "forceimpedance" / "kernels"
    pkg.mkdir(parents=True)
    f = pkg / "x.py"
    f.write_text("def f():\n    from ..sim import onedof\n    import matplotlib\n")
    found = list(_imports(f, "forceimpedance.kernels.x"))
    assert [t for _, t in found] == ["forceimpedance.sim", "matplotlib"]
    assert LAYERS[_component("forceimpedance.sim")] > LAYERS["kernels"]


@pytest.mark.parametrize(
    "module",
    ["forceimpedance", "forceimpedance.sim.rcid", "forceimpedance.studies.compare",
     "forceimpedance.studies.sweep", "forceimpedance.studies.scenario"],
)  # fmt: skip
def test_library_import_leaves_matplotlib_alone(module):
    code = f"import sys, {module}; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_import_forceimpedance_loads_no_heavy_module_until_a_name_is_used():
    """``import forceimpedance`` loads its API on first use (PEP 562): numba, python-control,
    scipy and matplotlib stay unloaded (numba loads when a kernel first runs), and the
    first use of a name brings in what that name needs."""
    heavy = ("numba", "control", "scipy", "matplotlib")
    code = ("import sys, forceimpedance as fi\n"
            f"print(sorted(m for m in {heavy!r} if m in sys.modules))\n"
            "fi.Impedance; fi.analysis\n"
            "print('forceimpedance.analysis' in sys.modules, 'control' in sys.modules)\n"
            "imp = fi.paper_impedance(1)\n"
            "fi.analysis.closed_loop(imp, imp, 40.0, 2e6).from_xd\n"
            "print('control' in sys.modules)")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, analysis, after = out.stdout.split("\n")[:3]
    assert before == "[]"
    # fi.analysis (an AttributeError before the lazy API) loads the analysis, which loads
    # python-control only where a transfer function is built
    assert analysis == "True False"
    assert after == "True"


def test_no_backend_switch_anywhere():
    # python-control imports matplotlib (so the analysis does), but nothing of ours may
    # select a backend: a notebook user's choice survives importing every module
    code = (
        "import importlib, pkgutil, forceimpedance\n"
        "for m in pkgutil.walk_packages(forceimpedance.__path__, 'forceimpedance.'):\n"
        "    if not m.name.endswith('__main__'):\n"
        "        importlib.import_module(m.name)\n"
        "import matplotlib; print(matplotlib.get_backend())"
    )
    env = {**os.environ, "MPLBACKEND": "svg"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=env)  # fmt: skip
    assert out.stdout.strip().lower() == "svg"


BENCHMARKS = PKG.parent.parent / "benchmarks"


@pytest.mark.skipif(not BENCHMARKS.is_dir(), reason="not a checkout (no benchmarks/)")
def test_benchmarks_do_not_depend_on_the_tests():
    # a benchmark measures the library; what it shares with a test lives in the library
    # (the tests are not an installed package, and editing one must not change a figure)
    bad = []
    for path in sorted(BENCHMARKS.glob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            bad += [f"{path.name}:{node.lineno} imports {n}" for n in names
                    if n.split(".")[0] in ("tests", "conftest")]  # fmt: skip
            if (isinstance(node, ast.Attribute) and node.attr == "insert"
                    and ast.unparse(node.value) == "sys.path"):  # fmt: skip
                bad.append(f"{path.name}:{node.lineno} edits sys.path")
    assert not bad, "\n".join(bad)

"""Sphinx configuration of the forceimpedance documentation site.

Build (README, "Documentation"): ``python -m sphinx -W -b html docs docs/_build/html``.
The Markdown pages are read by MyST; the API reference by autodoc and numpydoc from the
docstrings; ``examples/`` is run by sphinx-gallery into ``auto_examples/``; the file format
reference ``formats.md`` is generated here from :mod:`forceimpedance.studies.schema` and
the metrics page ``metrics.md`` from :mod:`forceimpedance.studies.metric_registry` at
every build (neither is kept in git). ``stability.md`` and ``benchmarks.md`` are generated
by their commands (``fic stability-report``, ``fic compare``) and only included here.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # the gallery draws its figures off-screen

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "src"))  # the checkout's package, installed or not

import forceimpedance  # noqa: E402
from forceimpedance.studies import metric_registry, schema  # noqa: E402

# -- the generated format reference ----------------------------------------------------------
for _name, _page in (("formats.md", schema.markdown()), ("metrics.md", metric_registry.markdown())):
    _path = HERE / _name
    if not _path.exists() or _path.read_text() != _page:
        _path.write_text(_page)

# -- project -------------------------------------------------------------------------------
project = "forceimpedance"
author = "the forceimpedance authors"
copyright = "the forceimpedance authors, MIT licence"
release = forceimpedance.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "auto_examples/*.zip", "auto_examples/*.json", "**.codeobj.json"]  # fmt: skip
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
suppress_warnings = ["myst.header"]

# -- API reference -------------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc sections give types (with units)
numpydoc_show_class_members = False  # autodoc lists the members itself
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
add_module_names = False

# -- gallery -------------------------------------------------------------------------------
os.environ.pop("FORCEIMPEDANCE_EXAMPLES_QUICK", None)  # the site runs the full examples
sphinx_gallery_conf = {
    "examples_dirs": str(HERE.parent / "examples"),
    "gallery_dirs": str(HERE / "auto_examples"),
    "filename_pattern": r"plot_",
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "doc_module": ("forceimpedance",),
    "backreferences_dir": str(HERE / "api" / "_backrefs"),
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "download_all_examples": False,
    "plot_gallery": "True",
    # FORCEIMPEDANCE_DOCS_RERUN=1 (the docs-build test): run every example again, not only
    # the ones whose source changed since the last build
    "run_stale_examples": os.environ.get("FORCEIMPEDANCE_DOCS_RERUN") == "1",
}

# -- output --------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"forceimpedance {release}"
html_static_path: list[str] = []

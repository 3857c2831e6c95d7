"""Sphinx configuration of the backlash-envs documentation site.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (after ``pip install -e ".[docs]"``).
The env pages and the command-line reference are generated at build time from the code
(``docs/_ext``), the API reference from the docstrings (autodoc), the results from the files that
``python -m agents.experiments.readme_results`` pastes: nothing here restates the code by hand.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

project = "backlash-envs"
author = "the backlash-envs developers"
copyright = "2026, the backlash-envs developers"
release = "0.1.0"

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.mathjax", "sphinx.ext.viewcode", "sphinx.ext.intersphinx", "generated_pages"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
html_theme = "furo"
html_title = "backlash-envs"

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"
# Gymnasium's and SB3's docstrings describe their base classes (and use another format); ours only.
autodoc_inherit_docstrings = False
# Types the docstrings name but whose projects' inventories are not reachable offline.
nitpicky = False
intersphinx_mapping: dict[str, tuple[str, str | None]] = {}
suppress_warnings = ["myst.header"]

"""Sphinx configuration: Markdown pages (myst-parser), the API reference from the docstrings
(autodoc), and the column dictionary generated from :mod:`uamdac.columns` at build time.

Build with ``make docs`` (warnings are errors); the test suite builds it too."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from uamdac import __version__, columns  # noqa: E402

project = "uamdac"
author = "the uamdac contributors"
copyright = "2026, the uamdac contributors"
release = version = __version__

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.viewcode"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence"]
html_theme = "alabaster"
html_static_path: list[str] = []
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}


def escape_bars(app, what, name, obj, options, lines):
    """The docstrings write absolute values as ``|x − y|``, which reST reads as a
    substitution: escape every bar outside inline code."""
    for n, line in enumerate(lines):
        parts = line.split("``")
        lines[n] = "``".join(p if i % 2 else p.replace("|", "\\|") for i, p in enumerate(parts))


def setup(app):
    app.connect("autodoc-process-docstring", escape_bars)


# the column dictionary: one source in the code (uamdac/columns.py), rewritten here before the
# build reads it (committed too, so it reads on the forge; a test fails when it is stale)
page = HERE / "columns.md"
text = columns.markdown() + "\n"
if not page.is_file() or page.read_text() != text:
    page.write_text(text)

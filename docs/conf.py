"""Sphinx configuration of the vbi manual (``sphinx-build -W --keep-going -b html docs OUT``).

Pages are Markdown (MyST). The input reference, the command reference and the JSON Schemas
are generated from the code at every build by ``_ext/vbi_docs.py``. A new page is a new
``.md`` file: top-level pages of ``docs/`` are collected by a glob in ``index.md``, and so are
the pages of ``guide/``, ``howto/`` and ``theory/``.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS.parent))  # the vbi of this checkout

import vbi  # noqa: E402

project = "vbi"
author = "The vbi developers"
copyright = "the vbi developers, MIT licence"
release = vbi.__version__
version = release

extensions = ["myst_parser", "sphinx.ext.mathjax", "vbi_docs"]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_generated", "_ext", "README.md"]
html_extra_path = ["_generated"]  # schema/*.schema.json at the site's root
html_theme = "alabaster"
html_title = f"vbi {release}"
html_static_path: list[str] = []

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# every cross-reference is checked (-W turns a missing target into an error); external URLs
# are not fetched (CI may be offline)
nitpicky = False
suppress_warnings: list[str] = []

"""Sphinx configuration of the zeta-theory documentation.

The stack, and why: Sphinx is the standard documentation tool of scientific Python (numpy,
scipy, statsmodels), with autodoc for the API reference from the docstrings; myst-nb reads the
pages as Markdown (MyST), so the pages stay plain Markdown that reads well on GitHub too, and
renders the notebooks from their stored outputs without a Jupyter kernel or pandoc (nbsphinx would
need pandoc); napoleon reads the docstrings' NumPy-style sections. Build:
``sphinx-build -W --keep-going -b html docs docs/_build/html`` (``tests/test_docs_build.py`` runs
it with warnings as errors).
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # the checkout's packages, also when not installed
sys.path.insert(0, str(HERE / "_ext"))

import zeta_theory  # noqa: E402

project = "zeta-theory"
author = "the zeta-theory authors"
copyright = "the zeta-theory authors, MIT License"
release = zeta_theory.__version__
version = release

extensions = [
    "myst_nb",  # Markdown pages (it includes myst-parser) and notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    # a copy of MathJax 3 (shipped by the sphinx-mathjax-offline package) in _static/mathjax, with
    # mathjax_path pointing there: the formulas render offline, no CDN
    "sphinx-mathjax-offline",
    "zeta_docs",  # docs/_ext/zeta_docs.py: API pages, notebook pages, zeta-verify --help
]

source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints"]

# Markdown; smart quotes and ellipses, but no dashes: "--overlay" stays an option, not an en dash
smartquotes_action = "qe"
myst_enable_extensions = ["colon_fence", "dollarmath", "deflist"]
myst_heading_anchors = 3  # [text](page.md#a-heading) links

# notebooks: rendered from their stored outputs, never executed here (tests/test_notebooks.py does)
nb_execution_mode = "off"
nb_merge_streams = True

# API reference
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
napoleon_numpy_docstring = True
napoleon_google_docstring = False

html_theme = "furo"
html_title = f"zeta-theory {release}"
html_static_path: list[str] = []
napoleon_use_param = False  # types as plain text: "shape (..., n)" is not a cross-reference
napoleon_use_rtype = False

"""Sphinx configuration of granlmp's API reference, built from the docstrings.

    python -m sphinx -W -b html docs docs/_build/html     (the tests build it: tests/test_api_docs.py)
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1]))

project = "granlmp"
author = "the granlmp developers"
copyright = "2026, the granlmp developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
# docstrings follow numpydoc sections (Parameters, Returns, Raises)
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_ivar = True          # a dataclass's Attributes section as fields, not a second description of each
# numpydoc types are prose ("path", "float", "n_frames"), not cross-references to resolve
suppress_warnings = ["ref.python"]
# the optional packages a user may not have: their modules still document
autodoc_mock_imports = ["optuna", "distributed", "MDAnalysis", "lammps"]
nitpicky = False
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_title = "granlmp API reference"
# The package's __all__ re-exports its modules' names: each is documented once, in its own module.
autodoc_default_options["ignore-module-all"] = True
# The command line's entry module (python -m granlmp.cli) holds nothing to document.
exclude_patterns += ["api/granlmp.cli.__main__.rst"]


def _plain_text(app, what, name, obj, options, lines):
    """The docstrings are plain text with some reST roles (:func:`x`, ``code``) and numpydoc sections: |v| is
    an absolute value and a lone * a product, not reST substitutions and emphasis, and an indented block after
    a line that ends in a colon is a table or a formula, shown as it is (a literal block)."""
    import re

    for n, line in enumerate(lines):
        line = re.sub(r"(?<![\\|])\|(?!\|)", r"\\|", line)
        line = re.sub(r"(?<![*\\])\*(?![*])", r"\\*", line)
        lines[n] = line
    for n in range(len(lines) - 2):
        line = lines[n].rstrip()
        indent = len(line) - len(line.lstrip())
        if (line.endswith(":") and not line.endswith("::") and not lines[n + 1].strip() and lines[n + 2].strip()
                and len(lines[n + 2]) - len(lines[n + 2].lstrip()) > indent):
            lines[n] = line + ":"


def setup(app):
    app.connect("autodoc-process-docstring", _plain_text, priority=100)   # before napoleon reads the sections
    app.connect("autodoc-skip-member", lambda app, what, name, obj, skip, options:
                True if name == "__main__" else None)

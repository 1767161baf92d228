"""The API reference builds from the docstrings with Sphinx, warnings as errors (docs/conf.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sphinx")
ROOT = Path(__file__).parents[1]


def test_the_api_reference_builds_without_a_warning(tmp_path):
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-j", "2", "-b", "html", "-d",
                           str(tmp_path / "doctrees"), str(ROOT / "docs"), str(tmp_path / "html")],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    pages = {p.name for p in (tmp_path / "html" / "api").glob("*.html")}
    # every layer, and the modules a user calls first
    for module in ("granlmp.model", "granlmp.physics.hertz", "granlmp.engines", "granlmp.io.series",
                   "granlmp.analysis.comparison", "granlmp.studies.sweep", "granlmp.studies.optimize",
                   "granlmp.plots.animation", "granlmp.cli"):
        assert f"{module}.html" in pages, module
    text = (tmp_path / "html" / "api" / "granlmp.physics.hertz.html").read_text(encoding="utf-8")
    assert "contact_time_s" in text and "2.86827" in text    # a method and its docstring's formula

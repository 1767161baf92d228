"""The README's examples are real: its scene file parses to the preset it names."""

from __future__ import annotations

import re
from pathlib import Path

from granlmp import RunSettings, preset
from granlmp.scene import load

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_scene_file_is_the_heterogeneous_preset(tmp_path):
    block = re.search(r"```toml\n(.*?)```", README.read_text(), re.S).group(1)
    path = tmp_path / "scene.toml"
    path.write_text(block)
    scene, settings = load(path)
    assert scene == preset("paper-heterogeneous")
    assert settings == RunSettings()


def test_readme_commands_match_ci():
    ci = (README.parent / ".ci" / "run").read_text()
    test_command = 'pip install ".[test]" && python -m pytest'
    assert test_command in README.read_text() and test_command in ci

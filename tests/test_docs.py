"""The README's examples are real: its scene file parses to the preset it names."""

from __future__ import annotations

import re
from pathlib import Path

from granlmp import RunSettings, preset
from granlmp.model import load

README = Path(__file__).resolve().parent.parent / "README.md"


def toml_blocks() -> list[str]:
    return re.findall(r"```toml\n(.*?)```", README.read_text(), re.S)


def test_readme_scene_file_is_the_heterogeneous_preset(tmp_path):
    block = next(b for b in toml_blocks() if b.startswith('name = "paper-heterogeneous"'))
    path = tmp_path / "scene.toml"
    path.write_text(block)
    scene, settings = load(path)
    assert scene == preset("paper-heterogeneous")
    assert settings == RunSettings()


def test_readme_commands_match_ci():
    ci = (README.parent / ".ci" / "run").read_text()
    test_command = 'pip install ".[test]" && python -m pytest'
    assert test_command in README.read_text() and test_command in ci


def test_readme_python_example_runs(tmp_path, lammps_module):
    import subprocess
    import sys

    code = re.search(r"```python\n(.*?)```", README.read_text(), re.S).group(1)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "peak transmitted force" in r.stdout
    assert (tmp_path / "runs" / "mine" / "series.h5").is_file()
    assert (tmp_path / "runs" / "mine-ref" / "series.h5").is_file()
    assert "energy attenuation" in r.stdout
    assert (tmp_path / "runs" / "mine" / "figures" / "velocities.png").is_file()
    assert (tmp_path / "runs" / "mine" / "overlay.png").is_file()


def test_readme_sweep_file_is_a_valid_sweep(tmp_path):
    from granlmp.studies.sweep import load_sweep

    block = next(b for b in toml_blocks() if "[[grid]]" in b)
    path = tmp_path / "sweep.toml"
    path.write_text(block)
    sweep = load_sweep(path)
    assert len(sweep.points) == 2 * 2 * 1 + 1     # the grid's 4 and one explicit point

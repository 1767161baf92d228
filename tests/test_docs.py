"""The README's examples are real: its scene file parses to the preset it names."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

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


# ----- the section "Beyond the paper": scene-file fragments and the builders' example
SCENE_BLOCK_START = 'name = "paper-heterogeneous"'


def fragment_blocks() -> list[str]:
    """The README's TOML blocks that are neither the sweep file nor the scene file: parts of a scene file."""
    return [b for b in toml_blocks() if not b.startswith(SCENE_BLOCK_START) and "[[grid]]" not in b]


def completed(fragment: dict, base: dict) -> dict:
    """The README's convention: a fragment's tables replace the scene file's of the same name whole, and its
    [materials.X] and [kinds.X] tables add materials and kinds to the scene file's."""
    import copy

    data = copy.deepcopy(base)
    for key, value in fragment.items():
        if key in ("materials", "kinds"):
            data[key].update(value)
        else:
            data[key] = value
    return data


def test_readme_scene_fragments_load_and_prepare(tmp_path):
    """Every scene-file fragment of the README, completed with the README's scene file, is a valid scene whose
    beads can be placed; the CSV block is the bead file a fragment names."""
    import tomllib

    import tomli_w

    from granlmp import prepare

    text = README.read_text()
    base = tomllib.loads(next(b for b in toml_blocks() if b.startswith(SCENE_BLOCK_START)))
    for csv in re.findall(r"```csv\n(.*?)```", text, re.S):
        (tmp_path / "beads.csv").write_text(csv)
    fragments = fragment_blocks()
    assert len(fragments) >= 8      # N chains, hexagonal, bead list, bead file, impact, striker, damping, load
    names, layouts = [], set()
    for block in fragments:
        fragment = tomllib.loads(block)
        path = tmp_path / f"{fragment['name']}.toml"
        path.write_text(tomli_w.dumps(completed(fragment, base)))
        scene, _ = load(path)
        assert scene.name == fragment["name"] and scene != preset("paper-heterogeneous")
        prepare(scene)   # overlaps, floating beads and a precompression without equilibrium are refused here
        names.append(scene.name)
        layouts.add(type(scene.layout).__name__)
    assert len(set(names)) == len(names)
    assert layouts == {"ChannelLayout", "HexagonalLayout", "ListedLayout"}


def test_readme_builders_example_runs(tmp_path):
    """The Python example of the section (the second python block): builders, a layout figure and a short
    RK4 run of a damped scene, no LAMMPS."""
    import subprocess
    import sys

    code = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)[1]
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "static state balanced to" in r.stdout and "of E0" in r.stdout
    assert "['chain', 'striker']" in r.stdout
    assert (tmp_path / "three-chains.png").is_file()
    assert (tmp_path / "runs" / "damped" / "series.h5").is_file()


def test_citation_file_names_the_software_and_the_paper():
    import tomllib

    import yaml

    cff = yaml.safe_load((README.parent / "CITATION.cff").read_text(encoding="utf-8"))
    project = tomllib.loads((README.parent / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["version"] == project["version"] and cff["license"] == project["license"] == "MIT"
    assert (README.parent / "LICENSE").read_text().startswith("MIT License")
    (paper,) = cff["references"]
    seed = README.parent.parent / "shared" / "seed" / "000_6f043378bd3776a7.txt"
    if not seed.is_file():
        pytest.skip("the source paper (../shared/seed) is not beside the checkout")
    assert seed.read_text(encoding="utf-8").startswith(f"doi:{paper['doi']}")   # the paper's own first line
    assert paper["year"] == 2023 and paper["doi"] in README.read_text()


def test_the_mitigation_readme_is_what_its_report_writes_from_the_summary():
    """validation/sweep_mitigation/README.md's numbers come from its summary.csv, by its report.py."""
    import importlib.util

    root = Path(__file__).parents[1] / "validation" / "sweep_mitigation"
    spec = importlib.util.spec_from_file_location("mitigation_report", root / "report.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    assert report.report(report.load(root / "summary.csv")) == (root / "README.md").read_text(encoding="utf-8")

"""Every script of examples/ runs as a user runs it (a fresh process, from the repository root), on a short run,
and writes what it says it writes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))


def test_every_example_is_listed_in_its_readme():
    readme = (ROOT / "examples" / "README.md").read_text(encoding="utf-8")
    assert EXAMPLES and all(f"]({path.name})" in readme for path in EXAMPLES)


@pytest.mark.parametrize("script, tau_end, expect", [
    ("01_paper.py", 40, ["paper-homogeneous: dt", "checked against the reference", "paper-heterogeneous (lammps)"]),
    ("02_own_scene.py", 60, ["three-chains-aluminium: 81 beads", "RK4 at dt", "scene file:"]),
    ("03_sweep.py", 40, ["engine fastest for tol 0.001", "12 point(s) done now", "figure:"]),
    ("04_dem_vs_reference.py", 40, ["max |dv| / V0, chain beads", "LAMMPS dt"]),
    ("05_driven_band_gap.py", 2000, ["acoustic band up to", "in the gap the amplitude falls", "figure:"]),
], ids=lambda v: v if isinstance(v, str) else None)
def test_the_example_runs_and_writes_its_outputs(script, tau_end, expect, tmp_path):
    assert (ROOT / "examples" / script) in EXAMPLES
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, str(ROOT / "examples" / script), "--out", str(out), "--tau-end",
                           str(tau_end)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    for text in expect:
        assert text in done.stdout, (text, done.stdout[-2000:])
    pngs = list(out.rglob("*.png"))
    assert pngs and all(p.stat().st_size > 10_000 for p in pngs)
    if script == "02_own_scene.py":   # the scene file it writes runs as it is
        from granlmp.model import load
        scene, settings = load(out / "my-scene.toml")
        assert scene.name == "three-chains-aluminium" and settings.tau_end == tau_end

"""`granlmp stress` on small scenes: each study runs, finds what it should, and writes its table and plots."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import pytest

from granlmp import chain_1d, two_chain
from granlmp.cli import main
from granlmp.plots.studies import stability_maps
from granlmp.studies import stress

from figures import assert_drawn


@pytest.fixture(scope="module")
def small_het():
    """Two chains of 2 heavy coupled + 2 light + 2 heavy beads: a light kind and coupling beads."""
    return two_chain([("heavy", 2, True), ("light", 2, False), ("heavy", 2, False)], v0_bar=1e-4, name="small-het")


def test_dt_study_finds_the_instability_of_both_engines(lammps_module):
    points = stress.dt_study(chain_1d(n=5), 20.0, report=lambda m: None)
    summary = stress.summarize_points(points)
    for engine in stress.ENGINES:
        runs = [p for p in points if p.engine == engine]
        assert runs[-1].status == "unstable", f"{engine} never blew up: {[(p.dt_tau, p.status) for p in runs]}"
        errors = [p.error_heavy for p in runs if math.isfinite(p.error_heavy)]
        # measured on chain_1d(5) to tau 20: LAMMPS 1.7e-7 (dt 0.005) -> 0.12 (dt 4); rk4 2.1e-10 -> 0.14 (dt 8)
        assert errors[0] < 1e-4 and errors[-1] > 100 * errors[0]
        assert summary[f"{engine}_largest_accurate_dt_tau"] <= summary[f"{engine}_largest_stable_dt_tau"]
        assert summary[f"{engine}_largest_stable_dt_tau"] < summary[f"{engine}_first_unstable_dt_tau"]
    # LAMMPS velocity Verlet: error ~ dt^2 on the smallest steps (measured 2.00: 6.67e-7, 2.67e-6 at dt 0.01, 0.02;
    # the band is +-10 %)
    lam = [p for p in points if p.engine == "lammps"][:3]
    order = math.log(lam[2].error_heavy / lam[1].error_heavy) / math.log(lam[2].dt_tau / lam[1].dt_tau)
    assert 1.8 < order < 2.2


def test_v0_study_covers_the_overlaps(lammps_module, tmp_path):
    points = stress.v0_study(chain_1d(n=5), 20.0, v0_bars=(1e-5, 1e-3), report=lambda m: None)
    assert [p.name for p in stability_maps(stress.StressResult("c", points), {}, tmp_path, "c", stress.ACCURATE)] == ["c-v0.png"]
    from granlmp.engines import fixed_step_engines

    assert len(points) == 2 * len(fixed_step_engines()) * 2   # 2 V0 x the fixed-step engines x (fixed, tol) dt
    rk4_fixed = {p.v0_bar: p for p in points if p.engine == "rk4" and p.dt_choice == "fixed"}
    # Hertz: the overlap grows as V0^(4/5), exactly for the same dimensionless motion; what remains is the sampling
    # of the largest overlap on frames: measured 2.7e-4 off (validation/stability/chain-1d.csv, 20 beads: 3.5e-3)
    ratio = rk4_fixed[1e-3].max_overlap_r1 / rk4_fixed[1e-5].max_overlap_r1
    assert ratio == pytest.approx(100 ** 0.8, rel=0.01)
    tol_runs = [p for p in points if p.dt_choice.startswith("tol") and p.engine == "lammps"]
    # 1e-3 = v0_study's default tol: the dt it picks must deliver it (measured 4.9e-4)
    assert len(tol_runs) == 2 and all(p.status == "ok" and p.error_heavy <= 1e-3 for p in tol_runs)


def test_mass_study_follows_the_lightest_bead(small_het, lammps_module, tmp_path, saved_figures):
    points = stress.mass_study(small_het, 30.0, engines=("lammps",), ratios=(1.0, 0.01), report=lambda m: None)
    paths = stability_maps(stress.StressResult("small-het", points), {}, tmp_path, "small-het", stress.ACCURATE)
    assert [p.name for p in paths] == ["small-het-mass.png"]
    assert_drawn(saved_figures[paths[0]], paths[0].name)   # its curves are drawn (tests/figures.py)
    labels = {p.dt_choice for p in points}
    assert any(label.startswith("light beads smaller") for label in labels)
    assert any(label.startswith("coupling beads lighter") for label in labels)
    for label in labels:
        stable = {}
        for p in points:
            if p.dt_choice == label and p.status == "ok":
                stable[p.mass_ratio] = max(stable.get(p.mass_ratio, 0.0), p.dt_tau)
        assert stable[0.01] < stable[1.0], label   # lighter beads need a smaller dt


def test_cli_writes_table_and_plots(tmp_path, capsys, saved_figures):
    # in this process (as test_bench does), so that the figures behind the PNGs can be looked at
    assert main(["stress", "chain-1d", "--studies", "dt,long", "--tau-end", "20", "--long-tau-end", "200",
                 "--out", str(tmp_path / "s"), "--quiet"]) == 0
    stdout = capsys.readouterr().out
    assert "largest stable dt" in stdout and "energy drift to tau = 200" in stdout
    data = json.loads((tmp_path / "s" / "chain-1d.json").read_text())
    assert {p["study"] for p in data["points"]} == {"dt", "long"}
    with open(tmp_path / "s" / "chain-1d.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == len(data["points"])   # one row a point
    for name in ("chain-1d-dt.png", "chain-1d-long.png"):
        path = tmp_path / "s" / name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert_drawn(saved_figures[path], name)


@pytest.mark.parametrize("args, message", [
    (["--studies", "dt,heat"], "--studies must be chosen from dt, v0, mass, long; got heat"),
    (["--engines", "gromacs"], "--engines must be chosen from lammps, rk4, verlet (the stress studies sweep the timestep); got gromacs"),
    (["--tau-end", "-1"], "--tau-end must be a finite number > 0"),
    (["--long-tau-end", "nan"], "--long-tau-end must be a finite number > 0"),
])
def test_cli_refusals(tmp_path, args, message):
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "stress", "chain-1d", *args, "--out",
                        str(tmp_path / "s")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()

"""`granlmp bench` on a tiny sweep: its rows, files and failed points (no timing is asserted)."""

from __future__ import annotations

import csv
import json
import math

import pytest

from granlmp.studies.bench import BenchConfig
from granlmp.cli import main
from granlmp.errors import SettingsError

pytestmark = pytest.mark.usefixtures("lammps_module")


def test_tiny_sweep_writes_csv_json_png(tmp_path, capsys):
    out = tmp_path / "bench"
    # dt 8 tau is half a contact time of chain-1d: velocity Verlet blows up, recorded, not raised
    assert main(["bench", "chain-1d", "--tau-end", "40", "--lammps-dt", "0.025,0.05,8", "--rk4-dt", "0.1",
                 "--rtol", "1e-6", "--repeats", "2", "--out", str(out), "--quiet"]) == 0
    stdout = capsys.readouterr().out
    assert "lammps dt_tau 0.025" in stdout and "failed" in stdout
    with open(out / "chain-1d.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["method"], float(r["value"])) for r in rows] == [
        ("lammps", 0.025), ("lammps", 0.05), ("lammps", 8.0), ("rk4", 0.1), ("dop853", 1e-6)]
    by = {(r["method"], float(r["value"])): r for r in rows}
    assert by[("lammps", 8.0)]["status"] == "failed" and "unstable" in by[("lammps", 8.0)]["reason"]
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 4
    for r in ok:
        assert float(r["time_min_s"]) <= float(r["time_median_s"]) <= float(r["time_max_s"])
        assert 0 < float(r["max_dv_heavy"]) <= float(r["max_dv_all"]) < 1
        assert r["repeats"] == "2"
    # velocity Verlet is second order: halving dt divides its error by about 4
    ratio = float(by[("lammps", 0.05)]["max_dv_heavy"]) / float(by[("lammps", 0.025)]["max_dv_heavy"])
    assert 3 < ratio < 5
    assert float(by[("lammps", 0.025)]["error_constant"]) > 0
    data = json.loads((out / "chain-1d.json").read_text())
    assert data["scene"] == "chain-1d" and len(data["points"]) == 5
    assert data["machine"]["nproc"] >= 1 and data["truth"]["dt_tau"] < 0.025
    assert data["verlet_error_constant"]["curve_tau_end_over_tref_and_C"]
    assert math.isclose(data["config"]["tau_end"], 40.0)
    assert (out / "chain-1d.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_empty_lists_skip_methods(tmp_path):
    out = tmp_path / "b"
    assert main(["bench", "chain-1d", "--tau-end", "5", "--lammps-dt", "", "--rk4-dt", "0.1", "--rtol", "",
                 "--repeats", "1", "--out", str(out), "--quiet"]) == 0
    with open(out / "chain-1d.csv", newline="") as f:
        assert [r["method"] for r in csv.DictReader(f)] == ["rk4"]


@pytest.mark.parametrize("args", [["--repeats", "0"], ["--lammps-dt", "0.01,x"], ["--rtol", "2"],
                                  ["--rk4-dt", "-0.1"], ["--tau-end", "nan"]])
def test_bad_bench_options_are_one_line_exit_2(args, tmp_path, capsys):
    assert main(["bench", "chain-1d", "--out", str(tmp_path / "b"), "--quiet", *args]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert not (tmp_path / "b").exists()


def test_config_validates():
    with pytest.raises(SettingsError):
        BenchConfig(repeats=0)
    with pytest.raises(SettingsError):
        BenchConfig(lammps_dt_tau=(0.01, math.inf))

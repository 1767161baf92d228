"""`granlmp bench` on a tiny sweep: its rows, files and failed points (no timing is asserted)."""

from __future__ import annotations

import csv
import json
import math
import os

import pytest

from anchors import contact_time_s, e_star

from granlmp.studies.bench import BenchConfig
from granlmp.cli import main
from granlmp.errors import SettingsError

pytestmark = pytest.mark.usefixtures("lammps_module")


def test_tiny_sweep_writes_csv_json_png(tmp_path, capsys):
    out = tmp_path / "bench"
    # dt 8 tau is half a contact time of chain-1d (Johnson: t_c = 15.39 tau; validation/stability/chain-1d.csv:
    # dt/t_c = 0.52 is unstable): velocity Verlet blows up, recorded, not raised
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
        # < 1e-3 V0: measured <= 1.9e-5 here (lammps dt 0.05, dop853 rtol 1e-6); Verlet at dt 0.05 on chain-1d
        # errs 7.8e-5 V0 even to tau 224 (validation/stability/chain-1d.csv)
        assert 0 < float(r["max_dv_heavy"]) <= float(r["max_dv_all"]) < 1e-3
        assert r["repeats"] == "2"
    # velocity Verlet is second order: halving dt divides its error by about 4 (measured 4.00 here; 4.00-4.04 per
    # halving in validation/reference.md)
    ratio = float(by[("lammps", 0.05)]["max_dv_heavy"]) / float(by[("lammps", 0.025)]["max_dv_heavy"])
    assert 3.6 < ratio < 4.4
    # C = max_dv_heavy / (dt / t_c)^2 with t_c the heavy-heavy collision at V0 (Johnson's formula, exact factor:
    # tests/anchors.py; 15.388 tau); rel 1e-4: the CSV prints 6 digits
    steel_e, steel_nu, rho, r1 = 193e9, 0.3, 7930.0, 0.0125    # SPEC sec. 2
    m = 4.0 / 3.0 * math.pi * r1**3 * rho
    sqrt_zeta = math.sqrt(steel_e / (2 * math.sqrt(2) * math.pi * rho * r1**2 * (1 - steel_nu**2)))  # SPEC eq. 5
    tc_tau = contact_time_s(m / 2, r1 / 2, e_star(steel_e, steel_nu, steel_e, steel_nu), 1e-4 * sqrt_zeta * r1) \
        * sqrt_zeta
    for dt in (0.025, 0.05):
        row = by[("lammps", dt)]
        assert float(row["error_constant"]) == pytest.approx(float(row["max_dv_heavy"]) / (dt / tc_tau) ** 2, rel=1e-4)
    data = json.loads((out / "chain-1d.json").read_text())
    assert data["scene"] == "chain-1d" and len(data["points"]) == 5
    # the cores this process may use (granlmp/machine.py); the truth must be finer than the finest dt benchmarked
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert data["machine"]["nproc"] == cores and data["truth"]["dt_tau"] < 0.025
    assert data["contact_time_tau"] == pytest.approx(tc_tau, rel=1e-12)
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

"""`granlmp reference` and `granlmp compare`: metrics on known answers, the CLI, refusals."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from granlmp import RunSettings, Series, chain_1d, preset, run_reference
from granlmp.analysis.comparison import common_frames, compare, peak
from granlmp.engines.motion import series_from_motion


def cli(cwd, *args):
    return subprocess.run([sys.executable, "-m", "granlmp.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_peak_of_a_sampled_pulse():
    """A Gaussian pulse of height 80 N at tau = 37.3 sampled every 0.5 tau: the parabola finds it."""
    tau = np.arange(0, 100, 0.5)
    f = 80.0 * np.exp(-((tau - 37.3) / 6.0) ** 2)
    value, when = peak(tau, f)
    # measured: the parabola is 9.7e-6 low and 2.5e-4 tau off; the raw frame (37.5) is 1.1e-3 low
    assert value == pytest.approx(80.0, rel=2e-4)
    assert when == pytest.approx(37.3, abs=2e-3)
    assert max(f) < 80.0 * (1 - 1e-3)  # the raw frames miss the peak by more


def test_common_frames_of_nested_grids():
    scene = chain_1d(n=5)
    a = run_reference(scene, None, RunSettings(tau_end=10.0, frame_every_tau=0.5), method="rk4")
    b = run_reference(scene, None, RunSettings(tau_end=10.0, frame_every_tau=0.1), method="rk4")
    ia, ib = common_frames(a, b)
    # tau 0..10 every 0.5 tau: 10 / 0.5 + 1 = 21 frames, all on b's 0.1-tau grid
    assert len(ia) == 21 and np.allclose(a.tau[ia], b.tau[ib])
    c = compare(a, b)
    # exact: both runs take the same RK4 steps (default dt_tau 0.01); only the frame stride differs, so shared
    # frames hold the same doubles
    assert c.max_dv_all == 0.0 and c.peak_force_rel_error == 0.0


def test_compare_a_series_with_a_perturbed_copy():
    scene = preset("chain-1d")
    a = run_reference(scene, None, RunSettings(tau_end=200.0, frame_every_tau=0.5), method="rk4")
    b = series_from_motion(a.prepared, "synthetic", a.dt_s, a.frame_stride, a.time_s, a.vx.copy(), a.vy, a.ux,
                           a.uy, wall_force={"right": a.wall_force["right"] * 1.01})
    col = scene.bead_position(1, 7)
    b.vx[:, col] += 3e-3 * scene.v0_m_s
    c = compare(b, a)
    assert c.max_dv_heavy == pytest.approx(3e-3, rel=1e-9)
    assert c.worst_bead == "1:7"
    assert c.peak_force_rel_error == pytest.approx(0.01, rel=1e-9)
    assert c.arrival_shift_tau == pytest.approx(0.0, abs=1e-9)
    assert math.isnan(c.max_dv_light)


@pytest.mark.usefixtures("lammps_module")
def test_reference_and_compare_cli(tmp_path):
    assert cli(tmp_path, "reference", "chain-1d", "--tau-end", "5", "--out", "ref").returncode == 0
    r = cli(tmp_path, "run", "chain-1d", "--tau-end", "5", "--dt", "0.01", "--out", "lmp", "--quiet")
    assert r.returncode == 0, r.stderr
    ref = Series.from_h5(tmp_path / "ref" / "series.h5")
    # the reference CLI's default rtol, DOP853_RTOL (granlmp/engines/reference/integrators.py; SPEC sec. 4: the
    # ground truth is at rtol <= 1e-10)
    assert ref.engine == "reference-dop853" and ref.attrs["rtol"] == 1e-12
    assert (tmp_path / "ref" / "scene.toml").is_file()
    r = cli(tmp_path, "compare", "lmp/series.h5", "ref/series.h5", "--json", "--plot", "cmp.png",
            "--beads", "1:1,1:5")
    assert r.returncode == 0, r.stderr
    metrics = json.loads(r.stdout)
    assert metrics["engine_a"] == "lammps" and metrics["engine_b"] == "reference-dop853"
    # measured 2.4e-7 V0 (chain-1d, tau 5, dt 0.01); 3.1e-6 to tau 224 (validation/stability/chain-1d.csv)
    assert 0 < metrics["max_dv_heavy"] < 1e-5
    # the lines are drawn: measured 67 kB; the same three axes empty (grid, labels, title) save as 29 kB PNG and
    # a blank canvas of that size as 7 kB (plots.overlay's 9 x 8 in at DPI 130)
    assert (tmp_path / "cmp.png").stat().st_size > 40_000
    r = cli(tmp_path, "compare", "lmp/series.h5", "ref/series.h5")
    assert "max |dv| / V0, heavy beads" in r.stdout


def test_compare_refusals(tmp_path):
    for name, args in (("a", ["chain-1d", "--tau-end", "5"]), ("b", ["chain-1d", "--tau-end", "6"]),
                       ("c", ["chain-1d", "--tau-end", "5", "--frame-every", "0.3"])):
        assert cli(tmp_path, "reference", *args, "--method", "rk4", "--out", name).returncode == 0
    two = chain_1d(n=3)
    run_reference(two, tmp_path / "d", RunSettings(tau_end=5.0), method="rk4")
    for other, message in (("b", "time grids differ"), ("c", "time grids differ"), ("d", "different scenes"),
                           ("missing", "cannot read")):
        r = cli(tmp_path, "compare", "a/series.h5", f"{other}/series.h5")
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert message in r.stderr and "Traceback" not in r.stderr
    for bad in (["--method", "euler"], ["--rtol", "0"], ["--rtol", "nan"]):
        r = cli(tmp_path, "reference", "chain-1d", "--tau-end", "1", "--out", "x", *bad)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not (tmp_path / "x").exists()
    r = cli(tmp_path, "compare", "a/series.h5", "a/series.h5", "--plot", "p.png", "--beads", "1:99")
    assert r.returncode == 2 and "no bead 99" in r.stderr

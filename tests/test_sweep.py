"""Sweeps: sweep-file validation, state-point hashes, stop and restart, failures, Dask.

The runs are short (tau_end 5-20, a few beads) and use real LAMMPS; the
stop-and-restart tests signal a real ``granlmp sweep`` process.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import granlmp
from granlmp import cli
from granlmp.studies import sweep as sw
from granlmp.errors import SweepError
from granlmp.model import RunSettings, Scene

from figures import assert_drawn
from processes import sigint_as_in_a_terminal

SMALL = """
base = "chain-1d"
[run]
tau_end = 30
frame_every_tau = 1.0
[[grid]]
"v0_bar" = [1e-4, 2e-4]
"layout.segments.0.count" = [4, 6]
"""


def _write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _cli(*args, timeout=300, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granlmp.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, **kw)


def _events(out: Path) -> list[dict]:
    path = out / sw.EVENTS_FILE
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def _done_records(out: Path) -> dict[str, int]:
    """hash -> inode of its result record, for every point that has one."""
    return {p.parent.name: p.stat().st_ino for p in (out / sw.POINTS_DIR).glob(f"*/{sw.RESULT_FILE}")}


# --------------------------------------------------------------------------- the sweep file

def test_grid_and_points_resolve_to_validated_state_points(tmp_path):
    path = _write(tmp_path, """
base = "paper-heterogeneous"
[run]
tau_end = 20
[[grid]]
"kinds.light.radius_over_r1" = [0.3, 0.5]
[grid."layout.segments"]
paper = [{kind = "heavy", count = 7, coupled = true}, {kind = "light", count = 6},
         {kind = "heavy", count = 5}, {kind = "heavy", count = 5, coupled = true}]
[[points]]
"layout.segments" = {homogeneous = [{kind = "heavy", count = 20, coupled = true}]}
"kinds.light.radius_over_r1" = 0.3
[[points]]
"layout.segments" = {homogeneous = [{kind = "heavy", count = 20, coupled = true}]}
"kinds.light.radius_over_r1" = 0.5
""")
    s = sw.load_sweep(path)
    # The homogeneous layout uses no light bead: its two points are one state point.
    assert len(s.points) == 3 and s.duplicates == 1
    assert s.parameters == ("kinds.light.radius_over_r1", "layout.segments")
    radii = [p.state["scene"]["kinds"]["light"]["radius_m"] for p in s.points[:2]]
    assert radii == pytest.approx([0.3 * 0.0125, 0.5 * 0.0125])
    assert s.points[0].parameters["layout.segments"] == "paper"
    assert "light" not in s.points[2].state["scene"]["kinds"]
    assert s.points[2].state["run"]["tau_end"] == 20.0
    assert Scene.from_dict(s.points[0].state["scene"]).layout.chain_length(1) == 23
    assert s.points[0].state["engine"] == {"name": "lammps"}


def test_paths_aliases_tol_and_engines(tmp_path):
    s = sw.load_sweep(_write(tmp_path, """
base = "chain-1d"
engine = "reference"
method = "rk4"
[[points]]
v0_m_s = 0.5
"run.tol" = 1e-4
"run.tau_end" = 50
"layout.segments.0.count" = 7
[[points]]
"engine" = "lammps"
"run.dt_tau" = 0.02
"""))
    first, second = (p.state for p in s.points)
    assert first["scene"]["excitation"] == {"chain": 1, "index": 1, "v0_m_s": 0.5}   # v0_bar gone
    assert first["scene"]["layout"]["segments"][0]["count"] == 7
    # run.tol reaches the run: the dt is the one the tolerance gives on the frame grid (measured 0.0625), not the
    # default dt_tau
    from granlmp.physics.timestep import dt_for_tolerance, on_frame_grid
    expected_dt = on_frame_grid(dt_for_tolerance(Scene.from_dict(first["scene"]), 1e-4, 50.0),
                                RunSettings().frame_every_tau)
    assert first["run"]["tol"] == 1e-4 and first["run"]["dt_tau"] == expected_dt != RunSettings().dt_tau
    assert first["engine"] == {"name": "reference", "method": "rk4"}
    # the lammps point may not inherit the reference's method
    with pytest.raises(SweepError, match="applies to engine"):
        sw.sweep_from_dict({"base": "chain-1d", "engine": "lammps", "method": "rk4"})
    assert second["run"]["dt_tau"] == 0.02


def test_engines_by_their_registry_names_are_the_older_spelling():
    """engine = "rk4" / "dop853" (the registry's names) and engine = "reference" with method = ... (sweep files
    of before) are one state point: the same hash, so existing sweep directories keep their finished points."""
    for name in ("rk4", "dop853"):
        new = sw.sweep_from_dict({"base": "chain-1d", "engine": name})
        old = sw.sweep_from_dict({"base": "chain-1d", "engine": "reference", "method": name})
        assert new.points[0].hash == old.points[0].hash
    dop = sw.sweep_from_dict({"base": "chain-1d", "engine": "dop853", "rtol": 1e-9}).points[0].state["engine"]
    assert dop == {"name": "reference", "method": "dop853", "rtol": 1e-9}
    with pytest.raises(SweepError, match="rtol applies to the engine dop853 only"):
        sw.sweep_from_dict({"base": "chain-1d", "engine": "rk4", "rtol": 1e-9})
    with pytest.raises(SweepError, match="engine 'gromacs' is not valid. Please choose one of: lammps, rk4, verlet, dop853"):
        sw.sweep_from_dict({"base": "chain-1d", "engine": "gromacs"})


@pytest.mark.parametrize("text, message", [
    ("base = 'chain-1d'\nbogus = 1\n", "'bogus' is not a valid key of a sweep file. Please choose from: name, base"),
    ("[[grid]]\nv0_bar = [1e-4]\n", "missing key 'base'"),
    ("base = 'no-such-scene'\n", "neither a preset"),
    ("base = 'chain-1d'\n[[grid]]\n'kinds.hevy.radius_m' = [0.01]\n",
     "'hevy' is not a valid key of kinds. Please choose from: heavy"),
    ("base = 'chain-1d'\n[[grid]]\n'kinds.heavy.radius' = [0.01]\n", "radius_m, radius_over_r1"),
    ("base = 'chain-1d'\n[[grid]]\n'colour' = [1]\n", "'colour' is not a valid parameter. Please choose from:"),
    ("base = 'chain-1d'\n[[grid]]\n'run.steps' = [1]\n", "Please choose from: dt_tau, tau_end, frame_every_tau, tol"),
    ("base = 'chain-1d'\n[[grid]]\n'layout.segments.3.count' = [1]\n", "0-based position 0..0"),
    ("base = 'chain-1d'\n[[grid]]\nv0_bar = []\n", "non-empty list"),
    ("base = 'chain-1d'\n[[grid]]\n'kinds.heavy' = [1]\n", "is a table; vary one of its keys"),
    ("base = 'chain-1d'\nengine = 'gromacs'\n", "engine 'gromacs' is not valid"),
    # a scene that cannot be built: found before anything runs, and the point is named
    ("base = 'paper-heterogeneous'\n[[grid]]\n'kinds.light.radius_over_r1' = [0.5, 1.5]\n",
     "point 2 (kinds.light.radius_over_r1 = 1.5)"),
    ("base = 'chain-1d'\n[run]\ndt_tau = -1\n", "dt_tau must be > 0"),
    # what the engine refuses at the start of a run is refused for every point before any runs: 1e10 steps
    # (tau_end / dt_tau) are more than one LAMMPS run command takes (2^31 - 1), and a series of 1e9 frames
    # would not fit in memory (5.7e3 GB)
    ("base = 'chain-1d'\n[run]\ndt_tau = 1e-7\ntau_end = 1000\n", "more than LAMMPS runs at once (2147483647)"),
    ("base = 'chain-1d'\nengine = 'dop853'\n[run]\nframe_every_tau = 1e-6\ntau_end = 1e7\n", "GB of memory"),
    # a tolerance LAMMPS cannot reach: the advice names what the sweep file says, not a command
    ("base = 'paper-homogeneous'\n[run]\ntol = 1e-12\n", 'or use engine = "rk4"'),
    ("base = 'chain-1d'\n[grid\n", "not valid TOML"),
])
def test_bad_sweep_files_exit_2_with_one_line(tmp_path, capsys, text, message):
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("granlmp: error: ")
    assert message in err
    assert not out.exists()   # nothing is created before every point is valid


def test_cli_usage_errors(tmp_path, capsys):
    assert cli.main(["sweep", str(_write(tmp_path, SMALL))]) == 2          # no --out
    assert "--out DIR" in capsys.readouterr().err
    assert cli.main(["sweep", "--status", str(tmp_path)]) == 2              # not a sweep directory
    assert "not a sweep directory" in capsys.readouterr().err
    # --out with --plot would be ignored: the figure is named with --figure
    assert cli.main(["sweep", "--plot", str(tmp_path), "--metric", "peak_force_n", "--x", "v0_bar",
                     "--out", str(tmp_path / "fig.png")]) == 2
    assert "--figure FILE" in capsys.readouterr().err


# --------------------------------------------------------------------------- hashes

HASH_SCRIPT = ("import sys; from granlmp.studies.sweep import load_sweep; "
               "print(' '.join(p.hash for p in load_sweep(sys.argv[1]).points))")


def test_state_point_hash_is_stable_across_processes(tmp_path):
    path = _write(tmp_path, SMALL)
    here = [p.hash for p in sw.load_sweep(path).points]
    for seed in ("0", "12345"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        run = subprocess.run([sys.executable, "-c", HASH_SCRIPT, str(path)], capture_output=True, text=True,
                             env=env, check=True, timeout=120)
        assert run.stdout.split() == here
    # canonical JSON (sorted keys, no spaces, float repr), sha256, 16 hex digits: a change of any shows here
    state = {"scene": {"name": "x", "excitation": {"v0_bar": 1e-4, "chain": 1}},
             "run": {"tau_end": 10.0, "dt_tau": 0.01}, "engine": {"name": "lammps"}}
    canonical = ('{"engine":{"name":"lammps"},"run":{"dt_tau":0.01,"tau_end":10.0},'
                 '"scene":{"excitation":{"chain":1,"v0_bar":0.0001},"name":"x"}}')
    assert sw.canonical_json(state) == canonical
    # the golden value is sha256 of that JSON (recomputed here); pinned, since existing sweep directories are
    # named by it
    assert sw.state_hash(state) == hashlib.sha256(canonical.encode()).hexdigest()[:16] == "04bb73bd30cc3d53"
    assert sw.state_hash({"b": 1, "a": [1.5, "x"]}) == sw.state_hash({"a": [1.5, "x"], "b": 1})
    assert len(here[0]) == sw.HASH_LENGTH and len(set(here)) == 4


# --------------------------------------------------------------------------- running, stopping, restarting

KILL = """
base = "chain-1d"
[run]
tau_end = 60
frame_every_tau = 1.0
[[grid]]
"v0_bar" = [1e-4, 1.5e-4, 2e-4, 2.5e-4, 3e-4, 3.5e-4, 4e-4, 4.5e-4]
"layout.segments.0.count" = [10, 12]
"""


def _start_and_signal(sweep_file: Path, out: Path, sig: int, after_done: int) -> tuple[int, str]:
    """Start a sweep process, send ``sig`` once ``after_done`` points are finished; (exit status, stdout)."""
    proc = subprocess.Popen([sys.executable, "-m", "granlmp.cli", "sweep", str(sweep_file), "--out", str(out),
                             "--jobs", "2", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint_as_in_a_terminal)
    deadline = time.monotonic() + 120
    while len(_done_records(out)) < after_done and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be stopped; make its points longer"
    proc.send_signal(sig)
    stdout, _ = proc.communicate(timeout=60)
    return proc.returncode, stdout


def _processes_of(out: Path) -> list[int]:
    """The processes whose command line names the sweep directory ``out`` (the sweep and its workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and str(out).encode() in (entry / "cmdline").read_bytes():
                found.append(int(entry.name))
        except OSError:   # gone meanwhile
            pass
    return found


def _assert_consistent(out: Path) -> None:
    """Every point that looks finished is: its series and result are complete and readable."""
    from granlmp.io.series import Series
    for h in _done_records(out):
        point_dir = out / sw.POINTS_DIR / h
        result = json.loads((point_dir / sw.RESULT_FILE).read_text())
        assert result["hash"] == h
        assert Series.from_h5(point_dir / "series.h5").n_frames == result["n_frames"]
        assert json.loads((point_dir / sw.POINT_FILE).read_text())["hash"] == h


def test_stopped_sweep_resumes_and_runs_each_point_once(tmp_path, lammps_module):
    sweep_file = _write(tmp_path, KILL)
    out = tmp_path / "out"
    n_points = len(sw.load_sweep(sweep_file).points)

    # Ctrl-C: stops cleanly, says what finished, keeps it
    rc, stdout = _start_and_signal(sweep_file, out, signal.SIGINT, after_done=3)
    assert rc == 130   # 128 + SIGINT (2): the shell's convention for a Ctrl-C exit
    assert "sweep interrupted" in stdout and "not finished" in stdout
    first = _done_records(out)
    assert 3 <= len(first) < n_points
    _assert_consistent(out)
    rows = list(csv.DictReader(open(out / sw.SUMMARY_CSV)))
    assert len(rows) == n_points and sum(r["state"] == "done" for r in rows) == len(first)

    # SIGKILL of the sweep process: no chance to clean up, still nothing that looks finished and is not
    rc, _ = _start_and_signal(sweep_file, out, signal.SIGKILL, after_done=len(first) + 2)
    assert rc == -signal.SIGKILL
    # its workers notice within 0.5 s and stop (one that waited for its next point used to wait forever)
    deadline = time.monotonic() + 15.0
    while _processes_of(out) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _processes_of(out) == []
    second = _done_records(out)
    _assert_consistent(out)
    assert all(second[h] == ino for h, ino in first.items())   # finished points were not redone

    run = _cli("sweep", sweep_file, "--out", out, "--jobs", "2", "--quiet")
    assert run.returncode == 0, run.stderr
    final = _done_records(out)
    assert len(final) == n_points
    assert all(final[h] == ino for h, ino in second.items())
    done_events = [e["hash"] for e in _events(out) if e["state"] == "done"]
    assert sorted(done_events) == sorted(final)   # every point finished exactly once
    assert not [p for p in (out / sw.POINTS_DIR).iterdir() if p.name.startswith(".")]  # no leftovers
    rows = list(csv.DictReader(open(out / sw.SUMMARY_CSV)))
    assert len(rows) == n_points and all(r["state"] == "done" for r in rows)
    # each row's peak force is its own point's (the tau-60 pulse has at most just reached the wall, so the
    # values say little; test_each_point_runs_its_own_settings checks arrived ones)
    from granlmp.analysis import peak_transmitted_force
    from granlmp.io.series import Series
    for r in rows:
        force, _ = peak_transmitted_force(Series.from_h5(out / sw.POINTS_DIR / r["hash"] / "series.h5"))
        assert math.isfinite(float(r["peak_force_n"])) and float(r["peak_force_n"]) == pytest.approx(force, rel=1e-12)

    again = _cli("sweep", sweep_file, "--out", out, "--quiet")
    assert again.returncode == 0 and "0 point(s) done now, 16 already done" in again.stdout
    assert _done_records(out) == final


def test_a_finished_point_missing_from_the_event_log_is_logged_once_on_restart(tmp_path, lammps_module):
    # A worker killed between writing its result record and its event leaves a finished point that the
    # log does not know (seen in CI after a SIGKILL); the next start adds that one event, reruns nothing.
    sweep_file = _write(tmp_path, SMALL)
    out = tmp_path / "out"
    assert _cli("sweep", sweep_file, "--out", out, "--jobs", "2", "--quiet").returncode == 0
    records = _done_records(out)
    events = _events(out)
    lost = events[1]["hash"]
    kept = [json.dumps(e) for e in events if e["hash"] != lost]
    (out / sw.EVENTS_FILE).write_text("\n".join(kept) + '\n{"hash": "cut sho', encoding="utf-8")  # and a torn line
    again = _cli("sweep", sweep_file, "--out", out, "--quiet")
    assert again.returncode == 0 and "nothing to run" in again.stderr
    assert _done_records(out) == records   # nothing was run again
    done = [e for e in sw.read_events(out) if e["state"] == "done"]
    assert sorted(e["hash"] for e in done) == sorted(records)
    assert [e["hash"] for e in done if e.get("recovered")] == [lost]
    assert _cli("sweep", sweep_file, "--out", out, "--quiet").returncode == 0   # and only once
    assert len([e for e in sw.read_events(out) if e["state"] == "done"]) == len(records)


def test_failed_point_is_recorded_and_the_others_finish(tmp_path, lammps_module):
    # dt = 16 tau is a whole contact time: the run blows up and its energy guard stops it
    # (InstabilityError), which no validation of the scene or settings can foresee.
    sweep_file = _write(tmp_path, """
base = "chain-1d"
[run]
tau_end = 20
[[points]]
engine = "lammps"
v0_bar = 1e-4
"layout.segments.0.count" = 3
[[points]]
engine = "reference"
method = "rk4"
v0_bar = 1e-4
"run.dt_tau" = 16.0
"run.tau_end" = 160.0
"layout.segments.0.count" = 3
[[points]]
engine = "reference"
method = "rk4"
v0_bar = 1e-4
"layout.segments.0.count" = 3
""")
    out = tmp_path / "out"
    run = _cli("sweep", sweep_file, "--out", out, "--jobs", "2", "--quiet")
    assert run.returncode == 1, run.stderr
    assert "2 point(s) done now, 0 already done, 1 failed" in run.stdout
    states = sw.sweep_status(out)
    assert len(states["done"]) == 2 and len(states["failed"]) == 1 and not states["pending"]
    error = states["failed"][0]["error"]
    assert error["type"] == "InstabilityError" and "unstable" in error["message"]
    assert states["failed"][0]["parameters"]["run.dt_tau"] == 16.0
    engines = sorted(item["result"]["engine"] for item in states["done"])
    assert engines == ["lammps", "reference-rk4"]
    status = _cli("sweep", "--status", out)
    assert status.returncode == 0
    assert "1 failed" in status.stdout and "InstabilityError" in status.stdout
    rows = list(csv.DictReader(open(out / sw.SUMMARY_CSV)))
    assert [r["state"] for r in rows].count("failed") == 1
    assert next(r for r in rows if r["state"] == "failed")["error"].startswith("reference rk4 run stopped")
    # a re-run retries the failed point only
    again = _cli("sweep", sweep_file, "--out", out, "--quiet")
    assert again.returncode == 1 and "0 point(s) done now, 2 already done, 1 failed" in again.stdout


def test_summary_tables_and_plots(tmp_path, lammps_module, saved_figures):
    import h5py
    out = tmp_path / "out"
    sweep = sw.load_sweep(_write(tmp_path, SMALL))
    report = sw.run_sweep(sweep, out, jobs=2, progress=False, log=lambda m: None)
    assert len(report.done) == 4 and not report.failed
    with h5py.File(out / sw.SUMMARY_H5) as f:
        g = f["points"]
        assert g["peak_force_n"].attrs["units"] == "N"
        assert len(g["hash"]) == 4 and (g["state"].asstr()[()] == "done").all()
        assert list(g["excitation.v0_bar"][()]) == [1e-4, 1e-4, 2e-4, 2e-4]
    lines = sw.plot_sweep(out, "attenuation_total", "v0_bar")
    heat = sw.plot_sweep(out, "peak_force_tau", "v0_bar", "layout.segments.0.count", path=tmp_path / "heat.png")
    # a filter keeps its points only, in a file of its own: the unfiltered figure is not replaced
    only_4 = sw.plot_sweep(out, "attenuation_total", "v0_bar", where={"layout.segments.0.count": "4"})
    assert only_4 != lines and only_4.parent == lines.parent
    for path in (lines, heat, only_4):
        assert path.is_file()
        assert_drawn(saved_figures[path], path.name)   # the points are drawn (tests/figures.py)
    assert len(saved_figures[lines].axes[0].lines) == 2 and len(saved_figures[only_4].axes[0].lines) == 1
    with pytest.raises(SweepError, match="Please choose one of: peak_force_n"):
        sw.plot_sweep(out, "force", "v0_bar")
    with pytest.raises(SweepError, match="not a parameter of this sweep"):
        sw.plot_sweep(out, "peak_force_n", "kinds.heavy.radius_m")


def test_each_point_runs_its_own_settings_and_its_summary_is_its_series(tmp_path, lammps_module):
    """A point's run settings reach its run (frame times of its series.h5, its dt), whatever engine runs it;
    and the summary table holds, for every point, what `granlmp summary` reads from that point's series."""

    sweep_file = _write(tmp_path, """
base = "paper-homogeneous"
[[grid]]
"layout.segments.0.count" = [5]
engine = ["lammps", "reference"]
"run.tau_end" = [40.0, 60.0]
"run.dt_tau" = [0.01, 0.025]
"run.frame_every_tau" = [0.5, 2.0]
""")
    sweep = sw.load_sweep(sweep_file)
    out = tmp_path / "out"
    report = sw.run_sweep(sweep, out, jobs=2, progress=False, log=lambda m: None)
    assert len(report.done) == 16 and not report.failed
    from granlmp.io.series import Series

    rows = {r["hash"]: r for r in csv.DictReader(open(out / sw.SUMMARY_CSV))}
    for point in sweep.points:
        run = point.state["run"]
        series = Series.from_h5(out / sw.POINTS_DIR / point.hash / "series.h5")
        # every tau_end here is a whole number of frames and every frame interval a whole number of steps
        n_frames = round(run["tau_end"] / run["frame_every_tau"]) + 1
        assert series.n_frames == n_frames, point.parameters
        assert series.tau == pytest.approx(np.arange(n_frames) * run["frame_every_tau"], rel=1e-12, abs=1e-12)
        assert series.attrs["dt_tau"] == run["dt_tau"]
        assert series.dt_s == pytest.approx(run["dt_tau"] / math.sqrt(series.scene.zeta), rel=1e-12)
        assert series.engine == {"lammps": "lammps", "reference": "reference-dop853"}[point.state["engine"]["name"]]
        own = _cli("summary", out / sw.POINTS_DIR / point.hash / "series.h5", "--json")
        assert own.returncode == 0, own.stderr
        for metric, value in json.loads(own.stdout).items():
            if metric in sw.METRICS:
                cell = rows[point.hash][metric]
                assert (cell == "" if value is None else float(cell) == value), (metric, cell, value)
    # the pulse reached the far wall in every point, so the metrics are not their trivial values: an arrived
    # V0_bar 1e-4 pulse pushes ~100 N (validation/REPORT.md: 115.6 N on 20 beads); before arrival the force
    # is ~5e-15 N
    assert all(0 < float(r["attenuation_total"]) < float(r["attenuation_kinetic"]) < 1 for r in rows.values())
    assert all(float(r["peak_force_n"]) > 10 for r in rows.values())


# --------------------------------------------------------------------------- Dask

def test_dask_local_cluster_runs_the_same_sweep(tmp_path, lammps_module):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "out"
    sweep = sw.load_sweep(_write(tmp_path, SMALL))
    # one thread per worker: a LAMMPS run changes its process's working directory
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        report = sw.run_sweep(sweep, out, executor=client.get_executor(), progress=False, log=lambda m: None)
        # the command line reaches the same cluster by its address
        other = _write(tmp_path, SMALL.replace("[1e-4, 2e-4]", "[3e-4]"), "other.toml")
        run = _cli("sweep", other, "--out", tmp_path / "cli", "--scheduler", cluster.scheduler_address, "--quiet")
        assert run.returncode == 0, run.stderr
        assert "2 point(s) done now" in run.stdout
    assert len(report.done) == 4 and not report.failed
    assert set(_done_records(out)) == {p.hash for p in sweep.points}
    # the local pool sees the points as finished: the product is the same whoever made it
    again = sw.run_sweep(sweep, out, jobs=1, progress=False, log=lambda m: None)
    assert again.skipped == 4 and not again.done


def test_sweeps_reach_the_general_systems_tables(tmp_path):
    """Dotted paths into the new tables, including a precompression and a damping list the base scene lacks,
    a striker as a named table, and a hexagonal layout's rows."""
    s = sw.load_sweep(_write(tmp_path, """
base = "paper-heterogeneous"
[[grid]]
"precompression.force_n" = [1.0, 10.0]
[grid.damping]
elastic = []
e09 = [{ materials = ["steel", "steel"], model = "coeff_restitution", value = 0.9 }]
[[points]]
"excitation.striker" = { heavy = { kind = "heavy", gap_m = 1e-4 } }
"""))
    scenes = [Scene.from_dict(p.state["scene"]) for p in s.points]
    assert sorted((sc.precompression.force_n if sc.precompression else None, len(sc.damping)) for sc in scenes[:4]) \
        == [(1.0, 0), (1.0, 1), (10.0, 0), (10.0, 1)]
    assert scenes[4].excitation.striker.gap_m == 1e-4 and scenes[4].precompression is None
    hexa = tmp_path / "hex.toml"
    hexa.write_text(granlmp.hexagonal_strip(3, 6).to_toml())
    s = sw.load_sweep(_write(tmp_path, """
base = "hex.toml"
[[grid]]
"layout.rows" = [3, 5]
"layout.beads" = [6, 10]
"""))
    assert sorted(Scene.from_dict(p.state["scene"]).layout.bead_count() for p in s.points) == [18, 30, 30, 50]


def test_impact_speeds_a_decade_apart_get_a_log_axis():
    from granlmp.plots.common import pyplot
    from granlmp.studies.sweep.plot import _lines

    plt = pyplot()
    for speeds, scale in (([1e-4, 2e-4, 5e-4], "linear"), ([1e-4, 1e-3, 1e-2], "log")):
        rows = [{"v0_bar": v, "peak_force_n": 1.0 + n} for n, v in enumerate(speeds)]
        fig = _lines(plt, rows, "peak_force_n", "v0_bar", [], "t")
        assert fig.axes[0].get_xscale() == scale
        plt.close(fig)


def test_a_kept_pool_is_reused_and_started_again_when_more_points_want_more_workers():
    """An optimizer's first batch may be one resumed trial: its one-worker pool must not serve the later,
    wider batches."""
    from granlmp.studies.sweep.runner import Workers

    workers = Workers(2)
    one = workers.pool(1)
    assert workers.pool(1) is one
    two = workers.pool(4)
    assert two is not one and workers.pool(3) is two and workers.pool(1) is two
    workers.close()
    assert workers.pool(2) is not two
    workers.close()


def test_a_sweep_tables_each_sensor_and_its_peak_scales_as_hertz_says(tmp_path, lammps_module):
    # A free 12-bead chain with a sensor on bead 6, struck at V0 and 2 V0: Hertz chains are self-similar in the
    # impact speed (forces go as V0^(6/5), times as V0^(-1/5); Nesterenko, Dynamics of Heterogeneous
    # Materials, ch. 1), so the sensor's peak doubles V0 into 2^(6/5) of itself. Measured: 2.2974, the
    # sensor's peak 0.70 of its contacts' (the wave passes bead 6 at tau 42 and 37: tau_end 60 sees both)
    import h5py

    from granlmp import Sensor, chain_1d

    base = chain_1d(12, walls=()).with_changes(sensors=(Sensor(1, 6, "mid"),))   # no wall: no reflection
    (tmp_path / "base.toml").write_text(base.to_toml(), encoding="utf-8")
    sweep = sw.load_sweep(_write(tmp_path, """
base = "base.toml"
[run]
tau_end = 60
dt_tau = 0.005
frame_every_tau = 0.05
[[grid]]
"v0_bar" = [1e-4, 2e-4]
"""))
    out = tmp_path / "out"
    report = sw.run_sweep(sweep, out, jobs=1, progress=False, log=lambda m: None)
    assert len(report.done) == 2 and not report.failed
    rows = sorted(csv.DictReader(open(out / sw.SUMMARY_CSV)), key=lambda r: float(r["excitation.v0_bar"]))
    slow, fast = (float(r["sensor.mid.peak_force_n"]) for r in rows)
    assert fast / slow == pytest.approx(2 ** 1.2, rel=2e-3)   # frames at fixed tau sample the two peaks differently
    # and its time as V0^(-1/5) (the wave reaches bead 6 sooner; from t = 0, so the ratio is the time scale's)
    t_slow, t_fast = (float(r["sensor.mid.peak_force_tau"]) for r in rows)
    assert t_fast / t_slow == pytest.approx(2 ** -0.2, rel=2e-3)
    with h5py.File(out / sw.SUMMARY_H5) as f:
        d = f["points"]["sensor.mid.peak_force_n"]
        assert d.attrs["units"] == "N" and "sensor mid" in d.attrs["description"]
    path = sw.plot_sweep(out, "sensor.mid.peak_force_n", "v0_bar")
    assert path.is_file()

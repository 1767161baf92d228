"""Run-time guards and faults: unstable runs stop with advice, drift warns, killed runs leave nothing complete."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from granlmp import RunSettings, chain_1d, paper_homogeneous
from granlmp.guards import InstabilityError, suggested_dt_tau
from granlmp.pipeline import SERIES_FILE, run_lammps, run_reference


def test_too_large_dt_is_stopped_by_the_lammps_guard(tmp_path, lammps_module):
    scene = paper_homogeneous()
    with pytest.raises(InstabilityError) as info:
        run_lammps(scene, tmp_path / "run", RunSettings(dt_tau=4.0, tau_end=400.0), progress=False)
    message = str(info.value)
    assert "kinetic energy reached" in message and "unstable" in message
    assert f"try --dt {suggested_dt_tau(scene):.3g}" in message
    assert not (tmp_path / "run").exists()
    assert (tmp_path / "run.failed" / "log.lammps").is_file()       # kept for inspection
    log = (tmp_path / "run.failed" / "log.lammps").read_text()
    assert "Fix halt condition" in log
    # it stopped early: the halt came within the first tenth of the run's 100 steps
    halted = re.search(r"Fix halt condition for fix-id guard met on step (\d+)", log)
    assert halted and int(halted.group(1)) <= 10


def test_the_suggested_dt_runs(tmp_path, lammps_module):
    scene = paper_homogeneous()
    series = run_lammps(scene, None, RunSettings(dt_tau=suggested_dt_tau(scene), tau_end=50.0), progress=False)
    e = series.total_energy
    assert np.abs(e / e[0] - 1).max() < 1e-3


def test_too_large_dt_is_stopped_by_the_reference_guard():
    with pytest.raises(InstabilityError, match="reference rk4 run stopped at tau"):
        run_reference(paper_homogeneous(), None, RunSettings(dt_tau=16.0, tau_end=400.0, frame_every_tau=16.0),
                      method="rk4")


def test_energy_drift_above_the_bound_warns(lammps_module):
    with pytest.warns(RuntimeWarning, match="energy drift .*above 0.001"):
        run_lammps(paper_homogeneous(), None, RunSettings(dt_tau=2.0, tau_end=100.0, frame_every_tau=2.0),
                   progress=False)


def test_beads_leaving_the_initial_arrangement_do_not_crash_a_run(lammps_module):
    """The struck bead of a 1D chain rebounds off the free end: it ends left of where any bead was at t = 0."""
    scene = chain_1d(n=5)
    series = run_lammps(scene, None, RunSettings(dt_tau=0.05, tau_end=3000.0, frame_every_tau=10.0),
                        progress=False)
    x = np.array([b.x_m for b in scene.beads]) + series.ux[-1]
    left_edge_t0 = min(b.x_m - b.radius_m for b in scene.beads)
    assert x.min() - scene.beads[0].radius_m < left_edge_t0
    assert series.tau[-1] == pytest.approx(3000.0)


def _start_run(tmp_path, out):
    env = dict(os.environ)
    return subprocess.Popen([sys.executable, "-m", "granlmp.cli", "run", "paper-homogeneous", "--out", str(out),
                             "--tau-end", "4000", "--frame-every", "0.25", "--quiet"], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_lammps(tmp_path, proc, timeout=120.0):
    """Until the run's log shows LAMMPS stepping (the deck is written and running)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        logs = list(tmp_path.glob(".run.tmp-*/log.lammps"))
        if logs and "Step" in logs[0].read_text(errors="replace"):
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    raise AssertionError("LAMMPS did not start")


def _worker_processes(parent_pid: int) -> list[int]:
    """Pids of live LAMMPS worker processes started by ``parent_pid`` (the worker's last argument)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            args = (entry / "cmdline").read_bytes().split(b"\0")
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z" and any(b"granlmp.lammps_worker" in a for a in args) and str(parent_pid).encode() in args:
            found.append(int(entry.name))
    return found


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_a_killed_run_leaves_no_complete_looking_series(tmp_path, lammps_module, sig):
    out = tmp_path / "run"
    proc = _start_run(tmp_path, out)
    _wait_for_lammps(tmp_path, proc)
    workers = _worker_processes(proc.pid)
    assert len(workers) == 1, "granlmp run runs LAMMPS in one worker process"
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode != 0
    deadline = time.monotonic() + 10
    while _worker_processes(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _worker_processes(proc.pid), "the LAMMPS worker outlived granlmp run"
    assert not out.exists()
    assert not list(tmp_path.rglob(SERIES_FILE))
    if sig != signal.SIGKILL:
        assert "interrupted; nothing was written" in stderr
        assert not list(tmp_path.glob(".run.tmp-*")), "an interrupted run left its temporary directory"
    else:
        assert list(tmp_path.glob(".run.tmp-*"))   # a hard kill cannot clean up; --resume does

    def rerun(*flags):
        return subprocess.run([sys.executable, "-m", "granlmp.cli", "run", "paper-homogeneous", "--out", str(out),
                               "--tau-end", "20", "--quiet", *flags], cwd=tmp_path, capture_output=True, text=True,
                              timeout=300)

    r = rerun("--resume")
    assert r.returncode == 0, r.stderr
    assert ("was interrupted" in r.stderr) == (sig == signal.SIGKILL)
    assert (out / SERIES_FILE).is_file() and not list(tmp_path.glob(".run.tmp-*"))
    r = rerun("--resume")
    assert r.returncode == 0 and "nothing to do" in r.stdout
    r = rerun()
    assert r.returncode == 2 and "already exists; use --force" in r.stderr
    r = rerun("--force")
    assert r.returncode == 0 and (out / SERIES_FILE).is_file()

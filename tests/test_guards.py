"""Run-time guards and faults: unstable runs stop with advice, drift warns, killed runs leave nothing complete."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import math

import numpy as np
import pytest

from granlmp import RunSettings, chain_1d, paper_homogeneous, render_deck
from granlmp.engines.lammps.contract import INPUT_FILE
from granlmp.errors import InstabilityError
from granlmp.engines.lammps.engine import WORKER_MIN_NUMBERS
from granlmp.physics.guards import DRIFT_WARN, suggested_dt_tau
from granlmp.engines.lammps.session import LammpsSession
from granlmp import run_lammps, run_reference
from granlmp.io.rundir import SERIES_FILE
from granlmp.engines.reference.equations import initial_state
from granlmp.engines.reference.integrators import solve
from processes import sigint_as_in_a_terminal


def test_too_large_dt_is_stopped_by_the_lammps_guard(tmp_path, lammps_module):
    scene = paper_homogeneous()
    with pytest.raises(InstabilityError) as info:
        run_lammps(scene, tmp_path / "run", RunSettings(dt_tau=4.0, tau_end=400.0), progress=False)
    message = str(info.value)
    assert "kinetic energy reached" in message and "unstable" in message
    assert f"try dt_tau = {suggested_dt_tau(scene, 0.5):g} or tol = 1e-3" in message   # the library's terms
    assert not (tmp_path / "run").exists()
    assert (tmp_path / "run.failed" / "log.lammps").is_file()       # kept for inspection
    log = (tmp_path / "run.failed" / "log.lammps").read_text()
    assert "Fix halt condition" in log
    # it stopped early: the halt came within the first tenth of the run's 100 steps
    halted = re.search(r"Fix halt condition for fix-id guard met on step (\d+)", log)
    assert halted and int(halted.group(1)) <= 10


def test_the_command_line_says_it_in_its_flags(tmp_path, lammps_module):
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "run", "paper-homogeneous", "--dt", "4", "--out",
                        str(tmp_path / "run"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert f"try --dt {suggested_dt_tau(paper_homogeneous(), 0.5):g} or --tol 1e-3" in r.stderr
    assert "dt_tau" not in r.stderr


def test_the_suggested_dt_divides_the_frame_interval_and_runs(tmp_path, lammps_module):
    """The advice, taken as printed, keeps the frames where they were asked for (every 0.5 tau, the default): a
    step of the stable fraction of the contact time or less, and more than half of it."""
    import warnings

    scene = paper_homogeneous()
    stable = suggested_dt_tau(scene)
    dt = float(f"{suggested_dt_tau(scene, 0.5):g}")
    assert stable / 2 < dt <= stable and (0.5 / dt) == round(0.5 / dt)
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # neither a rounded frame interval nor an energy drift
        series = run_lammps(scene, None, RunSettings(dt_tau=dt, tau_end=50.0), progress=False)
    e = series.total_energy
    # the advised dt must finish without a drift warning (DRIFT_WARN, granlmp/physics/guards.py)
    assert np.abs(e / e[0] - 1).max() < DRIFT_WARN


def test_too_large_dt_is_stopped_by_the_reference_guard():
    with pytest.raises(InstabilityError, match="reference rk4 run stopped at tau"):
        run_reference(paper_homogeneous(), None, RunSettings(dt_tau=16.0, tau_end=400.0, frame_every_tau=16.0),
                      method="rk4")


# The guard's threshold, as behaviour: a lone free bead keeps its kinetic energy exactly, so starting it at
# 1.015 E0 (0.005 E0) above the impact energy its scene defines makes a run that has gained 1.5 % (0.5 %).
# KE_GUARD_RTOL = 1 % (granlmp.physics.guards) must stop the first and let the second finish.
LONE_BEAD = chain_1d(n=1, walls=())
GAINS = [(1.015, True), (1.005, False)]


@pytest.mark.parametrize("gain, stopped", GAINS)
def test_lammps_guard_stops_a_run_that_gained_more_than_one_per_cent(gain, stopped, tmp_path, lammps_module):
    deck = render_deck(LONE_BEAD, RunSettings(tau_end=10.0))
    deck.write(tmp_path)
    with LammpsSession(tmp_path, variables={"nsteps": "0"}) as session:
        session.file(INPUT_FILE)
        session.command(f"set atom 1 vx {LONE_BEAD.v0_m_s * math.sqrt(gain)!r}")
        session.command(f"run {deck.n_steps}")
        reached = int(session.lmp.get_thermo("step"))
    assert (reached < deck.n_steps) == stopped, f"reached step {reached} of {deck.n_steps}"


@pytest.mark.parametrize("gain, stopped", GAINS)
@pytest.mark.parametrize("compiled", [True, False])
def test_reference_guard_stops_a_run_that_gained_more_than_one_per_cent(gain, stopped, compiled):
    settings = RunSettings(tau_end=10.0)
    y0 = initial_state(LONE_BEAD) * np.r_[1.0, 1.0, math.sqrt(gain), 1.0]
    if stopped:
        with pytest.raises(InstabilityError, match=r"stopped at tau = 0: the kinetic energy reached 1\.0\d E0"):
            solve(LONE_BEAD, settings, "rk4", compiled=compiled, y0=y0)
    else:
        taus, _ = solve(LONE_BEAD, settings, "rk4", compiled=compiled, y0=y0)
        assert taus[-1] == pytest.approx(10.0)


# The drift warning's threshold DRIFT_WARN = 1e-3, as behaviour: runs whose drift max |E/E0 - 1| lies on
# either side of it (timesteps chosen from measured drifts, which grow as dt^2: chain-1d to tau 100 with
# LAMMPS, 6.8e-4 at dt 0.5 and 2.6e-3 at dt 1; to tau 120 with RK4, 2.4e-4 at dt 1 and 5.9e-3 at dt 2).
# Each run must land within a decade of the threshold on its intended side, so that the warning (or its
# absence) is tested near DRIFT_WARN rather than far from it.
@pytest.mark.parametrize("engine, dt_tau, tau_end, warns", [
    ("lammps", 0.5, 100.0, False), ("lammps", 1.0, 100.0, True), ("rk4", 1.0, 120.0, False), ("rk4", 2.0, 120.0, True),
])
def test_energy_drift_above_one_in_a_thousand_warns(engine, dt_tau, tau_end, warns, lammps_module):
    import warnings

    from granlmp.analysis import energy_drift

    settings = RunSettings(dt_tau=dt_tau, tau_end=tau_end, frame_every_tau=dt_tau)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if engine == "lammps":
            series = run_lammps(chain_1d(), None, settings, progress=False)
        else:
            series = run_reference(chain_1d(), None, settings, method="rk4")
    drift = energy_drift(series)
    if warns:
        assert DRIFT_WARN < drift < 10 * DRIFT_WARN, drift   # the run is what it should be
    else:
        assert 0.1 * DRIFT_WARN < drift < DRIFT_WARN, drift
    drift_warnings = [w for w in caught if "energy drift" in str(w.message)]
    assert bool(drift_warnings) == warns, [str(w.message) for w in caught]


def test_beads_leaving_the_initial_arrangement_do_not_crash_a_run(lammps_module):
    """The struck bead of a 1D chain rebounds off the free end: it ends left of where any bead was at t = 0."""
    scene = chain_1d(n=5)
    # frames every 10 tau keep 3000 tau small, and are said to be too sparse for a pulse of 15-tau contacts
    with pytest.warns(RuntimeWarning, match="too sparse for the pulse"):
        series = run_lammps(scene, None, RunSettings(dt_tau=0.05, tau_end=3000.0, frame_every_tau=10.0),
                            progress=False)
    x = np.array([b.x_m for b in scene.beads]) + series.ux[-1]
    left_edge_t0 = min(b.x_m - b.radius_m for b in scene.beads)
    assert x.min() - scene.beads[0].radius_m < left_edge_t0
    assert series.tau[-1] == pytest.approx(3000.0)


def _start_run(tmp_path, out):
    env = dict(os.environ)
    return subprocess.Popen([sys.executable, "-m", "granlmp.cli", "run", "paper-homogeneous", "--out", str(out),
                             "--tau-end", "4000", "--frame-every", "0.25", "--dt", "0.01", "--no-check", "--quiet"],
                            cwd=tmp_path, env=env, preexec_fn=sigint_as_in_a_terminal,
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
    proc.kill()   # not left running after the test
    proc.communicate()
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
        if state != "Z" and any(b"granlmp.engines.lammps.worker" in a for a in args) and str(parent_pid).encode() in args:
            found.append(int(entry.name))
    return found


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_a_killed_run_leaves_no_complete_looking_series(tmp_path, lammps_module, sig):
    out = tmp_path / "run"
    proc = _start_run(tmp_path, out)
    _wait_for_lammps(tmp_path, proc)
    workers = _worker_processes(proc.pid)
    # tau 4000 every 0.25: 16001 frames x 59 beads x (5 + 3 wall columns) = 7.6e6 dump numbers >= WORKER_MIN_NUMBERS
    # (4e6, granlmp/engines/lammps/engine.py), so this run goes through one worker process
    assert 16001 * 59 * 8 >= WORKER_MIN_NUMBERS
    assert len(workers) == 1, "a big-dump granlmp run runs LAMMPS in one worker process"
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
    assert r.returncode == 2 and "already exists; --force replaces it" in r.stderr
    r = rerun("--force")
    assert r.returncode == 0 and (out / SERIES_FILE).is_file()


@pytest.mark.usefixtures("lammps_module")
def test_a_plain_rerun_clears_what_a_hard_kill_left(tmp_path):
    # a hard kill leaves the staging directory .run.tmp-<pid>-*; the next run into the same directory removes it
    # if that process has ended, and leaves one of a live process (another run in progress) alone
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead = tmp_path / f".run.tmp-{int(ended.stdout)}-x1"
    live = tmp_path / f".run.tmp-{os.getppid()}-x2"
    dead.mkdir()
    live.mkdir()
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "run", "chain-1d", "--tau-end", "5", "--dt", "0.01",
                        "--out", "run", "--quiet"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "run" / SERIES_FILE).is_file() and not dead.exists() and live.exists()


def test_frames_moved_by_rounding_or_too_sparse_for_the_pulse_are_said():
    from granlmp.physics.guards import frame_warnings
    from granlmp.physics.timestep import heavy_contact_time_tau

    scene = chain_1d()
    assert frame_warnings(scene, RunSettings()) == []
    # a frame is a whole number of steps: 0.003 / 0.01 rounds to 1 step, 0.015 / 0.01 to 2
    (note,) = frame_warnings(scene, RunSettings(dt_tau=0.01, frame_every_tau=0.003))
    assert "every 0.003 tau were asked for and every 0.01 tau are stored" in note
    (note,) = frame_warnings(scene, RunSettings(dt_tau=0.01, frame_every_tau=0.015))
    assert "every 0.02 tau are stored" in note
    # frames more than a quarter of the heavy-heavy contact (15.4 tau at V0_bar 1e-4, Johnson's formula) apart
    contact = heavy_contact_time_tau(scene)
    def sparse(every):
        return [n for n in frame_warnings(scene, RunSettings(dt_tau=every / 100, frame_every_tau=every)) if "sparse" in n]
    assert sparse(contact / 4 * 0.99) == [] and len(sparse(contact / 4 * 1.01)) == 1
    (note,) = frame_warnings(scene, RunSettings(frame_every_tau=1000.0))   # clamped to the run: 2 frames
    assert "every 400 tau" in note and "too sparse" in note

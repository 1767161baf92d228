"""Faults at scale: a 400-point sweep whose worker processes are killed at random while it runs, and result
records corrupted between runs. Every point ends done exactly once, and the summary is each point's own."""

from __future__ import annotations

import csv
import json
import os
import random
import signal
import subprocess
import sys
import threading
from pathlib import Path

from granlmp.studies import sweep as sw

#: 100 impact speeds x 4 chain lengths; each point a short RK4 solve, so that the sweep is about I/O and
#: processes, which is what the faults hit (the 10,000-point sweeps of validation/ are the scale itself).
N_SPEEDS, LENGTHS = 100, (3, 4, 5, 6)


def _sweep_file(tmp_path: Path) -> Path:
    speeds = ", ".join(f"{1e-4 * (1 + n / N_SPEEDS):.9g}" for n in range(N_SPEEDS))
    path = tmp_path / "faults.toml"
    path.write_text(f"""
base = "chain-1d"
engine = "rk4"
[run]
tau_end = 4
dt_tau = 0.01
frame_every_tau = 1.0
[[grid]]
"v0_bar" = [{speeds}]
"layout.segments.0.count" = {list(LENGTHS)}
""", encoding="utf-8")
    return path


def _workers(sweep_pid: int) -> list[int]:
    """The live child processes of the sweep (its pool's workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit():
                stat = (entry / "stat").read_text().rsplit(")", 1)[1].split()
                if int(stat[1]) == sweep_pid and stat[0] != "Z":
                    found.append(int(entry.name))
        except (OSError, ValueError, IndexError):
            pass
    return found


def _records(out: Path) -> dict[str, int]:
    return {p.parent.name: p.stat().st_ino for p in (out / sw.POINTS_DIR).glob(f"*/{sw.RESULT_FILE}")}


def _assert_summary_is_each_points_own(out: Path, n: int) -> None:
    rows = list(csv.DictReader(open(out / sw.SUMMARY_CSV, encoding="utf-8")))
    assert len(rows) == n and len({r["hash"] for r in rows}) == n and all(r["state"] == "done" for r in rows)
    for row in rows:
        result = json.loads((out / sw.POINTS_DIR / row["hash"] / sw.RESULT_FILE).read_text())
        assert result["hash"] == row["hash"]
        # the point's own wall time (no two alike) and energy drift, and its parameters
        assert float(row["run_time_s"]) == result["run_time_s"]
        assert float(row["energy_drift"]) == result["summary"]["energy_drift"]
        assert all(row[name] == str(value) for name, value in result["parameters"].items())


def test_a_sweep_whose_workers_are_killed_at_random_runs_every_point_exactly_once(tmp_path, lammps_module):
    path = _sweep_file(tmp_path)
    n = len(sw.load_sweep(path).points)
    assert n == N_SPEEDS * len(LENGTHS) == 400
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "granlmp.cli", "sweep", str(path), "--out", str(out), "--jobs",
                             "2", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    kills: list[int] = []
    stop = threading.Event()

    def killer():
        rng = random.Random(20261216)
        finished_at_last_kill = 0
        while not stop.wait(rng.uniform(0.5, 2.0)):   # "every few seconds", seeded: the same kills' rhythm each time
            workers = _workers(proc.pid)
            finished = len(_records(out))
            # from the twentieth finished point on (the workers have loaded the compiled kernel) to the last fifty,
            # and only once the new pool has finished points of its own: a sweep whose workers die before any
            # point finishes, three times in a row, gives up by design (MAX_RESTARTS_WITHOUT_PROGRESS)
            if workers and 20 <= finished < n - 50 and finished >= finished_at_last_kill + 5:
                victim = rng.choice(workers)
                try:
                    os.kill(victim, signal.SIGKILL)
                    kills.append(victim)
                    finished_at_last_kill = finished
                except ProcessLookupError:
                    pass

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    try:
        stdout, stderr = proc.communicate(timeout=240)   # about 20 s when it works
    finally:
        stop.set()
        thread.join()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr[-3000:]
    assert len(kills) >= 3, "the sweep finished before its workers could be killed; make it longer"
    assert f"{n} point(s) done now, 0 already done, 0 failed" in stdout
    records = _records(out)
    assert len(records) == n
    done = [e["hash"] for e in sw.read_events(out) if e["state"] == "done"]
    assert sorted(done) == sorted(records)          # every point finished exactly once
    assert not [e for e in sw.read_events(out) if e["state"] == "failed"]
    assert not [p for p in (out / sw.POINTS_DIR).iterdir() if p.name.startswith(".")]   # no leftovers
    _assert_summary_is_each_points_own(out, n)

    # results corrupted between runs: cut short, not JSON, another point's; those three run again, no other
    victims = sorted(records)[:3]
    first = out / sw.POINTS_DIR / victims[0] / sw.RESULT_FILE
    first.write_text(first.read_text()[:40])
    (out / sw.POINTS_DIR / victims[1] / sw.RESULT_FILE).write_bytes(os.urandom(64))
    (out / sw.POINTS_DIR / victims[2] / sw.RESULT_FILE).write_text(
        (out / sw.POINTS_DIR / sorted(records)[3] / sw.RESULT_FILE).read_text())
    again = subprocess.run([sys.executable, "-m", "granlmp.cli", "sweep", str(path), "--out", str(out), "--quiet"],
                           capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"3 point(s) done now, {n - 3} already done, 0 failed" in again.stdout
    after = _records(out)
    assert {h for h in after if after[h] != records[h]} == set(victims)
    _assert_summary_is_each_points_own(out, n)

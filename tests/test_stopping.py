"""Ctrl-C and SIGTERM stop `granlmp run` and `granlmp reference` in every phase, compiled loops included, with
the usual one-line message and nothing half-written.

Each test starts the command as a user does (a process of its own), waits until the process is in the phase
(a line it prints, or the LAMMPS log growing in its staging directory), sends the signal, and holds it to
what it leaves: exit status 130, "interrupted; nothing was written", no run directory and no staging
directory. The runs are long enough that nothing could finish before the signal; a process that did not
stop would fail the wait (a generous 60 s: this guards against a hang, it times nothing)."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from granlmp.model import channel
from processes import sigint_as_in_a_terminal

DEADLINE_S = 60.0


def start(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "granlmp.cli", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=sigint_as_in_a_terminal)


def stop_when(proc: subprocess.Popen, ready, sig: int, then_s: float = 0.0) -> tuple[int, str]:
    """Send ``sig`` ``then_s`` seconds after ``ready(stderr so far)`` holds; (exit status, stderr)."""
    err: list[str] = []
    reader = threading.Thread(target=lambda: err.extend(iter(proc.stderr.readline, "")), daemon=True)
    reader.start()
    deadline = time.monotonic() + DEADLINE_S
    while not ready("".join(err)):
        assert proc.poll() is None, f"the process ended before its phase: {''.join(err)}"
        assert time.monotonic() < deadline, f"the phase never came: {''.join(err)}"
        time.sleep(0.05)
    time.sleep(then_s)
    assert proc.poll() is None, f"the process ended before the signal: {''.join(err)}"
    proc.send_signal(sig)
    try:
        code = proc.wait(timeout=DEADLINE_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"still running {DEADLINE_S:g} s after the signal")
    reader.join(5)
    return code, "".join(err)


def left_nothing(out: Path) -> None:
    assert not out.exists() and not list(out.parent.glob(f".{out.name}.tmp-*")), list(out.parent.iterdir())


def lammps_running(out: Path):
    """Whether the LAMMPS log in the staging directory of ``out`` shows the run's steps."""
    def ready(_err: str) -> bool:
        for log in out.parent.glob(f".{out.name}.tmp-*/log.lammps"):
            if "Step" in log.read_text(encoding="utf-8", errors="replace"):
                return True
        return False
    return ready


@pytest.mark.usefixtures("lammps_module")
def test_sigterm_while_dt_is_measured(tmp_path):
    """A long run of a big scene measures its dt before LAMMPS starts: stopped there."""
    scene = tmp_path / "big.toml"
    scene.write_text(channel([("heavy", 300, True)], chains=2, name="big").to_toml(), encoding="utf-8")
    out = tmp_path / "run"
    proc = start(["run", str(scene), "--tau-end", "20000", "--out", str(out)], tmp_path)
    # 3 s after it says so: numba has loaded its kernels, and the solutions run in them
    code, err = stop_when(proc, lambda e: "measuring the horizon and dt" in e, signal.SIGTERM, then_s=3.0)
    assert code == 130 and err.rstrip().endswith("interrupted; nothing was written"), err
    left_nothing(out)


def test_sigint_in_a_compiled_reference_solve(tmp_path):
    out = tmp_path / "ref"
    proc = start(["reference", "paper-homogeneous", "--method", "rk4", "--dt", "0.0001", "--tau-end", "100000",
                  "--out", str(out)], tmp_path)
    # 3 s after it says so: the compiled loop runs (its 1e9 steps would take hours)
    code, err = stop_when(proc, lambda e: "solving with RK4" in e, signal.SIGINT, then_s=3.0)
    assert code == 130 and err.rstrip().endswith("interrupted; nothing was written"), err
    left_nothing(out)


@pytest.mark.usefixtures("lammps_module")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_in_the_lammps_run(tmp_path, sig):
    out = tmp_path / "run"
    proc = start(["run", "paper-homogeneous", "--dt", "0.0005", "--tau-end", "100000", "--out", str(out)], tmp_path)
    code, err = stop_when(proc, lammps_running(out), sig)
    assert code == 130 and err.rstrip().endswith("interrupted; nothing was written"), err
    left_nothing(out)


#: The check's last phase, driven through the calls granlmp run makes, in a process of its own as every run is (a
#: long-lived test process once crashed here, in the SIGINT's interruption of the pipe read, after some 570 tests,
#: once OVITO's module, imported by a test, had put its own SIGINT handler in front of Python's). ``{restart}``:
#: whether the SIGINT handler resumes interrupted system calls (SA_RESTART), as OVITO's does.
WAITING_CHECK = """
import os, signal, threading
if {restart}:
    signal.siginterrupt(signal.SIGINT, False)
import granlmp
from granlmp import RunSettings
from granlmp.model import channel
from granlmp.studies import accuracy

p = granlmp.prepare(channel([("heavy", 1000, True)], chains=2, name="wide"))
settings = RunSettings(dt_tau=0.1, tau_end={tau_end}, frame_every_tau=5.0)
plan = accuracy.plan_run(p, settings, dt_given=True, force_check=True)
series = granlmp.run_lammps(p, None, RunSettings(dt_tau=0.1, tau_end=1.0), progress=False)   # its attrs only
plan.start()
side = plan.side
threading.Timer(3.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
try:
    plan.finish(series)
    print("finished: the interrupt did not stop the wait")
except KeyboardInterrupt:
    plan.close()
    print("side alive" if side.alive else "side ended")
"""


@pytest.mark.usefixtures("lammps_module")
@pytest.mark.parametrize("restart", [False, True], ids=["python-handler", "handler-with-SA_RESTART"])
def test_ctrl_c_while_the_check_waits_for_the_reference_side(restart):
    """The check's last phase: LAMMPS has finished and the run waits for its reference side (a process of its
    own, here with an ensemble of four solutions of 4,000 beads to tau 3000 to go). Ctrl-C there ends the wait
    and the reference side's process, also when the process's SIGINT handler resumes interrupted reads (a
    library's, such as OVITO's). The moment is the run's own, which a signal from outside could not pick:
    the script (WAITING_CHECK) makes the calls granlmp run makes and signals itself."""
    script = WAITING_CHECK.format(restart=restart, tau_end=3000.0)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=DEADLINE_S * 3)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip().splitlines()[-1] == "side ended", "the reference side's process outlived the check"


#: A reference side that never answers (its child sleeps), waited for under a SIGINT handler that resumes
#: interrupted reads (SA_RESTART, as OVITO's module installs): Ctrl-C must end the wait all the same.
SILENT_SIDE = """
import os, signal, subprocess, sys, threading
signal.siginterrupt(signal.SIGINT, False)
from granlmp.studies.accuracy.side_process import SideProcess
side = SideProcess()
side.close()
side._proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE)
side.pending = True
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
try:
    side.result()
    print("answered")
except KeyboardInterrupt:
    print("interrupted", "child ended" if side._proc.poll() is not None else "child alive")
"""


def test_ctrl_c_ends_a_wait_for_a_silent_reference_side_under_any_sigint_handler():
    done = subprocess.run([sys.executable, "-c", SILENT_SIDE], capture_output=True, text=True, timeout=DEADLINE_S)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip().splitlines()[-1] == "interrupted child ended"

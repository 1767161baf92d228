"""Running a deck on several MPI ranks: ``mpiexec -n N lmp -in in.granlmp`` of the wheels, in the deck's directory.

The deck runs unchanged; the progress bar follows the log's thermo lines, and the log tells whether the
energy guard stopped the run. Standard library only.
"""

from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path

from ...errors import LammpsError
from . import contract
from .library import mpi_launcher
from .session import GuardHalt, log_tail, stepping

_HALT = re.compile(rf"Fix halt condition for fix-id {contract.GUARD_FIX} met on step (\d+) with value (\S+)")
_LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps")


def run_deck_mpi(deck_dir: str | Path, n_steps: int, n_ranks: int, dt_s: float, progress: bool = True) -> float:
    """Run the deck with ``mpiexec -n n_ranks lmp -in in.granlmp``; return LAMMPS's loop time (s).

    The deck runs unchanged (its own ``run ${nsteps}``). The progress bar
    follows the thermo lines of the log. ``dt_s`` converts the step the
    energy guard stopped at into a time.

    Raises
    ------
    LammpsError
        If LAMMPS exits with an error (message from the log's ERROR line).
    GuardHalt
        If the deck's energy guard stopped the run.
    """
    mpiexec, lmp = mpi_launcher()
    deck_dir = Path(deck_dir).resolve()
    log = deck_dir / contract.LOG_FILE
    # In its own working directory, the deck's relative file names (its index variables' defaults) hold.
    cmd = [mpiexec, "-n", str(n_ranks), lmp, "-in", contract.INPUT_FILE, "-var", contract.STEPS_VARIABLE,
           str(n_steps), "-log", contract.LOG_FILE, "-screen", "none", "-nocite"]
    proc = subprocess.Popen(cmd, cwd=deck_dir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with stepping(n_steps, progress, desc=f"LAMMPS x{n_ranks}") as bar:
            while proc.poll() is None:
                time.sleep(0.25)
                if progress:
                    step = _last_thermo_step(log)
                    if step is not None and step > bar.n:
                        bar.update(min(step, n_steps) - bar.n)
        output = proc.stdout.read()
    except BaseException:
        proc.terminate()
        proc.wait(timeout=30)
        raise
    text = log.read_text(encoding="utf-8", errors="replace") if log.is_file() else ""
    if proc.returncode != 0 or "ERROR" in text:
        errors = [line for line in (text + "\n" + output).splitlines() if "ERROR" in line]
        message = errors[0] if errors else f"mpiexec exited with status {proc.returncode}: {output.strip()[-300:]}"
        raise LammpsError(message, deck_dir, log_tail(log))
    halt = _HALT.search(text)
    if halt:
        step = int(halt.group(1))
        raise GuardHalt(step, step * dt_s, float(halt.group(2)))
    loops = _LOOP.findall(text)
    return float(loops[-1][0]) if loops else float("nan")


def _last_thermo_step(log: Path) -> int | None:
    """The step of the last thermo line of a log being written (contract.THERMO_COLUMNS: step first)."""
    try:
        with open(log, "rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - 4096))
            lines = f.read().decode("utf-8", "replace").splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        words = line.split()
        if len(words) == len(contract.THERMO_COLUMNS) and words[0].isdigit():
            return int(words[0])
    return None

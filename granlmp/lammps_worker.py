"""The child process that runs a deck through the lammps module, kept free of numpy.

Why a child process: numpy's wheels load libquadmath (through OpenBLAS's
libgfortran), whose constructor registers printf handlers for ``%f %e %g``
with glibc; from then on every ``printf`` of the process takes glibc's slow
path. LAMMPS formats each dump number with ``%.17g``, so in a process that
has imported numpy its dump output is about 30 % slower (two coupled chains
of 2,000 beads, 2,000 steps with a frame every 10: the Output row of the
LAMMPS timing breakdown 1.53 s in a plain process against 1.97 s after
``import numpy``; validation/printf_check.md). This process imports only the
standard library, ``granlmp.lammps_run`` (which imports no numpy either)
and the lammps module, so its LAMMPS formats as fast as bare ``lmp``, and
the parent's dump parsing runs beside it on another core without sharing a
GIL.

Protocol (one JSON object a line; :class:`granlmp.lammps_run.LammpsWorker`
is the other end): the worker starts, loads LAMMPS and says
``{"event": "loaded", ...}`` (or ``"unavailable"``); it then reads one
request ``{"deck_dir": ..., "n_steps": ...}`` from stdin, runs it with
:func:`granlmp.lammps_run.run_deck`, says ``{"event": "step", "done": N}``
after each chunk and ends with ``"finished"``, ``"halt"`` (the energy
guard), ``"lammps_error"`` or ``"crash"``. Its messages go to a copy of the
original stdout; file descriptor 1 itself is pointed at stderr, so that
nothing a library prints can break a message.

Started with the parent's pid as its argument; it dies with the parent
(``PR_SET_PDEATHSIG`` on Linux; elsewhere it stops at the next chunk once its
parent is gone), so a killed ``granlmp run`` leaves no LAMMPS behind writing
into its directory. It is started by :class:`granlmp.lammps_run.LammpsWorker`
(``python -c``, with the parent's ``sys.path``), not run as a script.
"""

from __future__ import annotations

import json
import os
import signal
import sys


def _die_with_parent(parent_pid: int) -> None:
    """Ask Linux to SIGKILL this process when its parent dies; exit now if it already has."""
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1
        try:
            ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:
        os._exit(1)


def has_printf_hooks() -> bool:
    """Whether libquadmath, whose printf handlers slow every ``%g`` of the process, is loaded here."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as maps:
            return any("libquadmath" in line for line in maps)
    except OSError:
        return False


def main(argv: list[str]) -> int:
    _die_with_parent(int(argv[0]))
    # The parent handles Ctrl-C and SIGTERM and ends this process itself.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    messages = os.fdopen(os.dup(1), "w", encoding="utf-8", buffering=1)
    os.dup2(2, 1)

    def say(event: str, **fields) -> None:
        messages.write(json.dumps({"event": event, **fields}) + "\n")

    from .errors import LammpsError, LammpsUnavailableError
    from .lammps_run import GuardHalt, lammps_version, load_lammps, run_deck

    try:
        load_lammps()
    except LammpsUnavailableError as exc:
        say("unavailable", message=str(exc))
        return 0
    say("loaded", version=lammps_version(), numpy="numpy" in sys.modules, printf_hooks=has_printf_hooks())
    line = sys.stdin.readline()
    if not line:  # the parent went away or gave up before sending a deck
        return 0
    request = json.loads(line)
    parent_pid = int(argv[0])

    def chunk_done(done: int) -> None:
        if os.getppid() != parent_pid:  # where PR_SET_PDEATHSIG does not exist: stop with the parent
            os._exit(1)
        say("step", done=done)

    try:
        loop_s = run_deck(request["deck_dir"], int(request["n_steps"]), progress=False, on_chunk=chunk_done)
    except GuardHalt as halt:
        say("halt", step=halt.step, time_s=halt.time_s, ke_ratio=halt.ke_ratio)
    except LammpsError as exc:
        say("lammps_error", message=exc.lammps_message, deck_dir=str(exc.deck_dir), log_tail=exc.log_tail)
    except Exception:  # reported, not printed: the parent raises it with this traceback
        import traceback

        say("crash", traceback=traceback.format_exc())
    else:
        say("finished", loop_s=loop_s, numpy="numpy" in sys.modules, printf_hooks=has_printf_hooks())
    return 0

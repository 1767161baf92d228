"""A child process that runs a deck through the lammps module, kept free of numpy: both of its ends.

:class:`LammpsWorker` is the parent's end; :func:`main` runs in the child. Why a child process: numpy's wheels load libquadmath (through OpenBLAS's
libgfortran), whose constructor registers printf handlers for ``%f %e %g``
with glibc; from then on every ``printf`` of the process takes glibc's slow
path. LAMMPS formats each dump number with ``%.17g``, so in a process that
has imported numpy its dump output is about 30 % slower (two coupled chains
of 2,000 beads, 2,000 steps with a frame every 10: the Output row of the
LAMMPS timing breakdown 1.53 s in a plain process against 1.97 s after
``import numpy``; validation/printf_check.md). The child imports only the
standard library, this package's session, library and contract modules
(which import no numpy either) and the lammps module, so its LAMMPS formats as fast as bare ``lmp``, and
the parent's dump parsing runs beside it on another core without sharing a
GIL.

Protocol (one JSON object a line; :class:`LammpsWorker` below is the
other end): the worker starts, loads LAMMPS and says
``{"event": "loaded", ...}`` (or ``"unavailable"``); it then reads one
request ``{"deck_dir": ..., "n_steps": ..., "dump_file": ...}`` from stdin, runs it with
:func:`granlmp.engines.lammps.session.run_deck`, says ``{"event": "step", "done": N}``
after each chunk and ends with ``"finished"``, ``"halt"`` (the energy
guard), ``"lammps_error"`` or ``"crash"``. Its messages go to a copy of the
original stdout; file descriptor 1 itself is pointed at stderr, so that
nothing a library prints can break a message.

Started with the parent's pid as its argument; it dies with the parent
(``PR_SET_PDEATHSIG`` on Linux; elsewhere it stops at the next chunk once its
parent is gone), so a killed ``granlmp run`` leaves no LAMMPS behind writing
into its directory. It is started by :class:`LammpsWorker`
(``python -c``, with the parent's ``sys.path``), not run as a script.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

from ...errors import LammpsError, LammpsUnavailableError
from . import contract
from .library import lammps_version, load_lammps
from .session import GuardHalt, log_tail, run_deck, stepping


def end_child(proc) -> None:
    """End a child process talking over pipes (a subprocess.Popen): killed at once if it still runs, waited for,
    its pipes closed (the LAMMPS worker, the accuracy check's side process)."""
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    for pipe in (proc.stdin, proc.stdout):
        with contextlib.suppress(OSError):
            pipe.close()


def die_with_parent(parent_pid: int) -> None:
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
    die_with_parent(int(argv[0]))
    # The parent handles Ctrl-C and SIGTERM and ends this process itself.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    messages = os.fdopen(os.dup(1), "w", encoding="utf-8", buffering=1)
    os.dup2(2, 1)

    def say(event: str, **fields) -> None:
        messages.write(json.dumps({"event": event, **fields}) + "\n")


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
        loop_s = run_deck(request["deck_dir"], int(request["n_steps"]), progress=False, on_chunk=chunk_done,
                          dump_file=request["dump_file"], chunk_steps=request.get("chunk_steps"))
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


class LammpsWorker:
    """A child process that runs one deck through the lammps module, free of numpy.

    In a process that has imported numpy, glibc's printf is slow (the module docstring says why),
    and with it LAMMPS's ``%.17g`` text dumps; the child formats them as fast as bare ``lmp``, and this
    process can parse the dump on another core meanwhile. Start the worker early: it loads LAMMPS
    while this process renders the deck. Then :meth:`loaded` (the LAMMPS version), then :meth:`run`
    once. :meth:`close` (also on leaving a ``with`` block) ends it if it is still running; it also
    dies with this process.
    """

    def __init__(self):
        # The child gets this process's sys.path: the same granlmp and the same lammps module.
        code = ("import json, sys; sys.path[:] = json.loads(sys.argv[1]); "
                "from granlmp.engines.lammps.worker import main; sys.exit(main(sys.argv[2:]))")
        try:
            self._proc = subprocess.Popen([sys.executable, "-c", code, json.dumps(sys.path), str(os.getpid())],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, encoding="utf-8",
                                          start_new_session=True)
        except OSError as exc:
            raise LammpsUnavailableError(f"cannot start the LAMMPS worker process ({sys.executable}): {exc}") from None
        self._loaded: dict | None = None
        self._ran = False
        #: The worker's last message of a finished run: 'loop_s', and 'numpy' / 'printf_hooks' as they were
        #: at the end of the run.
        self.report: dict | None = None

    def __enter__(self) -> "LammpsWorker":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """End the process (at once if it is still running) and wait for it."""
        end_child(self._proc)

    def _message(self) -> dict | None:
        """The worker's next message, or None if it has exited (or died in the middle of a line)."""
        line = self._proc.stdout.readline()
        try:
            return json.loads(line) if line else None
        except ValueError:  # not one of its messages: it is dying or broken; make sure it is gone
            self._proc.kill()
            return None

    def _exit_status(self) -> str:
        code = self._proc.wait()
        if code < 0:
            with contextlib.suppress(ValueError):
                return f"killed by {signal.Signals(-code).name}"
        return f"exit status {code}"

    def loaded(self) -> dict:
        """What the worker reported after loading LAMMPS: 'version', and whether it imported 'numpy' or
        has 'printf_hooks' (both False unless something broke its isolation).

        Raises
        ------
        LammpsUnavailableError
            If the lammps module or its MPI library cannot be loaded there.
        """
        if self._loaded is None:
            message = self._message()
            if message is None:
                raise LammpsUnavailableError(f"the LAMMPS worker process ended before loading LAMMPS "
                                             f"({self._exit_status()}; its own message, if any, is above)")
            if message["event"] == "unavailable":
                raise LammpsUnavailableError(message["message"])
            self._loaded = message
        return self._loaded

    def run(self, deck_dir: str | Path, n_steps: int, progress: bool = True, follower=None,
            dump_file: str = contract.DUMP_FILE, chunk_steps: int | None = None) -> float:
        """:func:`run_deck` in the worker: the same arguments, result and errors.

        Raises
        ------
        LammpsError
            LAMMPS stopped with an ERROR, or the worker process died (a crash of LAMMPS itself).
        GuardHalt
            The deck's energy guard stopped the run.
        """
        if self._ran:
            raise RuntimeError("a LammpsWorker runs one deck")
        self._ran = True
        self.loaded()
        deck_dir = Path(deck_dir).resolve()
        with contextlib.suppress(BrokenPipeError):  # a worker that has died is reported below
            self._proc.stdin.write(json.dumps({"deck_dir": str(deck_dir), "n_steps": int(n_steps),
                                                     "dump_file": dump_file, "chunk_steps": chunk_steps}) + "\n")
            self._proc.stdin.flush()
        with stepping(n_steps, progress, follower) as bar:
            while True:
                message = self._message()
                if message is None:
                    raise LammpsError(f"the LAMMPS process ended without finishing the run ({self._exit_status()})",
                                      deck_dir, log_tail(deck_dir / contract.LOG_FILE))
                event = message["event"]
                if event == "step":
                    bar.update(message["done"] - bar.n)
                elif event == "finished":
                    self.report = message
                    try:
                        self._proc.wait(timeout=60)
                    except subprocess.TimeoutExpired:  # the run is complete and its dump closed
                        self._proc.kill()
                    return float(message["loop_s"])
                elif event == "halt":
                    raise GuardHalt(message["step"], message["time_s"], message["ke_ratio"])
                elif event == "lammps_error":
                    raise LammpsError(message["message"], Path(message["deck_dir"]), message["log_tail"])
                else:  # "crash": a bug in the worker, not a LAMMPS error; its traceback comes along
                    raise RuntimeError(f"the LAMMPS worker process failed:\n{message.get('traceback', message)}")

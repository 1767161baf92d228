"""The reference side of a checked run in a process of its own, on the core LAMMPS leaves free.

In the process that runs LAMMPS, the reference side would share one interpreter lock with it: numba's start-up
(about a second of Python: its import and its typing tables) and the reference's own Python would take turns
with the deck, the dump and the series, and double in wall time (validation/overhead.md). A
:class:`SideProcess` runs :class:`~.side.ReferenceSide` in a child process instead: started as soon as a
command knows it will check a run (:func:`warm`, before the scene is even read), it imports numba and loads
the compiled kernels while this process prepares the run, then takes calls: :meth:`SideProcess.submit` sends
one, :meth:`SideProcess.result` waits for its answer (LAMMPS runs in between).

The child ignores Ctrl-C (this process handles it, and kills the child: :meth:`SideProcess.close`) and dies
with its parent (``PR_SET_PDEATHSIG``, as the LAMMPS worker does). Calls and answers are pickled over its
pipes (a prepared scene of 6,000 beads is 2 MB); an answer goes as its length and its bytes, which this process
reads in short waits (select), so that Ctrl-C ends the wait whatever SIGINT handler the process holds (a
library's installed with SA_RESTART, as OVITO's Python module does, would resume a blocked read until the
answer came). Its errors come back as the errors they were: the reference's
InstabilityError and ModelBreakdown, a GranlmpError, or a RuntimeError carrying a bug's traceback. A child
whose call ended is kept for the next run of the process (:func:`acquire`, :func:`release`): its numba is warm.
"""

from __future__ import annotations

import atexit
import weakref
import json
import os
import pickle
import select
import signal
import struct
import subprocess
import sys

from ...errors import GranlmpError, InstabilityError, SettingsError

#: An answer's length before its bytes; how long a wait for them lasts before Ctrl-C is looked at again (s).
_LENGTH = struct.Struct("<Q")
POLL_S = 0.05

#: Children whose last call ended, warm for the next run (at most this many are kept).
_idle: list["SideProcess"] = []
KEEP_IDLE = 1
#: Every child not yet ended, so that the process's exit ends them (they would die with it, but their pipes
#: should be closed, not dropped).
_live: "weakref.WeakSet[SideProcess]" = weakref.WeakSet()


class SideProcess:
    """A child process running a run's reference side (module docstring)."""

    def __init__(self):
        code = ("import json, sys; sys.path[:] = json.loads(sys.argv[1]); "
                "from granlmp.studies.accuracy.side_process import main; sys.exit(main(sys.argv[2:]))")
        self._proc = subprocess.Popen([sys.executable, "-c", code, json.dumps(sys.path), str(os.getpid())],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, start_new_session=True)
        _live.add(self)
        self.pending = False
        self._unread = 0    # answers of calls not waited for (begin), read before the next one

    def _send(self, message) -> None:
        try:
            pickle.dump(message, self._proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            self._proc.stdin.flush()
        except (BrokenPipeError, OSError):
            pass   # the child is gone: result() says so

    def begin(self, p, grid, tol: float) -> None:
        """A new run's reference side: of ``p`` on ``grid`` at ``tol`` (what it held before is dropped). Its
        answer is read with the next call's (the child may still be warming up: nothing waits for it)."""
        self._send(("begin", (p, grid, tol)))
        self._unread += 1

    def submit(self, name: str, *args) -> None:
        """Start the call ``name`` (a method of ReferenceSide) with ``args``; :meth:`result` waits for it."""
        self._send((name, args))
        self.pending = True

    def result(self):
        """The answer to the call submitted; its error raised as what it was. Ctrl-C while waiting kills the
        child (it is in the middle of its call) and is raised."""
        while True:
            try:
                status, value = pickle.loads(self._read_answer())
            except KeyboardInterrupt:
                self.close()
                raise
            except (EOFError, OSError, pickle.UnpicklingError):
                code = self._proc.poll()
                self.close()
                raise RuntimeError(f"the check's reference process ended before it answered (exit status "
                                   f"{code})") from None
            if self._unread == 0 or status != "ok":
                break
            self._unread -= 1   # a begin's answer: the call's follows
        self.pending, self._unread = False, 0
        if status == "ok":
            return value
        kind, message = value
        raise {"InstabilityError": InstabilityError, "ModelBreakdown": _model_breakdown(),
               "SettingsError": SettingsError, "GranlmpError": GranlmpError}.get(kind, RuntimeError)(message)

    def ready(self, timeout_s: float) -> bool:
        """Whether the answer is there within ``timeout_s`` (it is waited for so long, no longer)."""
        try:   # (nothing is read ahead of an answer: :meth:`_read_answer` takes its bytes and no more)
            readable, _, _ = select.select([self._proc.stdout], [], [], timeout_s)
        except (OSError, ValueError):
            return True   # result() will say what became of the child
        return bool(readable)

    def _read_answer(self) -> bytes:
        """The next answer's pickled bytes (its length first), each read after a wait of at most POLL_S, in which
        a KeyboardInterrupt is raised as soon as it comes; EOFError if the child ended first."""
        head = self._read_exactly(_LENGTH.size)
        return self._read_exactly(_LENGTH.unpack(head)[0])

    def _read_exactly(self, n: int) -> bytes:
        fd, parts = self._proc.stdout.fileno(), []
        while n:
            if not self.ready(POLL_S):
                continue
            chunk = os.read(fd, min(n, 1 << 20))
            if not chunk:
                raise EOFError("the child closed its answers")
            parts.append(chunk)
            n -= len(chunk)
        return b"".join(parts)

    @property
    def alive(self) -> bool:
        return self._proc.poll() is None

    def close(self) -> None:
        """End the child at once and wait for it."""
        from ...engines.lammps.worker import end_child

        end_child(self._proc)


def _model_breakdown():
    from ...engines.reference.equations import ModelBreakdown

    return ModelBreakdown


def warm() -> None:
    """Start a child now, to warm up while this process prepares its run (:func:`acquire` then takes it)."""
    if not _idle:
        _idle.append(SideProcess())


def acquire() -> SideProcess:
    """A child for a run's reference side: a warm idle one, or a new one."""
    while _idle:
        side = _idle.pop()
        if side.alive:
            return side
        side.close()
    return SideProcess()


def release(side: SideProcess) -> None:
    """Give back a child whose call ended (kept warm for the next run); one in the middle of a call is ended."""
    if side.pending or not side.alive or len(_idle) >= KEEP_IDLE:
        side.close()
    else:
        _idle.append(side)


@atexit.register
def _close_all() -> None:
    _idle.clear()
    for side in list(_live):
        side.close()


class _NoBlasLookup:
    """numba imports scipy.linalg (0.25 s, the biggest share of its start) only to learn whether BLAS is there for
    np.dot in compiled code; the kernels call none, and this process runs nothing but them: the lookup is
    answered "no" while numba starts (afterwards scipy.linalg imports as ever)."""

    def find_spec(self, name, path=None, target=None):
        if name in ("scipy.linalg", "scipy.linalg.cython_blas"):
            raise ImportError("not looked up in the check's reference process")
        return None


def _warm_up() -> None:
    """numba's import and its kernels' first loads, on a tiny scene, before any call comes."""
    sys.meta_path.insert(0, _NoBlasLookup())
    try:
        from ...model import RunSettings, chain_1d
        from ...engines.reference.integrators import solve

        for method in ("verlet", "rk4"):
            solve(chain_1d(2), RunSettings(dt_tau=0.05, tau_end=0.1, frame_every_tau=0.05), method)
    finally:
        sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _NoBlasLookup)]


def main(argv: list[str]) -> int:
    from ...engines.lammps.worker import die_with_parent

    die_with_parent(int(argv[0]))
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent handles Ctrl-C and ends this process
    answers = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)   # whatever a library prints goes to stderr, not into the answers
    requests = sys.stdin.buffer
    _warm_up()
    side = None
    while True:
        try:
            name, args = pickle.load(requests)
        except EOFError:   # the parent closed the pipe: done
            return 0
        try:
            if name == "begin":
                from .side import ReferenceSide
                side, value = ReferenceSide(*args), None
            else:
                value = getattr(side, name)(*args)
            reply = ("ok", value)
        except (InstabilityError, SettingsError, GranlmpError) as exc:
            reply = ("error", (type(exc).__name__ if type(exc).__name__ in ("InstabilityError", "ModelBreakdown",
                                                                            "SettingsError") else "GranlmpError",
                               str(exc)))
        except Exception:   # a bug: its traceback goes to the parent
            import traceback
            reply = ("error", ("RuntimeError", f"the check's reference process failed:\n{traceback.format_exc()}"))
        data = pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL)
        answers.write(_LENGTH.pack(len(data)))
        answers.write(data)
        answers.flush()

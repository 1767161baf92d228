"""Stopping the reference solver's compiled loops: a flag they read, and a way to run them that sets it.

A compiled loop holds no Python frame while it runs, so Python's handlers for Ctrl-C and SIGTERM (which run
between bytecodes of the main thread) cannot stop it: a solve of hours would run to its end. The kernels
(:mod:`kernels`) therefore read a :class:`StopFlag` at every step and return at once when it is set, and
:func:`interruptible` runs a call in a worker thread while the main thread waits in short joins, so that a
KeyboardInterrupt reaches the main thread within a fraction of a second, sets the flag, waits the few
steps the loop needs to see it, and is raised again. Work that already runs in a worker thread (a check
solving beside LAMMPS) is stopped by whoever owns its flag; the loop then ends with :class:`Stopped`.

Nothing here knows the equations; it runs calls.
"""

from __future__ import annotations

import threading

import numpy as np

#: How long (s) the main thread waits in one join before it looks for a signal again.
POLL_S = 0.05


class Stopped(Exception):
    """A solve was stopped through its :class:`StopFlag` before it finished (by its owner, not by an error)."""


class StopFlag:
    """A flag the compiled loops read at every step (``array``, int64 of one element); :meth:`set` stops them."""

    def __init__(self):
        self.array = np.zeros(1, dtype=np.int64)

    def set(self) -> None:
        self.array[0] = 1

    @property
    def is_set(self) -> bool:
        return bool(self.array[0])

    def raise_if_set(self) -> None:
        """Stopped if the flag is set (call it after a loop returned: its frames may be incomplete)."""
        if self.is_set:
            raise Stopped("stopped before it finished")


def interruptible(call, stop: StopFlag):
    """``call()``, run so that Ctrl-C and SIGTERM stop it within a fraction of a second.

    In the main thread, ``call`` runs in a worker thread and the main thread waits for it in joins of
    POLL_S; a KeyboardInterrupt raised meanwhile (Ctrl-C, or SIGTERM through granlmp.cli's handler) sets
    ``stop``, waits for the call to return (the compiled loops read the flag at every step) and is raised
    again. Elsewhere (a worker thread already), ``call`` runs in this thread and its owner stops it through
    ``stop``. Either way, if ``stop`` was set when ``call`` returned, :class:`Stopped` is raised (unless the
    KeyboardInterrupt is).
    """
    if threading.current_thread() is not threading.main_thread():
        result = call()
        stop.raise_if_set()
        return result
    outcome: dict = {}

    def work():
        try:
            outcome["value"] = call()
        except BaseException as exc:   # handed to the main thread, which raises it
            outcome["error"] = exc

    worker = threading.Thread(target=work, name="granlmp-solve", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(POLL_S)
    except KeyboardInterrupt:
        stop.set()
        worker.join()
        raise
    if "error" in outcome:
        raise outcome["error"]
    stop.raise_if_set()
    return outcome["value"]

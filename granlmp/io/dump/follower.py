"""A text dump parsed in a background thread while LAMMPS writes it."""

from __future__ import annotations

from pathlib import Path

from .raw import RawDump
from .text import _DumpStream, read_dump


class DumpFollower:
    """Parses a dump in a background thread while LAMMPS writes it; :meth:`result` reads the rest.

    LAMMPS's run releases the GIL (the lammps module calls it through
    ctypes), so on a machine with a spare core the parsing costs no wall
    time. Only frames followed by the next frame's ``ITEM: TIMESTEP`` are
    parsed while the file grows: bytes before that line are all written,
    whatever LAMMPS's buffering. The last frame, and everything should the
    thread have failed, is read after the run, when the file is complete.

    Use :meth:`start` before the run, :meth:`stop` after it (both idempotent), then :meth:`result`.
    """

    #: Most bytes parsed in one numpy call while following: the call holds the GIL, and LAMMPS's
    #: thread waits for it between run chunks; about 10 ms of parsing.
    FOLLOW_BATCH_BYTES = 1 << 18

    def __init__(self, path: str | Path, columns: tuple[str, ...] | list[str], expected_frames: int | None = None,
                 poll_s: float = 0.1, on_frames=None):
        """``on_frames(columns, n_frames)`` is called in the thread after it parsed frames: ``columns``
        maps each column to an (at least n_frames, n_atoms) array whose first n_frames rows are parsed."""
        import threading

        self.path, self.columns, self.expected_frames = Path(path), list(columns), expected_frames
        self.poll_s, self.on_frames, self._reported = poll_s, on_frames, 0
        self._stream: _DumpStream | None = None
        self._error: BaseException | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._follow, name="granlmp-dump-follower", daemon=True)

    def start(self) -> "DumpFollower":
        if not self._thread.is_alive() and not self._stop.is_set():
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def _follow(self) -> None:
        spare = _SpareCore()
        try:
            while not self._stop.is_set():
                if self._stream is None:
                    if not self.path.is_file():
                        self._stop.wait(self.poll_s)
                        continue
                    self._stream = _DumpStream(self.path, self.columns, self.expected_frames).open()
                if not spare():
                    # Every core is busy: parsing now would slow LAMMPS by as much as it saves later.
                    self._stop.wait(_SpareCore.INTERVAL_S)
                    continue
                # Blocks of a few batches, so that stop() waits for no more than that.
                if not self._stream.advance(final=False, batch_bytes=self.FOLLOW_BATCH_BYTES,
                                            block_bytes=4 * self.FOLLOW_BATCH_BYTES,
                                            stop=lambda: self._stop.is_set() or not spare()):
                    self._stop.wait(self.poll_s)
                parser = self._stream.parser
                if self.on_frames is not None and parser.n_frames > self._reported:
                    self.on_frames(parser.data, parser.n_frames)
                    self._reported = parser.n_frames
        except BaseException as exc:  # read again after the run; that read reports the error, if any
            self._error = exc

    def close(self) -> None:
        """Stop the thread and drop what it parsed (after a failed run; :meth:`result` needs no close)."""
        self.stop()
        if self._stream is not None:
            self._stream.close()
            self._stream = None

    def result(self, progress: bool = False) -> RawDump:
        """The whole dump: what the thread parsed and the rest of the file (call after the run)."""
        self.stop()
        stream, self._stream = self._stream, None
        if stream is None or self._error is not None:
            if stream is not None:
                stream.close()
            return read_dump(self.path, self.columns, progress=progress, expected_frames=self.expected_frames)
        with stream:
            stream.advance(final=True)
            return stream.result()


class _SpareCore:
    """Whether the machine has had an idle core (counting the calling thread's own use) of late.

    Measured from /proc/stat's idle time over the last :data:`INTERVAL_S`;
    where there is no /proc/stat, always true.
    """

    INTERVAL_S = 0.25
    #: Idle cores (plus this thread's share of one) below which there is no spare core.
    THRESHOLD = 0.75

    def __init__(self):
        import os
        import time

        self._clock, self._thread_clock = time.monotonic, time.thread_time
        self._cores = os.cpu_count() or 1
        self._last = self._sample()
        self._answer = self._last is not None

    def _sample(self):
        try:
            with open("/proc/stat", "rb") as f:
                fields = [int(x) for x in f.readline().split()[1:9]]
        except (OSError, ValueError):
            return None
        return self._clock(), self._thread_clock(), sum(fields), fields[3] + fields[4]

    def __call__(self) -> bool:
        if self._last is None or self._clock() - self._last[0] < self.INTERVAL_S:
            return self._answer
        now = self._sample()
        if now is None:
            return self._answer
        wall, thread, total, idle = (b - a for a, b in zip(self._last, now))
        self._last = now
        if total > 0 and wall > 0:
            idle_cores = self._cores * idle / total
            self._answer = idle_cores + thread / wall >= self.THRESHOLD
        return self._answer



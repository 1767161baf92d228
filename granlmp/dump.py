"""Reading LAMMPS text dumps into float64 arrays.

The reader streams the file in blocks of a few megabytes (a dump is never
held whole in memory) and parses each frame's atom lines with numpy's C
parser (``np.loadtxt``), which rounds every ``%.17g`` number to the very double LAMMPS wrote:
the arrays are the ones MDAnalysis's ``additional_columns`` give (float64),
about 50 times faster, and without the x y z columns MDAnalysis insists on.
(MDAnalysis keeps positions, velocities and forces of a Timestep in float32
anyway: a 0.5 m coordinate then carries about 6e-8 m of rounding, against
overlaps of micrometres; positions here are t = 0 positions plus ``compute
displace/atom``.) :func:`read_dump_mdanalysis` reads the same arrays through
MDAnalysis, for dumps that have x y z and for cross-checks.

This layer only turns a file into arrays (frames x atoms, sorted by atom
id); units and derived quantities belong to :mod:`granlmp.series`.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import GranlmpError

#: Bytes read from the dump at a time.
BLOCK_BYTES = 1 << 23
_FRAME = b"ITEM: TIMESTEP\n"
_ATOMS = b"ITEM: ATOMS "


@dataclass(frozen=True, eq=False)
class RawDump:
    """The columns of a dump.

    Attributes
    ----------
    steps : int array (n_frames,)
        Timestep number of each frame.
    columns : dict of str to float array (n_frames, n_atoms)
        Each requested column, atoms sorted by id.
    """

    steps: np.ndarray
    columns: dict[str, np.ndarray]

    @property
    def n_frames(self) -> int:
        return len(self.steps)


def read_dump(path: str | Path, columns: tuple[str, ...] | list[str], progress: bool = False,
              expected_frames: int | None = None) -> RawDump:
    """Read ``columns`` of every frame of a LAMMPS text dump (``dump custom``) as float64.

    The file is read in blocks of :data:`BLOCK_BYTES` (never whole into
    memory); with ``progress``, a bar on stderr follows reads that last more
    than 2 s. ``expected_frames`` (if known) sizes the arrays once.

    Raises
    ------
    GranlmpError
        If the file is missing, holds no frame, lacks a requested column, or
        is not a dump of a fixed set of atoms.
    """
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        raise GranlmpError(f"dump {path} is missing or empty")
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=path.stat().st_size, unit="B", unit_scale=True, delay=2.0, desc="reading dump",
                   leave=False)
    try:
        with _DumpStream(path, list(columns), expected_frames) as stream:
            stream.advance(final=True, on_read=bar.update if bar is not None else None)
            return stream.result()
    finally:
        if bar is not None:
            bar.close()


def read_binary_dump(path: str | Path, columns: tuple[str, ...] | list[str]) -> RawDump:
    """Read ``columns`` of every frame of a LAMMPS binary ``dump custom`` (a *.bin file) as float64.

    The format (LAMMPS's dump_custom.cpp, and its tools/binary2txt): per
    frame a header (a negative length and the magic string DUMPCUSTOM, byte
    order, format revision, step, atom count, box, values per atom, unit
    style, time, the column names) and then chunks of doubles, one per
    writing process. Frames are read one at a time; atoms are put in id order.

    Raises
    ------
    GranlmpError
        If the file is missing, is not such a dump, is cut short, or lacks a column.
    """
    import struct

    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        raise GranlmpError(f"dump {path} is missing or empty")
    fast = _fixed_record_dump(path, columns)
    if fast is not None:
        return fast

    def fail(why):
        raise GranlmpError(f"dump {path}: {why}")

    steps: list[int] = []
    data: dict[str, list[np.ndarray]] = {c: [] for c in columns}
    names: list[str] | None = None
    with open(path, "rb") as f:
        def read(n: int) -> bytes:
            chunk = f.read(n)
            if len(chunk) != n:
                fail(f"frame {len(steps) + 1} is cut short")
            return chunk

        def ints(fmt: str):
            return struct.unpack("<" + fmt, read(struct.calcsize("<" + fmt)))

        while True:
            first = f.read(8)
            if not first:
                break
            if len(first) != 8:
                fail(f"frame {len(steps) + 1} is cut short")
            (magic_len,) = struct.unpack("<q", first)
            if magic_len >= 0 or read(-magic_len) != b"DUMPCUSTOM":
                fail(f"frame {len(steps) + 1} is not a LAMMPS binary dump custom frame")
            endian, revision = ints("ii")
            if endian != 1:
                fail("was written with another byte order")
            step, n_atoms = ints("qq")
            (triclinic,) = ints("i")
            read(6 * 4 + (9 if triclinic else 6) * 8)       # boundary flags, box
            (size_one,) = ints("i")
            frame_names = None
            if revision > 1:
                (unit_len,) = ints("i")
                read(unit_len)
                if read(1) != b"\0":
                    read(8)                                   # the time, when written
                (names_len,) = ints("i")
                frame_names = read(names_len).decode("ascii", "replace").split()
            if names is None:
                names = frame_names or []
                missing = [c for c in columns if c not in names]
                if missing:
                    fail(f"no column {', '.join(missing)}")
                index = [names.index(c) for c in columns]
                id_col = names.index("id") if "id" in names else None
            elif frame_names is not None and frame_names != names:
                fail(f"frame {len(steps) + 1} has other columns than the first")
            (n_chunks,) = ints("i")
            parts = []
            for _ in range(n_chunks):
                (n,) = ints("i")
                parts.append(np.frombuffer(read(8 * n), dtype="<f8"))
            values = np.concatenate(parts).reshape(-1, size_one) if parts else np.empty((0, size_one))
            if values.shape[0] != n_atoms or size_one != len(names):
                fail(f"frame {len(steps) + 1} (step {step}) holds {values.shape[0]} atoms of {n_atoms}")
            if id_col is not None:
                ids = values[:, id_col]
                if not (ids[1:] > ids[:-1]).all():
                    values = values[np.argsort(ids, kind="stable")]
            steps.append(step)
            for c, k in zip(columns, index):
                data[c].append(values[:, k])
    if not steps:
        fail("holds no frame")
    return RawDump(steps=np.array(steps, dtype=np.int64), columns={c: np.stack(v) for c, v in data.items()})


#: Byte offset of the step number in a binary frame: after the magic length (8), DUMPCUSTOM (10),
#: byte order (4) and format revision (4).
_BINARY_STEP_AT = 26


def _fixed_record_dump(path: Path, columns) -> RawDump | None:
    """The binary dump read as fixed-size records in one pass, or None to read it frame by frame.

    A serial run with ``sort id`` writes every frame with the same header
    (step number aside) and one chunk of the same size: the file is then an
    array of records, viewed through a memory map. Anything else (several
    chunks from MPI ranks, a cut-short file, a header that changes) is left
    to the frame-by-frame reader, which also words the errors.
    """
    import struct

    with open(path, "rb") as f:
        head = f.read(1 << 16)
    try:
        (magic_len,) = struct.unpack_from("<q", head, 0)
        if magic_len != -10 or head[8:18] != b"DUMPCUSTOM":
            return None
        at = 18
        endian, revision, step, n_atoms, triclinic = struct.unpack_from("<iiqqi", head, at)
        at += 28 + 24 + (9 if triclinic else 6) * 8
        (size_one,) = struct.unpack_from("<i", head, at)
        at += 4
        if endian != 1 or revision < 2:
            return None
        (unit_len,) = struct.unpack_from("<i", head, at)
        at += 4 + unit_len
        if head[at] != 0:
            return None                                   # time written: not needed here, keep it simple
        at += 1
        (names_len,) = struct.unpack_from("<i", head, at)
        names = head[at + 4:at + 4 + names_len].decode("ascii", "replace").split()
        at += 4 + names_len
        n_chunks, n = struct.unpack_from("<ii", head, at)
        at += 8
    except (struct.error, IndexError):
        return None
    if n_chunks != 1 or n != n_atoms * size_one or len(names) != size_one or any(c not in names for c in columns):
        return None
    record = at + 8 * n
    size = path.stat().st_size
    if size % record:
        return None
    frames = np.memmap(path, dtype=np.uint8, mode="r", shape=(size // record, record))
    header = np.asarray(frames[:, :at])
    same = np.ones(at, dtype=bool)
    same[_BINARY_STEP_AT:_BINARY_STEP_AT + 8] = False
    if not (header[:, same] == header[0, same]).all():
        return None
    steps = np.ascontiguousarray(header[:, _BINARY_STEP_AT:_BINARY_STEP_AT + 8]).view("<i8").ravel().astype(np.int64)
    values = np.asarray(frames[:, at:]).view("<f8").reshape(len(steps), n_atoms, size_one)
    if "id" in names:
        ids = values[:, :, names.index("id")]
        if not (ids[:, 1:] > ids[:, :-1]).all():
            values = np.take_along_axis(values, np.argsort(ids, axis=1, kind="stable")[:, :, None], axis=1)
    return RawDump(steps=steps, columns={c: np.ascontiguousarray(values[:, :, names.index(c)]) for c in columns})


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

        # absolute: the LAMMPS session changes the process's working directory while the thread runs
        self.path, self.columns, self.expected_frames = Path(path).absolute(), list(columns), expected_frames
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


class _DumpStream:
    """A dump file read block by block; complete frames go to a :class:`_FrameParser`."""

    def __init__(self, path: Path, columns: list[str], expected_frames: int | None):
        self.path = path
        self.parser = _FrameParser(path, columns, expected_frames)
        self.file = None
        self.pending = b""   # bytes read but not yet parsed: from the start of an incomplete frame on

    def open(self) -> "_DumpStream":
        self.file = open(self.path, "rb")
        return self

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None

    def __enter__(self) -> "_DumpStream":
        return self if self.file is not None else self.open()

    def __exit__(self, *exc_info) -> None:
        self.close()

    def advance(self, final: bool, batch_bytes: int | None = None, on_read=None, stop=None,
                block_bytes: int | None = None) -> bool:
        """Parse the frames now in the file; return whether any bytes were read.

        With ``final`` the file is complete and its last frame is parsed too;
        otherwise parsing stops before the last frame start seen (that frame
        may still be being written). ``stop()`` true ends a non-final advance early.
        """
        got = False
        while True:
            block = self.file.read(block_bytes or BLOCK_BYTES)
            if on_read is not None:
                on_read(len(block))
            got = got or bool(block)
            data = self.pending + block if self.pending else block
            # The frames before the last frame start are complete; at the end of a complete file, all are.
            end = len(data) if (final and not block) else data.rfind(_FRAME)
            start = 0
            if end > 0:
                starts = _frame_starts(data, end)
                self.parser.frames(data, starts, batch_bytes or BLOCK_BYTES)
                start = end
            self.pending = data[start:]
            if not block or (stop is not None and stop()):
                return got

    def result(self) -> RawDump:
        return self.parser.result()


def _frame_starts(data: bytes, end: int) -> list[int]:
    """Offsets of the frame starts in data[:end] (the first at 0 if data is a dump), then ``end``."""
    starts = [0]
    at = data.find(_FRAME, len(_FRAME), end)
    while at >= 0:
        starts.append(at)
        at = data.find(_FRAME, at + len(_FRAME), end)
    starts.append(end)
    return starts


class _FrameParser:
    """Parses frames into per-column (frames x atoms) arrays, grown as needed.

    Frames come in runs: their headers are checked one by one, and their atom
    lines, put together, go to one ``np.loadtxt`` call (numpy's per-call cost
    is most of the time of a small frame). A run that does not parse whole
    goes frame by frame, which finds and reports the faulty frame.
    """

    def __init__(self, path: Path, columns: list[str], expected_frames: int | None = None):
        self.path, self.columns = path, columns
        self.expected_frames = expected_frames
        self.n_frames = 0
        self.steps: np.ndarray | None = None
        self.data: dict[str, np.ndarray] = {}
        self.atoms_line: bytes | None = None

    def _fail(self, why: str):
        raise GranlmpError(f"dump {self.path}: {why}")

    def _header(self, data: bytes, start: int, end: int, number: int) -> tuple[int, int]:
        """(step, first byte of the atom lines) of the frame data[start:end], the number-th of the dump."""
        if not data.startswith(_FRAME, start):
            self._fail(f"frame {number} does not start with ITEM: TIMESTEP")
        atoms_at = data.find(_ATOMS, start, end)
        body = data.find(b"\n", atoms_at, end) + 1 if atoms_at >= 0 else 0
        if body <= 0:
            self._fail(f"frame {number} has no ITEM: ATOMS line")
        header = data[start:atoms_at].split(b"\n")
        try:
            step, n_atoms = int(header[1]), int(header[3])
        except (IndexError, ValueError):
            self._fail(f"frame {number} has a malformed header")
        atoms_line = data[atoms_at:body]
        if self.atoms_line is None:
            self._first(atoms_line, n_atoms, end - start)
        elif atoms_line != self.atoms_line or n_atoms != self.n_atoms:
            self._fail(f"frame {number} has other columns or atoms than the first")
        return step, body

    def frames(self, data: bytes, starts: list[int], batch_bytes: int) -> None:
        """Parse the frames data[starts[k]:starts[k + 1]], in runs of about ``batch_bytes``."""
        first = 0
        while first < len(starts) - 1:
            last = first + 1
            while last < len(starts) - 1 and starts[last + 1] - starts[first] <= batch_bytes:
                last += 1
            self._run(data, starts[first:last + 1])
            first = last

    def _run(self, data: bytes, starts: list[int]) -> None:
        view = memoryview(data)
        heads = [self._header(data, a, b, self.n_frames + 1 + k) for k, (a, b) in enumerate(zip(starts, starts[1:]))]
        ends = starts[1:]
        n = len(heads)
        values = None
        # Whole lines only, n_atoms of them in each frame: else the frame by frame path says what is wrong.
        if all(data.count(b"\n", body, end) == self.n_atoms and data[end - 1:end] == b"\n"
               for (_, body), end in zip(heads, ends)):
            text = view[heads[0][1]:ends[0]] if n == 1 else b"".join(view[body:end] for (_, body), end in zip(heads, ends))
            try:
                values = np.loadtxt(io.BytesIO(text), dtype=np.float64, comments=None, ndmin=2)
            except ValueError:
                values = None
        if values is None or values.shape != (n * self.n_atoms, self.n_cols):
            for (step, body), end in zip(heads, ends):
                self._store(step, self._parse_one(view, body, end, step)[None])
            return
        values = values.reshape(n, self.n_atoms, self.n_cols)
        f = self.n_frames
        while f + n > len(self.steps):
            self._grow()
        self.steps[f:f + n] = [step for step, _ in heads]
        if self.id_col is not None:
            ids = values[:, :, self.id_col]
            unsorted = np.flatnonzero(~(ids[:, 1:] > ids[:, :-1]).all(axis=1))
            for k in unsorted:
                values[k] = values[k][np.argsort(ids[k], kind="stable")]
        for c, col in zip(self.columns, self.col_index):
            self.data[c][f:f + n] = values[:, :, col]
        self.n_frames += n

    def _parse_one(self, view: memoryview, body: int, end: int, step: int) -> np.ndarray:
        values = None
        # LAMMPS ends every line with a newline: a last line without one may be a number cut short.
        if end > body and view[end - 1:end] == b"\n":
            try:
                values = np.loadtxt(io.BytesIO(view[body:end]), dtype=np.float64, comments=None, ndmin=2)
            except ValueError:
                pass
        if values is None or values.shape != (self.n_atoms, self.n_cols):
            self._fail(f"frame {self.n_frames + 1} (step {step}) is incomplete or holds a non-number")
        if self.id_col is not None:
            ids = values[:, self.id_col]
            if not (ids[1:] > ids[:-1]).all():
                values = values[np.argsort(ids, kind="stable")]
        return values

    def _store(self, step: int, values: np.ndarray) -> None:
        f = self.n_frames
        if f == len(self.steps):
            self._grow()
        self.steps[f] = step
        for c, col in zip(self.columns, self.col_index):
            self.data[c][f] = values[0, :, col]
        self.n_frames += 1

    def _first(self, atoms_line: bytes, n_atoms: int, frame_bytes: int) -> None:
        names = atoms_line.decode("ascii", "replace").split()[2:]
        missing = [c for c in self.columns if c not in names]
        if missing:
            self._fail(f"no column {', '.join(missing)}")
        self.atoms_line, self.n_atoms, self.n_cols = atoms_line, n_atoms, len(names)
        self.col_index = [names.index(c) for c in self.columns]
        self.id_col = names.index("id") if "id" in names else None
        if self.expected_frames:
            estimate = self.expected_frames
        else:
            # Room for the frames the file can hold if they are as long as the first (one more, to be
            # safe); untouched pages of np.empty cost no memory.
            estimate = self.path.stat().st_size // max(frame_bytes, 1) + 2
        self.steps = np.empty(estimate, dtype=np.int64)
        self.data = {c: np.empty((estimate, n_atoms)) for c in self.columns}

    def _grow(self) -> None:
        more = max(16, len(self.steps) // 2)
        self.steps = np.concatenate([self.steps, np.empty(more, dtype=np.int64)])
        self.data = {c: np.concatenate([a, np.empty((more, a.shape[1]))]) for c, a in self.data.items()}

    def result(self) -> RawDump:
        if self.n_frames == 0:
            self._fail("holds no frame")
        n = self.n_frames
        # The first n rows are contiguous; the rows left over from the estimate were never touched, so
        # they hold no memory, and a copy would cost more than it saves.
        return RawDump(steps=self.steps[:n], columns={c: a[:n] for c, a in self.data.items()})


def read_dump_mdanalysis(path: str | Path, columns: tuple[str, ...] | list[str]) -> RawDump:
    """:func:`read_dump` through MDAnalysis's DumpReader (slow; the dump must have x y z columns).

    MDAnalysis (2.11) refuses a dump without coordinates ("No coordinate
    information detected") and parses it line by line in Python; granlmp uses
    it only to cross-check :func:`read_dump`.
    """
    import MDAnalysis as mda

    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        raise GranlmpError(f"dump {path} is missing or empty")
    columns = list(columns)
    with warnings.catch_warnings():
        # MDAnalysis warns that a dump has no masses/types to guess from: not needed here.
        warnings.simplefilter("ignore")
        universe = mda.Universe(str(path), format="LAMMPSDUMP", additional_columns=columns)
        trajectory = universe.trajectory
        n_frames, n_atoms = trajectory.n_frames, trajectory.n_atoms
        steps = np.empty(n_frames, dtype=np.int64)
        data = {c: np.empty((n_frames, n_atoms)) for c in columns}
        for f, ts in enumerate(trajectory):
            missing = [c for c in columns if c not in ts.data]
            if missing:
                raise GranlmpError(f"dump {path} has no column {', '.join(missing)}")
            steps[f] = ts.data["step"]
            for c in columns:
                data[c][f] = ts.data[c]
        trajectory.close()
    return RawDump(steps=steps, columns=data)

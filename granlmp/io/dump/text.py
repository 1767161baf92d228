"""LAMMPS text dumps (``dump custom``, ``%.17g``) into float64 arrays.

The reader streams the file in blocks of a few megabytes (a dump is never held whole in memory) and
parses each frame's atom lines with numpy's C parser (``np.loadtxt``), which rounds every ``%.17g``
number to the very double LAMMPS wrote: the arrays are the ones MDAnalysis's ``additional_columns`` give
(float64), about 50 times faster, and without the x y z columns MDAnalysis insists on. (MDAnalysis keeps
positions, velocities and forces of a Timestep in float32 anyway: a 0.5 m coordinate then carries about
6e-8 m of rounding, against overlaps of micrometres; positions here are t = 0 positions plus ``compute
displace/atom``.)
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ...errors import GranlmpError
from .raw import RawDump

#: Bytes read from the dump at a time.
BLOCK_BYTES = 1 << 23
_FRAME = b"ITEM: TIMESTEP\n"
_ATOMS = b"ITEM: ATOMS "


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

        from ...machine import bar_disabled
        bar = tqdm(total=path.stat().st_size, unit="B", unit_scale=True, delay=2.0, desc="reading dump",
                   leave=False, disable=bar_disabled(progress))
    try:
        with _DumpStream(path, list(columns), expected_frames) as stream:
            stream.advance(final=True, on_read=bar.update if bar is not None else None)
            return stream.result()
    finally:
        if bar is not None:
            bar.close()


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



"""LAMMPS binary dumps (``dump custom`` to a ``.bin`` file) into float64 arrays."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from ...errors import GranlmpError
from .raw import RawDump


def read_binary_dump(path: str | Path, columns: tuple[str, ...] | list[str]) -> RawDump:
    """Read ``columns`` of every frame of a LAMMPS binary ``dump custom`` (a *.bin file) as float64.

    The format (LAMMPS's dump_custom.cpp, and its tools/binary2txt): per
    frame a header (a negative length and the magic string DUMPCUSTOM, byte
    order, format revision, step, atom count, box, values per atom, unit
    style, time, the column names) and then chunks of doubles, one per
    writing process. A serial dump of regular records is read as one memory
    map; anything else frame by frame (:class:`_Frames`); atoms are put in id order.

    Raises
    ------
    GranlmpError
        If the file is missing, is not such a dump, is cut short, or lacks a column.
    """
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        raise GranlmpError(f"dump {path} is missing or empty")
    fast = _fixed_record_dump(path, columns)
    if fast is not None:
        return fast
    steps: list[int] = []
    data: dict[str, list[np.ndarray]] = {c: [] for c in columns}
    with open(path, "rb") as f:
        frames = _Frames(f, path, list(columns))
        for step, values in frames:
            steps.append(step)
            for c, k in zip(columns, frames.index):
                data[c].append(values[:, k])
    if not steps:
        frames.fail("holds no frame")
    return RawDump(steps=np.array(steps, dtype=np.int64), columns={c: np.stack(v) for c, v in data.items()})


class _Frames:
    """The frames of an open binary dump, one at a time: (step, values (n_atoms, values per atom) in id order)."""

    def __init__(self, f, path: Path, columns: list[str]):
        self.f, self.path, self.columns = f, path, columns
        self.n_read = 0
        self.names: list[str] | None = None
        self.index: list[int] = []
        self.id_col: int | None = None

    def fail(self, why: str):
        raise GranlmpError(f"dump {self.path}: {why}")

    def _read(self, n: int) -> bytes:
        chunk = self.f.read(n)
        if len(chunk) != n:
            self.fail(f"frame {self.n_read + 1} is cut short")
        return chunk

    def _ints(self, fmt: str):
        return struct.unpack("<" + fmt, self._read(struct.calcsize("<" + fmt)))

    def __iter__(self):
        while True:
            first = self.f.read(8)
            if not first:
                return
            if len(first) != 8:
                self.fail(f"frame {self.n_read + 1} is cut short")
            yield self._frame(first)
            self.n_read += 1

    def _frame(self, first: bytes):
        (magic_len,) = struct.unpack("<q", first)
        if magic_len >= 0 or self._read(-magic_len) != b"DUMPCUSTOM":
            self.fail(f"frame {self.n_read + 1} is not a LAMMPS binary dump custom frame")
        endian, revision = self._ints("ii")
        if endian != 1:
            self.fail("was written with another byte order")
        step, n_atoms = self._ints("qq")
        (triclinic,) = self._ints("i")
        self._read(6 * 4 + (9 if triclinic else 6) * 8)       # boundary flags, box
        (size_one,) = self._ints("i")
        self._columns(self._names(revision))
        (n_chunks,) = self._ints("i")
        parts = []
        for _ in range(n_chunks):
            (n,) = self._ints("i")
            parts.append(np.frombuffer(self._read(8 * n), dtype="<f8"))
        values = np.concatenate(parts).reshape(-1, size_one) if parts else np.empty((0, size_one))
        if values.shape[0] != n_atoms or size_one != len(self.names):
            self.fail(f"frame {self.n_read + 1} (step {step}) holds {values.shape[0]} atoms of {n_atoms}")
        if self.id_col is not None:
            ids = values[:, self.id_col]
            if not (ids[1:] > ids[:-1]).all():
                values = values[np.argsort(ids, kind="stable")]
        return step, values

    def _names(self, revision: int) -> list[str] | None:
        """The column names of a frame's header (format revision 2 and later), the unit style and time skipped."""
        if revision <= 1:
            return None
        (unit_len,) = self._ints("i")
        self._read(unit_len)
        if self._read(1) != b"\0":
            self._read(8)                                     # the time, when written
        (names_len,) = self._ints("i")
        return self._read(names_len).decode("ascii", "replace").split()

    def _columns(self, frame_names: list[str] | None) -> None:
        """Take the first frame's columns; every later frame must have the same."""
        if self.names is None:
            self.names = frame_names or []
            missing = [c for c in self.columns if c not in self.names]
            if missing:
                self.fail(f"no column {', '.join(missing)}")
            self.index = [self.names.index(c) for c in self.columns]
            self.id_col = self.names.index("id") if "id" in self.names else None
        elif frame_names is not None and frame_names != self.names:
            self.fail(f"frame {self.n_read + 1} has other columns than the first")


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



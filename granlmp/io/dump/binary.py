"""LAMMPS binary dumps (``dump custom`` to a ``.bin`` file) into float64 arrays."""

from __future__ import annotations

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



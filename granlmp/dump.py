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


def read_dump(path: str | Path, columns: tuple[str, ...] | list[str], progress: bool = False) -> RawDump:
    """Read ``columns`` of every frame of a LAMMPS text dump (``dump custom``) as float64.

    The file is read in blocks of :data:`BLOCK_BYTES` (never whole into
    memory); with ``progress``, a bar on stderr follows reads that last more
    than 2 s.

    Raises
    ------
    GranlmpError
        If the file is missing, holds no frame, lacks a requested column, or
        is not a dump of a fixed set of atoms.
    """
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        raise GranlmpError(f"dump {path} is missing or empty")
    reader = _FrameParser(path, list(columns))
    size = path.stat().st_size
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=size, unit="B", unit_scale=True, delay=2.0, desc="reading dump", leave=False)
    try:
        with open(path, "rb") as f:
            tail = b""
            while True:
                block = f.read(BLOCK_BYTES)
                if bar is not None:
                    bar.update(len(block))
                data = tail + block if tail else block
                # The frames before the last frame start are complete; at the end of the file, all are.
                end = data.rfind(_FRAME) if block else len(data)
                start = 0
                while start < end:
                    nxt = data.find(_FRAME, start + len(_FRAME), end)
                    nxt = end if nxt < 0 else nxt
                    reader.frame(data, start, nxt)
                    start = nxt
                if not block:
                    break
                tail = data[max(end, 0):]
    finally:
        if bar is not None:
            bar.close()
    return reader.result()


class _FrameParser:
    """Parses frames one by one into per-column (frames x atoms) arrays, grown as needed."""

    def __init__(self, path: Path, columns: list[str]):
        self.path, self.columns = path, columns
        self.n_frames = 0
        self.steps: np.ndarray | None = None
        self.data: dict[str, np.ndarray] = {}
        self.atoms_line: bytes | None = None

    def _fail(self, why: str):
        raise GranlmpError(f"dump {self.path}: {why}")

    def frame(self, data: bytes, start: int, end: int) -> None:
        if not data.startswith(_FRAME, start):
            self._fail(f"frame {self.n_frames + 1} does not start with ITEM: TIMESTEP")
        atoms_at = data.find(_ATOMS, start, end)
        body = data.find(b"\n", atoms_at, end) + 1 if atoms_at >= 0 else 0
        if body <= 0:
            self._fail(f"frame {self.n_frames + 1} has no ITEM: ATOMS line")
        header = data[start:atoms_at].split(b"\n")
        try:
            step, n_atoms = int(header[1]), int(header[3])
        except (IndexError, ValueError):
            self._fail(f"frame {self.n_frames + 1} has a malformed header")
        atoms_line = data[atoms_at:body]
        if self.atoms_line is None:
            self._first(atoms_line, n_atoms, end - start)
        elif atoms_line != self.atoms_line or n_atoms != self.n_atoms:
            self._fail(f"frame {self.n_frames + 1} has other columns or atoms than the first")
        try:
            values = np.loadtxt(io.BytesIO(memoryview(data)[body:end]), dtype=np.float64, comments=None, ndmin=2)
        except ValueError:
            values = None
        if values is None or values.shape != (n_atoms, self.n_cols):
            self._fail(f"frame {self.n_frames + 1} (step {step}) is incomplete or holds a non-number")
        if self.n_frames == len(self.steps):
            self._grow()
        f = self.n_frames
        self.steps[f] = step
        order = None
        if self.id_col is not None:
            ids = values[:, self.id_col]
            if not (ids[1:] > ids[:-1]).all():
                order = np.argsort(ids, kind="stable")
        for c, k in zip(self.columns, self.col_index):
            self.data[c][f] = values[:, k] if order is None else values[order, k]
        self.n_frames += 1

    def _first(self, atoms_line: bytes, n_atoms: int, frame_bytes: int) -> None:
        names = atoms_line.decode("ascii", "replace").split()[2:]
        missing = [c for c in self.columns if c not in names]
        if missing:
            self._fail(f"no column {', '.join(missing)}")
        self.atoms_line, self.n_atoms, self.n_cols = atoms_line, n_atoms, len(names)
        self.col_index = [names.index(c) for c in self.columns]
        self.id_col = names.index("id") if "id" in names else None
        # Room for the frames the file can hold if they are as long as the first (one more, to be safe);
        # untouched pages of np.empty cost no memory.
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

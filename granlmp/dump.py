"""Reading LAMMPS text dumps into float64 arrays, with MDAnalysis.

MDAnalysis keeps positions, velocities and forces of a Timestep in float32;
a 0.5 m coordinate then carries about 6e-8 m of rounding, against overlaps of
micrometres. So every quantity granlmp uses is read as an
``additional_columns`` entry, which MDAnalysis parses as float64, and the
positions come from the t = 0 positions plus ``compute displace/atom``.

This layer only turns a file into arrays (frames x atoms, sorted by atom
id); units and derived quantities belong to :mod:`granlmp.series`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import GranlmpError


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
    """Read ``columns`` of every frame of a LAMMPS text dump as float64.

    The file is read frame by frame (never whole into memory); with
    ``progress``, a bar on stderr follows reads that last more than 2 s.

    Raises
    ------
    GranlmpError
        If the file is missing, holds no frame, or lacks a requested column.
    """
    import MDAnalysis as mda
    from tqdm import tqdm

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
        frames = tqdm(trajectory, total=n_frames, unit="frame", delay=2.0, disable=not progress,
                      desc="reading dump", leave=False)
        for f, ts in enumerate(frames):
            missing = [c for c in columns if c not in ts.data]
            if missing:
                raise GranlmpError(f"dump {path} has no column {', '.join(missing)}")
            steps[f] = ts.data["step"]
            for c in columns:
                data[c][f] = ts.data[c]
        trajectory.close()
    return RawDump(steps=steps, columns=data)

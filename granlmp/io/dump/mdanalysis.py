"""The dump read through MDAnalysis: for dumps that have x y z, and to cross-check :func:`~granlmp.io.dump.read_dump`."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ...errors import GranlmpError
from .raw import RawDump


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


"""The arrays every dump reader returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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

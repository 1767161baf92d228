"""Precompression: a static axial force F0 on the chains' struck ends, held during the run.

A :class:`Precompression` pushes the first bead of every chain (the layout's loaded sites: in a hexagonal
strip the rows that touch x = 0, in a bead list each chain's leftmost bead) along +x with ``force_n`` (N), through a
piston of negligible mass that keeps pushing (a soft load, as a weight or a spring would), against the
right wall, which must be there. The assembly starts in its static equilibrium under that load (solved
by :mod:`granlmp.physics.statics`, once, for both engines); displacements and energies are reported from
that state. In a 1D chain every contact then carries F0 (SPEC sec. 5).

This module describes and validates; the static state is computed by the physics layer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import SceneError
from . import validate as v

@dataclass(frozen=True)
class Precompression:
    """A static force ``force_n`` (N) on the first bead of every chain, along +x, held during the run."""

    force_n: float

    def __post_init__(self):
        object.__setattr__(self, "force_n", v.positive("precompression: force_n", self.force_n))

    def to_dict(self) -> dict:
        return {"force_n": self.force_n}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Precompression":
        data = v.table("precompression", data)
        v.keys("[precompression]", data, required={"force_n"})
        return cls(force_n=data["force_n"])


def check_walls(precompression: Precompression | None, walls: tuple[str, ...]) -> None:
    """SceneError for a precompression with no wall to push against (the right wall) or one that would
    push the loaded end into a wall (the left wall)."""
    if precompression is None:
        return
    if "right" not in walls:
        raise SceneError(f"precompression of {precompression.force_n:g} N has no wall to push against: it pushes "
                         f"the chains' first beads along +x, so the scene needs the right wall (walls: "
                         f"{', '.join(walls) or 'none'})")
    if "left" in walls:
        raise SceneError("precompression pushes the chains' first beads through a piston on the left end, "
                         "where the scene has a left wall; leave the left wall out")

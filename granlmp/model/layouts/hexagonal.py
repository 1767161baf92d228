"""The hexagonal (close-packed) strip: M rows of equal beads, each row offset by R from the one below.

SPEC sec. 5: row k (0-based) at y = R + k sqrt(3) R, odd rows shifted by R in x, so that an inner bead
touches six neighbours (two in its row, two in each neighbouring row, at 60 degrees). Walls: bottom
y = 0, top y = (2 + (M - 1) sqrt(3)) R, left x = 0 (touching the even rows' first beads), and a flat
right wall at the strip's far end, touching only the rows that end on it. Row k is chain k + 1 of
series.h5's /beads/chain. Leonard & Daraio's hexagonal lattices and the networks of Leonard, Ponson &
Daraio (JMPS 2014) are of this family.

This module describes; it computes no contact and knows no engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from ...errors import SceneError
from .base import Bead, Layout, Wall, ints_or_one, intruders_from, keys_of

SQRT3 = math.sqrt(3.0)


@dataclass(frozen=True)
class HexagonalLayout(Layout):
    """A close-packed strip of ``rows`` rows of beads of ``reference_kind`` (radius R).

    Parameters
    ----------
    rows : int
        The number of rows M >= 1.
    per_row : int or tuple of int
        Beads in every row, or in each row from the bottom one (row 1); ``beads`` in a scene file.
    reference_kind : str
        The kind of every bead (intruders apart): its radius R and material set the geometry and units.
    intruders : tuple of Intruder
        Sites of another kind; an intruder sits at its site's centre, so it needs the radius R (a lighter,
        heavier, softer or stiffer bead): a smaller one would float free, a larger one overlap.
    """

    rows: int
    per_row: Any = 20
    reference_kind: str = "heavy"
    intruders: tuple = ()

    def __post_init__(self):
        if isinstance(self.rows, bool) or not isinstance(self.rows, int) or self.rows < 1:
            raise SceneError(f"[layout] rows must be a whole number >= 1, got {self.rows!r}")
        per_row = ints_or_one("[layout] beads", self.per_row, self.rows)
        # one form for one arrangement: an int when every row has the same beads
        object.__setattr__(self, "per_row", per_row[0] if len(set(per_row)) == 1 else per_row)
        object.__setattr__(self, "intruders", intruders_from(self.intruders))

    def row_length(self, row: int) -> int:
        """Beads in row ``row`` (1-based, from the bottom)."""
        return self.per_row if isinstance(self.per_row, int) else self.per_row[row - 1]

    # ----- what it places
    def kinds_used(self) -> set[str]:
        return {self.reference_kind} | {i.kind for i in self.intruders}

    def validate(self, scene) -> None:
        ref = scene.kind(self.reference_kind)
        self.validate_intruders(scene)
        for i in self.intruders:
            radius = scene.kind(i.kind).radius_m
            if radius != ref.radius_m:
                raise SceneError(f"intruder {i.kind!r} at row {i.chain} bead {i.index}: radius {radius!r} m, but a "
                                 f"site of the hexagonal strip holds a bead of radius R = {ref.radius_m!r} m "
                                 f"(a {'smaller' if radius < ref.radius_m else 'larger'} one would "
                                 f"{'float free of' if radius < ref.radius_m else 'overlap'} its neighbours)")

    def bead_count(self) -> int:
        if isinstance(self.per_row, int):
            return self.rows * self.per_row
        return sum(self.per_row)

    def chain_numbers(self) -> tuple[int, ...]:
        return tuple(range(1, self.rows + 1))

    def chain_length(self, chain: int) -> int:
        return self.row_length(chain) if 1 <= chain <= self.rows else 0

    # ----- geometry
    def _row_x(self, r: float, row: int) -> tuple[list[float], float]:
        """Centre x (m) of each bead of ``row`` and the x of its right end, one running sum of diameters."""
        x_left = r if row % 2 == 0 else 0.0  # rows 2, 4, ... (odd 0-based) shifted by R
        xs = []
        for _ in range(self.row_length(row)):
            xs.append(x_left + r)
            x_left += 2.0 * r
        return xs, x_left

    def _right_end_in_r(self, row: int) -> int:
        """The x of ``row``'s right end in R (exact): 2 n, plus the offset 1 of rows 2, 4, ..."""
        return 2 * self.row_length(row) + (1 if row % 2 == 0 else 0)

    def _right_end_m(self, r: float) -> float:
        return max(self._row_x(r, row)[1] for row in self.chain_numbers())

    def beads(self, scene) -> tuple[Bead, ...]:
        """All beads, row by row from the bottom, each row from the left; positions at t = 0."""
        ref = scene.kind(self.reference_kind)
        r, intruders = ref.radius_m, self._intruder_table()
        out = []
        for row in self.chain_numbers():
            y = r + (row - 1) * SQRT3 * r
            for index, x in enumerate(self._row_x(r, row)[0], start=1):
                kind = scene.kind(intruders[(row, index)]) if (row, index) in intruders else ref
                out.append(Bead(row, index, kind.name, kind.material, kind.radius_m, x, y))
        return tuple(out)

    def wall(self, name: str, scene, material: str) -> Wall:
        r = scene.kind(self.reference_kind).radius_m
        if name == "left":
            return Wall(name, "x", 0.0, "lo", material)
        if name == "right":
            return Wall(name, "x", self._right_end_m(r), "hi", material)
        if name == "bottom":
            return Wall(name, "y", 0.0, "lo", material)
        return Wall(name, "y", (2.0 + (self.rows - 1) * SQRT3) * r, "hi", material)

    def transmitting_sites(self, struck_chain: int) -> tuple[tuple[int, int], ...]:
        """The last bead of every row that ends on the right wall: the wave spreads over the rows, and the
        force the strip passes on is the wall's whole force."""
        far = max(self._right_end_in_r(row) for row in self.chain_numbers())
        return tuple((row, self.row_length(row)) for row in self.chain_numbers() if self._right_end_in_r(row) == far)

    def loaded_sites(self) -> tuple[tuple[int, int], ...]:
        """The first bead of every row a flat piston at x = 0 touches: rows 1, 3, ... (rows 2, 4, ... start R
        behind it and are pushed through their neighbours)."""
        return tuple((row, 1) for row in self.chain_numbers() if row % 2 == 1)

    def axis_y_m(self, scene) -> float | None:
        """The strip's mid-line: a mirror axis when M is odd (rows k and M - 1 - k have the same offset)."""
        if self.rows % 2 == 0 or not isinstance(self.per_row, int):
            return None
        return (1.0 + 0.5 * (self.rows - 1) * SQRT3) * scene.kind(self.reference_kind).radius_m

    # ----- scene files
    def to_dict(self) -> dict:
        return self.intruders_dict({"type": "hexagonal", "rows": self.rows,
                                    "beads": self.per_row if isinstance(self.per_row, int) else list(self.per_row),
                                    "reference_kind": self.reference_kind})

    @classmethod
    def from_dict(cls, layout: Mapping[str, Any]) -> "HexagonalLayout":
        keys_of("[layout] (hexagonal)", layout, required={"rows", "beads"}, optional={"reference_kind"})
        return cls(rows=layout["rows"], per_row=layout["beads"], reference_kind=layout.get("reference_kind", "heavy"),
                   intruders=intruders_from(layout.get("intruders", [])))

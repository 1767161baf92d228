"""An explicit bead list: any arrangement, bead by bead (x, y, kind), from a TOML table or a CSV file.

The touching test of :mod:`granlmp.physics.network` decides the contacts, exactly as for the built
layouts; overlapping beads are refused with the pair named, and a bead that touches nothing floats free
and is refused too. Each bead may name its chain (default 1) and role (default a chain bead); beads are
numbered along their chain in the order of the list. The walls, where asked for, touch the beads at the
list's extremes (the bounding box of the beads).

This module describes; it computes no contact and knows no engine.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ...errors import SceneError
from .. import validate as v
from .base import ROLE_CHAIN, ROLE_COUPLING, Bead, Layout, Wall, intruders_from, keys_of

#: Columns of a bead list (CSV header or keys of each table); chain and role are optional.
COLUMNS = ("x_m", "y_m", "kind")
OPTIONAL_COLUMNS = ("chain", "role")


@dataclass(frozen=True)
class ListedBead:
    """One bead of a list: centre (m) at t = 0, kind, chain number and role."""

    x_m: float
    y_m: float
    kind: str
    chain: int = 1
    role: str = ROLE_CHAIN

    def __post_init__(self):
        where = f"bead at ({self.x_m!r}, {self.y_m!r})"
        object.__setattr__(self, "x_m", v.finite(f"{where}: x_m", self.x_m))
        object.__setattr__(self, "y_m", v.finite(f"{where}: y_m", self.y_m))
        v.name(f"{where}: kind", self.kind)
        v.positive_int(f"{where}: chain", self.chain)
        if self.role not in (ROLE_CHAIN, ROLE_COUPLING):
            raise SceneError(f"{where}: role {self.role!r} is not one of {ROLE_CHAIN!r}, {ROLE_COUPLING!r}")

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"x_m": self.x_m, "y_m": self.y_m, "kind": self.kind}
        if self.chain != 1:
            out["chain"] = self.chain
        if self.role != ROLE_CHAIN:
            out["role"] = self.role
        return out


@dataclass(frozen=True)
class ListedLayout(Layout):
    """Beads where a list puts them.

    Parameters
    ----------
    listed : tuple of ListedBead
        The beads, in the order series.h5 stores them; ``beads`` in a scene file.
    reference_kind : str
        The kind whose radius R1 and material set the units (and the walls' default material).
    intruders : tuple of Intruder
        Sites given another kind (the list can say so itself; this is for sweeps over a fixed list).
    """

    listed: tuple
    reference_kind: str = "heavy"
    intruders: tuple = ()

    def __post_init__(self):
        items = tuple(self.listed)
        if not items:
            raise SceneError("[layout] beads: the list is empty")
        out = []
        for n, b in enumerate(items, start=1):
            if isinstance(b, ListedBead):
                out.append(b)
            elif isinstance(b, Mapping):
                v.keys(f"[layout] bead {n}", b, required=set(COLUMNS), optional=OPTIONAL_COLUMNS)
                out.append(ListedBead(**b))
            elif isinstance(b, (tuple, list)) and len(b) in (3, 4, 5):
                out.append(ListedBead(*b))
            else:
                raise SceneError(f"[layout] bead {n}: give x_m, y_m, kind (and optionally chain, role), got {b!r}")
        object.__setattr__(self, "listed", tuple(out))
        object.__setattr__(self, "intruders", intruders_from(self.intruders))
        for chain in {b.chain for b in out}:
            roles = {b.role for b in out if b.chain == chain}
            if len(roles) > 1:
                raise SceneError(f"[layout] beads: chain {chain} mixes roles {sorted(roles)}; "
                                 f"give coupling beads a chain number of their own")

    # ----- what it places
    def kinds_used(self) -> set[str]:
        return {b.kind for b in self.listed} | {self.reference_kind} | {i.kind for i in self.intruders}

    def validate(self, scene) -> None:
        scene.kind(self.reference_kind)
        for b in self.listed:
            scene.kind(b.kind)
        self.validate_intruders(scene)

    def bead_count(self) -> int:
        return len(self.listed)

    def chain_numbers(self) -> tuple[int, ...]:
        return tuple(sorted({b.chain for b in self.listed if b.role == ROLE_CHAIN}))

    def chain_length(self, chain: int) -> int:
        return sum(1 for b in self.listed if b.chain == chain)

    def _ends(self, chain: int) -> tuple[int, int]:
        """Indices (1-based, in list order) of the leftmost and the rightmost bead of ``chain``."""
        xs = [b.x_m for b in self.listed if b.chain == chain]
        return xs.index(min(xs)) + 1, xs.index(max(xs)) + 1

    def loaded_sites(self) -> tuple[tuple[int, int], ...]:
        """Every chain's leftmost bead (whatever the list's order)."""
        return tuple((c, self._ends(c)[0]) for c in self.chain_numbers())

    def transmitting_sites(self, struck_chain: int) -> tuple[tuple[int, int], ...]:
        """The struck chain's rightmost bead (whatever the list's order)."""
        return ((struck_chain, self._ends(struck_chain)[1]),)

    def beads(self, scene) -> tuple[Bead, ...]:
        """The beads in the list's order, numbered along their chains in that order."""
        intruders, numbers, out = self._intruder_table(), {}, []
        for b in self.listed:
            numbers[b.chain] = numbers.get(b.chain, 0) + 1
            kind = scene.kind(intruders.get((b.chain, numbers[b.chain]), b.kind))
            out.append(Bead(b.chain, numbers[b.chain], kind.name, kind.material, kind.radius_m, b.x_m, b.y_m, b.role))
        return tuple(out)

    def wall(self, name: str, scene, material: str) -> Wall:
        beads = self.beads(scene)
        if name == "left":
            return Wall(name, "x", min(b.x_m - b.radius_m for b in beads), "lo", material)
        if name == "right":
            return Wall(name, "x", max(b.x_m + b.radius_m for b in beads), "hi", material)
        if name == "bottom":
            return Wall(name, "y", min(b.y_m - b.radius_m for b in beads), "lo", material)
        return Wall(name, "y", max(b.y_m + b.radius_m for b in beads), "hi", material)

    # ----- scene files
    def to_dict(self) -> dict:
        return self.intruders_dict({"type": "beads", "reference_kind": self.reference_kind,
                                    "beads": [b.to_dict() for b in self.listed]})

    @classmethod
    def from_dict(cls, layout: Mapping[str, Any]) -> "ListedLayout":
        keys_of("[layout] (beads)", layout, required={"beads"}, optional={"reference_kind"})
        beads = layout["beads"]
        if not isinstance(beads, list):
            raise SceneError(f"[layout] beads must be a list of tables of x_m, y_m, kind (or give file = "
                             f"\"beads.csv\"), got {beads!r}")
        return cls(listed=tuple(beads), reference_kind=layout.get("reference_kind", "heavy"),
                   intruders=intruders_from(layout.get("intruders", [])))


def read_bead_csv(path: str | Path) -> list[dict]:
    """The beads of a CSV file with the header x_m,y_m,kind[,chain][,role] (one line per bead)."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
            header = set(rows[0]) if rows else set()
    except FileNotFoundError:
        raise SceneError(f"bead file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise SceneError(f"cannot read bead file {str(path)!r}: {exc}") from None
    if not rows:
        raise SceneError(f"bead file {str(path)!r} holds no bead (a header x_m,y_m,kind and a line per bead)")
    missing = set(COLUMNS) - header
    unknown = header - set(COLUMNS) - set(OPTIONAL_COLUMNS)
    if missing or unknown:
        raise SceneError(f"bead file {str(path)!r}: columns must be {', '.join(COLUMNS)} and optionally "
                         f"{', '.join(OPTIONAL_COLUMNS)}; " + (f"missing {sorted(missing)}" if missing else
                                                              f"unknown {sorted(unknown)}"))
    out = []
    for line, row in enumerate(rows, start=2):
        try:
            bead: dict[str, Any] = {"x_m": float(row["x_m"]), "y_m": float(row["y_m"]), "kind": row["kind"].strip()}
            if row.get("chain") not in (None, ""):
                bead["chain"] = int(row["chain"])
            if row.get("role") not in (None, ""):
                bead["role"] = row["role"].strip()
        except (TypeError, ValueError, AttributeError):
            raise SceneError(f"bead file {str(path)!r}, line {line}: x_m and y_m must be numbers and chain a "
                             f"whole number, got {dict(row)}") from None
        out.append(bead)
    return out


def inline_bead_file(data: dict, base_dir: Path) -> dict:
    """A scene file's data with a [layout] ``file = "beads.csv"`` (relative to ``base_dir``) read into its
    ``beads`` list, so that the scene (and every run directory's scene.toml) holds its beads itself."""
    layout = data.get("layout")
    if not isinstance(layout, dict) or layout.get("type") != "beads" or "file" not in layout:
        return data
    layout = dict(layout)
    if "beads" in layout:
        raise SceneError("[layout] give either beads or file, not both")
    file = layout.pop("file")
    if not isinstance(file, str):
        raise SceneError(f"[layout] file must be the path of a CSV file, got {file!r}")
    layout["beads"] = read_bead_csv(base_dir / file)
    return {**data, "layout": layout}

"""What every layout is and answers: beads, walls, sites, intruders.

A :class:`Layout` is the one place that knows a packing's geometry and the role of each bead (chain beads
of numbered chains, coupling beads between chains). Everything downstream (contact network, deck, series,
analysis, plots) asks the beads it builds for ``chain``, ``index`` and ``role``, and the layout for its
chains, never a chain number with a meaning of its own.

This module describes; it computes no contact and knows no engine.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from ...errors import SceneError
from .. import validate as v

WALL_NAMES = ("left", "right", "bottom", "top")
#: Roles of beads: in a chain (numbered from 1), a coupling bead between chains, a free striker.
ROLE_CHAIN, ROLE_COUPLING, ROLE_STRIKER = "chain", "coupling", "striker"
ROLES = (ROLE_CHAIN, ROLE_COUPLING, ROLE_STRIKER)


@dataclass(frozen=True)
class Bead:
    """One bead of the arrangement, positions at t = 0 in m.

    ``chain`` and ``index`` name its site (``index`` 1-based along the chain; coupling beads and strikers
    are numbered as chains of their own, with the number the layout gives them, which is what series.h5
    stores in /beads/chain); ``role`` says what it is: one of :data:`ROLES`.
    """

    chain: int
    index: int
    kind: str
    material: str
    radius_m: float
    x_m: float
    y_m: float
    role: str = ROLE_CHAIN


def bead_name(bead: Bead) -> str:
    """What a message calls a bead: 'chain 1 bead 13', 'striker bead 1', 'coupling bead 4 of chain 3'."""
    if bead.role == ROLE_STRIKER:
        return f"striker bead {bead.index}"
    if bead.role == ROLE_COUPLING:
        return f"coupling bead {bead.index} of chain {bead.chain}"
    return f"chain {bead.chain} bead {bead.index}"


@dataclass(frozen=True)
class Wall:
    """A rigid plane. ``axis`` 'x' or 'y' is its normal; ``position_m`` its
    coordinate; ``side`` 'lo' if the beads lie on its + side (it bounds them
    from below), 'hi' if they lie on its - side."""

    name: str
    axis: str
    position_m: float
    side: str
    material: str

    @property
    def inward_normal(self) -> tuple[float, float]:
        """Unit vector from the wall into the beads' half-plane."""
        sign = 1.0 if self.side == "lo" else -1.0
        return (sign, 0.0) if self.axis == "x" else (0.0, sign)


@dataclass(frozen=True)
class Intruder:
    """The bead at site (``chain``, ``index``) is of ``kind`` instead of the layout's."""

    chain: int
    index: int
    kind: str

    def __post_init__(self):
        v.positive_int("intruder: chain", self.chain)
        v.positive_int("intruder: index", self.index)
        v.name("intruder: kind", self.kind)

    def to_dict(self) -> dict:
        return {"chain": self.chain, "index": self.index, "kind": self.kind}


def intruders_from(items: Any) -> tuple[Intruder, ...]:
    """Intruders of a [layout] table's ``intruders`` list (tables of chain, index, kind, or such triples)."""
    if not isinstance(items, (list, tuple)):
        raise SceneError(f"[layout] intruders must be a list of tables of chain, index and kind, got {items!r}")
    out = []
    for n, item in enumerate(items, start=1):
        if isinstance(item, Intruder):
            out.append(item)
            continue
        if isinstance(item, (tuple, list)) and len(item) == 3:   # (chain, index, kind), as the builders take them
            out.append(Intruder(*item))
            continue
        item = v.table(f"intruder {n}", item)
        v.keys(f"intruder {n}", item, required={"chain", "index", "kind"})
        out.append(Intruder(item["chain"], item["index"], item["kind"]))
    sites = [(i.chain, i.index) for i in out]
    for site in sites:
        if sites.count(site) > 1:
            raise SceneError(f"two intruders at chain {site[0]} bead {site[1]}")
    return tuple(sorted(out, key=lambda i: (i.chain, i.index)))


class Layout:
    """What every layout answers. Subclasses are frozen dataclasses (a scene's equality and hash include them).

    ``reference_kind``: the kind whose radius R1 and material set the geometry and the paper's units.
    ``intruders``: sites whose bead is of another kind (:class:`Intruder`).
    """

    reference_kind: str
    intruders: tuple = ()

    def kinds_used(self) -> set[str]:
        """Names of the kinds the layout places (the reference kind and intruders included)."""
        raise NotImplementedError

    def validate(self, scene) -> None:
        """SceneError if the layout cannot be built from the scene's kinds."""
        raise NotImplementedError

    def bead_count(self) -> int:
        """How many beads the layout places (an upper bound, known without the geometry)."""
        raise NotImplementedError

    def beads(self, scene) -> tuple[Bead, ...]:
        """Every bead, positions at t = 0 (m), in the order of series.h5's /beads."""
        raise NotImplementedError

    def wall(self, name: str, scene, material: str) -> Wall:
        """The wall called ``name`` (one of :data:`WALL_NAMES`) of this layout in ``scene``."""
        raise NotImplementedError

    def chain_numbers(self) -> tuple[int, ...]:
        """The numbers of the chains (the rows of chain beads), in order."""
        raise NotImplementedError

    def chain_length(self, chain: int) -> int:
        """How many beads chain ``chain`` holds."""
        raise NotImplementedError

    def segment_ends(self, chain: int) -> tuple[int, ...]:
        """Indices after which a segment of ``chain`` ends and another begins (for figures)."""
        return ()

    def has_site(self, chain: int, index: int) -> bool:
        """Whether bead ``index`` (1-based) of chain ``chain`` exists."""
        return chain in self.chain_numbers() and 1 <= index <= self.chain_length(chain)

    def transmitting_sites(self, struck_chain: int) -> tuple[tuple[int, int], ...]:
        """(chain, index) of the beads whose right-wall forces add up to the transmitted force: by default
        the struck chain's last bead (the paper's)."""
        return ((struck_chain, self.chain_length(struck_chain)),)

    def loaded_sites(self) -> tuple[tuple[int, int], ...]:
        """(chain, index) of the beads a precompression's piston pushes: by default every chain's first bead."""
        return tuple((c, 1) for c in self.chain_numbers())

    def axis_y_m(self, scene) -> float | None:
        """The y (m) of the layout's mirror axis if it has one (a symmetric packing), else None."""
        return None

    def to_dict(self) -> dict:
        """The [layout] table of a scene file."""
        raise NotImplementedError

    def pruned(self) -> "Layout":
        """The same arrangement without settings it does not use (two layouts that build the same beads
        then have one sweep state point)."""
        return self

    # ----- intruders, the same for every layout
    def _intruder_table(self) -> dict[tuple[int, int], str]:
        return {(i.chain, i.index): i.kind for i in self.intruders}

    def validate_intruders(self, scene) -> None:
        """SceneError for an intruder at a site the layout does not have, or of an unknown kind."""
        for i in self.intruders:
            scene.kind(i.kind)
            if i.chain not in self.chain_numbers() or not 1 <= i.index <= self.chain_length(i.chain):
                raise SceneError(f"intruder at chain {i.chain} bead {i.index}: the layout has no such site "
                                 f"(intruders replace beads of chains {', '.join(map(str, self.chain_numbers()))})")

    def intruders_dict(self, layout: dict) -> dict:
        """``layout`` with the intruders' list added if there are any."""
        if self.intruders:
            layout["intruders"] = [i.to_dict() for i in self.intruders]
        return layout


def ints_or_one(where: str, value: Any, count: int) -> tuple[int, ...]:
    """A positive int for every one of ``count`` items: one int for all, or a list of ``count``."""
    if isinstance(value, (list, tuple)):
        if len(value) != count:
            raise SceneError(f"{where}: {len(value)} values given for {count} rows")
        return tuple(v.positive_int(where, x) for x in value)
    return (v.positive_int(where, value),) * count


def keys_of(where: str, data: Mapping[str, Any], required: Iterable[str], optional: Iterable[str]) -> None:
    """The [layout] table's keys checked (``intruders`` is allowed in every layout)."""
    v.keys(where, data, required=set(required), optional=set(optional) | {"intruders"})

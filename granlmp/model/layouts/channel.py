"""The channel layout: N parallel chains of segments between walls, coupling beads between them.

:class:`ChannelLayout` is the paper's, generalised: N parallel chains of segments in a rigid channel (SPEC
secs. 2 and 5), coupling beads in the square gaps between neighbouring chains. The reference kind (the heavy
bead, radius R1) sets the channel. N = 2 with the same segments in both chains is the paper.

This module describes; it computes no contact and knows no engine.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ...errors import SceneError
from .. import validate as v
from .base import ROLE_COUPLING, Bead, Layout, Wall, intruders_from, keys_of


@dataclass(frozen=True)
class Segment:
    """``count`` consecutive beads of ``kind`` along each chain; ``coupled``
    puts a coupling bead in each gap between consecutive beads of the segment."""

    kind: str
    count: int
    coupled: bool = False

    def __post_init__(self):
        v.name("segment kind", self.kind)
        v.positive_int(f"segment of {self.kind!r}: count", self.count)
        if not isinstance(self.coupled, bool):
            raise SceneError(f"segment of {self.kind!r}: coupled must be true or false, got {self.coupled!r}")


@dataclass(frozen=True)
class ChannelLayout(Layout):
    """N parallel chains of segments in a rigid channel, coupling beads in the square gaps between chains.

    Chain c runs along y = (2c - 1) R1 (c = 1..N), its beads touching along x from x = 0. Between chains
    c and c + 1 a coupling bead sits at (x midway between beads k, k + 1, y = 2c R1) wherever beads k and
    k + 1 belong to one coupled segment in both chains (the gap is then a square of four R1 beads); it is
    numbered as bead n of chain N + c in series.h5's /beads/chain (N = 2: chain 3, SPEC sec. 4). Walls:
    bottom y = 0, top y = 2 N R1, left x = 0, right x = the longest chain's length. N = 2 is the paper.

    Parameters
    ----------
    segments : tuple of Segment, or tuple of tuples of Segment
        The segments of every chain, from the struck (left) end; or one tuple of segments per chain,
        from chain 1 (chains may differ).
    chains : int
        The number of chains N >= 1.
    reference_kind : str
        The kind whose radius R1 and material set the channel and the paper's dimensionless units.
    coupling_kind : str or None
        The kind of the coupling beads (needed if any segment is coupled).
    intruders : tuple of Intruder
        Chain beads of another kind than their segment's; the chain closes up around them (its beads
        touch), and one in a coupled segment must have the radius R1 (it sits in the square gaps' corners).
    """

    segments: tuple
    chains: int = 2
    reference_kind: str = "heavy"
    coupling_kind: str | None = None
    intruders: tuple = ()

    def __post_init__(self):
        if isinstance(self.chains, bool) or not isinstance(self.chains, int) or self.chains < 1:
            raise SceneError(f"chains must be a whole number >= 1, got {self.chains!r}")
        segments = tuple(self.segments)
        if not segments:
            raise SceneError("a scene needs at least one segment")
        if all(isinstance(s, Segment) for s in segments):
            rows = (segments,)
        elif all(isinstance(s, (tuple, list)) for s in segments):
            rows = tuple(tuple(row) for row in segments)
            if len(rows) != self.chains:
                raise SceneError(f"segments gives {len(rows)} chain(s) of segments, but chains = {self.chains}")
            for c, row in enumerate(rows, start=1):
                if not row:
                    raise SceneError(f"chain {c} has no segments")
                if not all(isinstance(s, Segment) for s in row):
                    raise SceneError(f"chain {c}: segments must be Segment objects, got {row!r}")
        else:
            raise SceneError("segments must be Segments (every chain), or one tuple of Segments per chain")
        # one form for one arrangement: the shared list wherever the chains agree (equal scenes hash equal)
        object.__setattr__(self, "segments", rows[0] if len(set(rows)) == 1 else rows)
        object.__setattr__(self, "intruders", intruders_from(self.intruders))

    @property
    def shared(self) -> bool:
        """Whether every chain has the same segments."""
        return isinstance(self.segments[0], Segment)

    def row(self, chain: int) -> tuple[Segment, ...]:
        """The segments of chain ``chain`` (1-based)."""
        return self.segments if self.shared else self.segments[chain - 1]

    def _distinct_rows(self) -> tuple[tuple[Segment, ...], ...]:
        # the shared list once, not once per chain: a file may ask for a billion chains before it is refused
        return (self.segments,) if self.shared else self.segments

    # ----- what it places
    def kinds_used(self) -> set[str]:
        used = {s.kind for row in self._distinct_rows() for s in row} | {self.reference_kind}
        used |= {i.kind for i in self.intruders}
        if self._any_coupled and self.coupling_kind is not None:
            used.add(self.coupling_kind)
        return used

    @property
    def _any_coupled(self) -> bool:
        return any(s.coupled for row in self._distinct_rows() for s in row)

    def validate(self, scene) -> None:
        ref = scene.kind(self.reference_kind)
        for row in self._distinct_rows():
            for s in row:
                kind = scene.kind(s.kind)
                if kind.radius_m > ref.radius_m:
                    raise SceneError(f"segment kind {s.kind!r}: radius {kind.radius_m!r} m exceeds the reference "
                                     f"radius R1 = {ref.radius_m!r} m, so it would not fit the channel")
                if s.coupled:
                    if self.chains < 2:
                        raise SceneError("coupled segments need chains = 2 or more (coupling beads join two chains)")
                    if kind.radius_m != ref.radius_m:
                        raise SceneError(f"segment of {s.kind!r} is coupled, but coupling beads sit in the square "
                                         f"gaps of beads of radius R1 = {ref.radius_m!r} m; its radius is "
                                         f"{kind.radius_m!r} m")
                    if self.coupling_kind is None:
                        raise SceneError("a segment is coupled, but coupling_kind is not set")
        if self.coupling_kind is not None:
            scene.kind(self.coupling_kind)
        self.validate_intruders(scene)
        for i in self.intruders:
            kind, segment = scene.kind(i.kind), self._segment_of(i.chain, i.index)
            if kind.radius_m > ref.radius_m:
                raise SceneError(f"intruder {i.kind!r} at chain {i.chain} bead {i.index}: radius {kind.radius_m!r} m "
                                 f"exceeds R1 = {ref.radius_m!r} m, so it would not fit the channel")
            if segment.coupled and self.chains > 1 and kind.radius_m != ref.radius_m:
                raise SceneError(f"intruder {i.kind!r} at chain {i.chain} bead {i.index} is in a coupled segment, "
                                 f"where beads need the radius R1 = {ref.radius_m!r} m to hold the coupling beads; "
                                 f"its radius is {kind.radius_m!r} m")

    def _segment_of(self, chain: int, index: int) -> Segment:
        at = 0
        for s in self.row(chain):
            at += s.count
            if index <= at:
                return s
        raise SceneError(f"chain {chain} has no bead {index}")

    def bead_count(self) -> int:
        in_chains = sum(sum(s.count for s in row) for row in self._distinct_rows())
        if self.shared:
            in_chains *= self.chains
        return in_chains * (2 if self.coupling_kind else 1)

    def chain_numbers(self) -> tuple[int, ...]:
        return tuple(range(1, self.chains + 1))

    def coupling_chain(self, lower: int) -> int:
        """The /beads/chain number of the coupling beads between chains ``lower`` and ``lower`` + 1."""
        return self.chains + lower

    def chain_length(self, chain: int) -> int:
        if 1 <= chain <= self.chains:
            return sum(s.count for s in self.row(chain))
        lower = chain - self.chains
        if 1 <= lower < self.chains and self.coupling_kind is not None:
            return sum(k1 - k0 + 1 for k0, k1 in self._coupled_gaps(lower))
        return 0

    def segment_ends(self, chain: int) -> tuple[int, ...]:
        if not 1 <= chain <= self.chains:
            return ()
        ends, at = [], 0
        for s in self.row(chain)[:-1]:
            at += s.count
            ends.append(at)
        return tuple(ends)

    def has_site(self, chain: int, index: int) -> bool:
        return 1 <= chain <= self.chains and 1 <= index <= self.chain_length(chain)

    # ----- geometry
    def _chain(self, scene, chain: int) -> list[tuple[Any, float, int]]:
        """(kind, centre x, segment number) of each bead of ``chain``, from its left end at x = 0."""
        return self._placed(scene, chain)[0]

    def _placed(self, scene, chain: int) -> tuple[list[tuple[Any, float, int]], float]:
        """The beads of ``chain`` as :meth:`_chain` gives them, and the x (m) of its right end: one running
        sum of diameters, so that the last bead touches the right wall to the last bit, however long the chain."""
        beads: list[tuple[Any, float, int]] = []
        intruders = {index: scene.kind(kind) for (c, index), kind in self._intruder_table().items() if c == chain}
        x_right, index = 0.0, 0
        for seg_no, s in enumerate(self.row(chain)):
            kind = scene.kind(s.kind)
            for _ in range(s.count):
                index += 1
                here = intruders.get(index, kind) if intruders else kind
                beads.append((here, x_right + here.radius_m, seg_no))
                x_right += 2.0 * here.radius_m
        return beads, x_right

    def _coupled_gaps(self, lower: int) -> list[tuple[int, int]]:
        """Runs (first k, last k) of the gaps k, k + 1 that lie inside one coupled segment both in chain
        ``lower`` and in the chain above it (as ranges: a chain may hold billions of beads)."""
        def runs(row):
            out, at = [], 0
            for s in row:
                if s.coupled and s.count > 1:
                    out.append((at + 1, at + s.count - 1))
                at += s.count
            return out
        both = []
        for a0, a1 in runs(self.row(lower)):
            for b0, b1 in runs(self.row(lower + 1)):
                if max(a0, b0) <= min(a1, b1):
                    both.append((max(a0, b0), min(a1, b1)))
        return sorted(both)

    def _coupling_sites(self, scene) -> list[tuple[int, float]]:
        """(lower chain, x) of every coupling bead, in bead order; SceneError where the two chains' beads
        k, k + 1 do not sit face to face (a square gap needs them so)."""
        if self.coupling_kind is None:
            return []
        r1 = scene.kind(self.reference_kind).radius_m
        out = []
        for lower in range(1, self.chains):
            gaps = self._coupled_gaps(lower)
            if not gaps:
                continue
            a, b = self._chain(scene, lower), self._chain(scene, lower + 1)
            for k0, k1 in gaps:
                for k in range(k0, k1 + 1):
                    xa, xb = a[k - 1][1], a[k][1]
                    # the same running sum of diameters in both chains unless the segments before differ
                    if abs(xa - b[k - 1][1]) > 1e-9 * r1 or abs(xb - b[k][1]) > 1e-9 * r1:
                        raise SceneError(f"beads {k} and {k + 1} of chains {lower} and {lower + 1} are coupled in "
                                         f"both chains but do not face each other (x = {xa:.6g} m against "
                                         f"{b[k - 1][1]:.6g} m): the segments before them differ in length")
                    out.append((lower, 0.5 * (xa + xb)))
        return out

    def chain_length_m(self, scene, chain: int | None = None) -> float:
        """Length along x (m) of ``chain``, or of the longest chain: the sum of its bead diameters, as
        :meth:`beads` places them."""
        if chain is not None:
            return self._placed(scene, chain)[1]
        if self.shared and not self.intruders:
            return self._placed(scene, 1)[1]
        return max(self._placed(scene, c)[1] for c in self.chain_numbers())

    def beads(self, scene) -> tuple[Bead, ...]:
        """All beads, in order: chain 1, ..., chain N, then the coupling beads row by row; positions at t = 0."""
        r1 = scene.kind(self.reference_kind).radius_m
        out: list[Bead] = []
        for chain in range(1, self.chains + 1):
            y = (2 * chain - 1) * r1
            for i, (kind, x, _) in enumerate(self._chain(scene, chain), start=1):
                out.append(Bead(chain, i, kind.name, kind.material, kind.radius_m, x, y))
        if self.coupling_kind is not None:
            ck = scene.kind(self.coupling_kind)
            numbers: dict[int, int] = {}
            for lower, x in self._coupling_sites(scene):
                numbers[lower] = numbers.get(lower, 0) + 1
                out.append(Bead(self.coupling_chain(lower), numbers[lower], ck.name, ck.material, ck.radius_m,
                                x, 2.0 * lower * r1, ROLE_COUPLING))
        return tuple(out)

    def wall(self, name: str, scene, material: str) -> Wall:
        r1 = scene.kind(self.reference_kind).radius_m
        if name == "left":
            return Wall(name, "x", 0.0, "lo", material)
        if name == "right":
            return Wall(name, "x", self.chain_length_m(scene), "hi", material)
        if name == "bottom":
            return Wall(name, "y", 0.0, "lo", material)
        return Wall(name, "y", 2.0 * self.chains * r1, "hi", material)

    # ----- scene files
    def to_dict(self) -> dict:
        layout: dict[str, Any] = {"chains": self.chains, "reference_kind": self.reference_kind}
        if self.coupling_kind is not None:
            layout["coupling_kind"] = self.coupling_kind

        def table(row):
            return [{"kind": s.kind, "count": s.count, "coupled": s.coupled} for s in row]
        layout["segments"] = table(self.segments) if self.shared else [table(row) for row in self.segments]
        return self.intruders_dict(layout)

    @classmethod
    def from_dict(cls, layout: Mapping[str, Any]) -> "ChannelLayout":
        keys_of("[layout]", layout, required={"segments"}, optional={"chains", "reference_kind", "coupling_kind"})
        segs = layout["segments"]
        if not isinstance(segs, list):
            raise SceneError(f"[layout] segments must be a list of tables (every chain) or a list of lists of "
                             f"tables (one per chain), got {segs!r}")

        def row(items, where):
            out = []
            for n, s in enumerate(items, start=1):
                s = v.table(f"{where}segment {n}", s)
                v.keys(f"{where}segment {n}", s, required={"kind", "count"}, optional={"coupled"})
                out.append(Segment(s["kind"], s["count"], s.get("coupled", False)))
            return tuple(out)
        if segs and all(isinstance(s, list) for s in segs):
            segments: tuple = tuple(row(items, f"chain {c}: ") for c, items in enumerate(segs, start=1))
            chains = layout.get("chains", len(segs))
        else:
            segments = row(segs, "")
            chains = layout.get("chains", 2)
        return cls(segments=segments, chains=chains, reference_kind=layout.get("reference_kind", "heavy"),
                   coupling_kind=layout.get("coupling_kind"), intruders=intruders_from(layout.get("intruders", [])))

    def pruned(self) -> "ChannelLayout":
        if self._any_coupled:
            return self
        return ChannelLayout(self.segments, self.chains, self.reference_kind, None, self.intruders)

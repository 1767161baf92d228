"""Layouts: where a scene's beads sit, what each one is, and where its walls are.

A :class:`Layout` is the one place that knows a packing's geometry and the role of each bead
(chain beads of numbered chains, coupling beads between chains). Everything downstream (contact network,
deck, series, analysis, plots) asks the beads it builds for ``chain``, ``index`` and ``role``, and the
layout for its chains, never a chain number with a meaning of its own. A new packing is a new Layout
subclass registered in :data:`LAYOUTS`.

:class:`ChannelLayout` is the paper's: one or two chains of segments in a rigid channel (SPEC sec. 2).
The reference kind (the heavy bead, radius R1) sets the channel. Chain 1 runs along y = R1, chain 2
along y = 3 R1; beads of a chain touch along x from x = 0. A coupling bead sits at (x midway between
beads k, k+1, y = 2 R1) for each pair of consecutive beads inside a coupled segment. Walls: bottom
y = 0, top y = 2 R1 * chains, left x = 0, right x = the chain length.

This module describes; it computes no contact and knows no engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import SceneError
from . import validate as v

WALL_NAMES = ("left", "right", "bottom", "top")
#: Roles of beads: in a chain (numbered from 1), or a coupling bead between chains.
ROLE_CHAIN, ROLE_COUPLING = "chain", "coupling"


@dataclass(frozen=True)
class Bead:
    """One bead of the arrangement, positions at t = 0 in m.

    ``chain`` and ``index`` name its site (``index`` 1-based along the chain; coupling beads are numbered
    as a chain of their own, with the number the layout gives them, which is what series.h5 stores in
    /beads/chain); ``role`` says what it is: :data:`ROLE_CHAIN` or :data:`ROLE_COUPLING`.
    """

    chain: int
    index: int
    kind: str
    material: str
    radius_m: float
    x_m: float
    y_m: float
    role: str = ROLE_CHAIN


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


class Layout:
    """What every layout answers. Subclasses are frozen dataclasses (a scene's equality and hash include them).

    ``reference_kind``: the kind whose radius R1 and material set the geometry and the paper's units.
    """

    reference_kind: str

    def kinds_used(self) -> set[str]:
        """Names of the kinds the layout places (the reference kind included)."""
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

    def transmitting_site(self, struck_chain: int) -> tuple[int, int]:
        """(chain, index) of the bead whose right-wall force is the transmitted force: the struck chain's last."""
        return struck_chain, self.chain_length(struck_chain)

    def to_dict(self) -> dict:
        """The [layout] table of a scene file."""
        raise NotImplementedError

    def pruned(self) -> "Layout":
        """The same arrangement without settings it does not use (two layouts that build the same beads
        then have one sweep state point)."""
        return self


@dataclass(frozen=True)
class ChannelLayout(Layout):
    """One or two chains of segments in a rigid channel, coupling beads in the coupled segments' gaps.

    Parameters
    ----------
    segments : tuple of Segment
        The segments of each chain, from the struck (left) end.
    chains : int
        1 (a single chain) or 2 (excited + absorbing chain).
    reference_kind : str
        The kind whose radius R1 and material set the channel and the paper's dimensionless units.
    coupling_kind : str or None
        The kind of the coupling beads (needed if any segment is coupled).
    """

    segments: tuple[Segment, ...]
    chains: int = 2
    reference_kind: str = "heavy"
    coupling_kind: str | None = None

    #: The chain number of coupling beads in /beads/chain (SPEC sec. 4: 1 excited, 2 absorbing, 3 coupling).
    COUPLING_CHAIN = 3

    def __post_init__(self):
        object.__setattr__(self, "segments", tuple(self.segments))
        if self.chains not in (1, 2) or isinstance(self.chains, bool):
            raise SceneError(f"chains must be 1 or 2, got {self.chains!r}")
        if not self.segments:
            raise SceneError("a scene needs at least one segment")

    # ----- what it places
    def kinds_used(self) -> set[str]:
        used = {s.kind for s in self.segments} | {self.reference_kind}
        if any(s.coupled for s in self.segments) and self.coupling_kind is not None:
            used.add(self.coupling_kind)
        return used

    def validate(self, scene) -> None:
        ref = scene.kind(self.reference_kind)
        for s in self.segments:
            kind = scene.kind(s.kind)
            if kind.radius_m > ref.radius_m:
                raise SceneError(f"segment kind {s.kind!r}: radius {kind.radius_m!r} m exceeds the reference "
                                 f"radius R1 = {ref.radius_m!r} m, so it would not fit the channel")
            if s.coupled:
                if self.chains != 2:
                    raise SceneError("coupled segments need chains = 2 (coupling beads join two chains)")
                if kind.radius_m != ref.radius_m:
                    raise SceneError(f"segment of {s.kind!r} is coupled, but coupling beads sit in the square "
                                     f"gaps of beads of radius R1 = {ref.radius_m!r} m; its radius is {kind.radius_m!r} m")
                if self.coupling_kind is None:
                    raise SceneError("a segment is coupled, but coupling_kind is not set")
        if self.coupling_kind is not None:
            scene.kind(self.coupling_kind)

    @property
    def beads_per_chain(self) -> int:
        return sum(s.count for s in self.segments)

    def bead_count(self) -> int:
        return self.chains * self.beads_per_chain * (2 if self.coupling_kind else 1)

    def chain_numbers(self) -> tuple[int, ...]:
        return tuple(range(1, self.chains + 1))

    def chain_length(self, chain: int) -> int:
        if 1 <= chain <= self.chains:
            return self.beads_per_chain
        if chain == self.COUPLING_CHAIN and self.chains == 2 and self.coupling_kind is not None:
            return sum(s.count - 1 for s in self.segments if s.coupled)
        return 0

    def segment_ends(self, chain: int) -> tuple[int, ...]:
        ends, at = [], 0
        for s in self.segments[:-1]:
            at += s.count
            ends.append(at)
        return tuple(ends)

    def has_site(self, chain: int, index: int) -> bool:
        return 1 <= chain <= self.chains and 1 <= index <= self.beads_per_chain

    # ----- geometry
    def _chain(self, scene) -> list[tuple[Any, float, int]]:
        """(kind, centre x, segment number) of each bead of a chain, from its left end at x = 0."""
        beads: list[tuple[Any, float, int]] = []
        x_right = 0.0
        for seg_no, s in enumerate(self.segments):
            kind = scene.kind(s.kind)
            for _ in range(s.count):
                beads.append((kind, x_right + kind.radius_m, seg_no))
                x_right += 2.0 * kind.radius_m
        return beads

    def chain_length_m(self, scene) -> float:
        """Length of one chain along x (m): the sum of its bead diameters, as :meth:`beads` places them.

        The same running sum as the bead positions, so that the last bead touches the right wall to the
        last bit, however long the chain.
        """
        x_right = 0.0
        for s in self.segments:
            diameter = 2.0 * scene.kind(s.kind).radius_m
            for _ in range(s.count):
                x_right += diameter
        return x_right

    def beads(self, scene) -> tuple[Bead, ...]:
        """All beads, in order: chain 1, chain 2, coupling beads; positions at t = 0."""
        r1 = scene.kind(self.reference_kind).radius_m
        chain_beads = self._chain(scene)
        out: list[Bead] = []
        for chain in range(1, self.chains + 1):
            y = (2 * chain - 1) * r1
            for i, (kind, x, _) in enumerate(chain_beads, start=1):
                out.append(Bead(chain, i, kind.name, kind.material, kind.radius_m, x, y))
        if self.coupling_kind is not None and self.chains == 2:
            ck = scene.kind(self.coupling_kind)
            n = 0
            for (ka, xa, sa), (_, xb, sb) in zip(chain_beads, chain_beads[1:]):
                if sa == sb and self.segments[sa].coupled:
                    n += 1
                    out.append(Bead(self.COUPLING_CHAIN, n, ck.name, ck.material, ck.radius_m,
                                    0.5 * (xa + xb), 2.0 * r1, ROLE_COUPLING))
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
        layout["segments"] = [{"kind": s.kind, "count": s.count, "coupled": s.coupled} for s in self.segments]
        return layout

    @classmethod
    def from_dict(cls, layout: Mapping[str, Any]) -> "ChannelLayout":
        v.keys("[layout]", layout, required={"segments"}, optional={"chains", "reference_kind", "coupling_kind"})
        segs = layout["segments"]
        if not isinstance(segs, list):
            raise SceneError(f"[layout] segments must be a list of tables, got {segs!r}")
        segments = []
        for n, s in enumerate(segs, start=1):
            s = v.table(f"segment {n}", s)
            v.keys(f"segment {n}", s, required={"kind", "count"}, optional={"coupled"})
            segments.append(Segment(s["kind"], s["count"], s.get("coupled", False)))
        return cls(segments=tuple(segments), chains=layout.get("chains", 2),
                   reference_kind=layout.get("reference_kind", "heavy"), coupling_kind=layout.get("coupling_kind"))

    def pruned(self) -> "ChannelLayout":
        if any(s.coupled for s in self.segments):
            return self
        return ChannelLayout(self.segments, self.chains, self.reference_kind, None)


#: Layouts by the name a scene file's [layout] may give as ``type`` (the channel, the default, needs none).
LAYOUTS = {"channel": ChannelLayout}


def layout_from_dict(data: Mapping[str, Any]) -> Layout:
    """The layout of a scene file's [layout] table: ``type`` (default 'channel') picks the class."""
    data = dict(v.table("layout", data))
    kind = data.pop("type", "channel")
    if kind not in LAYOUTS:
        raise SceneError(f"[layout] type {kind!r} is not a valid layout. Please choose one of: {', '.join(LAYOUTS)}")
    return LAYOUTS[kind].from_dict(data)


def coupling_radius(r1_m: float) -> float:
    """Radius (m) of a bead touching four beads of radius R1 in a square: (sqrt(2) - 1) R1."""
    return (math.sqrt(2.0) - 1.0) * r1_m

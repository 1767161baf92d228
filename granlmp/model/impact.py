"""The impact: which beads move at t = 0, how fast and which way; or a free striker that hits the chain.

An :class:`Excitation` names the struck site (``chain``, ``index``) and the impact speed V0 (m/s, or the
paper's dimensionless V0_bar). Without a striker the struck bead starts at V0 along ``direction``, and
``also`` may set further beads moving (:class:`Struck`, velocities in V0). With a :class:`Striker`, the
struck bead starts at rest and the striker's bead(s), placed before it along ``direction`` at a gap,
move at V0 towards it: E0 is then the striker's kinetic energy (Job, Melo, Sokolow & Sen 2007; SPEC sec. 5).

This module describes; the speeds and energies it implies are computed by the prepared scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import SceneError
from . import validate as v
from .layouts import ROLE_STRIKER, Bead


def _velocity(where: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SceneError(f"{where} must be two numbers [vx, vy] in V0, got {value!r}")
    vx, vy = (v.finite(where, c) for c in value)
    if vx == 0.0 and vy == 0.0:
        raise SceneError(f"{where} is [0, 0]: a struck bead must move")
    return (vx, vy)


@dataclass(frozen=True)
class Struck:
    """A further bead moving at t = 0: site (``chain``, ``index``), ``velocity`` (vx, vy) in V0."""

    chain: int
    index: int
    velocity: tuple[float, float]

    def __post_init__(self):
        v.positive_int("struck bead: chain", self.chain)
        v.positive_int("struck bead: index", self.index)
        object.__setattr__(self, "velocity", _velocity(f"struck bead {self.chain}/{self.index}: velocity",
                                                       self.velocity))

    def to_dict(self) -> dict:
        return {"chain": self.chain, "index": self.index, "velocity": list(self.velocity)}


@dataclass(frozen=True)
class Striker:
    """``count`` free beads of ``kind`` in a line before the struck bead, moving at V0 towards it.

    The first sits ``gap_m`` (m, zero allowed: touching) from the struck bead along -direction, the others
    touching it and each other behind it. Their sites are chain S (one more than the layout's largest
    chain number), beads 1..count from the struck bead outward, role 'striker'.
    """

    kind: str
    count: int = 1
    gap_m: float = 0.0

    def __post_init__(self):
        v.name("striker: kind", self.kind)
        v.positive_int("striker: count", self.count)
        gap = v.finite("striker: gap_m", self.gap_m)
        if gap < 0.0:
            raise SceneError(f"striker: gap_m must be >= 0 (a striker overlapping its target would start "
                             f"with a compressed contact), got {gap!r}")
        object.__setattr__(self, "gap_m", gap)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "count": self.count, "gap_m": self.gap_m}


@dataclass(frozen=True)
class Excitation:
    """The impact. Give exactly one of ``v0_m_s`` (m/s) and ``v0_bar`` (the paper's dimensionless
    V0_bar = V0 / (sqrt(zeta) R1)).

    Parameters
    ----------
    chain, index : int
        The struck site.
    direction : (float, float)
        Unit vector (normalized here) of the struck bead's, or the striker's, velocity; default +x.
    also : tuple of Struck
        Further beads moving at t = 0 (not with a striker).
    striker : Striker or None
        A free striker that hits the struck bead (which then starts at rest).
    at_rest : bool
        Set nothing moving (a driven scene, granlmp/model/drives.py): V0 is then only the run's velocity scale
        (its tolerance, its figures) and the impact's energy is zero.
    """

    chain: int = 1
    index: int = 1
    v0_m_s: float | None = None
    v0_bar: float | None = None
    direction: tuple[float, float] = (1.0, 0.0)
    also: tuple = ()
    striker: Striker | None = None
    at_rest: bool = False

    def __post_init__(self):
        v.positive_int("excitation: chain", self.chain)
        v.positive_int("excitation: index", self.index)
        if (self.v0_m_s is None) == (self.v0_bar is None):
            raise SceneError("excitation: give exactly one of v0_m_s (m/s) and v0_bar (dimensionless)")
        if self.v0_m_s is not None:
            object.__setattr__(self, "v0_m_s", v.positive("excitation: v0_m_s", self.v0_m_s))
        else:
            object.__setattr__(self, "v0_bar", v.positive("excitation: v0_bar", self.v0_bar))
        object.__setattr__(self, "direction", v.unit_vector("excitation: direction", self.direction))
        also = tuple(s if isinstance(s, Struck) else Struck(**v.table("excitation: also", s)) for s in self.also)
        sites = [(self.chain, self.index)] + [(s.chain, s.index) for s in also]
        for site in sites:
            if sites.count(site) > 1:
                raise SceneError(f"excitation: chain {site[0]} bead {site[1]} is struck twice")
        object.__setattr__(self, "also", also)
        if isinstance(self.striker, Mapping):
            object.__setattr__(self, "striker", Striker(**self.striker))
        if self.striker is not None and not isinstance(self.striker, Striker):
            raise SceneError(f"excitation: striker must be a table of kind, count, gap_m, got {self.striker!r}")
        if self.striker is not None and also:
            raise SceneError("excitation: a striker and further struck beads (also) do not go together; "
                             "give the struck beads with no striker, or the striker alone")
        if not isinstance(self.at_rest, bool):
            raise SceneError(f"excitation: at_rest must be true or false, got {self.at_rest!r}")
        if self.at_rest and (self.striker is not None or also):
            raise SceneError("excitation: at_rest sets nothing moving, so it takes no striker and no struck beads "
                             "(also)")

    def striker_beads(self, scene, target: Bead, chain: int) -> tuple[Bead, ...]:
        """The striker's beads, placed before ``target`` against the direction; () without a striker."""
        if self.striker is None:
            return ()
        kind = scene.kind(self.striker.kind)
        dx, dy = self.direction
        out, distance = [], target.radius_m + self.striker.gap_m + kind.radius_m
        for n in range(1, self.striker.count + 1):
            out.append(Bead(chain, n, kind.name, kind.material, kind.radius_m,
                            target.x_m - distance * dx, target.y_m - distance * dy, ROLE_STRIKER))
            distance += 2.0 * kind.radius_m
        return tuple(out)

    def moving(self) -> tuple[tuple[int, int, tuple[float, float]], ...]:
        """(chain, index, velocity in V0) of each bead moving at t = 0 but the striker's."""
        if self.at_rest:
            return ()
        first = () if self.striker is not None else ((self.chain, self.index, self.direction),)
        return first + tuple((s.chain, s.index, s.velocity) for s in self.also)

    def to_dict(self) -> dict:
        exc: dict[str, Any] = {"chain": self.chain, "index": self.index}
        if self.v0_m_s is not None:
            exc["v0_m_s"] = self.v0_m_s
        else:
            exc["v0_bar"] = self.v0_bar
        if self.direction != (1.0, 0.0):
            exc["direction"] = list(self.direction)
        if self.also:
            exc["also"] = [s.to_dict() for s in self.also]
        if self.striker is not None:
            exc["striker"] = self.striker.to_dict()
        if self.at_rest:
            exc["at_rest"] = True
        return exc

    @classmethod
    def from_dict(cls, exc: Mapping[str, Any]) -> "Excitation":
        v.keys("[excitation]", exc, required=set(),
               optional={"chain", "index", "v0_m_s", "v0_bar", "direction", "also", "striker", "at_rest"})
        data = dict(exc)
        if "also" in data:
            if not isinstance(data["also"], list):
                raise SceneError(f"[excitation] also must be a list of tables of chain, index, velocity, "
                                 f"got {data['also']!r}")
            items = []
            for n, s in enumerate(data["also"], start=1):
                s = v.table(f"[excitation] also {n}", s)
                v.keys(f"[excitation] also {n}", s, required={"chain", "index", "velocity"})
                items.append(Struck(**s))
            data["also"] = tuple(items)
        if "striker" in data:
            s = v.table("[excitation.striker]", data["striker"])
            v.keys("[excitation.striker]", s, required={"kind"}, optional={"count", "gap_m"})
            data["striker"] = Striker(**s)
        if "direction" in data:
            data["direction"] = tuple(data["direction"]) if isinstance(data["direction"], list) else data["direction"]
        return cls(**data)

"""Sensors: beads whose force is read as an embedded force sensor reads it.

A :class:`Sensor` names a bead by its site (chain, 1-based index along it). Its force is the mean of the
normal forces of its two contacts along its chain, with beads index - 1 and index + 1: the force an
instrumented bead (a piezoelectric disc sandwiched in a bead) measures, which is not the contact force itself
(in a solitary wave it peaks at about 0.7 of the contacts' peak). The series computes it
(granlmp/analysis/sensors.py) from the pair forces of series.h5; a bead without both contacts along its chain
in the contact network of t = 0 is refused where the network is known (granlmp/physics/prepared.py).

In a scene file::

    [[sensors]]
    chain = 1
    index = 10
    name = "middle"      # optional; default "c1b10"
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import SceneError
from . import validate as v


@dataclass(frozen=True)
class Sensor:
    """A sensor bead: bead ``index`` (1-based) of ``chain``, called ``name``."""

    chain: int
    index: int
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "chain", v.positive_int("sensor chain", self.chain))
        object.__setattr__(self, "index", v.positive_int("sensor index", self.index))
        object.__setattr__(self, "name", v.name("sensor name", self.name or f"c{self.chain}b{self.index}"))

    def to_dict(self) -> dict:
        return {"chain": self.chain, "index": self.index, "name": self.name}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Sensor":
        data = v.table("[[sensors]] entry", data)
        v.keys("[[sensors]] entry", data, required={"chain", "index"}, optional={"name"})
        return cls(chain=data["chain"], index=data["index"], name=data.get("name", ""))


def sensors_from_list(entries) -> tuple[Sensor, ...]:
    """Sensors from Sensor objects or plain tables (a scene file's [[sensors]]); names unique."""
    if isinstance(entries, Mapping) or isinstance(entries, (str, bytes)):
        raise SceneError("sensors must be a list of tables ([[sensors]] entries with chain and index)")
    sensors = tuple(s if isinstance(s, Sensor) else Sensor.from_dict(s) for s in entries)
    v.unique("sensor", [s.name for s in sensors])
    sites = [(s.chain, s.index) for s in sensors]
    for site in sites:
        if sites.count(site) > 1:
            raise SceneError(f"two sensors sit on chain {site[0]}, bead {site[1]}: give each bead one sensor")
    return sensors

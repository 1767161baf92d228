"""Layouts: where a scene's beads sit, what each one is, and where its walls are.

    base        Layout (what every layout answers), Bead, Wall, Intruder, the roles
    channel     ChannelLayout: N parallel chains of segments in a channel, coupling beads between them (the paper's)
    hexagonal   HexagonalLayout: a close-packed strip of M rows
    listed      ListedLayout: an explicit bead list (TOML table or CSV file)

A new packing is a new Layout subclass registered in :data:`LAYOUTS`, under the name a scene file's
[layout] gives as ``type``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ...errors import SceneError
from .. import validate as v
from .base import ROLE_CHAIN, ROLE_COUPLING, ROLE_STRIKER, ROLES, WALL_NAMES, Bead, Intruder, Layout, Wall, bead_name
from .channel import ChannelLayout, Segment
from .hexagonal import HexagonalLayout
from .listed import ListedBead, ListedLayout, inline_bead_file, read_bead_csv

#: Layouts by the name a scene file's [layout] may give as ``type`` (the channel, the default, needs none).
LAYOUTS = {"channel": ChannelLayout, "hexagonal": HexagonalLayout, "beads": ListedLayout}


def layout_from_dict(data: Mapping[str, Any]) -> Layout:
    """The layout of a scene file's [layout] table: ``type`` (default 'channel') picks the class."""
    data = dict(v.table("layout", data))
    kind = data.pop("type", "channel")
    if kind not in LAYOUTS:
        raise SceneError(f"[layout] type {kind!r} is not a valid layout. Please choose one of: {', '.join(LAYOUTS)}")
    if kind == "beads" and "file" in data:
        raise SceneError("[layout] file: a bead file is read when its scene file is loaded (granlmp.load); "
                         "in plain data give the beads as a list")
    return LAYOUTS[kind].from_dict(data)


def coupling_radius(r1_m: float) -> float:
    """Radius (m) of a bead touching four beads of radius R1 in a square: (sqrt(2) - 1) R1."""
    return (math.sqrt(2.0) - 1.0) * r1_m


__all__ = ["LAYOUTS", "ROLE_CHAIN", "ROLE_COUPLING", "ROLE_STRIKER", "ROLES", "WALL_NAMES", "Bead", "ChannelLayout",
           "HexagonalLayout", "Intruder", "Layout", "ListedBead", "ListedLayout", "Segment", "Wall", "bead_name", "coupling_radius",
           "inline_bead_file", "layout_from_dict", "read_bead_csv"]

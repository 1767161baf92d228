"""The model layer: what is simulated, described and validated, with no physics computed and no engine known.

    materials   Material, BeadKind (SI units)
    layouts     Layout (where beads sit, what each is), ChannelLayout (the paper's channel), Bead, Wall, Segment
    scene       Scene (materials, kinds, layout, walls, excitation) and its TOML form
    settings    RunSettings (dt, duration, frame interval in tau)
    presets     the paper's scenes, builders, and SCENE arguments (a preset name or a .toml file)
    units       SI <-> the paper's dimensionless variables
"""

from .layouts import (LAYOUTS, ROLE_CHAIN, ROLE_COUPLING, WALL_NAMES, Bead, ChannelLayout, Layout, Segment, Wall,
                      coupling_radius)
from .materials import STEEL, BeadKind, Material
from .presets import PAPER_R1_M, PAPER_V0_BAR, PRESETS, chain_1d, channel, load, paper_heterogeneous, paper_homogeneous, \
    preset, two_chain
from .scene import Excitation, Scene
from .settings import RunSettings
from .validate import UnitsWarning

__all__ = ["LAYOUTS", "ROLE_CHAIN", "ROLE_COUPLING", "WALL_NAMES", "Bead", "ChannelLayout", "Layout", "Segment",
           "Wall", "coupling_radius", "STEEL", "BeadKind", "Material", "PAPER_R1_M", "PAPER_V0_BAR", "PRESETS",
           "chain_1d", "channel", "load", "paper_heterogeneous", "paper_homogeneous", "preset", "two_chain", "Excitation",
           "Scene", "RunSettings", "UnitsWarning"]

"""The model layer: what is simulated, described and validated, with no physics computed and no engine known.

Its modules::

    materials   Material, BeadKind (SI units)
    layouts     Layout (where beads sit, what each is): ChannelLayout (N chains, the paper's channel),
                HexagonalLayout, ListedLayout (a bead list); Bead, Wall, Segment, Intruder
    impact      Excitation (struck beads, velocity vectors), Striker, Struck
    dissipation Damping: the normal damping of a pair of materials (LAMMPS's granular models)
    friction    Friction: the tangential friction and rolling resistance of a pair of materials
    drives      Drive, WallDrive, Signal: a force on a bead, a wall's displacement, in time
    loading     Precompression: a held force on the chains' first beads
    sensors     Sensor: a bead read as an embedded force sensor (the mean of its two contact forces)
    scene       Scene (materials, kinds, layout, walls, excitation) and its TOML form
    settings    RunSettings (dt, duration, frame interval in tau)
    presets     the paper's scenes, builders, and SCENE arguments (a preset name or a .toml file)
    units       SI <-> the paper's dimensionless variables
"""

from .dissipation import DAMPING_MODELS, Damping
from .friction import TANGENTIAL_MODELS, Friction
from .impact import Striker, Struck
from .loading import Precompression
from .layouts import (LAYOUTS, ROLE_CHAIN, ROLE_COUPLING, ROLE_STRIKER, WALL_NAMES, Bead, ChannelLayout, HexagonalLayout,
                      Intruder, Layout, ListedBead, ListedLayout, Segment, Wall, coupling_radius)
from .materials import STEEL, BeadKind, Material
from .presets import PAPER_R1_M, PAPER_V0_BAR, PRESETS, bead_list, chain_1d, channel, hexagonal_strip, load, \
    paper_heterogeneous, paper_homogeneous, preset, two_chain, with_striker
from .scene import Excitation, Scene
from .sensors import Sensor
from .settings import RunSettings
from .validate import UnitsWarning

__all__ = ["DAMPING_MODELS", "Damping", "TANGENTIAL_MODELS", "Friction", "Precompression", "Sensor", "Striker", "Struck", "LAYOUTS", "ROLE_CHAIN", "ROLE_COUPLING", "ROLE_STRIKER", "WALL_NAMES", "Bead",
           "ChannelLayout", "HexagonalLayout", "Intruder", "Layout", "ListedBead", "ListedLayout", "Segment", "Wall",
           "coupling_radius", "STEEL", "BeadKind", "Material", "PAPER_R1_M", "PAPER_V0_BAR", "PRESETS", "bead_list",
           "chain_1d", "channel", "hexagonal_strip", "load", "paper_heterogeneous", "paper_homogeneous", "preset",
           "two_chain", "with_striker", "Excitation", "Scene", "RunSettings", "UnitsWarning"]

"""The physics layer: the contact law, the prepared scene, energies, timesteps and guards.

    hertz      the Hertz contact law (force, energy, stiffness, coefficients, contact time): HERTZ
    network    the contact network of t = 0 (touching pairs and bead-wall contacts)
    prepared   PreparedScene: a scene's beads, walls, arrays and network, computed once (prepare)
    energies   contact energies of a motion, frame block by frame block
    motion     a motion of every bead -> a Series (energies, wall and transmitted forces)
    timestep   contact times; the LAMMPS timestep for a tolerance (calibration in data/)
    guards     the energy guard and drift warning of both engines

It computes; it runs no engine and writes no file.
"""

from .hertz import HERTZ, HertzLaw
from .network import ContactNetwork
from .prepared import PreparedScene, as_prepared, prepare

__all__ = ["HERTZ", "HertzLaw", "ContactNetwork", "PreparedScene", "as_prepared", "prepare"]

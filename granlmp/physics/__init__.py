"""The physics layer: the contact law, the prepared scene, energies, timesteps and guards.

    hertz      the Hertz contact law (force, energy, stiffness, coefficients, contact time): HERTZ
    network    the contact network of t = 0 (touching pairs and bead-wall contacts)
    prepared   PreparedScene: a scene's beads, walls, arrays and network, computed once (prepare)
    energies   contact energies of a motion, frame block by frame block
    timestep   contact times; the LAMMPS timestep for a tolerance (calibration in data/)
    guards     the energy guard and drift warning of both engines

It computes; it runs no engine and writes no file.
"""

from ..lazy import exports

#: Public names and their modules: they load on first use, so that a module that needs a guard's threshold
#: or a timestep rule (the command line's help texts) does not import numpy with the rest.
_LAZY = {
    **dict.fromkeys(["HERTZ", "HertzLaw"], "hertz"),
    "ContactNetwork": "network",
    **dict.fromkeys(["PreparedScene", "as_prepared", "prepare"], "prepared"),
}
__getattr__, __dir__ = exports(__name__, _LAZY)
__all__ = list(_LAZY)

"""granlmp: LAMMPS-backed DEM of 1D and 2D granular chains of Hertzian spheres.

The layers, a folder each (ARCHITECTURE.md draws them)::

    model     what is simulated: materials, layouts, scenes, run settings, presets, units
    physics   the contact law, the prepared scene, energies, timesteps, guards
    engines   one interface and registry: lammps (deck, run), rk4, verlet and dop853 (the reference solver)
    io        run directories, atomic writes, dumps, series.h5, export
    analysis  summary quantities, comparison
    studies   accuracy (the horizon, dt, every run checked), fastest, optimize, bench, stress, sweep
    plots     figures, films
    cli       the granlmp command

Quick start::

    import granlmp
    scene = granlmp.preset("paper-homogeneous")
    series = granlmp.run_lammps(scene, "runs/hom", granlmp.RunSettings(tau_end=400))
    series = granlmp.Series.from_h5("runs/hom/series.h5")
    reference = granlmp.run_reference(scene, "runs/hom-ref")      # the same equations, no LAMMPS
    from granlmp.analysis import compare
    print(compare(series, reference).text())

Heavy modules (numpy, MDAnalysis, h5py, the lammps module) load only when used.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import (GranlmpError, InstabilityError, LammpsError, LammpsUnavailableError, OutputExistsError,
                     SceneError, SettingsError)
from .lazy import exports

# Everything else loads on first use (PEP 562): `import granlmp` stays free of numpy, so that the
# LAMMPS worker process (granlmp/engines/lammps/worker.py) stays free of it too.
_LAZY = {
    **dict.fromkeys(["PRESETS", "BeadKind", "ChannelLayout", "Damping", "Excitation", "Friction", "HexagonalLayout", "Intruder",
                     "ListedLayout", "Material", "Precompression", "RunSettings", "Scene", "Segment", "Sensor", "Striker", "Struck", "bead_list",
                     "chain_1d", "channel", "hexagonal_strip", "load", "paper_heterogeneous", "paper_homogeneous",
                     "preset", "two_chain", "with_striker"], "model"),
    **dict.fromkeys(["PreparedScene", "prepare", "HERTZ"], "physics"),
    **dict.fromkeys(["run", "run_lammps", "run_reference", "get_engine"], "engines"),
    "render_deck": "engines.lammps.deck",
    "Deck": "engines.lammps.deck",
    "Series": "io.series",
}
_RENAMED = {"get_engine": "get"}
__getattr__, __dir__ = exports(__name__, _LAZY, _RENAMED)

__all__ = ["GranlmpError", "InstabilityError", "LammpsError", "LammpsUnavailableError", "OutputExistsError",
           "SceneError", "SettingsError", "__version__", *_LAZY]

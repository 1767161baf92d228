"""granlmp: LAMMPS-backed DEM of 1D and 2D granular chains of Hertzian spheres.

The pipeline, one module per stage::

    scene -> contacts -> deck -> lammps_run -> dump -> series (series.h5)
    scene -> contacts -> reference (RK4, DOP853)     -> series (series.h5)
    series x series -> compare

Quick start::

    import granlmp
    scene = granlmp.preset("paper-homogeneous")
    series = granlmp.run_lammps(scene, "runs/hom", granlmp.RunSettings(tau_end=400))
    series = granlmp.Series.from_h5("runs/hom/series.h5")
    reference = granlmp.run_reference(scene, "runs/hom-ref")      # the same equations, no LAMMPS
    from granlmp.compare import compare
    print(compare(series, reference).text())

Heavy modules (MDAnalysis, h5py, the lammps module) load only when used.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import GranlmpError, LammpsError, LammpsUnavailableError, OutputExistsError, SceneError, SettingsError
from .scene import (PRESETS, BeadKind, Excitation, Material, RunSettings, Scene, Segment, chain_1d, load,
                    paper_heterogeneous, paper_homogeneous, preset, two_chain)
from .contacts import ContactNetwork, build_network
from .deck import Deck, render_deck
from .pipeline import run_lammps, run_reference


def __getattr__(name):
    # Series pulls in h5py only when asked for.
    if name == "Series":
        from .series import Series
        return Series
    raise AttributeError(f"module 'granlmp' has no attribute {name!r}")


__all__ = [
    "GranlmpError", "LammpsError", "LammpsUnavailableError", "OutputExistsError", "SceneError", "SettingsError",
    "PRESETS", "BeadKind", "Excitation", "Material", "RunSettings", "Scene", "Segment", "chain_1d", "load",
    "paper_heterogeneous", "paper_homogeneous", "preset", "two_chain", "ContactNetwork", "build_network",
    "Deck", "render_deck", "run_lammps", "run_reference", "Series", "__version__",
]

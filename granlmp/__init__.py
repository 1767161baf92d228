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

Heavy modules (numpy, MDAnalysis, h5py, the lammps module) load only when used.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import GranlmpError, LammpsError, LammpsUnavailableError, OutputExistsError, SceneError, SettingsError

# Everything else loads on first use (PEP 562): `import granlmp` stays free of numpy, so that the
# LAMMPS worker process (granlmp/lammps_worker.py), which imports granlmp.lammps_run, stays free of it too.
_LAZY = {
    **dict.fromkeys(["PRESETS", "BeadKind", "Excitation", "Material", "RunSettings", "Scene", "Segment", "chain_1d",
                     "load", "paper_heterogeneous", "paper_homogeneous", "preset", "two_chain"], "scene"),
    **dict.fromkeys(["ContactNetwork", "build_network"], "contacts"),
    **dict.fromkeys(["Deck", "render_deck"], "deck"),
    **dict.fromkeys(["run_lammps", "run_reference"], "pipeline"),
    "Series": "series",
}


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'granlmp' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "GranlmpError", "LammpsError", "LammpsUnavailableError", "OutputExistsError", "SceneError", "SettingsError",
    "PRESETS", "BeadKind", "Excitation", "Material", "RunSettings", "Scene", "Segment", "chain_1d", "load",
    "paper_heterogeneous", "paper_homogeneous", "preset", "two_chain", "ContactNetwork", "build_network",
    "Deck", "render_deck", "run_lammps", "run_reference", "Series", "__version__",
]

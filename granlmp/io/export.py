"""A series as a trajectory other tools open: a LAMMPS dump (``lammpstrj``), extended XYZ (``extxyz``) or H5MD.

The run's own dump holds velocities only (the deck leaves positions out: validation/deck_choices.md), so
MDAnalysis finds no coordinates in it and OVITO no positions. An export rebuilds the positions as
x0 + u in float64 from series.h5 (what the deck's dump cannot give to rounding: micrometre displacements
on 0.5 m positions) and writes, per frame, every bead's position, velocity and radius (and, in the dump, its
mass). The box's lower corner is the origin (MDAnalysis reads a dump's coordinates relative to it), or lower
where a bead centre goes below 0.

The text formats are SI: positions and radii in m, velocities in m/s, masses in kg; the frame's time in s is the
``ITEM: TIMESTEP`` step times dt (lammpstrj: the format has no time MDAnalysis reads, so MDAnalysis is given dt,
:func:`mdanalysis_hint`) or ``Time`` (extxyz). Bead types number the scene's kinds from 1 in the order of its
``[kinds]`` tables. The file is written atomically. Tested with MDAnalysis 2.11 (both, with masses and times)
and OVITO 3.17's Python module (both, with masses, radii and velocities: tests/test_export.py).

H5MD (https://www.nongnu.org/h5md/, version 1.1) is written with h5py in float64, units as attributes:
``particles/trajectory/{position, velocity}/{step, time, value}``, the time-independent ``species`` (the bead
type), ``mass`` (kg) and ``radius``, and a box without periodic boundaries. The particles group is called
``trajectory`` and lengths are in nm (``position``, ``radius``), velocities in m s-1 and times in s, because
MDAnalysis's H5MD reader looks for that group and knows lengths in Angstrom, nm, pm and fm only (metres it
refuses): so it opens the file as it is. OVITO 3.17 reads no H5MD at all (its list of input formats has none);
its users take the lammpstrj or the extxyz.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .atomic import atomic_path

if TYPE_CHECKING:   # numpy is imported where it is used: the command line's parser loads this module
    import numpy as np

#: The formats and their file suffixes.
FORMATS = {"lammpstrj": ".lammpstrj", "extxyz": ".extxyz", "h5md": ".h5md"}


def positions(series) -> tuple[np.ndarray, np.ndarray]:
    """Bead positions (n_frames, n_beads) x and y, m: the positions at t = 0 plus the displacements."""
    p = series.prepared
    return p.position[:, 0] + series.ux, p.position[:, 1] + series.uy


def export(series, path: str | Path, fmt: str | None = None, every: int = 1, progress: bool = False) -> Path:
    """Write ``series`` to ``path`` as ``fmt`` (default: by the suffix), every ``every``-th frame; the path.

    ``progress``: a progress bar on stderr for an export of more than a couple of seconds."""
    import numpy as np
    from tqdm import tqdm
    from ..machine import bar_disabled

    from ..errors import GranlmpError

    path = Path(path)
    fmt = fmt or next((f for f, suffix in FORMATS.items() if path.suffix == suffix), None)
    if fmt not in FORMATS:
        raise GranlmpError(f"cannot tell the format of {path}: give one of {', '.join(FORMATS)} "
                           f"(or a file ending in {', '.join(FORMATS.values())})")
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise GranlmpError(f"every must be a whole number >= 1, got {every!r}")
    x, y = positions(series)
    frames = range(0, series.n_frames, every)
    kinds = [k.name for k in series.scene.kinds]
    types = np.array([kinds.index(b.kind) + 1 for b in series.prepared.beads])
    radius = series.prepared.radius
    margin = float(radius.max())
    # MDAnalysis reads a dump's coordinates relative to the box's lower corner: it sits at the origin, so that
    # the positions read are granlmp's, unless a bead centre goes below 0 (a striker placed before x = 0)
    box = (min(0.0, float(x.min())), float(x.max()) + margin, min(0.0, float(y.min())), float(y.max()) + margin)
    if fmt == "h5md":
        with atomic_path(path) as tmp:
            _h5md(series, tmp, list(frames), x, y, types)
        return path
    # what leads each bead's line (its id and type, or its kind's name), as Python objects once
    head, row, labels = ((_lammpstrj_head, LAMMPSTRJ_ROW, (range(1, len(types) + 1), types.tolist(),
                                                            series.prepared.mass.tolist()))
                         if fmt == "lammpstrj" else (_extxyz_head, EXTXYZ_ROW, ([kinds[t - 1] for t in types],)))
    radii, frame_format = radius.tolist(), row * len(types)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        for n in tqdm(frames, unit="frame", desc=f"export {path.name}", delay=2.0, disable=bar_disabled(progress)):
            # one format call per frame: the numbers are formatted in C, not one by one in Python
            beads = zip(*labels, x[n].tolist(), y[n].tolist(), series.vx[n].tolist(), series.vy[n].tolist(), radii)
            f.write(head(series, n, len(types), margin, box))
            f.write(frame_format % tuple(v for bead in beads for v in bead))
    return path


#: One bead's line of each text format, in SI units, every float to 17 significant digits (float64 exactly).
LAMMPSTRJ_ROW = "%d %d %.17g %.17g %.17g 0 %.17g %.17g 0 %.17g\n"
EXTXYZ_ROW = "%s %.17g %.17g 0 %.17g %.17g 0 %.17g\n"


def _lammpstrj_head(series, n: int, n_beads: int, r_max: float, box) -> str:
    return (f"ITEM: TIMESTEP\n{n * series.frame_stride}\nITEM: NUMBER OF ATOMS\n{n_beads}\n"
            f"ITEM: BOX BOUNDS ff ff ff\n{box[0]:.17g} {box[1]:.17g}\n{box[2]:.17g} {box[3]:.17g}\n"
            f"0 {r_max:.17g}\n"
            "ITEM: ATOMS id type mass x y z vx vy vz radius\n")


def _extxyz_head(series, n: int, n_beads: int, r_max: float, box) -> str:
    lattice = f"{box[1] - box[0]:.17g} 0 0 0 {box[3] - box[2]:.17g} 0 0 0 {r_max:.17g}"
    return (f'{n_beads}\nLattice="{lattice}" Origin="{box[0]:.17g} {box[2]:.17g} 0" '
            f'Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1 Time={series.time_s[n]:.17g} pbc="F F F"\n')


def _h5md(series, path, frames: list, x, y, types) -> None:
    """The frames as H5MD 1.1 (module docstring)."""
    import h5py
    import numpy as np

    from .. import __version__

    p = series.prepared
    n = np.asarray(frames)
    steps = n * series.frame_stride
    zeros = np.zeros((len(n), p.n_beads))
    with h5py.File(path, "w") as f:
        h5md = f.create_group("h5md")
        h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
        h5md.create_group("author").attrs["name"] = "granlmp"
        creator = h5md.create_group("creator")
        creator.attrs["name"], creator.attrs["version"] = "granlmp", __version__
        beads = f.create_group("particles/trajectory")
        box = beads.create_group("box")
        box.attrs["dimension"] = np.int32(3)
        box.attrs["boundary"] = np.array([b"none"] * 3, dtype="S4")
        for name, columns, unit in (("position", (x[n] * NM_PER_M, y[n] * NM_PER_M), "nm"),
                                    ("velocity", (series.vx[n], series.vy[n]), "m s-1")):
            g = beads.create_group(name)
            g.create_dataset("step", data=steps.astype(np.int64))
            g.create_dataset("time", data=np.asarray(series.time_s)[n]).attrs["unit"] = "s"
            g.create_dataset("value", data=np.stack([*columns, zeros], axis=-1)).attrs["unit"] = unit
        beads.create_dataset("species", data=types.astype(np.int32))
        beads.create_dataset("mass", data=p.mass).attrs["unit"] = "kg"
        beads.create_dataset("radius", data=p.radius * NM_PER_M).attrs["unit"] = "nm"


#: H5MD lengths are written in nm (module docstring).
NM_PER_M = 1e9


def mdanalysis_hint(series, path: Path, fmt: str) -> str:
    """How MDAnalysis opens the export ``path`` of ``series`` with its times right: a LAMMPS dump counts steps, and
    MDAnalysis's time is the step times the dt it is given, in ps."""
    if fmt == "lammpstrj":
        return (f"MDAnalysis: mda.Universe({str(path)!r}, format='LAMMPSDUMP', dt={series.dt_s * 1e12!r}) "
                f"(dt in ps a step: times in ps, lengths in m as written)")
    if fmt == "h5md":
        return f"MDAnalysis: mda.Universe({str(path)!r}, format='H5MD') (lengths in nm, velocities in m/s)"
    return f"MDAnalysis: mda.Universe({str(path)!r}, format='XYZ') (positions only; OVITO reads the velocities too)"

"""LAMMPS decks: a scene and run settings rendered into a self-contained directory.

A :class:`Deck` is a mapping file name -> text (``in.granlmp`` and its data
file) made from the Jinja2 templates in ``templates/`` with StrictUndefined,
so a hole in a template is an error, never an empty string. ``Deck.write``
refuses to overwrite. The directory runs unchanged with ``lmp -in in.granlmp``.

This module renders; it does not run LAMMPS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from .contacts import bead_arrays, effective_modulus
from .errors import OutputExistsError
from .scene import RunSettings, Scene
from . import units

INPUT_FILE = "in.granlmp"
DATA_FILE = "data.granlmp"
DUMP_FILE = "dump.granlmp"
LOG_FILE = "log.lammps"


def template_dir() -> Path:
    """Where the templates are: inside the installed package, or ``templates/`` of a checkout."""
    installed = Path(__file__).with_name("templates")
    if installed.is_dir():
        return installed
    return Path(__file__).resolve().parent.parent / "templates"


def _num(x: float) -> str:
    """A float as LAMMPS reads it back exactly (shortest round-trip repr)."""
    return repr(float(x))


@dataclass(frozen=True)
class WallFix:
    """One ``fix wall/gran`` of the deck: a wall acting on one group of beads."""

    id: str
    name: str          # the scene's wall name
    group: str
    plane: str         # e.g. 'yplane 0.0 NULL'
    axis: str          # 'x' or 'y': the force column f_ID[2] or f_ID[3]
    E: str
    nu: str
    e_star: str

    @property
    def force_column(self) -> str:
        """Dump column of this wall's normal force component on each bead (N)."""
        return f"f_{self.id}[{2 if self.axis == 'x' else 3}]"


@dataclass(frozen=True)
class Deck:
    """The files of a deck and what a reader of its output needs to know.

    Attributes
    ----------
    files : mapping of str to str
        File name -> content.
    n_steps, frame_stride : int
    dt_s : float
        Timestep in s.
    dump_columns : tuple of str
        Columns of the dump, in order.
    wall_fixes : tuple of WallFix
    """

    files: Mapping[str, str]
    n_steps: int
    frame_stride: int
    dt_s: float
    dump_columns: tuple[str, ...]
    wall_fixes: tuple[WallFix, ...]

    def write(self, directory: str | Path, overwrite: bool = False) -> Path:
        """Write the files into ``directory`` (created if missing); refuse to replace files unless ``overwrite``."""
        directory = Path(directory)
        if not overwrite:
            clash = [name for name in self.files if (directory / name).exists()]
            if clash:
                raise OutputExistsError(f"{directory} already holds {', '.join(clash)}; use --force to replace it")
        directory.mkdir(parents=True, exist_ok=True)
        for name, text in self.files.items():
            (directory / name).write_text(text, encoding="utf-8")
        return directory


def box_bounds(scene: Scene, settings: RunSettings) -> dict[str, str]:
    """A box that no bead can leave during the run.

    Energy bounds speed: with all contacts at rest at t = 0 and no
    dissipation, bead i never moves faster than V0 sqrt(m_struck / m_i), so
    it stays within V0 sqrt(m_struck / m_i) * t_end of where it started.
    """
    b = bead_arrays(scene)
    t_end_s = settings.tau_end * units.seconds_per_tau(scene.zeta)
    v_bound = scene.v0_m_s * math.sqrt(b["mass"][scene.excited_bead] / b["mass"].min())
    margin = v_bound * t_end_s + b["radius"].max()
    pos, rad = b["position"], b["radius"]
    lo = (pos - rad[:, None]).min(axis=0) - margin
    hi = (pos + rad[:, None]).max(axis=0) + margin
    zr = b["radius"].max()
    return {"xlo": _num(lo[0]), "xhi": _num(hi[0]), "ylo": _num(lo[1]), "yhi": _num(hi[1]),
            "zlo": _num(-zr), "zhi": _num(zr)}


def _wall_fixes(scene: Scene, material_types: dict[str, int]) -> list[WallFix]:
    """One fix per wall, or per wall and bead material where the beads are of several materials.

    LAMMPS's wall/gran hertz/material uses the fix's E and nu for both the
    wall and the bead (E* = E / (2 (1 - nu^2))). To obtain eq. 3's E* of the
    bead material against the wall material, the fix gets
    E = 2 (1 - nu_w^2) E*(bead, wall) with nu = nu_w; when bead and wall are
    of one material that is exactly the material's own E.
    """
    mats = {m.name: m for m in scene.materials}
    bead_materials = sorted(material_types, key=material_types.get)
    fixes = []
    for wall in scene.wall_objects:
        wm = mats[wall.material]
        for mat_name in bead_materials:
            bm = mats[mat_name]
            e_star = effective_modulus(bm.youngs_modulus_pa, bm.poisson_ratio, wm.youngs_modulus_pa, wm.poisson_ratio)
            e_fix = wm.youngs_modulus_pa if bm == wm else 2.0 * (1.0 - wm.poisson_ratio**2) * e_star
            single = len(bead_materials) == 1
            lo_hi = f"{_num(wall.position_m)} NULL" if wall.side == "lo" else f"NULL {_num(wall.position_m)}"
            fixes.append(WallFix(
                id=f"wall_{wall.name}" if single else f"wall_{wall.name}_{mat_name}",
                name=wall.name, group="all" if single else f"mat_{mat_name}",
                plane=f"{wall.axis}plane {lo_hi}", axis=wall.axis,
                E=_num(e_fix), nu=_num(wm.poisson_ratio), e_star=_num(e_star)))
    return fixes


def render_deck(scene: Scene, settings: RunSettings | None = None) -> Deck:
    """Render the deck of ``scene`` under ``settings`` (default :class:`RunSettings`)."""
    import jinja2

    settings = settings or RunSettings()
    b = bead_arrays(scene)
    material_types: dict[str, int] = {}
    for bead in scene.beads:
        material_types.setdefault(bead.material, len(material_types) + 1)
    mats = {m.name: m for m in scene.materials}
    atoms = [{"id": n + 1, "type": material_types[bead.material], "diameter": _num(2.0 * bead.radius_m),
              "density": _num(mats[bead.material].density_kg_m3), "x": _num(bead.x_m), "y": _num(bead.y_m)}
             for n, bead in enumerate(scene.beads)]
    types = [{"id": t, "material": name, "E": _num(mats[name].youngs_modulus_pa), "nu": _num(mats[name].poisson_ratio)}
             for name, t in material_types.items()]
    groups = ([{"name": f"mat_{name}", "types": [t]} for name, t in material_types.items()]
              if len(material_types) > 1 else [])
    walls = _wall_fixes(scene, material_types)
    sqrt_zeta = math.sqrt(scene.zeta)
    dt_s = settings.dt_tau / sqrt_zeta
    columns = ("id", "x", "y", "z", "vx", "vy", "c_u[1]", "c_u[2]") + tuple(w.force_column for w in walls)
    exc = scene.excitation
    context = {
        "scene_name": scene.name,
        "atoms": atoms,
        "n_types": len(material_types),
        "types": types,
        "groups": groups,
        "walls": walls,
        "box": box_bounds(scene, settings),
        "data_file": DATA_FILE,
        "dump_file": DUMP_FILE,
        "dump_columns": columns,
        "skin": _num(0.1 * b["radius"].min()),
        "sqrt_zeta": _num(sqrt_zeta),
        "dt_tau": _num(settings.dt_tau),
        "dt_s": _num(dt_s),
        "tau_end": _num(settings.n_steps * settings.dt_tau),
        "n_steps": settings.n_steps,
        "frame_stride": settings.frame_stride,
        "thermo_every": max(1, settings.n_steps // 10),
        "excitation": {"chain": exc.chain, "index": exc.index, "atom_id": scene.excited_bead + 1,
                       "v0": _num(scene.v0_m_s), "v0_bar": _num(scene.v0_bar)},
    }
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(template_dir()), undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True,
                             autoescape=False)
    files = {INPUT_FILE: env.get_template("in.granlmp.j2").render(context),
             DATA_FILE: env.get_template("data.granlmp.j2").render(context)}
    return Deck(files=files, n_steps=settings.n_steps, frame_stride=settings.frame_stride, dt_s=dt_s,
                dump_columns=columns, wall_fixes=tuple(walls))

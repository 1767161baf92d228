"""LAMMPS decks: a scene and run settings rendered into a self-contained directory.

A :class:`Deck` is a mapping file name -> text (``in.granlmp`` and its data
file) made from the Jinja2 templates in ``templates/`` with StrictUndefined,
so a hole in a template is an error, never an empty string. ``Deck.write``
refuses to overwrite. The directory runs unchanged with ``lmp -in in.granlmp``.

This module renders; it does not run LAMMPS.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from .contacts import bead_arrays, build_network, effective_modulus, speed_bounds
from .errors import OutputExistsError
from .guards import KE_GUARD_RTOL, check_every
from .scene import RunSettings, Scene
from . import units
from .layout import BINARY_DUMP_FILE, DATA_FILE, DUMP_FILE, INPUT_FILE, LOG_FILE  # noqa: F401 (re-exported)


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
    dump_file : str
        Name of the dump in the deck directory (text, or binary for a .bin name).
    """

    files: Mapping[str, str]
    n_steps: int
    frame_stride: int
    dt_s: float
    dump_columns: tuple[str, ...]
    wall_fixes: tuple[WallFix, ...]
    dump_file: str = DUMP_FILE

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

    Each bead stays within its speed bound (:func:`~granlmp.contacts.speed_bounds`)
    times the run's duration of where it started.
    """
    b = bead_arrays(scene)
    margin = speed_bounds(scene).max() * run_duration_s(scene, settings) + b["radius"].max()
    pos, rad = b["position"], b["radius"]
    lo = (pos - rad[:, None]).min(axis=0) - margin
    hi = (pos + rad[:, None]).max(axis=0) + margin
    zr = b["radius"].max()
    return {"xlo": _num(lo[0]), "xhi": _num(hi[0]), "ylo": _num(lo[1]), "yhi": _num(hi[1]),
            "zlo": _num(-zr), "zhi": _num(zr)}


#: Safety factor on the energy bound of a bead's travel: Verlet conserves a shadow energy, not the
#: exact one, and a wall that is kept without need costs only time.
REACH_SAFETY = 2.0


def run_duration_s(scene: Scene, settings: RunSettings) -> float:
    """Simulated time of the deck's run, s: its steps, rounded up to whole frames, not just tau_end."""
    return settings.n_steps * settings.dt_tau * units.seconds_per_tau(scene.zeta)


def bead_reach(scene: Scene, settings: RunSettings) -> np.ndarray:
    """How far (m) each bead can travel during the run: its speed bound times the duration, with a safety factor."""
    return REACH_SAFETY * speed_bounds(scene) * run_duration_s(scene, settings)


def _id_ranges(ids) -> str:
    """Atom ids (sorted, 1-based) as LAMMPS group ranges: '1:20 41 43:45'."""
    out, start, prev = [], None, None
    for i in ids:
        i = int(i)
        if start is not None and i == prev + 1:
            prev = i
            continue
        if start is not None:
            out.append(f"{start}:{prev}" if prev > start else f"{start}")
        start = prev = i
    out.append(f"{start}:{prev}" if prev > start else f"{start}")
    return " ".join(out)


def _wall_fixes(scene: Scene, settings: RunSettings, prune: bool) -> tuple[list[WallFix], list[dict]]:
    """The wall fixes and the groups they act on.

    One fix per wall and bead material. With ``prune``, a fix acts only on the
    beads that can reach its wall during the run (their gap to the wall is
    within :func:`bead_reach`), and a wall no bead can reach gets no fix at
    all: its force on every bead is then zero, which the series fills in.
    Without ``prune`` every wall acts on all beads of its material.

    LAMMPS's wall/gran hertz/material uses the fix's E and nu for both the
    wall and the bead (E* = E / (2 (1 - nu^2))). To obtain eq. 3's E* of the
    bead material against the wall material, the fix gets
    E = 2 (1 - nu_w^2) E*(bead, wall) with nu = nu_w; when bead and wall are
    of one material that is exactly the material's own E.
    """
    b = bead_arrays(scene)
    mats = {m.name: m for m in scene.materials}
    bead_material = np.array([bead.material for bead in scene.beads])
    reach = bead_reach(scene, settings)
    fixes, groups = [], []
    materials = list(dict.fromkeys(bead.material for bead in scene.beads))
    for wall in scene.wall_objects:
        wm = mats[wall.material]
        axis = 0 if wall.axis == "x" else 1
        gap = np.abs(b["position"][:, axis] - wall.position_m) - b["radius"]
        near = gap <= reach if prune else np.ones(len(scene.beads), dtype=bool)
        for mat_name in materials:
            members = near & (bead_material == mat_name)
            if not members.any():
                continue
            bm = mats[mat_name]
            e_star = effective_modulus(bm.youngs_modulus_pa, bm.poisson_ratio, wm.youngs_modulus_pa, wm.poisson_ratio)
            e_fix = wm.youngs_modulus_pa if bm == wm else 2.0 * (1.0 - wm.poisson_ratio**2) * e_star
            single = len(materials) == 1
            fix_id = f"wall_{wall.name}" if single else f"wall_{wall.name}_{mat_name}"
            if members.all():
                group = "all"
            else:
                group = f"near_{fix_id[len('wall_'):]}"
                groups.append({"name": group, "ids": _id_ranges(np.flatnonzero(members) + 1),
                               "count": int(members.sum()), "wall": wall.name, "material": mat_name})
            lo_hi = f"{_num(wall.position_m)} NULL" if wall.side == "lo" else f"NULL {_num(wall.position_m)}"
            fixes.append(WallFix(
                id=fix_id, name=wall.name, group=group,
                plane=f"{wall.axis}plane {lo_hi}", axis=wall.axis,
                E=_num(e_fix), nu=_num(wm.poisson_ratio), e_star=_num(e_star)))
    return fixes, groups


def _neighbour_check_every(scene: Scene, settings: RunSettings, skin: float) -> int:
    """Steps between neighbour-list checks: a bead moves less than a quarter skin in that many steps.

    LAMMPS rebuilds the list when a bead has moved more than half the skin;
    checking less often only saves the check, never misses a contact, as long
    as no bead covers half the skin between two checks.
    """
    v_max = speed_bounds(scene).max()
    dt_s = settings.dt_tau * units.seconds_per_tau(scene.zeta)
    return int(max(1, min(1000, math.floor(0.25 * skin / (v_max * dt_s)))))


@functools.lru_cache(maxsize=None)
def _template(name: str):
    """A compiled template, compiled once per process: a sweep renders hundreds of decks."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(template_dir()), undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True,
                             autoescape=False)
    return env.get_template(name)


#: The cost, in bead-steps, of a pair that touches at t = 0 against one that does not. From the even
#: split of validation/mpi_balance.md: Pair max - min = 3.16 - 1.97 s for 12,363 more touching pairs
#: over 2,000 steps is 48 ns a pair-step, against 125 ns a bead-step serial (9.97 s / 40,001 / 2,000).
TOUCHING_PAIR_COST = 0.4
#: MPI decks of at least this many beads balance the ranks' work (:func:`bead_costs`). Below it two
#: ranks barely pay (0.6x-1.4x on 59 to 2,999 beads, validation/scaling.md) and moving the cut by a
#: few beads saves nothing measurable, so small decks keep LAMMPS's even split.
BALANCE_MIN_BEADS = 1000


def touching_pairs(scene: Scene) -> np.ndarray:
    """Which network pairs (bool, in network order) LAMMPS takes as touching at t = 0.

    The beads of a scene touch with zero overlap, so whether LAMMPS evaluates a pair's force (its test:
    dx^2 + dy^2 + dz^2 < (r_i + r_j)^2 in doubles, with dz = 0 and r = diameter / 2) is a matter of
    rounding, which differs along the box: on 40,001 beads 13,347 pairs touch in the left half and 25,710
    in the right (validation/mpi_balance.md). The test is repeated here on the data file's doubles.
    """
    b = bead_arrays(scene)
    net = build_network(scene)
    x, y, r = b["position"][:, 0], b["position"][:, 1], 0.5 * (2.0 * b["radius"])
    i, j = net.pair_i, net.pair_j
    dx, dy = x[i] - x[j], y[i] - y[j]
    radsum = r[i] + r[j]
    return (dx * dx + dy * dy + 0.0) < radsum * radsum


def bead_costs(scene: Scene) -> np.ndarray:
    """Work per bead of a LAMMPS step, in bead-steps: 1 plus TOUCHING_PAIR_COST / 2 for each network pair
    of the bead that LAMMPS takes as touching at t = 0 (:func:`touching_pairs`)."""
    net = build_network(scene)
    half = 0.5 * TOUCHING_PAIR_COST * touching_pairs(scene)
    costs = np.ones(len(scene.beads))
    np.add.at(costs, net.pair_i, half)
    np.add.at(costs, net.pair_j, half)
    return costs


def render_deck(scene: Scene, settings: RunSettings | None = None, *, prune: bool = True,
                binary_dump: bool = False, n_ranks: int = 1) -> Deck:
    """Render the deck of ``scene`` under ``settings`` (default :class:`RunSettings`).

    The deck holds only what the scene and the series need: with ``prune``
    (the default), wall fixes only for the beads that can reach a wall during
    the run (see :func:`_wall_fixes`), and no ``fix enforce2d`` (nothing
    ever moves a bead out of the plane: frictionless contacts and in-plane
    walls have no z force and no torque); ``prune=False`` gives every wall on
    every bead and ``fix enforce2d``, the same trajectory at a higher cost. ``binary_dump`` writes
    the dump as LAMMPS binary (:data:`BINARY_DUMP_FILE`) instead of text: the
    same doubles, cheaper to write and to read, but not for human eyes.
    For ``n_ranks`` > 1 and at least BALANCE_MIN_BEADS beads the deck balances
    the MPI ranks' work before the run (:func:`bead_costs`); the trajectory is
    the same (to the rounding of a different summation order).
    """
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
    # gran/hertz/history has one stiffness for all pairs, so it serves scenes of one bead material:
    # F = Kn delta sqrt(delta R*) with Kn = 4/3 E* is eq. 2, and it is about twice as fast as granular.
    hertz_kn = None
    if len(types) == 1:
        m = mats[types[0]["material"]]
        e_star = effective_modulus(m.youngs_modulus_pa, m.poisson_ratio, m.youngs_modulus_pa, m.poisson_ratio)
        hertz_kn = {"kn": _num(4.0 / 3.0 * e_star), "e_star": _num(e_star), "material": m.name}
    walls, groups = _wall_fixes(scene, settings, prune)
    sqrt_zeta = math.sqrt(scene.zeta)
    dt_s = settings.dt_tau / sqrt_zeta
    # Only what the series reads: the positions are x0 + u, so x y z are not dumped.
    columns = ("id", "vx", "vy", "c_u[1]", "c_u[2]") + tuple(w.force_column for w in walls)
    skin = 0.1 * b["radius"].min()
    exc = scene.excitation
    context = {
        "scene_name": scene.name,
        "atoms": atoms,
        "n_types": len(material_types),
        "types": types,
        "hertz_kn": hertz_kn,
        "groups": groups,
        "walls": walls,
        "n_scene_walls": len(scene.wall_objects),
        "enforce2d": not prune,
        "costs": [_num(c) for c in bead_costs(scene)] if n_ranks > 1 and len(scene.beads) >= BALANCE_MIN_BEADS
        else None,
        "box": box_bounds(scene, settings),
        "data_file": DATA_FILE,
        "dump_file": BINARY_DUMP_FILE if binary_dump else DUMP_FILE,
        "binary_dump": binary_dump,
        "dump_columns": columns,
        "skin": _num(skin),
        "neigh_every": _neighbour_check_every(scene, settings, skin),
        "sqrt_zeta": _num(sqrt_zeta),
        "dt_tau": _num(settings.dt_tau),
        "dt_s": _num(dt_s),
        "tau_end": _num(settings.n_steps * settings.dt_tau),
        "n_steps": settings.n_steps,
        "frame_stride": settings.frame_stride,
        "thermo_every": max(1, settings.n_steps // 10),
        "guard": {"e0": _num(0.5 * b["mass"][scene.excited_bead] * scene.v0_m_s ** 2),
                  "limit": _num(1.0 + KE_GUARD_RTOL), "every": check_every(scene, settings.dt_tau, settings.n_steps)},
        "excitation": {"chain": exc.chain, "index": exc.index, "atom_id": scene.excited_bead + 1,
                       "v0": _num(scene.v0_m_s), "v0_bar": _num(scene.v0_bar)},
    }
    files = {INPUT_FILE: _template("in.granlmp.j2").render(context),
             DATA_FILE: _template("data.granlmp.j2").render(context)}
    return Deck(files=files, n_steps=settings.n_steps, frame_stride=settings.frame_stride, dt_s=dt_s,
                dump_columns=columns, wall_fixes=tuple(walls),
                dump_file=BINARY_DUMP_FILE if binary_dump else DUMP_FILE)

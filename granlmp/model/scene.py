"""Scenes: what is simulated, independent of how (LAMMPS or the reference solver).

A :class:`Scene` is a frozen, validated recipe: materials, bead kinds, a :class:`~granlmp.model.layouts.Layout`
(where the beads sit and what each one is), walls and the excitation. ``scene.beads`` and
``scene.wall_objects`` give the concrete arrangement (positions in m) the layout builds. TOML files hold
the recipe (:meth:`Scene.to_toml`, :meth:`Scene.from_toml`), so that a sweep can vary a radius, a segment
count or V0_bar and get a consistent arrangement.

This module describes. It checks what the recipe alone decides; whether the beads it places overlap is
found where the geometry is examined bead by bead, when the scene is prepared
(:func:`granlmp.physics.prepare`).
"""

from __future__ import annotations

import functools
import math
import tomllib
import warnings
from dataclasses import dataclass, replace
from typing import Any, Mapping

from ..errors import SceneError
from . import units
from . import validate as v
from .dissipation import check_materials, damping_from_list
from .friction import friction_from_list
from .impact import Excitation
from .loading import Precompression, check_walls
from .drives import Drive, WallDrive, drives_from_list
from .sensors import sensors_from_list
from .layouts import WALL_NAMES, Bead, Layout, Wall, layout_from_dict
from .materials import BeadKind, Material

#: Largest scene granlmp builds (beads in memory, one LAMMPS data line each).
MAX_BEADS = 10_000_000
#: Impacts at or above this V0_bar are refused, above WARN_V0_BAR warned about: the largest overlap
#: goes as V0_bar^(4/5) (2e-2 R1 at 1e-2, validation/STABILITY.md), about R1 / 3 at 0.3.
MAX_V0_BAR = 0.3
WARN_V0_BAR = 0.03


@dataclass(frozen=True)
class Scene:
    """A complete, validated description of a bead arrangement and its impact.

    Parameters
    ----------
    name : str
    materials : tuple of Material
    kinds : tuple of BeadKind
    layout : Layout
        Where the beads sit (e.g. :class:`~granlmp.model.layouts.ChannelLayout`, the paper's channel).
    excitation : Excitation
    walls : tuple of str
        Which of 'left', 'right', 'bottom', 'top' are present.
    wall_material : str or None
        Material of the walls; default the reference kind's material.
    damping : tuple of Damping
        Normal damping of the contacts of pairs of materials (:mod:`granlmp.model.dissipation`); default
        none: elastic contacts, as in the paper.
    precompression : Precompression or None
        A static force on the chains' first beads, held during the run (:mod:`granlmp.model.loading`).
    friction : tuple of Friction
        Tangential friction (and rolling resistance) of the contacts of pairs of materials
        (:mod:`granlmp.model.friction`); default none: frictionless contacts, as in the paper.
    sensors : tuple of Sensor
        Beads whose force is read as an embedded sensor reads it (:mod:`granlmp.model.sensors`); they change
        nothing of the run, only what its series reports.
    drives : tuple of Drive and WallDrive
        Beads pushed by a force in time and walls moved by a displacement in time (:mod:`granlmp.model.drives`):
        harmonic, tone burst, chirp, half-sine or a table, and for a wall a constant speed (a ramp). A driven scene's impact may set nothing moving (``[excitation] at_rest = true``): its V0
        is then only the velocity scale of the run (its tolerance, its figures).
    """

    name: str
    materials: tuple[Material, ...]
    kinds: tuple[BeadKind, ...]
    layout: Layout
    excitation: Excitation
    walls: tuple[str, ...] = ("bottom", "top", "right")
    wall_material: str | None = None
    damping: tuple = ()
    precompression: Precompression | None = None
    sensors: tuple = ()
    drives: tuple = ()
    friction: tuple = ()

    def __post_init__(self):
        v.name("scene name", self.name, dots=True)
        for attr in ("materials", "kinds", "walls"):
            object.__setattr__(self, attr, tuple(getattr(self, attr)))
        if not isinstance(self.layout, Layout):
            raise SceneError(f"layout must be a Layout (e.g. ChannelLayout), got {self.layout!r}")
        if not self.materials:
            raise SceneError("a scene needs at least one material")
        for w in self.walls:
            if not isinstance(w, str):
                raise SceneError(f"wall names must be strings, got {w!r}")
        v.unique("material", [m.name for m in self.materials])
        v.unique("kind", [k.name for k in self.kinds])
        v.unique("wall", list(self.walls))
        for w in self.walls:
            if w not in WALL_NAMES:
                raise SceneError(f"wall {w!r} is not a valid wall. Please choose from {', '.join(WALL_NAMES)}")
        for k in self.kinds:
            self.material(k.material)  # raises if unknown
        object.__setattr__(self, "damping", damping_from_list(self.damping))
        check_materials(self.damping, {m.name: m for m in self.materials})
        object.__setattr__(self, "friction", friction_from_list(self.friction))
        check_materials(self.friction, {m.name: m for m in self.materials}, "friction")
        if isinstance(self.precompression, Mapping):
            object.__setattr__(self, "precompression", Precompression.from_dict(self.precompression))
        if self.precompression is not None and not isinstance(self.precompression, Precompression):
            raise SceneError(f"precompression must be a Precompression, got {self.precompression!r}")
        check_walls(self.precompression, self.walls)
        # the size first: the checks after it may walk the layout's chains
        n_beads = self.layout.bead_count()
        if n_beads > MAX_BEADS:
            raise SceneError(f"the scene would hold about {n_beads:.3g} beads; granlmp builds at most {MAX_BEADS}")
        self.layout.validate(self)
        # Finite inputs can still make infinite or zero scales (e.g. radius 1e308).
        for what, value in (("zeta", lambda: self.zeta), ("V0 (m/s)", lambda: self.v0_m_s),
                            ("V0_bar", lambda: self.v0_bar)):
            try:
                x = value()
            except (OverflowError, ZeroDivisionError):
                x = math.nan
            if not (math.isfinite(x) and x > 0.0):
                raise SceneError(f"the scene's {what} is {x!r}: its numbers are out of any physical range "
                                 f"(E in Pa, density in kg/m^3, radii in m)")
        if self.v0_bar >= MAX_V0_BAR:
            raise SceneError(f"the impact V0_bar = {self.v0_bar:.3g} (V0 = {self.v0_m_s:.3g} m/s) is not below "
                             f"{MAX_V0_BAR:g}: overlaps would be of the order of the radius, where Hertz's "
                             f"small-strain contact law means nothing (the paper: V0_bar = 1e-4)")
        if self.v0_bar > WARN_V0_BAR:
            warnings.warn(f"the impact V0_bar = {self.v0_bar:.3g} gives overlaps above a few per cent of R1 "
                          f"(2 % at V0_bar = 1e-2), beyond the small strains Hertz's law assumes", v.UnitsWarning,
                          stacklevel=3)
        if self.wall_material is not None:
            self.material(self.wall_material)
        exc = self.excitation
        for chain, index in [(exc.chain, exc.index)] + [(s.chain, s.index) for s in exc.also]:
            if not self.layout.has_site(chain, index):
                chains = self.layout.chain_numbers()
                raise SceneError(f"excitation names chain {chain}, bead {index}, which this scene does not have "
                                 f"({len(chains)} chain(s), chain {chains[0]} of {self.layout.chain_length(chains[0])} "
                                 f"beads)")
        if exc.striker is not None:
            self.kind(exc.striker.kind)
        # whether each sensor's bead and its neighbours exist and touch is known once the beads are placed
        # (granlmp/physics/prepared.py): coupling beads and a striker's are sites too
        object.__setattr__(self, "sensors", sensors_from_list(self.sensors))
        object.__setattr__(self, "drives", drives_from_list(self.drives))
        for d in self.wall_drives:
            if d.wall not in self.walls:
                raise SceneError(f"drive {d.name!r} moves the {d.wall!r} wall, which this scene does not have (its "
                                 f"walls: {', '.join(self.walls) or 'none'})")
        for d in self.bead_drives:
            if not self.layout.has_site(d.chain, d.index):
                raise SceneError(f"drive {d.name!r} names chain {d.chain}, bead {d.index}, which this scene does "
                                 f"not have")
        if exc.at_rest and not self.drives:
            raise SceneError("[excitation] at_rest sets nothing moving, and the scene has no drive: nothing would "
                             "move; give a [[drives]] entry or leave at_rest out")

    @property
    def bead_drives(self) -> tuple[Drive, ...]:
        """The drives that push beads (a force in time), in the order of ``drives``."""
        return tuple(d for d in self.drives if isinstance(d, Drive))

    @property
    def wall_drives(self) -> tuple[WallDrive, ...]:
        """The drives that move walls (a displacement in time), in the order of ``drives``."""
        return tuple(d for d in self.drives if isinstance(d, WallDrive))

    # ----- look-ups
    def material(self, name: str) -> Material:
        for m in self.materials:
            if m.name == name:
                return m
        raise SceneError(f"unknown material {name!r}. Please choose one of: {', '.join(m.name for m in self.materials)}")

    def kind(self, name: str) -> BeadKind:
        for k in self.kinds:
            if k.name == name:
                return k
        raise SceneError(f"unknown bead kind {name!r}. Please choose one of: {', '.join(k.name for k in self.kinds)}")

    # ----- scales
    @property
    def reference_kind(self) -> str:
        """The kind whose radius R1 and material set the geometry and the paper's units (the heavy bead)."""
        return self.layout.reference_kind

    @property
    def r1_m(self) -> float:
        """Reference radius R1 (m): the length unit of the paper's variables."""
        return self.kind(self.reference_kind).radius_m

    @property
    def zeta(self) -> float:
        """The paper's zeta (1/s^2) from the reference kind's material and R1."""
        m = self.material(self.kind(self.reference_kind).material)
        return units.zeta(m.youngs_modulus_pa, m.density_kg_m3, m.poisson_ratio, self.r1_m)

    @property
    def v0_m_s(self) -> float:
        """Impact velocity V0 in m/s."""
        e = self.excitation
        if e.v0_m_s is not None:
            return e.v0_m_s
        return units.v0_from_v0_bar(e.v0_bar, self.zeta, self.r1_m)

    @property
    def v0_bar(self) -> float:
        """Impact velocity as the paper's dimensionless V0_bar."""
        e = self.excitation
        if e.v0_bar is not None:
            return e.v0_bar
        return units.v0_bar_from_v0(e.v0_m_s, self.zeta, self.r1_m)

    # ----- the arrangement the recipe builds
    @functools.cached_property
    def beads(self) -> tuple[Bead, ...]:
        """All beads in the layout's order, then the striker's (if any); positions at t = 0."""
        placed = self.layout.beads(self)
        exc = self.excitation
        if exc.striker is None:
            return placed
        target = next(b for b in placed if (b.chain, b.index) == (exc.chain, exc.index))
        return placed + exc.striker_beads(self, target, chain=max(b.chain for b in placed) + 1)

    @property
    def striker_chain(self) -> int | None:
        """The /beads/chain number of the striker's beads, or None without a striker."""
        if self.excitation.striker is None:
            return None
        return self.beads[-1].chain

    @functools.cached_property
    def wall_objects(self) -> tuple[Wall, ...]:
        """The walls as planes, in the order of ``walls``."""
        material = self.wall_material or self.kind(self.reference_kind).material
        return tuple(self.layout.wall(name, self, material) for name in self.walls)

    @property
    def excited_bead(self) -> int:
        """0-based position in ``beads`` of the bead moving at V0 at t = 0: the struck bead, or the
        striker's bead next to it."""
        if self.excitation.striker is not None:
            return self.bead_position(self.striker_chain, 1)
        return self.bead_position(self.excitation.chain, self.excitation.index)

    @property
    def loaded_beads(self) -> tuple[int, ...]:
        """0-based positions in ``beads`` of the beads the precompression pushes (the layout's: the first of
        every chain in a channel); () without one."""
        if self.precompression is None:
            return ()
        return tuple(self.bead_position(c, i) for c, i in self.layout.loaded_sites())

    def bead_position(self, chain: int, index: int) -> int:
        """0-based position in ``beads`` of bead ``index`` (1-based) of ``chain``."""
        positions = self._positions
        try:
            return positions[(chain, index)]
        except KeyError:
            raise SceneError(f"this scene has no bead {index} in chain {chain}") from None

    @property
    def sites(self) -> dict[tuple[int, int], int]:
        """(chain, 1-based index) -> 0-based position in ``beads``, of every bead (read it, do not change it)."""
        return self._positions

    @functools.cached_property
    def _positions(self) -> dict[tuple[int, int], int]:
        return {(b.chain, b.index): n for n, b in enumerate(self.beads)}

    def with_changes(self, **changes) -> "Scene":
        """A new validated scene with some fields replaced (the original is unchanged)."""
        return replace(self, **changes)

    # ----- TOML
    def to_dict(self) -> dict:
        """Plain-data form, as written to TOML."""
        walls: dict[str, Any] = {"names": list(self.walls)}
        if self.wall_material is not None:
            walls["material"] = self.wall_material
        return {
            "name": self.name,
            "layout": self.layout.to_dict(),
            "walls": walls,
            "excitation": self.excitation.to_dict(),
            "materials": {m.name: {"youngs_modulus_pa": m.youngs_modulus_pa,
                                   "poisson_ratio": m.poisson_ratio,
                                   "density_kg_m3": m.density_kg_m3} for m in self.materials},
            "kinds": {k.name: {"radius_m": k.radius_m, "material": k.material} for k in self.kinds},
            **({"damping": [d.to_dict() for d in self.damping]} if self.damping else {}),
            **({"precompression": self.precompression.to_dict()} if self.precompression else {}),
            **({"sensors": [s.to_dict() for s in self.sensors]} if self.sensors else {}),
            **({"drives": [d.to_dict() for d in self.drives]} if self.drives else {}),
            **({"friction": [f.to_dict() for f in self.friction]} if self.friction else {}),
        }

    def to_toml(self, settings=None) -> str:
        """TOML text of the scene (and, if given, a [run] table of RunSettings); round-trips exactly."""
        import tomli_w

        data = self.to_dict()
        if settings is not None:
            data["run"] = settings.to_dict()
        return TOML_HEADER + tomli_w.dumps(data)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Scene":
        """Build a scene from plain data (parsed TOML); unknown or missing keys are errors."""
        v.keys("scene file", data, required={"name", "layout", "excitation", "materials", "kinds"},
               optional={"walls", "run", "damping", "precompression", "sensors", "drives", "friction"})
        layout = layout_from_dict(data["layout"])
        walls = v.table("walls", data.get("walls", {}))
        v.keys("[walls]", walls, required=set(), optional={"names", "material"})
        exc = v.table("excitation", data["excitation"])
        materials = []
        for name, m in v.table("materials", data["materials"]).items():
            m = v.table(f"materials.{name}", m)
            v.keys(f"[materials.{name}]", m, required={"youngs_modulus_pa", "poisson_ratio", "density_kg_m3"})
            materials.append(Material(name, m["youngs_modulus_pa"], m["poisson_ratio"], m["density_kg_m3"]))
        kinds = []
        for name, k in v.table("kinds", data["kinds"]).items():
            k = v.table(f"kinds.{name}", k)
            v.keys(f"[kinds.{name}]", k, required={"radius_m", "material"})
            kinds.append(BeadKind(name, k["radius_m"], k["material"]))
        wall_names = walls.get("names", list(cls.walls))
        if not isinstance(wall_names, list):
            raise SceneError(f"[walls] names must be a list, got {wall_names!r}")
        return cls(name=data["name"], materials=tuple(materials), kinds=tuple(kinds), layout=layout,
                   excitation=Excitation.from_dict(exc), walls=tuple(wall_names), wall_material=walls.get("material"),
                   damping=damping_from_list(data.get("damping", [])),
                   precompression=Precompression.from_dict(data["precompression"]) if "precompression" in data
                   else None, sensors=sensors_from_list(data.get("sensors", [])),
                   drives=drives_from_list(data.get("drives", [])), friction=friction_from_list(data.get("friction", [])))

    @classmethod
    def from_toml(cls, text: str, source: str = "scene") -> "Scene":
        """Parse TOML text (the [run] table, if any, is ignored here: see :func:`granlmp.model.load`)."""
        return cls.from_dict(parse_toml(text, source))


TOML_HEADER = ("# granlmp scene. SI units: lengths in m, E in Pa, density in kg/m^3,\n"
               "# v0_m_s in m/s; v0_bar is the paper's V0 / (sqrt(zeta) R1); [run] times in tau.\n")


def parse_toml(text: str, source: str, error=SceneError) -> dict:
    """Parsed TOML; ``error`` (a GranlmpError type) naming ``source`` if it is not TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: not valid TOML: {exc}") from None


def read_toml_file(path, what: str = "scene file", error=SceneError) -> dict:
    """A TOML file parsed, or one line of ``error`` saying why not (missing, unreadable, not TOML)."""
    from pathlib import Path

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{what} {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read {what} {str(path)!r}: {exc}") from None
    return parse_toml(text, str(path), error)

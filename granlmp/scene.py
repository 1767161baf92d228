"""Scenes: what is simulated, independent of how (LAMMPS or the reference solver).

A :class:`Scene` is a frozen, validated recipe: materials, bead kinds, a layout
(one or two chains made of segments, coupling beads in coupled segments),
walls and the excitation. ``scene.beads`` and ``scene.walls`` give the
concrete arrangement (positions in m) that the recipe builds. TOML files hold
the recipe, so that a sweep can vary a radius, a segment count or V0_bar
and get a consistent arrangement.

Geometry (SPEC sec. 2): the reference kind (the heavy bead, radius R1) sets the
channel. Chain 1 (excited) runs along y = R1, chain 2 (absorbing) along
y = 3 R1; beads of a chain touch along x from x = 0. A coupling bead sits at
(x midway between beads k, k+1, y = 2 R1) for each pair of consecutive beads
inside a coupled segment. Walls: bottom y = 0, top y = 2 R1 * chains, left
x = 0, right x = the chain length.

This module must not know about LAMMPS or the solver; it only describes.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Iterable, Mapping

from .errors import SceneError, SettingsError
from . import units

WALL_NAMES = ("left", "right", "bottom", "top")
#: Largest scene granlmp builds (beads in memory, one LAMMPS data line each).
MAX_BEADS = 10_000_000
#: LAMMPS runs at most 2^31 - 1 steps in one run command.
MAX_STEPS = 2**31 - 1
#: Impacts at or above this V0_bar are refused, above WARN_V0_BAR warned about: the largest overlap
#: goes as V0_bar^(4/5) (2e-2 R1 at 1e-2, validation/STABILITY.md), about R1 / 3 at 0.3.
MAX_V0_BAR = 0.3
WARN_V0_BAR = 0.03
#: Smallest timestep accepted, in tau: far below any useful step (a contact lasts ~10 tau), and far
#: above where dt in seconds would lose precision or underflow.
MIN_DT_TAU = 1e-9
CHAIN_EXCITED, CHAIN_ABSORBING, CHAIN_COUPLING = 1, 2, 3


# --------------------------------------------------------------------------- validators
# Each checks one value and returns it, naming the field and what would be valid.

def _finite(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"{where} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(f"{where} must be finite, got {value!r}")
    return value


def _positive(where: str, value: Any) -> float:
    value = _finite(where, value)
    if value <= 0.0:
        raise SceneError(f"{where} must be > 0, got {value!r}")
    return value


def _positive_int(where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(f"{where} must be a whole number, got {value!r}")
    if value < 1:
        raise SceneError(f"{where} must be >= 1, got {value!r}")
    return value


def _name(where: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise SceneError(f"{where} must be a non-empty string, got {value!r}")
    if not all(c.isalnum() or c in "-_" for c in value):
        raise SceneError(f"{where} may hold only letters, digits, '-' and '_', got {value!r}")
    return value


# --------------------------------------------------------------------------- recipe objects

class UnitsWarning(UserWarning):
    """A value is valid but of a magnitude that suggests the wrong unit."""


#: Ranges outside which a value is accepted with a warning that its unit is probably wrong (SI expected).
#: E below 1 GPa is a soft polymer or rubber, not a metal or glass; diamond is 1.1e12 Pa.
#: Density: aerogels ~1e2, osmium 2.3e4 kg/m^3.
PLAUSIBLE_E_PA = (1e9, 2e12)
#: Hard limits: outside them no material exists, and products of the scales would overflow.
POSSIBLE_E_PA = (1.0, 1e15)
POSSIBLE_DENSITY_KG_M3 = (1e-3, 1e6)
POSSIBLE_RADIUS_M = (1e-9, 1e3)
PLAUSIBLE_DENSITY_KG_M3 = (100.0, 3e4)
PLAUSIBLE_RADIUS_M = (1e-6, 1.0)


def _within(where: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    if not bounds[0] <= value <= bounds[1]:
        raise SceneError(f"{where} = {value:.4g} {unit} is outside what any bead can be "
                         f"({bounds[0]:g} to {bounds[1]:g} {unit})")


def _magnitude_warnings(where: str, e_pa: float, density: float) -> None:
    import warnings

    if e_pa < PLAUSIBLE_E_PA[0]:
        warnings.warn(f"{where}: youngs_modulus_pa = {e_pa:.4g} Pa is the stiffness of a rubber or soft polymer; "
                      f"if it was read in MPa (the paper prints '193 MPa' for steel, a typo for 193 GPa = 193e9 Pa), "
                      f"give it in Pa", UnitsWarning, stacklevel=4)
    elif e_pa > PLAUSIBLE_E_PA[1]:
        warnings.warn(f"{where}: youngs_modulus_pa = {e_pa:.4g} Pa is stiffer than diamond; E is in Pa",
                      UnitsWarning, stacklevel=4)
    if not PLAUSIBLE_DENSITY_KG_M3[0] <= density <= PLAUSIBLE_DENSITY_KG_M3[1]:
        warnings.warn(f"{where}: density_kg_m3 = {density:.4g} is outside {PLAUSIBLE_DENSITY_KG_M3[0]:g}-"
                      f"{PLAUSIBLE_DENSITY_KG_M3[1]:g} kg/m^3 (steel: 7930); was it given in g/cm^3?",
                      UnitsWarning, stacklevel=4)


@dataclass(frozen=True)
class Material:
    """An isotropic elastic material.

    Parameters
    ----------
    name : str
    youngs_modulus_pa : float
        Young's modulus E, in Pa (steel: 193e9; the paper's "193 MPa" is a typo).
    poisson_ratio : float
        nu, in (-1, 0.5).
    density_kg_m3 : float
        rho, in kg/m^3.
    """

    name: str
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float

    def __post_init__(self):
        where = f"material {self.name!r}"
        _name("material name", self.name)
        object.__setattr__(self, "youngs_modulus_pa",
                           _positive(f"{where}: youngs_modulus_pa", self.youngs_modulus_pa))
        nu = _finite(f"{where}: poisson_ratio", self.poisson_ratio)
        if not -1.0 < nu < 0.5:
            raise SceneError(f"{where}: poisson_ratio must lie in (-1, 0.5), got {nu!r}")
        object.__setattr__(self, "poisson_ratio", nu)
        object.__setattr__(self, "density_kg_m3",
                           _positive(f"{where}: density_kg_m3", self.density_kg_m3))
        _within(f"{where}: youngs_modulus_pa", self.youngs_modulus_pa, POSSIBLE_E_PA, "Pa")
        _within(f"{where}: density_kg_m3", self.density_kg_m3, POSSIBLE_DENSITY_KG_M3, "kg/m^3")
        _magnitude_warnings(where, self.youngs_modulus_pa, self.density_kg_m3)


@dataclass(frozen=True)
class BeadKind:
    """A kind of bead: its radius (m) and material name."""

    name: str
    radius_m: float
    material: str

    def __post_init__(self):
        _name("kind name", self.name)
        object.__setattr__(self, "radius_m", _positive(f"kind {self.name!r}: radius_m", self.radius_m))
        _within(f"kind {self.name!r}: radius_m", self.radius_m, POSSIBLE_RADIUS_M, "m")
        if not PLAUSIBLE_RADIUS_M[0] <= self.radius_m <= PLAUSIBLE_RADIUS_M[1]:
            import warnings
            warnings.warn(f"kind {self.name!r}: radius_m = {self.radius_m:.4g} m is outside "
                          f"{PLAUSIBLE_RADIUS_M[0]:g}-{PLAUSIBLE_RADIUS_M[1]:g} m (the paper's heavy bead: 0.0125); "
                          f"was it given in mm?", UnitsWarning, stacklevel=3)
        _name(f"kind {self.name!r}: material", self.material)


@dataclass(frozen=True)
class Segment:
    """``count`` consecutive beads of ``kind`` along each chain; ``coupled``
    puts a coupling bead in each gap between consecutive beads of the segment."""

    kind: str
    count: int
    coupled: bool = False

    def __post_init__(self):
        _name("segment kind", self.kind)
        _positive_int(f"segment of {self.kind!r}: count", self.count)
        if not isinstance(self.coupled, bool):
            raise SceneError(f"segment of {self.kind!r}: coupled must be true or false, got {self.coupled!r}")


@dataclass(frozen=True)
class Excitation:
    """Initial velocity along +x given to one bead; all else starts at rest.

    Give exactly one of ``v0_m_s`` (m/s) and ``v0_bar`` (the paper's
    dimensionless V0_bar = V0 / (sqrt(zeta) R1)).
    """

    chain: int = CHAIN_EXCITED
    index: int = 1
    v0_m_s: float | None = None
    v0_bar: float | None = None

    def __post_init__(self):
        _positive_int("excitation: chain", self.chain)
        _positive_int("excitation: index", self.index)
        if (self.v0_m_s is None) == (self.v0_bar is None):
            raise SceneError("excitation: give exactly one of v0_m_s (m/s) and v0_bar (dimensionless)")
        if self.v0_m_s is not None:
            object.__setattr__(self, "v0_m_s", _positive("excitation: v0_m_s", self.v0_m_s))
        else:
            object.__setattr__(self, "v0_bar", _positive("excitation: v0_bar", self.v0_bar))


@dataclass(frozen=True)
class Bead:
    """One bead of the arrangement, positions at t = 0 in m.

    ``chain`` is 1 (excited), 2 (absorbing) or 3 (coupling); ``index`` is its
    1-based position along that chain.
    """

    chain: int
    index: int
    kind: str
    material: str
    radius_m: float
    x_m: float
    y_m: float


@dataclass(frozen=True)
class Wall:
    """A rigid plane. ``axis`` 'x' or 'y' is its normal; ``position_m`` its
    coordinate; ``side`` 'lo' if the beads lie on its + side (it bounds them
    from below), 'hi' if they lie on its - side."""

    name: str
    axis: str
    position_m: float
    side: str
    material: str

    @property
    def inward_normal(self) -> tuple[float, float]:
        """Unit vector from the wall into the beads' half-plane."""
        sign = 1.0 if self.side == "lo" else -1.0
        return (sign, 0.0) if self.axis == "x" else (0.0, sign)


@dataclass(frozen=True)
class RunSettings:
    """How long and how finely to integrate, in the paper's tau.

    Parameters
    ----------
    dt_tau : float
        Timestep in tau (default 0.01).
    tau_end : float
        Simulated duration in tau (default 400).
    frame_every_tau : float
        Interval between stored frames in tau (default 0.5); rounded to a
        whole number of steps, and to at most the whole run.

    The run is rounded up to a whole number of frames, so that its last
    step is always stored: ``n_steps`` is a multiple of ``frame_stride``.
    """

    dt_tau: float = 0.01
    tau_end: float = 400.0
    frame_every_tau: float = 0.5

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SettingsError(f"run setting {f.name} must be a finite number, got {value!r}")
            if value <= 0:
                raise SettingsError(f"run setting {f.name} must be > 0, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.dt_tau < MIN_DT_TAU:
            raise SettingsError(f"run setting dt_tau must be at least {MIN_DT_TAU:g} tau, got {self.dt_tau!r}")
        if self.tau_end < self.dt_tau:
            raise SettingsError(f"run setting tau_end ({self.tau_end!r}) must be at least one timestep "
                                f"dt_tau ({self.dt_tau!r})")
        if self.tau_end / self.dt_tau > MAX_STEPS:
            raise SettingsError(f"run setting tau_end / dt_tau = {self.tau_end / self.dt_tau:.3g} steps is more "
                                f"than LAMMPS runs at once ({MAX_STEPS}); use a larger dt_tau or a smaller tau_end")

    @property
    def frame_stride(self) -> int:
        """Steps between stored frames: frame_every_tau / dt_tau rounded, at least 1, at most the run."""
        steps = max(1, round(self.tau_end / self.dt_tau))
        # min before round: a frame interval of 1e308 tau overflows the division, and means "one frame"
        return min(steps, max(1, round(min(self.frame_every_tau / self.dt_tau, steps))))

    @property
    def n_steps(self) -> int:
        """Number of timesteps: tau_end / dt_tau rounded, then up to a whole number of frames."""
        steps = max(1, round(self.tau_end / self.dt_tau))
        return -(-steps // self.frame_stride) * self.frame_stride


# --------------------------------------------------------------------------- the scene

@dataclass(frozen=True)
class Scene:
    """A complete, validated description of a bead arrangement and its impact.

    Parameters
    ----------
    name : str
    materials : tuple of Material
    kinds : tuple of BeadKind
    segments : tuple of Segment
        The segments of each chain, from the struck (left) end.
    chains : int
        1 (a single chain) or 2 (excited + absorbing chain).
    walls : tuple of str
        Which of 'left', 'right', 'bottom', 'top' are present.
    excitation : Excitation
    reference_kind : str
        The kind whose radius R1 and material set the channel and the paper's
        dimensionless units (the heavy bead).
    coupling_kind : str or None
        The kind of the coupling beads (needed if any segment is coupled).
    wall_material : str or None
        Material of the walls; default the reference kind's material.
    """

    name: str
    materials: tuple[Material, ...]
    kinds: tuple[BeadKind, ...]
    segments: tuple[Segment, ...]
    excitation: Excitation
    chains: int = 2
    walls: tuple[str, ...] = ("bottom", "top", "right")
    reference_kind: str = "heavy"
    coupling_kind: str | None = None
    wall_material: str | None = None

    def __post_init__(self):
        _name("scene name", self.name)
        for attr in ("materials", "kinds", "segments", "walls"):
            object.__setattr__(self, attr, tuple(getattr(self, attr)))
        if self.chains not in (1, 2) or isinstance(self.chains, bool):
            raise SceneError(f"chains must be 1 or 2, got {self.chains!r}")
        if not self.materials:
            raise SceneError("a scene needs at least one material")
        if not self.segments:
            raise SceneError("a scene needs at least one segment")
        for w in self.walls:
            if not isinstance(w, str):
                raise SceneError(f"wall names must be strings, got {w!r}")
        _unique("material", [m.name for m in self.materials])
        _unique("kind", [k.name for k in self.kinds])
        _unique("wall", list(self.walls))
        for w in self.walls:
            if w not in WALL_NAMES:
                raise SceneError(f"wall {w!r} is not a valid wall. Please choose from {', '.join(WALL_NAMES)}")
        for k in self.kinds:
            self.material(k.material)  # raises if unknown
        ref = self.kind(self.reference_kind)
        for s in self.segments:
            kind = self.kind(s.kind)
            if kind.radius_m > ref.radius_m:
                raise SceneError(f"segment kind {s.kind!r}: radius {kind.radius_m!r} m exceeds the reference "
                                 f"radius R1 = {ref.radius_m!r} m, so it would not fit the channel")
            if s.coupled:
                if self.chains != 2:
                    raise SceneError("coupled segments need chains = 2 (coupling beads join two chains)")
                if kind.radius_m != ref.radius_m:
                    raise SceneError(f"segment of {s.kind!r} is coupled, but coupling beads sit in the square "
                                     f"gaps of beads of radius R1 = {ref.radius_m!r} m; its radius is {kind.radius_m!r} m")
                if self.coupling_kind is None:
                    raise SceneError("a segment is coupled, but coupling_kind is not set")
        if self.coupling_kind is not None:
            self.kind(self.coupling_kind)
        n_beads = self.chains * self.beads_per_chain * (2 if self.coupling_kind else 1)
        if n_beads > MAX_BEADS:
            raise SceneError(f"the scene would hold about {n_beads:.3g} beads; granlmp builds at most {MAX_BEADS}")
        # Finite inputs can still make infinite or zero scales (e.g. radius 1e308).
        for what, value in (("zeta", lambda: self.zeta), ("V0 (m/s)", lambda: self.v0_m_s),
                            ("V0_bar", lambda: self.v0_bar)):
            try:
                v = value()
            except (OverflowError, ZeroDivisionError):
                v = math.nan
            if not (math.isfinite(v) and v > 0.0):
                raise SceneError(f"the scene's {what} is {v!r}: its numbers are out of any physical range "
                                 f"(E in Pa, density in kg/m^3, radii in m)")
        if self.v0_bar >= MAX_V0_BAR:
            raise SceneError(f"the impact V0_bar = {self.v0_bar:.3g} (V0 = {self.v0_m_s:.3g} m/s) is not below "
                             f"{MAX_V0_BAR:g}: overlaps would be of the order of the radius, where Hertz's "
                             f"small-strain contact law means nothing (the paper: V0_bar = 1e-4)")
        if self.v0_bar > WARN_V0_BAR:
            import warnings
            warnings.warn(f"the impact V0_bar = {self.v0_bar:.3g} gives overlaps above a few per cent of R1 "
                          f"(2 % at V0_bar = 1e-2), beyond the small strains Hertz's law assumes", UnitsWarning,
                          stacklevel=3)
        if self.wall_material is not None:
            self.material(self.wall_material)
        if self.excitation.chain > self.chains or not any(
                b.chain == self.excitation.chain and b.index == self.excitation.index for b in self.beads):
            raise SceneError(f"excitation names chain {self.excitation.chain}, bead {self.excitation.index}, "
                             f"which this scene does not have ({self.chains} chain(s) of "
                             f"{self.beads_per_chain} beads)")
        # Overlaps and beads outside walls are found where the geometry is
        # examined bead by bead, in the contact network.
        from .contacts import build_network
        build_network(self)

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

    @property
    def beads_per_chain(self) -> int:
        return sum(s.count for s in self.segments)

    @property
    def chain_length_m(self) -> float:
        """Length of one chain along x (m): the sum of its bead diameters, as the beads are placed."""
        return self._chain_layout[1]

    @functools.cached_property
    def _chain_layout(self) -> tuple[list[tuple[BeadKind, float, int]], float]:
        """(kind, centre x, segment number) of each bead of a chain, and the chain's right end x (m).

        Positions and the right end come from one running sum, so that the last
        bead touches the right wall to the last bit, however long the chain.
        """
        beads: list[tuple[BeadKind, float, int]] = []
        x_right = 0.0
        for seg_no, s in enumerate(self.segments):
            kind = self.kind(s.kind)
            for _ in range(s.count):
                beads.append((kind, x_right + kind.radius_m, seg_no))
                x_right += 2.0 * kind.radius_m
        return beads, x_right

    # ----- the arrangement this recipe builds
    @functools.cached_property
    def beads(self) -> tuple[Bead, ...]:
        """All beads, in order: chain 1, chain 2, coupling beads; positions at t = 0."""
        r1 = self.r1_m
        chain_beads = self._chain_layout[0]
        out: list[Bead] = []
        for chain in range(1, self.chains + 1):
            y = (2 * chain - 1) * r1
            for i, (kind, x, _) in enumerate(chain_beads, start=1):
                out.append(Bead(chain, i, kind.name, kind.material, kind.radius_m, x, y))
        if self.coupling_kind is not None and self.chains == 2:
            ck = self.kind(self.coupling_kind)
            n = 0
            for (ka, xa, sa), (_, xb, sb) in zip(chain_beads, chain_beads[1:]):
                if sa == sb and self.segments[sa].coupled:
                    n += 1
                    out.append(Bead(CHAIN_COUPLING, n, ck.name, ck.material, ck.radius_m,
                                    0.5 * (xa + xb), 2.0 * r1))
        return tuple(out)

    @functools.cached_property
    def wall_objects(self) -> tuple[Wall, ...]:
        """The walls as planes, in the order of ``walls``."""
        material = self.wall_material or self.kind(self.reference_kind).material
        where = {
            "left": ("x", 0.0, "lo"),
            "right": ("x", self.chain_length_m, "hi"),
            "bottom": ("y", 0.0, "lo"),
            "top": ("y", 2.0 * self.chains * self.r1_m, "hi"),
        }
        return tuple(Wall(name, *where[name], material) for name in self.walls)

    @property
    def excited_bead(self) -> int:
        """0-based position in ``beads`` of the struck bead."""
        return self.bead_position(self.excitation.chain, self.excitation.index)

    def bead_position(self, chain: int, index: int) -> int:
        """0-based position in ``beads`` of bead ``index`` (1-based) of ``chain``."""
        for pos, b in enumerate(self.beads):
            if b.chain == chain and b.index == index:
                return pos
        raise SceneError(f"this scene has no bead {index} in chain {chain}")

    def with_changes(self, **changes) -> "Scene":
        """A new validated scene with some fields replaced (the original is unchanged)."""
        return replace(self, **changes)

    # ----- TOML
    def to_dict(self) -> dict:
        """Plain-data form, as written to TOML."""
        exc: dict[str, Any] = {"chain": self.excitation.chain, "index": self.excitation.index}
        if self.excitation.v0_m_s is not None:
            exc["v0_m_s"] = self.excitation.v0_m_s
        else:
            exc["v0_bar"] = self.excitation.v0_bar
        layout: dict[str, Any] = {"chains": self.chains, "reference_kind": self.reference_kind}
        if self.coupling_kind is not None:
            layout["coupling_kind"] = self.coupling_kind
        layout["segments"] = [{"kind": s.kind, "count": s.count, "coupled": s.coupled} for s in self.segments]
        walls: dict[str, Any] = {"names": list(self.walls)}
        if self.wall_material is not None:
            walls["material"] = self.wall_material
        return {
            "name": self.name,
            "layout": layout,
            "walls": walls,
            "excitation": exc,
            "materials": {m.name: {"youngs_modulus_pa": m.youngs_modulus_pa,
                                   "poisson_ratio": m.poisson_ratio,
                                   "density_kg_m3": m.density_kg_m3} for m in self.materials},
            "kinds": {k.name: {"radius_m": k.radius_m, "material": k.material} for k in self.kinds},
        }

    def to_toml(self, settings: RunSettings | None = None) -> str:
        """TOML text of the scene (and, if given, a [run] table); round-trips exactly."""
        import tomli_w
        data = self.to_dict()
        if settings is not None:
            data["run"] = settings_to_dict(settings)
        return _TOML_HEADER + tomli_w.dumps(data)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Scene":
        """Build a scene from plain data (parsed TOML); unknown or missing keys are errors."""
        _keys("scene file", data, required={"name", "layout", "excitation", "materials", "kinds"},
              optional={"walls", "run"})
        layout = _table("layout", data["layout"])
        _keys("[layout]", layout, required={"segments"},
              optional={"chains", "reference_kind", "coupling_kind"})
        walls = _table("walls", data.get("walls", {}))
        _keys("[walls]", walls, required=set(), optional={"names", "material"})
        exc = _table("excitation", data["excitation"])
        _keys("[excitation]", exc, required=set(), optional={"chain", "index", "v0_m_s", "v0_bar"})
        materials = []
        for name, m in _table("materials", data["materials"]).items():
            m = _table(f"materials.{name}", m)
            _keys(f"[materials.{name}]", m, required={"youngs_modulus_pa", "poisson_ratio", "density_kg_m3"})
            materials.append(Material(name, m["youngs_modulus_pa"], m["poisson_ratio"], m["density_kg_m3"]))
        kinds = []
        for name, k in _table("kinds", data["kinds"]).items():
            k = _table(f"kinds.{name}", k)
            _keys(f"[kinds.{name}]", k, required={"radius_m", "material"})
            kinds.append(BeadKind(name, k["radius_m"], k["material"]))
        segs = layout["segments"]
        if not isinstance(segs, list):
            raise SceneError(f"[layout] segments must be a list of tables, got {segs!r}")
        segments = []
        for n, s in enumerate(segs, start=1):
            s = _table(f"segment {n}", s)
            _keys(f"segment {n}", s, required={"kind", "count"}, optional={"coupled"})
            segments.append(Segment(s["kind"], s["count"], s.get("coupled", False)))
        wall_names = walls.get("names", list(cls.walls))
        if not isinstance(wall_names, list):
            raise SceneError(f"[walls] names must be a list, got {wall_names!r}")
        return cls(
            name=data["name"],
            materials=tuple(materials),
            kinds=tuple(kinds),
            segments=tuple(segments),
            excitation=Excitation(**exc),
            chains=layout.get("chains", 2),
            walls=tuple(wall_names),
            reference_kind=layout.get("reference_kind", "heavy"),
            coupling_kind=layout.get("coupling_kind"),
            wall_material=walls.get("material"),
        )

    @classmethod
    def from_toml(cls, text: str, source: str = "scene") -> "Scene":
        """Parse TOML text (the [run] table, if any, is ignored here: see :func:`load`)."""
        return cls.from_dict(_parse_toml(text, source))


_TOML_HEADER = ("# granlmp scene. SI units: lengths in m, E in Pa, density in kg/m^3,\n"
                "# v0_m_s in m/s; v0_bar is the paper's V0 / (sqrt(zeta) R1); [run] times in tau.\n")


def _unique(what: str, names: list[str]) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise SceneError(f"{what} {n!r} is defined twice")
        seen.add(n)


def _table(where: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise SceneError(f"{where} must be a table, got {value!r}")
    return value


def _keys(where: str, table: Mapping[str, Any], required: set[str], optional: Iterable[str] = ()) -> None:
    valid = set(required) | set(optional)
    unknown = sorted(set(table) - valid)
    if unknown:
        raise SceneError(f"{where}: {', '.join(map(repr, unknown))} is not a valid key. "
                         f"Please choose from: {', '.join(sorted(valid))}")
    missing = sorted(set(required) - set(table))
    if missing:
        raise SceneError(f"{where}: missing key {', '.join(map(repr, missing))}")


def _parse_toml(text: str, source: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{source}: not valid TOML: {exc}") from None


def settings_to_dict(settings: RunSettings) -> dict:
    return {f.name: getattr(settings, f.name) for f in fields(settings)}


def settings_from_dict(data: Mapping[str, Any], where: str = "[run]") -> RunSettings:
    _keys(where, _table(where, data), required=set(), optional={f.name for f in fields(RunSettings)})
    return RunSettings(**data)


# --------------------------------------------------------------------------- builders and presets

STEEL = Material("steel", youngs_modulus_pa=193e9, poisson_ratio=0.3, density_kg_m3=7930.0)
PAPER_R1_M = 0.0125
PAPER_V0_BAR = 1e-4


def coupling_radius(r1_m: float) -> float:
    """Radius (m) of a bead touching four beads of radius R1 in a square: (sqrt(2) - 1) R1."""
    return (math.sqrt(2.0) - 1.0) * r1_m


def chain_1d(n: int = 20, *, material: Material = STEEL, radius_m: float = PAPER_R1_M,
             v0_bar: float | None = PAPER_V0_BAR, v0_m_s: float | None = None,
             walls: tuple[str, ...] = ("right",), name: str = "chain-1d") -> Scene:
    """A single chain of ``n`` equal beads, first bead struck along +x."""
    return Scene(
        name=name, materials=(material,), kinds=(BeadKind("heavy", radius_m, material.name),),
        segments=(Segment("heavy", n),), chains=1, walls=walls,
        excitation=_excitation(v0_bar, v0_m_s))


def two_chain(segments: Iterable[Segment | tuple], *, kinds: Iterable[BeadKind] | None = None,
              material: Material = STEEL, r1_m: float = PAPER_R1_M,
              v0_bar: float | None = PAPER_V0_BAR, v0_m_s: float | None = None,
              walls: tuple[str, ...] = ("bottom", "top", "right"), name: str = "two-chain") -> Scene:
    """Two identical chains (excited and absorbing) from a segment list.

    ``segments`` holds :class:`Segment` objects or ``(kind, count, coupled)``
    tuples. Kinds default to 'heavy' (R1), 'light' (R1 / 2) and 'coupling'
    ((sqrt(2) - 1) R1), all of ``material``.
    """
    segs = tuple(s if isinstance(s, Segment) else Segment(*s) for s in segments)
    if kinds is None:
        kinds = (BeadKind("heavy", r1_m, material.name),
                 BeadKind("light", 0.5 * r1_m, material.name),
                 BeadKind("coupling", coupling_radius(r1_m), material.name))
    kinds = tuple(kinds)
    used = {s.kind for s in segs} | {"heavy"}
    if any(s.coupled for s in segs):
        used.add("coupling")
    kinds = tuple(k for k in kinds if k.name in used)
    return Scene(
        name=name, materials=(material,), kinds=kinds, segments=segs, chains=2, walls=walls,
        coupling_kind="coupling" if any(s.coupled for s in segs) else None,
        excitation=_excitation(v0_bar, v0_m_s))


def paper_homogeneous(**kw) -> Scene:
    """The paper's homogeneous 2D system (Fig. 1): 2 x 20 heavy beads, 19 coupling beads."""
    return two_chain([("heavy", 20, True)], name="paper-homogeneous", **kw)


def paper_heterogeneous(**kw) -> Scene:
    """The paper's heterogeneous 2D system (Fig. 6, read as in SPEC): segments of
    7 heavy (coupled), 6 light, 5 heavy, 5 heavy (coupled) beads per chain."""
    return two_chain([("heavy", 7, True), ("light", 6, False), ("heavy", 5, False), ("heavy", 5, True)],
                     name="paper-heterogeneous", **kw)


def _excitation(v0_bar: float | None, v0_m_s: float | None) -> Excitation:
    if v0_m_s is not None:
        return Excitation(v0_m_s=v0_m_s)
    return Excitation(v0_bar=v0_bar)


PRESETS = {
    "paper-homogeneous": paper_homogeneous,
    "paper-heterogeneous": paper_heterogeneous,
    "chain-1d": chain_1d,
}


def preset(name: str) -> Scene:
    """One of the built-in scenes: see ``PRESETS``."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise SceneError(f"{name!r} is not a preset or an existing .toml file. "
                         f"Please choose one of: {', '.join(PRESETS)}") from None


def load(spec: str | Path) -> tuple[Scene, RunSettings | None]:
    """A scene from a preset name or a TOML file path, with the file's [run] settings if any."""
    path = Path(spec)
    if str(spec) in PRESETS:
        return preset(str(spec)), None
    if path.suffix == ".toml" or path.exists():
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise SceneError(f"scene file {str(path)!r} does not exist") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise SceneError(f"cannot read scene file {str(path)!r}: {exc}") from None
        data = _parse_toml(text, str(path))
        run = data.pop("run", None)
        try:
            scene = Scene.from_dict(data)
            settings = settings_from_dict(run) if run is not None else None
        except (SceneError, SettingsError) as exc:
            raise type(exc)(f"{path}: {exc}") from None
        except TypeError as exc:  # e.g. a table where a value was expected
            raise SceneError(f"{path}: {exc}") from None
        return scene, settings
    return preset(str(spec)), None

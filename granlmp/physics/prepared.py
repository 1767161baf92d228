"""The prepared scene: a scene's beads, walls, per-bead arrays and contact network, computed once.

:func:`prepare` turns a :class:`~granlmp.model.scene.Scene` (a description) into a :class:`PreparedScene`
(the numbers every stage needs): it examines the geometry bead by bead, so an overlapping arrangement or a
bead through a wall is refused here, with the beads named. The prepared scene then flows down through the
deck, the run, the series, the energies, the guards and the analysis; none of them rebuilds it. Functions
that take a scene take either, through :func:`as_prepared` (which prepares a bare Scene once).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import SceneError
from ..model.layouts import ROLE_CHAIN, ROLE_COUPLING, ROLE_STRIKER, Bead, Wall, bead_name
from ..model.scene import Scene
from .damping import ContactDamping, contact_damping
from .drives import (SceneDrives, SceneWallDrives, check_above_residual, energy_bound_j, scene_drives,
                     scene_wall_drives)
from .hertz import HERTZ, HertzLaw
from .network import ContactNetwork, find_contacts
from .statics import StaticState, load_forces, static_state


@dataclass(frozen=True, eq=False)
class PreparedScene:
    """A scene with its arrangement computed: read-only per-bead arrays (n_beads,) in ``beads`` order, SI.

    Attributes
    ----------
    scene : Scene
    beads : tuple of Bead
    walls : tuple of Wall
        In the order of ``scene.walls``.
    position : (n_beads, 2) m, at t = 0
    radius : m
    E, nu, rho, mass : Pa, 1, kg/m^3, kg
    chain, index : int
        The site of each bead (see :class:`~granlmp.model.layouts.Bead`).
    law : HertzLaw
        The contact law of the network's coefficients.
    network : ContactNetwork
        The contacts of the unloaded layout; for a precompressed scene with the gaps of the static state
        (the walls' overlaps).
    static : StaticState or None
        A precompressed scene's static equilibrium (:mod:`granlmp.physics.statics`): ``position`` is then
        the static positions, and every displacement is from them.
    sensor_pairs : (n_sensors, 2) int
        For each of ``scene.sensors`` (granlmp/model/sensors.py), the network pairs (positions in
        ``network.pair_i``) of its contacts with the beads before and after it along its chain.
    """

    scene: Scene
    beads: tuple[Bead, ...]
    walls: tuple[Wall, ...]
    position: np.ndarray
    radius: np.ndarray
    E: np.ndarray
    nu: np.ndarray
    rho: np.ndarray
    mass: np.ndarray
    chain: np.ndarray
    index: np.ndarray
    law: HertzLaw
    network: ContactNetwork
    static: StaticState | None = None
    sensor_pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))

    @property
    def n_beads(self) -> int:
        return len(self.beads)

    @property
    def excited_bead(self) -> int:
        """0-based position of the struck bead."""
        return self.scene.excited_bead

    def bead_position(self, chain: int, index: int) -> int:
        """0-based position of bead ``index`` (1-based) of ``chain``."""
        return self.scene.bead_position(chain, index)

    def derived(self, name: str, compute):
        """``compute(self)``, computed once per prepared scene and kept under ``name``: what other layers derive
        from the arrangement alone and ask for many times (its contact times: a run plans, checks and warns
        with them, a sweep measures each point's)."""
        cache = self.__dict__.setdefault("_derived", {})
        if name not in cache:
            cache[name] = compute(self)
        return cache[name]

    @functools.cached_property
    def initial_velocity_v0(self) -> np.ndarray:
        """Velocity of each bead at t = 0 (n_beads, 2), in V0: the struck beads' (or the striker's), else 0."""
        exc = self.scene.excitation
        velocity = np.zeros((self.n_beads, 2))
        for chain, index, vel in exc.moving():
            velocity[self.bead_position(chain, index)] = vel
        if exc.striker is not None:
            for n in range(1, exc.striker.count + 1):
                velocity[self.bead_position(self.scene.striker_chain, n)] = exc.direction
        return _read_only(velocity)

    @functools.cached_property
    def moving_beads(self) -> np.ndarray:
        """Positions of the beads moving at t = 0, in ``beads`` order."""
        return _read_only(np.flatnonzero(np.any(self.initial_velocity_v0 != 0.0, axis=1)))

    @functools.cached_property
    def impact_mass_kg(self) -> float:
        """The mass that, moving at V0, holds the impact's energy: sum of m |v / V0|^2 over the moving beads
        (the struck bead's mass for one bead struck at V0, the striker's mass for a striker)."""
        return float(np.sum(self.mass * np.sum(self.initial_velocity_v0**2, axis=1)))

    @functools.cached_property
    def impact_energy_j(self) -> float:
        """E0 = 1/2 M V0^2 (M: :attr:`impact_mass_kg`), J: the energy the scene holds."""
        return 0.5 * self.impact_mass_kg * self.scene.v0_m_s ** 2

    @functools.cached_property
    def speed_bounds(self) -> np.ndarray:
        """The fastest each bead can ever move (n_beads,), m/s: V0 sqrt(M / m_i), M the impact mass.

        With all contacts at rest at t = 0 and no dissipation, no bead's kinetic
        energy exceeds the impact's 1/2 M V0^2. The box, the walls a
        bead can reach, the neighbour checks and the expected impact speeds all
        rest on this bound.
        """
        if self.driven:   # the drives can put in more: the energy bound (granlmp/physics/drives.py)
            return _read_only(np.sqrt(2.0 * self.energy_bound_j / self.mass))
        return _read_only(self.scene.v0_m_s * np.sqrt(self.impact_mass_kg / self.mass))

    @functools.cached_property
    def drives(self) -> SceneDrives | None:
        """The scene's drives resolved to its beads (granlmp/physics/drives.py), or None without drives."""
        drives = scene_drives(self.scene)
        if self.static is not None:
            check_above_residual(drives, self.static.residual_n)
        return drives

    @functools.cached_property
    def wall_drives(self) -> SceneWallDrives | None:
        """The scene's moved walls resolved to its walls and wall contacts (granlmp/physics/drives.py), or None."""
        return scene_wall_drives(self.scene, self.network)

    def wall_shift_m(self, time_s) -> np.ndarray | None:
        """(len(time_s), n_wall_contacts) m: how far each wall contact was pushed in by its wall's move at the
        times ``time_s`` (s); None if no wall moves."""
        return None if self.wall_drives is None else self.wall_drives.contact_shift_m(time_s)

    @property
    def frictional(self) -> bool:
        """Whether some contact carries a tangential force or a rolling torque (granlmp/model/friction.py): its
        beads then spin."""
        return any(f.acts for f in self.scene.friction)

    @property
    def driven(self) -> bool:
        """Whether a drive pushes a bead or moves a wall: the scene's energy is then its impact's plus their work."""
        return bool(self.scene.drives)

    @functools.cached_property
    def energy_bound_j(self) -> float:
        """The most energy the scene can hold at any time (J): E0 of the impact, plus what its drives and moved
        walls can put in."""
        net = self.network
        delta0 = np.maximum(-net.wall_gap_m, 0.0)
        return energy_bound_j(self.impact_energy_j, self.drives, self.mass, self.wall_drives, net.wall_k, delta0)

    @functools.cached_property
    def damping(self) -> ContactDamping | None:
        """The damping of each contact (:mod:`granlmp.physics.damping`), or None if no contact dissipates."""
        return contact_damping(self)

    def offsets(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Centre offsets r_j - r_i (m) of bead pairs at t = 0, (len(i), 2).

        For a precompressed scene, the layout's offsets plus the static displacements' difference: the
        static positions themselves, rounded at 0.5 m to 1e-16 m, would carry 1e-10 of a micrometre overlap.
        """
        if self.static is None:
            return self.position[j] - self.position[i]
        layout, u = self._layout_position, self.static.displacement_m
        return (layout[j] - layout[i]) + (u[j] - u[i])

    @functools.cached_property
    def _layout_position(self) -> np.ndarray:
        """The beads' positions as the layout places them, before a precompression's static displacements."""
        return _read_only(np.array([[b.x_m, b.y_m] for b in self.beads]).reshape(-1, 2))

    @functools.cached_property
    def load(self) -> np.ndarray | None:
        """The precompression's force on each bead (n_beads, 2) N, held during the run; None without one."""
        if self.scene.precompression is None:
            return None
        return _read_only(load_forces(self.scene, self.n_beads))

    # ----- roles: what the layout says each bead is
    @functools.cached_property
    def is_coupling(self) -> np.ndarray:
        """Whether each bead is a coupling bead (bool, n_beads)."""
        return _read_only(np.array([b.role == ROLE_COUPLING for b in self.beads], dtype=bool))

    @functools.cached_property
    def is_reference_kind(self) -> np.ndarray:
        """Whether each bead is of the reference kind (the heavy beads; bool, n_beads)."""
        ref = self.scene.reference_kind
        return _read_only(np.array([b.kind == ref for b in self.beads], dtype=bool))

    @property
    def chain_numbers(self) -> tuple[int, ...]:
        """The layout's chains (rows of chain beads)."""
        return self.scene.layout.chain_numbers()

    @property
    def struck_chain(self) -> int:
        return self.scene.excitation.chain

    def chain_columns(self, chain: int) -> np.ndarray:
        """Positions of the beads of ``chain`` (a chain, or the coupling beads' number), in index order."""
        n = self.scene.layout.chain_length(chain)
        return np.array([self.bead_position(chain, i) for i in range(1, n + 1)], dtype=np.int64)

    @functools.cached_property
    def transmitting_beads(self) -> np.ndarray:
        """Positions of the beads whose right-wall forces add up to the transmitted force (the layout's:
        the struck chain's last bead in a channel)."""
        sites = self.scene.layout.transmitting_sites(self.struck_chain)
        return _read_only(np.array([self.bead_position(*site) for site in sites], dtype=np.int64))

    @property
    def transmitting_bead(self) -> int:
        """Position of the (first) transmitting bead."""
        return int(self.transmitting_beads[0])

    def groups(self) -> dict[int, np.ndarray]:
        """Bool masks of the beads of each chain and of the coupling beads, keyed by their /beads/chain number."""
        out = {}
        for c in self.chain_numbers:
            out[c] = (self.chain == c) & ~self.is_coupling
        for c in sorted({b.chain for b in self.beads if b.role == ROLE_COUPLING}):
            out[c] = (self.chain == c) & self.is_coupling
        if self.scene.striker_chain is not None:   # the striker's energy too: the shares add up to one
            out[self.scene.striker_chain] = self.chain == self.scene.striker_chain
        return {c: m for c, m in out.items() if m.any()}

    def label(self, bead: int) -> str:
        """'chain 1 bead 13' (or 'striker bead 1', ...) of the bead at position ``bead``."""
        return bead_name(self.beads[bead])

    def kinds_by_role(self) -> tuple[set[str], set[str]]:
        """(kinds of chain beads, kinds of coupling beads)."""
        in_chains = {b.kind for b in self.beads if b.role == ROLE_CHAIN}
        coupling = {b.kind for b in self.beads if b.role == ROLE_COUPLING}
        return in_chains, coupling


def _striker_pairs(scene: Scene) -> list[tuple[int, int]]:
    """The contacts a striker makes by design: its first bead with the struck bead, its beads with each other."""
    striker = scene.excitation.striker
    if striker is None:
        return []
    exc, chain = scene.excitation, scene.striker_chain
    ids = [scene.bead_position(exc.chain, exc.index)] + [scene.bead_position(chain, n)
                                                         for n in range(1, striker.count + 1)]
    return list(zip(ids[:-1], ids[1:]))


def _striker_keeps_its_gap(scene: Scene, static: StaticState) -> StaticState:
    """A striker (free, held by nothing) moves with the bead it will hit, so that its gap stays the one asked for."""
    if scene.excitation.striker is None:
        return static
    u = static.displacement_m.copy()
    target = scene.bead_position(scene.excitation.chain, scene.excitation.index)
    for n in range(1, scene.excitation.striker.count + 1):
        u[scene.bead_position(scene.striker_chain, n)] = u[target]
    return replace(static, displacement_m=u)


def _refuse_closed_gaps(beads, network: ContactNetwork, position: np.ndarray, static: StaticState) -> None:
    """SceneError if the static state closes a gap of the layout: a pair apart at t = 0 would then overlap
    with a force the static solve never balanced (the network holds the contacts of the unloaded layout)."""
    overlap = network.near_overlaps(position, static.displacement_m[None])[0] if len(network.near_i) else []
    if len(overlap) and np.max(overlap) > 0.0:
        n = int(np.argmax(overlap))
        raise SceneError(f"the precompression closes the gap between {bead_name(beads[network.near_i[n]])} and "
                         f"{bead_name(beads[network.near_j[n]])} (they would overlap by {overlap[n]:.3g} m in the "
                         f"static state): open the gap wider or lower the force")


def _refuse_floating(beads, network: ContactNetwork) -> None:
    """SceneError for a bead that touches nothing at t = 0 in an assembly of several (a striker apart: it
    is free by design): no wave reaches it, and in a packing it is almost always a misplaced coordinate."""
    if len(beads) < 2:
        return
    touching = np.zeros(len(beads), dtype=bool)
    touching[network.pair_i] = touching[network.pair_j] = True
    touching[network.wall_bead] = True
    for n in np.flatnonzero(~touching):
        if beads[n].role != ROLE_STRIKER:
            b = beads[n]
            raise SceneError(f"{bead_name(b)} ({b.kind}, at x = {b.x_m:.6g} m, y = {b.y_m:.6g} m) "
                             f"touches no bead and no wall at t = 0: it would float free")


def _sensor_pairs(scene: Scene, beads, network: ContactNetwork) -> np.ndarray:
    """(n_sensors, 2) network pairs of each sensor's contacts along its chain; SceneError, naming the sensor,
    where a sensor bead lacks one (a chain's end, a bead apart from its neighbour at t = 0)."""
    out = np.zeros((len(scene.sensors), 2), dtype=np.int64)
    for row, sensor in enumerate(scene.sensors):
        if (sensor.chain, sensor.index) not in scene.sites:
            raise SceneError(f"sensor {sensor.name!r} names chain {sensor.chain}, bead {sensor.index}, which this "
                             f"scene does not have")
        bead = scene.bead_position(sensor.chain, sensor.index)
        for col, index in enumerate((sensor.index - 1, sensor.index + 1)):
            other = scene.sites.get((sensor.chain, index))
            n = None if other is None else network.pair_between(bead, other)
            if n is None:
                why = (f"chain {sensor.chain} has no bead {index}" if other is None
                       else f"it does not touch bead {index} of chain {sensor.chain} at t = 0")
                raise SceneError(f"sensor {sensor.name!r} on {bead_name(beads[bead])} needs a contact on each side "
                                 f"along its chain (its force is the mean of the two), but {why}")
            out[row, col] = n
    return _read_only(out)


def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def prepare(scene: Scene, law: HertzLaw = HERTZ) -> PreparedScene:
    """The arrangement, arrays and contact network of ``scene``; SceneError if beads overlap or cross a wall."""
    beads = scene.beads
    walls = scene.wall_objects
    mats = {m.name: m for m in scene.materials}
    radius = np.array([b.radius_m for b in beads])
    rho = np.array([mats[b.material].density_kg_m3 for b in beads])
    arrays = {
        "position": np.array([[b.x_m, b.y_m] for b in beads]).reshape(-1, 2),
        "radius": radius,
        "E": np.array([mats[b.material].youngs_modulus_pa for b in beads]),
        "nu": np.array([mats[b.material].poisson_ratio for b in beads]),
        "rho": rho,
        "mass": 4.0 / 3.0 * math.pi * radius**3 * rho,
        "chain": np.array([b.chain for b in beads], dtype=np.int64),
        "index": np.array([b.index for b in beads], dtype=np.int64),
    }
    for a in arrays.values():
        a.flags.writeable = False
    network = find_contacts(scene, beads, walls, arrays["position"], radius, arrays["E"], arrays["nu"], law,
                            expected=_striker_pairs(scene))
    _refuse_floating(beads, network)
    static = None
    if scene.precompression is not None:
        # the same contacts, from the static positions: the walls' gaps are then their static overlaps
        static = static_state(scene, beads, arrays["position"], network, law)
        static = _striker_keeps_its_gap(scene, static)
        _refuse_closed_gaps(beads, network, arrays["position"], static)
        moved = arrays["position"] + static.displacement_m
        moved.flags.writeable = False
        gap = network.wall_gap_m + (static.displacement_m[network.wall_bead] * network.wall_normal).sum(axis=1)
        gap.flags.writeable = False
        arrays["position"], network = moved, replace(network, wall_gap_m=gap)
    return PreparedScene(scene=scene, beads=beads, walls=walls, law=law, network=network, static=static,
                         sensor_pairs=_sensor_pairs(scene, beads, network), **arrays)


def as_prepared(scene_or_prepared) -> PreparedScene:
    """A PreparedScene as it is, or a Scene prepared (once: pass the result on rather than the scene)."""
    if isinstance(scene_or_prepared, PreparedScene):
        return scene_or_prepared
    if isinstance(scene_or_prepared, Scene):
        return prepare(scene_or_prepared)
    raise TypeError(f"expected a Scene or a PreparedScene, got {type(scene_or_prepared).__name__}")

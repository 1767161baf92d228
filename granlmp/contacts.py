"""The Hertz contact network of a scene, found from its geometry at t = 0.

Sphere-sphere (paper eq. 2):
    k = 4/3 * E_i E_j / (E_i (1 - nu_j^2) + E_j (1 - nu_i^2)) * sqrt(R_i R_j / (R_i + R_j))
Sphere-wall (eq. 3, the wall's curvature radius to infinity, the wall of its own material):
    k_w = 4/3 * E_b E_w / (E_b (1 - nu_w^2) + E_w (1 - nu_b^2)) * sqrt(R_b)
Force F = k delta^(3/2), potential energy (2/5) k delta^(5/2), delta the overlap.

Two beads (or a bead and a wall) are in the network if they touch at t = 0
to within a relative tolerance; an overlap larger than that, or a bead on
the wrong side of a wall, is an error in the scene. The network is used by
the reference solver, by the energy series and by checks of the decks;
LAMMPS finds its own contacts.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .errors import SceneError
from .machine import usable_cores

#: Relative tolerance (of the radius sum) within which surfaces count as touching.
TOUCH_RTOL = 1e-9


def effective_modulus(e1_pa: float, nu1: float, e2_pa: float, nu2: float) -> float:
    """E* = E1 E2 / (E1 (1 - nu2^2) + E2 (1 - nu1^2)), in Pa."""
    return e1_pa * e2_pa / (e1_pa * (1.0 - nu2**2) + e2_pa * (1.0 - nu1**2))


def hertz_pair_coefficient(e1_pa, nu1, r1_m, e2_pa, nu2, r2_m):
    """Sphere-sphere Hertz coefficient k of eq. 2, in N/m^1.5 (floats or arrays)."""
    return 4.0 / 3.0 * effective_modulus(e1_pa, nu1, e2_pa, nu2) * np.sqrt(r1_m * r2_m / (r1_m + r2_m))


def hertz_wall_coefficient(e_bead_pa, nu_bead, r_bead_m, e_wall_pa, nu_wall):
    """Sphere-plane Hertz coefficient k_w of eq. 3, in N/m^1.5 (floats or arrays)."""
    return 4.0 / 3.0 * effective_modulus(e_bead_pa, nu_bead, e_wall_pa, nu_wall) * np.sqrt(r_bead_m)


@dataclass(frozen=True, eq=False)
class ContactNetwork:
    """Touching pairs and bead-wall contacts, with their Hertz coefficients.

    Attributes (n_p pairs, n_w wall contacts; bead numbers are 0-based
    positions in ``scene.beads``)
    ----------
    pair_i, pair_j : int array (n_p,)
        The two beads of each pair, pair_i < pair_j.
    pair_k : float array (n_p,)
        Hertz coefficient, N/m^1.5.
    pair_contact_m : float array (n_p,)
        R_i + R_j, m: the centre distance at which the pair just touches.
    wall_bead : int array (n_w,)
    wall_index : int array (n_w,)
        Position of the wall in ``scene.wall_objects``.
    wall_k : float array (n_w,)
        Hertz coefficient, N/m^1.5.
    wall_normal : float array (n_w, 2)
        Unit normal from the wall into the beads.
    wall_gap_m : float array (n_w,)
        Signed distance of the bead centre from the wall at t = 0 minus its
        radius (zero when touching, to rounding).
    wall_names : tuple of str
    near_i, near_j, near_contact_m : arrays (n_near,)
        Pairs apart at t = 0 but within reach of each other (centres within
        twice the largest bead diameter), with R_i + R_j: for checking that
        no contact outside the network forms during a run.
    """

    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_k: np.ndarray
    pair_contact_m: np.ndarray
    wall_bead: np.ndarray
    wall_index: np.ndarray
    wall_k: np.ndarray
    wall_normal: np.ndarray
    wall_gap_m: np.ndarray
    wall_names: tuple[str, ...]
    near_i: np.ndarray
    near_j: np.ndarray
    near_contact_m: np.ndarray

    @property
    def n_pairs(self) -> int:
        return len(self.pair_i)

    @property
    def n_wall_contacts(self) -> int:
        return len(self.wall_bead)

    def pair_overlaps(self, rel_positions_or_r0: np.ndarray, displacement: np.ndarray | None = None) -> np.ndarray:
        """Overlap delta (m) of each pair; positive in compression, negative when apart.

        Parameters
        ----------
        rel_positions_or_r0 : array (..., n_beads, 2)
            Positions at t = 0 (m), or current positions if ``displacement`` is None.
        displacement : array (..., n_beads, 2), optional
            Displacements from t = 0 (m). Giving them apart keeps full float64
            precision on micrometre overlaps of beads 0.5 m from the origin.
        """
        r = rel_positions_or_r0
        d = r[..., self.pair_j, :] - r[..., self.pair_i, :]
        if displacement is not None:
            d = d + (displacement[..., self.pair_j, :] - displacement[..., self.pair_i, :])
        return self.pair_contact_m - np.sqrt(np.sum(d * d, axis=-1))

    def near_overlaps(self, positions: np.ndarray, displacement: np.ndarray) -> np.ndarray:
        """Overlap (m) of each near, non-network pair; positive means an unmodelled contact."""
        d = positions[self.near_j] - positions[self.near_i]
        d = d + (displacement[..., self.near_j, :] - displacement[..., self.near_i, :])
        return self.near_contact_m - np.sqrt(np.sum(d * d, axis=-1))

    def wall_overlaps(self, displacement: np.ndarray) -> np.ndarray:
        """Overlap delta (m) of each bead-wall contact from displacements (..., n_beads, 2)."""
        u = displacement[..., self.wall_bead, :]
        return -self.wall_gap_m - np.sum(u * self.wall_normal, axis=-1)

    def motion_energies(self, positions: np.ndarray, ux: np.ndarray, uy: np.ndarray, n_beads: int,
                        block_elements: int = 1 << 18, threads: int | None = None):
        """Contact energies of a motion, computed a block of frames at a time (:class:`MotionEnergies`).

        The same numbers as :meth:`pair_overlaps`, :meth:`wall_overlaps`,
        :meth:`near_overlaps` and :meth:`energy` applied to the whole
        (n_frames, n_beads, 2) displacement array, operation for operation,
        but without its (n_frames, n_contacts, 2) temporaries: a block of
        frames holds about ``block_elements`` contacts, so the temporaries stay
        in cache instead of costing gigabytes of page faults on large scenes.
        Blocks run on ``threads`` threads (default: the cores this process may
        use); the numbers do not depend on it.

        Parameters
        ----------
        positions : (n_beads, 2) m at t = 0
        ux, uy : (n_frames, n_beads) m, displacements from t = 0

        Returns
        -------
        pair_energy : (n_frames, n_pairs) J
        wall_energy : (n_frames, n_wall_contacts) J
        potential : (n_frames, n_beads) J
            Per bead: half of each of its pairs' energy plus its wall contacts' energy, summed in the
            order ``np.add.at`` over pair_i, then pair_j, then wall_bead would sum them.
        closing : (n_near,) m
            The largest overlap over frames of each near, non-network pair.
        """
        energies = MotionEnergies(self, positions, ux.shape[0], n_beads, block_elements)
        energies.extend(ux, uy, ux.shape[0], threads=usable_cores() if threads is None else threads)
        return energies.result()

    def _bead_terms(self, n_beads: int) -> np.ndarray:
        """(n_ranks, n_beads) positions, in [pair_i, pair_j, wall_bead] concatenated, of each bead's terms.

        Row r holds each bead's r-th term in the order ``np.add.at`` over pair_i, then pair_j, then
        wall_bead adds them, or the padding position (one past the last term) if it has fewer.
        """
        beads = np.concatenate([self.pair_i, self.pair_j, self.wall_bead])
        if not len(beads):
            return np.zeros((0, n_beads), dtype=np.int64)
        order = np.argsort(beads, kind="stable")
        sorted_beads = beads[order]
        first = np.r_[0, np.flatnonzero(sorted_beads[1:] != sorted_beads[:-1]) + 1]
        rank = np.arange(len(beads)) - np.repeat(first, np.diff(np.r_[first, len(beads)]))
        table = np.full((int(rank.max()) + 1, n_beads), len(beads), dtype=np.int64)
        table[rank, sorted_beads] = order
        return table

    @staticmethod
    def energy(k: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """Hertz potential energy (2/5) k delta_+^(5/2), J."""
        return 0.4 * k * np.maximum(delta, 0.0) ** 2.5

    @staticmethod
    def force(k: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """Hertz normal force magnitude k delta_+^(3/2), N."""
        return k * np.maximum(delta, 0.0) ** 1.5


class MotionEnergies:
    """The contact energies of a motion, filled in frame by frame (see :meth:`ContactNetwork.motion_energies`).

    :meth:`extend` computes the frames not yet computed up to a given frame, so a motion that arrives
    piece by piece (a dump parsed while LAMMPS writes it) can have its energies computed as it comes.
    A frame's numbers do not depend on the blocks or the order it was computed in.
    """

    def __init__(self, network: ContactNetwork, positions: np.ndarray, n_frames: int, n_beads: int,
                 block_elements: int = 1 << 18):
        self.network, self.n_frames, self.done = network, n_frames, 0
        n_p, n_w, n_near = network.n_pairs, network.n_wall_contacts, len(network.near_i)
        self.pair_energy = np.empty((n_frames, n_p))
        self.wall_energy = np.empty((n_frames, n_w))
        self.potential = np.empty((n_frames, n_beads))
        self.closing = np.full(n_near, -np.inf)
        self._pair_d0 = positions[network.pair_j] - positions[network.pair_i]
        self._near_d0 = positions[network.near_j] - positions[network.near_i]
        self._table = network._bead_terms(n_beads)
        self._step = max(1, block_elements // max(1, n_p + n_near + n_w))

    def _block(self, ux: np.ndarray, uy: np.ndarray, f: slice) -> np.ndarray:
        """Fill frames f of the outputs; return the block's largest near-pair overlaps."""
        net = self.network
        # np.take along axis 1 gathers columns several times faster than fancy indexing does.
        take = np.take
        bx, by = ux[f], uy[f]
        pair_d0, near_d0 = self._pair_d0, self._near_d0
        dx = pair_d0[:, 0] + (take(bx, net.pair_j, axis=1) - take(bx, net.pair_i, axis=1))
        dy = pair_d0[:, 1] + (take(by, net.pair_j, axis=1) - take(by, net.pair_i, axis=1))
        delta = net.pair_contact_m - np.sqrt(dx * dx + dy * dy)
        pe = self.pair_energy[f]
        np.multiply(0.4 * net.pair_k, np.maximum(delta, 0.0) ** 2.5, out=pe)
        wd = -net.wall_gap_m - (take(bx, net.wall_bead, axis=1) * net.wall_normal[:, 0]
                                + take(by, net.wall_bead, axis=1) * net.wall_normal[:, 1])
        we = self.wall_energy[f]
        np.multiply(0.4 * net.wall_k, np.maximum(wd, 0.0) ** 2.5, out=we)
        near = np.full(len(net.near_i), -np.inf)
        if len(net.near_i):
            dx = near_d0[:, 0] + (take(bx, net.near_j, axis=1) - take(bx, net.near_i, axis=1))
            dy = near_d0[:, 1] + (take(by, net.near_j, axis=1) - take(by, net.near_i, axis=1))
            near = (net.near_contact_m - np.sqrt(dx * dx + dy * dy)).max(axis=0)
        half = 0.5 * pe
        # Every contribution, then a zero column that pads beads with fewer terms (x + 0.0 is x).
        terms = np.concatenate([half, half, we, np.zeros((half.shape[0], 1))], axis=1)
        pot = self.potential[f]
        pot.fill(0.0)  # a block computed again (after a failure half-way) must not add its terms twice
        for column in self._table:
            pot += take(terms, column, axis=1)
        return near

    def extend(self, ux: np.ndarray, uy: np.ndarray, upto: int, threads: int = 1) -> None:
        """Compute frames ``done`` to ``upto`` - 1 from ux, uy (m, at least ``upto`` frames), on ``threads``."""
        upto = min(upto, self.n_frames)
        blocks = [slice(lo, min(lo + self._step, upto)) for lo in range(self.done, upto, self._step)]
        if len(blocks) > 1 and threads > 1:
            # numpy releases the GIL in these array operations, and blocks write disjoint frames.
            from concurrent.futures import ThreadPoolExecutor

            with ThreadPoolExecutor(min(threads, len(blocks))) as pool:
                nears = list(pool.map(lambda f: self._block(ux, uy, f), blocks))
        else:
            nears = [self._block(ux, uy, f) for f in blocks]
        for near in nears:
            np.maximum(self.closing, near, out=self.closing)
        self.done = max(self.done, upto)

    def result(self):
        """(pair_energy, wall_energy, potential, closing) of the frames computed so far (all, once done)."""
        n = self.done
        return self.pair_energy[:n], self.wall_energy[:n], self.potential[:n], self.closing


def bead_arrays(scene) -> dict[str, np.ndarray]:
    """Per-bead arrays of a scene: position (n, 2) m, radius (n,) m, E (Pa), nu, rho (kg/m^3), mass (kg).

    Read-only arrays, remembered per scene like :func:`build_network`'s (a new dict each call)."""
    return dict(_per_scene(_bead_arrays, scene))


def _bead_arrays(scene) -> dict[str, np.ndarray]:
    beads = scene.beads
    mats = {m.name: m for m in scene.materials}
    radius = np.array([b.radius_m for b in beads])
    rho = np.array([mats[b.material].density_kg_m3 for b in beads])
    return {
        "position": np.array([[b.x_m, b.y_m] for b in beads]),
        "radius": radius,
        "E": np.array([mats[b.material].youngs_modulus_pa for b in beads]),
        "nu": np.array([mats[b.material].poisson_ratio for b in beads]),
        "rho": rho,
        "mass": 4.0 / 3.0 * math.pi * radius**3 * rho,
        "chain": np.array([b.chain for b in beads], dtype=np.int64),
        "index": np.array([b.index for b in beads], dtype=np.int64),
    }


def speed_bounds(scene) -> np.ndarray:
    """The fastest each bead can ever move (n_beads,), m/s: V0 sqrt(m_struck / m_i).

    With all contacts at rest at t = 0 and no dissipation, no bead's kinetic
    energy exceeds the struck bead's 1/2 m_struck V0^2. The box, the walls a
    bead can reach, the neighbour checks and the expected impact speeds all
    rest on this bound.
    """
    mass = bead_arrays(scene)["mass"]
    return scene.v0_m_s * np.sqrt(mass[scene.excited_bead] / mass)


def _candidate_pairs(pos: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (i < j) with |x_i - x_j| <= cutoff and |y_i - y_j| <= cutoff.

    Sorts along x and compares each bead with its k-th successor for
    k = 1, 2, ... until no successor is within reach: vectorized over beads,
    the loop runs only over the few neighbours a bead has in a chain.
    """
    order = np.argsort(pos[:, 0], kind="stable")
    xs = pos[order]
    ii, jj = [], []
    for k in range(1, len(order)):
        dx = xs[k:, 0] - xs[:-k, 0]
        within = dx <= cutoff
        if not within.any():
            break
        near = within & (np.abs(xs[k:, 1] - xs[:-k, 1]) <= cutoff)
        a, b = order[:-k][near], order[k:][near]
        ii.append(np.minimum(a, b))
        jj.append(np.maximum(a, b))
    if not ii:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    i, j = np.concatenate(ii), np.concatenate(jj)
    keep = np.lexsort((j, i))
    return i[keep], j[keep]


def build_network(scene, rtol: float = TOUCH_RTOL) -> ContactNetwork:
    """The contact network of ``scene`` at t = 0; raises SceneError on overlaps.

    Parameters
    ----------
    scene : granlmp.scene.Scene
    rtol : float
        Surfaces closer than rtol * (R_i + R_j) (or rtol * R for a wall) count as touching.

    A run asks for the network of its scene several times (deck, energy guard, series, series.h5): the
    last few scenes' networks are kept, with read-only arrays, so it is built once (70 ms on 6,000 beads).
    """
    return _per_scene(_build_network, scene, rtol)


def _per_scene(build, scene, *args):
    """``build(scene, *args)``, remembered for the last few (hashable, frozen) scenes."""
    try:
        return _remembered(build, scene, *args)
    except TypeError:  # an unhashable scene-like object: build it each time
        return build(scene, *args)


@functools.lru_cache(maxsize=8)
def _remembered(build, scene, *args):
    value = build(scene, *args)
    for a in (value.values() if isinstance(value, dict) else vars(value).values()):
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    return value


def _build_network(scene, rtol: float) -> ContactNetwork:
    b = bead_arrays(scene)
    pos, rad = b["position"], b["radius"]
    beads = scene.beads
    i, j = _candidate_pairs(pos, cutoff=4.0 * rad.max())
    contact = rad[i] + rad[j]
    dist = np.hypot(*(pos[j] - pos[i]).T)
    gap = dist - contact
    tol = rtol * contact
    overlapping = gap < -tol
    if overlapping.any():
        n = int(np.argmax(overlapping))
        p, q = beads[i[n]], beads[j[n]]
        raise SceneError(f"beads overlap at t = 0: chain {p.chain} bead {p.index} and chain {q.chain} bead "
                         f"{q.index} by {-gap[n]:.3g} m (beads must touch or be apart)")
    touching = np.abs(gap) <= tol
    near = ~touching & (dist <= 4.0 * rad.max())
    near_i, near_j = i[near], j[near]
    i, j = i[touching], j[touching]
    # out-of-range moduli overflow here; they are reported below instead of warned about
    with np.errstate(all="ignore"):
        k = hertz_pair_coefficient(b["E"][i], b["nu"][i], rad[i], b["E"][j], b["nu"][j], rad[j])

    walls = scene.wall_objects
    mats = {m.name: m for m in scene.materials}
    wb, wi, wk, wn, wg = [], [], [], [], []
    for w_no, wall in enumerate(walls):
        normal = np.array(wall.inward_normal)
        axis = 0 if wall.axis == "x" else 1
        # signed distance of each bead centre from the wall, into the beads' side
        dist_w = (pos[:, axis] - wall.position_m) * normal[axis]
        gap_w = dist_w - rad
        bad = gap_w < -rtol * rad
        if bad.any():
            n = int(np.argmax(bad))
            raise SceneError(f"chain {beads[n].chain} bead {beads[n].index} overlaps or crosses the "
                             f"{wall.name} wall at t = 0 by {-gap_w[n]:.3g} m")
        wm = mats[wall.material]
        for n in np.flatnonzero(np.abs(gap_w) <= rtol * rad):
            wb.append(n)
            wi.append(w_no)
            with np.errstate(all="ignore"):
                wk.append(hertz_wall_coefficient(b["E"][n], b["nu"][n], rad[n], wm.youngs_modulus_pa, wm.poisson_ratio))
            wn.append(normal)
            wg.append(gap_w[n])
    coefficients = np.concatenate([k.reshape(-1), np.asarray(wk, dtype=float)])
    if not np.all(np.isfinite(coefficients) & (coefficients > 0)):
        raise SceneError("a Hertz coefficient is not a finite positive number: the materials' E and nu are out "
                         "of any physical range (E in Pa)")
    return ContactNetwork(
        pair_i=i.astype(np.int64), pair_j=j.astype(np.int64), pair_k=k.reshape(-1),
        pair_contact_m=(rad[i] + rad[j]),
        wall_bead=np.array(wb, dtype=np.int64), wall_index=np.array(wi, dtype=np.int64),
        wall_k=np.array(wk, dtype=float), wall_normal=np.array(wn, dtype=float).reshape(-1, 2),
        wall_gap_m=np.array(wg, dtype=float), wall_names=tuple(w.name for w in walls),
        near_i=near_i.astype(np.int64), near_j=near_j.astype(np.int64), near_contact_m=rad[near_i] + rad[near_j])

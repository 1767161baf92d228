"""Contact energies of a motion, from float64 displacements and the contact network of t = 0.

:class:`MotionEnergies` fills in, frame by frame, each network pair's and bead-wall contact's energy,
each bead's share of them, and how close the near, non-network pairs came. It works a block of frames at
a time (so the temporaries stay in cache instead of costing gigabytes of page faults on large scenes) and
can be extended as a motion arrives, e.g. while a dump is parsed during the run. A frame's numbers do not
depend on the blocks, the threads or the order they were computed in.
"""

from __future__ import annotations

import numpy as np

from ..machine import usable_cores
from .network import ContactNetwork


def bead_terms(network: ContactNetwork, n_beads: int) -> np.ndarray:
    """(n_ranks, n_beads) positions, in [pair_i, pair_j, wall_bead] concatenated, of each bead's terms.

    Row r holds each bead's r-th term in the order ``np.add.at`` over pair_i, then pair_j, then
    wall_bead adds them, or the padding position (one past the last term) if it has fewer.
    """
    beads = np.concatenate([network.pair_i, network.pair_j, network.wall_bead])
    if not len(beads):
        return np.zeros((0, n_beads), dtype=np.int64)
    order = np.argsort(beads, kind="stable")
    sorted_beads = beads[order]
    first = np.r_[0, np.flatnonzero(sorted_beads[1:] != sorted_beads[:-1]) + 1]
    rank = np.arange(len(beads)) - np.repeat(first, np.diff(np.r_[first, len(beads)]))
    table = np.full((int(rank.max()) + 1, n_beads), len(beads), dtype=np.int64)
    table[rank, sorted_beads] = order
    return table


class MotionEnergies:
    """The contact energies of a motion, filled in frame by frame.

    :meth:`extend` computes the frames not yet computed up to a given frame, so a motion that arrives
    piece by piece (a dump parsed while LAMMPS writes it) can have its energies computed as it comes.

    The numbers are those of the law's energy applied to the whole (n_frames, n_beads, 2) displacement
    array, operation for operation, but without its (n_frames, n_contacts, 2) temporaries: a block of
    frames holds about ``block_elements`` contacts.

    What :meth:`result` returns::

        pair_energy : (n_frames, n_pairs) J
        wall_energy : (n_frames, n_wall_contacts) J
        potential : (n_frames, n_beads) J
            Per bead: half of each of its pairs' energy plus its wall contacts' energy, summed in the
            order ``np.add.at`` over pair_i, then pair_j, then wall_bead would sum them.
        closing : (n_near,) m
            The largest overlap over frames of each near, non-network pair that the beads' moves could bring
            into contact (:meth:`~granlmp.physics.network.ContactNetwork.near_reachable`), -inf for the others
            (which stay apart).

    With ``forces``, :attr:`pair_force` (n_frames, n_pairs) N holds each pair's elastic normal force, the
    law's k delta_+^(3/2) of the same overlaps (the whole force: a precompressed scene's static force included),
    computed in the same blocks while the overlaps are in cache.
    """

    def __init__(self, prepared, n_frames: int, block_elements: int = 1 << 18, forces: bool = True,
                 time_s: np.ndarray | None = None):
        network = prepared.network
        self.network, self.law, self.n_frames, self.done = network, prepared.law, n_frames, 0
        n_beads = prepared.n_beads
        n_p, n_w, n_near = network.n_pairs, network.n_wall_contacts, len(network.near_i)
        self.pair_energy = np.empty((n_frames, n_p))
        self.wall_energy = np.empty((n_frames, n_w))
        self.potential = np.empty((n_frames, n_beads))
        self.pair_force = np.empty((n_frames, n_p)) if forces else None
        self.closing = np.full(n_near, -np.inf)
        self._pair_d0 = prepared.offsets(network.pair_i, network.pair_j)
        self._near_d0 = prepared.offsets(network.near_i, network.near_j)
        self._table = bead_terms(network, n_beads)
        # a precompressed scene's energies are counted from its static state (the positions of t = 0):
        # each contact's energy less its static one, and the load's potential -F0 . u on the beads it pushes
        self._static = None
        if prepared.load is not None:
            zero = np.zeros((1, n_beads, 2))  # the walls' overlaps at the static state
            static_overlap = network.pair_contact_m - np.sqrt((self._pair_d0**2).sum(axis=1))
            self._static = (self.law.energy(network.pair_k, static_overlap),
                            self.law.energy(network.wall_k, network.wall_overlaps(zero)[0]), prepared.load)
        self._step = max(1, block_elements // max(1, n_p + n_near + n_w))
        # moved walls: how far each wall contact was pushed in at each frame (the frames' times needed)
        self.wall_shift = None
        if prepared.wall_drives is not None:
            if time_s is None or len(time_s) < n_frames:
                raise ValueError("the energies of a scene with moved walls need the frames' times")
            self.wall_shift = prepared.wall_shift_m(np.asarray(time_s, dtype=float)[:n_frames])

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
        self.law.energy(net.pair_k, delta, out=pe)
        if self.pair_force is not None:
            self.pair_force[f] = self.law.force(net.pair_k, delta)
        wd = -net.wall_gap_m - (take(bx, net.wall_bead, axis=1) * net.wall_normal[:, 0]
                                + take(by, net.wall_bead, axis=1) * net.wall_normal[:, 1])
        if self.wall_shift is not None:
            wd = wd + self.wall_shift[f]
        we = self.wall_energy[f]
        self.law.energy(net.wall_k, wd, out=we)
        if self._static is not None:
            pair0, wall0, load = self._static
            pe -= pair0
            we -= wall0
        near = np.full(len(net.near_i), -np.inf)
        if len(net.near_i) and len(bx):
            # only the near pairs this block's moves could close: their overlaps are those of all of them
            pairs = net.near_reachable(near_d0, np.sqrt(bx * bx + by * by).max(axis=0))
            ni, nj, d0 = net.near_i[pairs], net.near_j[pairs], near_d0[pairs]
            dx = d0[:, 0] + (take(bx, nj, axis=1) - take(bx, ni, axis=1))
            dy = d0[:, 1] + (take(by, nj, axis=1) - take(by, ni, axis=1))
            near[pairs] = (net.near_contact_m[pairs] - np.sqrt(dx * dx + dy * dy)).max(axis=0, initial=-np.inf)
        half = 0.5 * pe
        # Every contribution, then a zero column that pads beads with fewer terms (x + 0.0 is x).
        terms = np.concatenate([half, half, we, np.zeros((half.shape[0], 1))], axis=1)
        pot = self.potential[f]
        pot.fill(0.0)  # a block computed again (after a failure half-way) must not add its terms twice
        for column in self._table:
            pot += take(terms, column, axis=1)
        if self._static is not None:
            pot -= load[:, 0] * bx + load[:, 1] * by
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


def motion_energies(prepared, ux: np.ndarray, uy: np.ndarray, block_elements: int = 1 << 18,
                    threads: int | None = None, time_s: np.ndarray | None = None):
    """:class:`MotionEnergies` of a whole motion ux, uy ((n_frames, n_beads) m) on ``threads`` threads (default:
    the cores this process may use; the numbers do not depend on it); returns its :meth:`~MotionEnergies.result`.
    A scene with moved walls needs the frames' times ``time_s`` (s)."""
    energies = MotionEnergies(prepared, ux.shape[0], block_elements, forces=False, time_s=time_s)
    energies.extend(ux, uy, ux.shape[0], threads=usable_cores() if threads is None else threads)
    return energies.result()

"""The contact network of a scene: which beads touch each other or a wall at t = 0, with their coefficients.

Two beads (or a bead and a wall) are in the network if they touch at t = 0 to within a relative
tolerance; an overlap larger than that, or a bead on the wrong side of a wall, is an error in the scene.
The network is used by the reference solver, by the energy series and by checks of the decks; LAMMPS
finds its own contacts, which is what makes the comparison of the two engines meaningful.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..model.layouts import bead_name

#: Relative tolerance (of the radius sum) within which surfaces count as touching.
TOUCH_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class ContactNetwork:
    """Touching pairs and bead-wall contacts, with their Hertz coefficients: n_p pairs, n_w wall contacts;
    bead numbers are 0-based positions in ``scene.beads``.

    Attributes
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

    def near_overlaps(self, positions: np.ndarray, displacement: np.ndarray, pairs: np.ndarray | None = None
                      ) -> np.ndarray:
        """Overlap (m) of each near, non-network pair (of the near pairs ``pairs`` if given, positions in the
        near list); positive means an unmodelled contact."""
        i, j, contact = ((self.near_i, self.near_j, self.near_contact_m) if pairs is None else
                         (self.near_i[pairs], self.near_j[pairs], self.near_contact_m[pairs]))
        d = positions[j] - positions[i]
        d = d + (displacement[..., j, :] - displacement[..., i, :])
        return contact - np.sqrt(np.sum(d * d, axis=-1))

    def near_reachable(self, offsets: np.ndarray, moved_m: np.ndarray) -> np.ndarray:
        """Positions in the near list of the pairs that beads moved by at most ``moved_m`` (m, per bead) could
        bring into contact: those whose gap at t = 0 (centre offsets ``offsets``, (n_near, 2) m) is at most the
        sum of the two beads' moves. No other near pair can overlap (|d0 + du| >= |d0| - |du|), so an overlap
        search over these finds what a search over all finds; the margin of 1e-9 of the contact distance
        keeps a pair at the edge in against rounding."""
        gap = np.sqrt(np.sum(offsets * offsets, axis=-1)) - self.near_contact_m
        return np.flatnonzero(gap <= moved_m[self.near_i] + moved_m[self.near_j] + 1e-9 * self.near_contact_m)

    def wall_overlaps(self, displacement: np.ndarray, shift_m: np.ndarray | None = None) -> np.ndarray:
        """Overlap delta (m) of each bead-wall contact from displacements (..., n_beads, 2), and ``shift_m``
        (..., n_wall_contacts), how far the moved walls' contacts were pushed in (None: the walls at rest)."""
        u = displacement[..., self.wall_bead, :]
        delta = -self.wall_gap_m - np.sum(u * self.wall_normal, axis=-1)
        return delta if shift_m is None else delta + shift_m

    def pair_between(self, a: int, b: int) -> int | None:
        """The position in pair_i, pair_j of the network pair of beads ``a`` and ``b`` (either order), None if
        they do not touch at t = 0."""
        lookup = self.__dict__.get("_pair_lookup")
        if lookup is None:   # built once per network (frozen: kept beside the fields)
            lookup = {(min(i, j), max(i, j)): n for n, (i, j) in enumerate(zip(self.pair_i.tolist(),
                                                                                self.pair_j.tolist()))}
            object.__setattr__(self, "_pair_lookup", lookup)
        return lookup.get((min(a, b), max(a, b)))

    def bead_contacts(self, bead: int) -> tuple[np.ndarray, np.ndarray]:
        """(pair mask, wall-contact mask) of the contacts bead ``bead`` takes part in."""
        return (self.pair_i == bead) | (self.pair_j == bead), self.wall_bead == bead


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


def find_contacts(scene, beads, walls, pos: np.ndarray, rad: np.ndarray, e: np.ndarray, nu: np.ndarray, law,
                  rtol: float = TOUCH_RTOL, expected=()) -> ContactNetwork:
    """The contact network at t = 0 of ``beads`` (positions ``pos`` (n, 2) m, radii ``rad`` m, moduli ``e`` Pa and
    Poisson ratios ``nu``) and ``walls`` of ``scene``; raises SceneError on overlaps.

    ``law`` gives the coefficients (:mod:`granlmp.physics.hertz`). Surfaces closer than rtol * (R_i + R_j)
    (or rtol * R for a wall) count as touching. ``expected`` pairs (i, j) are in the network even if they
    are apart at t = 0: contacts that are made during the run by design (a striker and its target).
    """
    if not len(beads):
        raise SceneError("the scene has no bead")
    i, j = _candidate_pairs(pos, cutoff=4.0 * rad.max())
    contact = rad[i] + rad[j]
    dist = np.hypot(*(pos[j] - pos[i]).T)
    gap = dist - contact
    tol = rtol * contact
    overlapping = gap < -tol
    if overlapping.any():
        n = int(np.argmax(overlapping))
        p, q = beads[i[n]], beads[j[n]]
        hint = (" (touching beads count as touching within a relative 1e-9 of their radius sum: give "
                "coordinates to about 12 significant digits)" if -gap[n] < 1e-4 * contact[n] else "")
        raise SceneError(f"beads overlap at t = 0: {bead_name(p)} and {bead_name(q)} by {-gap[n]:.3g} m (beads must touch "
                         f"or be apart){hint}")
    touching = np.abs(gap) <= tol
    expected = {(min(a, b), max(a, b)) for a, b in expected}
    if expected:
        touching |= np.array([(a, b) in expected for a, b in zip(i.tolist(), j.tolist())], dtype=bool)
    near = ~touching & (dist <= 4.0 * rad.max())
    near_i, near_j = i[near], j[near]
    i, j = i[touching], j[touching]
    if expected:  # those beyond the candidates' reach, then all in (i, j) order again
        have = set(zip(i.tolist(), j.tolist()))
        extra = np.array(sorted(expected - have), dtype=np.int64).reshape(-1, 2)
        i, j = np.concatenate([i, extra[:, 0]]), np.concatenate([j, extra[:, 1]])
        order = np.lexsort((j, i))
        i, j = i[order], j[order]
    # out-of-range moduli overflow here; they are reported below instead of warned about
    with np.errstate(all="ignore"):
        k = law.pair_coefficient(e[i], nu[i], rad[i], e[j], nu[j], rad[j])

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
            raise SceneError(f"{bead_name(beads[n])} overlaps or crosses the {wall.name} wall at t = 0 by "
                             f"{-gap_w[n]:.3g} m")
        wm = scene.material(wall.material)
        for n in np.flatnonzero(np.abs(gap_w) <= rtol * rad):
            wb.append(n)
            wi.append(w_no)
            with np.errstate(all="ignore"):
                wk.append(law.wall_coefficient(e[n], nu[n], rad[n], wm.youngs_modulus_pa, wm.poisson_ratio))
            wn.append(normal)
            wg.append(gap_w[n])
    coefficients = np.concatenate([k.reshape(-1), np.asarray(wk, dtype=float)])
    if not np.all(np.isfinite(coefficients) & (coefficients > 0)):
        raise SceneError("a Hertz coefficient is not a finite positive number: the materials' E and nu are out "
                         "of any physical range (E in Pa)")
    network = ContactNetwork(
        pair_i=i.astype(np.int64), pair_j=j.astype(np.int64), pair_k=k.reshape(-1),
        pair_contact_m=(rad[i] + rad[j]),
        wall_bead=np.array(wb, dtype=np.int64), wall_index=np.array(wi, dtype=np.int64),
        wall_k=np.array(wk, dtype=float), wall_normal=np.array(wn, dtype=float).reshape(-1, 2),
        wall_gap_m=np.array(wg, dtype=float), wall_names=tuple(w.name for w in walls),
        near_i=near_i.astype(np.int64), near_j=near_j.astype(np.int64), near_contact_m=rad[near_i] + rad[near_j])
    for a in vars(network).values():
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    return network

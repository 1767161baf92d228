"""The static state of a precompressed scene: where the beads sit when the load is balanced by the contacts.

SPEC sec. 5: a static axial force F0 on the chains' first beads, held by the right wall. In a 1D chain every
contact then carries F0, with the overlap delta0 = (F0 / k)^(2/3) (the wall's with k_w); in 2D the state is
not uniform (the coupling beads push the chains into the walls), so it is solved here for any network:
Newton's method on the force balance R(u) = F_contacts(u) + F_load = 0 of the exact 2D Hertz network
(centre distances, the geometric stiffness of compressed pairs included), from the solution of the same
network with linear springs of the stiffness F0 gives a 1D contact, with a backtracking line search on |R|.
Both engines start from this one solution (the prepared scene's positions are its positions).

Its residual (the largest net force left on a bead) is kept in the prepared scene; the solve aims at
:data:`RESIDUAL_RTOL` of F0 and refuses a state above :data:`ACCEPT_RTOL`. LAMMPS reads the static positions
as SI coordinates, whose rounding near 0.5 m (5.5e-17 m) adds about 3e-10 N to its residual whatever F0:
above 1e-10 F0 for loads below a few newtons (validation/general_systems.md, section 1b).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..model.layouts import bead_name

#: The static solve's target: the largest net force on any bead, relative to F0 (the rounding floor of Hertz
#: forces from centre distances: an overlap of 1e-6 m read off 0.025 m carries about 4e-12 of itself).
RESIDUAL_RTOL = 1e-11
#: What a static state must reach to be used at all (the issue's bound; the solve normally ends far below).
ACCEPT_RTOL = 1e-10
MAX_ITERATIONS = 60


@dataclass(frozen=True, eq=False)
class StaticState:
    """The solution: displacements from the unloaded layout (n, 2) m, the largest net force left on a bead
    (N), and the Newton iterations it took."""

    displacement_m: np.ndarray
    residual_n: float
    iterations: int


def load_forces(scene, n_beads: int) -> np.ndarray:
    """The precompression's force on each bead (n, 2) N: F0 along +x on the first bead of every chain."""
    load = np.zeros((n_beads, 2))
    if scene.precompression is not None:
        load[list(scene.loaded_beads), 0] = scene.precompression.force_n
    return load


def _net_force(net, law, d0, u, load):
    """Net force (n, 2) on every bead at displacements u: contacts plus load."""
    n = len(u)
    d = d0 + (u[net.pair_j] - u[net.pair_i])
    dist = np.sqrt((d * d).sum(axis=1))
    f = law.force(net.pair_k, net.pair_contact_m - dist) / dist
    fx, fy = f * d[:, 0], f * d[:, 1]
    out = load.copy()
    out[:, 0] += np.bincount(net.pair_j, fx, n) - np.bincount(net.pair_i, fx, n)
    out[:, 1] += np.bincount(net.pair_j, fy, n) - np.bincount(net.pair_i, fy, n)
    fw = law.force(net.wall_k, net.wall_overlaps(u))
    out[:, 0] += np.bincount(net.wall_bead, fw * net.wall_normal[:, 0], n)
    out[:, 1] += np.bincount(net.wall_bead, fw * net.wall_normal[:, 1], n)
    return out


def _stiffness(net, law, d0, u, linear_k=None, floor_m=0.0):
    """K = -dF/du (2n x 2n, sparse): each compressed pair's normal stiffness and geometric term, each wall
    contact's normal stiffness. ``linear_k``: springs of these stiffnesses along the t = 0 normals instead.

    Contacts at an overlap below ``floor_m`` (m; open ones too) get the stiffness of that overlap: Hertz's
    stiffness vanishes at zero overlap, so a bead that must press a contact it only touches (a chain bead
    onto a wall it touches at t = 0) would get no Newton step at all; the residual stays exact."""
    from scipy.sparse import coo_matrix

    n = len(u)
    d = d0 + (u[net.pair_j] - u[net.pair_i])
    dist = np.sqrt((d * d).sum(axis=1))
    normal = d / dist[:, None]
    nn = normal[:, :, None] * normal[:, None, :]
    if linear_k is None:
        delta = net.pair_contact_m - dist
        stiff = law.stiffness(net.pair_k, np.maximum(delta, floor_m))
        geometric = law.force(net.pair_k, delta) / dist
        block = stiff[:, None, None] * nn - geometric[:, None, None] * (np.eye(2) - nn)
        wall_stiff = law.stiffness(net.wall_k, np.maximum(net.wall_overlaps(u), floor_m))
    else:
        pair_lin, wall_lin = linear_k
        block = pair_lin[:, None, None] * nn
        wall_stiff = wall_lin
    rows, cols, vals = [], [], []

    def add(a, b, blocks, sign):
        for r in range(2):
            for c in range(2):
                rows.append(2 * a + r)
                cols.append(2 * b + c)
                vals.append(sign * blocks[:, r, c])
    i, j = net.pair_i, net.pair_j
    add(i, i, block, 1.0)
    add(j, j, block, 1.0)
    add(i, j, block, -1.0)
    add(j, i, block, -1.0)
    wn = net.wall_normal
    add(net.wall_bead, net.wall_bead, wall_stiff[:, None, None] * (wn[:, :, None] * wn[:, None, :]), 1.0)
    return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(2 * n, 2 * n)).tocsr()


def _solve(k, rhs):
    """k x = rhs with a tiny diagonal shift: directions no contact holds (a straight chain's y) carry no
    load and stay where they are."""
    from scipy.sparse import identity
    from scipy.sparse.linalg import spsolve

    diag = np.abs(k.diagonal())
    shift = 1e-12 * (diag.max() if diag.size and diag.max() > 0 else 1.0)
    return spsolve((k + shift * identity(k.shape[0], format="csr")).tocsc(), rhs)


def rounding_floor_n(network, law, f0: float) -> float:
    """The net force (N) a bead may feel from rounding alone in the solve: the stiffest contact under F0 times
    the spacing of doubles at a contact's centre distance (the solve reads overlaps off the layout's centre
    offsets plus the small displacements), with a margin of 5 (a force sums several contacts)."""
    k = np.concatenate([network.pair_k, network.wall_k])
    if not k.size:
        return 0.0
    stiffest = float(law.stiffness(k.max(), (f0 / k.max()) ** (2 / 3)))
    distance = float(network.pair_contact_m.max()) if network.n_pairs else 1.0
    return 5.0 * stiffest * float(np.spacing(distance))


def static_state(scene, beads, position: np.ndarray, network, law) -> StaticState:
    """The static equilibrium of ``scene``'s beads (unloaded positions ``position`` (n, 2) m) under its
    precompression, on the contact ``network`` of the unloaded layout; SceneError if there is none.

    It aims at :data:`RESIDUAL_RTOL` of F0 and accepts :data:`ACCEPT_RTOL` of F0, or the rounding floor
    (:func:`rounding_floor_n`) where that is larger: under a small F0 (0.1 N) the forces' rounding, which
    does not shrink with F0, is above 1e-10 F0 however exact the solve.
    """
    f0 = scene.precompression.force_n
    n = len(position)
    load = load_forces(scene, n)
    net = network
    d0 = position[net.pair_j] - position[net.pair_i]
    rounding = rounding_floor_n(net, law, f0)
    target, accept = max(RESIDUAL_RTOL * f0, 0.1 * rounding), max(ACCEPT_RTOL * f0, rounding)
    # start: the network with linear springs of a contact carrying F0, K_lin = (3/2) k^(2/3) F0^(1/3)
    lin = (1.5 * net.pair_k ** (2 / 3) * f0 ** (1 / 3), 1.5 * net.wall_k ** (2 / 3) * f0 ** (1 / 3))
    # a trillionth of a contact's static overlap under F0 (see _stiffness)
    floor = 1e-12 * float((f0 / net.pair_k.max()) ** (2 / 3)) if net.n_pairs else 0.0
    u = np.zeros((n, 2))
    u = u + _solve(_stiffness(net, law, d0, u, lin), load.ravel()).reshape(n, 2)
    residual = _net_force(net, law, d0, u, load)
    size, merit = np.abs(residual).max(), np.sum(residual**2)
    iteration = 0
    for iteration in range(1, MAX_ITERATIONS + 1):
        if size <= target:
            return StaticState(displacement_m=u, residual_n=float(size), iterations=iteration - 1)
        step = _solve(_stiffness(net, law, d0, u, floor_m=floor), residual.ravel()).reshape(n, 2)
        scale = 1.0
        # backtrack on |R|^2, along which Newton's direction always descends (Newton's full step near the solution)
        while True:
            trial = u + scale * step
            r_trial = _net_force(net, law, d0, trial, load)
            m_trial = np.sum(r_trial**2)
            if m_trial < merit or scale < 1e-6:
                break
            scale *= 0.5
        if not m_trial < merit:
            break
        # at the rounding floor (accepted, and the norm no longer falls by a tenth a step): done
        stalled = m_trial > 0.81 * merit and np.abs(r_trial).max() <= accept
        u, residual, size, merit = trial, r_trial, np.abs(r_trial).max(), m_trial
        if stalled:
            return StaticState(displacement_m=u, residual_n=float(size), iterations=iteration)
    if size <= accept:
        return StaticState(displacement_m=u, residual_n=float(size), iterations=iteration)
    worst = int(np.argmax(np.abs(residual).max(axis=1)))
    b = beads[worst]
    raise SceneError(f"the precompression of {f0:g} N has no static equilibrium on this arrangement: after "
                     f"{iteration} Newton steps {bead_name(b)} still feels {size:.3g} N, more than "
                     f"{accept:.2g} N (a bead the load pushes that no contact holds back?)")


def stiffness_matrix(prepared):
    """K = -dF/du (2n x 2n sparse, N/m; rows and columns x0, y0, x1, y1, ...) of a precompressed scene at its
    static state: each pair's normal stiffness (3/2) k delta0^(1/2) along its normal and its geometric term
    -F0/r across it, each wall contact's normal stiffness. The linearized dynamics is M u'' = -K u (the load is
    a constant force, which adds no stiffness). SceneError without a precompression: every contact then sits at
    zero overlap, where Hertz's stiffness vanishes, and the linearization is singular."""
    if prepared.static is None:
        raise SceneError(f"scene {prepared.scene.name!r} has no precompression: its contacts touch at zero overlap, "
                         f"where Hertz's stiffness (3/2) k delta^(1/2) vanishes, so its linearization is singular "
                         f"(no modes); add [precompression] force_n")
    net = prepared.network
    return _stiffness(net, prepared.law, prepared.offsets(net.pair_i, net.pair_j), np.zeros((prepared.n_beads, 2)))

"""How an MPI deck splits its work between ranks: each bead's cost, from the pairs LAMMPS takes as touching.

The beads of a scene touch with zero overlap, so whether LAMMPS evaluates a pair's force is a matter of
rounding, which differs along the box: on 40,001 beads 13,347 pairs touch in the left half and 25,710
in the right (validation/mpi_balance.md). An even split of the box then gives one rank far more work;
decks of :data:`BALANCE_MIN_BEADS` or more beads on several ranks weigh each bead by its cost instead.
"""

from __future__ import annotations

import numpy as np

from ...physics.prepared import PreparedScene, as_prepared

#: The cost, in bead-steps, of a pair that touches at t = 0 against one that does not. From the even
#: split of validation/mpi_balance.md: Pair max - min = 3.16 - 1.97 s for 12,363 more touching pairs
#: over 2,000 steps is 48 ns a pair-step, against 125 ns a bead-step serial (9.97 s / 40,001 / 2,000).
TOUCHING_PAIR_COST = 0.4
#: MPI decks of at least this many beads balance the ranks' work (:func:`bead_costs`). Below it two
#: ranks barely pay (0.6x-1.4x on 59 to 2,999 beads, validation/scaling.md) and moving the cut by a
#: few beads saves nothing measurable, so small decks keep LAMMPS's even split.
BALANCE_MIN_BEADS = 1000


def touching_pairs(scene) -> np.ndarray:
    """Which network pairs of ``scene`` (a Scene or a PreparedScene; bool, in network order) LAMMPS takes as
    touching at t = 0.

    LAMMPS's test is dx^2 + dy^2 + dz^2 < (r_i + r_j)^2 in doubles, with dz = 0 and r = diameter / 2;
    it is repeated here on the data file's doubles.
    """
    prepared = as_prepared(scene)
    net = prepared.network
    x, y, r = prepared.position[:, 0], prepared.position[:, 1], 0.5 * (2.0 * prepared.radius)
    i, j = net.pair_i, net.pair_j
    dx, dy = x[i] - x[j], y[i] - y[j]
    radsum = r[i] + r[j]
    return (dx * dx + dy * dy + 0.0) < radsum * radsum


def bead_costs(scene) -> np.ndarray:
    """Work per bead of a LAMMPS step of ``scene`` (a Scene or a PreparedScene), in bead-steps: 1 plus
    TOUCHING_PAIR_COST / 2 for each network pair of the bead that LAMMPS takes as touching at t = 0
    (:func:`touching_pairs`)."""
    prepared = as_prepared(scene)
    net = prepared.network
    half = 0.5 * TOUCHING_PAIR_COST * touching_pairs(prepared)
    costs = np.ones(prepared.n_beads)
    np.add.at(costs, net.pair_i, half)
    np.add.at(costs, net.pair_j, half)
    return costs


def balanced(prepared: PreparedScene, n_ranks: int) -> bool:
    """Whether a deck of ``prepared`` on ``n_ranks`` ranks balances the ranks' work."""
    return n_ranks > 1 and prepared.n_beads >= BALANCE_MIN_BEADS

"""`granlmp run --np N`: the deck on N MPI ranks (mpiexec and lmp of the wheels) gives the same series."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from granlmp import RunSettings, paper_heterogeneous, paper_homogeneous, two_chain
from granlmp.engines.lammps.balance import BALANCE_MIN_BEADS
from granlmp.errors import InstabilityError
from granlmp import run_lammps

SHORT = RunSettings(tau_end=60.0, frame_every_tau=1.0)
#: tau 170: the leading pulse has reached the right wall of the paper's scenes (peak force at tau 153-168,
#: test_engines_agree), so their transmitted forces are compared where they are not rounding noise.
TO_THE_WALL = RunSettings(tau_end=170.0, frame_every_tau=1.0)


@pytest.mark.parametrize("make, settings", [(paper_homogeneous, TO_THE_WALL), (paper_heterogeneous, TO_THE_WALL),
                                            (lambda: two_chain([("heavy", 500, True)], name="two-chain-500"), SHORT)],
                         ids=["homogeneous", "heterogeneous", "balanced-1499-beads"])
def test_two_ranks_give_the_serial_series(make, settings, tmp_path, lammps_module):
    scene = make()
    one = run_lammps(scene, tmp_path / "one", settings, progress=False)
    two = run_lammps(scene, tmp_path / "two", settings, progress=False, n_ranks=2)
    log = (tmp_path / "two" / "log.lammps").read_text()
    assert "on 2 procs" in log
    # a deck of 1,000 beads or more moves the ranks' cut to balance their work (deck.bead_costs)
    assert ("initial/final imbalance factor" in log) == (len(scene.beads) >= BALANCE_MIN_BEADS)
    assert two.attrs["mpi_ranks"] == 2
    # the ranks sum a bead's forces in another order where the cut runs (and balance moves the cut on big decks),
    # and that rounding grows over the steps: measured 9.1e-11 (vy) on the balanced 1499-bead deck over 6000 steps,
    # 1.2e-16 on the paper's scenes to tau 170. 1e-8 leaves a factor 100 and stays far below Verlet's own error at
    # this dt (3.8e-6 V0 on heavy beads to tau 150, validation/reference.md)
    for name in ("vx", "vy", "ux", "uy", "kinetic_energy", "potential_energy"):
        a, b = getattr(one, name), getattr(two, name)
        scale = np.abs(a).max()
        assert np.abs(a - b).max() <= 1e-8 * scale, name
    if settings is TO_THE_WALL:
        # measured 115 N (homogeneous) and 90 N (heterogeneous) by tau 170, equal on 1 and 2 ranks
        peak = np.abs(one.transmitted_force).max()
        assert peak > 1.0, "the pulse reached the right wall"
        np.testing.assert_allclose(two.transmitted_force, one.transmitted_force, rtol=0, atol=1e-8 * peak)
    # (the 1499-bead chain's pulse is far from its right wall at tau 60: its force is not compared here)


def test_the_guard_stops_an_mpi_run(tmp_path, lammps_module):
    with pytest.raises(InstabilityError, match="kinetic energy reached"):
        run_lammps(paper_homogeneous(), tmp_path / "r", RunSettings(dt_tau=4.0, tau_end=200.0), progress=False,
                   n_ranks=2)
    assert (tmp_path / "r.failed" / "log.lammps").is_file()


@pytest.mark.parametrize("value", ["0", "-2", "1.5", "two"])
def test_bad_rank_counts(tmp_path, value):
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "run", "chain-1d", "--np", value, "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_bead_costs_count_the_pairs_lammps_takes_as_touching():
    """The balance weights repeat LAMMPS's touching test on the data file's doubles: a pair touches when
    dx^2 + dy^2 < (r_i + r_j)^2; the beads of the scene are placed in exact contact, so that is rounding."""
    from granlmp.physics import prepare
    from granlmp.engines.lammps.balance import TOUCHING_PAIR_COST, bead_costs
    from granlmp.engines.lammps.contract import DATA_FILE
    from granlmp.engines.lammps.deck import render_deck

    scene = two_chain([("heavy", 500, True)], name="two-chain-500")
    text = render_deck(scene, SHORT, n_ranks=2).files[DATA_FILE]
    atoms = text.split("Atoms # sphere\n\n", 1)[1].split("\n\nCosts\n\n", 1)
    rows = np.array([[float(v) for v in line.split()] for line in atoms[0].strip().splitlines()])
    costs = np.array([float(line.split()[1]) for line in atoms[1].strip().splitlines()])
    x, y, r = rows[:, 4], rows[:, 5], 0.5 * rows[:, 2]
    net = prepare(scene).network
    touching = 0
    for i, j in zip(net.pair_i, net.pair_j):
        dx, dy = float(x[i] - x[j]), float(y[i] - y[j])
        touching += dx * dx + dy * dy < (float(r[i]) + float(r[j])) ** 2
    assert 0 < touching < net.n_pairs  # rounding makes some, not all, exact contacts touch
    assert costs.sum() == pytest.approx(len(scene.beads) + TOUCHING_PAIR_COST * touching, rel=1e-12)
    np.testing.assert_array_equal(costs, bead_costs(scene))
    assert "Costs" not in render_deck(scene, SHORT).files[DATA_FILE]  # serial decks have no weights

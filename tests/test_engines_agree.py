"""LAMMPS and the reference solver, two independent codes on one scene, give the same forces on the walls.

The reference computes wall forces from its own Hertz law on its own displacements; LAMMPS reports
its wall fixes' per-atom forces, which granlmp turns into compressions by the wall's inward normal. At
dt = 0.01 tau both engines carry an integration error of about 1e-5 of a wall force (measured on these
runs: peak force within 4e-7, arrival within 2e-5 tau, every wall's force within 5e-5 of its largest
value), so the bounds below leave a factor of 20 or more and catch a force off by a per cent.
"""

from __future__ import annotations

import numpy as np
import pytest

from granlmp import RunSettings, preset, run_lammps, run_reference
from granlmp.analysis import compare

#: tau 250 takes the leading pulse to the right wall (peak at tau 153-168 on the presets) and past it.
SETTINGS = RunSettings(tau_end=250.0, frame_every_tau=0.5)


@pytest.fixture(scope="module", params=["paper-homogeneous", "paper-heterogeneous", "chain-1d"])
def both(request, lammps_module):
    scene = preset(request.param)
    return (scene, run_lammps(scene, None, SETTINGS, progress=False),
            run_reference(scene, None, SETTINGS, method="rk4"))


def test_peak_transmitted_force_and_its_arrival_agree(both):
    scene, lammps, reference = both
    c = compare(lammps, reference)
    # validation/REPORT.md: 90.2 N (het), 115.6 N (hom), 307.8 N (1D); before arrival the force is ~5e-15 N
    assert c.peak_force_b_n > 50.0, "the pulse reached the right wall"
    assert abs(c.peak_force_rel_error) < 1e-5
    assert abs(c.arrival_shift_tau) < 1e-3


def test_every_walls_force_agrees_in_size_and_sign(both):
    scene, lammps, reference = both
    assert list(lammps.wall_force) == list(reference.wall_force) == list(scene.walls)
    for wall in scene.walls:
        a, b = lammps.wall_force[wall], reference.wall_force[wall]
        scale = np.abs(b).max()
        # measured to tau 250: bottom 47 N, top 52 N, right 90-308 N (validation/REPORT.md: 90.2, 115.6, 307.8 N
        # transmitted); an untouched wall carries ~5e-15 N of rounding
        assert scale > 1.0, f"the {wall} wall is pushed on"
        # compression is positive: a wall can push a bead away, never pull it. Checked on LAMMPS's fix forces;
        # the reference's are k max(delta, 0)^1.5 and cannot be negative by construction
        assert a.min() >= 0.0, wall
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-3 * scale, err_msg=wall)


def test_transmitted_force_is_the_right_walls_force_on_the_struck_chains_last_bead(both):
    scene, lammps, reference = both
    last = scene.bead_position(scene.excitation.chain, scene.layout.beads_per_chain)
    for series in (lammps, reference):
        np.testing.assert_array_equal(series.transmitted_force, series.wall_force["right"][:, last])

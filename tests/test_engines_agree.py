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

from granlmp import RunSettings, channel, preset, run_lammps, run_reference
from granlmp.analysis import compare

#: tau 250 takes the leading pulse to the right wall (peak at tau 153-168 on the presets) and past it.
SETTINGS = RunSettings(tau_end=250.0, frame_every_tau=0.5)


def three_chains():
    """Three coupled chains of 20 heavy beads, the middle one struck (SPEC sec. 5): two coupling rows."""
    return channel([("heavy", 20, True)], 3, struck_chain=2, name="three-chains")


SCENES = {"paper-homogeneous": lambda: preset("paper-homogeneous"),
          "paper-heterogeneous": lambda: preset("paper-heterogeneous"), "chain-1d": lambda: preset("chain-1d"),
          "three-chains": three_chains}


@pytest.fixture(scope="module", params=list(SCENES))
def both(request, lammps_module):
    scene = SCENES[request.param]()
    return (scene, run_lammps(scene, None, SETTINGS, progress=False),
            run_reference(scene, None, SETTINGS, method="rk4"))


def test_peak_transmitted_force_and_its_arrival_agree(both):
    scene, lammps, reference = both
    c = compare(lammps, reference)
    # validation/REPORT.md: 90.2 N (het), 115.6 N (hom), 307.8 N (1D); three chains 82.1 N (measured, both
    # engines); before arrival the force is ~5e-15 N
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
    last = scene.bead_position(scene.excitation.chain, scene.layout.chain_length(scene.excitation.chain))
    for series in (lammps, reference):
        np.testing.assert_array_equal(series.transmitted_force, series.wall_force["right"][:, last])


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_three_chains_struck_in_the_middle_are_mirror_images(lammps_module, engine):
    """Struck on the middle chain, the scene is symmetric about it: chains 1 and 3 move alike (vx equal, vy
    opposite), the middle chain not at all across. Rounding breaks the symmetry and the dynamics amplify it:
    measured to tau 250, chains 1 and 3 differ by up to 1.1e-9 V0 (LAMMPS; its SI y coordinates round unlike)
    and 1.4e-10 V0 (RK4), the wall forces by 3.5e-9 and 2.8e-10 of the largest. One row of coupling beads
    1e-6 smaller than its gaps makes chains 1 and 3 differ by 0.04 V0 (tried)."""
    scene = three_chains()
    series = (run_lammps(scene, None, SETTINGS, progress=False) if engine == "lammps"
              else run_reference(scene, None, SETTINGS, method="rk4"))
    p = series.prepared
    one, three, middle = (p.chain_columns(c) for c in (1, 3, 2))
    v0 = series.v0_m_s
    assert np.abs(series.vx[:, one]).max() > 0.1 * v0   # the outer chains are reached
    np.testing.assert_allclose(series.vx[:, one], series.vx[:, three], rtol=0, atol=1e-8 * v0)
    np.testing.assert_allclose(series.vy[:, one], -series.vy[:, three], rtol=0, atol=1e-8 * v0)
    assert np.abs(series.vy[:, middle]).max() < 1e-8 * v0
    np.testing.assert_allclose(series.wall_force["bottom"].sum(axis=1), series.wall_force["top"].sum(axis=1),
                               rtol=0, atol=1e-7 * np.abs(series.wall_force["top"]).max())


def _verlet_scenes():
    from granlmp import Damping, Precompression, hexagonal_strip, with_striker, chain_1d

    het = preset("paper-heterogeneous")
    return {"paper-homogeneous": lambda: preset("paper-homogeneous"), "paper-heterogeneous": lambda: het,
            "chain-1d": lambda: preset("chain-1d"),
            "damped-restitution": lambda: het.with_changes(damping=(Damping(("steel", "steel"), "coeff_restitution",
                                                                            0.8),)),
            "damped-viscoelastic": lambda: preset("paper-homogeneous").with_changes(
                damping=(Damping(("steel", "steel"), "viscoelastic", 2e7),)),
            "precompressed": lambda: het.with_changes(precompression=Precompression(10.0)),
            "hexagonal": lambda: hexagonal_strip(5, 16),
            "striker": lambda: with_striker(chain_1d(20), "heavy", gap_m=1e-4)}


@pytest.mark.parametrize("name", list(_verlet_scenes()))
def test_the_reference_s_velocity_verlet_is_lammps_s_trajectory(lammps_module, name):
    """The reference's velocity Verlet at LAMMPS's dt steps the same equations as LAMMPS's fix nve (with the
    half-step velocities in a damped force, as LAMMPS): the two trajectories differ by rounding only
    (dimensionless against SI coordinates), amplified by the dynamics. That checks each deck against the
    equations apart from any integration error: the damping models, the static state and its load, the strip's
    walls, the striker. Measured to tau 100: 4.7e-9, 5.6e-9, 2.2e-10 V0 on the presets; 2.8e-9, 1.7e-9, 1.4e-9,
    9.6e-10, 2.7e-10 on the others (4.6e-10 or less to tau 50). The integration error itself is 1e-5 V0 at this
    dt (1e-3 on damped scenes, validation/general_systems.md), so a Verlet step or a force written wrong shows."""
    scene = _verlet_scenes()[name]()
    settings = RunSettings(tau_end=100.0, frame_every_tau=0.5)
    lmp = run_lammps(scene, None, settings, progress=False)
    verlet = run_reference(scene, None, settings, method="verlet")
    dv = np.hypot(lmp.vx - verlet.vx, lmp.vy - verlet.vy) / lmp.v0_m_s
    assert dv.max() < 2e-8
    assert dv[lmp.tau <= 50].max() < 1e-9

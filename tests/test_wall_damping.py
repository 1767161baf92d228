"""A wall of another material than its beads takes the damping of the pair (bead material, wall material).

The expected number is the coefficient of restitution that pair's [[damping]] prescribes: a coeff_restitution
contact returns a bead that hits it at V0 with e V0, at any speed (granlmp.physics.damping, LAMMPS's
pair_style granular documentation); the (bead, bead) entry of the same scene prescribes another e, which the
wall contact must not take.
"""

from __future__ import annotations

import pytest

import granlmp
from granlmp import RunSettings
from granlmp.model import STEEL, Material
from granlmp.model.dissipation import Damping

E_WALL = 0.6    # steel on carbide
E_BEADS = 0.9   # steel on steel (no such contact here: it must not reach the wall)
#: tests/test_dissipation.py's bound on a coeff_restitution collision at dt = 0.002 tau (LAMMPS 1e-5 off).
E_TOL = 5e-5


def _bead_on_a_carbide_wall():
    """One steel bead touching the right wall, of tungsten carbide, struck towards it at V0."""
    carbide = Material("carbide", 600e9, 0.22, 15600.0)
    return granlmp.chain_1d(1, walls=("right",)).with_changes(
        materials=(STEEL, carbide), wall_material="carbide",
        damping=(Damping(("steel", "carbide"), "coeff_restitution", E_WALL),
                 Damping(("steel", "steel"), "coeff_restitution", E_BEADS)))


def test_the_wall_fix_carries_the_bead_wall_coefficient():
    """The coefficient LAMMPS's wall/gran contact law gets: the (steel, carbide) e, in its damping model."""
    from granlmp.engines.lammps.deck import render_deck

    deck = render_deck(_bead_on_a_carbide_wall(), RunSettings(tau_end=1.0, dt_tau=0.01))
    (fix,) = [w for w in deck.wall_fixes if w.name == "right"]
    assert float(fix.damp) == E_WALL, fix
    assert fix.damping.split() == ["damping", "coeff_restitution"], fix


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_a_bead_bounces_off_a_wall_of_another_material_with_that_pairs_restitution(lammps_module, engine):
    series = granlmp.get_engine(engine).run(_bead_on_a_carbide_wall(), None,
                                            RunSettings(tau_end=30.0, dt_tau=0.002, frame_every_tau=0.5))
    assert series.wall_energy[-1].max() == 0.0                  # off the wall again
    assert series.vx[-1, 0] / series.v0_m_s == pytest.approx(-E_WALL, abs=E_TOL)

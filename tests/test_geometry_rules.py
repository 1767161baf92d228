"""Where beads are placed and when they touch: a striker of another radius, the touching tolerance, a coupling
bead where two chains' coupled segments share one gap.

Expected numbers are geometry written here: touching spheres' centres are R_i + R_j apart; the touching
tolerance is a relative 1e-9 of the radius sum (granlmp.physics.network, README); the paper's square gap of
four R1 beads holds a coupling bead of radius (sqrt 2 - 1) R1 at its centre (SPEC sec. 2).
"""

from __future__ import annotations

import math

import pytest

import granlmp
from granlmp.model import BeadKind, ROLE_COUPLING, ROLE_STRIKER

R1 = 0.0125


def test_a_striker_of_another_radius_is_a_touching_line_at_its_gap():
    """Three small beads (R_s = 4 mm) strike a heavy bead (R_t = R1) from a gap g = 2 mm along -x: the first
    centre is R_t + g + R_s before the target's, each next one 2 R_s (touching) behind it, so bead n sits at
    x_t - (R_t + g + R_s + 2 (n - 1) R_s). (Spacing them R_s + R_t would leave gaps between them.)"""
    r_s, gap = 0.004, 0.002
    scene = granlmp.with_striker(granlmp.chain_1d(3), BeadKind("small", r_s, "steel"), count=3, gap_m=gap)
    target = next(b for b in scene.beads if (b.chain, b.index) == (1, 1))
    striker = sorted((b for b in scene.beads if b.role == ROLE_STRIKER), key=lambda b: b.index)
    assert len(striker) == 3
    for n, b in enumerate(striker, start=1):
        assert b.x_m == pytest.approx(target.x_m - (R1 + gap + r_s + 2 * (n - 1) * r_s), abs=1e-15), (n, b.x_m)
        assert b.y_m == target.y_m
    # the centre distances themselves: the gap's, then touching
    assert target.x_m - striker[0].x_m == pytest.approx(R1 + gap + r_s, rel=1e-12)
    for a, b in zip(striker, striker[1:]):
        assert a.x_m - b.x_m == pytest.approx(2 * r_s, rel=1e-12), (a.index, b.index, a.x_m - b.x_m)


def _kinds():
    return (BeadKind("heavy", R1, "steel"),)


def _three(third_x):
    """Heavy beads at x = R1, 3 R1 (touching) and ``third_x``, the right wall at the third's far side."""
    return granlmp.bead_list([(R1, R1, "heavy"), (3 * R1, R1, "heavy"), (third_x, R1, "heavy")], kinds=_kinds(),
                             walls=("right",))


def test_beads_ten_touching_tolerances_apart_are_apart():
    """The tolerance is 1e-9 of the radius sum 2 R1: a third bead 1e-8 of 2 R1 (ten tolerances) beyond the
    second is apart, not a contact (it touches only its wall); the first two, exactly 2 R1 apart, touch."""
    p = granlmp.prepare(_three(5 * R1 + 1e-8 * 2 * R1))
    pairs = set(zip(p.network.pair_i.tolist(), p.network.pair_j.tolist()))
    assert pairs == {(0, 1)}, pairs
    assert p.network.wall_bead.tolist() == [2]
    # and a gap of a tenth of the tolerance is touching
    p = granlmp.prepare(_three(5 * R1 + 1e-10 * 2 * R1))
    assert set(zip(p.network.pair_i.tolist(), p.network.pair_j.tolist())) == {(0, 1), (1, 2)}


def test_beads_overlapping_by_ten_touching_tolerances_are_refused():
    """An overlap of 1e-8 of the radius sum, ten times the tolerance, is an overlap: refused at preparation."""
    with pytest.raises(granlmp.SceneError, match="overlap"):
        granlmp.prepare(_three(5 * R1 - 1e-8 * 2 * R1))


def test_a_coupled_overlap_of_one_gap_gets_one_coupling_bead():
    """Chain 1 is coupled over its beads 1-3 (gaps 1-2 and 2-3), chain 2 over its beads 2-6 (gaps 2-3 ...
    5-6): both are coupled in exactly one gap, between beads 2 and 3, a square of four R1 beads centred at
    (4 R1, 2 R1) (chain beads at x = R1, 3 R1, 5 R1, chains at y = R1 and 3 R1). One coupling bead sits
    there, touching all four: its centre is sqrt 2 R1 from theirs, R1 + (sqrt 2 - 1) R1."""
    scene = granlmp.channel([[("heavy", 3, True), ("heavy", 3, False)],
                             [("heavy", 1, False), ("heavy", 5, True)]], chains=2)
    coupling = [b for b in scene.beads if b.role == ROLE_COUPLING]
    assert len(coupling) == 1, coupling
    (c,) = coupling
    assert c.x_m == pytest.approx(4 * R1, rel=1e-12) and c.y_m == pytest.approx(2 * R1, rel=1e-12)
    assert c.radius_m == pytest.approx((math.sqrt(2) - 1) * R1, rel=1e-12)
    p = granlmp.prepare(scene)
    at = scene.beads.index(c)
    neighbours = set()
    for i, j in zip(p.network.pair_i.tolist(), p.network.pair_j.tolist()):
        if at in (i, j):
            other = scene.beads[j if i == at else i]
            neighbours.add((other.chain, other.index))
    assert neighbours == {(1, 2), (1, 3), (2, 2), (2, 3)}

"""The contact network of the presets: counts, and coefficients against eqs. 2-3 written out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlmp.model import BeadKind, ChannelLayout, Excitation, Material, Scene, Segment, preset
from granlmp.physics import prepare


E, NU, R1 = 193e9, 0.3, 0.0125
R2 = (math.sqrt(2) - 1) * R1
R3 = R1 / 2


def k_pair(ra, rb, ea=E, nua=NU, eb=E, nub=NU):
    # eq. 2, written out
    return 4 / 3 * ea * eb / (ea * (1 - nub**2) + eb * (1 - nua**2)) * math.sqrt(ra * rb / (ra + rb))


def k_wall(r, e=E, nu=NU):
    # eq. 3 with the wall of the bead's material: R_s2 -> infinity
    return 4 / 3 * e * e / (e * (1 - nu**2) + e * (1 - nu**2)) * math.sqrt(r)


def kinds_of(scene, net):
    beads = scene.beads
    return [tuple(sorted((beads[i].kind, beads[j].kind))) for i, j in zip(net.pair_i, net.pair_j)]


def test_homogeneous_network():
    scene = preset("paper-homogeneous")
    net = prepare(scene).network
    # 2 x 19 along the chains, 20 between them, 4 per coupling bead; 20 + 20 + 2 wall contacts
    assert net.n_pairs == 38 + 20 + 4 * 19 == 134
    assert net.n_wall_contacts == 42
    kinds = kinds_of(scene, net)
    assert kinds.count(("heavy", "heavy")) == 58 and kinds.count(("coupling", "heavy")) == 76
    for (a, b), k in zip(kinds, net.pair_k):
        expected = k_pair(R1, R1) if a == b else k_pair(R1, R2)
        assert k == pytest.approx(expected, rel=1e-13)
    assert net.wall_k == pytest.approx(np.full(42, k_wall(R1)), rel=1e-13)
    # the sqrt(2) of the paper's appendix (SPEC sec. 2): the code's wall over heavy-heavy coefficient for equal beads
    heavy_heavy = kinds.index(("heavy", "heavy"))
    assert net.wall_k[0] / net.pair_k[heavy_heavy] == pytest.approx(math.sqrt(2), rel=1e-13)
    names = [net.wall_names[w] for w in net.wall_index]
    assert names.count("bottom") == 20 and names.count("top") == 20 and names.count("right") == 2
    # the struck bead's contacts: its successor, the bead above it, coupling bead 1, the bottom wall
    first = scene.bead_position(1, 1)
    partners = {(scene.beads[j if i == first else i].chain, scene.beads[j if i == first else i].index)
                for i, j in zip(net.pair_i, net.pair_j) if first in (i, j)}
    assert partners == {(1, 2), (2, 1), (3, 1)}


def test_heterogeneous_network():
    scene = preset("paper-heterogeneous")
    net = prepare(scene).network
    kinds = kinds_of(scene, net)
    # along each chain: 6 heavy-heavy, heavy-light, 5 light-light, light-heavy, 9 heavy-heavy
    assert kinds.count(("heavy", "light")) == 4
    assert kinds.count(("light", "light")) == 10
    assert kinds.count(("heavy", "heavy")) == 2 * 15 + 17  # along chains + heavy pairs across
    # coupling beads in the gaps of N1 = 7 and N4 = 5: (6 + 4) beads x 4 heavy partners
    assert kinds.count(("coupling", "heavy")) == 40
    # 101 = 4 + 10 + 47 + 40; walls: the 7 + 5 + 5 = 17 heavy beads of each chain on bottom/top (light beads touch
    # none) + the 2 last beads on the right
    assert net.n_pairs == 4 + 10 + 47 + 40 == 101 and net.n_wall_contacts == 2 * 17 + 2
    for (a, b), k in zip(kinds, net.pair_k):
        r = {"heavy": R1, "light": R3, "coupling": R2}
        assert k == pytest.approx(k_pair(r[a], r[b]), rel=1e-13)
    # light beads touch neither the walls nor the other chain
    light = {n for n, b in enumerate(scene.beads) if b.kind == "light"}
    assert not light & set(net.wall_bead.tolist())


def test_chain_network():
    scene = preset("chain-1d")
    net = prepare(scene).network
    assert net.n_pairs == 19 and net.n_wall_contacts == 1
    assert scene.beads[net.wall_bead[0]].index == 20


def test_two_materials():
    soft = Material("soft", 70e9, 0.33, 2700.0)
    scene = Scene(name="mixed", materials=(Material("steel", E, NU, 7930.0), soft),
                  kinds=(BeadKind("heavy", R1, "steel"), BeadKind("light", R3, "soft")),
                  layout=ChannelLayout((Segment("heavy", 2), Segment("light", 2)), chains=1), walls=("right",),
                  wall_material="steel", excitation=Excitation(v0_bar=1e-4))
    net = prepare(scene).network
    assert net.pair_k[1] == pytest.approx(k_pair(R1, R3, E, NU, 70e9, 0.33), rel=1e-13)
    expected_wall = 4 / 3 * E * 70e9 / (E * (1 - 0.33**2) + 70e9 * (1 - NU**2)) * math.sqrt(R3)
    assert net.wall_k[0] == pytest.approx(expected_wall, rel=1e-13)


def test_overlaps_from_displacements_keep_precision():
    scene = preset("paper-homogeneous")
    net = prepare(scene).network
    pos = np.array([[b.x_m, b.y_m] for b in scene.beads])
    u = np.zeros_like(pos)
    last = scene.bead_position(1, 20)
    u[last, 0] = 1e-9  # a nanometre into the right wall, 0.5 m from the origin
    right = np.flatnonzero((net.wall_bead == last) & (net.wall_normal[:, 0] < 0))[0]
    # rel 1e-6: the t = 0 gap is rounding of positions near 0.5 m, a few ulp(0.5) = 1.1e-16 m (measured 4.5e-17 m,
    # 4.5e-8 of the nanometre); float32 positions (6e-8 m of rounding at 0.5 m, SPEC sec. 3) would lose it entirely
    assert net.wall_overlaps(u)[right] == pytest.approx(1e-9, rel=1e-6)
    delta = net.pair_overlaps(pos, u)
    untouched = (net.pair_i != last) & (net.pair_j != last)
    # just-touching contacts: the overlap is rounding of 0.025 m distances (measured 3.5e-17 m); float32 would
    # give ~6e-8 m
    assert np.abs(delta[untouched]).max() < 1e-15


def test_contact_outside_the_network_is_reported():
    """Energies cover the t = 0 network; a pair that closes later must not pass silently."""
    from granlmp.engines.motion import series_from_motion

    scene = preset("paper-heterogeneous")
    n, frames = len(scene.beads), 3
    zeros = np.zeros((frames, n))
    uy = zeros.copy()
    uy[-1, scene.bead_position(2, 10)] = -1.1 * R1  # light bead of chain 2 pushed onto its partner in chain 1
    with pytest.warns(RuntimeWarning, match="came into contact"):
        series = series_from_motion(prepare(scene), "synthetic", 1e-7, 1, np.arange(frames) * 1e-7, zeros, zeros,
                                    zeros, uy, wall_force={})
    assert series.attrs["contacts_outside_network"] >= 1


def test_motion_energies_do_not_depend_on_blocks_threads_or_order():
    """Energies of frames computed piece by piece (as the dump follower does), on threads, or again after a
    piece was done twice, are the whole computation's bit for bit."""
    from granlmp.physics.energies import MotionEnergies, motion_energies

    p = prepare(preset("paper-heterogeneous"))
    rng = np.random.default_rng(3)
    n_frames, n = 60, p.n_beads
    ux, uy = (rng.uniform(-1, 1, (n_frames, n)) * 2e-6 for _ in range(2))
    whole = motion_energies(p, ux, uy, threads=1)
    assert whole[0].max() > 0 and whole[1].max() > 0  # contacts overlap: the numbers are not all zero
    tiny = MotionEnergies(p, n_frames, block_elements=1)   # one frame a block
    for upto in (1, 7, 8, 30, n_frames):
        tiny.extend(ux, uy, upto, threads=2)
    again = MotionEnergies(p, n_frames)
    again.extend(ux, uy, 40)
    again.done = 20          # as if the last extend had failed half-way: those frames are computed again
    again.extend(ux, uy, n_frames)
    for other in (motion_energies(p, ux, uy, threads=2, block_elements=100), tiny.result(), again.result()):
        for a, b in zip(whole, other):
            assert a.tobytes() == b.tobytes()

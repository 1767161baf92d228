"""General 2D systems (SPEC sec. 5): hexagonal strips, bead lists, intruders, impact vectors and strikers.

Expected numbers come from the geometry (contact counts of a close-packed strip), from identities between
two descriptions of one physical system (a touching striker of the chain's mass is the chain's first bead;
a striker a gap g away arrives g / V0 later), and from binary collisions (momentum and energy
conservation: equal beads swap their velocities; a striker m_s on a free bead m leaves at
(m_s - m) / (m_s + m) V0 and sends it off at 2 m_s / (m_s + m) V0).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import granlmp
from granlmp import RunSettings, SceneError, prepare, run_lammps, run_reference
from granlmp.model import BeadKind, Excitation, Material, Scene, Striker, Struck
from granlmp.model.layouts import ROLE_STRIKER, HexagonalLayout, Intruder, ListedLayout

R1 = granlmp.model.PAPER_R1_M
SQRT3 = math.sqrt(3.0)


def run(engine, scene, settings):
    if engine == "lammps":
        return run_lammps(scene, None, settings, progress=False)
    return run_reference(scene, None, settings, method="rk4")


# ----- hexagonal strips
def test_hexagonal_strip_contacts_are_the_close_packing():
    """M rows of n beads: n - 1 pairs in a row, 2 n - 1 between neighbouring rows (each bead of the upper
    row sits on two of the lower one, but the row's end beads on one); an inner bead touches six."""
    rows, n = 5, 10
    p = prepare(granlmp.hexagonal_strip(rows, n))
    net = p.network
    assert p.n_beads == rows * n
    assert net.n_pairs == rows * (n - 1) + (rows - 1) * (2 * n - 1)
    degree = np.bincount(np.r_[net.pair_i, net.pair_j], minlength=p.n_beads).reshape(rows, n)
    assert (degree[1:-1, 1:-1] == 6).all()
    # the pairs between rows are at 60 degrees: |dy| = sqrt(3) R, |dx| = R
    d = p.position[net.pair_j] - p.position[net.pair_i]
    across = np.abs(d[:, 1]) > 0.5 * R1
    np.testing.assert_allclose(np.abs(d[across]), [[R1, SQRT3 * R1]] * int(across.sum()), rtol=1e-12)
    # walls: rows 1 and M on bottom and top (y = 0 and (2 + (M - 1) sqrt 3) R); the right wall at x = (2 n + 1) R
    # touches the shifted rows 2 and 4 only
    walls = dict(zip(p.scene.walls, p.walls))
    assert walls["top"].position_m == pytest.approx((2 + (rows - 1) * SQRT3) * R1, rel=1e-15)
    assert walls["right"].position_m == pytest.approx((2 * n + 1) * R1, rel=1e-15)
    on_right = net.wall_bead[np.array(net.wall_names)[net.wall_index] == "right"]
    assert sorted(p.chain[on_right]) == [2, 4]
    assert sorted(p.chain[p.transmitting_beads]) == [2, 4]
    assert np.sum(np.array(net.wall_names)[net.wall_index] == "bottom") == n


def test_hexagonal_rows_of_their_own_lengths_and_a_mirror_axis_only_when_symmetric():
    layout = HexagonalLayout(rows=3, per_row=(4, 3, 4))
    scene = granlmp.hexagonal_strip(3, (4, 3, 4))
    # rows 1 and 3 end at 8 R, row 2 (shifted) at 7 R: the right wall touches rows 1 and 3
    assert sorted(layout.transmitting_sites(2)) == [(1, 4), (3, 4)]
    assert layout.axis_y_m(scene) is None          # rows of their own lengths: no claim of symmetry
    assert granlmp.hexagonal_strip(5, 8).layout.axis_y_m(granlmp.hexagonal_strip(5, 8)) == \
        pytest.approx((1 + 2 * SQRT3) * R1)
    assert granlmp.hexagonal_strip(4, 8).layout.axis_y_m(granlmp.hexagonal_strip(4, 8)) is None


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_hexagonal_strip_struck_on_its_axis_is_symmetric_about_it(lammps_module, engine):
    """Five rows struck on the middle row along +x: rows k and 6 - k move as mirror images (vx equal, vy
    opposite), the middle row not at all across. Rounding breaks the symmetry a little (measured to tau 60:
    3e-11 V0 in LAMMPS, whose y coordinates of mirrored rows round unlike, 1e-12 in RK4); an impact tilted
    by 1e-3 rad breaks it by 1.4e-3 V0 in both (tried)."""
    scene = granlmp.hexagonal_strip(5, 12)
    series = run(engine, scene, RunSettings(tau_end=60.0, frame_every_tau=0.5))
    p, v0 = series.prepared, series.v0_m_s
    assert np.abs(series.vx[:, p.chain_columns(1)]).max() > 0.05 * v0    # the wave reaches the outer rows
    for k in (1, 2):
        a, b = p.chain_columns(k), p.chain_columns(6 - k)
        np.testing.assert_allclose(series.vx[:, a], series.vx[:, b], rtol=0, atol=1e-8 * v0)
        np.testing.assert_allclose(series.vy[:, a], -series.vy[:, b], rtol=0, atol=1e-8 * v0)
    assert np.abs(series.vy[:, p.chain_columns(3)]).max() < 1e-8 * v0
    np.testing.assert_allclose(series.wall_force["bottom"].sum(axis=1), series.wall_force["top"].sum(axis=1),
                               rtol=0, atol=1e-7 * np.abs(series.wall_force["top"]).max())


# ----- bead lists
def _kinds():
    return (BeadKind("heavy", R1, "steel"), BeadKind("small", 0.5 * R1, "steel"))


def test_a_bead_list_finds_its_contacts_by_touching():
    """A square of four beads (diagonal pairs apart) with a small bead touching the right one: 4 + 1 pairs."""
    beads = [(R1, R1, "heavy"), (3 * R1, R1, "heavy"), (R1, 3 * R1, "heavy", 2), (3 * R1, 3 * R1, "heavy", 2),
             (4.5 * R1, R1, "small")]
    scene = granlmp.bead_list(beads, kinds=_kinds(), walls=("left", "bottom"))
    p = prepare(scene)
    pairs = sorted(zip(p.network.pair_i.tolist(), p.network.pair_j.tolist()))
    assert pairs == [(0, 1), (0, 2), (1, 3), (1, 4), (2, 3)]
    assert [(b.chain, b.index) for b in p.beads] == [(1, 1), (1, 2), (2, 1), (2, 2), (1, 3)]
    walls = dict(zip(scene.walls, p.walls))
    assert walls["left"].position_m == 0.0 and walls["bottom"].position_m == 0.0
    assert Scene.from_toml(scene.to_toml()) == scene


def test_a_bead_list_from_csv(tmp_path):
    (tmp_path / "beads.csv").write_text(f"x_m,y_m,kind,chain\n{R1!r},{R1!r},heavy,1\n{3 * R1!r},{R1!r},heavy,1\n")
    scene_file = tmp_path / "two.toml"
    data = granlmp.bead_list([(R1, R1, "heavy"), (3 * R1, R1, "heavy")], kinds=_kinds()[:1]).to_dict()
    data["layout"] = {"type": "beads", "file": "beads.csv"}
    import tomli_w
    scene_file.write_text(tomli_w.dumps(data))
    scene, _ = granlmp.load(scene_file)
    assert isinstance(scene.layout, ListedLayout)
    assert [(b.x_m, b.y_m) for b in scene.beads] == [(R1, R1), (3 * R1, R1)]
    assert "beads.csv" not in scene.to_toml()      # the scene holds its beads itself


def test_a_bead_list_refuses_overlaps_and_floating_beads_by_name():
    with pytest.raises(SceneError, match=r"overlap at t = 0: chain 1 bead 1 and chain 1 bead 2 by 1e-06 m.*significant"):
        prepare(granlmp.bead_list([(R1, R1, "heavy"), (3 * R1 - 1e-6, R1, "heavy")], kinds=_kinds()))
    with pytest.raises(SceneError, match=r"chain 1 bead 3 \(heavy, at x = 0.1 m.*float free"):
        prepare(granlmp.bead_list([(R1, R1, "heavy"), (3 * R1, R1, "heavy"), (0.1, R1, "heavy")], kinds=_kinds()))


# ----- intruders
def test_an_intruder_in_a_chain_closes_the_chain_up():
    """A light bead (R1 / 2) at site 5 of a 10-bead chain: the beads after it are R1 nearer the struck end,
    all ten still touch (9 pairs), and the right wall is at 19 R1."""
    scene = granlmp.chain_1d(10).with_changes(
        kinds=(BeadKind("heavy", R1, "steel"), BeadKind("light", 0.5 * R1, "steel")),
        layout=granlmp.ChannelLayout(segments=(granlmp.Segment("heavy", 10),), chains=1,
                                     intruders=(Intruder(1, 5, "light"),)))
    p = prepare(scene)
    assert [b.kind for b in p.beads].count("light") == 1 and p.beads[4].kind == "light"
    assert p.beads[5].x_m == pytest.approx(10 * R1)     # 4 heavy, the light one, then the sixth's centre
    assert p.network.n_pairs == 9
    assert p.walls[0].position_m == pytest.approx(19 * R1)
    assert Scene.from_toml(scene.to_toml()) == scene


def test_intruders_that_cannot_sit_at_their_site_are_refused():
    heavy_glass = Material("glass", 63e9, 0.2, 2500.0)
    kinds = (BeadKind("heavy", R1, "steel"), BeadKind("glass", R1, "glass"), BeadKind("small", 0.9 * R1, "steel"))
    hexa = granlmp.hexagonal_strip(3, 6)
    ok = hexa.with_changes(materials=hexa.materials + (heavy_glass,), kinds=kinds,
                           layout=HexagonalLayout(3, 6, intruders=(Intruder(2, 3, "glass"),)))
    assert prepare(ok).beads[6 + 2].kind == "glass"
    with pytest.raises(SceneError, match="would float free of its neighbours"):
        ok.with_changes(layout=HexagonalLayout(3, 6, intruders=(Intruder(2, 3, "small"),)))
    with pytest.raises(SceneError, match="intruder at chain 4 bead 1: the layout has no such site"):
        ok.with_changes(layout=HexagonalLayout(3, 6, intruders=(Intruder(4, 1, "glass"),)))
    paper = granlmp.preset("paper-homogeneous")
    with pytest.raises(SceneError, match="is in a coupled segment"):
        paper.with_changes(kinds=paper.kinds + (BeadKind("small", 0.9 * R1, "steel"),),
                           layout=granlmp.ChannelLayout(paper.layout.segments, 2, coupling_kind="coupling",
                                                        intruders=(Intruder(1, 4, "small"),)))


# ----- impacts
def test_several_struck_beads_with_velocity_vectors_round_trip():
    exc = Excitation(chain=1, index=1, v0_bar=1e-4, direction=(3.0, 4.0), also=(Struck(1, 2, (-1.0, 0.5)),))
    assert exc.direction == (0.6, 0.8)
    scene = granlmp.chain_1d(4, walls=()).with_changes(excitation=exc)
    p = prepare(scene)
    np.testing.assert_array_equal(p.initial_velocity_v0[:2], [[0.6, 0.8], [-1.0, 0.5]])
    assert p.impact_energy_j == pytest.approx(0.5 * p.mass[0] * p.scene.v0_m_s**2 * (1 + 1.25))
    assert Scene.from_toml(scene.to_toml()) == scene
    deck = granlmp.render_deck(p).files["in.granlmp"]
    assert f"set             atom 2 vx {-p.scene.v0_m_s!r} vy {0.5 * p.scene.v0_m_s!r}" in deck


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_two_equal_beads_meeting_head_on_swap_velocities(lammps_module, engine):
    """Two free equal beads closing at V0 each: after the elastic collision each leaves with the other's
    velocity (momentum and energy conservation). The Hertz contact lasts about 3 tau at 2 V0."""
    scene = granlmp.chain_1d(2, walls=()).with_changes(
        excitation=Excitation(v0_bar=1e-4, also=(Struck(1, 2, (-1.0, 0.0)),)))
    series = run(engine, scene, RunSettings(tau_end=20.0, dt_tau=0.002, frame_every_tau=1.0))
    v0 = series.v0_m_s
    np.testing.assert_allclose(series.vx[-1] / v0, [-1.0, 1.0], atol=1e-6)
    assert np.abs(series.vy[-1]).max() == 0.0


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_an_oblique_impact_keeps_its_component_along_the_channel(lammps_module, engine):
    """A lone bead between the bottom and top walls, struck at 30 degrees: the walls (normal y) never push
    along x, so vx stays V0 cos 30 to rounding, while vy bounces between the walls with the energy kept."""
    scene = granlmp.channel([("heavy", 1)], 1, walls=("bottom", "top")).with_changes(
        excitation=Excitation(v0_bar=1e-4, direction=(math.cos(math.pi / 6), math.sin(math.pi / 6))))
    series = run(engine, scene, RunSettings(tau_end=20.0, dt_tau=0.002, frame_every_tau=0.5))
    v0 = series.v0_m_s
    np.testing.assert_allclose(series.vx[:, 0] / v0, math.cos(math.pi / 6), rtol=0, atol=1e-12)
    assert np.abs(series.vy[:, 0]).max() == pytest.approx(0.5 * v0, rel=1e-9)
    assert series.vy[:, 0].min() < -0.4 * v0                  # it has bounced
    assert np.abs(series.total_energy / series.total_energy[0] - 1).max() < 1e-6


# ----- strikers
def test_a_striker_sits_before_its_target_at_its_gap():
    scene = granlmp.with_striker(granlmp.chain_1d(5), "heavy", count=2, gap_m=1e-3)
    p = prepare(scene)
    s1, s2 = p.beads[-2:]
    assert (s1.role, s1.chain, s1.index, s2.index) == (ROLE_STRIKER, 2, 1, 2)
    assert s1.x_m == pytest.approx(R1 - 2 * R1 - 1e-3, rel=1e-14) and s2.x_m == pytest.approx(s1.x_m - 2 * R1)
    # the striker moves, the target is at rest; E0 is the striker's kinetic energy
    np.testing.assert_array_equal(p.initial_velocity_v0[[0, -2, -1], 0], [0.0, 1.0, 1.0])
    assert p.impact_energy_j == pytest.approx(2 * 0.5 * p.mass[0] * p.scene.v0_m_s**2, rel=1e-15)
    # its contacts are in the network though it is apart: with its target, and between its beads
    pairs = set(zip(p.network.pair_i.tolist(), p.network.pair_j.tolist()))
    assert {(0, 5), (5, 6)} <= pairs
    assert Scene.from_toml(scene.to_toml()) == scene
    with pytest.raises(SceneError, match="gap_m must be >= 0"):
        Striker("heavy", gap_m=-1e-6)
    with pytest.raises(SceneError, match=r"overlaps or crosses the left wall"):
        prepare(granlmp.with_striker(granlmp.chain_1d(5, walls=("left", "right")), "heavy"))


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_a_touching_striker_of_the_chain_s_mass_is_the_chain_s_first_bead(lammps_module, engine):
    """A heavy striker touching a 10-bead chain is the struck bead of an 11-bead chain: the same motion
    bead for bead (measured: 1.7e-10 V0 in LAMMPS, whose coordinates round unlike; 2.4e-12 in RK4); and
    a striker 5 tau of flight away gives the same motion 5 tau later."""
    settings = RunSettings(tau_end=60.0, dt_tau=0.005, frame_every_tau=0.5)
    eleven = run(engine, granlmp.chain_1d(11), settings)
    touching = run(engine, granlmp.with_striker(granlmp.chain_1d(10), "heavy"), settings)
    v0 = eleven.v0_m_s
    as_eleven = np.column_stack([touching.vx[:, -1], touching.vx[:, :10]])
    np.testing.assert_allclose(as_eleven, eleven.vx, rtol=0, atol=1e-8 * v0)
    flight = 5.0 / math.sqrt(eleven.scene.zeta)               # 5 tau in s
    later = run(engine, granlmp.with_striker(granlmp.chain_1d(10), "heavy", gap_m=v0 * flight),
                RunSettings(tau_end=65.0, dt_tau=0.005, frame_every_tau=0.5))
    shifted = np.column_stack([later.vx[10:, -1], later.vx[10:, :10]])
    np.testing.assert_allclose(shifted, eleven.vx, rtol=0, atol=1e-6 * v0)
    # nothing moves before the striker arrives (but for LAMMPS's touching contacts of t = 0, which its
    # doubles place a hair inside each other: 5e-19 m/s)
    assert np.abs(later.vx[:9, :10]).max() < 1e-12 * v0


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
@pytest.mark.parametrize("density_ratio", [0.5, 3.0])
def test_a_striker_on_a_free_bead_is_a_binary_collision(lammps_module, engine, density_ratio):
    """A striker of mass m_s = ratio m on a free bead m: v_s = (m_s - m) / (m_s + m) V0, v = 2 m_s / (m_s + m) V0."""
    steel = granlmp.model.STEEL
    dense = Material("dense", steel.youngs_modulus_pa, steel.poisson_ratio, density_ratio * steel.density_kg_m3)
    scene = granlmp.with_striker(granlmp.chain_1d(1, walls=()), BeadKind("striker", R1, "dense"), materials=(dense,))
    series = run(engine, scene, RunSettings(tau_end=30.0, dt_tau=0.002, frame_every_tau=1.0))
    r = density_ratio
    assert series.pair_energy[-1].max() == 0.0                # apart again
    np.testing.assert_allclose(series.vx[-1] / series.v0_m_s, [2 * r / (r + 1), (r - 1) / (r + 1)], atol=1e-6)


def test_oblique_directions_read_back_equal():
    """A direction is normalized once: read back from the scene's TOML it is left as it is (a second
    normalization moves the last bit of a fifth of all unit vectors)."""
    for direction in ((1.0, 1.0), (3.0, 7.0), (0.1, -0.9)):
        scene = granlmp.chain_1d(3, walls=()).with_changes(excitation=Excitation(v0_bar=1e-4, direction=direction))
        assert Scene.from_toml(scene.to_toml()) == scene
        assert math.hypot(*scene.excitation.direction) == pytest.approx(1.0, abs=4e-16)


def test_a_sweep_keeps_a_striker_of_its_own_kind(tmp_path):
    from granlmp.studies import sweep as sw

    scene = granlmp.with_striker(granlmp.chain_1d(10), BeadKind("big", 2 * R1, "steel"))
    (tmp_path / "s.toml").write_text(scene.to_toml())
    (tmp_path / "sweep.toml").write_text('base = "s.toml"\n[[grid]]\n"excitation.striker.gap_m" = [0.0, 1e-4]\n')
    points = sw.load_sweep(tmp_path / "sweep.toml").points
    assert sorted(Scene.from_dict(p.state["scene"]).excitation.striker.gap_m for p in points) == [0.0, 1e-4]


def test_the_chain_a_bead_list_compares_the_struck_one_with_exists():
    """Chains 1 and 3 with a coupling row numbered 2 between them: the absorbing chain is 3, not the row."""
    from granlmp import analysis

    beads = [(R1 + 2 * R1 * i, R1, "heavy", 1) for i in range(4)] + \
            [(R1 + 2 * R1 * i, 3 * R1, "heavy", 3) for i in range(4)] + \
            [(2 * R1 + 2 * R1 * i, 2 * R1, "small", 2, "coupling") for i in range(3)]
    kinds = (BeadKind("heavy", R1, "steel"), BeadKind("small", (math.sqrt(2) - 1) * R1, "steel"))
    scene = granlmp.bead_list(beads, kinds=kinds, walls=("bottom", "top", "right"))
    series = run_reference(scene, None, RunSettings(tau_end=2.0, frame_every_tau=1.0), method="rk4")
    assert analysis.other_chain(series) == 3

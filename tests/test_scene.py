"""Scenes: presets' geometry, validation, dimensionless units, TOML round trip."""

from __future__ import annotations

import math

import pytest

import granlmp
from granlmp.model import (STEEL, BeadKind, Excitation, Material, RunSettings, Scene, Segment, chain_1d,
                           coupling_radius, load, preset, two_chain)
from granlmp.errors import SceneError, SettingsError
from granlmp.model import ChannelLayout
from granlmp.physics import prepare

R1 = 0.0125


def test_paper_units():
    scene = preset("paper-homogeneous")
    # SPEC sec. 2: sqrt(zeta) = 1.388e5 1/s, V0 = 0.1735 m/s for V0_bar = 1e-4, tau = 1 is 7.2 us
    assert math.sqrt(scene.zeta) == pytest.approx(1.388e5, rel=1e-3)
    assert scene.v0_m_s == pytest.approx(0.1735, rel=1e-3)
    assert 1 / math.sqrt(scene.zeta) == pytest.approx(7.2e-6, rel=1e-2)
    # zeta makes the heavy-heavy coefficient over the heavy mass equal 1 in x/R1, tau units
    k = 4 / 3 * STEEL.youngs_modulus_pa / (2 * (1 - STEEL.poisson_ratio**2)) * math.sqrt(R1 / 2)
    m = 4 / 3 * math.pi * R1**3 * STEEL.density_kg_m3
    assert k * R1**0.5 / (m * scene.zeta) == pytest.approx(1.0, rel=1e-12)


def test_v0_given_either_way():
    by_bar = chain_1d(v0_bar=1e-4)
    by_speed = chain_1d(v0_bar=None, v0_m_s=by_bar.v0_m_s)
    assert by_speed.v0_bar == pytest.approx(1e-4, rel=1e-14)
    assert by_speed.v0_m_s == by_bar.v0_m_s


def test_homogeneous_geometry():
    scene = preset("paper-homogeneous")
    chains = [b.chain for b in scene.beads]
    assert chains.count(1) == 20 and chains.count(2) == 20 and chains.count(3) == 19
    c1 = [b for b in scene.beads if b.chain == 1]
    c2 = [b for b in scene.beads if b.chain == 2]
    cp = [b for b in scene.beads if b.chain == 3]
    assert all(b.y_m == R1 for b in c1) and all(b.y_m == 3 * R1 for b in c2)
    assert [b.x_m for b in c1] == pytest.approx([(2 * i - 1) * R1 for i in range(1, 21)], rel=1e-14)
    # coupling bead i at (2 i R1, 2 R1) with R2 = (sqrt 2 - 1) R1 (SPEC)
    assert [b.x_m for b in cp] == pytest.approx([2 * i * R1 for i in range(1, 20)], rel=1e-14)
    assert all(b.y_m == 2 * R1 for b in cp)
    assert cp[0].radius_m == pytest.approx((math.sqrt(2) - 1) * R1, rel=1e-15)
    walls = {w.name: w for w in scene.wall_objects}
    assert walls["bottom"].position_m == 0.0 and walls["top"].position_m == pytest.approx(4 * R1)
    assert walls["right"].position_m == pytest.approx(40 * R1)


def test_heterogeneous_geometry():
    scene = preset("paper-heterogeneous")
    assert scene.layout.chain_length(1) == 23
    assert scene.layout.chain_length_m(scene) == pytest.approx(0.5, rel=1e-14)  # the homogeneous system's length
    c1 = [b for b in scene.beads if b.chain == 1]
    assert [b.kind for b in c1] == ["heavy"] * 7 + ["light"] * 6 + ["heavy"] * 10
    assert all(b.radius_m == R1 / 2 for b in c1[7:13])
    # coupling beads only inside the coupled segments N1 (7 beads: 6 gaps) and N4 (5 beads: 4 gaps)
    assert sum(b.chain == 3 for b in scene.beads) == 10


def test_segment_list_builder_is_general():
    scene = two_chain([("heavy", 3, True), ("light", 2, False), ("heavy", 4, True)], name="mine")
    assert scene.layout.chain_length(1) == 9
    assert sum(b.chain == 3 for b in scene.beads) == 2 + 3


def test_n_chains_in_a_channel():
    """SPEC sec. 5: chain c along y = (2c - 1) R1; the coupling row between chains c and c + 1 at y = 2c R1,
    one bead in each square gap, numbered as chain N + c; walls at y = 0 and 2 N R1."""
    scene = granlmp.channel([("heavy", 6, True)], 4, struck_chain=3, name="four")
    by_chain = {}
    for b in scene.beads:
        by_chain.setdefault(b.chain, []).append(b)
    assert sorted(by_chain) == [1, 2, 3, 4, 5, 6, 7]
    for c in (1, 2, 3, 4):
        assert len(by_chain[c]) == 6 and all(b.y_m == (2 * c - 1) * R1 and b.role == "chain" for b in by_chain[c])
        assert [b.x_m for b in by_chain[c]] == pytest.approx([(2 * i - 1) * R1 for i in range(1, 7)], rel=1e-14)
    for lower in (1, 2, 3):
        row = by_chain[4 + lower]
        assert [b.index for b in row] == [1, 2, 3, 4, 5] and all(b.role == "coupling" for b in row)
        assert all(b.y_m == 2 * lower * R1 for b in row)
        assert [b.x_m for b in row] == pytest.approx([2 * i * R1 for i in range(1, 6)], rel=1e-14)
    walls = {w.name: w.position_m for w in scene.wall_objects}
    assert walls["top"] == pytest.approx(8 * R1) and walls["right"] == pytest.approx(12 * R1)
    # contacts: along each chain (4 x 5), across between stacked beads 2 R1 apart (3 x 6), and each coupling
    # bead with its square's four beads (15 x 4)
    net = prepare(scene).network
    assert net.n_pairs == 4 * 5 + 3 * 6 + 15 * 4
    assert scene.excitation.chain == 3 and granlmp.Scene.from_toml(scene.to_toml()) == scene


def test_chains_with_their_own_segments():
    """Coupling beads only where neighbouring chains are both coupled; the right wall at the longest chain."""
    scene = granlmp.channel([[("heavy", 10, True), ("heavy", 10)], [("heavy", 20, True)],
                             [("heavy", 5, True), ("light", 4), ("heavy", 5)]], 3, name="mixed")
    layout = scene.layout
    assert [layout.chain_length(c) for c in (1, 2, 3)] == [20, 20, 14]
    assert layout.chain_length(4) == 9 and layout.chain_length(5) == 4   # gaps 1-9 of chains 1|2, 1-4 of 2|3
    assert layout.segment_ends(3) == (5, 9)
    walls = {w.name: w.position_m for w in scene.wall_objects}
    assert walls["right"] == pytest.approx(40 * R1)   # chain 3: 10 R1 + 4 R1 + 10 R1 = 24 R1 long
    back = Scene.from_toml(scene.to_toml())
    assert back == scene and [b.x_m for b in back.beads] == [b.x_m for b in scene.beads]
    assert isinstance(back.to_dict()["layout"]["segments"][0], list)   # one list per chain in the file
    # the same segments for every chain are written once, as today's files do
    assert isinstance(granlmp.channel([("heavy", 3)], 3).to_dict()["layout"]["segments"][0], dict)


def test_toml_round_trip_is_exact(tmp_path):
    settings = RunSettings(dt_tau=0.005, tau_end=123.25, frame_every_tau=0.3)
    for name in granlmp.PRESETS:
        scene = preset(name)
        text = scene.to_toml(settings)
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        back, back_settings = load(path)
        assert back == scene
        assert back_settings == settings
        assert back.to_toml(back_settings) == text
        assert [b.x_m for b in back.beads] == [b.x_m for b in scene.beads]
    # a speed in m/s round-trips as such
    s = chain_1d(v0_bar=None, v0_m_s=0.123456789012345678)
    assert Scene.from_toml(s.to_toml()) == s


@pytest.mark.parametrize("make, match", [
    (lambda: Material("m", 193e9, 0.5, 7930.0), "poisson_ratio"),
    (lambda: Material("m", 193e9, -1.0, 7930.0), "poisson_ratio"),
    (lambda: Material("m", -1.0, 0.3, 7930.0), "youngs_modulus_pa"),
    (lambda: Material("m", float("nan"), 0.3, 7930.0), "finite"),
    (lambda: Material("m", 193e9, 0.3, float("inf")), "finite"),
    (lambda: BeadKind("heavy", -0.01, "steel"), "radius_m"),
    (lambda: BeadKind("heavy", 0.0, "steel"), "radius_m"),
    (lambda: Segment("heavy", 0), "count"),
    (lambda: Segment("heavy", 2.5), "whole number"),
    (lambda: Excitation(v0_bar=1e-4, v0_m_s=0.1), "exactly one"),
    (lambda: Excitation(), "exactly one"),
    (lambda: Excitation(v0_bar=-1e-4), "v0_bar"),
    (lambda: chain_1d(n=5).with_changes(excitation=Excitation(index=6, v0_bar=1e-4)), "no bead|does not have"),
    (lambda: chain_1d(n=5).with_changes(excitation=Excitation(chain=2, v0_bar=1e-4)), "does not have"),
    (lambda: chain_1d(n=5).with_changes(walls=("right", "front")), "not a valid wall"),
    (lambda: chain_1d(n=5).with_changes(kinds=(BeadKind("heavy", R1, "unobtainium"),)), "unknown material"),
    # overlaps are geometry: found when the scene is prepared
    (lambda: prepare(two_chain([("heavy", 4, True)], kinds=(BeadKind("heavy", R1, "steel"),
                                                            BeadKind("coupling", 1.01 * coupling_radius(R1), "steel")))),
     "overlap"),
    (lambda: two_chain([("light", 4, True)]), "coupled"),
    (lambda: chain_1d(n=3).with_changes(layout=ChannelLayout((Segment("heavy", 3, True),), chains=1)), "chains = 2"),
    (lambda: ChannelLayout((Segment("heavy", 3),), chains=0), "chains must be a whole number >= 1"),
    (lambda: ChannelLayout(((Segment("heavy", 3),), (Segment("heavy", 3),)), chains=3), "2 chain"),
    # chain 2's coupled beads 3-6 sit 1 R1 further right than chain 1's (a light pair before them)
    (lambda: prepare(granlmp.channel([[("heavy", 2), ("heavy", 4, True)], [("light", 2), ("heavy", 1), ("heavy", 4, True)]],
                                     2)), "do not face each other"),
])
def test_invalid_scenes_are_rejected(make, match):
    with pytest.raises(SceneError, match=match):
        make()


def test_settings_validation():
    assert RunSettings(dt_tau=0.01, tau_end=400).n_steps == 40000
    assert RunSettings(dt_tau=0.01, frame_every_tau=0.5).frame_stride == 50
    for bad in ({"dt_tau": 0.0}, {"dt_tau": -0.01}, {"tau_end": 0.0}, {"tau_end": float("nan")},
                {"frame_every_tau": float("inf")}, {"tau_end": 0.001, "dt_tau": 0.01}):
        with pytest.raises(SettingsError):
            RunSettings(**bad)


def test_unknown_toml_key_lists_valid_ones(tmp_path):
    text = preset("chain-1d").to_toml().replace("[kinds.heavy]\n", "[kinds.heavy]\ncolour = 'red'\n")
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(SceneError, match="'colour' is not a valid key.*material, radius_m"):
        load(path)


def test_unknown_preset_lists_presets():
    with pytest.raises(SceneError, match="paper-homogeneous, paper-heterogeneous, chain-1d"):
        preset("paper-homogenous")


def test_run_is_rounded_up_to_whole_frames():
    s = RunSettings(dt_tau=0.01, tau_end=5.3, frame_every_tau=0.5)
    assert (s.frame_stride, s.n_steps) == (50, 550)  # the last step is a stored frame
    s = RunSettings(dt_tau=0.01, tau_end=2.0, frame_every_tau=1e300)
    assert (s.frame_stride, s.n_steps) == (200, 200)


def test_a_starter_scene_file_from_the_command_line(tmp_path):
    """`granlmp scenes --toml NAME > my.toml` gives a scene file that loads to the preset (a newcomer's first
    scene of their own starts there); `granlmp --version` names the version."""
    import subprocess
    import sys

    import granlmp
    from granlmp.model import load, preset

    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "scenes", "--toml", "paper-heterogeneous"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    (tmp_path / "my.toml").write_text(r.stdout)
    assert load(tmp_path / "my.toml")[0] == preset("paper-heterogeneous")
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "--version"], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == f"granlmp {granlmp.__version__}"

"""Rendered decks against the stored reference decks, command by command, without running LAMMPS."""

from __future__ import annotations

import math
from pathlib import Path

import jinja2
import pytest

from granlmp import PRESETS, RunSettings, preset, render_deck
from granlmp.physics import prepare
from granlmp.engines.lammps.contract import DATA_FILE, INPUT_FILE
from granlmp.engines.lammps.deck import box_bounds, template_dir
from granlmp.errors import OutputExistsError
from granlmp.model import BeadKind, ChannelLayout, Excitation, Material, Scene, Segment

from scenes import light_channel

from conftest import STATIC


def commands(text: str) -> list[list[str]]:
    """LAMMPS commands of an input script: comments dropped, words split."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            out.append(line.split())
    return out


@pytest.mark.parametrize("name", list(PRESETS))
def test_deck_matches_reference(name):
    deck = render_deck(preset(name), RunSettings())
    reference = STATIC / "decks" / name
    got, want = commands(deck.files[INPUT_FILE]), commands((reference / INPUT_FILE).read_text())
    for n, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"command {n + 1} differs"
    assert len(got) == len(want)
    assert deck.files[DATA_FILE] == (reference / DATA_FILE).read_text()


def test_deck_contents_follow_the_scene():
    scene = preset("paper-homogeneous")
    settings = RunSettings(dt_tau=0.02, tau_end=10.0, frame_every_tau=0.1)
    deck = render_deck(scene, settings)
    cmds = commands(deck.files[INPUT_FILE])
    first = {c[0]: c for c in reversed(cmds)}
    assert first["units"] == ["units", "si"] and first["dimension"] == ["dimension", "2"]
    assert float(first["timestep"][1]) == pytest.approx(0.02 / math.sqrt(scene.zeta), rel=1e-15)
    assert ["variable", "nsteps", "index", "500"] in cmds   # tau_end 10 / dt_tau 0.02 = 500 steps
    dump = first["dump"]
    assert dump[4] == "5"  # a frame every 0.1 tau = 5 steps
    walls = [c for c in cmds if c[0] == "fix" and c[3] == "wall/gran"]
    assert [w[1] for w in walls] == ["wall_bottom", "wall_top", "wall_right"]
    assert all(w[-1] == "contacts" for w in walls)
    assert cmds[-1] == ["run", "${nsteps}"]
    # data file: every bead at its exact position, diameter and density
    atoms = [line.split() for line in deck.files[DATA_FILE].split("Atoms # sphere")[1].strip().splitlines()]
    assert len(atoms) == len(scene.beads)
    for row, bead in zip(atoms, scene.beads):
        assert float(row[2]) == 2 * bead.radius_m and float(row[4]) == bead.x_m and float(row[5]) == bead.y_m


def test_box_holds_every_bead_for_the_whole_run():
    scene = preset("paper-homogeneous")
    settings = RunSettings(tau_end=10000.0)
    box = {k: float(v) for k, v in box_bounds(scene, settings).items()}
    # the lightest (coupling) bead can reach V0 sqrt(m_heavy / m_coupling); bound its travel
    ratio = (1 / (math.sqrt(2) - 1)) ** 1.5
    travel = scene.v0_m_s * ratio * settings.tau_end / math.sqrt(scene.zeta)
    r1 = scene.r1_m
    # the right wall at x = 2 N R1 = 40 R1, the top wall at y = 4 R1 (SPEC sec. 2)
    assert box["xlo"] <= -travel and box["xhi"] >= 40 * r1 + travel
    assert box["ylo"] <= -travel and box["yhi"] >= 4 * r1 + travel


def test_wall_fix_gives_eq3_for_a_different_wall_material():
    soft = Material("soft", 70e9, 0.33, 2700.0)
    steel = Material("steel", 193e9, 0.3, 7930.0)
    scene = Scene(name="mixed", materials=(steel, soft),
                  kinds=(BeadKind("heavy", 0.0125, "steel"),), layout=ChannelLayout((Segment("heavy", 3),), chains=1),
                  walls=("right",), wall_material="soft", excitation=Excitation(v0_bar=1e-4))
    deck = render_deck(scene, RunSettings(tau_end=1.0))
    fix = next(c for c in commands(deck.files[INPUT_FILE]) if c[:2] == ["fix", "wall_right"])
    e_fix, nu_fix = float(fix[6]), float(fix[8])
    # LAMMPS forms E* = E / (2 (1 - nu^2)) from the fix's own E and nu
    e_star = 193e9 * 70e9 / (193e9 * (1 - 0.33**2) + 70e9 * (1 - 0.3**2))
    assert e_fix / (2 * (1 - nu_fix**2)) == pytest.approx(e_star, rel=1e-14)


def test_templates_and_data_ship_with_the_installed_package():
    """Every file of the package that is not Python (the deck templates, the timestep calibration) is in the
    installed distribution: what `pip install .` put in site-packages, not this checkout."""
    import json
    import sys
    from importlib import metadata

    import granlmp

    # the installed distribution, not this checkout's granlmp.egg-info (the working directory is on sys.path)
    site = [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]
    found = list(metadata.distributions(name="granlmp", path=site))
    if not found:
        pytest.skip("granlmp is not installed here (tests run from the checkout)")
    dist = found[0]
    direct = dist.read_text("direct_url.json")
    if direct and json.loads(direct).get("dir_info", {}).get("editable"):
        pytest.skip("an editable install runs the checkout's files; the README's `pip install .` is checked in CI")
    installed = {str(f).replace("\\", "/") for f in dist.files}
    source = Path(granlmp.__file__).parent
    data = [p for p in source.rglob("*") if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts]
    assert {p.name for p in data} >= {"in.granlmp.j2", "data.granlmp.j2", "verlet_error.json"}
    missing = [str(p.relative_to(source.parent)) for p in data if str(p.relative_to(source.parent)) not in installed]
    assert missing == []


def test_template_holes_are_errors():
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(template_dir()), undefined=jinja2.StrictUndefined)
    with pytest.raises(jinja2.UndefinedError):
        env.get_template("in.granlmp.j2").render({"scene_name": "x"})


def test_write_refuses_to_overwrite(tmp_path):
    deck = render_deck(preset("chain-1d"), RunSettings(tau_end=1.0))
    deck.write(tmp_path / "d")
    with pytest.raises(OutputExistsError):
        deck.write(tmp_path / "d")
    deck.write(tmp_path / "d", overwrite=True)


def wall_commands(deck):
    return {c[1]: c for c in commands(deck.files[INPUT_FILE]) if c[0] == "fix" and c[3] == "wall/gran"}


def test_unreachable_walls_get_no_fix():
    settings = RunSettings(tau_end=20.0)
    pruned, full = render_deck(light_channel(), settings), render_deck(light_channel(), settings, prune=False)
    assert list(wall_commands(pruned)) == ["wall_right"]
    assert wall_commands(pruned)["wall_right"][2] == "near_right"  # only the last bead can reach it
    assert ["near_right", "id", "6"] == next(c[1:] for c in commands(pruned.files[INPUT_FILE]) if c[0] == "group")
    assert {c[2] for c in wall_commands(full).values()} == {"all"} and len(wall_commands(full)) == 3
    assert [w.name for w in pruned.wall_fixes] == ["right"]
    assert "f_wall_bottom[3]" not in pruned.dump_columns and "f_wall_bottom[3]" in full.dump_columns


def test_wall_groups_hold_the_beads_that_can_reach_them():
    scene = preset("paper-homogeneous")
    deck = render_deck(scene, RunSettings())
    groups = {c[1]: c[3:] for c in commands(deck.files[INPUT_FILE]) if c[0] == "group"}
    # excited chain on the bottom wall, absorbing chain under the top one, each chain's last bead at the right;
    # the coupling beads (41-59) reach none
    assert groups == {"near_bottom": ["1:20"], "near_top": ["21:40"], "near_right": ["20", "40"]}
    assert {name: c[2] for name, c in wall_commands(deck).items()} == {
        "wall_bottom": "near_bottom", "wall_top": "near_top", "wall_right": "near_right"}


def test_pair_style_follows_the_bead_materials():
    scene = preset("paper-homogeneous")
    cmds = commands(render_deck(scene, RunSettings(tau_end=1.0)).files[INPUT_FILE])
    pair = next(c for c in cmds if c[0] == "pair_style")
    # one material: gran/hertz/history, F = Kn delta sqrt(R* delta), so Kn = 4/3 E*
    e_star = 193e9 / (2 * (1 - 0.3**2))
    assert pair[1] == "gran/hertz/history" and float(pair[2]) == pytest.approx(4 / 3 * e_star, rel=1e-15)
    assert [float(v) for v in pair[3:7]] == [0.0] * 4 and pair[7] == "0"
    soft = Material("soft", 70e9, 0.33, 2700.0)
    steel = Material("steel", 193e9, 0.3, 7930.0)
    mixed = Scene(name="mixed", materials=(steel, soft),
                  kinds=(BeadKind("heavy", 0.0125, "steel"), BeadKind("light", 0.00625, "soft")),
                  layout=ChannelLayout((Segment("heavy", 3), Segment("light", 3)), chains=1), walls=("right",),
                  excitation=Excitation(v0_bar=1e-4))
    cmds = commands(render_deck(mixed, RunSettings(tau_end=1.0)).files[INPUT_FILE])
    assert next(c for c in cmds if c[0] == "pair_style") == ["pair_style", "granular"]
    # one "pair_coeff i i hertz/material ..." per bead material (in.granlmp.j2); LAMMPS mixes the cross pair
    assert len([c for c in cmds if c[0] == "pair_coeff"]) == 2


def test_neighbour_checks_are_frequent_enough():
    for scene in (preset(name) for name in PRESETS):
        for settings in (RunSettings(), RunSettings(dt_tau=0.1, tau_end=100.0)):
            cmds = commands(render_deck(scene, settings).files[INPUT_FILE])
            skin = float(next(c for c in cmds if c[0] == "neighbor")[1])
            every = int(next(c for c in cmds if c[0] == "neigh_modify")[4])
            # no bead covers half the skin between two checks (fastest bead: the energy bound)
            mass = prepare(scene).mass
            v_max = scene.v0_m_s * math.sqrt(mass[scene.excited_bead] / mass.min())
            assert every * v_max * settings.dt_tau / math.sqrt(scene.zeta) <= 0.5 * skin
            # LAMMPS needs every >= 1; 1000 is the cap granlmp/engines/lammps/deck.py sets (a design choice, not
            # physics: the line above is the physical check)
            assert 1 <= every <= 1000


def test_dump_holds_only_what_the_series_reads():
    deck = render_deck(preset("paper-homogeneous"), RunSettings(tau_end=1.0))
    assert deck.dump_columns == ("id", "vx", "vy", "c_u[1]", "c_u[2]", "f_wall_bottom[3]", "f_wall_top[3]",
                                 "f_wall_right[2]")

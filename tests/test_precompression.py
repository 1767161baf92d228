"""Precompressed scenes (SPEC sec. 5, Precompression): the static state, and a pulse on top of it.

Expected numbers: in a 1D chain every contact carries F0, so the static overlaps are (F0 / k)^(2/3)
(the wall's (F0 / k_w)^(2/3)), with k from eq. 2 computed here (tests/anchors.py); a small pulse travels
at the linear sound speed c0 = a sqrt(K / m), K = (3/2) k^(2/3) F0^(1/3), a = 2 R - delta0 (SPEC sec. 5).
The static state must balance every bead to 1e-10 of F0 in both engines: in the reference's equations
and in LAMMPS's own forces at step 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import granlmp
from granlmp import RunSettings, SceneError, prepare, render_deck
from granlmp.engines.lammps.contract import INPUT_FILE
from granlmp.engines.lammps.session import LammpsSession
from granlmp.engines.reference.equations import Equations
from granlmp.model import Scene
from granlmp.model.loading import Precompression

from anchors import e_star

F0 = 10.0   # N: about a tenth of the paper impact's peak contact force


def precompressed(scene, force=F0):
    return scene.with_changes(precompression=Precompression(force))


def _hertz_k(steel, r_eff):
    return 4 / 3 * e_star(steel.youngs_modulus_pa, steel.poisson_ratio, steel.youngs_modulus_pa,
                          steel.poisson_ratio) * math.sqrt(r_eff)


def test_a_precompressed_chain_s_static_overlaps_are_f0_over_k():
    p = prepare(precompressed(granlmp.chain_1d(20)))
    steel, r = granlmp.model.STEEL, granlmp.model.PAPER_R1_M
    zero = np.zeros((1, p.n_beads, 2))
    pair = p.network.pair_overlaps(p.position, zero)[0]
    wall = p.network.wall_overlaps(zero)[0]
    # measured: within 3e-11 of (F0 / k)^(2/3) (the rounding of a micrometre overlap read off 0.025 m)
    np.testing.assert_allclose(pair, (F0 / _hertz_k(steel, r / 2)) ** (2 / 3), rtol=1e-9)
    np.testing.assert_allclose(wall, (F0 / _hertz_k(steel, r)) ** (2 / 3), rtol=1e-9)
    assert p.static.residual_n < 1e-10 * F0
    # the struck end is pushed: bead 1 moved by the sum of all overlaps, the last bead by the wall's
    assert p.position[0, 0] - r == pytest.approx(19 * pair[0] + wall[0], rel=1e-9)


@pytest.mark.parametrize("make", [lambda: granlmp.chain_1d(20), lambda: granlmp.preset("paper-heterogeneous"),
                                  lambda: granlmp.hexagonal_strip(3, 8, walls=("bottom", "top", "right"))],
                         ids=["chain", "paper-heterogeneous", "hexagonal"])
def test_the_static_state_balances_every_bead_in_both_engines(lammps_module, tmp_path, make):
    """In 2D the coupling beads push the chains into the walls: the state is not the 1D one, but it is
    balanced to 1e-10 F0 in the reference's equations and in LAMMPS's forces at step 0, at F0 = 50 N.
    Measured at 50 N: 1.5e-12, 5.2e-12 and 3.3e-12 F0 in the reference (chain, paper, hexagonal); 3.1e-11,
    3.7e-11 and 1.4e-11 in LAMMPS, whose coordinates near 0.5 m round to 5.5e-17 m against micrometre overlaps. (At 10 N the
    paper scene's uncoupled heavy segment, a compressed line resting on a wall with no bending stiffness, stays
    at 9.9e-11 F0 in the reference and 1.5e-10 in LAMMPS: validation/general_systems.md.)"""
    force = 50.0
    scene = precompressed(make(), force)
    p = prepare(scene)
    assert p.static.residual_n < 1e-10 * force
    eq = Equations.of(p)
    a = eq.accelerations(np.zeros((p.n_beads, 2)), np.zeros((p.n_beads, 2)))
    force_scale = p.mass[0] * scene.r1_m * scene.zeta          # kbar's unit of force, N
    residual = np.abs(a / eq.inv_mbar[:, None]).max() * force_scale
    assert residual < 1e-10 * force
    render_deck(p, RunSettings(tau_end=1.0)).write(tmp_path)
    with LammpsSession(tmp_path, variables={"nsteps": "0"}) as s:
        s.file(INPUT_FILE)
        f = s.lmp.numpy.extract_atom("f")[:, :2].copy()
    assert np.abs(f).max() < 1e-10 * force
    # and it is a real 2D state where the layout is 2D: the chains pressed apart onto the walls
    if p.is_coupling.any():
        assert np.abs(p.static.displacement_m[:, 1]).max() > 1e-3 * np.abs(p.static.displacement_m[:, 0]).max()


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_a_small_pulse_travels_at_the_linear_sound_speed(lammps_module, engine):
    """V0_bar = 1e-6 on a 250-bead chain under F0 = 10 N (dynamic overlaps ~ 1e-3 of the static ones):
    the time the half-height front takes from bead 100 to bead 200 gives c0 within 1 % (measured +0.35 %
    in both engines; the front of a linear lattice's pulse lags a little as the pulse spreads)."""
    scene = precompressed(granlmp.chain_1d(250, v0_bar=1e-6))
    p = prepare(scene)
    k, m, r = p.network.pair_k[0], p.mass[0], p.radius[0]
    stiffness = 1.5 * k ** (2 / 3) * F0 ** (1 / 3)
    c0 = (2 * r - (F0 / k) ** (2 / 3)) * math.sqrt(stiffness / m)           # m/s
    beads_per_tau = math.sqrt(stiffness / m) / math.sqrt(scene.zeta)
    settings = RunSettings(tau_end=230 / beads_per_tau, dt_tau=0.25, frame_every_tau=0.25)
    series = granlmp.get_engine(engine).run(p, None, settings)

    def half_front(n):
        v = series.vx[:, n - 1]
        j = int(np.flatnonzero(v >= 0.5 * v.max())[0])
        t = series.time_s
        return t[j - 1] + (0.5 * v.max() - v[j - 1]) / (v[j] - v[j - 1]) * (t[j] - t[j - 1])
    distance = series.prepared.position[199, 0] - series.prepared.position[99, 0]
    speed = distance / (half_front(200) - half_front(100))
    assert speed == pytest.approx(c0, rel=0.01)
    # energies are counted from the static state: the impact's E0, kept
    assert series.balance_energy[0] == pytest.approx(p.impact_energy_j, rel=1e-12)
    assert np.abs(series.balance_energy / series.balance_energy[0] - 1).max() < 1e-3
    assert series.ux[0].max() == 0.0


def test_precompression_round_trips_and_is_in_the_deck():
    scene = precompressed(granlmp.preset("paper-homogeneous"))
    assert Scene.from_toml(scene.to_toml()) == scene
    deck = render_deck(scene).files["in.granlmp"]
    assert "group           loaded id 1 21" in deck
    assert f"fix             load loaded addforce {F0!r} 0.0 0.0" in deck


def test_bad_precompression_is_refused_in_one_line():
    with pytest.raises(SceneError, match="no wall to push against: .* needs the right wall"):
        precompressed(granlmp.chain_1d(5, walls=()))
    with pytest.raises(SceneError, match="leave the left wall out"):
        precompressed(granlmp.chain_1d(5, walls=("left", "right")))
    with pytest.raises(SceneError, match="force_n must be"):
        Precompression(-1.0)


def test_a_small_load_is_balanced_to_the_rounding_floor():
    """Under 0.1 N the forces' rounding (about 1e-11 N: overlaps of 1e-7 m read off centre distances of
    0.025 m) is above 1e-10 F0: the static state is then accepted at the rounding floor, not refused, and it
    is still the right one: a chain's overlaps are (F0 / k)^(2/3) (until this was mended, 0.1 N was refused
    on every preset)."""
    from granlmp.physics.statics import rounding_floor_n

    force = 0.1
    for scene in (granlmp.chain_1d(20), granlmp.preset("paper-heterogeneous")):
        p = prepare(precompressed(scene, force))
        assert p.static.residual_n <= max(1e-10 * force, rounding_floor_n(p.network, p.law, force))
    p = prepare(precompressed(granlmp.chain_1d(20), force))
    steel, r = granlmp.model.STEEL, granlmp.model.PAPER_R1_M
    zero = np.zeros((1, p.n_beads, 2))
    np.testing.assert_allclose(p.network.pair_overlaps(p.position, zero)[0],
                               (force / _hertz_k(steel, r / 2)) ** (2 / 3), rtol=1e-6)


def test_a_striker_keeps_its_gap_under_a_load():
    """The load moves the struck bead by the chain's static shortening (about 19 overlaps); the free striker
    moves with it, so the gap it closes at V0 is the one asked for (and its arrival time g / V0)."""
    gap = 1e-4
    p = prepare(precompressed(granlmp.with_striker(granlmp.chain_1d(20), "heavy", gap_m=gap)))
    target, striker = p.position[0], p.position[-1]
    assert p.static.displacement_m[0, 0] > 1e-5                  # the struck bead did move
    assert np.hypot(*(target - striker)) - 2 * granlmp.model.PAPER_R1_M == pytest.approx(gap, abs=1e-15)


def test_the_load_acts_on_the_beads_a_piston_touches():
    """A bead list in any order: the load on each chain's leftmost bead, the transmitted force from the
    struck chain's rightmost; a hexagonal strip: only the rows that start at x = 0 (1, 3, ...) are pushed."""
    r = granlmp.model.PAPER_R1_M
    kinds = (granlmp.BeadKind("heavy", r, "steel"),)
    listed = [((2 * i + 1) * r, r, "heavy") for i in range(5)]
    forward = precompressed(granlmp.bead_list(listed, kinds=kinds, walls=("right",)))
    backward = precompressed(granlmp.bead_list(listed[::-1], kinds=kinds, walls=("right",), struck=(1, 5)))
    for scene in (forward, backward):
        p = prepare(scene)
        loaded = np.flatnonzero(p.load[:, 0])
        assert p.position[loaded, 0] == pytest.approx([r + 4 * (F0 / p.network.pair_k[0]) ** (2 / 3)
                                                       + (F0 / p.network.wall_k[0]) ** (2 / 3)], rel=1e-6)
        assert p.position[p.transmitting_beads[0], 0] == pytest.approx(9 * r + (F0 / p.network.wall_k[0]) ** (2 / 3),
                                                                       rel=1e-12)
    strip = prepare(precompressed(granlmp.hexagonal_strip(5, 6)))
    assert sorted(strip.chain[np.flatnonzero(strip.load[:, 0])]) == [1, 3, 5]


def test_a_load_that_closes_a_gap_is_refused():
    """A bead resting on the last bead of a loaded chain, 2e-8 m from the one before it: as the chain shortens
    under the load that gap closes (by 8e-7 m), which the static solve, on the unloaded contacts, never
    balanced."""
    r = granlmp.model.PAPER_R1_M
    kinds = (granlmp.BeadKind("heavy", r, "steel"),)
    tilt = 2e-8 / (2 * r * math.cos(math.pi / 6))          # rotation about bead 3 that opens a 2e-8 m gap
    angle = 2 * math.pi / 3 - tilt
    beads = [(r, r, "heavy"), (3 * r, r, "heavy"), (5 * r, r, "heavy"),
             (5 * r + 2 * r * math.cos(angle), r + 2 * r * math.sin(angle), "heavy")]
    scene = granlmp.bead_list(beads, kinds=kinds, walls=("right",))
    prepare(scene)                                           # unloaded, the arrangement is fine
    with pytest.raises(SceneError, match="closes the gap between chain 1 bead 2 and chain 1 bead 4"):
        prepare(precompressed(scene))

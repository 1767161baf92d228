"""The static solve's stiffness at touching contacts, and the held load of a precompression on a light bead.

Expected numbers are written here from Hertz's law (paper eqs. 1-3): k_w = 4/3 E* sqrt(R) on a wall,
k = 4/3 E* sqrt(R_i R_j / (R_i + R_j)) between spheres, E* = E1 E2 / (E1 (1 - nu2^2) + E2 (1 - nu1^2)),
stiffness dF/d delta = 3/2 k delta^(1/2); the 1D static state (every contact of a precompressed chain carries
F0, so its overlap is (F0 / k)^(2/3), SPEC sec. 5); Newton's second law; and the paper's units (eq. 5):
q = u / R1, tau = sqrt(zeta) t, zeta = E / (2 sqrt 2 pi rho R1^2 (1 - nu^2)), so q'' = a / (R1 zeta).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import granlmp
from granlmp.model import STEEL, Precompression, RunSettings

R1 = 0.0125


def _e_star(e1, nu1, e2, nu2):
    return e1 * e2 / (e1 * (1 - nu2**2) + e2 * (1 - nu1**2))


STEEL_E_STAR = _e_star(STEEL.youngs_modulus_pa, STEEL.poisson_ratio, STEEL.youngs_modulus_pa, STEEL.poisson_ratio)


def test_the_static_stiffness_of_a_touching_wall_is_hertz_at_the_floor_overlap():
    """A chain of three heavy beads on the bottom wall, at u = 0: every bead touches the bottom wall at zero
    overlap, where Hertz's stiffness 3/2 k_w delta^(1/2) vanishes. The static solve's stiffness gives every
    contact below the floor overlap the stiffness of the floor (statics._stiffness docstring), so the y-y
    entry of each bead is 3/2 k_w sqrt(floor), with k_w = 4/3 E* sqrt(R1) (only the wall holds a bead in y:
    the chain's pairs are along x). The right wall, which the last bead touches, adds the same along x."""
    from granlmp.physics.statics import _stiffness

    p = granlmp.prepare(granlmp.chain_1d(3, walls=("bottom", "right")))
    net, n = p.network, p.n_beads
    floor = 1e-9   # m
    k_wall = 4.0 / 3.0 * STEEL_E_STAR * math.sqrt(R1)
    k_pair = 4.0 / 3.0 * STEEL_E_STAR * math.sqrt(R1 * R1 / (2 * R1))
    wall_at_floor = 1.5 * k_wall * math.sqrt(floor)
    pair_at_floor = 1.5 * k_pair * math.sqrt(floor)
    d0 = p.position[net.pair_j] - p.position[net.pair_i]
    k = _stiffness(net, p.law, d0, np.zeros((n, 2)), floor_m=floor).toarray()
    for b in range(n):   # y-y: the bottom wall alone
        assert k[2 * b + 1, 2 * b + 1] == pytest.approx(wall_at_floor, rel=1e-12), (b, k[2 * b + 1, 2 * b + 1])
    # x-x: the pairs at their floor, and the last bead's right wall
    assert k[0, 0] == pytest.approx(pair_at_floor, rel=1e-12)
    assert k[2, 2] == pytest.approx(2 * pair_at_floor, rel=1e-12)
    assert k[4, 4] == pytest.approx(pair_at_floor + wall_at_floor, rel=1e-12), k[4, 4]


F0 = 10.0   # N


def _light_first():
    """A 1D chain whose first (loaded, struck) bead is a light one (R1 / 2, an eighth of the heavy mass),
    then three heavy beads, against the right wall, precompressed by F0."""
    scene = granlmp.channel([("light", 1), ("heavy", 3)], chains=1, walls=("right",))
    return granlmp.prepare(scene.with_changes(precompression=Precompression(F0)))


def _zeta():
    return STEEL.youngs_modulus_pa / (2 * math.sqrt(2) * math.pi * STEEL.density_kg_m3 * R1**2
                                      * (1 - STEEL.poisson_ratio**2))


def test_newtons_law_on_a_loaded_light_bead_in_both_right_hand_sides():
    """The held load is a force: it enters the loaded bead's acceleration divided by that bead's mass.

    In the static state the light-heavy contact carries F0, overlap delta0 = (F0 / k)^(2/3). Pushing the
    light bead a further s = delta0 / 2 into its neighbour, its net force along x is F0 - k (delta0 + s)^1.5,
    and its heavy neighbour's k (delta0 + s)^1.5 - F0 (its other contact still carries the static F0).
    Accelerations a = F / m with m = 4/3 pi R^3 rho, in the paper's units a / (R1 zeta). Both the compiled
    kernel and the numpy definition must give them (a load added as an acceleration would give the light
    bead F0 / m_heavy instead of F0 / m_light of its push)."""
    from granlmp.engines.reference.equations import Equations, initial_state

    p = _light_first()
    r_light = R1 / 2
    m_light = 4 / 3 * math.pi * r_light**3 * STEEL.density_kg_m3
    m_heavy = 4 / 3 * math.pi * R1**3 * STEEL.density_kg_m3
    k = 4 / 3 * STEEL_E_STAR * math.sqrt(r_light * R1 / (r_light + R1))
    delta0 = (F0 / k) ** (2 / 3)
    s = 0.5 * delta0
    contact = k * (delta0 + s) ** 1.5
    scale = 1.0 / (R1 * _zeta())
    expected_light = (F0 - contact) / m_light * scale
    expected_heavy = (contact - F0) / m_heavy * scale

    eq = Equations.of(p)
    n = p.n_beads
    y = initial_state(p).copy()
    y[0] = s / R1                      # the light bead's x displacement, q = u / R1
    for rhs in (eq.compiled_rhs(), eq.rhs):
        a = rhs(0.0, y)[2 * n:4 * n].reshape(n, 2)
        assert a[0, 0] == pytest.approx(expected_light, rel=1e-6), (a[0, 0], expected_light)
        assert a[1, 0] == pytest.approx(expected_heavy, rel=1e-6), (a[1, 0], expected_heavy)
        # the static state elsewhere: the last two heavy beads feel no net force (to the solve's residual)
        assert np.abs(a[2:]).max() < 1e-9 * F0 / m_heavy * scale
    # and at the static state itself the loaded light bead is balanced: its load against its contact
    a0 = eq.compiled_rhs()(0.0, initial_state(p))[2 * n:4 * n].reshape(n, 2)
    assert abs(a0[0, 0]) < 1e-9 * F0 / m_light * scale, a0[0, 0]


def test_a_short_run_of_the_loaded_light_bead_is_the_same_compiled_and_in_numpy():
    """RK4 with the compiled general kernel against the numpy definition, 200 steps of the impact on the
    loaded light bead: the same equations, so the same frames to rounding."""
    from granlmp.engines.reference.integrators import solve

    p = _light_first()
    settings = RunSettings(tau_end=2.0, dt_tau=0.01, frame_every_tau=0.5)
    _, compiled = solve(p, settings, method="rk4", compiled=True)
    _, numpy_ = solve(p, settings, method="rk4", compiled=False)
    assert compiled.shape == numpy_.shape
    n = p.n_beads
    for what, part in (("q", slice(0, 2 * n)), ("q'", slice(2 * n, 4 * n))):   # each to its largest value
        off, largest = np.abs(compiled[:, part] - numpy_[:, part]).max(), np.abs(numpy_[:, part]).max()
        assert off < 1e-10 * largest, (what, off, largest)
    # the wave did start: the light bead moved off its static place
    assert np.abs(numpy_[-1, 0]) > 0.1 * p.scene.v0_bar

"""Damped contacts (SPEC sec. 5, Dissipation), in LAMMPS and in both reference methods.

Expected numbers: the coefficient of restitution a coeff_restitution contact is built to return (the
prescribed e, analytic); the energy a binary collision of equal beads loses, (1 - e^2) / 2 of E0
(momentum conservation with the relative speed reversed to e V0); and, for viscoelastic damping, whose e
depends on the impact speed (Brilliantov et al. 1996; Ramirez et al. 1999), an independent integration
here of m* delta'' = -k delta^1.5 - eta m* sqrt(R* delta) delta' with scipy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import granlmp
from granlmp import RunSettings, SceneError, prepare
from granlmp.model import Scene
from granlmp.model.dissipation import Damping

ENGINES = ["lammps", "rk4", "dop853"]
#: Measured at dt = 0.002 tau (rk4's error is dt^4, LAMMPS's dt^2): e within 1e-5 (LAMMPS), 2.4e-6 (rk4),
#: 8e-12 (dop853); the bound leaves a factor of 5 over LAMMPS. With the sqrt 5 of the damping constant
#: read as 2, e = 0.5 comes back as 0.54 (tried).
E_TOL = 5e-5


def run(engine, scene, tau_end, dt=0.002, frame=0.05):
    return granlmp.get_engine(engine).run(scene, None, RunSettings(tau_end=tau_end, dt_tau=dt, frame_every_tau=frame))


def damped(scene, model, value):
    return scene.with_changes(damping=(Damping(("steel", "steel"), model, value),))


def striker_on_a_free_bead():
    """A heavy striker on a free heavy bead: a binary collision of equal steel beads at V0."""
    return granlmp.with_striker(granlmp.chain_1d(1, walls=()), "heavy")


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("e", [0.5, 0.9])
def test_a_binary_collision_returns_the_prescribed_restitution(lammps_module, engine, e):
    series = run(engine, damped(striker_on_a_free_bead(), "coeff_restitution", e), tau_end=30.0)
    target, striker = series.vx[-1] / series.v0_m_s
    assert series.pair_energy[-1].max() == 0.0                       # apart again
    assert target - striker == pytest.approx(e, abs=E_TOL)            # relative speed e V0
    assert target + striker == pytest.approx(1.0, abs=1e-9)           # momentum
    e0 = series.balance_energy[0]
    # LAMMPS's is integrated over the frames afterwards (Simpson; measured 3.1e-4 of E0 off at frames of
    # 0.05 tau, the contact's onset and end being kinks of the power), the reference's with the motion
    tol = 1e-3 if engine == "lammps" else 2 * E_TOL
    assert series.dissipated_energy[-1] / e0 == pytest.approx((1 - e**2) / 2, abs=tol)
    if engine != "lammps":   # W integrated with the motion: the balance holds to the integrator's accuracy
        assert np.abs(series.balance_energy / e0 - 1).max() < 1e-9


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_a_bead_bouncing_off_a_damped_wall_returns_e(lammps_module, engine):
    """The bead-wall contact takes the pair (bead material, wall material): one bead touching the right wall
    at V0 comes back at e V0."""
    scene = damped(granlmp.chain_1d(1, walls=("right",)), "coeff_restitution", 0.7)
    series = run(engine, scene, tau_end=30.0)
    assert series.vx[-1, 0] / series.v0_m_s == pytest.approx(-0.7, abs=E_TOL)
    assert series.wall_force["right"].min() < 0.0     # the damping pulls at the very end (no limit_damping)


#: The damping coefficient gamma(delta) of each model, written here from LAMMPS's documentation of pair_style
#: granular (m*: reduced mass, k: Hertz coefficient, R*: reduced radius); tsuji's eta is Marshall's (2009)
#: eq. 53 fit in e, as the LAMMPS of the wheel uses it (later sources multiply it by sqrt 2).
GAMMA = {
    "velocity": lambda value, m, k, r, d: value,
    "mass_velocity": lambda value, m, k, r, d: value * m,
    "viscoelastic": lambda value, m, k, r, d: value * m * math.sqrt(r * d),
    "tsuji": lambda value, m, k, r, d: (1.2728 - 4.2783 * value + 11.087 * value**2 - 22.348 * value**3
                                        + 27.467 * value**4 - 18.022 * value**5 + 4.8218 * value**6)
    * math.sqrt(m * k * math.sqrt(d)),
}


def _restitution(model, value, v0, m_striker, m_target, e_eff):
    """e of a binary collision of two beads of radius R1 at approach speed v0 (m/s) under F = k delta^1.5 +
    gamma(delta) delta', integrated here (scipy) independently of granlmp."""
    from scipy.integrate import solve_ivp

    r1 = granlmp.model.PAPER_R1_M
    m_eff, r_eff = m_striker * m_target / (m_striker + m_target), r1 / 2
    k = 4 / 3 * e_eff * math.sqrt(r_eff)
    scale_d = (5 * m_eff * v0**2 / (4 * k)) ** 0.4     # the elastic largest overlap, m
    scale_t = scale_d / v0

    def rhs(t, y):                                      # x = delta / scale_d, time in scale_t
        x, xdot = y
        if x <= 0:
            return [xdot, 0.0]
        d = x * scale_d
        force = k * d**1.5 + GAMMA[model](value, m_eff, k, r_eff, d) * xdot * v0
        return [xdot, -force / m_eff * scale_t**2 / scale_d]
    end = lambda t, y: y[0]  # noqa: E731
    end.terminal, end.direction = True, -1
    sol = solve_ivp(rhs, (0, 50), [1e-300, 1.0], events=end, method="DOP853", rtol=1e-12, atol=1e-14,
                    first_step=1e-6)
    return -sol.y_events[0][0][1]


def _steel():
    from anchors import e_star

    steel = granlmp.model.STEEL
    m = 4 / 3 * math.pi * granlmp.model.PAPER_R1_M**3 * steel.density_kg_m3
    return m, e_star(steel.youngs_modulus_pa, steel.poisson_ratio, steel.youngs_modulus_pa, steel.poisson_ratio)


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_viscoelastic_restitution_falls_with_the_impact_speed(lammps_module, engine):
    """e of viscoelastic spheres depends on the impact speed (1 - e grows as v^(1/5) at weak damping):
    eta_n = 2e7 /(m s) gives e = 0.859 at V0_bar = 1e-4 and 0.788 at 1e-3 (measured, both engines, and as
    integrated above): 1 - e grows 1.50-fold for a tenfold speed, 10^(1/5) = 1.58 at weak damping."""
    eta = 2e7
    m, e_eff = _steel()
    measured = []
    for v0_bar in (1e-4, 1e-3):
        scene = damped(striker_on_a_free_bead(), "viscoelastic", eta).with_changes(
            excitation=granlmp.Excitation(v0_bar=v0_bar, striker=granlmp.Striker("heavy")))
        tau_end = 30.0 * (1e-4 / v0_bar) ** 0.2
        series = run(engine, scene, tau_end=tau_end)
        target, striker = series.vx[-1] / series.v0_m_s
        assert series.pair_energy[-1].max() == 0.0
        expected = _restitution("viscoelastic", eta, scene.v0_m_s, m, m, e_eff)
        assert target - striker == pytest.approx(expected, abs=E_TOL)
        measured.append(target - striker)
    assert 0.7 < measured[1] < measured[0] < 0.95


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
@pytest.mark.parametrize("model,value", [("tsuji", 0.7), ("mass_velocity", 3e3), ("velocity", 100.0)])
def test_every_damping_model_gives_the_collision_its_law_gives(lammps_module, engine, model, value):
    """tsuji, mass_velocity and velocity in both engines against the collision integrated above (tsuji's e
    = 0.7 returns 0.778: its fit is of another damping convention, as the tsuji_damping_ratio docstring says)."""
    m, e_eff = _steel()
    scene = damped(striker_on_a_free_bead(), model, value)
    series = run(engine, scene, tau_end=30.0)
    target, striker = series.vx[-1] / series.v0_m_s
    assert series.pair_energy[-1].max() == 0.0
    expected = _restitution(model, value, scene.v0_m_s, m, m, e_eff)
    assert 0.3 < expected < 0.95                       # the damping is felt
    assert target - striker == pytest.approx(expected, abs=E_TOL)


@pytest.mark.parametrize("engine", ["lammps", "rk4"])
def test_a_damped_pair_of_two_materials(lammps_module, engine):
    """A glass striker (R1) on a free steel bead, their pair damped (coeff_restitution e = 0.6): e and momentum
    kept, whatever the two masses and moduli (the deck's explicit pair_coeff E of the pair's E*)."""
    glass = granlmp.Material("glass", 63e9, 0.2, 2500.0)
    scene = granlmp.with_striker(granlmp.chain_1d(1, walls=()), granlmp.BeadKind("glassy", granlmp.model.PAPER_R1_M,
                                                                                 "glass"), materials=(glass,))
    scene = scene.with_changes(damping=(Damping(("glass", "steel"), "coeff_restitution", 0.6),))
    series = run(engine, scene, tau_end=30.0)
    target, striker = series.vx[-1] / series.v0_m_s
    m_s, m_t = series.prepared.mass[1], series.prepared.mass[0]
    assert target - striker == pytest.approx(0.6, abs=E_TOL)
    assert m_t * target + m_s * striker == pytest.approx(m_s, rel=1e-9)     # momentum, in V0 units


def test_damping_is_in_the_deck_per_pair_of_materials():
    glass = granlmp.Material("glass", 63e9, 0.2, 2500.0)
    scene = granlmp.preset("paper-heterogeneous")
    kinds = tuple(k if k.name != "light" else granlmp.BeadKind("light", k.radius_m, "glass") for k in scene.kinds)
    scene = scene.with_changes(materials=scene.materials + (glass,), kinds=kinds, damping=(
        Damping(("steel", "steel"), "coeff_restitution", 0.8), Damping(("glass", "steel"), "viscoelastic", 1e6)))
    deck = granlmp.render_deck(scene).files["in.granlmp"]
    lines = [line.split("#")[0].split() for line in deck.splitlines() if line.startswith("pair_coeff")]
    assert [line[1:3] for line in lines] == [["1", "1"], ["1", "2"], ["2", "2"]]
    assert lines[0][3:9] == ["hertz/material", "193000000000.0", "0.8", "0.3", "damping", "coeff_restitution"]
    assert lines[1][5:9] == ["1000000.0", "0.3", "damping", "viscoelastic"]
    assert lines[2][4:7] == ["63000000000.0", "0.0", "0.2"] and "damping" not in lines[2]   # glass-glass: elastic
    # the steel-glass pair's E gives its E* through LAMMPS's E / (2 (1 - nu^2)) of an explicit pair
    from anchors import e_star
    assert float(lines[1][4]) / (2 * (1 - 0.3**2)) == pytest.approx(e_star(193e9, 0.3, 63e9, 0.2), rel=1e-14)
    walls = [line for line in deck.splitlines() if line.startswith("fix") and "wall/gran" in line]
    assert all("damping coeff_restitution" in w for w in walls if "steel" in w or "glass" not in w)
    assert Scene.from_toml(scene.to_toml()) == scene
    # an elastic scene's deck has no damping at all
    elastic = granlmp.render_deck(granlmp.preset("paper-heterogeneous")).files["in.granlmp"]
    assert not [line for line in elastic.splitlines() if not line.startswith("#") and "damping" in line]


def test_bad_damping_is_refused_in_one_line():
    with pytest.raises(SceneError, match=r"coefficient of restitution must lie in \(0, 1\], got 1.2"):
        Damping(("steel", "steel"), "coeff_restitution", 1.2)
    with pytest.raises(SceneError, match=r"coefficient of restitution must lie in \(0, 1\], got 0.0"):
        Damping(("steel", "steel"), "coeff_restitution", 0.0)
    with pytest.raises(SceneError, match="not a valid damping model. Please choose one of: coeff_restitution"):
        Damping(("steel", "steel"), "hookean", 0.5)
    with pytest.raises(SceneError, match="viscoelastic takes eta_n in 1/\\(m s\\).*>= 0; got -1.0"):
        Damping(("steel", "steel"), "viscoelastic", -1.0)
    with pytest.raises(SceneError, match="damping names material 'rubber'"):
        damped(granlmp.chain_1d(3), "coeff_restitution", 0.5).with_changes(
            damping=(Damping(("rubber", "steel"), "coeff_restitution", 0.5),))
    with pytest.raises(SceneError, match="damping of steel-steel is given twice"):
        granlmp.chain_1d(3).with_changes(damping=(Damping(("steel", "steel"), "coeff_restitution", 0.5),
                                                  Damping(("steel", "steel"), "viscoelastic", 1.0)))
    # e = 1 and eta = 0 are elastic: nothing dissipates, the deck and the series are the elastic ones
    elastic = granlmp.chain_1d(3).with_changes(damping=(Damping(("steel", "steel"), "coeff_restitution", 1.0),))
    assert prepare(elastic).damping is None

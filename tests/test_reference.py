"""The reference ODE solver against itself (RK4 vs DOP853), against LAMMPS, and its model checks."""

from __future__ import annotations

import numpy as np
import pytest

from granlmp import RunSettings, preset, run_lammps
from granlmp.reference import Equations, ModelBreakdown, check_model, initial_state, rk4_step, solve


def velocities(scene, frames):
    n = len(scene.beads)
    return frames[:, 2 * n:].reshape(len(frames), n, 2) / scene.v0_bar  # in V0


def test_heavy_heavy_coefficient_is_one():
    eq = Equations.of(preset("chain-1d"))
    assert eq.pair_kbar * eq.inv_mbar[0] == pytest.approx(np.ones(19), rel=1e-12)


def test_rk4_step_is_fourth_order_on_a_linear_ode():
    # y' = -y: one step's error scales as h^5
    errs = [abs(rk4_step(lambda t, y: -y, 0.0, np.array([1.0]), h)[0] - np.exp(-h)) for h in (0.1, 0.05)]
    assert np.log2(errs[0] / errs[1]) == pytest.approx(5.0, abs=0.1)


def test_rk4_and_dop853_agree():
    scene = preset("paper-homogeneous")
    settings = RunSettings(tau_end=30.0, dt_tau=0.01, frame_every_tau=1.0)
    _, rk4 = solve(scene, settings, "rk4")
    _, dop = solve(scene, settings, "dop853", rtol=1e-11)
    assert np.abs(velocities(scene, rk4) - velocities(scene, dop)).max() < 1e-7


def test_dop853_conserves_energy():
    scene = preset("paper-heterogeneous")
    settings = RunSettings(tau_end=30.0, frame_every_tau=1.0)
    taus, y = solve(scene, settings, "dop853", rtol=1e-11)
    eq = Equations.of(scene)
    n = eq.n
    q, p = y[:, :2 * n].reshape(-1, n, 2), y[:, 2 * n:].reshape(-1, n, 2)
    kinetic = 0.5 * ((p**2).sum(axis=-1) / eq.inv_mbar).sum(axis=1)
    d = eq.pair_d0 + q[:, eq.pair_j] - q[:, eq.pair_i]
    pot = (0.4 * eq.pair_kbar * np.maximum(eq.pair_c - np.linalg.norm(d, axis=-1), 0) ** 2.5).sum(axis=1)
    dw = -eq.wall_gap - (q[:, eq.wall_bead] * eq.wall_normal).sum(axis=-1)
    pot += (0.4 * eq.wall_kbar * np.maximum(dw, 0) ** 2.5).sum(axis=1)
    e = kinetic + pot
    assert np.abs(e / e[0] - 1).max() < 1e-8


@pytest.mark.usefixtures("lammps_module")
def test_lammps_agrees_with_the_reference():
    """Two independent codes on the same equations: LAMMPS at dt = 0.01 tau is within its dt^2 error."""
    scene = preset("paper-homogeneous")
    settings = RunSettings(tau_end=50.0, frame_every_tau=1.0)
    series = run_lammps(scene, None, settings, progress=False)
    _, dop = solve(scene, settings, "dop853", rtol=1e-11)
    v = velocities(scene, dop)
    assert np.abs(series.vx / scene.v0_m_s - v[..., 0]).max() < 1e-4
    assert np.abs(series.vy / scene.v0_m_s - v[..., 1]).max() < 1e-4


def test_a_new_contact_is_reported():
    scene = preset("paper-heterogeneous")
    frames = initial_state(scene)[None, :].repeat(2, axis=0)
    upper, lower = scene.bead_position(2, 10), scene.bead_position(1, 10)
    frames[1, 2 * upper + 1] = -0.55  # light beads 2 R1 apart, radii R1 / 2: 1.05 R1 closer overlaps
    frames[1, 2 * lower + 1] = 0.5
    with pytest.raises(ModelBreakdown, match="chain 1 bead 10 and chain 2 bead 10 came into contact"):
        check_model(scene, frames)
    frames[1, 2 * upper + 1] = -1.2
    frames[1, 2 * lower + 1] = 0.0
    with pytest.raises(ModelBreakdown, match="moved"):
        check_model(scene, frames)

"""The reference ODE solver: the paper's equations by hand, convergence, conservation, 1D anchors, LAMMPS."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlmp import RunSettings, chain_1d, preset, run_lammps
from granlmp.analysis import compare
from granlmp.physics import HERTZ, prepare
from granlmp import run_reference
from granlmp.engines.reference.equations import Equations, ModelBreakdown, check_model, initial_state
from granlmp.engines.reference.integrators import rk4_step, solve

from anchors import CONTACT_TIME_FACTOR

E, NU, R1, RHO = 193e9, 0.3, 0.0125, 7930.0


def velocities(scene, frames):
    """(n_frames, n_beads, 2) velocities in V0 from dimensionless frames."""
    n = len(scene.beads)
    return frames[:, 2 * n:].reshape(len(frames), n, 2) / scene.v0_bar


def slope(dts, errors):
    return float(np.polyfit(np.log(dts), np.log(errors), 1)[0])


# --------------------------------------------------------------------------- the equations, by hand

def test_paper_equations_by_hand():
    """Forces on an interior excited-chain bead (eq. 4), the last excited bead at the right wall (A2),
    the first one on the bottom wall (A1) and a coupling bead (A6), written out as in the paper's
    appendix, against the vectorized right-hand side, at random small displacements."""
    scene = preset("paper-homogeneous")
    eq = Equations.of(scene)
    N = 20
    # eq. 2 written out (SPEC sec. 2), not the code's coefficients: k = 4/3 E* sqrt(R*), E* = E / (2 (1 - nu^2))
    e_star = E / (2 * (1 - NU**2))
    R2 = (math.sqrt(2) - 1) * R1
    alpha = 4 / 3 * e_star * math.sqrt(R1 * R1 / (R1 + R1))
    eta = 4 / 3 * e_star * math.sqrt(R1 * R2 / (R1 + R2))
    assert HERTZ.pair_coefficient(E, NU, R1, E, NU, R1) == pytest.approx(alpha, rel=1e-14)
    assert HERTZ.pair_coefficient(E, NU, R1, E, NU, R2) == pytest.approx(eta, rel=1e-14)
    # the sqrt(2) of the paper's appendix: the code's wall coefficient over the heavy-heavy one
    assert HERTZ.wall_coefficient(E, NU, R1, E, NU) == pytest.approx(math.sqrt(2) * alpha, rel=1e-14)
    m1 = 4 / 3 * math.pi * RHO * R1**3
    m3 = 4 / 3 * math.pi * RHO * ((math.sqrt(2) - 1) * R1) ** 3
    # Overlaps are ~1e-6 of the centre distances, so each force carries a rounding error of ~1e-10 of
    # a typical contact force; compare to that, not to the (often cancelling) sum.
    tol = 1e-10 * alpha * (3e-5 * R1) ** 1.5
    rng = np.random.default_rng(3)
    for trial in range(5):
        u = rng.uniform(-1, 1, size=(len(scene.beads), 2)) * 3e-5 * R1   # m
        acc = eq.accelerations(u / R1) * R1 * scene.zeta                  # m/s^2

        def x(j, i): return u[scene.bead_position(j, i), 0]
        def y(j, i): return u[scene.bead_position(j, i), 1]
        def p(delta): return max(delta, 0.0) ** 1.5
        s2 = math.sqrt(2)

        # eq. 4, excited chain, bead i (2 <= i <= N - 1)
        i = 7
        D_prev = math.hypot(2 * R1 + x(1, i) - x(1, i - 1), y(1, i) - y(1, i - 1))
        D_next = math.hypot(2 * R1 + x(1, i + 1) - x(1, i), y(1, i) - y(1, i + 1))
        D_up = math.hypot(x(1, i) - x(2, i), 2 * R1 + y(2, i) - y(1, i))
        C_prev = math.hypot(R1 + x(1, i) - x(3, i - 1), R1 + y(3, i - 1) - y(1, i))
        C_next = math.hypot(R1 + x(3, i) - x(1, i), R1 + y(3, i) - y(1, i))
        fx = (alpha * ((2 * R1 + x(1, i) - x(1, i - 1)) / D_prev * p(2 * R1 - D_prev)
                       - (2 * R1 + x(1, i + 1) - x(1, i)) / D_next * p(2 * R1 - D_next)
                       + (x(1, i) - x(2, i)) / D_up * p(2 * R1 - D_up))
              + eta * ((R1 + x(1, i) - x(3, i - 1)) / C_prev * p(s2 * R1 - C_prev)
                       - (R1 + x(3, i) - x(1, i)) / C_next * p(s2 * R1 - C_next)))
        fy = (alpha * ((y(1, i) - y(1, i - 1)) / D_prev * p(2 * R1 - D_prev)
                       + (y(1, i) - y(1, i + 1)) / D_next * p(2 * R1 - D_next)
                       - (2 * R1 + y(2, i) - y(1, i)) / D_up * p(2 * R1 - D_up)
                       + s2 * p(0 - y(1, i)))
              + eta * (-(R1 + y(3, i - 1) - y(1, i)) / C_prev * p(s2 * R1 - C_prev)
                       - (R1 + y(3, i) - y(1, i)) / C_next * p(s2 * R1 - C_next)))
        col = scene.bead_position(1, i)
        assert m1 * acc[col] == pytest.approx([fx, fy], rel=1e-9, abs=tol)

        # A2, excited chain, last bead: its x equation holds the right wall, -sqrt(2) (x - 0)_+^(3/2)
        i = N
        D_prev = math.hypot(2 * R1 + x(1, i) - x(1, i - 1), y(1, i) - y(1, i - 1))
        D_up = math.hypot(x(1, i) - x(2, i), 2 * R1 + y(2, i) - y(1, i))
        C_prev = math.hypot(R1 + x(1, i) - x(3, i - 1), R1 + y(3, i - 1) - y(1, i))
        fx = (alpha * ((2 * R1 + x(1, i) - x(1, i - 1)) / D_prev * p(2 * R1 - D_prev) - s2 * p(x(1, i) - 0)
                       + (x(1, i) - x(2, i)) / D_up * p(2 * R1 - D_up))
              + eta * (R1 + x(1, i) - x(3, i - 1)) / C_prev * p(s2 * R1 - C_prev))
        assert m1 * acc[scene.bead_position(1, i), 0] == pytest.approx(fx, rel=1e-9, abs=tol)

        # A1, excited chain, first bead: its y equation holds the bottom wall, +sqrt(2) (0 - y)_+^(3/2)
        i = 1
        D_next = math.hypot(2 * R1 + x(1, i + 1) - x(1, i), y(1, i) - y(1, i + 1))
        D_up = math.hypot(x(1, i) - x(2, i), 2 * R1 + y(2, i) - y(1, i))
        C_next = math.hypot(R1 + x(3, i) - x(1, i), R1 + y(3, i) - y(1, i))
        fy = (alpha * ((y(1, i) - y(1, i + 1)) / D_next * p(2 * R1 - D_next)
                       - (2 * R1 + y(2, i) - y(1, i)) / D_up * p(2 * R1 - D_up) + s2 * p(0 - y(1, i)))
              - eta * (R1 + y(3, i) - y(1, i)) / C_next * p(s2 * R1 - C_next))
        assert m1 * acc[scene.bead_position(1, i), 1] == pytest.approx(fy, rel=1e-9, abs=tol)

        # A6, coupling bead i (1 <= i <= N - 1): four heavy neighbours
        i = 11
        L1 = math.hypot(R1 + x(3, i) - x(1, i), R1 + y(3, i) - y(1, i))              # lower left
        R1_ = math.hypot(R1 + x(1, i + 1) - x(3, i), R1 + y(3, i) - y(1, i + 1))     # lower right
        L2 = math.hypot(R1 + x(3, i) - x(2, i), R1 + y(2, i) - y(3, i))              # upper left
        R2_ = math.hypot(R1 + x(2, i + 1) - x(3, i), R1 + y(2, i + 1) - y(3, i))     # upper right
        fx = eta * ((R1 + x(3, i) - x(1, i)) / L1 * p(s2 * R1 - L1)
                    - (R1 + x(1, i + 1) - x(3, i)) / R1_ * p(s2 * R1 - R1_)
                    + (R1 + x(3, i) - x(2, i)) / L2 * p(s2 * R1 - L2)
                    - (R1 + x(2, i + 1) - x(3, i)) / R2_ * p(s2 * R1 - R2_))
        fy = eta * ((R1 + y(3, i) - y(1, i)) / L1 * p(s2 * R1 - L1)
                    + (R1 + y(3, i) - y(1, i + 1)) / R1_ * p(s2 * R1 - R1_)
                    - (R1 + y(2, i) - y(3, i)) / L2 * p(s2 * R1 - L2)
                    - (R1 + y(2, i + 1) - y(3, i)) / R2_ * p(s2 * R1 - R2_))
        assert m3 * acc[scene.bead_position(3, i)] == pytest.approx([fx, fy], rel=1e-9, abs=tol)


def test_heavy_heavy_coefficient_is_one():
    eq = Equations.of(preset("chain-1d"))
    assert eq.pair_kbar * eq.inv_mbar[0] == pytest.approx(np.ones(19), rel=1e-12)


# --------------------------------------------------------------------------- convergence

def test_rk4_step_is_fourth_order_on_a_smooth_ode():
    # y' = -y over tau = 1: global error ~ h^4
    def run(h):
        y = np.array([1.0])
        for k in range(round(1 / h)):
            y = rk4_step(lambda t, y: -y, k * h, y, h)
        return abs(y[0] - math.exp(-1))
    assert slope([0.1, 0.05, 0.025], [run(h) for h in (0.1, 0.05, 0.025)]) == pytest.approx(4.0, abs=0.1)


def test_convergence_orders_rk4_and_lammps(lammps_module):
    """Slopes of the error against dt, from three dt's, on a short homogeneous run (ground truth DOP853).

    LAMMPS's velocity Verlet converges at order 2. RK4 converges at order 2.5, not 4: the Hertz force
    k delta^(3/2) grows as (t - t0)^(3/2) from the instant t0 a contact closes (at t = 0 here) or opens, so
    the acceleration has no bounded second derivative there, and a step across such an instant has a
    local error of order h^(5/2) instead of h^5 (see validation/reference.md).
    """
    scene = preset("paper-homogeneous")
    base = RunSettings(tau_end=20.0, dt_tau=0.01, frame_every_tau=1.0)
    truth = velocities(scene, solve(scene, base, "dop853", rtol=1e-13)[1])
    dts = [0.1, 0.05, 0.025]
    rk4 = [np.abs(velocities(scene, solve(scene, RunSettings(tau_end=20.0, dt_tau=dt, frame_every_tau=1.0),
                                          "rk4")[1]) - truth).max() for dt in dts]
    print("RK4 max |dv|/V0 at dt", dts, rk4, "slope", slope(dts, rk4))
    # theory 2.5 asymptotically; measured fit 2.63 (local slopes 2.74, 2.53; validation/reference.md: fit 2.59 with
    # 0.0125 added): the band is that fit +-0.3, and excludes both order 2 and order 4 (3.7-4 on a smooth ODE)
    assert 2.3 < slope(dts, rk4) < 2.9
    ldts = [0.04, 0.02, 0.01]
    lam = []
    for dt in ldts:
        s = run_lammps(scene, None, RunSettings(tau_end=20.0, dt_tau=dt, frame_every_tau=1.0), progress=False)
        lam.append(np.abs(np.stack([s.vx, s.vy], axis=-1) / scene.v0_m_s - truth).max())
    print("LAMMPS max |dv|/V0 at dt", ldts, lam, "slope", slope(ldts, lam))
    assert slope(ldts, lam) == pytest.approx(2.0, abs=0.1)   # measured 2.00 (validation/reference.md: 2.00, 2.00)


def test_rk4_and_dop853_agree():
    scene = preset("paper-homogeneous")
    _, rk4 = solve(scene, RunSettings(tau_end=20.0, dt_tau=0.005, frame_every_tau=1.0), "rk4")
    _, dop = solve(scene, RunSettings(tau_end=20.0, dt_tau=0.01, frame_every_tau=1.0), "dop853", rtol=1e-13)
    diff = np.abs(velocities(scene, rk4) - velocities(scene, dop)).max()
    print("RK4 (dt 0.005) vs DOP853 (rtol 1e-13): max |dv|/V0 =", diff)
    # measured 3.0e-10 (validation/reference.md: RK4 3.0e-9 at dt 0.0125, falling as dt^2.5 -> 3e-10 at 0.005);
    # a factor 3
    assert diff < 1e-9


# measured 1.0e-9 (rk4, dt 0.01) and 2.0e-9 (dop853, rtol 1e-12) to tau 60: a factor 5-10;
# validation/REPORT.md: 2.8e-8 (dop853) to tau 400
@pytest.mark.parametrize("method, bound", [("rk4", 1e-8), ("dop853", 1e-8)])
def test_energy_is_conserved(method, bound):
    scene = preset("paper-heterogeneous")
    series = run_reference(scene, None, RunSettings(tau_end=60.0, frame_every_tau=0.5), method=method,
                           rtol=1e-12)
    e = series.total_energy
    drift = np.abs(e / e[0] - 1).max()
    print(f"{method}: relative energy drift {drift:.2e} over tau = 60")
    assert e[0] == pytest.approx(0.5 * prepare(scene).mass[0] * scene.v0_m_s**2, rel=1e-14)
    assert drift < bound


# --------------------------------------------------------------------------- analytic anchors

def test_chain_1d_anchors():
    """SPEC: leading wave 0.682 V0 carrying about 99.4 % of the energy; beads 1 and 2 rebound at
    about -0.071 V0 and -0.030 V0."""
    scene = chain_1d(n=40, walls=())
    s = run_reference(scene, None, RunSettings(tau_end=120.0, dt_tau=0.01, frame_every_tau=0.5), method="rk4")
    peaks = s.vx.max(axis=0) / s.v0_m_s
    # SPEC's 0.682 is given to +-5e-4; measured 0.68207-0.68166 (at most 3.4e-4 off) on beads 10-15: the wave has
    # formed (bead 2: 0.751, bead 5: 0.691) and has passed them whole by tau 120 (it is at bead 16-17)
    assert peaks[9:15] == pytest.approx(np.full(6, 0.682), abs=1e-3)
    final = s.vx[-1] / s.v0_m_s
    # SPEC's -0.071 and -0.030 to +-5e-4; measured -0.07109 and -0.03027
    assert final[0] == pytest.approx(-0.071, abs=1e-3) and final[1] == pytest.approx(-0.030, abs=1e-3)
    energy = s.kinetic_energy[-1] + s.potential_energy[-1]
    lead = int(np.argmax(final))
    # SPEC sec. 2: about 99.4 %; measured 0.99366, the same to 3e-6 for any window of +-3 to +-8 beads (the wave's
    # support is ~5 diameters), so +-6 beads takes the whole wave and nothing else of note
    share = energy[lead - 6:lead + 6].sum() / energy.sum()
    assert share == pytest.approx(0.994, abs=1e-3)


def test_two_bead_collision_against_hertz():
    """Max overlap and contact time of two equal spheres against Johnson's formulas (SPEC, analytic anchors), with
    the contact time's exact factor 2 (2/5) B(2/5, 1/2) (15/16)^(2/5) = 2.86827 (tests/anchors.py: twice the time
    of m* x'' = -k x^1.5 from v to rest; Johnson prints 2.868, 9.3e-5 below it)."""
    scene = chain_1d(n=2, walls=())
    # a frame every step, 0.01 tau apart
    s = run_reference(scene, None, RunSettings(tau_end=20.0, dt_tau=0.01, frame_every_tau=0.01),
                      method="dop853", rtol=1e-12)
    m_star, r_star = prepare(scene).mass[0] / 2, R1 / 2
    e_star = E / (2 * (1 - NU**2))
    v = scene.v0_m_s
    delta_max = (15 * m_star * v**2 / (16 * e_star * math.sqrt(r_star))) ** 0.4
    t_contact = CONTACT_TIME_FACTOR * (m_star**2 / (r_star * e_star**2 * v)) ** 0.2
    delta = -(s.ux[:, 1] - s.ux[:, 0])
    # the largest frame is measured 3.7e-7 low (frames 0.01 tau apart on a 15.4-tau contact); the vertex of the
    # parabola through it and its neighbours is measured 1.3e-11 off, so rel 1e-9 leaves a factor ~80
    k = int(np.argmax(delta))
    d0, d1, d2 = delta[k - 1:k + 2]
    refined = d1 + (d2 - d0) ** 2 / (8 * (2 * d1 - d0 - d2))
    assert refined == pytest.approx(delta_max, rel=1e-9)
    n = int(np.flatnonzero((delta[:-1] > 0) & (delta[1:] <= 0))[0])
    t_end = s.time_s[n] + delta[n] / (delta[n] - delta[n + 1]) * (s.time_s[n + 1] - s.time_s[n])
    # measured 2.7e-12 against the exact factor (DOP853 at rtol 1e-12; the overlap is linear in t where it closes,
    # so the interpolation adds nothing): rel 1e-9 leaves a factor ~400 and rejects Johnson's rounded 2.868
    # (9.3e-5 off) by a factor 1e5
    assert t_end == pytest.approx(t_contact, rel=1e-9)


# --------------------------------------------------------------------------- against LAMMPS, and checks

def test_lammps_agrees_with_the_reference(lammps_module):
    """Two independent codes on the same equations: LAMMPS at dt = 0.01 tau is within its dt^2 error."""
    scene = preset("paper-homogeneous")
    settings = RunSettings(tau_end=50.0, frame_every_tau=0.5)
    c = compare(run_lammps(scene, None, settings, progress=False), run_reference(scene, None, settings))
    print(c.text())
    # measured 5.8e-7 (heavy) and 8.3e-6 (all) to tau 50: factors 34 and 12; validation/reference.md to tau 150:
    # 3.8e-6 heavy, 4.3e-5 coupling
    assert c.max_dv_heavy < 2e-5 and c.max_dv_all < 1e-4


def test_a_new_contact_is_reported():
    scene = preset("paper-heterogeneous")
    frames = initial_state(scene)[None, :].repeat(2, axis=0)
    upper, lower = scene.bead_position(2, 10), scene.bead_position(1, 10)
    frames[1, 2 * upper + 1] = -0.55  # light beads 2 R1 apart, radii R1 / 2: 1.05 R1 closer overlaps
    frames[1, 2 * lower + 1] = 0.5
    with pytest.raises(ModelBreakdown, match="chain 1 bead 10 and chain 2 bead 10 came into contact"):
        check_model(scene, frames)
    frames[1, 2 * upper + 1] = -1.2   # 1.2 R1 > check_model's reach, the largest radius (R1)
    frames[1, 2 * lower + 1] = 0.0
    with pytest.raises(ModelBreakdown, match="moved"):
        check_model(scene, frames)


@pytest.mark.parametrize("method", ["rk4", "dop853"])
def test_series_time_step_and_frames_are_in_seconds(method, tmp_path):
    """dt and the frame times in series.h5 are in s: dt_tau / sqrt(zeta), with SPEC's zeta of eq. 5
    computed here from the steel constants (sqrt(zeta) = 1.388e5 1/s, SPEC sec. 2)."""
    import h5py

    sqrt_zeta = math.sqrt(E / (2 * math.sqrt(2) * math.pi * RHO * R1**2 * (1 - NU**2)))
    assert sqrt_zeta == pytest.approx(1.388e5, rel=1e-3)
    settings = RunSettings(dt_tau=0.02, tau_end=10.0, frame_every_tau=0.5)
    run_reference(preset("chain-1d"), tmp_path / "run", settings, method=method)
    with h5py.File(tmp_path / "run" / "series.h5") as f:
        assert f.attrs["dt"] == pytest.approx(0.02 / sqrt_zeta, rel=1e-12)
        assert f.attrs["zeta"] == pytest.approx(sqrt_zeta**2, rel=1e-12)
        np.testing.assert_allclose(f["series/time"][()], np.arange(21) * 0.5 / sqrt_zeta, rtol=1e-12)
        np.testing.assert_allclose(f["series/tau"][()], np.arange(21) * 0.5, rtol=1e-12)

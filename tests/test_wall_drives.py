"""Moved walls: a wall's displacement in time (granlmp/model/drives.py WallDrive) in both engines.

Expected numbers come from mechanics, not from the code: a bead at rest against a wall that moves at a constant
speed V leaves it at 2 V (an elastic bounce off a moving mirror, whatever the contact law), after a Hertz
collision of relative speed V (peak overlap (5 m V^2 / 4 k)^(2/5), Hertz's contact law); the wall's work is the
bead's 2 m V^2; a wall pressed slowly into a chain between two walls holds the static chain's law U = (N - 1)
(F / k_pair)^(2/3) + 2 (F / k_wall)^(2/3) (N beads in series); and a driven scene's energy is the work done on it.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from granlmp import Precompression, RunSettings, engines
from granlmp.engines.lammps.drives import signal_formula
from granlmp.engines.reference.equations import ModelBreakdown, check_model
from granlmp.errors import SceneError
from granlmp.model import BeadKind, ChannelLayout, Excitation, Material, Scene, Segment, units
from granlmp.model.dissipation import Damping
from granlmp.engines.reference.integrators import solve_with_dissipation
from granlmp.model.drives import Drive, Signal, WallDrive, drives_from_list
from granlmp.physics.drives import signal_rate, signal_value
from granlmp.physics.prepared import as_prepared

from scenes import light_channel

STEEL = Material("steel", 193e9, 0.3, 7930.0)
SIGNALS = [Signal("harmonic", amplitude=2e-7, frequency_hz=1500.0, duration_s=1.1e-3, start_s=1e-4, unit="m"),
           Signal("tone_burst", amplitude=1e-7, frequency_hz=4000.0, cycles=5, unit="m"),
           Signal("chirp", amplitude=1e-7, start_hz=500.0, end_hz=6000.0, duration_s=2e-3, unit="m"),
           Signal("half_sine", amplitude=-3e-7, duration_s=4e-4, start_s=2e-4, unit="m"),
           Signal("ramp", amplitude=1e-3, duration_s=5e-4, start_s=1e-4, unit="m"),
           Signal("table", times_s=(0.0, 1e-4, 3e-4, 6e-4), values=(0.0, 2e-7, -1e-7, 5e-8), unit="m")]


def chain(n: int, walls=("right",), **changes) -> Scene:
    """A chain of ``n`` steel beads (R = 12.5 mm) at rest, touching the ``walls``; its right wall moved by
    ``changes``' drives."""
    scene = Scene(name="wall-driven", materials=(STEEL,), kinds=(BeadKind("heavy", 0.0125, "steel"),),
                  layout=ChannelLayout((Segment("heavy", n),), chains=1), walls=walls,
                  excitation=Excitation(v0_bar=1e-4, at_rest=True),
                  drives=(WallDrive("right", Signal("ramp", amplitude=1e-3, duration_s=1.0, unit="m")),))
    return scene.with_changes(**changes) if changes else scene


def test_a_displacement_stays_where_it_ends_and_moves_at_its_rate():
    for s in SIGNALS:
        t = np.array([s.start_s - 1e-9, s.end_s, s.end_s + 1e-3])
        u = signal_value(s, t)
        assert u[0] == 0.0 and u[1] == u[2]
        assert u[1] == pytest.approx(float(signal_value(s, s.end_s - 1e-12)), abs=1e-6 * abs(s.amplitude))   # continuous
        assert signal_rate(s, t[2]) == 0.0
        # the rate is the displacement's derivative (central differences inside the segments)
        ts = np.linspace(s.start_s + 1e-6, s.end_s - 1e-6, 997)
        h = 1e-10
        ts = ts[np.abs(ts[:, None] - s.start_s - np.array(s.times_s or [0.0])).min(axis=1) > 4 * h]   # off the rows
        numeric = (signal_value(s, ts + h) - signal_value(s, ts - h)) / (2 * h)
        np.testing.assert_allclose(signal_rate(s, ts), numeric, rtol=1e-4, atol=1e-6 * abs(s.amplitude) / s.length_s
                                   if s.kind != "table" else 1e-6)
    ramp = SIGNALS[4]
    assert signal_value(ramp, ramp.start_s + 2e-4) == pytest.approx(1e-3 * 2e-4, rel=1e-12)
    assert signal_value(ramp, 1.0) == pytest.approx(1e-3 * 5e-4, rel=1e-12)


def test_lammps_evaluates_the_same_displacements(lammps_module):
    lmp = lammps_module.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        lmp.commands_string("units si\nregion box block 0 1 0 1 0 1\ncreate_box 1 box\nvariable s equal 0.0")
        for n, s in enumerate(SIGNALS):
            lmp.command(f"variable u{n} equal {signal_formula(s, 'v_s')}")
            times = np.linspace(-1e-4, s.length_s + 2e-4, 61)
            got = []
            for t in times:
                lmp.command(f"variable s equal {float(t)!r}")
                got.append(lmp.extract_variable(f"u{n}"))
            np.testing.assert_allclose(got, signal_value(s, times + s.start_s), rtol=1e-12,
                                       atol=1e-12 * abs(s.amplitude) * (s.length_s if s.kind == "ramp" else 1.0),
                                       err_msg=s.kind)
    finally:
        lmp.close()


def _bounce(n_steps_per_contact: float):
    """The one-bead bounce off a wall moving at V: (scene, V, bead mass, wall k, peak overlap, contact tau)."""
    speed = 0.01
    p = as_prepared(chain(1))
    m, k = p.mass[0], p.network.wall_k[0]
    peak = (5 * m * speed ** 2 / (4 * k)) ** 0.4
    contact_s = 2.9432 * peak / speed   # Hertz's collision time
    # the wall moves on a while after the bead has left it (at 2 V), then stops
    scene = chain(1, drives=(WallDrive("right", Signal("ramp", amplitude=speed, duration_s=1.5 * contact_s, unit="m")),))
    return scene, speed, m, k, peak, contact_s / units.seconds_per_tau(scene.zeta)


def test_a_wall_at_constant_speed_throws_a_bead_off_at_twice_its_speed():
    scene, speed, m, k, peak, contact_tau = _bounce(200)
    dt = contact_tau / 200
    settings = RunSettings(tau_end=round(2 * contact_tau, 1), dt_tau=dt, frame_every_tau=10 * dt)
    runs = {e: engines.run(e, scene, None, settings) for e in ("lammps", "verlet", "rk4", "dop853")}
    for engine, s in runs.items():
        # the right wall pushes towards -x
        assert s.vx[-1, 0] == pytest.approx(-2 * speed, rel=1e-7, abs=0), engine
        assert s.drive_work[-1] == pytest.approx(2 * m * speed ** 2, rel=1e-7, abs=0), engine
        assert s.wall_force["right"][:, 0].max() == pytest.approx(k * peak ** 1.5, rel=1e-4, abs=0), engine
        # the energy it holds is the work done on it, in contact too
        assert np.abs(s.total_energy - s.drive_work).max() <= 2e-5 * 2 * m * speed ** 2, engine
        assert s.attrs["drive_work_method"].startswith("integrated"), engine
        # the wall stands where it was pushed to, in the series
        stop = 1.5 * contact_tau * units.seconds_per_tau(scene.zeta)
        np.testing.assert_allclose(s.wall_displacement[:, 0], speed * np.minimum(s.time_s, stop), rtol=1e-12)
    lmp, verlet = runs["lammps"], runs["verlet"]
    assert np.abs(lmp.vx - verlet.vx).max() <= 1e-9 * speed
    assert np.abs(lmp.drive_work - verlet.drive_work).max() <= 1e-9 * 2 * m * speed ** 2
    assert np.abs(lmp.wall_force["right"] - verlet.wall_force["right"]).max() <= 1e-9 * k * peak ** 1.5
    # a spectrum over the drive takes the wall's displacement (m)
    from granlmp.analysis.spectra import signal
    moved, unit = signal(lmp, "drive:right_wall")
    assert unit == "m" and np.array_equal(moved, lmp.wall_displacement[:, 0])
    # the energy bound (granlmp/physics/drives.py) holds what the bead carries away
    assert as_prepared(scene).energy_bound_j >= 2 * m * speed ** 2


def test_a_wall_pressed_slowly_into_a_chain_holds_the_static_hertz_law():
    n, travel = 6, 1e-6
    base = chain(n, walls=("left", "right"))
    ramp = 20000 * units.seconds_per_tau(base.zeta)
    times = np.linspace(0.0, ramp, 101)   # an S-curve: it starts and stops without a jump in speed
    curve = Signal("table", times_s=tuple(times), values=tuple(travel * 0.5 * (1 - np.cos(np.pi * times / ramp))),
                   unit="m")
    scene = base.with_changes(drives=(WallDrive("right", curve),))
    p = as_prepared(scene)
    k_pair, k_wall = p.network.pair_k[0], p.network.wall_k[0]
    static = brentq(lambda f: (n - 1) * (f / k_pair) ** (2 / 3) + 2 * (f / k_wall) ** (2 / 3) - travel, 1e-9, 1e6)
    s = engines.run("rk4", scene, None, RunSettings(tau_end=30000.0, dt_tau=1.0, frame_every_tau=20.0))
    held = s.time_s > 22000 * units.seconds_per_tau(scene.zeta)
    for wall, bead in (("right", -1), ("left", 0)):
        assert s.wall_force[wall][held, bead].mean() == pytest.approx(static, rel=1e-4), wall
    energy = (n - 1) * 0.4 * k_pair * (static / k_pair) ** (5 / 3) + 2 * 0.4 * k_wall * (static / k_wall) ** (5 / 3)
    assert s.total_energy[held].mean() == pytest.approx(energy, rel=1e-4)
    assert s.drive_work[-1] == pytest.approx(energy, rel=1e-3)


def test_lammps_and_verlet_agree_on_a_damped_precompressed_chain_shaken_by_its_wall():
    base = chain(8, precompression=Precompression(force_n=20.0),
                 damping=(Damping(("steel", "steel"), "coeff_restitution", 0.9),))
    shake = Signal("tone_burst", amplitude=2e-9, frequency_hz=3000.0, cycles=4, unit="m")
    scene = base.with_changes(drives=(WallDrive("right", shake),))
    settings = RunSettings(tau_end=800.0, dt_tau=0.2, frame_every_tau=2.0)
    runs = {e: engines.run(e, scene, None, settings) for e in ("lammps", "verlet", "rk4")}
    lmp, verlet, rk4 = runs["lammps"], runs["verlet"], runs["rk4"]
    v_max = np.abs(rk4.vx).max()
    assert v_max > 0 and rk4.drive_work.max() > 0
    # LAMMPS's steps are the reference's Verlet's: the same to the static state's rounding
    assert np.abs(lmp.vx - verlet.vx).max() <= 1e-6 * v_max
    assert np.abs(lmp.drive_work - verlet.drive_work).max() <= 1e-6 * np.abs(verlet.drive_work).max()
    # and both within Verlet's second order of RK4
    assert np.abs(verlet.vx - rk4.vx).max() <= 1e-2 * v_max
    for s in runs.values():   # E + D - W is the static state's (zero) throughout
        assert np.abs(s.balance_energy).max() <= 1e-3 * s.most_energy_held_j


@pytest.mark.filterwarnings("ignore:reference verlet run finished with relative energy drift")   # damped: first order
def test_a_pushed_bead_and_a_moved_wall_in_one_scene():
    # a free damped chain: a half-sine force on its first bead, and its right wall shaken; no left wall
    push = Drive(1, 1, Signal("half_sine", amplitude=0.05, duration_s=1e-4), name="pusher")
    shake = WallDrive("right", Signal("tone_burst", amplitude=5e-8, frequency_hz=4000.0, cycles=3, unit="m"))
    scene = chain(6, drives=(push, shake), damping=(Damping(("steel", "steel"), "coeff_restitution", 0.8),))
    settings = RunSettings(tau_end=120.0, dt_tau=0.05, frame_every_tau=1.0)
    runs = {e: engines.run(e, scene, None, settings) for e in ("lammps", "verlet", "rk4")}
    v_max = np.abs(runs["rk4"].vx).max()
    # LAMMPS keeps positions (0.1 m: 1.4e-17 m apart in doubles) where the reference keeps displacements: on
    # overlaps of nanometres, a force differs by some 1e-8 of itself, the two runs by no more
    assert np.abs(runs["lammps"].vx - runs["verlet"].vx).max() <= 1e-7 * v_max
    assert np.abs(runs["lammps"].drive_work - runs["verlet"].drive_work).max() <= 1e-7 * runs["rk4"].most_energy_held_j
    # E(t) + D(t) = W(t), both drives' work in it, to RK4's accuracy; Verlet's damping, as LAMMPS's, sees half-step
    # velocities and the wall's speed over the last step, first order in dt: its work within 1 % of RK4's
    rk4 = runs["rk4"]
    assert np.abs(rk4.balance_energy).max() <= 1e-5 * rk4.most_energy_held_j
    assert runs["verlet"].drive_work[-1] == pytest.approx(rk4.drive_work[-1], rel=1e-2)
    # the numpy definition steps as the compiled loop does
    taus, frames, _, work = solve_with_dissipation(scene, settings, method="verlet", compiled=False)
    _, compiled, _, compiled_work = solve_with_dissipation(scene, settings, method="verlet")
    np.testing.assert_allclose(frames, compiled, rtol=1e-9, atol=1e-12 * np.abs(compiled).max())
    np.testing.assert_allclose(work, compiled_work, rtol=1e-9, atol=1e-12 * np.abs(compiled_work).max())


@pytest.mark.filterwarnings("ignore:LAMMPS run finished with relative energy drift")   # its energies leave them out
def test_a_moved_wall_that_reaches_a_bead_it_did_not_touch_is_refused():
    # a heavy bead then light ones (R = 6.25 mm) in a channel sized for the heavy: the top wall touches the heavy
    # bead and starts 6.25 mm clear of the light ones
    light = light_channel()
    scene = light.with_changes(layout=ChannelLayout((Segment("heavy", 1), Segment("light", 3)), chains=1),
                               excitation=Excitation(v0_bar=1e-4, at_rest=True), walls=("top", "right"),
                               drives=(WallDrive("top", Signal("ramp", amplitude=5.0, duration_s=2e-3, unit="m")),))
    p = as_prepared(scene)
    top = p.network.wall_bead[p.network.wall_index == 0]
    assert top.tolist() == [0]
    at_rest = np.zeros((2, 4 * p.n_beads))
    taus = np.array([1e-3, 1.5e-3]) / units.seconds_per_tau(scene.zeta)   # 5 mm (clear), then 7.5 mm down
    check_model(p, at_rest[:1], taus[:1])
    with pytest.raises(ModelBreakdown, match=r"moved top wall reached chain 1 bead 2 \(frame 1\)"):
        check_model(p, at_rest, taus)
    # LAMMPS pushes them all the same: the series says so
    with pytest.warns(RuntimeWarning, match="moved top wall pushed chain 1 bead 2, which did not touch it"):
        series = engines.run("lammps", scene, None, RunSettings(tau_end=240.0, dt_tau=0.02, frame_every_tau=2.0))
    assert series.attrs["contacts_outside_network"] >= 1
    # a moved wall that touches no bead at t = 0 would push nothing in the equations: refused
    with pytest.raises(SceneError, match="touches no bead at t = 0"):
        as_prepared(light.with_changes(walls=("top", "right"), drives=(WallDrive("top", SIGNALS[4]),))).wall_drives


@pytest.mark.parametrize("entry, message", [
    ({"wall": "left", "signal": "ramp", "speed_m_s": 1e-3, "duration_s": 1e-3}, "does not have"),
    ({"chain": 1, "index": 1, "signal": "ramp", "amplitude_n": 1.0, "duration_s": 1e-3}, "not a valid signal for a force"),
    ({"wall": "right", "signal": "table", "times_s": [0.0, 1e-4], "displacements_m": [1e-7, 0.0]}, "start at 0 m"),
    ({"wall": "right", "signal": "ramp", "speed_m_s": 0.0, "duration_s": 1e-3}, "must not be 0"),
    ({"wall": "right", "signal": "ramp", "speed_m_s": 1e-3}, "needs duration_s"),
    ({"wall": "right", "signal": "harmonic", "amplitude_n": 1.0, "frequency_hz": 1e3, "duration_s": 1e-3},
     "amplitude_n"),
])
def test_bad_wall_drives_get_one_line(entry, message):
    with pytest.raises(SceneError, match=message) as info:
        chain(3).with_changes(drives=drives_from_list([entry]))
    assert "\n" not in str(info.value)


def test_an_undriven_scene_s_energy_bound_is_its_impact_energy_to_the_bit():
    # the decks write it into their energy guard: an undriven deck must stay what it was
    import granlmp

    for v0_bar in (7e-5, 3e-4, 2e-3):
        p = as_prepared(granlmp.preset("paper-homogeneous").with_changes(
            excitation=Excitation(v0_bar=v0_bar)))
        assert p.energy_bound_j == p.impact_energy_j

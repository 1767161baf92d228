"""Driven beads: the signals (numpy and LAMMPS's formulas), the engines' agreement, the drives' work, bad input.

Expected numbers come from the signals' definitions (granlmp/model/drives.py), the impulse theorem (a chain free
of walls gains the momentum integral F dt, 2 A D / pi for a half-sine) and energy conservation (a driven elastic
scene holds the work its drives did).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import granlmp
from granlmp import Precompression, RunSettings, engines
from granlmp.engines.lammps.drives import signal_formula
from granlmp.errors import SceneError, SettingsError
from granlmp.model import units
from granlmp.model.drives import Drive, Signal
from granlmp.model.impact import Excitation
from granlmp.physics.drives import energy_bound_j, impulse_bound_n_s, signal_force_n

SIGNALS = [Signal("harmonic", amplitude=2.0, frequency_hz=1500.0, duration_s=3e-3, start_s=1e-4),
           Signal("tone_burst", amplitude=1.5, frequency_hz=4000.0, cycles=5),
           Signal("chirp", amplitude=1.0, start_hz=500.0, end_hz=6000.0, duration_s=2e-3),
           Signal("half_sine", amplitude=3.0, duration_s=4e-4, start_s=2e-4),
           Signal("table", times_s=(0.0, 1e-4, 3e-4, 6e-4), values=(0.0, 2.0, -1.0, 0.5))]


def test_the_signals_follow_their_definitions():
    harmonic, burst, chirp, half, table = SIGNALS
    # zero before the start and from the end on
    for s in SIGNALS:
        assert signal_force_n(s, [s.start_s - 1e-9, s.end_s, s.end_s + 1e-3]).tolist() == [0.0, 0.0, 0.0]
    # a quarter period after the start, the harmonic is at its amplitude
    assert signal_force_n(harmonic, harmonic.start_s + 0.25 / 1500.0) == pytest.approx(2.0, rel=1e-12)
    # the tone burst: 2.25 cycles in, sin(4.5 pi) = 1 and the Hann window of 5 cycles is (1 - cos(2 pi 0.45)) / 2
    assert signal_force_n(burst, 2.25 / 4000.0) == pytest.approx(1.5 * 0.5 * (1 - math.cos(2 * math.pi * 0.45)),
                                                                 rel=1e-12)
    # the half-sine peaks at the middle of its duration; its impulse is 2 A D / pi
    assert signal_force_n(half, half.start_s + 2e-4) == pytest.approx(3.0, rel=1e-12)
    t = np.linspace(half.start_s, half.end_s, 200001)
    assert np.trapezoid(signal_force_n(half, t), t) == pytest.approx(2 * 3.0 * 4e-4 / math.pi, rel=1e-9, abs=0)
    assert impulse_bound_n_s(half) == pytest.approx(2 * 3.0 * 4e-4 / math.pi, rel=1e-12, abs=0)
    # the chirp's phase 2 pi (f0 s + (f1 - f0) s^2 / 2D): its zero crossings come closer together
    t = np.linspace(0.0, 2e-3, 400001)
    crossings = t[1:][np.diff(np.signbit(signal_force_n(chirp, t)))]
    assert len(crossings) == pytest.approx(2 * (500.0 + 6000.0) / 2 * 2e-3, abs=2)
    # the table: linear between its rows
    assert signal_force_n(table, [5e-5, 2e-4, 4.5e-4]).tolist() == pytest.approx([1.0, 0.5, -0.25])
    for s in SIGNALS:   # every bound is an upper bound of integral |F| dt
        t = np.linspace(0.0, s.end_s, 100001)
        assert np.trapezoid(np.abs(signal_force_n(s, t)), t) <= impulse_bound_n_s(s) * (1 + 1e-6)


def test_lammps_evaluates_the_same_signals(lammps_module):
    lmp = lammps_module.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        for command in ("units si", "region box block 0 1 0 1 0 1", "create_box 1 box"):
            lmp.command(command)   # LAMMPS evaluates variables once a box exists
        times = np.linspace(0.0, 3.5e-3, 61)
        for s in SIGNALS:
            lmp.command(f"variable f equal {signal_formula(s, 'v_s')}")
            got = []
            for t in times:
                lmp.command("variable s delete")
                lmp.command(f"variable s equal {float(t - s.start_s)!r}")
                got.append(lmp.extract_variable("f"))
            np.testing.assert_allclose(got, signal_force_n(s, times), rtol=1e-12, atol=1e-12 * s.amplitude,
                                       err_msg=s.kind)
            lmp.command("variable f delete")
    finally:
        lmp.close()


def _pushed_chain(n=12, walls=(), pulse_tau=5.0, direction=(1.0, 0.0)):
    """A chain of steel beads at rest, pushed at bead 1 by a half-sine force pulse of ``pulse_tau`` (no walls:
    nothing but the drive acts on it from outside) of impulse m V0."""
    base = granlmp.chain_1d(n, walls=walls)
    m = granlmp.prepare(base).mass[0]
    duration_s = units.seconds_from_tau(pulse_tau, base.zeta)
    amplitude = math.pi * m * base.v0_m_s / (2 * duration_s)   # impulse m V0
    drive = Drive(1, 1, Signal("half_sine", amplitude=amplitude, duration_s=duration_s), direction=direction)
    exc = Excitation(chain=1, index=1, v0_bar=base.v0_bar, at_rest=True)
    return base.with_changes(drives=(drive,), excitation=exc), amplitude, duration_s


def test_a_pushed_chain_gains_the_pulse_s_impulse_and_its_work_in_every_engine(lammps_module):
    scene, amplitude, duration_s = _pushed_chain()
    p = granlmp.prepare(scene)
    settings = RunSettings(dt_tau=0.01, tau_end=40.0, frame_every_tau=0.5)
    runs = {e: engines.run(e, p, None, settings) for e in ("lammps", "verlet", "rk4", "dop853")}
    impulse = 2 * amplitude * duration_s / math.pi
    v0 = scene.v0_m_s
    # velocity Verlet (LAMMPS's and the reference's) sums the force at its steps: the trapezoid rule of the
    # impulse, short of it by (pi h / D)^2 / 12 for a half-sine of D = 5 tau at h = 0.01 tau
    trapezoid = 1.0 - (math.pi * 0.01 / 5.0) ** 2 / 12.0
    for name, s in runs.items():
        momentum = (p.mass * s.vx[-1]).sum()
        if name in ("lammps", "verlet"):
            assert momentum / impulse - 1 == pytest.approx(trapezoid - 1, rel=1e-3), name
        else:
            assert momentum == pytest.approx(impulse, rel=1e-10, abs=0), name           # the impulse theorem
        assert abs((p.mass * s.vy[-1]).sum()) < 1e-12 * impulse, name
        # elastic: the energy the chain holds is the drives' work, to the integration's accuracy
        assert s.total_energy[-1] == pytest.approx(s.drive_work[-1], rel=1e-6, abs=0), name
        assert s.drive_work[-1] > 0.1 * impulse**2 / (2 * p.mass.sum())
        np.testing.assert_allclose(s.drive_force[:, 0], signal_force_n(scene.drives[0].signal, s.time_s))
    # LAMMPS and the reference's velocity Verlet at the same dt: the same trajectory to rounding
    assert np.abs(runs["lammps"].vx - runs["verlet"].vx).max() < 1e-9 * v0
    # and both at dt^2 of DOP853; RK4 closer still
    assert np.abs(runs["lammps"].vx - runs["dop853"].vx).max() < 1e-3 * v0
    assert np.abs(runs["rk4"].vx - runs["dop853"].vx).max() < 1e-6 * v0
    # every engine integrates the work with the motion; LAMMPS and Verlet alike, the trapezoid rule of the steps
    assert {s.attrs["drive_work_method"] for s in runs.values()} == {"integrated with the motion"}
    assert runs["lammps"].drive_work == pytest.approx(runs["verlet"].drive_work, rel=1e-9, abs=1e-12 * impulse * v0)
    assert abs(runs["rk4"].drive_work[-1] - runs["dop853"].drive_work[-1]) < 1e-8 * runs["dop853"].drive_work[-1]


def test_a_push_at_an_angle_gives_its_momentum_along_it(lammps_module):
    scene, amplitude, duration_s = _pushed_chain(n=4, direction=(0.6, 0.8))
    p = granlmp.prepare(scene)
    settings = RunSettings(dt_tau=0.01, tau_end=20.0, frame_every_tau=0.5)
    impulse = 2 * amplitude * duration_s / math.pi
    runs = {e: engines.run(e, p, None, settings) for e in ("lammps", "verlet", "dop853")}
    for name, s in runs.items():
        momentum = np.array([(p.mass * s.vx[-1]).sum(), (p.mass * s.vy[-1]).sum()])
        np.testing.assert_allclose(momentum / impulse, [0.6, 0.8], rtol=1e-5, err_msg=name)
        assert s.total_energy[-1] == pytest.approx(s.drive_work[-1], rel=1e-6, abs=0), name
    assert np.abs(runs["lammps"].vy - runs["verlet"].vy).max() < 1e-9 * scene.v0_m_s


def test_the_guards_bound_a_driven_scene_by_what_its_drives_can_put_in():
    scene, amplitude, duration_s = _pushed_chain()
    p = granlmp.prepare(scene)
    assert p.impact_energy_j == 0.0
    impulse = 2 * amplitude * duration_s / math.pi
    # a free bead pushed by the pulse would hold (integral F dt)^2 / 2m: the bound
    assert p.energy_bound_j == pytest.approx(impulse**2 / (2 * p.mass[0]), rel=1e-12, abs=0)
    assert energy_bound_j(1.0, None, p.mass) == 1.0
    assert p.speed_bounds[0] == pytest.approx(impulse / p.mass[0], rel=1e-12, abs=0)
    deck = granlmp.render_deck(p, RunSettings(dt_tau=0.01, tau_end=20.0)).files["in.granlmp"]
    assert "fix             drive1 drive1 addforce v_drive1_x 0.0 0.0" in deck   # along x: no y variable
    assert f"E0 = {p.energy_bound_j!r} J" in deck
    # too long a step blows up and is stopped by the guard, which the drive does not blind
    slow, _, _ = _pushed_chain(pulse_tau=100.0)
    for engine in ("verlet", "lammps"):
        with pytest.raises(granlmp.InstabilityError, match="most energy E0 its impact and drives can put in"):
            engines.run(engine, slow, None, RunSettings(dt_tau=16.0, tau_end=1600.0, frame_every_tau=16.0))


def test_a_driven_scene_reads_back_with_its_table_file(tmp_path):
    scene, _, _ = _pushed_chain()
    table = tmp_path / "force.csv"
    table.write_text("time_s,force_n\n0.0,0.0\n1e-5,0.5\n3e-5,0.0\n")
    data = scene.to_dict()
    data["drives"] = [{"chain": 1, "index": 1, "signal": "table", "file": "force.csv"}]
    import tomli_w

    (tmp_path / "scene.toml").write_text(tomli_w.dumps(data))
    loaded, _ = granlmp.load(tmp_path / "scene.toml")
    assert loaded.drives[0].signal.times_s == (0.0, 1e-5, 3e-5) and loaded.drives[0].signal.values == (0.0, 0.5, 0.0)
    assert granlmp.Scene.from_toml(loaded.to_toml()) == loaded
    assert granlmp.Scene.from_toml(scene.to_toml()) == scene


@pytest.mark.parametrize("entry, message", [
    ({"signal": "half_sine", "amplitude_n": 1.0, "duration_s": -1e-3}, "duration_s must be > 0"),
    ({"signal": "harmonic", "amplitude_n": 1.0, "frequency_hz": 1e3}, "needs duration_s"),
    ({"signal": "tone_burst", "amplitude_n": 1.0, "frequency_hz": 1e3, "cycles": 4, "duration_s": 1.0},
     "takes no duration_s"),
    ({"signal": "square", "amplitude_n": 1.0}, "not a valid signal"),
    ({"signal": "table", "times_s": [0.0, 2e-5, 1e-5], "forces_n": [0.0, 1.0, 0.0]}, "increase"),
    ({"signal": "half_sine", "amplitude_n": -1.0, "duration_s": 1e-3}, "amplitude_n must be > 0"),
])
def test_bad_signals_get_one_line(entry, message):
    with pytest.raises(SceneError, match=message):
        Drive.from_dict({"chain": 1, "index": 1, **entry})


def test_bad_drives_get_one_line(tmp_path):
    scene, _, _ = _pushed_chain()
    drive = scene.drives[0]
    with pytest.raises(SceneError, match="chain 1, bead 99, which this scene does not have"):
        scene.with_changes(drives=(Drive(1, 99, drive.signal),))
    with pytest.raises(SceneError, match="at_rest sets nothing moving, and the scene has no drive"):
        scene.with_changes(drives=())
    with pytest.raises(SceneError, match="drive table .* does not exist"):
        granlmp.model.drives.read_table_csv(tmp_path / "missing.csv")
    # a frequency above what the frames resolve: refused by both engines before anything runs
    fast = scene.with_changes(drives=(Drive(1, 1, Signal("harmonic", amplitude=1.0, frequency_hz=2e5,
                                                           duration_s=1e-4)),))
    for engine in ("lammps", "rk4"):
        with pytest.raises(SettingsError, match="above the .* Hz the frames resolve"):
            engines.run(engine, fast, None, RunSettings(dt_tau=0.01, tau_end=10.0, frame_every_tau=0.5))
    # a drive too weak for a precompressed scene's static state
    pre = granlmp.chain_1d(10).with_changes(precompression=Precompression(50.0))
    weak = pre.with_changes(drives=(Drive(1, 1, Signal("half_sine", amplitude=1e-14, duration_s=1e-5)),))
    with pytest.raises(SceneError, match="force the static state leaves on a bead"):
        granlmp.prepare(weak).drives


def _diatomic(cells=12):
    het = granlmp.preset("paper-heterogeneous")
    layout = granlmp.model.ChannelLayout(segments=tuple(granlmp.model.Segment(k, 1) for _ in range(cells)
                                                        for k in ("heavy", "light")),
                                         chains=1, reference_kind="heavy", coupling_kind=None)
    return het.with_changes(name="diatomic", layout=layout, walls=("right",), precompression=Precompression(50.0))


def test_a_chirp_passes_the_bands_and_not_the_gap(lammps_module, tmp_path):
    from granlmp.analysis.spectra import transmission
    from granlmp.physics.linear import dispersion

    base = _diatomic()
    bands = dispersion(granlmp.prepare(base))
    ((low, high),) = bands.gaps
    top = float(bands.omega.max())
    f1 = 1.2 * top / (2 * math.pi)
    chirp = Signal("chirp", amplitude=0.5, start_hz=0.05 * low / (2 * math.pi), end_hz=f1, duration_s=1000 / f1)
    scene = base.with_changes(drives=(Drive(1, 1, chirp, name="actuator"),),
                              excitation=Excitation(chain=1, index=1, v0_bar=base.v0_bar, at_rest=True))
    period_tau = 2 * math.pi / (1.2 * top) * math.sqrt(base.zeta)
    dt = float(f"{period_tau / 50:.3g}")
    tau_end = 1.02 * chirp.duration_s * math.sqrt(base.zeta)
    out = tmp_path / "run"
    series = engines.run("lammps", scene, out, RunSettings(dt_tau=dt, tau_end=tau_end, frame_every_tau=5 * dt))
    tr = transmission(series, "contact:1:19", "drive:actuator")   # 10 cells in
    w, m = tr.omega, tr.magnitude
    acoustic = np.nanmedian(m[(w > 0.2 * low) & (w < 0.8 * low)])
    gap = np.nanmedian(m[(w > low + 0.3 * (high - low)) & (w < high - 0.3 * (high - low))])
    optical = np.nanmedian(m[(w > high + 0.2 * (top - high)) & (w < top - 0.2 * (top - high))])
    # 10 cells into the gap, the transfer matrix gives exp(-10 mu) < 1e-7 of the drive; the bands pass
    # 10 cells into the gap the chain passes exp(-10 mu) < 1e-7 of the drive; what the spectra read there is their
    # floor, the leakage of the bands' ringing cut off at the run's end (measured 5.7e-3 of the acoustic band)
    assert gap < 1e-2 * acoustic and gap < 1e-2 * optical
    assert acoustic > 0.1 and np.exp(-10 * bands.decay_per_cell(0.5 * (low + high))) < 1e-7
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "spectrum", str(out), "--of", "contact:1:19", "--over",
                        "drive:actuator", "--plot", str(tmp_path / "tr.png")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "transmission of contact:1:19 / drive:actuator" in r.stdout and (tmp_path / "tr.png").stat().st_size > 10_000
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "spectrum", str(out), "--of", "drive:pusher"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "no drive 'pusher'" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_the_numpy_definition_and_the_kernels_drive_alike():
    from granlmp.engines.reference.equations import Equations, initial_state
    from granlmp.engines.reference.integrators import solve_with_dissipation

    scene, _, duration_s = _pushed_chain(n=5, direction=(0.6, 0.8))
    p = granlmp.prepare(scene)
    eq = Equations.of(p)
    rng = np.random.default_rng(7)
    y = initial_state(p) + np.concatenate([1e-4 * rng.standard_normal(2 * p.n_beads),
                                           scene.v0_bar * rng.standard_normal(2 * p.n_beads)])
    fast = eq.compiled_rhs()
    for tau in (0.0, 1.3, 2.5, 4.99, 7.0):   # the pulse lasts 5 tau
        np.testing.assert_allclose(eq.rhs(tau, np.append(y, 0.0)), fast(tau, np.append(y, 0.0)), rtol=1e-12,
                                   atol=1e-15)
    settings = RunSettings(dt_tau=0.05, tau_end=10.0, frame_every_tau=1.0)
    for method in ("rk4", "verlet"):
        _, a, _, wa = solve_with_dissipation(p, settings, method, compiled=True)
        _, b, _, wb = solve_with_dissipation(p, settings, method, compiled=False)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * scene.v0_bar, err_msg=method)
        np.testing.assert_allclose(wa, wb, rtol=1e-9, atol=1e-15, err_msg=method)


def test_dop853_starts_anew_where_a_force_jumps():
    # a harmonic that starts late and stops at 2.3 periods, where its force jumps from A sin(4.6 pi) to 0: the
    # impulse theorem gives the chain A (1 - cos(2 pi f D)) / (2 pi f); DOP853 stepping over the jump is 5e-10 off
    base = granlmp.chain_1d(6, walls=())
    m = granlmp.prepare(base).mass[0]
    f = 1.0 / units.seconds_from_tau(10.0, base.zeta)
    duration = 2.3 / f
    amplitude = math.pi * m * base.v0_m_s / (2 * duration)
    signal = Signal("harmonic", amplitude=amplitude, frequency_hz=f, duration_s=duration, start_s=3.3 / f)
    scene = base.with_changes(drives=(Drive(1, 1, signal),),
                              excitation=Excitation(chain=1, index=1, v0_bar=base.v0_bar, at_rest=True))
    p = granlmp.prepare(scene)
    s = engines.run("dop853", p, None, RunSettings(dt_tau=0.01, tau_end=120.0, frame_every_tau=0.5))
    impulse = amplitude / (2 * math.pi * f) * (1 - math.cos(2 * math.pi * f * duration))
    assert (p.mass * s.vx[-1]).sum() == pytest.approx(impulse, rel=1.5e-10, abs=0)


def test_a_sweep_varies_a_drive_and_tables_its_work(tmp_path):
    # A precompressed chain (F0 = 50 N) pushed by a half-sine of 0.05 N and 0.1 N: a linear response (the pulse
    # moves the contacts' overlaps by 1e-3 of theirs), so the drive's work goes as the amplitude squared
    import csv

    from granlmp.studies import sweep as sw

    base = granlmp.chain_1d(10).with_changes(precompression=Precompression(50.0))
    duration = units.seconds_from_tau(8.0, base.zeta)
    drive = Drive(1, 1, Signal("half_sine", amplitude=0.05, duration_s=duration), name="pusher")
    scene = base.with_changes(drives=(drive,), excitation=Excitation(chain=1, index=1, v0_bar=base.v0_bar,
                                                                     at_rest=True))
    (tmp_path / "base.toml").write_text(scene.to_toml(), encoding="utf-8")
    (tmp_path / "sweep.toml").write_text('base = "base.toml"\nengine = "rk4"\n[run]\ntau_end = 40\ndt_tau = 0.02\n'
                                         'frame_every_tau = 0.5\n[[grid]]\n"drives.0.amplitude_n" = [0.05, 0.1]\n')
    out = tmp_path / "out"
    report = sw.run_sweep(sw.load_sweep(tmp_path / "sweep.toml"), out, jobs=1, progress=False, log=lambda m: None)
    assert len(report.done) == 2 and not report.failed
    rows = sorted(csv.DictReader(open(out / sw.SUMMARY_CSV)), key=lambda r: float(r["drives.0.amplitude_n"]))
    weak, strong = (float(r["drive_work_j"]) for r in rows)
    assert strong / weak == pytest.approx(4.0, rel=2e-3)
    assert all(float(r["energy_held_max_j"]) >= float(r["drive_work_j"]) > 0 for r in rows)


def test_a_driven_scene_file_runs_checked_from_the_command_line(lammps_module, tmp_path):
    base = _diatomic(8)
    burst = Signal("tone_burst", amplitude=0.5, frequency_hz=2000.0, cycles=6)
    scene = base.with_changes(drives=(Drive(1, 1, burst, name="actuator"),),
                              excitation=Excitation(chain=1, index=1, v0_m_s=1e-4, at_rest=True))
    path = tmp_path / "driven.toml"
    path.write_text(scene.to_toml(), encoding="utf-8")
    out = tmp_path / "run"
    cli = [sys.executable, "-m", "granlmp.cli"]
    r = subprocess.run(cli + ["run", str(path), "--tau-end", "200", "--out", str(out)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "checked against the reference" in r.stdout
    balance = next(line for line in r.stdout.splitlines() if "energy balanced (E = E_impact + the drives' work)" in line)
    assert "(within --tol 0.001)" in balance, balance
    r = subprocess.run(cli + ["summary", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "the drives' work by the end" in r.stdout, r.stderr
    assert not r.stderr.strip()   # no warning from a scene that starts with no energy at all
    series = granlmp.Series.from_h5(out)
    assert series.drive_work[-1] > 0 and series.scene.drives == scene.drives
    # elastic and at rest at first: what the chain holds is the drive's work (to the run's tolerance)
    assert np.abs(series.total_energy - series.drive_work).max() < 1e-3 * series.total_energy.max()


def test_dop853_sees_a_table_pulse_after_zero_rows():
    # a table at zero force for 8 tau and then a triangle of 1 tau: from rest, an adaptive step would jump over it
    base = granlmp.chain_1d(6, walls=())
    tau = units.seconds_from_tau(1.0, base.zeta)
    signal = Signal("table", times_s=(0.0, 8 * tau, 8.5 * tau, 9 * tau), values=(0.0, 0.0, 2.0, 0.0))
    scene = base.with_changes(drives=(Drive(1, 1, signal),),
                              excitation=Excitation(chain=1, index=1, v0_bar=base.v0_bar, at_rest=True))
    p = granlmp.prepare(scene)
    s = engines.run("dop853", p, None, RunSettings(dt_tau=0.01, tau_end=40.0, frame_every_tau=0.5))
    assert (p.mass * s.vx[-1]).sum() == pytest.approx(0.5 * 2.0 * tau, rel=1e-9, abs=0)   # the triangle's area

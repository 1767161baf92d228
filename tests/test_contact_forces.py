"""The normal force of every contact (series/pair_force) and what sensor beads read (series/sensor_force).

The forces are checked against what does not come from granlmp's own formula: LAMMPS's own per-pair forces
(``compute pair/local force``, which calls the pair style's force) on a damped, two-dimensional strip; the
static balance of a precompressed chain (every contact carries F0); and Hertz's collision of two spheres, whose
peak force has a closed form.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

import granlmp
from granlmp import analysis
from granlmp import Damping, Precompression, RunSettings, SceneError, Sensor, Series, render_deck, run_lammps
from granlmp.engines.lammps.contract import DUMP_FILE, INPUT_FILE
from granlmp.engines.lammps.engine import series_from_dump
from granlmp.engines.lammps.session import run_deck
from granlmp.io.dump import read_dump
from granlmp.physics import prepare

#: The strip's contacts: 3 rows of 6 beads, struck on the middle row; damped so the damping term is in the force.
STRIP = granlmp.hexagonal_strip(rows=3, beads=6).with_changes(
    damping=(Damping(("steel", "steel"), "coeff_restitution", 0.7),),
    sensors=(Sensor(2, 3, "middle"), Sensor(1, 4)))


def _local_forces(path) -> list[dict[tuple[int, int], float]]:
    """LAMMPS's local dump of 'patom1 patom2 force', per frame: {(id_a, id_b) sorted: force N}."""
    frames, lines, n = [], open(path).read().split("\n"), 0
    while n < len(lines):
        if lines[n].startswith("ITEM: NUMBER OF ENTRIES"):
            count = int(lines[n + 1])
            n = next(k for k in range(n, len(lines)) if lines[k].startswith("ITEM: ENTRIES")) + 1
            frame = {}
            for row in lines[n:n + count]:
                a, b, force = row.split()
                frame[tuple(sorted((int(float(a)), int(float(b)))))] = float(force)
            frames.append(frame)
            n += count
        else:
            n += 1
    return frames


def test_pair_forces_are_the_forces_lammps_applies(lammps_module, tmp_path):
    # The deck as granlmp runs it, with LAMMPS asked for its own force of every pair in its neighbour list at
    # every frame (compute pair/local force calls the pair style's own force: Hertz plus damping)
    p = prepare(STRIP)
    deck = render_deck(p, RunSettings(dt_tau=0.01, tau_end=30.0, frame_every_tau=0.5))
    run_dir = deck.write(tmp_path / "run")
    text = (run_dir / INPUT_FILE).read_text()
    extra = (f"compute pl all pair/local force\ncompute pp all property/local patom1 patom2\n"
             f"dump loc all local {deck.frame_stride} {run_dir / 'local.dump'} c_pp[1] c_pp[2] c_pl\n"
             f"dump_modify loc format float %.17g\n")
    (run_dir / INPUT_FILE).write_text(text.replace("run             ${nsteps}", extra + "run ${nsteps}"))
    run_deck(run_dir, deck.n_steps, progress=False)
    series = series_from_dump(read_dump(run_dir / DUMP_FILE, deck.dump_columns), p, deck)
    lammps_frames = _local_forces(run_dir / "local.dump")
    assert len(lammps_frames) == series.n_frames
    ids = [(a + 1, b + 1) for a, b in zip(p.network.pair_i.tolist(), p.network.pair_j.tolist())]   # data file ids
    peak = np.abs(series.pair_force).max()
    assert peak > 10.0   # the wave is there: tens of N
    damping_seen = False
    for frame, forces in zip(series.pair_force, lammps_frames):
        ours = {tuple(sorted(pair)): f for pair, f in zip(ids, frame)}
        for pair, f in forces.items():   # a neighbour-list pair outside the network never touches
            assert abs(ours.get(pair, 0.0) - f) <= 1e-7 * peak, pair
        for pair, f in ours.items():
            assert abs(forces.get(pair, 0.0) - f) <= 1e-7 * peak, pair
        damping_seen |= bool((frame < -1e-3 * peak).any())   # attractive: only the damping pulls
    assert damping_seen
    # the sensors read the mean of their bead's two contacts along its row, as LAMMPS computes them
    for n, sensor in enumerate(STRIP.sensors):
        bead = p.bead_position(sensor.chain, sensor.index) + 1
        sides = [tuple(sorted((bead, p.bead_position(sensor.chain, sensor.index + d) + 1))) for d in (-1, 1)]
        expected = [0.5 * (f.get(sides[0], 0.0) + f.get(sides[1], 0.0)) for f in lammps_frames]
        np.testing.assert_allclose(series.sensor_force[:, n], expected, rtol=0, atol=1e-7 * peak)


def test_a_precompressed_chain_carries_f0_in_every_contact(lammps_module):
    # static balance of a 1D chain pushed with F0 against the right wall: every contact carries F0 (and a
    # sensor anywhere reads F0) until the pulse arrives; the struck bead's contact first
    f0 = 50.0
    scene = granlmp.chain_1d(30).with_changes(precompression=Precompression(f0), sensors=(Sensor(1, 20),))
    series = run_lammps(scene, None, RunSettings(dt_tau=0.01, tau_end=5.0, frame_every_tau=0.5), progress=False)
    np.testing.assert_allclose(series.pair_force[0], f0, rtol=1e-9)
    np.testing.assert_allclose(series.sensor_force[:, 0], f0, rtol=1e-9)   # the pulse is 20 beads away
    assert series.pair_force[-1, 0] > 1.5 * f0                              # the impact loads the first contact


def test_a_collision_of_two_spheres_peaks_at_hertz_force(lammps_module):
    # Two equal free spheres meeting at V0: the peak force of Hertz's collision, k^(2/5) (5/4 m* V0^2)^(3/5)
    # (Johnson, Contact Mechanics, sec. 11.4), from the contact's k and the reduced mass
    scene = granlmp.with_striker(granlmp.chain_1d(1, walls=()), "heavy")
    series = run_lammps(scene, None, RunSettings(dt_tau=0.002, tau_end=15.0, frame_every_tau=0.01), progress=False)
    p = series.prepared
    k, m_eff = p.network.pair_k[0], 0.5 * p.mass[0]
    expected = k ** 0.4 * (1.25 * m_eff * series.v0_m_s ** 2) ** 0.6
    peak, _ = analysis.refined_peak(series.tau, series.pair_force[:, 0])
    assert peak == pytest.approx(expected, rel=1e-4)   # the frames' parabola and Verlet's dt^2: about 1e-5


def test_series_h5_holds_the_forces_with_their_dimensions(lammps_module, tmp_path):
    series = run_lammps(STRIP, tmp_path / "strip", RunSettings(dt_tau=0.01, tau_end=5.0, frame_every_tau=1.0),
                        progress=False)
    with h5py.File(tmp_path / "strip" / "series.h5") as f:
        d = f["series/pair_force"]
        assert d.shape == (series.n_frames, series.prepared.network.n_pairs) and d.attrs["units"] == "N"
        assert [dim[0].name for dim in d.dims] == ["/series/tau", "/pair"]   # the dimension scales
        s = f["series/sensor_force"]
        assert s.shape == (series.n_frames, 2) and [dim[0].name for dim in s.dims] == ["/series/tau", "/sensor"]
        assert [x.decode() for x in f["sensors/name"][()]] == ["middle", "c1b4"]
        assert f["sensors/bead"][()].tolist() == [series.bead(2, 3), series.bead(1, 4)]
    back = Series.from_h5(tmp_path / "strip")
    np.testing.assert_array_equal(back.pair_force, series.pair_force)
    np.testing.assert_array_equal(back.sensor_force, series.sensor_force)


def test_an_older_file_gets_the_forces_a_run_computes(lammps_module, tmp_path):
    # tests/static/schema1/chain-1d.h5 holds no pair forces: they are computed from its motion on reading
    from pathlib import Path

    old = Series.from_h5(Path(__file__).parent / "static" / "schema1" / "chain-1d.h5")
    new = run_lammps(granlmp.preset("chain-1d"), None, RunSettings(tau_end=10.0, frame_every_tau=1.0),
                     progress=False)
    np.testing.assert_allclose(old.pair_force, new.pair_force, rtol=4 * np.finfo(float).eps, atol=0)


def test_the_summary_names_each_sensor_and_its_peak(lammps_module):
    series = run_lammps(STRIP, None, RunSettings(dt_tau=0.01, tau_end=20.0, frame_every_tau=0.2), progress=False)
    summary = analysis.summarize(series)
    text = summary.text()
    assert "sensor middle (chain 2 bead 3)" in text and "sensor c1b4 (chain 1 bead 4)" in text
    record = summary.as_dict()["sensors"]["middle"]
    force = series.sensor_force[:, 0]
    assert record["peak_force_n"] == pytest.approx(force.max(), rel=1e-2)
    assert abs(record["peak_force_tau"] - series.tau[np.argmax(force)]) <= 0.2


@pytest.mark.parametrize("sensors, message", [
    ([Sensor(1, 1)], "needs a contact on each side along its chain .* no bead 0"),
    ([Sensor(1, 30)], "names chain 1, bead 30, which this scene does not have"),
    ([Sensor(1, 3, "a"), Sensor(1, 4, "a")], "sensor"),
    ([Sensor(1, 3, "a"), Sensor(1, 3, "b")], "two sensors sit on chain 1, bead 3"),
])
def test_bad_sensors_are_refused_in_one_line(sensors, message):
    with pytest.raises(SceneError, match=message):
        prepare(granlmp.chain_1d(20).with_changes(sensors=tuple(sensors)))


def test_a_sensor_bead_apart_from_its_neighbour_is_refused():
    # a coupling bead of the paper's channel touches chain beads, not the next coupling bead
    with pytest.raises(SceneError, match="does not touch bead 3 of chain 3"):
        prepare(granlmp.preset("paper-homogeneous").with_changes(sensors=(Sensor(3, 4),)))


def test_sensors_round_trip_through_a_scene_file():
    scene = STRIP
    back = granlmp.model.Scene.from_toml(scene.to_toml())
    assert back == scene and back.sensors[1].name == "c1b4"
    with pytest.raises(SceneError, match="unknown key|not allowed|valid"):
        granlmp.model.Scene.from_toml(scene.to_toml().replace('name = "middle"', 'label = "middle"'))


def test_a_negative_or_zero_sensor_index_is_refused():
    with pytest.raises(SceneError, match="sensor index must be >= 1"):
        Sensor(1, 0)


def test_the_sensor_figure_draws_each_sensor_and_its_contacts(lammps_module, tmp_path, saved_figures):
    from figures import assert_drawn

    from granlmp import plots

    series = run_lammps(STRIP, None, RunSettings(dt_tau=0.01, tau_end=20.0, frame_every_tau=0.2), progress=False)
    paths = plots.plot_series(series, tmp_path)
    path = tmp_path / "sensors.png"
    assert path in paths
    assert_drawn(saved_figures[path], path.name)
    axes = saved_figures[path].axes
    assert len(axes) == 2 and all(len(ax.lines) == 4 for ax in axes)   # two contacts, the sensor, its peak
    with pytest.raises(granlmp.GranlmpError, match="has no sensors"):
        plots.sensor_forces(run_lammps(granlmp.chain_1d(5), None, RunSettings(dt_tau=0.01, tau_end=1.0),
                                       progress=False), tmp_path / "none.png")

"""granlmp export: a run as a trajectory MDAnalysis and OVITO open, with the positions x0 + u (the run's own dump
has none), the velocities, radii and masses. MDAnalysis holds coordinates in float32, so it gets them to float32
rounding; the file holds float64."""

from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest

from granlmp import RunSettings, Series, preset, run_reference
from granlmp.cli import main
from granlmp.io.export import export


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "run"
    run_reference(preset("paper-heterogeneous"), out, RunSettings(tau_end=30.0, dt_tau=0.05), method="rk4",
                  progress=False)
    return out


def _universe(path, fmt, **kwargs):
    import MDAnalysis as mda

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        u = mda.Universe(str(path), format=fmt, **kwargs)
    u.warned = [str(w.message) for w in caught]
    return u


def test_mdanalysis_opens_the_lammps_dump_with_the_positions_and_velocities(run_dir, capsys):
    series = Series.from_h5(run_dir)
    assert main(["export", str(run_dir)]) == 0
    path = run_dir / "series.lammpstrj"
    hint = capsys.readouterr().out
    assert f"wrote {path}: {series.n_frames} frames of {series.prepared.n_beads} beads" in hint
    dt_ps = series.dt_s * 1e12
    assert f"format='LAMMPSDUMP', dt={dt_ps!r}" in hint
    u = _universe(path, "LAMMPSDUMP", dt=dt_ps)
    assert len(u.trajectory) == series.n_frames and len(u.atoms) == series.prepared.n_beads
    # the masses come from the dump's mass column, and the times (ps) from its steps and the dt printed
    assert not [w for w in u.warned if "mass" in w.lower()], u.warned
    np.testing.assert_allclose(u.atoms.masses, series.prepared.mass, rtol=1e-7)
    u.trajectory[29]
    assert u.trajectory.ts.time == pytest.approx(series.time_s[29] * 1e12, rel=1e-12)
    x0, y0 = series.prepared.position.T
    for frame in (0, 29, series.n_frames - 1):
        u.trajectory[frame]
        # float32 rounding of positions near 0.5 m is 3e-8 m; the displacements are micrometres
        np.testing.assert_allclose(u.atoms.positions[:, 0], x0 + series.ux[frame], rtol=0, atol=6e-8)
        np.testing.assert_allclose(u.atoms.positions[:, 1], y0 + series.uy[frame], rtol=0, atol=6e-8)
        np.testing.assert_allclose(u.atoms.velocities[:, 0], series.vx[frame], rtol=1e-6, atol=1e-12)
    assert series.ux[29].std() > 1e-7   # the frame checked has moved: the test would see u left out
    # the file itself holds float64: x0 + u to the last bit
    lines = path.read_text().splitlines()
    start = lines.index("ITEM: ATOMS id type mass x y z vx vy vz radius") + 1
    table = np.array([line.split() for line in lines[start:start + series.prepared.n_beads]], dtype=float)
    np.testing.assert_array_equal(table[:, 3], x0 + series.ux[0])
    np.testing.assert_array_equal(table[:, 9], series.prepared.radius)
    np.testing.assert_array_equal(table[:, 2], series.prepared.mass)


def test_extended_xyz_names_each_bead_by_its_kind(run_dir, tmp_path):
    series = Series.from_h5(run_dir)
    path = export(series, tmp_path / "wave.extxyz", every=10)
    u = _universe(path, "XYZ")   # MDAnalysis's XYZ reader takes positions only (OVITO reads the rest)
    assert len(u.trajectory) == len(range(0, series.n_frames, 10))
    assert list(u.atoms.names) == [b.kind for b in series.prepared.beads]
    u.trajectory[3]
    np.testing.assert_allclose(u.atoms.positions[:, 0], series.prepared.position[:, 0] + series.ux[30], atol=6e-8)
    head = path.read_text().splitlines()[1]
    assert "Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1" in head and "Time=0 " in head


def test_bad_export_requests_are_one_line_errors(run_dir, tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:   # argparse's own refusal
        main(["export", str(run_dir), "--out", str(tmp_path / "x.dcd"), "--format", "dcd"])
    assert stop.value.code == 2 and "invalid choice" in capsys.readouterr().err
    series = Series.from_h5(run_dir)
    with pytest.raises(Exception, match="cannot tell the format"):
        export(series, tmp_path / "x.dat")
    assert main(["export", str(run_dir), "--every", "0", "--out", str(tmp_path / "y.lammpstrj")]) == 2
    assert "every must be a whole number >= 1" in capsys.readouterr().err


def test_h5md_holds_float64_that_mdanalysis_opens(run_dir, tmp_path):
    import h5py
    from MDAnalysis.coordinates.H5MD import H5MDReader

    series = Series.from_h5(run_dir)
    assert main(["export", str(run_dir), "--format", "h5md", "--out", str(tmp_path / "wave.h5md")]) == 0
    x0, y0 = series.prepared.position.T
    with h5py.File(tmp_path / "wave.h5md", "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        position = f["particles/trajectory/position/value"]
        assert position.dtype == np.float64 and position.attrs["unit"] == "nm"
        np.testing.assert_array_equal(position[29, :, 0], (x0 + series.ux[29]) * 1e9)   # to the last bit
        np.testing.assert_array_equal(f["particles/trajectory/velocity/value"][29, :, 1], series.vy[29])
        np.testing.assert_array_equal(f["particles/trajectory/radius"][()], series.prepared.radius * 1e9)
        np.testing.assert_array_equal(f["particles/trajectory/mass"][()], series.prepared.mass)
        np.testing.assert_array_equal(f["particles/trajectory/position/time"][()], series.time_s)
        assert f["particles/trajectory/velocity/value"].attrs["unit"] == "m s-1"
        assert [b.decode() for b in f["particles/trajectory/box"].attrs["boundary"]] == ["none"] * 3
    # MDAnalysis's H5MD reader finds the particles group "trajectory" and converts nm, m s-1 and s itself
    u = _universe(tmp_path / "wave.h5md", "H5MD")
    assert len(u.trajectory) == series.n_frames
    u.trajectory[29]
    np.testing.assert_allclose(u.atoms.positions[:, 0] * 1e-10, x0 + series.ux[29], rtol=0, atol=6e-8)   # A -> m
    np.testing.assert_allclose(u.atoms.velocities[:, 1] * 100.0, series.vy[29], rtol=1e-6, atol=1e-12)  # A/ps -> m/s
    assert u.trajectory.ts.time == pytest.approx(series.time_s[29] * 1e12, rel=1e-12)                  # ps
    assert H5MDReader(str(tmp_path / "wave.h5md"), convert_units=False).units["length"] == "nm"


#: What OVITO reads of a file, printed as JSON by a process of its own: OVITO brings Qt, which has no place in the
#: test process (its signal handling would be the suite's).
OVITO_READ = """
import json, sys
import numpy as np
from ovito.io import import_file
try:
    pipeline = import_file(sys.argv[1])
except RuntimeError as exc:
    print(json.dumps({"error": str(exc)}))
    raise SystemExit(0)
data = pipeline.compute(int(sys.argv[2]))
p = data.particles
out = {"frames": pipeline.source.num_frames, "x": np.asarray(p.positions)[:, 0].tolist(),
       "vy": np.asarray(p.velocities)[:, 1].tolist(), "radius": np.asarray(p["Radius"]).tolist(),
       "attributes": {k: v for k, v in data.attributes.items() if k in ("Timestep", "Time")}}
if "Mass" in p:
    out["mass"] = np.asarray(p["Mass"]).tolist()
print(json.dumps(out))
"""


def _ovito(path, frame: int = 0) -> dict:
    import json
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", OVITO_READ, str(path), str(frame)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_ovito_opens_the_dump_and_the_extended_xyz_whole(run_dir, tmp_path):
    # looked for, not imported: importing it would load Qt into this process, and OVITO's own SIGINT handler,
    # under which a blocked read no longer ends on Ctrl-C
    if importlib.util.find_spec("ovito") is None:
        pytest.skip("OVITO's Python module is not installed (it is in the test extras: pip install '.[test]')")
    series = Series.from_h5(run_dir)
    x0 = series.prepared.position[:, 0]
    for fmt in ("lammpstrj", "extxyz"):
        got = _ovito(export(series, tmp_path / f"wave.{fmt}"), 29)
        assert got["frames"] == series.n_frames
        # float64 whole (OVITO's own parser of the 17 digits may land one bit off); its radii are float32
        np.testing.assert_allclose(got["x"], x0 + series.ux[29], rtol=3e-16, atol=0)
        np.testing.assert_allclose(got["vy"], series.vy[29], rtol=3e-16, atol=0)
        np.testing.assert_allclose(got["radius"], series.prepared.radius, rtol=1e-7)
        if fmt == "lammpstrj":
            np.testing.assert_allclose(got["mass"], series.prepared.mass, rtol=3e-16)
            assert got["attributes"]["Timestep"] == 29 * series.frame_stride
        else:
            assert got["attributes"]["Time"] == series.time_s[29]
    # OVITO 3.17 has no H5MD reader (the export's docstring says so): its users take the two files above
    assert "Could not detect the file format" in _ovito(export(series, tmp_path / "wave.h5md"))["error"]

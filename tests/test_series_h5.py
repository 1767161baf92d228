"""series.h5 opens in the usual tools: xarray (through h5netcdf) and h5py see named dimensions and a tau
coordinate, and the values are the series' own."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import xarray as xr

from granlmp import RunSettings, Series, preset, run_reference


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("xr") / "run"
    series = run_reference(preset("paper-heterogeneous"), out, RunSettings(tau_end=20.0, dt_tau=0.05), method="rk4",
                           progress=False)
    return series, out / "series.h5"


def test_xarray_names_the_dimensions_and_holds_the_series_values(written):
    series, path = written
    p = series.prepared
    with xr.open_dataset(path, engine="h5netcdf", group="series") as ds:
        assert ds["vx"].dims == ("tau", "bead") and ds["pair_energy"].dims == ("tau", "pair")
        assert ds["wall_energy"].dims == ("tau", "wall_contact") and ds["transmitted_force"].dims == ("tau",)
        assert dict(ds.sizes) == {"tau": series.n_frames, "bead": p.n_beads, "pair": p.network.n_pairs,
                                  "wall_contact": p.network.n_wall_contacts}
        np.testing.assert_array_equal(ds["tau"].values, series.tau)    # a coordinate, in tau
        np.testing.assert_array_equal(ds["vx"].values, series.vx)
        assert ds["vx"].attrs["units"] == "m/s"
        # a bead by its number: bead 13 of chain 1 is a light bead of this scene
        bead = series.bead(1, 13)
        np.testing.assert_array_equal(ds["vx"].isel(bead=bead).sel(tau=slice(5, 10)).values,
                                      series.vx[(series.tau >= 5) & (series.tau <= 10), bead])
    with xr.open_dataset(path, engine="h5netcdf", group="beads") as beads:
        assert beads["role"].dims == ("bead",) and list(beads["role"].values) == [b.role for b in p.beads]
    with xr.open_dataset(path, engine="h5netcdf", group="series/wall_force") as walls:
        assert walls["right"].dims == ("tau", "bead")
    with xr.open_dataset(path, engine="h5netcdf", group="contacts") as contacts:   # a pair's, a wall contact's
        assert contacts["pair_k"].dims == ("pair",) and contacts["wall_k"].dims == ("wall_contact",)


def test_h5py_sees_the_same_dimensions_and_the_file_still_reads(written):
    series, path = written
    with h5py.File(path) as f:
        vx = f["series/vx"]
        assert [d.label for d in vx.dims] == ["", ""]   # labels are free; the scales carry the names
        assert vx.dims[0][0].name == "/series/tau" and vx.dims[1][0].name == "/bead"
        assert f["contacts/wall_k"].dims[0][0].name == "/wall_contact"
        assert f["contacts/pair_k"].dims[0][0].name == "/pair"
        np.testing.assert_array_equal(f["bead"][()], np.arange(series.prepared.n_beads))
    again = Series.from_h5(path)
    np.testing.assert_array_equal(again.vx, series.vx)


def test_the_readme_xarray_example_runs(written):
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    (code,) = [c for c in re.findall(r"```python\n(.*?)```", readme, re.S) if "xr.open_dataset" in c]
    series, path = written
    scope: dict = {}
    exec(code.replace("runs/het/series.h5", str(path)), scope)
    np.testing.assert_array_equal(scope["ds"]["vx"].sel(tau=slice(10, 15)).isel(bead=0).values,
                                  series.vx[(series.tau >= 10) & (series.tau <= 15), 0])


def test_a_compressed_series_is_the_same_series_and_a_small_one_stays_plain(tmp_path):
    """Compression is lossless (every dataset read back equal) and chunked by whole frames; the paper's 4 MB
    series are far below COMPRESS_ABOVE_BYTES and are written plain by default."""
    import h5py
    import numpy as np

    from granlmp import RunSettings, get_engine, preset
    from granlmp.io.series import COMPRESS_ABOVE_BYTES, Series

    series = get_engine("rk4").run(preset("paper-heterogeneous"), None, RunSettings(tau_end=400.0, dt_tau=0.05),
                                   progress=False)
    assert series.nbytes < COMPRESS_ABOVE_BYTES
    series.to_h5(tmp_path / "plain.h5")
    series.to_h5(tmp_path / "gzip.h5", compress=True)
    with h5py.File(tmp_path / "plain.h5") as plain, h5py.File(tmp_path / "gzip.h5") as packed:
        assert plain["series/vx"].compression is None
        vx = packed["series/vx"]
        assert vx.compression == "gzip" and vx.shuffle and vx.chunks[1] == vx.shape[1]
        names = []
        plain.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
        for name in names:
            np.testing.assert_array_equal(plain[name][()], packed[name][()])
    back = Series.from_h5(tmp_path / "gzip.h5")
    np.testing.assert_array_equal(back.pair_energy, series.pair_energy)

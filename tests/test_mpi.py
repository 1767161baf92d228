"""`granlmp run --np N`: the deck on N MPI ranks (mpiexec and lmp of the wheels) gives the same series."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from granlmp import RunSettings, paper_heterogeneous, paper_homogeneous
from granlmp.guards import InstabilityError
from granlmp.pipeline import run_lammps

SHORT = RunSettings(tau_end=60.0, frame_every_tau=1.0)


@pytest.mark.parametrize("make", [paper_homogeneous, paper_heterogeneous])
def test_two_ranks_give_the_serial_series(make, tmp_path, lammps_module):
    scene = make()
    one = run_lammps(scene, tmp_path / "one", SHORT, progress=False)
    two = run_lammps(scene, tmp_path / "two", SHORT, progress=False, n_ranks=2)
    assert "on 2 procs" in (tmp_path / "two" / "log.lammps").read_text()
    assert two.attrs["mpi_ranks"] == 2
    for name in ("vx", "vy", "ux", "uy", "kinetic_energy", "potential_energy"):
        a, b = getattr(one, name), getattr(two, name)
        scale = np.abs(a).max()
        assert np.abs(a - b).max() <= 1e-10 * scale, name
    np.testing.assert_allclose(two.transmitted_force, one.transmitted_force, rtol=0, atol=1e-10 * 100.0)


def test_the_guard_stops_an_mpi_run(tmp_path, lammps_module):
    with pytest.raises(InstabilityError, match="kinetic energy reached"):
        run_lammps(paper_homogeneous(), tmp_path / "r", RunSettings(dt_tau=4.0, tau_end=200.0), progress=False,
                   n_ranks=2)
    assert (tmp_path / "r.failed" / "log.lammps").is_file()


@pytest.mark.parametrize("value", ["0", "-2", "1.5", "two"])
def test_bad_rank_counts(tmp_path, value):
    r = subprocess.run([sys.executable, "-m", "granlmp.cli", "run", "chain-1d", "--np", value, "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()

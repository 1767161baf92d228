"""Shared fixtures. Tests never depend on the working directory: paths come from here or tmp_path."""

from __future__ import annotations

from pathlib import Path

import pytest

STATIC = Path(__file__).parent / "static"


def _lammps_or_skip():
    from granlmp.errors import LammpsUnavailableError
    from granlmp.engines.lammps.library import load_lammps
    try:
        return load_lammps()
    except LammpsUnavailableError as exc:
        pytest.skip(f"LAMMPS wheel not available: {exc}")


@pytest.fixture(scope="session")
def lammps_module():
    """The lammps module (with the mpich MPI library loaded), or skip with the reason."""
    return _lammps_or_skip()


@pytest.fixture
def saved_figures(monkeypatch):
    """{path: matplotlib Figure} of the figures saved during the test (tests/figures.py)."""
    from figures import record

    return record(monkeypatch)

"""Loading the `lammps` Python module of the PyPI wheel, and finding its executables.

The wheel's ``liblammps.so`` needs ``libmpi.so.12`` from the ``mpich`` wheel, which is not on the
loader's path: :func:`load_lammps` loads it with RTLD_GLOBAL before importing ``lammps`` (the ``lmp``
entry point sets LD_LIBRARY_PATH itself instead). Standard library only (the worker process imports it).
"""

from __future__ import annotations

import ctypes
import functools
import shutil
import sys
from pathlib import Path

from ...errors import LammpsUnavailableError


@functools.lru_cache(maxsize=1)
def load_lammps():
    """Import and return the ``lammps`` module, loading the mpich wheel's MPI library first (once per process).

    Raises
    ------
    LammpsUnavailableError
        If the module or the MPI library it links against cannot be loaded.
    """
    mpi_library = _mpich_library()
    if mpi_library is not None:
        try:
            ctypes.CDLL(str(mpi_library), mode=ctypes.RTLD_GLOBAL)
        except OSError as exc:
            raise LammpsUnavailableError(f"cannot load the MPI library {mpi_library}: {exc}; "
                                         "reinstall it with: pip install --force-reinstall mpich") from None
    try:
        import lammps
        probe = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
        probe.close()
    except (ImportError, OSError) as exc:
        raise LammpsUnavailableError(f"LAMMPS is not importable ({exc}); install it with: pip install 'lammps[mpi]'") from None
    return lammps


def lammps_loaded() -> bool:
    """Whether this process has loaded LAMMPS (and with it MPI)."""
    return load_lammps.cache_info().currsize > 0


def _mpich_library() -> Path | None:
    """Path of libmpi.so.12 inside the installed mpich wheel, or None."""
    from importlib import metadata
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        return None
    for f in files:
        if str(f).endswith("libmpi.so.12"):
            return Path(f.locate()).resolve()
    return None


def lammps_version() -> str:
    """The LAMMPS version (e.g. '20250722') of the importable module."""
    return str(load_lammps().__version__)


def mpi_launcher() -> tuple[str, str]:
    """Paths of ``mpiexec`` (mpich wheel) and the ``lmp`` entry point (lammps wheel).

    Both are installed beside the running Python; PATH is the fallback.
    """
    here = Path(sys.executable).parent
    found = []
    for name in ("mpiexec", "lmp"):
        path = here / name if (here / name).is_file() else shutil.which(name)
        if path is None:
            raise LammpsUnavailableError(f"{name} is not installed beside {sys.executable} nor on PATH; "
                                         "install it with: pip install 'lammps[mpi]' mpich")
        found.append(str(path))
    return found[0], found[1]

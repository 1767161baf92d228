"""Exception types of granlmp.

Every error a user can cause (a bad scene, a bad option, an output directory
in the way, LAMMPS missing or failing) is a :class:`GranlmpError`; the CLI
prints its message on one line and exits with status 2. Anything else is a
bug and keeps its traceback.

Messages speak the library's terms (``run setting dt_tau``, ``n_ranks``); the
command line says which of its flags that was.
"""

from __future__ import annotations

from pathlib import Path


class GranlmpError(Exception):
    """A problem the user can fix; the message says what and how."""


class SceneError(GranlmpError, ValueError):
    """A scene (preset, TOML file or Python object) that is invalid."""


class SettingsError(GranlmpError, ValueError):
    """Run settings (dt, tau_end, frame interval, tolerance, engine options) that are invalid."""


class OutputExistsError(GranlmpError, FileExistsError):
    """The output directory exists and overwriting was not asked for."""


class LammpsUnavailableError(GranlmpError, ImportError):
    """The `lammps` Python module (or the MPI library it needs) cannot be loaded."""


class RunError(GranlmpError, RuntimeError):
    """A run that started and failed. Its directory is kept for inspection (as ``DIR.failed``);
    ``deck_dir`` says where, once it is known."""

    deck_dir: Path | None = None


class LammpsError(RunError):
    """LAMMPS stopped with an ERROR.

    Attributes
    ----------
    lammps_message : str
        The ERROR line(s) LAMMPS reported.
    deck_dir : pathlib.Path
        The directory holding the deck that failed (kept for inspection).
    log_tail : str
        The last lines of the LAMMPS log.
    """

    def __init__(self, lammps_message: str, deck_dir: Path, log_tail: str):
        self.lammps_message = lammps_message.strip()
        self.deck_dir = Path(deck_dir)
        self.log_tail = log_tail
        super().__init__(self.lammps_message)

    def __str__(self) -> str:
        # deck_dir may move (a failed run is kept as DIR.failed): the message follows it.
        first = self.lammps_message.splitlines()[0] if self.lammps_message else "unknown error"
        return f"LAMMPS failed: {first} (deck and log in {self.deck_dir})"


class InstabilityError(RunError):
    """A run's kinetic energy rose above the impact energy: the integration went unstable."""

    def __str__(self) -> str:
        message = self.args[0] if self.args else "the integration is unstable"
        return message if self.deck_dir is None else f"{message} (deck and log in {self.deck_dir})"


class SweepError(GranlmpError, ValueError):
    """A sweep file, sweep directory or sweep option that is invalid."""

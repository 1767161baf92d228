"""What every engine is: runs a prepared scene under run settings into a series (and a run directory).

An engine subclass says what it is (:attr:`Engine.name`, the one vocabulary of the CLI, sweeps, stress
and bench; :attr:`Engine.series_engine`, what its series.h5 says), which options it takes with their
defaults (:attr:`Engine.options`), and how it runs (:meth:`Engine._run`). What all runs share is here:
option checking, ``resume``, the output directory check, and the drift warning of a finished run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from ..errors import SettingsError


class Engine:
    """One engine. Subclasses set the class attributes and implement :meth:`_run`."""

    #: Registry name: 'lammps', 'rk4', 'dop853'.
    name: str = ""
    #: The ``engine`` attribute of its series: 'lammps', 'reference-rk4', ...
    series_engine: str = ""
    #: How messages name it ('LAMMPS', 'reference rk4').
    label: str = ""
    #: One line for help texts.
    description: str = ""
    #: Whether dt_tau is its step (else dt_tau only sets the frame grid).
    fixed_step: bool = True
    #: Options it takes, with their defaults.
    options: Mapping[str, Any] = {}
    #: The series attribute that holds the engine's own compute time (s): loop or solve.
    time_attr: str = ""
    #: What makes its runs more accurate, for the drift warning ('a smaller dt_tau').
    remedy: str = ""

    def check_options(self, options: Mapping[str, Any]) -> dict:
        """The options with defaults filled in; SettingsError naming an unknown or invalid one."""
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            valid = ", ".join(self.options) or "none"
            raise SettingsError(f"{', '.join(unknown)} is not an option of engine {self.name}. Its options: {valid}")
        return {**self.options, **options}

    def check_steps(self, settings) -> None:
        """SettingsError if the engine cannot count the run's steps (each engine's own limit)."""

    def check_run(self, scene, settings, options: Mapping[str, Any]) -> dict:
        """Everything that can be known wrong about a run before it starts, without running it: the options
        (returned with their defaults), the size of its series, and the step count. :meth:`run` calls it, and
        so does a sweep for each of its points before any of them runs."""
        from ..physics.prepared import as_prepared

        options = self.check_options(options)
        check_series_size(as_prepared(scene), settings)
        self.check_steps(settings)
        return options

    def matches(self, series, options: Mapping[str, Any]) -> bool:
        """Whether a finished series was made by this engine with these options (for ``resume``)."""
        return series.engine == self.series_engine

    def state(self, options: Mapping[str, Any]) -> dict:
        """The engine's part of a sweep state point (its hash names the point's directory: keep it stable)."""
        raise NotImplementedError

    def run(self, scene, out: str | Path | None = None, settings=None, *, force: bool = False,
            progress: bool = True, resume: bool = False, annotate=None, **options):
        """Run ``scene`` (a Scene or a PreparedScene) and return its :class:`~granlmp.io.series.Series`.

        Parameters
        ----------
        out : path, optional
            The run directory to create (scene.toml, series.h5, and the engine's own files). Without it
            nothing is written (LAMMPS then runs in a temporary directory, removed afterwards).
        settings : RunSettings, optional
            dt, duration and frame interval in tau (defaults: 0.01, 400, 0.5).
        force : bool
            Replace an existing ``out``.
        progress : bool
            Show a progress bar for runs longer than 2 s.
        resume : bool
            If ``out`` already holds this finished run, return it without running; if an
            interrupted run left a temporary directory, remove it and run from the start.
        annotate : callable, optional
            Called with the finished series before series.h5 is written, to add to its ``attrs`` (a run's
            check against the reference): the file is written once, with them.
        options
            The engine's own (:attr:`options`).
        """
        from ..io import rundir
        from ..model.settings import RunSettings
        from ..physics.guards import warn_drift, warn_frames
        from ..physics.prepared import as_prepared

        settings = settings or RunSettings()
        p = as_prepared(scene)
        options = self.check_run(p, settings, options)
        if resume and out is not None and not force:
            done = rundir.resume(out, p.scene, settings, lambda series: self.matches(series, options))
            if done is not None:
                return done
        if out is not None:
            rundir.check_output_dir(out, force)
        series = self._run(p, None if out is None else Path(out), settings, force=force, progress=progress,
                           annotate=annotate, **options)
        warn_drift(series, self.label, self.remedy)
        warn_frames(p, settings)   # after the run: a run that fails says only why
        return series

    def _run(self, p, out: Path | None, settings, *, force: bool, progress: bool, annotate, **options):
        raise NotImplementedError


def series_bytes(p, settings) -> int:
    """Memory (bytes) the series of a run holds: per frame and bead, velocity, displacement, energies and each
    wall's force; per frame and contact, its energy (float64)."""
    per_frame = p.n_beads * (6 + len(p.walls)) + p.network.n_pairs + p.network.n_wall_contacts
    return 8 * settings.n_frames * per_frame


def check_series_size(p, settings) -> None:
    """SettingsError if the run's series could not fit in this machine's memory (before anything runs)."""
    import os

    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):   # not a POSIX system that says
        return
    need = series_bytes(p, settings)
    if need > memory:
        raise SettingsError(f"the series of this run would hold {need / 1e9:.3g} GB ({settings.n_frames:.3g} frames of "
                            f"{p.n_beads} beads), more than this machine's {memory / 1e9:.3g} GB of memory; "
                            f"give a larger frame_every_tau or a smaller tau_end")

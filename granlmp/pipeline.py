"""The pipeline end to end: scene -> deck -> LAMMPS run -> dump -> series.h5.

:func:`run_lammps` is what ``granlmp run`` does, :func:`run_reference` what
``granlmp reference`` does. An output directory appears whole or not at all:
everything is written into a temporary sibling directory that is renamed
into place when the run has finished. A run that LAMMPS or the energy guard
stops leaves its deck and log in ``DIR.failed`` for inspection, and nothing
at ``DIR``; with ``resume``, a finished run of the same scene and settings
is returned instead of run again.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator

from .deck import DUMP_FILE, render_deck
from .errors import LammpsError, OutputExistsError, SettingsError
from .guards import DRIFT_WARN, InstabilityError, drift_message, instability_message, lost_beads_message
from .machine import usable_cores
from .scene import RunSettings, Scene

SERIES_FILE = "series.h5"
SCENE_FILE = "scene.toml"


def check_output_dir(out: str | Path, force: bool) -> Path:
    """The output path, refusing an existing one unless ``force``."""
    out = Path(out)
    for parent in out.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputExistsError(f"cannot create {out}: {parent} is a file, not a directory")
            break
    if out.exists() and not force:
        raise OutputExistsError(f"output directory {out} already exists; use --force to replace it")
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"output path {out} exists and is not a directory")
    return out


@contextlib.contextmanager
def staged_directory(out: str | Path, force: bool = False) -> Iterator[Path]:
    """Yield a temporary directory beside ``out``; rename it to ``out`` if the block succeeds.

    With ``force``, an existing ``out`` is replaced only once the new one is
    complete. If the block raises, the temporary directory is removed, except
    after a LAMMPS error, when it is kept as ``out.failed``.
    """
    out = check_output_dir(out, force).absolute()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    except OSError as exc:
        raise OutputExistsError(f"cannot create {out}: {exc.strerror}") from None
    # mkdtemp makes the directory private (0700); the result should have the user's usual permissions.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    try:
        yield tmp
    except (LammpsError, InstabilityError) as exc:
        failed = out.with_name(out.name + ".failed")
        shutil.rmtree(failed, ignore_errors=True)
        os.replace(tmp, failed)
        exc.deck_dir = failed
        if isinstance(exc, InstabilityError):
            exc.args = (f"{exc.args[0]} (deck and log in {failed})",)
        raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old-{os.getpid()}")
        os.replace(out, old)
    os.replace(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def completed_run(out: str | Path, scene: Scene, settings: RunSettings, engine: str):
    """The Series of a complete earlier run in ``out`` of this scene, settings and engine, or None.

    A run directory only appears once its run has finished (see
    :func:`staged_directory`), so one that holds ``series.h5`` and the same
    ``scene.toml`` is complete.
    """
    from .series import Series

    out = Path(out)
    try:
        same = (out / SCENE_FILE).read_text(encoding="utf-8") == scene.to_toml(settings)
    except OSError:
        return None
    if not same or not (out / SERIES_FILE).is_file():
        return None
    series = Series.from_h5(out / SERIES_FILE)
    return series if series.engine == engine else None


def _resume(out, scene: Scene, settings: RunSettings, engine: str):
    """For ``--resume``: the finished run in ``out``, or None after clearing what an interrupted one left."""
    import warnings

    out = Path(out)
    done = completed_run(out, scene, settings, engine)
    if done is not None:
        done.attrs["resumed"] = True
        return done
    if out.exists():
        raise OutputExistsError(f"{out} holds another run (other scene, settings or engine) or not a granlmp run; "
                                f"--resume continues only the same run; use --force to replace it")
    stale = list(out.absolute().parent.glob(f".{out.name}.tmp-*"))
    if stale:
        # The engines write no restart files: an interrupted run starts again from t = 0.
        warnings.warn(f"an earlier run into {out} was interrupted; runs cannot continue from where they stopped, "
                      f"so this one starts again from t = 0", RuntimeWarning, stacklevel=3)
        for path in stale:
            shutil.rmtree(path, ignore_errors=True)
    return None


def run_lammps(scene: Scene, out: str | Path | None = None, settings: RunSettings | None = None, *,
               force: bool = False, progress: bool = True, resume: bool = False, n_ranks: int = 1,
               binary_dump: bool = False):
    """Run ``scene`` with LAMMPS and return its :class:`~granlmp.series.Series`.

    Parameters
    ----------
    scene : Scene
    out : path, optional
        Run directory to create (deck, scene.toml, log, dump, series.h5). Without it the
        run happens in a temporary directory that is removed afterwards.
    settings : RunSettings, optional
        dt, duration and frame interval in tau (defaults: 0.01, 400, 0.5).
    force : bool
        Replace an existing ``out``.
    progress : bool
        Show a progress bar for runs longer than 2 s.
    resume : bool
        If ``out`` already holds this finished run, return it without running; if an
        interrupted run left a temporary directory, remove it and run from the start.
    n_ranks : int
        MPI ranks: 1 runs through the lammps module, in a child process free of numpy
        (:class:`~granlmp.lammps_run.LammpsWorker`) for a text dump of 4 million numbers or
        more (:func:`use_worker`) and in this process otherwise; more run the deck with
        ``mpiexec -n n_ranks lmp`` (the wheels' launcher and executable).
    binary_dump : bool
        Write the dump as LAMMPS binary (``dump.granlmp.bin``): the same series, less time
        formatting and parsing text; for runs whose dump nobody reads (sweep points).
    """
    from .contacts import MotionEnergies, bead_arrays, build_network
    from .dump import DumpFollower, read_binary_dump, read_dump
    from .lammps_run import GuardHalt, LammpsWorker, lammps_version, run_deck, run_deck_mpi
    from .series import Series

    settings = settings or RunSettings()
    if isinstance(n_ranks, bool) or not isinstance(n_ranks, int) or n_ranks < 1:
        raise SettingsError(f"--np must be a whole number >= 1, got {n_ranks!r}")
    if resume and out is not None and not force:
        done = _resume(out, scene, settings, "lammps")
        if done is not None:
            return done
    if out is not None:
        check_output_dir(out, force)
    expected_frames = settings.n_steps // settings.frame_stride + 1
    with contextlib.ExitStack() as stack:
        worker = None
        if n_ranks == 1 and not binary_dump and use_worker(dump_numbers_at_most(scene, settings)):
            # A big text dump runs in a process free of numpy (printf is slow here); it loads LAMMPS meanwhile.
            worker = stack.enter_context(LammpsWorker())
        deck = render_deck(scene, settings, binary_dump=binary_dump, n_ranks=n_ranks)
        # fail before anything is written if LAMMPS is missing
        version = worker.loaded()["version"] if worker is not None else lammps_version()
        if out is None:
            run_dir = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="granlmp-")))
        else:
            run_dir = stack.enter_context(staged_directory(out, force))
        if worker is not None:
            stack.callback(worker.close)  # before the directory is removed: nothing may still write into it
        deck.write(run_dir)
        (run_dir / SCENE_FILE).write_text(scene.to_toml(settings), encoding="utf-8")
        follower = energies = None
        if (n_ranks == 1 and not binary_dump
                and follow_dump(expected_frames * len(scene.beads) * len(deck.dump_columns))):
            # The contact energies of the frames parsed are computed in the follower's thread too, while
            # LAMMPS runs; the series then needs only the last frames' (the same numbers either way).
            energies = MotionEnergies(build_network(scene), bead_arrays(scene)["position"], expected_frames,
                                      len(scene.beads))
            follower = DumpFollower(run_dir / DUMP_FILE, deck.dump_columns, expected_frames,
                                    on_frames=lambda columns, n: energies.extend(columns["c_u[1]"],
                                                                                 columns["c_u[2]"], n))
            stack.callback(follower.close)
        try:
            if n_ranks > 1:
                loop_s = run_deck_mpi(run_dir, deck.n_steps, n_ranks, deck.dt_s, progress=progress)
            elif worker is not None:
                loop_s = worker.run(run_dir, deck.n_steps, progress=progress, follower=follower)
            else:
                loop_s = run_deck(run_dir, deck.n_steps, progress=progress, follower=follower)
        except GuardHalt as halt:
            raise InstabilityError(instability_message(scene, "LAMMPS", settings.dt_tau,
                                                       halt.time_s * math.sqrt(scene.zeta), halt.ke_ratio)) from None
        except LammpsError as exc:
            if "lost atoms" in str(exc).lower():
                # Beads cannot leave the box of an energy-conserving run (deck.box_bounds): an unstable one.
                raise InstabilityError(lost_beads_message(scene, "LAMMPS", settings.dt_tau)) from None
            raise
        if follower is not None:
            raw = follower.result(progress=progress)
        elif binary_dump:
            raw = read_binary_dump(run_dir / deck.dump_file, deck.dump_columns)
        else:
            raw = read_dump(run_dir / DUMP_FILE, deck.dump_columns, progress=progress, expected_frames=expected_frames)
        series = Series.from_lammps_dump(raw, scene, deck, energies=energies, attrs={
            "lammps_version": version, "loop_time_s": loop_s, "dt_tau": settings.dt_tau,
            "mpi_ranks": n_ranks,
            "tau_end_requested": settings.tau_end})
        series.to_h5(run_dir / SERIES_FILE)
    warn_drift(series, "LAMMPS")
    return series


#: Dumps of at least this many numbers are parsed while LAMMPS runs (about 0.3 s of parsing):
#: below it a thread would save little.
FOLLOW_MIN_NUMBERS = 2_000_000
#: Text dumps of at least this many numbers run in a LammpsWorker. In this process every dump number
#: costs about 45 ns more (numpy's printf handlers: Output 1.97 s against 1.53 s for the 9.6 million
#: numbers of validation/printf_check.md), and a worker costs about 0.2 s to start (Python, the lammps
#: module, a LAMMPS instance) where this process keeps its lammps module loaded from run to run:
#: the two break even near 4 million numbers (the paper's scenes by default have 0.38 million).
WORKER_MIN_NUMBERS = 4_000_000


def dump_numbers_at_most(scene: Scene, settings: RunSettings) -> int:
    """How many numbers the text dump of ``scene`` under ``settings`` holds at most, known before the deck is
    rendered: frames x beads x (id vx vy c_u[1] c_u[2] and a force column for each wall fix, of which there is
    one per wall and bead material before pruning)."""
    frames = settings.n_steps // settings.frame_stride + 1
    materials = len({bead.material for bead in scene.beads})
    return frames * len(scene.beads) * (5 + len(scene.wall_objects) * materials)


def use_worker(n_numbers: int) -> bool:
    """Whether a serial text-dump run of ``n_numbers`` dump numbers goes through a :class:`LammpsWorker`."""
    return n_numbers >= WORKER_MIN_NUMBERS


def follow_dump(n_numbers: int) -> bool:
    """Whether to parse a dump of ``n_numbers`` numbers in a thread while LAMMPS writes it.

    Only big dumps, and only when this process may use more than one core:
    on one core the thread would only take turns with LAMMPS. (Small runs,
    such as sweep points, never follow; big runs on a fully loaded machine
    lose nothing measurable, see validation/overhead.md.)
    """
    if n_numbers < FOLLOW_MIN_NUMBERS:
        return False
    return usable_cores() > 1


def warn_drift(series, engine: str) -> None:
    """Warn if the finished run's energy drifted more than guards.DRIFT_WARN."""
    import warnings

    from .analysis import energy_drift

    drift = energy_drift(series)
    if not drift <= DRIFT_WARN:
        warnings.warn(drift_message(engine, drift), RuntimeWarning, stacklevel=3)


def run_reference(scene: Scene, out: str | Path | None = None, settings: RunSettings | None = None, *,
                  method: str = "dop853", rtol: float = 1e-12, force: bool = False, resume: bool = False):
    """Solve ``scene`` with the reference ODE solver; return its Series (and write ``out`` if given).

    Parameters
    ----------
    method : 'rk4' (fixed step ``settings.dt_tau``, the paper's method) or 'dop853'
        (adaptive, order 8, to relative tolerance ``rtol``; ``dt_tau`` then only sets the frame grid).
    out : path, optional
        Directory to create with ``scene.toml`` and ``series.h5``, the same schema as a LAMMPS run.
    """
    import time

    from .reference import series_from_frames, solve

    settings = settings or RunSettings()
    if resume and out is not None and not force:
        done = _resume(out, scene, settings, f"reference-{method}")
        if done is not None and (method != "dop853" or done.attrs.get("rtol") == rtol):
            return done
        if done is not None:
            raise OutputExistsError(f"{out} holds a DOP853 run of another rtol; use --force to replace it")
    if out is not None:
        check_output_dir(out, force)
    start = time.perf_counter()
    taus, frames = solve(scene, settings, method=method, rtol=rtol)
    attrs = {"solve_time_s": time.perf_counter() - start, "dt_tau": settings.dt_tau,
             "tau_end_requested": settings.tau_end, "method": method}
    if method == "dop853":
        attrs["rtol"] = rtol
    series = series_from_frames(scene, settings, taus, frames, method, attrs)
    if out is not None:
        with staged_directory(out, force) as run_dir:
            (run_dir / SCENE_FILE).write_text(scene.to_toml(settings), encoding="utf-8")
            series.to_h5(run_dir / SERIES_FILE)
    warn_drift(series, f"reference {method}")
    return series

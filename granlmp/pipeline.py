"""The pipeline end to end: scene -> deck -> LAMMPS run -> dump -> series.h5.

:func:`run_lammps` is what ``granlmp run`` does. Its output directory
appears whole or not at all: everything is written into a temporary sibling
directory that is renamed into place when the run has finished. A run that
LAMMPS stops leaves its deck and log in ``DIR.failed`` for inspection, and
nothing at ``DIR``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator

from .deck import DUMP_FILE, render_deck
from .errors import LammpsError, OutputExistsError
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
    except LammpsError as exc:
        failed = out.with_name(out.name + ".failed")
        shutil.rmtree(failed, ignore_errors=True)
        os.replace(tmp, failed)
        exc.deck_dir = failed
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


def run_lammps(scene: Scene, out: str | Path | None = None, settings: RunSettings | None = None, *,
               force: bool = False, progress: bool = True):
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
    """
    from .dump import read_dump
    from .lammps_run import lammps_version, load_lammps, run_deck
    from .series import Series

    settings = settings or RunSettings()
    if out is not None:
        check_output_dir(out, force)
    load_lammps()  # fail before anything is written if LAMMPS is missing
    deck = render_deck(scene, settings)
    with contextlib.ExitStack() as stack:
        if out is None:
            run_dir = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="granlmp-")))
        else:
            run_dir = stack.enter_context(staged_directory(out, force))
        deck.write(run_dir)
        (run_dir / SCENE_FILE).write_text(scene.to_toml(settings), encoding="utf-8")
        loop_s = run_deck(run_dir, deck.n_steps, progress=progress)
        raw = read_dump(run_dir / DUMP_FILE, deck.dump_columns, progress=progress)
        series = Series.from_lammps_dump(raw, scene, deck, attrs={
            "lammps_version": lammps_version(), "loop_time_s": loop_s, "dt_tau": settings.dt_tau,
            "tau_end_requested": settings.tau_end})
        series.to_h5(run_dir / SERIES_FILE)
    return series


def run_reference(scene: Scene, out: str | Path | None = None, settings: RunSettings | None = None, *,
                  method: str = "dop853", rtol: float = 1e-12, force: bool = False):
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
    return series

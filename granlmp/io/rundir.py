"""Run directories: their file names, and their appearing whole or not at all.

Every run (and deck) directory is written into a temporary sibling that is renamed into place when the
run has finished (:func:`staged_directory`). A run that failed (:class:`~granlmp.errors.RunError`: LAMMPS
or the energy guard stopped it) leaves its deck and log in ``DIR.failed`` for inspection, and nothing at
``DIR``. :func:`resume` gives back a finished run of the same scene, settings and engine instead of
running it again.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import warnings
from pathlib import Path
from typing import Iterator

from ..errors import OutputExistsError, RunError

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
        raise OutputExistsError(f"output directory {out} already exists; force=True replaces it")
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"output path {out} exists and is not a directory")
    return out


@contextlib.contextmanager
def staged_directory(out: str | Path, force: bool = False) -> Iterator[Path]:
    """Yield a temporary directory beside ``out``; rename it to ``out`` if the block succeeds.

    With ``force``, an existing ``out`` is replaced only once the new one is
    complete. If the block raises, the temporary directory is removed, except
    after a :class:`~granlmp.errors.RunError`, when it is kept as ``out.failed``.
    """
    out = check_output_dir(out, force).absolute()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{os.getpid()}-", dir=out.parent))
    except OSError as exc:
        raise OutputExistsError(f"cannot create {out}: {exc.strerror}") from None
    # mkdtemp makes the directory private (0700); the result should have the user's usual permissions.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    try:
        yield tmp
    except RunError as exc:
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


def completed_run(out: str | Path, scene, settings, matches):
    """The Series of a complete earlier run in ``out`` of this scene and settings for which
    ``matches(series)`` holds (the same engine and options), or None.

    A run directory only appears once its run has finished (see :func:`staged_directory`), so one that
    holds ``series.h5`` and the same ``scene.toml`` is complete.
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
    return series if matches(series) else None


def remove_dead_stagings(out: str | Path) -> None:
    """Remove the staging directories of runs into ``out`` whose process has ended (a hard kill leaves its
    ``.<name>.tmp-<pid>-*`` behind); those of live processes are theirs, and stay.

    The commands call it before a run into ``out``, not :func:`staged_directory`: it lists ``out``'s parent,
    which for a sweep's point holds every other point's directory (the sweep clears its own leftovers once,
    at its start).
    """
    out = Path(out).absolute()
    for path in out.parent.glob(f".{out.name}.tmp-*"):
        pid = path.name[len(f".{out.name}.tmp-"):].split("-", 1)[0]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(path, ignore_errors=True)
        except PermissionError:   # another user's live process
            pass


def resume(out: str | Path, scene, settings, matches):
    """For ``resume``: the finished run in ``out`` (``attrs['resumed']`` set), or None after clearing what an
    interrupted one left; OutputExistsError if ``out`` holds something else."""
    out = Path(out)
    done = completed_run(out, scene, settings, matches)
    if done is not None:
        done.attrs["resumed"] = True
        return done
    if out.exists():
        raise OutputExistsError(f"{out} holds another run (other scene, settings or engine) or not a granlmp run; "
                                f"resume=True continues only the same run; force=True replaces it")
    stale = list(out.absolute().parent.glob(f".{out.name}.tmp-*"))
    if stale:
        # The engines write no restart files: an interrupted run starts again from t = 0.
        warnings.warn(f"an earlier run into {out} was interrupted; runs cannot continue from where they stopped, "
                      f"so this one starts again from t = 0", RuntimeWarning, stacklevel=3)
        for path in stale:
            shutil.rmtree(path, ignore_errors=True)
    return None


def write_run_files(run_dir: Path, scene, settings) -> None:
    """The scene file every run and deck directory holds (``scene.toml``, with the run's [run] table)."""
    (run_dir / SCENE_FILE).write_text(scene.to_toml(settings), encoding="utf-8")

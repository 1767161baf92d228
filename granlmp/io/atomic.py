"""The one atomic writer: a file appears whole or not at all.

Everything granlmp writes (series.h5, figures, tables, JSON records) is written under a temporary name in
the same directory and renamed into place, so a reader (or a sweep that restarts after a kill) never sees
half a file. Temporary names are ``.<stem>.tmp-<pid>-<thread><suffix>``: hidden, unique per writer, and
with the file's own suffix (libraries that choose a format by suffix still see it).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import threading
from pathlib import Path
from typing import Any, Iterator


def temporary_name(path: Path) -> Path:
    """The temporary name beside ``path`` that this process and thread write it under."""
    return path.with_name(f".{path.stem}.tmp-{os.getpid()}-{threading.get_ident()}{path.suffix}")


def is_temporary(name: str) -> bool:
    """Whether a file or directory name is a temporary one left by a writer that was stopped."""
    return name.startswith(".") and (".tmp-" in name or ".old-" in name)


@contextlib.contextmanager
def atomic_path(path: str | Path, fsync: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write ``path`` under; rename it into place if the block succeeds.

    With ``fsync`` the file's data reach the disk before the rename (records that mark work as done).
    If the block raises, the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        if fsync:
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.parent.is_dir():
            tmp.unlink(missing_ok=True)


def write_text(path: str | Path, text: str, fsync: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    path = Path(path)
    with atomic_path(path, fsync=fsync) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def json_safe(value: Any) -> Any:
    """A value as JSON can hold it: a float that is NaN or infinite becomes None (a quantity that does not
    apply, or could not be measured); everything else is returned as it is."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: str | Path, data: Any, fsync: bool = True, indent: int | None = 2) -> Path:
    """Write ``data`` as JSON (no NaN; other objects as their str) to ``path`` atomically, synced to disk."""
    return write_text(path, json.dumps(data, indent=indent, allow_nan=False, default=str) + "\n", fsync=fsync)

"""The files of a sweep directory: the manifest, each point's records, the event log and the lock.

    DIR/sweep.json           the points (hash and parameters), current and from earlier versions of the file
    DIR/events.jsonl         one line per finished or failed point
    DIR/points/<hash>/       the point's run directory, point.json, and result.json (written last) or error.json
    DIR/summary.csv, .h5     the summary table (summary.py)
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any, Mapping

from ...errors import SweepError
from ...io.atomic import is_temporary, write_json
from ...io.rundir import SERIES_FILE

POINTS_DIR = "points"
MANIFEST_FILE = "sweep.json"
EVENTS_FILE = "events.jsonl"
LOCK_FILE = ".sweep.lock"
POINT_FILE = "point.json"
RESULT_FILE = "result.json"
ERROR_FILE = "error.json"
SUMMARY_CSV = "summary.csv"
SUMMARY_H5 = "summary.h5"

DONE, FAILED, PENDING = "done", "failed", "pending"


def read_json(path: Path) -> Any | None:
    """The JSON record at ``path``, or None if it is missing or not a whole JSON text (cut short, overwritten)."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):   # ValueError: not JSON, or not even UTF-8
        return None


def append_event(out: Path, record: Mapping[str, Any]) -> None:
    # One short line per write with O_APPEND: lines of concurrent workers do not interleave.
    line = (json.dumps(record, allow_nan=False, default=str) + "\n").encode("utf-8")
    fd = os.open(out / EVENTS_FILE, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def read_events(out: Path) -> list[dict]:
    """The event log's records; a line cut short by a crash is skipped."""
    try:
        lines = (out / EVENTS_FILE).read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        return []
    records = []
    for line in lines:
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            pass
    return records


def log_missing_completions(out: Path, done: list[str]) -> int:
    """End a torn last line, and append a DONE event for each finished point in ``done`` that has none.

    Returns how many events were added.

    A point's result record is written before its event, so a worker killed
    between the two (a SIGKILL, its parent's death) leaves a finished point
    that the log does not know. The event is added when the sweep next starts,
    marked ``recovered``: the log then holds one completion per finished point.
    """
    logged = {e.get("hash") for e in read_events(out) if e.get("state") == DONE}
    missing = [h for h in done if h not in logged]
    path = out / EVENTS_FILE
    if path.exists() and path.stat().st_size:
        with open(path, "rb+") as log:   # a line cut short by a crash: end it, so the next one stands alone
            log.seek(-1, os.SEEK_END)
            if log.read(1) != b"\n":
                log.write(b"\n")
    for h in missing:
        result = read_json(out / POINTS_DIR / h / RESULT_FILE) or {}
        append_event(out, {"hash": h, "state": DONE, "time": time.time(), "recovered": True,
                           "run_time_s": result.get("run_time_s")})
    return len(missing)


_UNREAD = object()


def point_state(point_dir: Path, h: str, result=_UNREAD) -> str:
    """DONE if the point's result record exists (with its series, unless the sweep keeps none), FAILED if it has
    an error record, else PENDING. ``result``: the record, if read already (None if there is none)."""
    if result is _UNREAD:
        result = read_json(point_dir / RESULT_FILE)
    if result is not None and result.get("hash") == h and (
            (point_dir / SERIES_FILE).exists() or result.get("series_kept") is False):
        return DONE
    if (point_dir / ERROR_FILE).exists():
        return FAILED
    return PENDING


#: The descriptors of the sweep locks this process holds (a forked worker closes its copies).
_held_locks: set[int] = set()


def close_inherited_locks() -> None:
    """In a process forked from a sweep's: close the copies of its lock descriptors. The lock (flock) is
    released once every copy is closed, so a pool worker kept after its sweep would otherwise hold the
    directory locked against the next sweep into it."""
    while _held_locks:
        os.close(_held_locks.pop())


class locked:
    """An exclusive lock on the sweep directory: two sweeps never run into one directory at once."""

    def __init__(self, out: Path):
        self.path = out / LOCK_FILE
        self.fd = None

    def __enter__(self):
        import fcntl
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(self.fd, 64, 0).decode(errors="replace").strip()
            os.close(self.fd)
            raise SweepError(f"another sweep is running in {self.path.parent}"
                             f"{f' (pid {holder})' if holder else ''}; wait for it or stop it") from None
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, str(os.getpid()).encode(), 0)
        _held_locks.add(self.fd)
        return self

    def __exit__(self, *exc):
        _held_locks.discard(self.fd)
        os.close(self.fd)  # closing releases the lock


def remove_leftovers(points_dir: Path) -> None:
    """Remove the temporary directories and files of runs that were stopped while being written."""
    for entry in points_dir.iterdir():
        if is_temporary(entry.name):
            shutil.rmtree(entry, ignore_errors=True) if entry.is_dir() else entry.unlink(missing_ok=True)
    for entry in points_dir.glob("*/.*.tmp-*"):
        entry.unlink(missing_ok=True)


def write_manifest(out: Path, sweep) -> None:
    """Write sweep.json: the points of this sweep file, and those of earlier versions still on disk."""
    manifest = read_json(out / MANIFEST_FILE) or {}
    known = {p["hash"]: p for p in manifest.get("points", [])}
    for p in sweep.points:
        known[p.hash] = {"hash": p.hash, "parameters": dict(p.parameters)}
    names = list(manifest.get("parameters", []))
    names += [n for n in sweep.parameters if n not in names]
    # Points of earlier versions of the sweep file stay listed: their directories are still there.
    current = [p.hash for p in sweep.points]
    order = current + [h for h in known if h not in set(current)]
    write_json(out / MANIFEST_FILE, {"name": sweep.name, "source": sweep.source, "parameters": names,
                                      "current": current, "points": [known[h] for h in order]})


def params_text(parameters: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in parameters.items()) or "base"

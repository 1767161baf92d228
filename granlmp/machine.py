"""The machine a run or a timing happens on: usable cores, CPU model, whether a progress bar can be drawn.

Standard library only.
"""

from __future__ import annotations

import os
import platform


def usable_cores() -> int:
    """How many cores this process may run on (its CPU affinity; the CPU count where there is none)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def bar_disabled(progress: bool) -> bool | None:
    """tqdm's ``disable`` for a bar asked for with ``progress``: True if not asked for; else None, with which tqdm
    draws it only where its stream is a terminal (a bar redrawn with carriage returns would fill a log file, a
    batch system's output or a pipe with its every state)."""
    return None if progress else True


def machine_info() -> dict:
    """nproc, CPU model, Python and platform, for the record of a timing."""
    model = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"nproc": usable_cores(), "cpu_model": model, "python": platform.python_version(),
            "platform": platform.platform()}


def machine_text() -> str:
    """One line naming the machine a timing ran on: cores, CPU model, Python, granlmp."""
    from . import __version__

    m = machine_info()
    return f"{m['nproc']} cores, {m['cpu_model']}; Python {m['python']}, granlmp {__version__}"

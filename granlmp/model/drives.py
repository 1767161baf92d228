"""Drives: a force applied to a bead by an actuator, a signal in time (harmonic, tone burst, chirp, half-sine, a table).

A :class:`Drive` names a bead by its site (chain, 1-based index along it), the direction of the force (a unit
vector, default +x, into a chain struck from the left) and its :class:`Signal`: the force in N at time t (s),
zero before ``start_s`` and after the signal ends. With s = t - start_s:

==============  ============================================================  ==================
signal          F(s) / amplitude_n, for 0 <= s < length                       length
==============  ============================================================  ==================
``harmonic``    sin(2 pi f s)                                                 ``duration_s``
``tone_burst``  sin(2 pi f s) (1 - cos(2 pi f s / cycles)) / 2 (Hann window)  ``cycles`` / f
``chirp``       sin(2 pi (f0 s + (f1 - f0) s^2 / (2 D))), linear sweep        ``duration_s`` = D
``half_sine``   sin(pi s / D), one force pulse                                ``duration_s`` = D
``table``       linear between the rows (time_s, force_n) of a table, in N    its last time
==============  ============================================================  ==================

(f: ``frequency_hz``; f0, f1: ``start_hz``, ``end_hz``; a table's forces are in N and its amplitude is 1.)
A drive pushes with the signal's force on top of everything else on the bead (a precompression's held force
included); the energy it puts in is the work it does, which the series carry (granlmp/physics/drives.py
evaluates the signals, their power and the energy bound; the engines integrate the work with the motion; the deck
applies the same signal with LAMMPS's ``fix addforce``, granlmp/engines/lammps/drives.py).

In a scene file::

    [[drives]]
    chain = 1
    index = 1
    signal = "tone_burst"
    amplitude_n = 0.5
    frequency_hz = 3000.0
    cycles = 8
    # direction = [1.0, 0.0]; start_s = 0.0; name = "actuator"
    # a table: signal = "table", file = "force.csv" (a header time_s,force_n), or times_s = [...], forces_n = [...]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..errors import SceneError
from . import validate as v

#: The signals and the parameters each takes (beside amplitude_n and start_s; a table's are its rows).
SIGNALS = {
    "harmonic": ("frequency_hz", "duration_s"),
    "tone_burst": ("frequency_hz", "cycles"),
    "chirp": ("start_hz", "end_hz", "duration_s"),
    "half_sine": ("duration_s",),
    "table": ("times_s", "forces_n"),
}

#: A table has at most this many rows: LAMMPS evaluates it as one formula of a term per row, a few times at every
#: step, so its cost grows with its rows (resample a longer one).
MAX_TABLE_ROWS = 200
#: A scene has at most this many drives: LAMMPS gives each its group, and it has 32 groups in all.
MAX_DRIVES = 16


@dataclass(frozen=True)
class Signal:
    """A drive's force in time: ``kind`` (a key of :data:`SIGNALS`) and its parameters (SI units)."""

    kind: str
    amplitude_n: float = 1.0
    start_s: float = 0.0
    frequency_hz: float | None = None
    duration_s: float | None = None
    cycles: float | None = None
    start_hz: float | None = None
    end_hz: float | None = None
    times_s: tuple[float, ...] = ()
    forces_n: tuple[float, ...] = ()

    def __post_init__(self):
        if self.kind not in SIGNALS:
            raise SceneError(f"drive signal {self.kind!r} is not a valid signal. Please choose one of: "
                             f"{', '.join(SIGNALS)}")
        where = f"{self.kind} drive"
        given = {k for k in ("frequency_hz", "duration_s", "cycles", "start_hz", "end_hz")
                 if getattr(self, k) is not None} | ({"times_s", "forces_n"} if self.times_s or self.forces_n
                                                    else set())
        need = set(SIGNALS[self.kind])
        if given != need:
            missing, extra = sorted(need - given), sorted(given - need)
            raise SceneError(f"{where}: " + "; ".join(
                ([f"needs {', '.join(missing)}"] if missing else []) +
                ([f"takes no {', '.join(extra)} (it takes {', '.join(sorted(need))})"] if extra else [])))
        start = v.finite(f"{where}: start_s", self.start_s)
        if start < 0.0:
            raise SceneError(f"{where}: start_s must be >= 0 s, got {self.start_s!r}")
        object.__setattr__(self, "start_s", start)
        object.__setattr__(self, "amplitude_n", v.positive(f"{where}: amplitude_n", self.amplitude_n))
        for k in ("frequency_hz", "duration_s", "cycles", "start_hz", "end_hz"):
            if getattr(self, k) is not None:
                object.__setattr__(self, k, v.positive(f"{where}: {k}", getattr(self, k)))
        if self.kind == "table":
            self._check_table(where)

    def _check_table(self, where: str) -> None:
        times = tuple(v.finite(f"{where}: times_s", t) for t in self.times_s)
        forces = tuple(v.finite(f"{where}: forces_n", f) for f in self.forces_n)
        if len(times) != len(forces) or len(times) < 2:
            raise SceneError(f"{where}: needs at least two rows of time_s and force_n of the same length, got "
                             f"{len(times)} times and {len(forces)} forces")
        if len(times) > MAX_TABLE_ROWS:
            raise SceneError(f"{where}: {len(times)} rows, more than {MAX_TABLE_ROWS} (LAMMPS evaluates the table "
                             f"as one formula at every step); resample it")
        if times[0] < 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise SceneError(f"{where}: times_s must start at 0 s or later and increase, got {times[:4]}...")
        if self.amplitude_n != 1.0:
            raise SceneError(f"{where}: its forces are in N (forces_n); it takes no amplitude_n")
        if not any(forces):
            raise SceneError(f"{where}: every force is 0 N: the drive would do nothing")
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "forces_n", forces)

    @property
    def length_s(self) -> float:
        """How long the signal lasts from ``start_s`` (s): after it the force is zero."""
        if self.kind == "tone_burst":
            return self.cycles / self.frequency_hz
        if self.kind == "table":
            return self.times_s[-1]
        return self.duration_s

    @property
    def end_s(self) -> float:
        return self.start_s + self.length_s

    @property
    def highest_frequency_hz(self) -> float | None:
        """The highest frequency the signal carries (its spectrum's main content): f; a tone burst's main lobe's
        edge f (1 + 2 / cycles); a chirp's higher end; a half-sine's 1 / D (its spectrum's first zero); None for a
        table (any)."""
        if self.kind == "harmonic":
            return self.frequency_hz
        if self.kind == "tone_burst":
            return self.frequency_hz * (1.0 + 2.0 / self.cycles)
        if self.kind == "chirp":
            return max(self.start_hz, self.end_hz)
        if self.kind == "half_sine":
            return 1.0 / self.duration_s
        return None

    def to_dict(self) -> dict:
        out = {"signal": self.kind}
        if self.kind != "table":
            out["amplitude_n"] = self.amplitude_n
        if self.start_s:
            out["start_s"] = self.start_s
        for k in SIGNALS[self.kind]:
            value = getattr(self, k)
            out[k] = list(value) if isinstance(value, tuple) else value
        return out


@dataclass(frozen=True)
class Drive:
    """A force ``signal`` on bead ``index`` (1-based) of ``chain`` along ``direction``, called ``name``."""

    chain: int
    index: int
    signal: Signal
    direction: tuple[float, float] = (1.0, 0.0)
    name: str = field(default="")

    def __post_init__(self):
        object.__setattr__(self, "chain", v.positive_int("drive chain", self.chain))
        object.__setattr__(self, "index", v.positive_int("drive index", self.index))
        if not isinstance(self.signal, Signal):
            raise SceneError(f"a drive's signal must be a Signal, got {self.signal!r}")
        object.__setattr__(self, "direction", v.unit_vector("drive direction", self.direction))
        object.__setattr__(self, "name", v.name("drive name", self.name or f"c{self.chain}b{self.index}"))

    def to_dict(self) -> dict:
        out = {"chain": self.chain, "index": self.index, "name": self.name, **self.signal.to_dict()}
        if self.direction != (1.0, 0.0):
            out["direction"] = list(self.direction)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Drive":
        data = v.table("[[drives]] entry", data)
        kind = data.get("signal")
        v.keys("[[drives]] entry", data, required={"chain", "index", "signal"},
               optional={"name", "direction", "amplitude_n", "start_s", "frequency_hz", "duration_s", "cycles",
                         "start_hz", "end_hz", "times_s", "forces_n"})
        signal_args = {k: data[k] for k in ("amplitude_n", "start_s", "frequency_hz", "duration_s", "cycles",
                                             "start_hz", "end_hz") if k in data}
        for k in ("times_s", "forces_n"):
            if k in data:
                if not isinstance(data[k], list):
                    raise SceneError(f"[[drives]] entry: {k} must be a list of numbers, got {data[k]!r}")
                signal_args[k] = tuple(data[k])
        return cls(chain=data["chain"], index=data["index"], signal=Signal(kind=kind, **signal_args)
                   if isinstance(kind, str) else _no_signal(kind),
                   direction=data.get("direction", (1.0, 0.0)), name=data.get("name", ""))


def _no_signal(kind):
    raise SceneError(f"[[drives]] entry: signal must be one of {', '.join(SIGNALS)}, got {kind!r}")


def drives_from_list(entries) -> tuple[Drive, ...]:
    """Drives from Drive objects or plain tables (a scene file's [[drives]]); names unique."""
    if isinstance(entries, Mapping) or isinstance(entries, (str, bytes)):
        raise SceneError("drives must be a list of tables ([[drives]] entries with chain, index and signal)")
    drives = tuple(d if isinstance(d, Drive) else Drive.from_dict(d) for d in entries)
    v.unique("drive", [d.name for d in drives])
    if len(drives) > MAX_DRIVES:
        raise SceneError(f"{len(drives)} drives: granlmp takes at most {MAX_DRIVES} (LAMMPS gives each a group of its "
                         f"own, of 32 in all)")
    return drives


def read_table_csv(path: Path) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(times_s, forces_n) of a CSV file with the header time_s,force_n and a row per point."""
    import csv

    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise SceneError(f"drive table {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read drive table {str(path)!r}: {exc}") from None
    if not rows or [c.strip() for c in rows[0]] != ["time_s", "force_n"]:
        raise SceneError(f"drive table {str(path)!r}: the first line must be the header time_s,force_n")
    times, forces = [], []
    for line, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        try:
            t, f = (float(c) for c in row)
        except ValueError:
            raise SceneError(f"drive table {str(path)!r}, line {line}: two numbers time_s,force_n, got "
                             f"{','.join(row)!r}") from None
        times.append(t)
        forces.append(f)
    return tuple(times), tuple(forces)


def inline_drive_files(data: dict, base_dir: Path) -> dict:
    """A scene file's data with each table drive's ``file = "force.csv"`` (relative to ``base_dir``) read into
    its times_s and forces_n, so that the scene holds the table itself."""
    drives = data.get("drives")
    if not isinstance(drives, list):
        return data
    out = []
    for d in drives:
        if isinstance(d, dict) and "file" in d:
            d = dict(d)
            if "times_s" in d or "forces_n" in d:
                raise SceneError("[[drives]] entry: give either file or times_s and forces_n, not both")
            file = d.pop("file")
            if not isinstance(file, str):
                raise SceneError(f"[[drives]] entry: file must be the path of a CSV file, got {file!r}")
            times, forces = read_table_csv(base_dir / file)
            d["times_s"], d["forces_n"] = list(times), list(forces)
        out.append(d)
    return {**data, "drives": out}

"""Drives: a force on a bead by an actuator, or a wall moved, a signal in time (harmonic, tone burst, chirp,
half-sine, a table; a wall also at a constant speed).

A :class:`Drive` names a bead by its site (chain, 1-based index along it), the direction of the force (a unit
vector, default +x, into a chain struck from the left) and its :class:`Signal`: the force in N at time t (s),
zero before ``start_s`` and after the signal ends. A :class:`WallDrive` names a wall of the scene and moves it
along its normal by a displacement signal (m, positive into the beads): zero before ``start_s``, and after the
signal ends the wall stays where it ended. With s = t - start_s:

==============  ============================================================  ==================
signal          F(s) / amplitude_n, or u(s) / amplitude_m, for 0 <= s < L     length L
==============  ============================================================  ==================
``harmonic``    sin(2 pi f s)                                                 ``duration_s``
``tone_burst``  sin(2 pi f s) (1 - cos(2 pi f s / cycles)) / 2 (Hann window)  ``cycles`` / f
``chirp``       sin(2 pi (f0 s + (f1 - f0) s^2 / (2 D))), linear sweep        ``duration_s`` = D
``half_sine``   sin(pi s / D), one pulse                                      ``duration_s`` = D
``table``       linear between the rows (time_s, force_n or displacement_m)   its last time
``ramp``        a wall only: u(s) = speed_m_s s, a constant speed             ``duration_s``
==============  ============================================================  ==================

(f: ``frequency_hz``; f0, f1: ``start_hz``, ``end_hz``; a table's values are in N or m and its amplitude is 1; a
wall's table starts at 0 m, and its amplitude and speed may be negative: away from the beads.)
A drive pushes with the signal's force on top of everything else on the bead (a precompression's held force
included), and a moved wall pushes with its contacts' forces; the energy they put in is the work they do, which
the series carry (granlmp/physics/drives.py evaluates the signals, their power and the energy bound; the engines
integrate the work with the motion; the deck applies a force with LAMMPS's ``fix addforce`` and moves a wall as
a moving region of ``fix wall/gran/region``, granlmp/engines/lammps/drives.py).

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

    [[drives]]
    wall = "right"          # a wall of the scene, moved into the beads at 1 mm/s
    signal = "ramp"
    speed_m_s = 1e-3
    duration_s = 0.01       # then it stays there
    # or signal = "harmonic", amplitude_m = 1e-7, frequency_hz = 3000.0, duration_s = 1e-3; a table's file has
    # the header time_s,displacement_m
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..errors import SceneError
from . import validate as v

#: The signals and the parameters each takes (beside the amplitude and start_s; a table's are its rows).
SIGNALS = {
    "harmonic": ("frequency_hz", "duration_s"),
    "tone_burst": ("frequency_hz", "cycles"),
    "chirp": ("start_hz", "end_hz", "duration_s"),
    "half_sine": ("duration_s",),
    "table": ("times_s", "values"),
    "ramp": ("duration_s",),
}
#: What a signal carries: a force on a bead (N) or a wall's displacement (m). The scene file's names of its
#: amplitude and its table's column for each; a ramp (a wall's constant speed) only moves walls.
UNITS = {"n": {"amplitude": "amplitude_n", "values": "forces_n", "column": "force_n", "what": "force"},
         "m": {"amplitude": "amplitude_m", "values": "displacements_m", "column": "displacement_m",
               "what": "displacement"}}
SPEED_KEY = "speed_m_s"

#: A table has at most this many rows: LAMMPS evaluates it as one formula of a term per row, a few times at every
#: step, so its cost grows with its rows (resample a longer one).
MAX_TABLE_ROWS = 200
#: A scene has at most this many drives: LAMMPS gives each its group, and it has 32 groups in all.
MAX_DRIVES = 16

_PARAMETERS = ("frequency_hz", "duration_s", "cycles", "start_hz", "end_hz")


@dataclass(frozen=True)
class Signal:
    """A drive's signal in time: ``kind`` (a key of :data:`SIGNALS`), its parameters (SI units), and ``unit``:
    ``"n"`` for a force (``amplitude`` in N, a table's ``values`` in N, zero after the signal ends) or ``"m"``
    for a wall's displacement (m; it stays where the signal ends; a ramp's ``amplitude`` is its speed, m/s)."""

    kind: str
    amplitude: float = 1.0
    start_s: float = 0.0
    frequency_hz: float | None = None
    duration_s: float | None = None
    cycles: float | None = None
    start_hz: float | None = None
    end_hz: float | None = None
    times_s: tuple[float, ...] = ()
    values: tuple[float, ...] = ()
    unit: str = "n"

    def __post_init__(self):
        if self.unit not in UNITS:
            raise SceneError(f"a signal's unit is 'n' (a force) or 'm' (a displacement), got {self.unit!r}")
        kinds = [k for k in SIGNALS if k != "ramp" or self.unit == "m"]
        if self.kind not in kinds:
            raise SceneError(f"drive signal {self.kind!r} is not a valid signal for a {self.what}. Please choose "
                             f"one of: {', '.join(kinds)}")
        where = f"{self.kind} drive"
        given = {k for k in _PARAMETERS if getattr(self, k) is not None} | (
            {"times_s", "values"} if self.times_s or self.values else set())
        need = set(SIGNALS[self.kind])
        if given != need:
            missing, extra = sorted(need - given), sorted(given - need)
            names = lambda keys: ", ".join(self.key(k) for k in keys)  # noqa: E731
            raise SceneError(f"{where}: " + "; ".join(
                ([f"needs {names(missing)}"] if missing else []) +
                ([f"takes no {names(extra)} (it takes {names(sorted(need))})"]
                 if extra else [])))
        start = v.finite(f"{where}: start_s", self.start_s)
        if start < 0.0:
            raise SceneError(f"{where}: start_s must be >= 0 s, got {self.start_s!r}")
        object.__setattr__(self, "start_s", start)
        amplitude = v.finite(f"{where}: {self.key('amplitude')}", self.amplitude)
        if self.unit == "n" and not amplitude > 0.0:
            raise SceneError(f"{where}: {self.key('amplitude')} must be > 0, got {self.amplitude!r} (the force's "
                             f"sign is its direction's)")
        if amplitude == 0.0:
            raise SceneError(f"{where}: {self.key('amplitude')} must not be 0: the drive would do nothing")
        object.__setattr__(self, "amplitude", amplitude)
        for k in _PARAMETERS:
            if getattr(self, k) is not None:
                object.__setattr__(self, k, v.positive(f"{where}: {k}", getattr(self, k)))
        if self.kind == "table":
            self._check_table(where)

    @property
    def what(self) -> str:
        """'force' or 'displacement'."""
        return UNITS[self.unit]["what"]

    def key(self, field_name: str) -> str:
        """The scene file's name of a field: amplitude_n or amplitude_m (speed_m_s for a ramp), forces_n or
        displacements_m for a table's values."""
        if field_name == "amplitude" and self.kind == "ramp":
            return SPEED_KEY
        return UNITS[self.unit].get(field_name, field_name)

    def _check_table(self, where: str) -> None:
        values_key = self.key("values")
        times = tuple(v.finite(f"{where}: times_s", t) for t in self.times_s)
        values = tuple(v.finite(f"{where}: {values_key}", f) for f in self.values)
        if len(times) != len(values) or len(times) < 2:
            raise SceneError(f"{where}: needs at least two rows of time_s and {UNITS[self.unit]['column']} of the "
                             f"same length, got {len(times)} times and {len(values)} {self.what}s")
        if len(times) > MAX_TABLE_ROWS:
            raise SceneError(f"{where}: {len(times)} rows, more than {MAX_TABLE_ROWS} (LAMMPS evaluates the table "
                             f"as one formula at every step); resample it")
        if times[0] < 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise SceneError(f"{where}: times_s must start at 0 s or later and increase, got {times[:4]}...")
        if self.amplitude != 1.0:
            raise SceneError(f"{where}: its {self.what}s are in {values_key}; it takes no {self.key('amplitude')}")
        if not any(values):
            raise SceneError(f"{where}: every {self.what} is 0: the drive would do nothing")
        if self.unit == "m" and values[0] != 0.0:
            raise SceneError(f"{where}: a wall's displacement table must start at 0 m (the wall's place at t = 0), "
                             f"got {values[0]!r} m: a jump would move the wall at an infinite speed")
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "values", values)

    @property
    def length_s(self) -> float:
        """How long the signal lasts from ``start_s`` (s): after it a force is zero and a displacement stays
        where it ended."""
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
        table (any) and a ramp (none)."""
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
            out[self.key("amplitude")] = self.amplitude
        if self.start_s:
            out["start_s"] = self.start_s
        for k in SIGNALS[self.kind]:
            value = getattr(self, k)
            out[self.key(k)] = list(value) if isinstance(value, tuple) else value
        return out

    @classmethod
    def from_dict(cls, where: str, data: Mapping[str, Any], unit: str) -> "Signal":
        """The signal of a [[drives]] entry's keys (the scene file's names for ``unit``)."""
        kind = data.get("signal")
        if not isinstance(kind, str):
            raise SceneError(f"{where}: signal must be one of {', '.join(SIGNALS)}, got {kind!r}")
        names = UNITS[unit]
        args = {k: data[k] for k in ("start_s",) + _PARAMETERS if k in data}
        for key in (names["amplitude"], SPEED_KEY):
            if key in data:
                args["amplitude"] = data[key]
        if "times_s" in data or names["values"] in data:
            for key, field_name in (("times_s", "times_s"), (names["values"], "values")):
                if not isinstance(data.get(key), list):
                    raise SceneError(f"{where}: {key} must be a list of numbers, got {data.get(key)!r}")
                args[field_name] = tuple(data[key])
        return cls(kind=kind, unit=unit, **args)


def signal_keys(unit: str) -> set[str]:
    """The keys a [[drives]] entry may have for its signal, for a force (``"n"``) or a displacement (``"m"``)."""
    names = UNITS[unit]
    return ({"signal", "start_s", "times_s", names["amplitude"], names["values"]} | set(_PARAMETERS)
            | ({SPEED_KEY} if unit == "m" else set()))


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
        if not isinstance(self.signal, Signal) or self.signal.unit != "n":
            raise SceneError(f"a bead's drive takes a force Signal (unit 'n'), got {self.signal!r}")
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
        v.keys("[[drives]] entry", data, required={"chain", "index", "signal"},
               optional={"name", "direction"} | signal_keys("n"))
        return cls(chain=data["chain"], index=data["index"], signal=Signal.from_dict("[[drives]] entry", data, "n"),
                   direction=data.get("direction", (1.0, 0.0)), name=data.get("name", ""))


@dataclass(frozen=True)
class WallDrive:
    """The wall ``wall`` (a name of the scene's walls) moved along its normal by the displacement ``signal``
    (unit 'm'; positive into the beads), called ``name``. A ramp moves it at a constant speed."""

    wall: str
    signal: Signal
    name: str = field(default="")

    def __post_init__(self):
        object.__setattr__(self, "wall", v.name("drive wall", self.wall))
        if not isinstance(self.signal, Signal) or self.signal.unit != "m":
            raise SceneError(f"a wall's drive takes a displacement Signal (unit 'm'), got {self.signal!r}")
        object.__setattr__(self, "name", v.name("drive name", self.name or f"{self.wall}_wall"))

    def to_dict(self) -> dict:
        return {"wall": self.wall, "name": self.name, **self.signal.to_dict()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "WallDrive":
        data = v.table("[[drives]] entry", data)
        v.keys("[[drives]] entry of a wall", data, required={"wall", "signal"}, optional={"name"} | signal_keys("m"))
        return cls(wall=data["wall"], signal=Signal.from_dict("[[drives]] entry", data, "m"), name=data.get("name", ""))


def drives_from_list(entries) -> tuple:
    """Drives (:class:`Drive` on beads, :class:`WallDrive` on walls) from such objects or plain tables (a scene
    file's [[drives]]: a table with ``wall`` moves a wall, one with ``chain`` and ``index`` pushes a bead); names
    unique."""
    if isinstance(entries, Mapping) or isinstance(entries, (str, bytes)):
        raise SceneError("drives must be a list of tables ([[drives]] entries with chain, index and signal, or wall "
                         "and signal)")
    drives = tuple(d if isinstance(d, (Drive, WallDrive)) else
                   (WallDrive.from_dict(d) if isinstance(d, Mapping) and "wall" in d else Drive.from_dict(d))
                   for d in entries)
    v.unique("drive", [d.name for d in drives])
    if len(drives) > MAX_DRIVES:
        raise SceneError(f"{len(drives)} drives: granlmp takes at most {MAX_DRIVES} (LAMMPS gives each a group of its "
                         f"own, of 32 in all)")
    walls = [d.wall for d in drives if isinstance(d, WallDrive)]
    v.unique("wall drive's wall", walls)
    return drives


def read_table_csv(path: Path, unit: str = "n") -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(times_s, values) of a CSV file with the header time_s,force_n (``unit`` 'n') or time_s,displacement_m
    ('m') and a row per point."""
    import csv

    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise SceneError(f"drive table {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read drive table {str(path)!r}: {exc}") from None
    column = UNITS[unit]["column"]
    if not rows or [c.strip() for c in rows[0]] != ["time_s", column]:
        raise SceneError(f"drive table {str(path)!r}: the first line must be the header time_s,{column}")
    times, forces = [], []
    for line, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        try:
            t, f = (float(c) for c in row)
        except ValueError:
            raise SceneError(f"drive table {str(path)!r}, line {line}: two numbers time_s,{column}, got "
                             f"{','.join(row)!r}") from None
        times.append(t)
        forces.append(f)
    return tuple(times), tuple(forces)


def inline_drive_files(data: dict, base_dir: Path) -> dict:
    """A scene file's data with each table drive's ``file = "force.csv"`` (relative to ``base_dir``) read into
    its times_s and forces_n (a wall's: displacements_m), so that the scene holds the table itself."""
    drives = data.get("drives")
    if not isinstance(drives, list):
        return data
    out = []
    for d in drives:
        if isinstance(d, dict) and "file" in d:
            d = dict(d)
            unit = "m" if "wall" in d else "n"
            values = UNITS[unit]["values"]
            if "times_s" in d or values in d:
                raise SceneError(f"[[drives]] entry: give either file or times_s and {values}, not both")
            file = d.pop("file")
            if not isinstance(file, str):
                raise SceneError(f"[[drives]] entry: file must be the path of a CSV file, got {file!r}")
            times, column = read_table_csv(base_dir / file, unit)
            d["times_s"], d[values] = list(times), list(column)
        out.append(d)
    return {**data, "drives": out}

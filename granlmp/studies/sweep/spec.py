"""The sweep file: its keys, its grids and points, and the state points they resolve to (with their hashes).

See :mod:`granlmp.studies.sweep` for the format.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

from ...errors import GranlmpError, SceneError, SettingsError, SweepError
from ...model import PRESETS, load
from ...model.scene import read_toml_file

#: Hex digits of the sha256 that name a point's directory (64 bits: no collision in any real sweep).
HASH_LENGTH = 16
SWEEP_KEYS = ("name", "base", "engine", "method", "rtol", "keep_dump", "keep_series", "run", "grid", "points")
RUN_KEYS = ("dt_tau", "tau_end", "frame_every_tau", "tol")
ENGINE_PARAMETERS = ("engine", "method", "rtol")
ALIASES = {"v0_bar": "excitation.v0_bar", "v0_m_s": "excitation.v0_m_s"}
#: Derived leaf of a kind: its radius in units of the reference radius R1.
RADIUS_RATIO = "radius_over_r1"


@dataclass(frozen=True)
class Point:
    """One state point: what is run (``state``, canonical JSON) and the parameters that chose it.

    ``parameters`` maps each varied parameter to its value as shown in
    tables (the name of a named value, a compact text for a segment list).
    """

    hash: str
    state_json: str
    parameters: Mapping[str, Any] = field(compare=False)

    @property
    def state(self) -> dict:
        """The state point: {'scene': scene data, 'run': settings, 'engine': {...}} (a fresh copy)."""
        return json.loads(self.state_json)



@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its name, the varied parameters (in file order) and its points."""

    name: str
    parameters: tuple[str, ...]
    points: tuple[Point, ...]
    keep_dump: bool = False
    keep_series: bool = True
    source: str = ""
    duplicates: int = 0   # points that resolved to a state point already in the sweep
    #: engine "fastest": the choices made, (the points' positions in ``points``, FastestChoice) per group
    choices: tuple = field(default=(), compare=False)


def canonical_json(data: Any) -> str:
    """The one JSON text of plain data: sorted keys, no spaces, ASCII, no NaN (so hashes are stable)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def state_hash(state: Mapping[str, Any]) -> str:
    """The state point's name: the first HASH_LENGTH hex digits of the sha256 of its canonical JSON."""
    return hashlib.sha256(canonical_json(state).encode("ascii")).hexdigest()[:HASH_LENGTH]


def load_sweep(path: str | Path, log=None) -> Sweep:
    """Read, resolve and validate a sweep file; every point's scene and settings are checked here (``log``: told
    what engine "fastest" measures and chooses, if the file asks for it).

    Raises
    ------
    SweepError
        With one line naming the file, the key or point, and what would be valid.
    """
    path = Path(path)
    data = read_toml_file(path, "sweep file", SweepError)
    try:
        return sweep_from_dict(data, base_dir=path.parent, default_name=path.stem, source=str(path), log=log)
    except SweepError as exc:
        raise SweepError(f"{path}: {exc}") from None


def sweep_from_dict(data: Mapping[str, Any], base_dir: str | Path = ".", default_name: str = "sweep",
                    source: str = "", log=None) -> Sweep:
    """A :class:`Sweep` from parsed TOML (see the module docstring); ``base`` files resolve against ``base_dir``.

    Points of engine "fastest" get the engine and dt that :func:`granlmp.studies.fastest.choose_fastest`
    measures on a few of them (those of one tolerance, duration and frame interval together), told to ``log``.
    """
    from .resolve import resolve_point   # resolve reads this module's keys and paths
    unknown = sorted(set(data) - set(SWEEP_KEYS))
    if unknown:
        raise SweepError(f"{', '.join(map(repr, unknown))} is not a valid key of a sweep file. "
                         f"Please choose from: {', '.join(SWEEP_KEYS)}")
    if "base" not in data:
        raise SweepError("missing key 'base' (a preset name, e.g. paper-homogeneous, or a scene .toml file)")
    name = data.get("name", safe_name(default_name))
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_" for c in name):
        raise SweepError(f"name must be letters, digits, '-' and '_', got {name!r}")
    keep_dump = data.get("keep_dump", False)
    if not isinstance(keep_dump, bool):
        raise SweepError(f"keep_dump must be true or false, got {keep_dump!r}")
    keep_series = data.get("keep_series", True)
    if not isinstance(keep_series, bool):
        raise SweepError(f"keep_series must be true or false, got {keep_series!r}")
    if keep_dump and not keep_series:
        raise SweepError("keep_dump = true keeps each point's run directory, keep_series = false keeps none: "
                         "give one of them")
    base_scene, base_run = _base(data["base"], Path(base_dir))
    base_scene = dict(base_scene, name=name)
    run = dict(base_run)
    sweep_run = data.get("run", {})
    if not isinstance(sweep_run, Mapping):
        raise SweepError(f"[run] must be a table, got {sweep_run!r}")
    for key, value in sweep_run.items():
        _check_run_key(f"run.{key}")
        run[key] = value
    if "tol" in sweep_run and "dt_tau" in sweep_run:
        raise SweepError("[run]: give dt_tau or tol, not both (tol chooses the timestep)")
    if "tol" in sweep_run:
        run.pop("dt_tau", None)   # a tolerance chooses the timestep the base file may have set
    engine = {k: data[k] for k in ENGINE_PARAMETERS if k in data}
    if engine.get("engine") == "fastest" and "dt_tau" not in sweep_run:
        run.pop("dt_tau", None)   # the base file's dt: the fastest engine chooses its own

    combos = list(_combinations(data))
    names: list[str] = []
    for combo in combos:
        for key in combo:
            if key not in names:
                names.append(key)
    resolved: list[_Resolved] = []
    for n, combo in enumerate(combos, start=1):
        where = f"point {n} ({_describe(combo)})" if combo else "the base point"
        try:
            state, deferred = resolve_point(base_scene, run, engine, {k: v for k, (_, v) in combo.items()})
        except (SweepError, SceneError, SettingsError) as exc:
            raise SweepError(f"{where}: {exc}") from None
        except TypeError as exc:  # e.g. a table where Scene expects a number
            raise SweepError(f"{where}: {exc}") from None
        resolved.append(_Resolved(where, combo, state, *(deferred or ())))
    groups = _choose_fastest(resolved, log)
    points: list[Point] = []
    position: dict[int, int] = {}   # resolved entry -> its point's position
    seen: dict[str, int] = {}
    duplicates = 0
    for n, entry in enumerate(resolved):
        h = state_hash(entry.state)
        if h in seen:
            duplicates += 1
            position[n] = seen[h]
            continue
        seen[h] = position[n] = len(points)
        points.append(Point(h, canonical_json(entry.state), {k: label for k, (label, _) in entry.combo.items()}))
    choices = tuple((tuple(position[n] for n in members), choice) for members, choice in groups)
    return Sweep(name=name, parameters=tuple(names), points=tuple(points), keep_dump=keep_dump,
                 keep_series=keep_series, source=source, duplicates=duplicates, choices=choices)


@dataclass
class _Resolved:
    """One point of a sweep file on its way to a state point: resolved at once, or, for engine "fastest", once
    the sweep's choice is made (state None until then, with the prepared scene, settings and tol it needs)."""

    where: str
    combo: dict
    state: dict | None
    prepared: Any = None
    settings: Any = None
    tol: float | None = None


def _choose_fastest(resolved: list[_Resolved], log=None) -> list[tuple]:
    """Fill in the state points of the points of engine "fastest" (state None): a choice per group of one
    tolerance, duration and frame interval (granlmp.studies.fastest); return (the group's positions in
    ``resolved``, its FastestChoice) of each group."""
    from .. import fastest
    from .resolve import fastest_state

    groups: dict[tuple, list[int]] = {}
    for n, entry in enumerate(resolved):
        if entry.state is None:
            groups.setdefault((entry.tol, entry.settings.tau_end, entry.settings.frame_every_tau), []).append(n)
    made = []
    for (tol, _, _), members in groups.items():
        entries = [resolved[n] for n in members]
        try:
            choice = fastest.choose_fastest([(e.prepared, e.settings) for e in entries], tol, log=log)
        except GranlmpError as exc:   # e.g. a scene the reference cannot solve (ModelBreakdown)
            raise SweepError(f"engine fastest, measured on points such as {entries[0].where}: {exc}; give the "
                             "engine by name") from None
        if log:
            log(choice.text())
        for entry in entries:
            try:
                entry.state = fastest_state(entry.prepared, entry.settings, choice)
            except SweepError as exc:
                raise SweepError(f"{entry.where}: {exc}") from None
            entry.prepared = None   # not kept for ten thousand points
        made.append((members, choice))
    return made


def safe_name(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "-" for c in text) or "sweep"


def _base(spec: Any, base_dir: Path) -> tuple[dict, dict]:
    """(scene data, run settings data) of the base: a preset or a scene file relative to ``base_dir``."""
    if not isinstance(spec, str) or not spec:
        raise SweepError(f"base must be a preset name or a scene file path, got {spec!r}")
    target = spec if spec in PRESETS else str(base_dir / spec)
    if spec not in PRESETS and not Path(target).exists():
        raise SweepError(f"base {spec!r} is neither a preset ({', '.join(PRESETS)}) nor a scene file "
                         f"(looked for {target})")
    try:
        scene, settings = load(target)
    except (SceneError, SettingsError) as exc:
        raise SweepError(f"base: {exc}") from None
    return scene.to_dict(), (settings.to_dict() if settings is not None else {})


def _combinations(data: Mapping[str, Any]) -> Iterable[dict[str, tuple[Any, Any]]]:
    """Each point's parameters as {canonical path: (label, value)}: the grids' products, then the points."""
    grids = data.get("grid", [])
    if isinstance(grids, Mapping):
        grids = [grids]
    if not isinstance(grids, list) or not all(isinstance(g, Mapping) for g in grids):
        raise SweepError("grid must be a table ([grid]) or an array of tables ([[grid]])")
    explicit = data.get("points", [])
    if not isinstance(explicit, list) or not all(isinstance(p, Mapping) for p in explicit):
        raise SweepError("points must be an array of tables ([[points]])")
    if not grids and not explicit:
        yield {}
        return
    for g_no, grid in enumerate(grids, start=1):
        axes = []
        for key, values in grid.items():
            path = canonical(key)
            choices = _choices(f"grid {g_no}: {key!r}", values)
            axes.append([(path, c) for c in choices])
        for combo in itertools.product(*axes):
            yield dict(combo)
    for p_no, point in enumerate(explicit, start=1):
        combo = {}
        for key, value in point.items():
            path = canonical(key)
            if isinstance(value, Mapping):
                choices = _choices(f"points {p_no}: {key!r}", value)
                if len(choices) != 1:
                    raise SweepError(f"points {p_no}: {key!r}: a named value is a table of one name = value, "
                                     f"got {len(choices)} names")
                combo[path] = choices[0]
            else:
                combo[path] = (_label(value), value)
        yield combo


def _choices(where: str, values: Any) -> list[tuple[Any, Any]]:
    """(label, value) of each choice: a list of values, or a table of name = value."""
    if isinstance(values, Mapping):
        if not values:
            raise SweepError(f"{where}: no values")
        return [(str(name), value) for name, value in values.items()]
    if not isinstance(values, list) or not values:
        raise SweepError(f"{where}: give a non-empty list of values, or a table of name = value, got {values!r}")
    return [(_label(v), v) for v in values]


def _label(value: Any) -> Any:
    """How a value shows in tables: numbers and strings as they are, a segment list compactly."""
    if isinstance(value, list) and all(isinstance(s, Mapping) for s in value):
        return "/".join(f"{s.get('count', '?')}{s.get('kind', '?')}{'+c' if s.get('coupled') else ''}"
                        for s in value)
    if isinstance(value, (list, Mapping)):
        return canonical_json(value)
    return value


def _describe(combo: Mapping[str, tuple[Any, Any]]) -> str:
    return ", ".join(f"{k} = {label}" for k, (label, _) in combo.items())


def canonical(key: str) -> str:
    """The parameter's canonical path (aliases resolved); its syntax is checked here, its target later."""
    if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
        raise SweepError(f"{key!r} is not a parameter path (dotted names such as kinds.light.radius_m)")
    key = ALIASES.get(key, key)
    if key.startswith("run."):
        _check_run_key(key)
    return key


def _check_run_key(path: str) -> None:
    name = path.split(".", 1)[1]
    if name not in RUN_KEYS:
        raise SweepError(f"{path!r}: {name!r} is not a valid run setting. Please choose from: {', '.join(RUN_KEYS)}")

"""Sweeps: many variants of one scene, run in parallel, each finished point kept.

A sweep file (TOML) names a base scene and the parameters to vary::

    name = "mitigation"                 # optional; default: the file's stem
    base = "paper-heterogeneous"        # a preset, or a scene file (relative to this file)
    engine = "lammps"                   # or "reference" (with method = "rk4" | "dop853", rtol)
    keep_dump = false                   # the LAMMPS dump is removed once series.h5 holds the run

    [run]                               # dt_tau, tau_end, frame_every_tau; or tol (chooses dt_tau)
    tau_end = 400

    [[grid]]                            # a cartesian product; several [[grid]] blocks are joined
    "kinds.light.radius_over_r1" = [0.3, 0.5, 0.8]
    "excitation.v0_bar" = [1e-4, 1e-3]
    [grid."layout.segments"]            # named values: the name labels the point in tables and plots
    paper = [{kind = "heavy", count = 7, coupled = true}, {kind = "light", count = 6}, ...]

    [[points]]                          # explicit points, added to the grid's
    "layout.segments" = {homogeneous = [{kind = "heavy", count = 20, coupled = true}]}

A parameter is a dotted path into the scene's plain data
(:meth:`Scene.to_dict`, list items by 0-based position, e.g.
``layout.segments.0.count``), ``kinds.<kind>.radius_over_r1`` (a radius in
units of the reference radius R1), ``run.<setting>``, ``engine``, ``method``
or ``rtol``; ``v0_bar`` and ``v0_m_s`` are short for ``excitation.*``.

Each point is an immutable state point: the resolved scene (kinds and
materials that no bead uses dropped), the run settings and the engine. The
sha256 of its canonical JSON names its directory ``DIR/points/<hash>/``: the
run directory of :func:`~granlmp.pipeline.run_lammps` (deck, log,
series.h5), with ``point.json`` (state point and parameters) and
``result.json`` (the analysis summary and timings). ``result.json`` is
written last, atomically, and is what marks a point finished: a re-run
skips such points and redoes every other one, so a sweep can be stopped at
any moment and started again. A failed point gets ``error.json`` instead and
does not stop the others. ``DIR/sweep.json`` lists the points,
``DIR/events.jsonl`` records each completion, and ``DIR/summary.csv`` /
``DIR/summary.h5`` tabulate every point.

Points run in worker processes that each load LAMMPS once
(:class:`~concurrent.futures.ProcessPoolExecutor` with an initializer), or on
any :class:`~concurrent.futures.Executor`, e.g. a Dask distributed client's
``get_executor()``. Dask workers must run one thread each (``--nthreads 1``):
a LAMMPS run changes its process's working directory.

This module plans and runs sweeps and tabulates them; the physics is the
pipeline's, the numbers are :mod:`granlmp.analysis`'s.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import csv
import hashlib
import itertools
import json
import math
import os
import shutil
import signal
import sys
import threading
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from .deck import BINARY_DUMP_FILE, DUMP_FILE
from .errors import GranlmpError, SceneError, SettingsError, SweepError
from .scene import PRESETS, RunSettings, Scene, load, settings_to_dict

#: Hex digits of the sha256 that name a point's directory (64 bits: no collision in any real sweep).
HASH_LENGTH = 16
ENGINES = ("lammps", "reference")
METHODS = ("rk4", "dop853")
DEFAULT_METHOD = "dop853"
DEFAULT_RTOL = 1e-12
SWEEP_KEYS = ("name", "base", "engine", "method", "rtol", "keep_dump", "run", "grid", "points")
RUN_KEYS = ("dt_tau", "tau_end", "frame_every_tau", "tol")
ENGINE_PARAMETERS = ("engine", "method", "rtol")
ALIASES = {"v0_bar": "excitation.v0_bar", "v0_m_s": "excitation.v0_m_s"}
#: Derived leaf of a kind: its radius in units of the reference radius R1.
RADIUS_RATIO = "radius_over_r1"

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

#: Columns of the summary table that every point has: name -> (description, unit).
METRICS = {
    "peak_force_n": ("peak transmitted force", "N"),
    "peak_force_tau": ("time of the peak transmitted force", "tau"),
    "attenuation_kinetic": ("energy attenuation (last bead kinetic)", "1"),
    "attenuation_total": ("energy attenuation (last bead kinetic + contact)", "1"),
    "equipartition_bead": ("equipartition bead", "1"),
    "equipartition_crossing": ("bead where the chains' primary peaks cross", "1"),
    "final_share_excited": ("final energy share of the excited chain", "1"),
    "final_share_absorbing": ("final energy share of the absorbing chain", "1"),
    "energy_drift": ("energy drift max |E/E0 - 1|", "1"),
    "run_time_s": ("wall time of the point", "s"),
    "loop_time_s": ("LAMMPS loop time (or solver time)", "s"),
    "dt_tau": ("timestep", "tau"),
    "dt_s": ("timestep", "s"),
}
#: Summary columns that hold text.
TEXT_COLUMNS = ("hash", "state", "engine", "error")


# --------------------------------------------------------------------------- the sweep file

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

    def scene(self) -> Scene:
        return Scene.from_dict(self.state["scene"])

    def settings(self) -> RunSettings:
        run = {k: v for k, v in self.state["run"].items() if k != "tol"}
        return RunSettings(**run)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its name, the varied parameters (in file order) and its points."""

    name: str
    parameters: tuple[str, ...]
    points: tuple[Point, ...]
    keep_dump: bool = False
    source: str = ""
    duplicates: int = 0   # points that resolved to a state point already in the sweep


def canonical_json(data: Any) -> str:
    """The one JSON text of plain data: sorted keys, no spaces, ASCII, no NaN (so hashes are stable)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def state_hash(state: Mapping[str, Any]) -> str:
    """The state point's name: the first HASH_LENGTH hex digits of the sha256 of its canonical JSON."""
    return hashlib.sha256(canonical_json(state).encode("ascii")).hexdigest()[:HASH_LENGTH]


def load_sweep(path: str | Path) -> Sweep:
    """Read, resolve and validate a sweep file; every point's scene and settings are checked here.

    Raises
    ------
    SweepError
        With one line naming the file, the key or point, and what would be valid.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SweepError(f"sweep file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepError(f"cannot read sweep file {str(path)!r}: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: not valid TOML: {exc}") from None
    try:
        return sweep_from_dict(data, base_dir=path.parent, default_name=path.stem, source=str(path))
    except SweepError as exc:
        raise SweepError(f"{path}: {exc}") from None


def sweep_from_dict(data: Mapping[str, Any], base_dir: str | Path = ".", default_name: str = "sweep",
                    source: str = "") -> Sweep:
    """A :class:`Sweep` from parsed TOML (see the module docstring); ``base`` files resolve against ``base_dir``."""
    unknown = sorted(set(data) - set(SWEEP_KEYS))
    if unknown:
        raise SweepError(f"{', '.join(map(repr, unknown))} is not a valid key of a sweep file. "
                         f"Please choose from: {', '.join(SWEEP_KEYS)}")
    if "base" not in data:
        raise SweepError("missing key 'base' (a preset name, e.g. paper-homogeneous, or a scene .toml file)")
    name = data.get("name", _safe_name(default_name))
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_" for c in name):
        raise SweepError(f"name must be letters, digits, '-' and '_', got {name!r}")
    keep_dump = data.get("keep_dump", False)
    if not isinstance(keep_dump, bool):
        raise SweepError(f"keep_dump must be true or false, got {keep_dump!r}")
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

    combos = list(_combinations(data))
    names: list[str] = []
    for combo in combos:
        for key in combo:
            if key not in names:
                names.append(key)
    points: list[Point] = []
    seen: set[str] = set()
    duplicates = 0
    for n, combo in enumerate(combos, start=1):
        where = f"point {n} ({_describe(combo)})" if combo else "the base point"
        try:
            state = _resolve(base_scene, run, engine, {k: v for k, (_, v) in combo.items()})
        except (SweepError, SceneError, SettingsError) as exc:
            raise SweepError(f"{where}: {exc}") from None
        except TypeError as exc:  # e.g. a table where Scene expects a number
            raise SweepError(f"{where}: {exc}") from None
        h = state_hash(state)
        if h in seen:
            duplicates += 1
            continue
        seen.add(h)
        points.append(Point(h, canonical_json(state), {k: label for k, (label, _) in combo.items()}))
    return Sweep(name=name, parameters=tuple(names), points=tuple(points), keep_dump=keep_dump,
                 source=source, duplicates=duplicates)


def _safe_name(text: str) -> str:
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
    return scene.to_dict(), (settings_to_dict(settings) if settings is not None else {})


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
            path = _canonical(key)
            choices = _choices(f"grid {g_no}: {key!r}", values)
            axes.append([(path, c) for c in choices])
        for combo in itertools.product(*axes):
            yield dict(combo)
    for p_no, point in enumerate(explicit, start=1):
        combo = {}
        for key, value in point.items():
            path = _canonical(key)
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


def _canonical(key: str) -> str:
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


# --------------------------------------------------------------------------- resolving one point

def _resolve(base_scene: Mapping[str, Any], base_run: Mapping[str, Any], base_engine: Mapping[str, Any],
             params: Mapping[str, Any]) -> dict:
    """The state point of one set of parameters, validated (Scene, RunSettings, engine)."""
    scene = copy.deepcopy(dict(base_scene))
    run = dict(base_run)
    engine = dict(base_engine)
    if "run.tol" in params and "run.dt_tau" in params:
        raise SweepError("give run.dt_tau or run.tol, not both (run.tol chooses the timestep)")
    # A point's own timestep rule replaces the sweep's: tol drops dt_tau, dt_tau drops tol.
    if "run.tol" in params:
        run.pop("dt_tau", None)
    if "run.dt_tau" in params:
        run.pop("tol", None)
    # Likewise a point's engine (method) replaces the sweep's with its own options.
    if "engine" in params:
        engine = {k: v for k, v in engine.items() if k == "engine" or k in params}
    if "method" in params and "rtol" not in params:
        engine.pop("rtol", None)
    ratios = []
    for path, value in params.items():
        if path in ENGINE_PARAMETERS:
            engine[path] = value
        elif path.startswith("run."):
            run[path[4:]] = value
        elif path.startswith("kinds.") and path.endswith("." + RADIUS_RATIO) and path.count(".") == 2:
            ratios.append((path.split(".")[1], path, value))
        else:
            _set_path(scene, path, value)
    # Ratios after absolute values, so that a varied R1 is the one they scale.
    for kind, path, value in ratios:
        if kind not in scene["kinds"]:
            raise SweepError(f"{path!r}: {kind!r} is not a bead kind of the base scene. "
                             f"Please choose from: {', '.join(sorted(scene['kinds']))}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise SweepError(f"{path!r} must be a number > 0, got {value!r}")
        reference = scene["layout"].get("reference_kind", "heavy")
        r1 = scene["kinds"].get(reference, {}).get("radius_m")
        if r1 is None:
            raise SweepError(f"{path!r}: the reference kind {reference!r} has no radius to scale")
        scene["kinds"][kind]["radius_m"] = float(value) * r1
    built = Scene.from_dict(scene)
    return {"scene": _pruned(built), "run": _resolve_run(built, run), "engine": _resolve_engine(engine)}


def _valid_keys(data: dict, parts: list[str], depth: int, node: dict) -> list[str]:
    """What may follow ``parts[:depth]`` in a parameter path."""
    if depth == 0:
        tables = [f"{k}.*" for k in sorted(node) if isinstance(node[k], dict)]
        return tables + ["layout.segments", "run.*", "engine", "method", "rtol", "v0_bar", "v0_m_s"]
    valid = set(node)
    if parts[:depth] == ["excitation"]:
        valid |= {"v0_bar", "v0_m_s"}
    if depth == 2 and parts[0] == "kinds":
        valid.add(RADIUS_RATIO)
    return sorted(valid)


def _set_path(data: dict, path: str, value: Any) -> None:
    """Set ``path`` (dotted, list items by 0-based position) in the scene data, naming what is valid if not."""
    parts = path.split(".")
    node: Any = data
    for depth, part in enumerate(parts):
        where = ".".join(parts[:depth]) or "the scene"
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise SweepError(f"{path!r}: {where} is a list of {len(node)}; give a 0-based position "
                                 f"0..{len(node) - 1}, got {part!r}")
            key: Any = int(part)
        elif isinstance(node, dict):
            valid = _valid_keys(data, parts, depth, node)
            if part not in node and part not in valid:
                what = "a valid parameter" if depth == 0 else f"a valid key of {where}"
                raise SweepError(f"{path!r}: {part!r} is not {what}. Please choose from: {', '.join(valid)}"
                                 + (f" (run.* is {', '.join(RUN_KEYS)})" if depth == 0 else ""))
            key = part
        else:
            raise SweepError(f"{path!r}: {where} is a value, not a table or list")
        if depth < len(parts) - 1:
            node = node[key]
            continue
        current = node[key] if isinstance(node, list) or key in node else None
        if isinstance(current, dict):
            raise SweepError(f"{path!r} is a table; vary one of its keys: {', '.join(sorted(current))}")
        if parts[:depth] == ["excitation"] and key in ("v0_bar", "v0_m_s"):
            node.pop("v0_m_s" if key == "v0_bar" else "v0_bar", None)  # one of the two sets V0
        node[key] = copy.deepcopy(value)


def _pruned(scene: Scene) -> dict:
    """The scene's data without kinds and materials no bead or wall uses, nor an unused coupling kind.

    Two points that build the same arrangement then have one state point
    (the homogeneous layout does not depend on the light bead's radius).
    """
    data = scene.to_dict()
    coupled = any(s.coupled for s in scene.segments)
    if not coupled:
        data["layout"].pop("coupling_kind", None)
    used_kinds = {s.kind for s in scene.segments} | {scene.reference_kind}
    if coupled:
        used_kinds.add(scene.coupling_kind)
    data["kinds"] = {k: v for k, v in data["kinds"].items() if k in used_kinds}
    used_materials = {v["material"] for v in data["kinds"].values()}
    if scene.wall_material is not None:
        used_materials.add(scene.wall_material)
    data["materials"] = {k: v for k, v in data["materials"].items() if k in used_materials}
    return Scene.from_dict(data).to_dict()


def _resolve_run(scene: Scene, run: Mapping[str, Any]) -> dict:
    run = dict(run)
    tol = run.pop("tol", None)
    unknown = sorted(set(run) - set(RUN_KEYS))
    if unknown:
        raise SweepError(f"run setting {unknown[0]!r} is not valid. Please choose from: {', '.join(RUN_KEYS)}")
    if tol is not None:
        from .timestep import check_tolerance, dt_for_tolerance, on_frame_grid
        if "dt_tau" in run:
            raise SweepError("give run.dt_tau or run.tol, not both (run.tol chooses the timestep)")
        tol = check_tolerance(tol)
        defaults = RunSettings()
        tau_end = run.get("tau_end", defaults.tau_end)
        frame = run.get("frame_every_tau", defaults.frame_every_tau)
        run["dt_tau"] = on_frame_grid(dt_for_tolerance(scene, tol, tau_end), frame)
    out = settings_to_dict(RunSettings(**run))
    if tol is not None:
        out["tol"] = tol
    return out


def _resolve_engine(engine: Mapping[str, Any]) -> dict:
    name = engine.get("engine", "lammps")
    if name not in ENGINES:
        raise SweepError(f"engine {name!r} is not valid. Please choose one of: {', '.join(ENGINES)}")
    if name == "lammps":
        extra = [k for k in ("method", "rtol") if k in engine]
        if extra:
            raise SweepError(f"{', '.join(extra)} applies to engine = \"reference\" only")
        return {"name": "lammps"}
    method = engine.get("method", DEFAULT_METHOD)
    if method not in METHODS:
        raise SweepError(f"method {method!r} is not valid. Please choose one of: {', '.join(METHODS)}")
    out = {"name": "reference", "method": method}
    if method == "dop853":
        rtol = engine.get("rtol", DEFAULT_RTOL)
        if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 0 < rtol < 1:
            raise SweepError(f"rtol must lie in (0, 1), got {rtol!r}")
        out["rtol"] = float(rtol)
    elif "rtol" in engine:
        raise SweepError("rtol applies to method = \"dop853\" only")
    return out


# --------------------------------------------------------------------------- files of a sweep directory

def _write_json(path: Path, data: Any) -> None:
    """Write JSON under a temporary name in the same directory, flush it to disk, rename it into place."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{threading.get_ident()}")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2, allow_nan=False, default=str)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _read_json(path: Path) -> Any | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _append_event(out: Path, record: Mapping[str, Any]) -> None:
    # One short line per write with O_APPEND: lines of concurrent workers do not interleave.
    line = (json.dumps(record, allow_nan=False, default=str) + "\n").encode("utf-8")
    fd = os.open(out / EVENTS_FILE, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)


def point_state(point_dir: Path, h: str) -> str:
    """DONE if the point's result record exists (with its series), FAILED if it has an error record, else PENDING."""
    result = _read_json(point_dir / RESULT_FILE)
    if result is not None and result.get("hash") == h and (point_dir / "series.h5").exists():
        return DONE
    if (point_dir / ERROR_FILE).exists():
        return FAILED
    return PENDING


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# --------------------------------------------------------------------------- one point, in a worker

_worker_ready = False
_in_pool = False   # set in the default pool's workers, which leave at once when stopped


def prepare_worker() -> None:
    """Import the pipeline and load LAMMPS once in this process (any executor's worker calls it)."""
    global _worker_ready
    if _worker_ready:
        return
    from . import analysis, pipeline, series  # noqa: F401  (imported once, not per point)
    from .lammps_run import load_lammps
    load_lammps()
    _worker_ready = True


def _pool_initializer() -> None:
    """The default pool's worker set-up.

    Workers leave SIGINT to the sweep's process, which stops them; SIGTERM
    raises SystemExit so that a run being staged removes its temporary
    directory; a worker whose parent dies stops itself.
    """
    global _in_pool
    _in_pool = True
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    parent = os.getppid()

    def watch():
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os.kill(os.getpid(), signal.SIGTERM)
                return
    threading.Thread(target=watch, daemon=True, name="granlmp-parent-watch").start()
    prepare_worker()


def run_point(task: Mapping[str, Any]) -> dict:
    """Run one state point into ``task['dir']`` and record its result or error; return a short report.

    ``task`` holds 'hash', 'state' (canonical JSON), 'parameters', 'dir'
    (the point directory, absolute), 'out' (the sweep directory) and
    'keep_dump'. Errors of the point are recorded, never raised.
    """
    prepare_worker()
    from .analysis import summarize
    from .pipeline import run_lammps, run_reference

    h, point_dir, out = task["hash"], Path(task["dir"]), Path(task["out"])
    state = json.loads(task["state"])
    record = {"hash": h, "parameters": task["parameters"], "state_point": state}
    start = time.perf_counter()
    try:
        scene = Scene.from_dict(state["scene"])
        settings = RunSettings(**{k: v for k, v in state["run"].items() if k != "tol"})
        engine = state["engine"]
        if engine["name"] == "lammps":
            # A dump that is deleted afterwards is written in binary: nothing to format or parse.
            series = run_lammps(scene, point_dir, settings, force=True, progress=False,
                                binary_dump=not task.get("keep_dump", False))
            loop_s = float(series.attrs["loop_time_s"])
        else:
            series = run_reference(scene, point_dir, settings, method=engine["method"],
                                   rtol=engine.get("rtol", DEFAULT_RTOL), force=True)
            loop_s = float(series.attrs["solve_time_s"])
        summary = summarize(series)
        if not task.get("keep_dump", False):
            for name in (DUMP_FILE, BINARY_DUMP_FILE):   # series.h5 holds all of it
                (point_dir / name).unlink(missing_ok=True)
        shutil.rmtree(point_dir.with_name(point_dir.name + ".failed"), ignore_errors=True)
        _write_json(point_dir / POINT_FILE, record)
        result = {
            "hash": h, "parameters": task["parameters"], "engine": series.engine,
            "dt_tau": settings.dt_tau, "dt_s": float(series.dt_s),
            "tau_end": float(series.tau[-1]), "n_frames": int(series.n_frames),
            "run_time_s": time.perf_counter() - start, "loop_time_s": loop_s,
            "summary": {k: _json_safe(v) for k, v in summary.as_dict().items()},
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "host": os.uname().nodename, "pid": os.getpid(),
        }
        _write_json(point_dir / RESULT_FILE, result)   # last: the mark of a finished point
        _append_event(out, {"hash": h, "state": DONE, "time": time.time(), "run_time_s": result["run_time_s"]})
        return {"hash": h, "state": DONE, "run_time_s": result["run_time_s"]}
    except Exception as exc:  # any failure of one point is recorded and the sweep goes on
        error = {"hash": h, "parameters": task["parameters"], "type": type(exc).__name__,
                 "message": str(exc).splitlines()[0] if str(exc) else type(exc).__name__,
                 "user_error": isinstance(exc, GranlmpError),
                 "traceback": "" if isinstance(exc, GranlmpError) else traceback.format_exc(),
                 "run_time_s": time.perf_counter() - start,
                 "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "host": os.uname().nodename}
        failed_deck = point_dir.with_name(point_dir.name + ".failed")
        if failed_deck.exists():
            error["deck_dir"] = str(failed_deck)
        point_dir.mkdir(parents=True, exist_ok=True)
        (point_dir / RESULT_FILE).unlink(missing_ok=True)
        _write_json(point_dir / POINT_FILE, record)
        _write_json(point_dir / ERROR_FILE, error)
        _append_event(out, {"hash": h, "state": FAILED, "time": time.time(), "error": error["message"]})
        return {"hash": h, "state": FAILED, "error": error["message"], "type": error["type"]}
    except (KeyboardInterrupt, SystemExit):
        # Stopped by the sweep: the staged run has removed its temporary directory on the way
        # here; leave at once rather than take the next point.
        if _in_pool_worker():
            os._exit(143)
        raise


def _in_pool_worker() -> bool:
    return _in_pool


# --------------------------------------------------------------------------- running a sweep

@dataclass
class SweepReport:
    """What a call of :func:`run_sweep` did."""

    out: Path
    total: int
    skipped: int = 0
    done: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    not_run: list[str] = field(default_factory=list)
    interrupted: bool = False
    elapsed_s: float = 0.0

    def text(self) -> str:
        head = "interrupted" if self.interrupted else "finished"
        line = (f"sweep {head} in {self.elapsed_s:.1f} s: {len(self.done)} point(s) done now, "
                f"{self.skipped} already done, {len(self.failed)} failed")
        if self.not_run:
            line += f", {len(self.not_run)} not finished (run the same command again to do them)"
        lines = [line, f"  summary: {self.out / SUMMARY_CSV}, {self.out / SUMMARY_H5}"]
        if self.failed or self.interrupted:
            lines.append(f"  points by state: granlmp sweep --status {self.out}")
        return "\n".join(lines)


def run_sweep(sweep: Sweep | str | Path, out: str | Path, executor: cf.Executor | None = None,
              jobs: int | None = None, progress: bool = True,
              log: Callable[[str], None] | None = None) -> SweepReport:
    """Run every unfinished point of ``sweep`` into ``out``; return what happened.

    Parameters
    ----------
    sweep : Sweep or path of a sweep file
    out : path
        The sweep directory (created if missing); points go to ``out/points/<hash>/``.
    executor : concurrent.futures.Executor, optional
        Where points run (e.g. a Dask client's ``get_executor()``); it must
        see ``out`` at the same path. Default: a process pool of ``jobs``
        workers that each load LAMMPS once.
    jobs : int, optional
        Worker processes of the default pool (default ``os.cpu_count()``).
    progress : bool
        A progress bar on stderr (done / failed / remaining, ETA).

    A KeyboardInterrupt stops the sweep: points not started are not run,
    the default pool's running points are stopped (they stay unfinished),
    the summary of what finished is written, and the report says so.
    """
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    if jobs is None:
        jobs = os.cpu_count() or 1
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise SweepError(f"--jobs must be a whole number >= 1, got {jobs!r}")
    log = log or (lambda message: print(message, file=sys.stderr, flush=True))
    out = Path(out).absolute()
    points_dir = out / POINTS_DIR
    try:
        points_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"cannot create {points_dir}: {exc.strerror}") from None
    started = time.perf_counter()
    with _locked(out):
        _remove_leftovers(points_dir)
        _write_manifest(out, sweep)
        pending = [p for p in sweep.points if point_state(points_dir / p.hash, p.hash) != DONE]
        report = SweepReport(out=out, total=len(sweep.points), skipped=len(sweep.points) - len(pending))
        where = (f"{min(jobs, len(pending))} worker process(es)" if executor is None
                 else type(executor).__name__)
        log(f"sweep {sweep.name}: {len(sweep.points)} point(s), {report.skipped} already done, "
            + (f"{len(pending)} to run on {where} -> {out}" if pending else f"nothing to run -> {out}"))
        if pending:
            _run_pending(sweep, pending, out, executor, jobs, progress, report)
        write_summary(out, sweep)
    report.elapsed_s = time.perf_counter() - started
    return report


def _run_pending(sweep: Sweep, pending: list[Point], out: Path, executor: cf.Executor | None, jobs: int,
                 progress: bool, report: SweepReport) -> None:
    from tqdm import tqdm

    own = executor is None
    if own:
        import multiprocessing
        from .lammps_run import load_lammps
        # fork starts workers in milliseconds, but only a process that has not initialised MPI
        # (has not loaded LAMMPS) may be forked into processes that each run LAMMPS.
        methods = multiprocessing.get_all_start_methods()
        fresh = load_lammps.cache_info().currsize == 0
        context = multiprocessing.get_context("fork" if fresh and "fork" in methods
                                              else "forkserver" if "forkserver" in methods else None)
        executor = cf.ProcessPoolExecutor(max_workers=min(jobs, len(pending)), mp_context=context,
                                          initializer=_pool_initializer)
    futures: dict[cf.Future, Point] = {}
    bar = None
    try:
        for p in pending:
            task = {"hash": p.hash, "state": p.state_json, "parameters": dict(p.parameters),
                    "dir": str(out / POINTS_DIR / p.hash), "out": str(out), "keep_dump": sweep.keep_dump}
            futures[executor.submit(run_point, task)] = p
        bar = tqdm(total=len(pending), unit="point", desc=f"sweep {sweep.name}", disable=not progress,
                   dynamic_ncols=True, smoothing=0.1)
        bar.set_postfix_str(f"done 0, failed 0, remaining {len(pending)}")
        remaining = set(futures)
        for future in cf.as_completed(futures):
            remaining.discard(future)
            p = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the worker itself died (a crash in LAMMPS, or out of memory)
                result = _record_lost_worker(out, p, exc)
            (report.done if result["state"] == DONE else report.failed).append(p.hash)
            if result["state"] == FAILED and bar is not None:
                bar.write(f"point {p.hash} ({_params_text(p.parameters)}) failed: {result['error']}")
            bar.set_postfix_str(f"done {len(report.done)}, failed {len(report.failed)}, "
                                f"remaining {len(remaining)}", refresh=False)
            bar.update(1)
    except KeyboardInterrupt:
        report.interrupted = True
        for future in futures:
            future.cancel()
        if own:
            _stop_pool(executor)
        report.not_run = [p.hash for f, p in futures.items()
                          if p.hash not in report.done and p.hash not in report.failed]
    finally:
        if bar is not None:
            bar.close()
        if own and not report.interrupted:
            executor.shutdown(wait=True)


def _stop_pool(executor: cf.ProcessPoolExecutor) -> None:
    """Stop a process pool now: no new points, running ones terminated (they stay unfinished)."""
    # The executor has no public way to stop running calls; its processes are stopped directly.
    processes = list(getattr(executor, "_processes", {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    deadline = time.monotonic() + 10.0
    for proc in processes:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join(1.0)


def _record_lost_worker(out: Path, p: Point, exc: BaseException) -> dict:
    point_dir = out / POINTS_DIR / p.hash
    message = f"the worker running this point stopped: {type(exc).__name__}: {exc}".splitlines()[0]
    point_dir.mkdir(parents=True, exist_ok=True)
    _write_json(point_dir / ERROR_FILE, {"hash": p.hash, "parameters": dict(p.parameters),
                                         "type": type(exc).__name__, "message": message, "user_error": False})
    _append_event(out, {"hash": p.hash, "state": FAILED, "time": time.time(), "error": message})
    return {"hash": p.hash, "state": FAILED, "error": message}


class _locked:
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
        return self

    def __exit__(self, *exc):
        os.close(self.fd)  # closing releases the lock


def _remove_leftovers(points_dir: Path) -> None:
    """Remove the temporary directories and files of runs that were stopped while being written."""
    for entry in points_dir.iterdir():
        if entry.name.startswith(".") and (".tmp-" in entry.name or ".old-" in entry.name):
            shutil.rmtree(entry, ignore_errors=True) if entry.is_dir() else entry.unlink(missing_ok=True)
    for entry in points_dir.glob("*/.*.tmp-*"):
        entry.unlink(missing_ok=True)


def _write_manifest(out: Path, sweep: Sweep) -> None:
    manifest = _read_json(out / MANIFEST_FILE) or {}
    known = {p["hash"]: p for p in manifest.get("points", [])}
    for p in sweep.points:
        known[p.hash] = {"hash": p.hash, "parameters": dict(p.parameters)}
    names = list(manifest.get("parameters", []))
    names += [n for n in sweep.parameters if n not in names]
    # Points of earlier versions of the sweep file stay listed: their directories are still there.
    current = [p.hash for p in sweep.points]
    order = current + [h for h in known if h not in set(current)]
    _write_json(out / MANIFEST_FILE, {"name": sweep.name, "source": sweep.source, "parameters": names,
                                      "current": current, "points": [known[h] for h in order]})


def _params_text(parameters: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in parameters.items()) or "base"


# --------------------------------------------------------------------------- status and summary

def sweep_status(out: str | Path) -> dict[str, list[dict]]:
    """The points of the sweep directory by state: {'done': [...], 'failed': [...], 'pending': [...]}.

    Each entry holds 'hash', 'parameters' and, when done, 'result', when failed, 'error'.
    """
    out = Path(out)
    manifest = _read_json(out / MANIFEST_FILE)
    if manifest is None:
        raise SweepError(f"{out} is not a sweep directory (no {MANIFEST_FILE}); run granlmp sweep SWEEP.toml --out {out}")
    states: dict[str, list[dict]] = {DONE: [], FAILED: [], PENDING: []}
    for entry in manifest["points"]:
        point_dir = out / POINTS_DIR / entry["hash"]
        state = point_state(point_dir, entry["hash"])
        item = {"hash": entry["hash"], "parameters": entry["parameters"]}
        if state == DONE:
            item["result"] = _read_json(point_dir / RESULT_FILE)
        elif state == FAILED:
            item["error"] = _read_json(point_dir / ERROR_FILE) or {}
        states[state].append(item)
    return states


def status_text(out: str | Path) -> str:
    states = sweep_status(out)
    total = sum(len(v) for v in states.values())
    lines = [f"{out}: {total} point(s): " + ", ".join(f"{len(states[s])} {s}" for s in (DONE, FAILED, PENDING))]
    for state in (DONE, FAILED, PENDING):
        if not states[state]:
            continue
        lines.append(f"{state} ({len(states[state])}):")
        for item in states[state]:
            extra = ""
            if state == DONE and item["result"]:
                r = item["result"]
                force = r["summary"].get("peak_force_n")
                extra = (f"  [peak force {force:.4g} N, " if force is not None else "  [") + \
                        f"{r['run_time_s']:.2f} s]"
            elif state == FAILED:
                e = item["error"]
                extra = f"  [{e.get('type', 'error')}: {e.get('message', '')}]"
            lines.append(f"  {item['hash']}  {_params_text(item['parameters'])}{extra}")
    return "\n".join(lines)


def summary_rows(out: str | Path, sweep: Sweep | None = None) -> tuple[list[str], list[dict]]:
    """(parameter names, one row per point) of the sweep directory; metrics of unfinished points are None."""
    out = Path(out)
    manifest = _read_json(out / MANIFEST_FILE)
    if manifest is None:
        raise SweepError(f"{out} is not a sweep directory (no {MANIFEST_FILE})")
    names = list(manifest["parameters"])
    rows = []
    for entry in manifest["points"]:
        h = entry["hash"]
        point_dir = out / POINTS_DIR / h
        state = point_state(point_dir, h)
        row: dict[str, Any] = {"hash": h, "state": state}
        row.update({n: entry["parameters"].get(n) for n in names})
        row.update({m: None for m in METRICS})
        # the engine column holds the series' engine (e.g. reference-rk4), the parameter until it ran
        row.update({"engine": entry["parameters"].get("engine"), "error": None})
        if state == DONE:
            r = _read_json(point_dir / RESULT_FILE)
            for m in METRICS:
                row[m] = r["summary"].get(m, r.get(m))
            row["engine"] = r["engine"]
        elif state == FAILED:
            row["error"] = (_read_json(point_dir / ERROR_FILE) or {}).get("message")
        rows.append(row)
    return names, rows


def write_summary(out: str | Path, sweep: Sweep | None = None) -> tuple[Path, Path]:
    """Write ``summary.csv`` and ``summary.h5`` of every point of the sweep directory (atomically)."""
    import h5py
    import numpy as np

    out = Path(out)
    names, rows = summary_rows(out, sweep)
    fixed = list(METRICS) + ["engine", "error"]
    columns = ["hash", "state"] + [n for n in names if n not in fixed] + fixed
    csv_path, h5_path = out / SUMMARY_CSV, out / SUMMARY_H5
    tmp = csv_path.with_name(f".{csv_path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow(["" if row[c] is None else row[c] for c in columns])
    os.replace(tmp, csv_path)

    tmp = h5_path.with_name(f".{h5_path.name}.tmp-{os.getpid()}")
    with h5py.File(tmp, "w") as f:
        f.attrs["sweep"] = json.dumps({"parameters": names})
        f.attrs["n_points"] = len(rows)
        group = f.create_group("points")
        for c in columns:
            values = [row[c] for row in rows]
            numeric = c not in TEXT_COLUMNS and all(v is None or (isinstance(v, (int, float))
                                                                  and not isinstance(v, bool)) for v in values)
            if numeric:
                d = group.create_dataset(c, data=np.array([math.nan if v is None else float(v) for v in values],
                                                          dtype=float))
            else:
                d = group.create_dataset(c, data=["" if v is None else str(v) for v in values],
                                         dtype=h5py.string_dtype())
            d.attrs["units"] = METRICS[c][1] if c in METRICS else parameter_unit(c)
            d.attrs["description"] = METRICS[c][0] if c in METRICS else (
                f"sweep parameter {c}" if c in names else c)
    os.replace(tmp, h5_path)
    return csv_path, h5_path


# --------------------------------------------------------------------------- plots

_SUFFIX_UNITS = (("_m_s", "m/s"), ("_kg_m3", "kg/m^3"), ("_pa", "Pa"), ("_tau", "tau"), ("_m", "m"), ("_s", "s"))
_LABELS = {
    "excitation.v0_bar": (r"$\bar V_0$", "1"),
    "excitation.v0_m_s": (r"$V_0$", "m/s"),
    "layout.segments": ("segment layout", ""),
    "run.dt_tau": (r"$\Delta\tau$", "tau"),
    "run.tau_end": (r"$\tau_{end}$", "tau"),
    "run.tol": ("tolerance (V0)", "1"),
}


def parameter_unit(path: str) -> str:
    if path in _LABELS:
        return _LABELS[path][1]
    if path.endswith(RADIUS_RATIO):
        return "R1"
    for suffix, unit in _SUFFIX_UNITS:
        if path.endswith(suffix):
            return unit
    return "1" if not path.startswith("layout.segments") else ""


def parameter_label(path: str) -> str:
    """An axis label: what the parameter is and its unit."""
    if path in _LABELS:
        label, unit = _LABELS[path]
    elif path.startswith("kinds.") and path.endswith(RADIUS_RATIO):
        return f"{path.split('.')[1]} bead radius / $R_1$"
    elif path.startswith("kinds.") and path.endswith(".radius_m"):
        label, unit = f"{path.split('.')[1]} bead radius", "m"
    else:
        label, unit = path, parameter_unit(path)
    return label if unit in ("", "1") else f"{label} ({unit.replace('tau', 'τ')})"


def metric_label(metric: str) -> str:
    what, unit = METRICS[metric]
    return what if unit == "1" else f"{what} ({unit.replace('tau', 'τ')})"


def plot_sweep(out: str | Path, metric: str, x: str, y: str | None = None, path: str | Path | None = None,
               where: Mapping[str, str] | None = None) -> Path:
    """Draw ``metric`` of the finished points against parameter ``x``: lines, one per value of the other
    varied parameters (points without ``x`` as horizontal reference lines), or with ``y`` a heat map.

    ``where`` keeps only the points whose parameter (canonical path) shows the given value.
    Returns the figure's path (default ``out/plots/<metric>-vs-<x>[-<y>].png``).
    """
    from .plots import _pyplot, _save
    import numpy as np

    out = Path(out)
    if metric not in METRICS:
        raise SweepError(f"{metric!r} is not a metric. Please choose one of: {', '.join(METRICS)}")
    names, rows = summary_rows(out)
    x, y = _canonical(x), (_canonical(y) if y else None)
    for p in [x] + ([y] if y else []):
        if p not in names:
            raise SweepError(f"{p!r} is not a parameter of this sweep. Please choose one of: {', '.join(names)}")
    where = {_canonical(k): v for k, v in (where or {}).items()}
    for k in where:
        if k not in names:
            raise SweepError(f"--where {k!r} is not a parameter of this sweep. Please choose one of: {', '.join(names)}")
    rows = [r for r in rows if r["state"] == DONE and r[metric] is not None
            and all(_matches(r[k], v) for k, v in where.items())]
    if not rows:
        raise SweepError(f"no finished point has {metric}{' with ' + str(where) if where else ''}; "
                         f"see granlmp sweep --status {out}")
    others = [n for n in names if n not in (x, y) and len({_key(r[n]) for r in rows}) > 1]
    plt = _pyplot()
    title = f"{metric_label(metric)}" + (f", {_where_text(where)}" if where else "")
    if path is None:
        path = out / "plots" / f"{metric}-vs-{_file_part(x)}{'-' + _file_part(y) if y else ''}.png"
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    if y is None:
        fig, ax = plt.subplots(figsize=(7.0, 4.4), constrained_layout=True)
        xs_all = [r[x] for r in rows if r[x] is not None]
        numeric = all(isinstance(v, (int, float)) for v in xs_all)
        categories = list(dict.fromkeys(xs_all))
        groups: dict[tuple, list[dict]] = {}
        for r in rows:
            groups.setdefault(tuple(_key(r[n]) for n in others), []).append(r)
        for g_no, (key, members) in enumerate(groups.items()):
            label = ", ".join(f"{_short(n)} = {_fmt(members[0][n])}" for n in others) or None
            with_x = [r for r in members if r[x] is not None]
            color = f"C{g_no % 10}"
            if with_x:
                with_x.sort(key=lambda r: r[x] if numeric else categories.index(r[x]))
                xv = [r[x] if numeric else categories.index(r[x]) for r in with_x]
                ax.plot(xv, [r[metric] for r in with_x], "o-", color=color, label=label)
            for r in members:
                if r[x] is None:  # a point that does not have this parameter: a reference level
                    ax.axhline(r[metric], color=color, ls="--", lw=1.2, label=f"{label or 'baseline'} (no {_short(x)})")
        if not numeric:
            ax.set_xticks(range(len(categories)), [str(c) for c in categories], rotation=20, ha="right")
        ax.set_xlabel(parameter_label(x))
        ax.set_ylabel(metric_label(metric))
        ax.grid(alpha=0.3)
        if any(line.get_label() and not line.get_label().startswith("_") for line in ax.get_lines()):
            ax.legend(fontsize=8, loc="best")
        ax.set_title(title, fontsize=10)
    else:
        if others:
            raise SweepError(f"a heat map of {x} and {y} needs the other parameters fixed; "
                             f"{', '.join(others)} vary: add --where PARAM=VALUE")
        rows = [r for r in rows if r[x] is not None and r[y] is not None]
        xs = _axis_values([r[x] for r in rows])
        ys = _axis_values([r[y] for r in rows])
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            grid[ys.index(r[y]), xs.index(r[x])] = r[metric]
        fig, ax = plt.subplots(figsize=(7.0, 4.8), constrained_layout=True)
        im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis")
        for (i, j), v in np.ndenumerate(grid):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.4g}", ha="center", va="center", fontsize=8,
                        color="white" if v < np.nanmean(grid) else "black")
        ax.set_xticks(range(len(xs)), [_fmt(v) for v in xs], rotation=20 if not _all_numbers(xs) else 0)
        ax.set_yticks(range(len(ys)), [_fmt(v) for v in ys])
        ax.set_xlabel(parameter_label(x))
        ax.set_ylabel(parameter_label(y))
        fig.colorbar(im, ax=ax, label=metric_label(metric))
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def _matches(value: Any, wanted: str) -> bool:
    if value is None:
        return False
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        try:
            return math.isclose(float(value), float(wanted), rel_tol=1e-9)
        except ValueError:
            return False
    return str(value) == wanted


def _key(value: Any) -> Any:
    return canonical_json(value) if isinstance(value, (list, dict)) else value


def _axis_values(values: list) -> list:
    unique = list(dict.fromkeys(values))
    return sorted(unique) if _all_numbers(unique) else unique


def _all_numbers(values: list) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _fmt(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _short(path: str) -> str:
    if path.startswith("kinds.") and path.endswith(RADIUS_RATIO):
        return f"{path.split('.')[1]} radius / R1"
    return {"excitation.v0_bar": "V0_bar", "layout.segments": "layout"}.get(path, path)


def _where_text(where: Mapping[str, str]) -> str:
    return ", ".join(f"{_short(k)} = {v}" for k, v in where.items())


def _file_part(path: str) -> str:
    return _safe_name(path.replace(".", "_"))

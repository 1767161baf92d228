"""An optimizer over a scene's parameters: minimize (or maximize) a summary metric with optuna, on the sweep's
workers, resumable.

A study file (TOML) is a sweep file whose grid is a search space::

    name = "light-segment"
    base = "paper-heterogeneous"       # a preset, or a scene file (relative to this file)
    engine = "rk4"                     # an engine by name ("fastest" measures a sweep, not a search)
    metric = "peak_force_n"            # a column of the sweep summary (granlmp.studies.sweep.METRICS)
    direction = "minimize"             # or "maximize"
    trials = 40                        # trials in all (a second run with more goes on where the first stopped)
    batch = 4                          # trials asked for at once and run in parallel (default: the workers)
    seed = 0                           # the sampler's (TPE) seed
    [run]
    tau_end = 400
    dt_tau = 0.05
    [space]                            # parameter -> its range (the sweep's parameter paths)
    "kinds.light.radius_over_r1" = {low = 0.3, high = 0.8}          # a float (log = true: on a log scale)
    "layout.segments.0.count" = {low = 1, high = 11}                # an int (integers low and high; step)
    "excitation.v0_bar" = [1e-4, 1e-3]                             # one of a list
    [derived]                          # parameters computed from the others: + - * / // and numbers
    "layout.segments.2.count" = "12 - {layout.segments.0.count}"

Each trial is a sweep point (:mod:`granlmp.studies.sweep`): its state point's hash names its directory under
``DIR/points/``, it runs on the same workers (a process pool, kept from batch to batch, or a Dask cluster's
executor), and the summary table, written at the end, lists every trial in trial order. The optuna study
lives in ``DIR/optuna.journal`` (a journal file: no database); each trial records its point's hash. A
stopped optimization started again tells the study the trials whose points finished meanwhile and runs
those that did not; a trial whose parameters repeat an earlier point's reuses its result.
``DIR/optimize.json`` holds the best trial; ``DIR/plots/optimize-history.png`` the metric of every trial
and the best so far.
"""

from __future__ import annotations

import ast
import math
import operator
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from ..errors import SweepError
from ..io.atomic import write_json
from .sweep.spec import canonical, sweep_from_dict

STUDY_KEYS = ("name", "base", "engine", "method", "rtol", "keep_dump", "keep_series", "run", "metric",
              "direction", "trials", "batch", "seed", "space", "derived")
JOURNAL_FILE = "optuna.journal"
BEST_FILE = "optimize.json"
DIRECTIONS = ("minimize", "maximize")


@dataclass(frozen=True)
class Dimension:
    """One parameter of the search space: a float in [low, high] (log scale if ``log``), an int in [low, high]
    by ``step``, or one of ``choices``."""

    path: str
    kind: str                      # "float", "int" or "choice"
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    step: int = 1
    choices: tuple = ()

    def suggest(self, trial) -> Any:
        if self.kind == "float":
            return trial.suggest_float(self.path, self.low, self.high, log=self.log)
        if self.kind == "int":
            return trial.suggest_int(self.path, int(self.low), int(self.high), step=self.step, log=self.log)
        return trial.suggest_categorical(self.path, list(self.choices))


@dataclass(frozen=True)
class Study:
    """A validated study file."""

    name: str
    sweep_data: Mapping[str, Any]         # the sweep file's keys (base, engine, run, ...): each trial a point
    base_dir: Path
    metric: str
    direction: str
    trials: int
    batch: int | None
    seed: int
    space: tuple[Dimension, ...]
    derived: Mapping[str, str] = field(default_factory=dict)

    def parameters(self, suggested: Mapping[str, Any]) -> dict:
        """The trial's parameters: the suggested ones and the derived ones computed from them."""
        params = dict(suggested)
        for path, expression in self.derived.items():
            params[path] = evaluate(expression, params, where=f"derived {path!r}")
        return params


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (SweepError with one line naming the key and what is valid)."""
    from ..model.scene import read_toml_file

    path = Path(path)
    data = read_toml_file(path, "study file", SweepError)
    try:
        return study_from_dict(data, base_dir=path.parent, default_name=path.stem)
    except SweepError as exc:
        raise SweepError(f"{path}: {exc}") from None


def study_from_dict(data: Mapping[str, Any], base_dir: str | Path = ".", default_name: str = "study") -> Study:
    from .sweep.summary import METRICS

    unknown = sorted(set(data) - set(STUDY_KEYS))
    if unknown:
        raise SweepError(f"{', '.join(map(repr, unknown))} is not a valid key of a study file. "
                         f"Please choose from: {', '.join(STUDY_KEYS)}")
    if data.get("engine") == "fastest":
        raise SweepError('engine "fastest" measures the points of a sweep; a study asks for its points one '
                         'batch at a time: give an engine by name (rk4, verlet, lammps, dop853), and run.dt_tau '
                         "or run.tol")
    metric = data.get("metric", "peak_force_n")
    if metric not in METRICS:
        raise SweepError(f"metric {metric!r} is not valid. Please choose one of: {', '.join(METRICS)}")
    direction = data.get("direction", "minimize")
    if direction not in DIRECTIONS:
        raise SweepError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    trials, batch, seed = data.get("trials", 40), data.get("batch"), data.get("seed", 0)
    for key, value, least in (("trials", trials, 1), ("batch", batch, 1), ("seed", seed, 0)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < least):
            raise SweepError(f"{key} must be a whole number >= {least}, got {value!r}")
    space = data.get("space")
    if not isinstance(space, Mapping) or not space:
        raise SweepError("[space] must name at least one parameter and its range, e.g. "
                         '"kinds.light.radius_over_r1" = {low = 0.3, high = 0.8}')
    dims = tuple(_dimension(canonical(key), value) for key, value in space.items())
    derived = data.get("derived", {})
    if not isinstance(derived, Mapping) or not all(isinstance(v, str) for v in derived.values()):
        raise SweepError('[derived] maps parameters to expressions in quotes, e.g. '
                         '"layout.segments.2.count" = "12 - {layout.segments.0.count}"')
    derived = {canonical(k): v for k, v in derived.items()}
    sweep_data = {k: data[k] for k in ("base", "engine", "method", "rtol", "keep_dump", "keep_series", "run")
                  if k in data}
    sweep_data["name"] = data.get("name", default_name)
    study = Study(name=str(sweep_data["name"]), sweep_data=sweep_data, base_dir=Path(base_dir), metric=metric,
                  direction=direction, trials=trials, batch=batch, seed=seed, space=dims, derived=derived)
    # every parameter path and expression checked now, at the space's lower corner, not at the first trial
    corner = {d.path: (d.choices[0] if d.kind == "choice" else int(d.low) if d.kind == "int" else d.low)
              for d in dims}
    points_of(study, [study.parameters(corner)])
    return study


def _dimension(path: str, spec: Any) -> Dimension:
    where = f"[space] {path!r}"
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"{where}: an empty list of choices")
        return Dimension(path, "choice", choices=tuple(spec))
    if not isinstance(spec, Mapping) or not {"low", "high"} <= set(spec) or set(spec) - {"low", "high", "log", "step"}:
        raise SweepError(f"{where}: give {{low = ..., high = ...}} (and log = true, or step for integers), or a "
                         f"list of choices, got {spec!r}")
    low, high, log, step = spec["low"], spec["high"], spec.get("log", False), spec.get("step", 1)
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (low, high))
    if not numbers or not low < high:
        raise SweepError(f"{where}: low and high must be numbers with low < high, got {low!r}, {high!r}")
    if not isinstance(log, bool) or (log and low <= 0):
        raise SweepError(f"{where}: log must be true or false, and a log range needs low > 0")
    if isinstance(low, int) and isinstance(high, int):
        if isinstance(step, bool) or not isinstance(step, int) or step < 1:
            raise SweepError(f"{where}: step must be a whole number >= 1, got {step!r}")
        return Dimension(path, "int", low, high, log, step)
    if "step" in spec:
        raise SweepError(f"{where}: step applies to integer ranges (low and high whole numbers)")
    return Dimension(path, "float", float(low), float(high), log)


_OPERATORS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
              ast.FloorDiv: operator.floordiv, ast.USub: operator.neg, ast.UAdd: operator.pos}


def evaluate(expression: str, params: Mapping[str, Any], where: str = "expression") -> Any:
    """The value of ``expression``: numbers, + - * / //, parentheses and {parameter} references to ``params``."""
    names: dict[str, Any] = {}

    def name_of(match):
        path = canonical(match.group(1).strip())
        if path not in params:
            raise SweepError(f"{where}: {{{path}}} is not a parameter of the space (or derived before it). "
                             f"Please choose from: {', '.join(params)}")
        names[f"p{len(names)}"] = params[path]
        return f"p{len(names) - 1}"

    text = re.sub(r"\{([^}]*)\}", name_of, expression)

    def value(node):
        if isinstance(node, ast.Expression):
            return value(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return node.value
        if isinstance(node, ast.Name) and node.id in names:
            return names[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            return _OPERATORS[type(node.op)](value(node.left), value(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPERATORS:
            return _OPERATORS[type(node.op)](value(node.operand))
        raise SweepError(f"{where}: {expression!r} may hold numbers, + - * / //, parentheses and {{parameter}} "
                         "references only")

    try:
        return value(ast.parse(text, mode="eval"))
    except SyntaxError:
        raise SweepError(f"{where}: {expression!r} is not an expression") from None
    except ZeroDivisionError:
        raise SweepError(f"{where}: {expression!r} divides by zero") from None


def points_of(study: Study, parameter_sets: list[dict]):
    """The sweep of these trials' parameters (validated: a trial outside what a scene allows is refused)."""
    data = dict(study.sweep_data, points=[dict(p) for p in parameter_sets])
    return sweep_from_dict(data, base_dir=study.base_dir, default_name=study.name)


@dataclass
class OptimizeReport:
    out: Path
    trials: int
    ran: int
    best: dict | None
    elapsed_s: float
    interrupted: bool = False
    history: list = field(default_factory=list)   # (trial number, metric) of every finished trial, in order

    def text(self) -> str:
        head = "interrupted" if self.interrupted else "finished"
        lines = [f"optimization {head} in {self.elapsed_s:.1f} s: {self.trials} trial(s) in all, {self.ran} run now"]
        if self.best:
            params = ", ".join(f"{k} = {_short(v)}" for k, v in self.best["parameters"].items())
            lines.append(f"  best: {self.best['metric']} = {self.best['value']:.6g} (trial {self.best['trial']}): "
                         f"{params}")
        lines.append(f"  {self.out / BEST_FILE}, {self.out / 'plots' / 'optimize-history.png'}, "
                     f"every trial: {self.out / 'summary.csv'}")
        return "\n".join(lines)


def _short(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def optuna_module():
    try:
        import optuna
    except ImportError:
        raise SweepError('granlmp optimize needs optuna: pip install ".[optimize]" (or pip install optuna)') from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def run_optimize(study: Study | str | Path, out: str | Path, executor=None, jobs: int | None = None,
                 trials: int | None = None, progress: bool = True,
                 log: Callable[[str], None] | None = None) -> OptimizeReport:
    """Run ``study`` into ``out`` until it has ``trials`` (default: the study file's) finished trials; see the
    module docstring. ``executor`` and ``jobs`` as :func:`granlmp.studies.sweep.run_sweep`'s."""
    # Over 80 lines: one ask-run-tell loop whose state (the optuna study, the point store, the pool, the bar and
    # the stop handling) every part reads and changes; split into a class holding that state when it next changes.
    import os

    from tqdm import tqdm

    from ..machine import bar_disabled

    from .sweep import run_sweep
    from .sweep.runner import Workers
    from .sweep.store import DONE, POINTS_DIR, RESULT_FILE, locked, point_state, read_json, write_manifest
    from .sweep.summary import write_summary

    optuna = optuna_module()
    if not isinstance(study, Study):
        study = load_study(study)
    log = log or (lambda message: print(message, file=sys.stderr, flush=True))
    out = Path(out).absolute()
    out.mkdir(parents=True, exist_ok=True)
    target = study.trials if trials is None else trials
    batch = study.batch or jobs or os.cpu_count() or 1
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / JOURNAL_FILE)))
    ost = optuna.create_study(study_name=study.name, storage=storage, direction=study.direction,
                              load_if_exists=True)
    # constant_liar: trials asked for together, before any is told, are not the same point. The seed moves on
    # with the trials already in the journal: a run that goes on would otherwise draw the first run's numbers
    # again (and repeat its points).
    ost.sampler = optuna.samplers.TPESampler(seed=study.seed + len(ost.get_trials(deepcopy=False)),
                                             n_startup_trials=min(10, max(target // 4, 2)), constant_liar=True)
    started = time.perf_counter()
    ran = 0
    interrupted = False
    finished = optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL

    def settle(trial_numbers_hashes) -> None:
        """Tell the study each trial's result: its point's metric, or a failure."""
        for number, h in trial_numbers_hashes:
            point_dir = out / POINTS_DIR / h
            result = read_json(point_dir / RESULT_FILE)
            value = None
            if point_state(point_dir, h, result) == DONE:
                value = result["summary"].get(study.metric, result.get(study.metric))
            if value is None or (isinstance(value, float) and not math.isfinite(value)):
                ost.tell(number, state=optuna.trial.TrialState.FAIL)
            else:
                ost.tell(number, float(value))

    all_points: dict[str, Any] = {}
    # trials asked for by a run that was stopped: their points may have finished since
    pending = [(t.number, t.user_attrs["hash"], t.user_attrs["parameters"]) for t in ost.get_trials(deepcopy=False)
               if t.state == optuna.trial.TrialState.RUNNING and "hash" in t.user_attrs]
    for t in ost.get_trials(deepcopy=False):
        if "parameters" in t.user_attrs:
            for p in points_of(study, [t.user_attrs["parameters"]]).points:
                all_points[p.hash] = p
    # one pool for every batch (unless an executor is given): its workers load LAMMPS and the kernels once
    workers = Workers(jobs or os.cpu_count() or 1) if executor is None else None
    # one bar for the whole optimization (the batches' sweeps run without theirs)
    bar = tqdm(total=target, initial=min(target, sum(t.state in finished for t in ost.get_trials(deepcopy=False))),
               unit="trial", desc=f"optimize {study.name}", disable=bar_disabled(progress), dynamic_ncols=True)
    if progress:
        log = bar.write
    try:
        while True:
            done = sum(t.state in finished for t in ost.get_trials(deepcopy=False))
            if not pending and done >= target:
                break
            asked = list(pending)
            pending = []
            while len(asked) < batch and done + len(asked) < target:
                trial = ost.ask()
                params = study.parameters({d.path: d.suggest(trial) for d in study.space})
                try:
                    (point,) = points_of(study, [params]).points
                except SweepError as exc:   # a combination no scene allows: a failed trial, and on
                    log(f"trial {trial.number}: {exc}")
                    ost.tell(trial, state=optuna.trial.TrialState.FAIL)
                    done += 1
                    bar.update(1)
                    continue
                trial.set_user_attr("hash", point.hash)
                trial.set_user_attr("parameters", params)
                all_points[point.hash] = point
                asked.append((trial.number, point.hash, params))
            if not asked:
                continue
            # the batch's points only: the points of earlier batches are settled, and the summary of them all is
            # written once at the end (checking and summing up every point at each batch would grow as N^2)
            sweep = _sweep_of(study, [all_points[h] for h in dict.fromkeys(h for _, h, _ in asked)])
            report = run_sweep(sweep, out, executor=executor, jobs=jobs, progress=False, log=lambda m: None,
                               workers=workers, summarize=False)
            ran += len(report.done) + len(report.failed)
            if report.interrupted:
                interrupted = True
                break
            settle([(number, h) for number, h, _ in asked])
            bar.update(len(asked))
            best = _best(ost, study)
            if best and progress:
                bar.set_postfix_str(f"best {study.metric} {best['value']:.6g} (trial {best['trial']})")
            elif best:
                log(f"{len(ost.get_trials(deepcopy=False))} trial(s): best {study.metric} {best['value']:.6g} "
                    f"(trial {best['trial']})")
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        if workers is not None:
            workers.discard(stop=interrupted)
    if all_points:   # the trials' points in trial order, and their summary
        with locked(out):
            write_manifest(out, _sweep_of(study, list(all_points.values())))
            write_summary(out)
    best = _best(ost, study)
    if best:
        write_json(out / BEST_FILE, best)
    history = [(t.number, t.value) for t in ost.get_trials(deepcopy=False) if t.value is not None]
    _plot_history(history, study, out)
    n = sum(t.state in finished for t in ost.get_trials(deepcopy=False))
    return OptimizeReport(out, n, ran, best, time.perf_counter() - started, interrupted, history)


def _sweep_of(study: Study, points: list):
    from .sweep.spec import Sweep

    keep_series = bool(study.sweep_data.get("keep_series", True))
    return Sweep(name=study.name, parameters=tuple(dict.fromkeys(k for p in points for k in p.parameters)),
                 points=tuple(points), keep_dump=bool(study.sweep_data.get("keep_dump", False)),
                 keep_series=keep_series)


def _best(ost, study: Study) -> dict | None:
    try:
        t = ost.best_trial
    except ValueError:   # no trial finished yet
        return None
    return {"trial": t.number, "metric": study.metric, "direction": study.direction, "value": t.value,
            "parameters": t.user_attrs.get("parameters", t.params), "hash": t.user_attrs.get("hash"),
            "trials": len(ost.get_trials(deepcopy=False))}


def _plot_history(history: list, study: Study, out: Path) -> Path | None:
    """The metric of each finished trial (``history``: (trial number, metric)) and the best so far, against the
    trial's number."""
    from itertools import accumulate

    from ..plots.common import pyplot, save
    from .sweep.summary import metric_label

    if not history:
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.2), constrained_layout=True)
    numbers = [number for number, _ in history]
    values = [value for _, value in history]
    best = list(accumulate(values, min if study.direction == "minimize" else max))
    ax.plot(numbers, values, "o", color="C0", ms=4, label="trial")
    ax.step(numbers, best, where="post", color="C3", label=f"best so far ({study.direction})")
    ax.set_xlabel("trial")
    ax.set_ylabel(metric_label(study.metric))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{study.name}: {len(history)} trials", fontsize=10)
    return save(fig, out / "plots" / "optimize-history.png")

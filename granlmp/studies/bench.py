"""Work-precision benchmark: what each integrator's accuracy costs on a scene.

For one scene and duration, sweeps

- the LAMMPS timestep (velocity Verlet),
- the step of the reference solver's classic RK4 (compiled),
- the relative tolerance of the reference solver's DOP853,

and measures for each point the wall time (median of repeats, with min and
max) and the error against a tight reference solution (compiled RK4 at a
step far below any swept one) on the common frame grid, with SPEC's metric:
max |dv| / V0 over heavy beads and over all beads, and the relative error of
the peak transmitted force.

Timings: every point has two, the engine's own compute time (LAMMPS's loop
time, the time-stepping itself with its dump output, as ``granlmp run``
reports it; the reference's solve to frames) and the whole engine run
(deck, library start-up, dump reading, or the series built from the frames).

A point that fails (LAMMPS loses atoms, the reference solver leaves the
contact network of t = 0, non-finite or V0-sized errors) is recorded with
its reason; the sweep goes on.

The LAMMPS points also measure velocity Verlet's error constant
C = error / (dt / t_c)^2 (t_c: the scene's shortest contact time, see
:mod:`granlmp.physics.timestep`) as a curve in tau_end / t_c, of the kind
``VERLET_ERROR_CONSTANT`` of :mod:`granlmp.physics.timestep` is made of.

Outputs (:func:`write_outputs`): bench.csv (one row per point), bench.json
(everything, with the machine and the truth's own error), bench.png (log-log
error against seconds, one line per method).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import GranlmpError, SettingsError

if TYPE_CHECKING:   # the rest loads with the first measurement: the command line's help reads this module's grids
    from typing import Callable

    import numpy as np

#: Timesteps (tau): divisors or multiples of the 0.5 tau frame interval, so that every run's frames
#: are frames of the truth. The largest ones find where the integration becomes unstable.
LAMMPS_DT_TAU = (0.0004, 0.001, 0.002, 0.004, 0.005, 0.01, 0.02, 0.025, 0.05, 0.1, 0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
RK4_DT_TAU = (0.005, 0.01, 0.02, 0.025, 0.05, 0.1, 0.125, 0.25, 0.5, 1.0, 2.0, 4.0)
DOP853_RTOLS = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12)
#: The truth is RK4 at this fraction of the scene's shortest contact time (0.000625 tau for the
#: paper's scenes, error about 1e-9 V0 to tau = 400: RK4's order here is about 2.5, and dt =
#: 0.00125 tau is already within 1e-8 of dt = 0.0025 tau).
TRUTH_STEPS_PER_CONTACT = 11_600
#: A heavy-bead error this large (in V0), or an energy drift max |E / E0 - 1| this large, means the
#: integration is unstable, not inaccurate. (The all-bead error reaches V0 at stable timesteps: a
#: coupling bead that rattles between its neighbours loses its phase long before the heavy beads do.)
UNSTABLE_ERROR = 1.0
UNSTABLE_ENERGY_DRIFT = 1e-2
#: LAMMPS points with dt / t_c up to this are in the dt^2 regime and give the error constant.
CONSTANT_MAX_DT_OVER_TC = 0.003


@dataclass(frozen=True)
class BenchConfig:
    """What to sweep. Times in tau; an empty sequence skips that method."""

    tau_end: float = 400.0
    frame_every_tau: float = 0.5
    lammps_dt_tau: tuple[float, ...] = LAMMPS_DT_TAU
    rk4_dt_tau: tuple[float, ...] = RK4_DT_TAU
    dop853_rtol: tuple[float, ...] = DOP853_RTOLS
    repeats: int = 3
    truth_dt_tau: float | None = None   # default: shortest contact time / TRUTH_STEPS_PER_CONTACT

    def __post_init__(self):
        if isinstance(self.repeats, bool) or not isinstance(self.repeats, int) or self.repeats < 1:
            raise SettingsError(f"repeats must be a whole number >= 1, got {self.repeats!r}")
        for name in ("lammps_dt_tau", "rk4_dt_tau", "dop853_rtol"):
            values = tuple(float(v) for v in getattr(self, name))
            if any(not (math.isfinite(v) and v > 0) for v in values):
                raise SettingsError(f"{name} must hold finite numbers > 0, got {values!r}")
            object.__setattr__(self, name, values)
        if any(r >= 1 for r in self.dop853_rtol):
            raise SettingsError(f"DOP853 tolerances must lie in (0, 1), got {self.dop853_rtol!r}")
        from ..model.settings import RunSettings   # here: the command line's help reads this module

        RunSettings(dt_tau=min(self.lammps_dt_tau + self.rk4_dt_tau, default=0.01), tau_end=self.tau_end,
                    frame_every_tau=self.frame_every_tau)


@dataclass
class BenchPoint:
    """One point of the sweep. Errors in V0 (velocities) or relative (force); times in s."""

    method: str                 # the engine: lammps, rk4, dop853
    parameter: str              # dt_tau or rtol
    value: float
    status: str = "ok"          # ok or failed
    reason: str = ""
    time_median_s: float = math.nan
    time_min_s: float = math.nan
    time_max_s: float = math.nan
    whole_median_s: float = math.nan   # the whole engine run: deck or solve, and the series
    whole_min_s: float = math.nan
    whole_max_s: float = math.nan
    max_dv_heavy: float = math.nan
    max_dv_all: float = math.nan
    peak_force_rel_error: float = math.nan
    energy_drift: float = math.nan
    error_constant: float = math.nan   # LAMMPS: max_dv_heavy / (dt / t_c)^2
    repeats: int = 0

    @property
    def label(self) -> str:
        return f"{self.method} {self.parameter} {self.value:g}"


@dataclass
class BenchResult:
    scene_name: str
    scene_toml: str
    config: BenchConfig
    contact_time_tau: float
    scene_class: str
    truth: dict
    points: list[BenchPoint]
    verlet_constant_curve: list[tuple[float, float]] = field(default_factory=list)
    machine: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"scene": self.scene_name, "config": asdict(self.config), "contact_time_tau": self.contact_time_tau,
                "scene_class": self.scene_class, "truth": self.truth, "machine": self.machine,
                "points": [asdict(p) for p in self.points],
                "verlet_error_constant": {"scene_class": self.scene_class, "t_c_tau": self.contact_time_tau,
                                          "curve_tau_end_over_tref_and_C": self.verlet_constant_curve},
                "scene_toml": self.scene_toml}


def _timed(fn: Callable[[], object], repeats: int):
    """(median, min, max) of the wall times of ``repeats`` calls, and the last call's result."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return (_median(times), min(times), max(times)), result


def _errors(point: BenchPoint, series, truth, heavy: np.ndarray) -> None:
    """Fill ``point``'s errors from ``series`` against ``truth``; mark it failed if they are unusable."""
    from ..analysis import compare

    try:
        c = compare(series, truth)
    except GranlmpError as exc:  # e.g. a step longer than the run leaves frames the truth does not have
        point.status, point.reason = "failed", str(exc).splitlines()[0]
        return
    point.max_dv_heavy, point.max_dv_all = c.max_dv_heavy, c.max_dv_all
    point.peak_force_rel_error, point.energy_drift = c.peak_force_rel_error, c.energy_drift_a
    if not (math.isfinite(c.max_dv_all) and math.isfinite(c.max_dv_heavy)):
        point.status, point.reason = "failed", "non-finite velocities"
    elif c.max_dv_heavy >= UNSTABLE_ERROR:
        point.status, point.reason = "failed", f"unstable: max |dv| / V0 = {c.max_dv_heavy:.3g} on heavy beads"
    elif not c.energy_drift_a < UNSTABLE_ENERGY_DRIFT:
        point.status, point.reason = "failed", f"unstable: energy drift {c.energy_drift_a:.2g}"


def running_heavy_error(series, truth, heavy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """tau of the common frames and the running maximum over them of |dv| / V0 on heavy beads."""
    import numpy as np

    from ..analysis import common_frames

    ia, ib = common_frames(series, truth)
    dv = np.hypot(series.vx[ia] - truth.vx[ib], series.vy[ia] - truth.vy[ib])[:, heavy] / series.v0_m_s
    return series.tau[ia], np.maximum.accumulate(dv.max(axis=1))


def error_constant_curve(series, truth, heavy: np.ndarray, dt_tau: float, tc_tau: float, tref_tau: float,
                         n_points: int = 40) -> list[tuple[float, float]]:
    """Velocity Verlet's C(T) = heavy-bead error to tau_end / (dt / t_c)^2 at T = tau_end / t_ref.

    t_c, t_ref: see :mod:`granlmp.physics.timestep`. Sampled at ``n_points`` values of T spaced evenly in
    log T from one t_ref to the end of the run; returns [(T, C), ...].
    """
    import numpy as np

    tau, err = running_heavy_error(series, truth, heavy)
    t_over = tau / tref_tau
    ts = np.unique(np.geomspace(1.0, t_over[-1], n_points)) if t_over[-1] > 1.0 else t_over[-1:]
    idx = np.clip(np.searchsorted(t_over, ts), 0, len(tau) - 1)
    scale = (dt_tau / tc_tau) ** 2
    return [(float(t_over[k]), float(err[k] / scale)) for k in idx if err[k] > 0]


def run_bench(scene, config: BenchConfig | None = None,
              log: Callable[[str], None] | None = None) -> BenchResult:
    """Sweep the engines of ``config`` on ``scene`` (a Scene or a PreparedScene); return every point
    (failed ones included). Every run goes through the engine registry (:mod:`granlmp.engines`)."""
    from .. import engines
    from ..machine import machine_info
    from ..model.settings import RunSettings
    from ..physics.prepared import as_prepared
    from ..physics.timestep import heavy_contact_time_tau, on_frame_grid, reference_contact_time_tau, scene_class

    config = config or BenchConfig()
    log = log or (lambda message: None)
    p = as_prepared(scene)
    tc = heavy_contact_time_tau(p)
    heavy = p.is_reference_kind

    def settings(dt):
        return RunSettings(dt_tau=dt, tau_end=config.tau_end, frame_every_tau=config.frame_every_tau)

    rk4 = engines.get("rk4")
    # An even number of truth steps per frame, so that twice the step (its own error check) keeps the grid.
    truth_dt = config.truth_dt_tau or on_frame_grid(tc / TRUTH_STEPS_PER_CONTACT, config.frame_every_tau / 2)
    rk4.run(p, None, RunSettings(dt_tau=0.01, tau_end=1.0), progress=False)  # compile the RK4 loop outside the timings
    log(f"truth: RK4 dt = {truth_dt:.6g} tau to tau = {config.tau_end:g}")
    truth = rk4.run(p, None, settings(truth_dt), progress=False)
    # The truth's own error: the same solve at twice its step (RK4's error falls 5-6 times per halving).
    coarse = rk4.run(p, None, settings(2 * truth_dt), progress=False)
    truth_info = {"method": "rk4", "dt_tau": truth_dt, "solve_time_s": truth.attrs["solve_time_s"],
                  "max_dv_heavy_of_twice_its_step": running_heavy_error(coarse, truth, heavy)[1][-1]}

    points: list[BenchPoint] = []
    curves: list[list[tuple[float, float]]] = []
    for name, parameter, values in (("lammps", "dt_tau", config.lammps_dt_tau), ("rk4", "dt_tau", config.rk4_dt_tau),
                                    ("dop853", "rtol", config.dop853_rtol)):
        engine = engines.get(name)
        for value in values:
            point = BenchPoint(name, parameter, value)
            points.append(point)
            # DOP853 chooses its own steps; its dt only sets the frame grid, which must be the truth's.
            run_settings = settings(value if engine.fixed_step else on_frame_grid(0.01, config.frame_every_tau))
            options = {parameter: value} if parameter in engine.options else {}
            computed: list[float] = []

            def once():
                series = engine.run(p, None, run_settings, progress=False, **options)
                computed.append(float(series.attrs[engine.time_attr]))
                return series
            try:
                with warnings.catch_warnings():
                    # an inaccurate run's drift is a result here, recorded in its point, as in granlmp stress
                    warnings.simplefilter("ignore", RuntimeWarning)
                    whole, series = _timed(once, config.repeats)
            except GranlmpError as exc:
                point.status, point.reason = "failed", str(exc).splitlines()[0]
                log(f"  {point.label}: failed ({point.reason})")
                continue
            point.repeats = config.repeats
            point.whole_median_s, point.whole_min_s, point.whole_max_s = whole
            point.time_median_s, point.time_min_s, point.time_max_s = (_median(computed), min(computed),
                                                                       max(computed))
            _errors(point, series, truth, heavy)
            if name == "lammps" and point.status == "ok":
                point.error_constant = point.max_dv_heavy / (value / tc) ** 2
                if value / tc <= CONSTANT_MAX_DT_OVER_TC:
                    curves.append(error_constant_curve(series, truth, heavy, value, tc, reference_contact_time_tau(p)))
            log(f"  {point.label}: {point.status} {engine.time_attr.replace('_time_s', '')} {point.time_median_s:.3g} s, "
                f"whole {point.whole_median_s:.3g} s, heavy error {point.max_dv_heavy:.3g}")

    return BenchResult(p.scene.name, p.scene.to_toml(), config, tc, scene_class(p), truth_info, points,
                       _envelope(curves), machine_info())


def _median(values):
    import statistics   # (imported where used: it pulls in decimal and fractions, 5 ms of every CLI start)

    return statistics.median(values)


def _envelope(curves: list[list[tuple[float, float]]]) -> list[tuple[float, float]]:
    """The largest C at each T over curves sampled at the same T values (the first curve's)."""
    if not curves:
        return []
    out = []
    for k, (t, c) in enumerate(curves[0]):
        out.append((t, max([c] + [cv[k][1] for cv in curves[1:] if k < len(cv)])))
    return out


CSV_COLUMNS = ("method", "parameter", "value", "status", "time_median_s", "time_min_s", "time_max_s",
               "whole_median_s", "whole_min_s", "whole_max_s", "max_dv_heavy", "max_dv_all",
               "peak_force_rel_error", "energy_drift", "error_constant", "repeats", "reason")


def write_outputs(result: BenchResult, out: str | Path, stem: str = "bench") -> list[Path]:
    """Write ``stem``.csv, ``stem``.json and ``stem``.png into ``out`` (each atomically); return their paths."""
    import csv
    import json

    from ..io.atomic import atomic_path
    from ..plots.studies import work_precision

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.csv", out / f"{stem}.json", out / f"{stem}.png"]
    with atomic_path(paths[0]) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for p in result.points:
            row = asdict(p)
            writer.writerow([_csv_value(row[c]) for c in CSV_COLUMNS])
    with atomic_path(paths[1]) as tmp:
        tmp.write_text(json.dumps(result.as_dict(), indent=1, default=_json_default, allow_nan=True) + "\n",
                       encoding="utf-8")
    work_precision(result, paths[2])
    return paths


def _csv_value(v):
    return f"{v:.6g}" if isinstance(v, float) else v


def _json_default(v):
    import numpy as np

    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(f"not JSON serializable: {v!r}")


def summary_lines(result: BenchResult) -> list[str]:
    """One line per point, for the terminal."""
    lines = [f"{result.scene_name}: tau_end {result.config.tau_end:g}, shortest contact time "
             f"{result.contact_time_tau:.4g} tau ({result.scene_class}); truth RK4 dt {result.truth['dt_tau']:.4g} "
             f"tau (its error at twice the step {result.truth['max_dv_heavy_of_twice_its_step']:.2e})"]
    for p in result.points:
        if p.status != "ok":
            lines.append(f"  {p.label:28s} failed: {p.reason}")
            continue
        extra = f", whole {p.whole_median_s:.3g} s, C = {p.error_constant:.3g}" if p.method == "lammps" else ""
        lines.append(f"  {p.label:28s} {p.time_median_s:8.3g} s ({p.time_min_s:.3g}-{p.time_max_s:.3g}){extra}; "
                     f"heavy {p.max_dv_heavy:.2e}, all {p.max_dv_all:.2e}, peak force {p.peak_force_rel_error:+.1e}")
    return lines

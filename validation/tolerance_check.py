"""Does `granlmp run --tol` pick a timestep that meets the tolerance, and not a needlessly small one?

    python validation/tolerance_check.py            # the tables; about 10 minutes on 2 cores
    python validation/tolerance_check.py --measure  # the C and floor curves of the error model (5 minutes)
    python validation/tolerance_check.py --tau-end 20 --scenes chain-1d --repeats 1 --out /tmp/t  # smoke test

For each scene (the three presets and scenes of other mass ratios, light
materials and impact velocities) and tolerance, to tau = 400 with frames every 0.5 tau:
the dt that ``granlmp.physics.timestep.dt_for_tolerance`` chooses (put on the frame
grid, as ``granlmp run --tol`` does), its measured heavy-bead error against
a tight RK4 solution (one per scene), and the largest dt that meets the
tolerance, found on the timesteps 0.5 / N tau (N whole) by bracketing the
chosen dt within a factor 2 and bisecting that bracket's log width.
Then run time and error of paper-homogeneous at the default dt and at
--tol 1e-3 and 1e-6. Writes validation/work_precision/tolerance.md.

A tolerance that ``dt_for_tolerance`` refuses (below 1.5 times the rounding
floor of the scene and run) is reported as refused, and the refusal checked:
no dt tried around the model's dt (half, same, twice, and the bisection
towards smaller dt) may meet tol / 1.5, the margin `--tol` promises.

``--measure-horizons`` measures each scene class's predictability horizon at the default tolerance
(granlmp/studies/accuracy/horizon.py: two reference solutions started tol / 1e3 apart, until they part by
tol) on the same scenes, in units of t_ref, and writes the smallest of each class into the calibration file
(``horizon_t_ref``), where the error model reads its C: a pointwise bound applies up to the horizon only.

``--measure`` runs LAMMPS at dt 0.0002 to 0.004 tau on the presets to tau = 800 (and the
homogeneous scene at V0_bar 1e-3 and 1e-5 over the same number of contact times, or half
of it) against a tight RK4 solution, keeps the running heavy-bead errors in
``--measure-dir`` (reused when present), and writes the curves VERLET_ERROR_CONSTANT and
ROUNDING_FLOOR of granlmp/physics/timestep.py into its calibration file,
granlmp/physics/data/verlet_error.json (``--calibration-file``; see :func:`measure`).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from granlmp import RunSettings, prepare, preset, run_lammps
from granlmp.analysis import compare
from granlmp.engines.reference.engine import series_from_frames
from granlmp.engines.reference.integrators import solve
from granlmp.errors import SettingsError
from granlmp.io.atomic import write_json
from granlmp.machine import machine_info
from granlmp.model import (STEEL, BeadKind, ChannelLayout, Excitation, Material, Scene, Segment, coupling_radius,
                           two_chain)
from granlmp.physics import PreparedScene
from granlmp.physics.timestep import (CALIBRATION_FILE, SAFETY_FACTOR, dt_for_tolerance, heavy_contact_time_tau,
                                      on_frame_grid, predicted_error, reference_contact_time_tau, rounding_floor,
                                      scene_class)
from granlmp.studies.bench import TRUTH_STEPS_PER_CONTACT, running_heavy_error

HERE = Path(__file__).parent / "work_precision"
TAU_END = 400.0
FRAME = 0.5
TOLERANCES = (1e-3, 1e-6)
#: Skip runs of more steps than this (about a minute each on the 2D scenes); --max-steps changes it.
MAX_STEPS = 6_000_000
#: Bisections of the bracket's log width: 3 turn a factor 2 into 2^(1/8) = 1.09.
BISECTION_STEPS = 3
ALUMINIUM = Material("aluminium", youngs_modulus_pa=70e9, poisson_ratio=0.33, density_kg_m3=2700.0)
HET_SEGMENTS = (Segment("heavy", 7, True), Segment("light", 6), Segment("heavy", 5), Segment("heavy", 5, True))


def heterogeneous_with(light: BeadKind, materials=(STEEL,), name="het") -> Scene:
    r1 = 0.0125
    return Scene(name=name, materials=tuple(materials),
                 kinds=(BeadKind("heavy", r1, "steel"), light, BeadKind("coupling", coupling_radius(r1), "steel")),
                 layout=ChannelLayout(HET_SEGMENTS, chains=2, reference_kind="heavy", coupling_kind="coupling"),
                 excitation=Excitation(v0_bar=1e-4))


@functools.cache
def scenes() -> tuple[tuple[str, PreparedScene], ...]:
    """The scenes of the tolerance table, each prepared once (every run, solve and timestep rule takes it)."""
    return tuple((label, prepare(scene)) for label, scene in (
        ("paper-homogeneous", preset("paper-homogeneous")),
        ("paper-heterogeneous", preset("paper-heterogeneous")),
        ("chain-1d", preset("chain-1d")),
        ("heterogeneous, light beads R1/4 (mass 1/64)",
         heterogeneous_with(BeadKind("light", 0.0125 / 4, "steel"), name="het-light-quarter")),
        ("heterogeneous, light beads R1/2 of aluminium",
         heterogeneous_with(BeadKind("light", 0.0125 / 2, "aluminium"), (STEEL, ALUMINIUM), name="het-aluminium")),
        ("paper-homogeneous, V0_bar = 1e-3",
         two_chain([("heavy", 20, True)], v0_bar=1e-3, name="homogeneous-v0-1e-3")),
        ("paper-homogeneous, V0_bar = 1e-5",
         two_chain([("heavy", 20, True)], v0_bar=1e-5, name="homogeneous-v0-1e-5")),
    ))


_TRUTHS: dict[tuple[str, float], object] = {}


def truth_of(scene: PreparedScene):
    """The tight RK4 solution of ``scene`` to TAU_END, solved once per scene and duration."""
    key = (scene.scene.to_toml(), TAU_END)
    if key not in _TRUTHS:
        _TRUTHS[key] = _solve_truth(scene)
    return _TRUTHS[key]


def _solve_truth(scene: PreparedScene):
    tc = heavy_contact_time_tau(scene)
    s = RunSettings(dt_tau=on_frame_grid(tc / TRUTH_STEPS_PER_CONTACT, FRAME), tau_end=TAU_END, frame_every_tau=FRAME)
    return series_from_frames(scene, s, *solve(scene, s, "rk4"), "rk4")


def heavy_mask(scene: PreparedScene) -> np.ndarray:
    return np.asarray(scene.is_reference_kind)


def lammps_error(scene: PreparedScene, truth, n_per_frame: int, cache: dict) -> float:
    """Measured heavy-bead error of LAMMPS at dt = FRAME / n_per_frame (memoized by n)."""
    if n_per_frame not in cache:
        s = RunSettings(dt_tau=FRAME / n_per_frame, tau_end=TAU_END, frame_every_tau=FRAME)
        try:
            cache[n_per_frame] = float(running_heavy_error(run_lammps(scene, None, s, progress=False), truth,
                                                           heavy_mask(scene))[1][-1])
        except Exception as exc:  # a blown-up run fails the tolerance; say why on the terminal
            print(f"    dt {FRAME / n_per_frame:.4g}: {exc}", file=sys.stderr)
            cache[n_per_frame] = math.inf
        print(f"    dt {FRAME / n_per_frame:.5g} tau: error {cache[n_per_frame]:.3e}", file=sys.stderr, flush=True)
    return cache[n_per_frame]


def largest_passing(scene, truth, tol, n_chosen, cache, max_steps=MAX_STEPS, steps=BISECTION_STEPS) -> int | None:
    """Smallest N (largest dt = FRAME / N) whose measured error is <= tol, or None if none was found.

    On a log scale in dt: first the bracket, doubling dt from the chosen one while it passes (or
    halving it while it fails, at most three times), then ``steps`` bisections of the bracket's
    log width (a factor 2 bracket to 2^(1/2^steps)). Runs of more than ``max_steps`` steps are
    skipped: the bisection then stops at the bracket it has.
    """
    def run_ok(n):
        return n * TAU_END / FRAME <= max_steps

    def ok(n):
        e = lammps_error(scene, truth, n, cache)
        return math.isfinite(e) and e <= tol

    if ok(n_chosen):
        passing, failing = n_chosen, None
        while passing > 1:
            n = max(1, round(passing / 2))
            if ok(n):
                passing = n
            else:
                failing = n
                break
        if failing is None:
            return passing
    else:
        failing, passing = n_chosen, None
        for _ in range(3):
            n = 2 * failing
            if not run_ok(n):
                return None
            if ok(n):
                passing = n
                break
            failing = n
        if passing is None:
            return None
    for _ in range(steps):
        mid = round(math.sqrt(passing * failing))
        if mid in (passing, failing) or not run_ok(mid):
            break
        if ok(mid):
            passing = mid
        else:
            failing = mid
    return passing


def refused_row(label, tc, tol, floor, scene, truth, n, cache, max_steps) -> str:
    """The row of a tolerance that ``dt_for_tolerance`` refuses (below SAFETY_FACTOR times the rounding floor).

    The refusal is right if no dt meets tol / SAFETY_FACTOR, the margin --tol promises (and none
    meets tol itself, unless by the floor's noise): the model's dt without the floor check (n steps
    per frame), twice and half of it, and whatever ``largest_passing`` tries from there.
    """
    head = f"| {label} | {tc:.3g} | {tol:g} | refused: below the rounding floor {floor:.2g} | "
    tried = [m for m in (max(1, round(n / 2)), n, 2 * n) if m * TAU_END / FRAME <= max_steps]
    if not tried:
        return head + f"| not checked ({n * TAU_END / FRAME:.2g} steps) | | |"
    for m in tried:
        lammps_error(scene, truth, m, cache)
    if min(cache[m] for m in tried) > tol:  # the bisection from the model's dt, on the smaller dt
        largest_passing(scene, truth, tol, n, cache, max_steps)
    best = min(cache, key=cache.get)
    # --tol promises tol / SAFETY_FACTOR: refusing is right if no dt reaches that; if one reaches tol, only
    # at a dt no model foresees (the floor is noise around its trend), say so
    if cache[best] > tol:
        verdict = "right: none meets tol"
    elif cache[best] > tol / SAFETY_FACTOR:
        verdict = f"right: none meets tol / {SAFETY_FACTOR:g}, this dt meets tol"
    else:
        verdict = f"**wrong**: meets tol / {SAFETY_FACTOR:g}"
    return head + (f"| best error {cache[best]:.2e} at dt {FRAME / best:.4g} (of the {len(cache)} dt run on this "
                   f"scene, {FRAME / max(cache):.4g} to {FRAME / min(cache):.4g}) | - | refusal {verdict} |")


def tolerance_rows(selected=None, max_steps=MAX_STEPS) -> list[str]:
    rows = []
    for label, scene in scenes():
        if selected and not any(key in label for key in selected):
            continue
        tc = heavy_contact_time_tau(scene)
        print(f"{label}: t_c {tc:.4g} tau", file=sys.stderr, flush=True)
        truth = truth_of(scene)
        cache: dict[int, float] = {}
        for tol in TOLERANCES:
            try:
                dt_for_tolerance(scene, tol, TAU_END)
                refused = None
            except SettingsError:
                refused = rounding_floor(scene, TAU_END)
            dt = on_frame_grid(dt_for_tolerance(scene, tol, TAU_END, check_floor=False), FRAME)
            n = round(FRAME / dt)
            if refused is not None:
                rows.append(refused_row(label, tc, tol, refused, scene, truth, n, cache, max_steps))
                continue
            head = f"| {label} | {tc:.3g} | {tol:g} | {dt:.4g} | {predicted_error(scene, dt, TAU_END):.2e} "
            if TAU_END / dt > max_steps:
                rows.append(head + f"| not run ({TAU_END / dt:.2g} steps) | | |")
                continue
            best = largest_passing(scene, truth, tol, n, cache, max_steps)
            err = cache[n]
            verdict = "meets" if err <= tol else "**fails**"
            failing = [m for m, e in cache.items() if not e <= tol]
            if best is None:
                reached = min(cache.values())
                rows.append(head + f"| {err:.2e} ({verdict}) | none found (smallest error {reached:.2e}, "
                            f"at dt {FRAME / min(cache, key=cache.get):.4g}) | - (**no**) |")
                continue
            dt_best = FRAME / best
            # the first failing dt above the largest passing one: the bracket the bisection ended in
            above = [FRAME / m for m in failing if m < best]
            bracket = f"; {min(above):.4g} fails" if above else "; no larger dt tried"
            within = ("yes" if dt_best <= 2 * dt * (1 + 1e-9) else "**no**, on the safe side") if err <= tol else "**no**"
            rows.append(head + f"| {err:.2e} ({verdict}) | {dt_best:.4g} (error {cache[best]:.2e}{bracket}) | "
                        f"{dt_best / dt:.2f} ({within}) |")
    return rows


FLOOR_TAUS = (100.0, 200.0, 300.0, 400.0, 800.0)


def floor_rows() -> list[str]:
    """The rounding floor of the model at a few tau_end, for the scenes of the tolerance table."""
    return [f"| {label} | " + " | ".join(f"{rounding_floor(scene, t):.2g}" for t in FLOOR_TAUS) + " |"
            for label, scene in scenes()]


def readme_rows(repeats: int = 3) -> list[str]:
    scene = prepare(preset("paper-homogeneous"))
    truth = truth_of(scene)
    rows = []
    choices = [("default (`--dt 0.01`)", 0.01)]
    for tol in TOLERANCES:
        try:
            choices.append((f"`--tol {tol:g}`", on_frame_grid(dt_for_tolerance(scene, tol, TAU_END), FRAME)))
        except SettingsError:
            choices.append((f"`--tol {tol:g}`", None))
    for how, dt in choices:
        if dt is None:
            rows.append(f"| {how} | refused: below the rounding floor {rounding_floor(scene, TAU_END):.2g} "
                        f"| | | | | | |")
            continue
        s = RunSettings(dt_tau=dt, tau_end=TAU_END, frame_every_tau=FRAME)
        whole, loops = [], []
        for _ in range(repeats):
            start = time.perf_counter()
            series = run_lammps(scene, None, s, progress=False)
            whole.append(time.perf_counter() - start)
            loops.append(series.attrs["loop_time_s"])
        c = compare(series, truth)
        rows.append(f"| {how} | {dt:.4g} | {s.n_steps} | {statistics.median(whole):.2f} "
                    f"({min(whole):.2f}-{max(whole):.2f}) | {statistics.median(loops):.2f} | "
                    f"{c.max_dv_heavy:.1e} | {c.max_dv_all:.1e} | {c.peak_force_rel_error:+.0e} |")
    return rows


#: --measure: LAMMPS timesteps (tau) of the C curves; at each T the largest C among those whose error is
#: still below MEASURE_SATURATION (beyond, the error saturates and stops following dt^2).
MEASURE_C_DT = (0.001, 0.002, 0.004)
#: --measure: further, smaller timesteps for the rounding floor (the minimum over all of these of the
#: heavy-bead error at each T); below about 0.0004 tau the 2D scenes' error rises again as dt shrinks.
MEASURE_FLOOR_DT = (0.0002, 0.0004, 0.0008)
MEASURE_SATURATION = 1e-2
#: --measure: the scenes: the presets, and the homogeneous scene at other V0, which checks how the
#: floor scales with V0 (the curves printed are the presets').
MEASURE_SCENES = ("paper-homogeneous", "paper-heterogeneous", "chain-1d", "v0-1e-3", "v0-1e-5")


def _measure_scene(name: str):
    return two_chain([("heavy", 20, True)], v0_bar=float(name[3:]),
                     name=f"homogeneous-{name}") if name.startswith("v0-") else preset(name)


def _measure_one(name: str, tau_end: float, out: Path) -> Path:
    """Truth and LAMMPS runs of one measured scene to ``tau_end``; their running heavy-bead errors in an npz."""
    path = out / f"{name}.npz"
    if path.exists():  # a previous --measure's runs (delete the directory to run them again)
        return path
    scene = prepare(_measure_scene(name))  # once, for the truth and every LAMMPS run
    if name.startswith("v0-"):
        # the presets' run in units of contact time (they scale as V0^(-1/5)); at V0_bar 1e-5 that is
        # 1270 tau, and half of it (T = 26) shows the floor's scaling with V0
        v0_bar = scene.scene.v0_bar
        tau_end *= (v0_bar / preset("paper-homogeneous").v0_bar) ** -0.2 * (1.0 if v0_bar > 1e-4 else 0.5)
    tc = heavy_contact_time_tau(scene)
    s = RunSettings(dt_tau=on_frame_grid(tc / TRUTH_STEPS_PER_CONTACT, FRAME), tau_end=tau_end, frame_every_tau=FRAME)
    truth = series_from_frames(scene, s, *solve(scene, s, "rk4"), "rk4")
    dts = sorted(set(MEASURE_C_DT + MEASURE_FLOOR_DT))
    errs = []
    for dt in dts:
        series = run_lammps(scene, None, RunSettings(dt_tau=dt, tau_end=tau_end, frame_every_tau=FRAME),
                            progress=False)
        tau, err = running_heavy_error(series, truth, heavy_mask(scene))
        errs.append(err)
        print(f"  {name} dt {dt:g}: heavy error {err[-1]:.3e}", file=sys.stderr, flush=True)
    np.savez(path, tau=tau, dt=np.array(dts), err=np.array(errs), t_c=tc, t_ref=reference_contact_time_tau(scene),
             kind=scene_class(scene), v0_bar=scene.scene.v0_bar)
    return path


def measure_curves(data: dict) -> tuple[list, list]:
    """(C curve, floor curve) of one measured scene, each [(T, value), ...] on 40 T from 0.5 to the end.

    C at a T: the largest C over the MEASURE_C_DT runs whose error there is below MEASURE_SATURATION and
    at least twice the smallest error of the runs at half that dt or less (otherwise rounding, not
    velocity Verlet's dt^2, makes that error); then the running maximum over T (an error to tau_end
    only grows with tau_end). The floor at a T: the smallest error over all runs.
    """
    tau, dts, err = data["tau"], data["dt"], data["err"]
    t_over = tau / float(data["t_ref"])
    ts = np.geomspace(0.5, t_over[-1], 40)
    idx = np.clip(np.searchsorted(t_over, ts * (1 + 1e-9), side="right") - 1, 0, len(tau) - 1)
    c_rows = [r for r, dt in enumerate(dts) if any(abs(dt - c) < 1e-12 for c in MEASURE_C_DT)]
    c_curve, floor_curve = [], []
    for t, k in zip(ts, idx):
        cs = [err[r, k] / (dts[r] / float(data["t_c"])) ** 2 for r in c_rows
              if err[r, k] < MEASURE_SATURATION
              and err[r, k] >= 2 * min(err[q, k] for q in range(len(dts)) if dts[q] <= dts[r] / 2 * (1 + 1e-9))]
        if cs:
            c_curve.append((float(t), max([max(cs)] + [c for _, c in c_curve[-1:]])))
        floor_curve.append((float(t), float(err[:, k].min())))
    return c_curve, floor_curve


def _envelope_of(curves, pick) -> list:
    """``pick`` (e.g. max) at each T over curves sampled on the same T grid up to the frame rounding."""
    ts = [t for t, _ in curves[0]]
    return [(t, pick(np.interp(t, [a for a, _ in c], [v for _, v in c]) for c in curves)) for t in ts]


#: The calibration file's tables: its key, and the scene classes each must have a curve for
#: (:func:`granlmp.physics.timestep.scene_class`; the floor has one curve for every coupled scene).
CALIBRATION_TABLES = {"verlet_error_constant": ("coupled", "coupled-light", "uncoupled"),
                      "rounding_floor": ("coupled", "uncoupled")}
CALIBRATION_WHAT = ("Velocity Verlet's heavy-bead error model for LAMMPS runs (granlmp.physics.timestep): C(T) and "
                    "the rounding floor against T = tau_end / t_ref")
CALIBRATION_WRITTEN_BY = "python validation/tolerance_check.py --measure"


def _three_digits(x) -> float:
    """``x`` rounded to 3 significant digits, as the tables were once printed (``:.3g``)."""
    return float(f"{float(x):.3g}")


def calibration_data(c_by_kind: dict[str, list], floor_by_kind: dict[str, list],
                     what: str = CALIBRATION_WHAT) -> dict:
    """The calibration file's content from the measured curves of each scene class.

    ``c_by_kind`` and ``floor_by_kind`` map a scene class to its curves, each [(T, value), ...]; a class's
    table is the envelope (the largest value at each T, :func:`_envelope_of`) of its curves, T and value
    rounded to 3 significant digits. SystemExit if a class the error model reads has no curve or an empty
    one (the calibration file is then left as it is).
    """
    data = {"what": what, "written_by": CALIBRATION_WRITTEN_BY}
    for key, by_kind in (("verlet_error_constant", c_by_kind), ("rounding_floor", floor_by_kind)):
        missing = [k for k in CALIBRATION_TABLES[key] if not by_kind.get(k) or not all(by_kind[k])]
        if missing:
            raise SystemExit(f"--measure: no {key} curve for {', '.join(missing)}; the calibration is not written")
        data[key] = {kind: [[_three_digits(t), _three_digits(v)] for t, v in _envelope_of(curves, max)]
                     for kind, curves in by_kind.items()}
    return data


def write_calibration(path: Path, c_by_kind: dict[str, list], floor_by_kind: dict[str, list]) -> Path:
    """Write the calibration file (granlmp/physics/data/verlet_error.json) atomically; keeps its "what" and its
    horizons (``--measure-horizons`` writes those)."""
    what, kept = CALIBRATION_WHAT, {}
    if path.is_file():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
            what = old.get("what", what)
            kept = {k: old[k] for k in ("horizon_t_ref", "horizon_written_by") if k in old}
        except (ValueError, AttributeError):
            pass
    return write_json(path, {**calibration_data(c_by_kind, floor_by_kind, what), **kept}, indent=1)


#: --measure-horizons: how far (in t_ref) the two solutions are run at most.
HORIZON_T_REF_MAX = 100.0


def measure_horizons(calibration: Path = CALIBRATION_FILE) -> int:
    """Write each scene class's horizon (the smallest H / t_ref over its scenes of MEASURE_SCENES; none for a
    class whose solutions never part) into ``calibration``'s ``horizon_t_ref``."""
    from granlmp.engines.reference.interrupt import StopFlag
    from granlmp.studies.accuracy import DEFAULT_TOL, Members, frame_grid

    by_kind: dict[str, list] = {}
    for name in MEASURE_SCENES:
        scene = prepare(_measure_scene(name))
        t_ref = reference_contact_time_tau(scene)
        grid = frame_grid(RunSettings(tau_end=HORIZON_T_REF_MAX * t_ref, frame_every_tau=FRAME))
        dt = on_frame_grid(heavy_contact_time_tau(scene) / 500, FRAME)
        horizon = Members(scene, grid, DEFAULT_TOL, dt, round(FRAME / dt), StopFlag()).find_horizon()
        kind = scene_class(scene)
        print(f"{name} ({kind}): horizon tau {horizon.tau:.4g} = {horizon.tau / t_ref:.3g} t_ref "
              f"(t_ref {t_ref:.3g} tau), e-fold {horizon.efold_tau:.3g} tau")
        for k in (("coupled", "coupled-light") if kind == "coupled" else (kind,)):
            by_kind.setdefault(k, []).append(horizon.tau / t_ref)
    data = json.loads(calibration.read_text(encoding="utf-8"))
    data["horizon_t_ref"] = {k: _three_digits(min(v)) for k, v in by_kind.items() if math.isfinite(min(v))}
    data["horizon_written_by"] = "python validation/tolerance_check.py --measure-horizons"
    write_json(calibration, data, indent=1)
    print(f"horizon_t_ref {data['horizon_t_ref']}; wrote {calibration}")
    return 0


def calibration_summary(data: dict) -> list[str]:
    """One line per table of the calibration file's content: points, T range and value range."""
    lines = []
    for key in CALIBRATION_TABLES:
        for kind, table in data[key].items():
            ts, vs = [t for t, _ in table], [v for _, v in table]
            lines.append(f"{key} {kind}: {len(table)} points, T {min(ts):.3g} to {max(ts):.3g}, "
                         f"{min(vs):.3g} to {max(vs):.3g}")
    return lines


def measure(tau_end: float, out: Path, jobs: int = 2, calibration: Path = CALIBRATION_FILE) -> int:
    """Write VERLET_ERROR_CONSTANT and ROUNDING_FLOOR of granlmp/physics/timestep.py into ``calibration``
    (granlmp/physics/data/verlet_error.json) from the presets' runs.

    Per class of scene (:func:`granlmp.physics.timestep.scene_class`) the largest curve of its presets: C of
    paper-homogeneous for 'coupled', of both coupled presets for 'coupled-light', of chain-1d for
    'uncoupled'; the floor of both coupled presets for every coupled scene, of chain-1d otherwise.
    """
    import concurrent.futures
    import multiprocessing

    out.mkdir(parents=True, exist_ok=True)
    with concurrent.futures.ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        paths = list(pool.map(_measure_one, MEASURE_SCENES, [tau_end] * len(MEASURE_SCENES),
                              [out] * len(MEASURE_SCENES)))
    c_by_kind: dict[str, list] = {}
    floor_by_kind: dict[str, list] = {}
    for name, path in zip(MEASURE_SCENES, paths):
        data = dict(np.load(path))
        c_curve, floor_curve = measure_curves(data)
        c_text = f"C {c_curve[0][1]:.3g} to {c_curve[-1][1]:.3g}" if c_curve else "no C"
        print(f"{name}: t_c {float(data['t_c']):.3g} tau, t_ref {float(data['t_ref']):.3g} tau, "
              f"V0_bar {float(data['v0_bar']):g}; T {floor_curve[0][0]:.3g} to {floor_curve[-1][0]:.3g}: {c_text}, "
              f"floor {floor_curve[0][1]:.3g} to {floor_curve[-1][1]:.3g}")
        kind = scene_class(_measure_scene(name))
        if name.startswith("v0-"):
            # the homogeneous scene at other V0: Hertz scaling makes its C(T) that of paper-homogeneous,
            # up to the chaotic spread of the late error growth (2x at T = 41), which C must cover
            for k in ("coupled", "coupled-light"):
                c_by_kind.setdefault(k, []).append(c_curve)
            continue
        # a scene with a light segment also has coupled segments like paper-homogeneous: its curve is the
        # larger of both; the floor, set by the rattling coupling beads, is one for all coupled scenes
        for k in (("coupled", "coupled-light") if kind == "coupled" else (kind,)):
            c_by_kind.setdefault(k, []).append(c_curve)
        floor_by_kind.setdefault("uncoupled" if kind == "uncoupled" else "coupled", []).append(floor_curve)
    write_calibration(calibration, c_by_kind, floor_by_kind)
    print("\n".join(calibration_summary(json.loads(calibration.read_text(encoding="utf-8")))))
    print(f"wrote {calibration}")
    return 0


def main() -> int:
    global TAU_END
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--measure", action="store_true",
                        help="measure the error model's curves instead and write them into --calibration-file")
    parser.add_argument("--measure-horizons", action="store_true",
                        help="measure each scene class's horizon instead and write it into --calibration-file")
    parser.add_argument("--tau-end", type=float, default=TAU_END, help="duration of every run (tau)")
    parser.add_argument("--scenes", default="", help="comma-separated parts of scene labels (default: all)")
    parser.add_argument("--max-steps", type=int, default=MAX_STEPS, help="skip runs of more steps")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats of the run-time table")
    parser.add_argument("--out", type=Path, default=HERE, help="directory of tolerance.md")
    parser.add_argument("--measure-dir", type=Path, default=Path("runs/tolerance-measure"),
                        help="--measure: where the runs' errors are kept (npz per scene)")
    parser.add_argument("--jobs", type=int, default=2, help="--measure: scenes measured at once")
    parser.add_argument("--calibration-file", type=Path, default=CALIBRATION_FILE,
                        help="--measure: the JSON file the curves are written into (default: the one "
                             "granlmp.physics.timestep reads)")
    args = parser.parse_args()
    TAU_END = args.tau_end
    if args.measure:
        return measure(2 * TAU_END, args.measure_dir, args.jobs, args.calibration_file)
    if args.measure_horizons:
        return measure_horizons(args.calibration_file)
    t0 = time.perf_counter()
    selected = [k.strip() for k in args.scenes.split(",") if k.strip()]
    tol_rows = tolerance_rows(selected, args.max_steps)
    readme = readme_rows(args.repeats)
    m = machine_info()
    floor_c, floor_u = (rounding_floor(preset(name), TAU_END) for name in ("paper-homogeneous", "chain-1d"))
    accept_c, accept_u = SAFETY_FACTOR * floor_c, SAFETY_FACTOR * floor_u
    tc_quarter = heavy_contact_time_tau(dict(scenes())["heterogeneous, light beads R1/4 (mass 1/64)"])
    tc_het = heavy_contact_time_tau(preset("paper-heterogeneous"))
    text = f"""# Timestep from a tolerance: `granlmp run SCENE --tol TOL`

Regenerate: `python validation/tolerance_check.py` ({m['nproc']} cores, {m['cpu_model']}; this run took
{(time.perf_counter() - t0) / 60:.0f} min).

`--tol` chooses dt = t_c sqrt(tol / (1.5 C(tau_end / t_ref))), t_c the shortest Hertz contact time of a heavy
bead at its expected impact speed, t_ref the heavy-heavy one at V0, C velocity Verlet's measured error constant
and 1.5 the safety factor (granlmp/physics/timestep.py), then the largest dt not above it that divides the 0.5 tau
frame interval. All runs to tau = {TAU_END:g}, frames every {FRAME:g} tau; error = max |dv| / V0 over heavy
beads and frames against RK4 at t_c / {TRUTH_STEPS_PER_CONTACT} (one truth per scene).
"Largest passing dt": over dt = 0.5 / N tau (N whole), the bracket around the chosen dt found by doubling
(or halving) it, then {BISECTION_STEPS} bisections of its log width (to 2^(1/{2**BISECTION_STEPS}) =
{2 ** (1 / 2**BISECTION_STEPS):.2f}); runs of more than {args.max_steps:.2g} steps are not made.
The ratio must lie in [1, 2]. A tol below 1.5 times the scene's rounding floor to tau = {TAU_END:g} (the
smallest heavy-bead error LAMMPS reaches at any dt, double-precision rounding amplified over the run;
`granlmp.physics.timestep.rounding_floor`) is refused by `--tol` with a one-line error; for those rows the model's dt
without that check, twice and half of it and the bisection towards smaller dt are run, and the refusal is
right if none of them meets tol / 1.5, the margin `--tol` promises (whether one meets tol itself is said).

| scene | t_c (tau) | tol | chosen dt (tau) | predicted error | measured error | largest passing dt | ratio (within 2x) |
|---|---|---|---|---|---|---|---|
{chr(10).join(tol_rows)}

The refusals: the floor of the coupled scenes to tau = {TAU_END:g} is {floor_c:.2g} V0, so `--tol` accepts
{accept_c:.2g} or more there (and {accept_u:.2g} on chain-1d). Where one of the dt tried meets 1e-6 itself, it
does so by the floor's noise: below dt ~ 0.0004 tau the error is rounding, not monotone in dt, so no rule can
pick such a dt with the margin `--tol` promises.

Light beads of R1/4: `--tol` takes t_c from the shortest contact with a heavy bead, here light-heavy
({tc_quarter:.3g} tau against {tc_het:.3g} on paper-heterogeneous), while the heavy-bead error hardly depends on
it (the largest passing dt is that of paper-heterogeneous); the choice is conservative, on the safe side, by
the ratio shown. The rule keeps lighter beads at a smaller dt on purpose (granlmp/physics/timestep.py).

Rounding floor (`granlmp.physics.timestep.rounding_floor`, measured with `python validation/tolerance_check.py --measure`:
the smallest heavy-bead error over LAMMPS dt 0.0002 to 0.004 tau), in V0:

| scene | {" | ".join(f"tau {t:g}" for t in FLOOR_TAUS)} |
|---|{"---|" * len(FLOOR_TAUS)}
{chr(10).join(floor_rows())}

## paper-homogeneous: default dt against --tol

Run time: the whole `run_lammps` call (median of {args.repeats}, min-max) and LAMMPS's loop time (median);
errors against the same RK4 truth; to tau = {TAU_END:g}.

| settings | dt (tau) | steps | run time (s) | loop (s) | heavy-bead error (V0) | all beads (V0) | peak force rel. error |
|---|---|---|---|---|---|---|---|
{chr(10).join(readme)}
"""
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "tolerance.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

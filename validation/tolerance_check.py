"""Does `granlmp run --tol` pick a timestep that meets the tolerance, and not a needlessly small one?

    python validation/tolerance_check.py            # the tables; about 10 minutes on 2 cores
    python validation/tolerance_check.py --measure  # the error constant of granlmp/timestep.py (3 minutes)
    python validation/tolerance_check.py --tau-end 20 --scenes chain-1d --repeats 1 --out /tmp/t  # smoke test

For each scene (the three presets and scenes of other mass ratios, light
materials and impact velocities) and tolerance, to tau = 400 with frames every 0.5 tau:
the dt that ``granlmp.timestep.dt_for_tolerance`` chooses (put on the frame
grid, as ``granlmp run --tol`` does), its measured heavy-bead error against
a tight RK4 solution (one per scene), and the largest dt that meets the
tolerance, found on the timesteps 0.5 / N tau (N whole) by bracketing the
chosen dt within a factor 2 and bisecting that bracket's log width.
Then run time and error of paper-homogeneous at the default dt and at
--tol 1e-3 and 1e-6. Writes validation/work_precision/tolerance.md.

``--measure`` runs the benchmark's LAMMPS sweep (dt 0.002, 0.005, 0.01 tau)
on the presets to tau = 800 and prints VERLET_ERROR_CONSTANT for
granlmp/timestep.py: per class of scene, the largest C(T) over its presets.
The same curve is in the ``verlet_error_constant`` entry of the JSON that
``granlmp bench SCENE --tau-end 800 --lammps-dt 0.002,0.005,0.01 --rk4-dt '' --rtol ''`` writes.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from granlmp import RunSettings, preset, run_lammps
from granlmp.bench import TRUTH_STEPS_PER_CONTACT, BenchConfig, machine_info, run_bench, running_heavy_error
from granlmp.compare import compare
from granlmp.reference import series_from_frames, solve
from granlmp.scene import STEEL, BeadKind, Excitation, Material, Scene, Segment, coupling_radius, two_chain
from granlmp.timestep import (dt_for_tolerance, on_frame_grid, predicted_error, scene_class,
                              heavy_contact_time_tau)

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
                 segments=HET_SEGMENTS, excitation=Excitation(v0_bar=1e-4), coupling_kind="coupling")


def scenes() -> list[tuple[str, Scene]]:
    return [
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
    ]


_TRUTHS: dict[tuple[str, float], object] = {}


def truth_of(scene: Scene):
    """The tight RK4 solution of ``scene`` to TAU_END, solved once per scene and duration."""
    key = (scene.to_toml(), TAU_END)
    if key not in _TRUTHS:
        _TRUTHS[key] = _solve_truth(scene)
    return _TRUTHS[key]


def _solve_truth(scene: Scene):
    tc = heavy_contact_time_tau(scene)
    s = RunSettings(dt_tau=on_frame_grid(tc / TRUTH_STEPS_PER_CONTACT, FRAME), tau_end=TAU_END, frame_every_tau=FRAME)
    return series_from_frames(scene, s, *solve(scene, s, "rk4"), "rk4")


def heavy_mask(scene: Scene) -> np.ndarray:
    return np.array([b.kind == scene.reference_kind for b in scene.beads])


def lammps_error(scene: Scene, truth, n_per_frame: int, cache: dict) -> float:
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
            dt = on_frame_grid(dt_for_tolerance(scene, tol, TAU_END), FRAME)
            n = round(FRAME / dt)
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
            within = "yes" if err <= tol and dt_best <= 2 * dt * (1 + 1e-9) else "**no**"
            rows.append(head + f"| {err:.2e} ({verdict}) | {dt_best:.4g} (error {cache[best]:.2e}{bracket}) | "
                        f"{dt_best / dt:.2f} ({within}) |")
    return rows


def readme_rows(repeats: int = 3) -> list[str]:
    scene = preset("paper-homogeneous")
    truth = truth_of(scene)
    rows = []
    for how, dt in (("default (`--dt 0.01`)", 0.01),
                    *((f"`--tol {tol:g}`", on_frame_grid(dt_for_tolerance(scene, tol, TAU_END), FRAME))
                      for tol in TOLERANCES)):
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


def measure() -> int:
    """Print VERLET_ERROR_CONSTANT: per class, the largest C(T) over the presets of that class."""
    curves: dict[str, list] = {}
    for name in ("paper-homogeneous", "paper-heterogeneous", "chain-1d"):
        scene = preset(name)
        config = BenchConfig(tau_end=2 * TAU_END, lammps_dt_tau=(0.002, 0.005, 0.01), rk4_dt_tau=(),
                             dop853_rtol=(), repeats=1)
        result = run_bench(scene, config, log=lambda m: print(m, file=sys.stderr, flush=True))
        curves.setdefault(scene_class(scene), []).append(result.verlet_constant_curve)
    print("VERLET_ERROR_CONSTANT = {")
    for kind, cs in curves.items():
        # the presets of a class share t_c, so their curves share the T grid up to the frame rounding
        ts = np.array([t for t, _ in cs[0]])
        env = np.max([np.interp(ts, [t for t, _ in c], [v for _, v in c]) for c in cs], axis=0)
        pairs = ", ".join(f"({t:.3g}, {c:.3g})" for t, c in zip(ts, env))
        print(f'    "{kind}": ({pairs}),')
    print("}")
    return 0


def main() -> int:
    global TAU_END
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--measure", action="store_true", help="measure the error constant instead")
    parser.add_argument("--tau-end", type=float, default=TAU_END, help="duration of every run (tau)")
    parser.add_argument("--scenes", default="", help="comma-separated parts of scene labels (default: all)")
    parser.add_argument("--max-steps", type=int, default=MAX_STEPS, help="skip runs of more steps")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats of the run-time table")
    parser.add_argument("--out", type=Path, default=HERE, help="directory of tolerance.md")
    args = parser.parse_args()
    TAU_END = args.tau_end
    if args.measure:
        return measure()
    t0 = time.perf_counter()
    selected = [k.strip() for k in args.scenes.split(",") if k.strip()]
    tol_rows = tolerance_rows(selected, args.max_steps)
    readme = readme_rows(args.repeats)
    m = machine_info()
    text = f"""# Timestep from a tolerance: `granlmp run SCENE --tol TOL`

Regenerate: `python validation/tolerance_check.py` ({m['nproc']} cores, {m['cpu_model']}; this run took
{(time.perf_counter() - t0) / 60:.0f} min).

`--tol` chooses dt = t_c sqrt(tol / (1.5 C(tau_end / t_ref))), t_c the shortest Hertz contact time of a heavy
bead at its expected impact speed, t_ref the heavy-heavy one at V0, C velocity Verlet's measured error constant
and 1.5 the safety factor (granlmp/timestep.py), then the largest dt not above it that divides the 0.5 tau
frame interval. All runs to tau = {TAU_END:g}, frames every {FRAME:g} tau; error = max |dv| / V0 over heavy
beads and frames against RK4 at t_c / {TRUTH_STEPS_PER_CONTACT} (one truth per scene).
"Largest passing dt": over dt = 0.5 / N tau (N whole), the bracket around the chosen dt found by doubling
(or halving) it, then {BISECTION_STEPS} bisections of its log width (to 2^(1/{2**BISECTION_STEPS}) =
{2 ** (1 / 2**BISECTION_STEPS):.2f}); runs of more than {args.max_steps:.2g} steps are not made.
The ratio must lie in [1, 2].

| scene | t_c (tau) | tol | chosen dt (tau) | predicted error | measured error | largest passing dt | ratio (within 2x) |
|---|---|---|---|---|---|---|---|
{chr(10).join(tol_rows)}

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

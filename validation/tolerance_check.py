"""Does `granlmp run --tol` pick a timestep that meets the tolerance, and not a needlessly small one?

    python validation/tolerance_check.py            # the tables; about 15 minutes on 2 cores
    python validation/tolerance_check.py --measure  # the error constant of granlmp/timestep.py (3 minutes)

For each scene (the three presets and scenes of other mass ratios, light
materials and impact velocities) and tolerance, to tau = 400 with frames every 0.5 tau:
the dt that ``granlmp.timestep.dt_for_tolerance`` chooses (put on the frame
grid, as ``granlmp run --tol`` does), its measured heavy-bead error against
a tight RK4 solution, and the largest dt that meets the tolerance, found by
bisection on the measured error over the timesteps 0.5 / N tau (N whole).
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
from granlmp.bench import TRUTH_STEPS_PER_CONTACT, BenchConfig, machine_info, run_bench
from granlmp.compare import compare
from granlmp.reference import series_from_frames, solve
from granlmp.scene import STEEL, BeadKind, Excitation, Material, Scene, Segment, coupling_radius, two_chain
from granlmp.timestep import (dt_for_tolerance, on_frame_grid, predicted_error, scene_class,
                              heavy_contact_time_tau)

HERE = Path(__file__).parent / "work_precision"
TAU_END = 400.0
FRAME = 0.5
TOLERANCES = (1e-3, 1e-6)
#: Skip a bisection whose chosen run would take more steps than this (a few minutes each).
MAX_STEPS = 3_000_000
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


def truth_of(scene: Scene):
    tc = heavy_contact_time_tau(scene)
    s = RunSettings(dt_tau=on_frame_grid(tc / TRUTH_STEPS_PER_CONTACT, FRAME), tau_end=TAU_END, frame_every_tau=FRAME)
    return series_from_frames(scene, s, *solve(scene, s, "rk4"), "rk4")


def lammps_error(scene: Scene, truth, n_per_frame: int, cache: dict) -> float:
    """Measured heavy-bead error of LAMMPS at dt = FRAME / n_per_frame (memoized by n)."""
    if n_per_frame not in cache:
        s = RunSettings(dt_tau=FRAME / n_per_frame, tau_end=TAU_END, frame_every_tau=FRAME)
        try:
            cache[n_per_frame] = compare(run_lammps(scene, None, s, progress=False), truth).max_dv_heavy
        except Exception as exc:  # a blown-up run fails the tolerance; say why on the terminal
            print(f"    dt {FRAME / n_per_frame:.4g}: {exc}", file=sys.stderr)
            cache[n_per_frame] = math.inf
        print(f"    dt {FRAME / n_per_frame:.5g} tau: error {cache[n_per_frame]:.3e}", file=sys.stderr, flush=True)
    return cache[n_per_frame]


def largest_passing(scene, truth, tol, n_chosen, cache, rel=0.05) -> int:
    """Smallest N (largest dt = FRAME / N) whose measured error is <= tol, by bisection to ``rel`` in dt."""
    def ok(n):
        e = lammps_error(scene, truth, n, cache)
        return math.isfinite(e) and e <= tol
    if ok(n_chosen):
        passing, failing = n_chosen, max(1, n_chosen // 2)
        while ok(failing):
            passing = failing
            if failing == 1:
                return 1
            failing = max(1, failing // 2)
    else:
        failing, passing = n_chosen, 2 * n_chosen
        while not ok(passing):
            failing, passing = passing, 2 * passing
    while passing - failing > max(1, int(rel * passing)):
        mid = (passing + failing) // 2
        if ok(mid):
            passing = mid
        else:
            failing = mid
    return passing


def tolerance_rows() -> list[str]:
    rows = []
    for label, scene in scenes():
        tc = heavy_contact_time_tau(scene)
        print(f"{label}: t_c {tc:.4g} tau", file=sys.stderr, flush=True)
        truth = truth_of(scene)
        cache: dict[int, float] = {}
        for tol in TOLERANCES:
            dt = on_frame_grid(dt_for_tolerance(scene, tol, TAU_END), FRAME)
            n = round(FRAME / dt)
            if TAU_END / dt > MAX_STEPS:
                rows.append(f"| {label} | {tc:.3g} | {tol:g} | {dt:.4g} | {predicted_error(scene, dt, TAU_END):.2e} "
                            f"| not run ({TAU_END / dt:.2g} steps) | | |")
                continue
            best = largest_passing(scene, truth, tol, n, cache)
            err = cache[n]
            dt_best = FRAME / best
            verdict = "meets" if err <= tol else "**fails**"
            within = "yes" if dt_best <= 2 * dt * (1 + 1e-9) and err <= tol else "**no**"
            rows.append(f"| {label} | {tc:.3g} | {tol:g} | {dt:.4g} | {predicted_error(scene, dt, TAU_END):.2e} | "
                        f"{err:.2e} ({verdict}) | {dt_best:.4g} (error {cache[best]:.2e}) | "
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--measure", action="store_true", help="measure the error constant instead")
    args = parser.parse_args()
    if args.measure:
        return measure()
    t0 = time.perf_counter()
    tol_rows = tolerance_rows()
    readme = readme_rows()
    m = machine_info()
    text = f"""# Timestep from a tolerance: `granlmp run SCENE --tol TOL`

Regenerate: `python validation/tolerance_check.py` ({m['nproc']} cores, {m['cpu_model']}; this run took
{(time.perf_counter() - t0) / 60:.0f} min).

`--tol` chooses dt = t_c sqrt(tol / C(tau_end / t_ref)), t_c the shortest Hertz contact time of a heavy bead at
its expected impact speed, t_ref the heavy-heavy one at V0, and C velocity Verlet's measured error constant
(granlmp/timestep.py), then the
largest dt not above it that divides the 0.5 tau frame interval. All runs to tau = {TAU_END:g}, frames every
{FRAME:g} tau; error = max |dv| / V0 over heavy beads and frames against RK4 at t_c / {TRUTH_STEPS_PER_CONTACT}.
"Largest passing dt": bisection on the measured error over dt = 0.5 / N tau (N whole) to 5 %; the
ratio must lie in [1, 2].

| scene | t_c (tau) | tol | chosen dt (tau) | predicted error | measured error | largest passing dt | ratio (within 2x) |
|---|---|---|---|---|---|---|---|
{chr(10).join(tol_rows)}

## paper-homogeneous: default dt against --tol

Run time: the whole `run_lammps` call (median of 3, min-max) and LAMMPS's loop time (median); errors
against the same RK4 truth.

| settings | dt (tau) | steps | run time (s) | loop (s) | heavy-bead error (V0) | all beads (V0) | peak force rel. error |
|---|---|---|---|---|---|---|---|
{chr(10).join(readme)}
"""
    HERE.mkdir(exist_ok=True)
    (HERE / "tolerance.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Speed of the reference solver, and its cost against LAMMPS at equal accuracy.

    python validation/bench_reference.py          # about two minutes on 2 cores

1. One right-hand-side evaluation of paper-homogeneous: numpy definition and compiled kernel.
2. Whole solves to tau = 400: RK4 (compiled, and numpy) at dt = 0.01, DOP853 at rtol 1e-12.
3. Equal accuracy: the cheapest reference run and the cheapest LAMMPS run whose heavy-bead velocity
   error (max |dv| / V0, frames every 0.5 tau, tau <= 400) is below 1e-6, against a ground truth of
   RK4 at dt = 0.00125 tau (its own error, from the RK4 sequence dt, dt/2, is printed). Each timing is the
   median of 3 runs in this process, with the spread (min-max); the ratio is printed.

Writes validation/bench_reference.md.
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import granlmp
from granlmp import RunSettings, preset, run_lammps
from granlmp.engines.reference import kernels
from granlmp.engines.reference.equations import Equations
from granlmp.engines.reference.integrators import solve

HERE = Path(__file__).parent
TAU_END = 400.0
TARGET = 1e-6


def timed(fn, repeats=3):
    times, result = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times), max(times), result


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> int:
    scene = preset("paper-homogeneous")
    p = granlmp.prepare(scene)  # once: every solve and run below takes the prepared scene
    n = p.n_beads
    heavy = np.array([b.kind == "heavy" for b in p.beads])
    eq = Equations.of(p)
    q = np.random.default_rng(0).uniform(-1, 1, (n, 2)) * 3e-5
    out = np.empty((n, 2))
    args = eq.kernel_args
    kernels.accelerations(q, *args, out)  # compile / load the cache outside the timing

    def per_call(fn, calls):
        t = time.perf_counter()
        for _ in range(calls):
            fn()
        return (time.perf_counter() - t) / calls

    rhs_np = [per_call(lambda: eq.accelerations(q), 2000) for _ in range(5)]
    rhs_c = [per_call(lambda: kernels.accelerations(q, *args, out), 20000) for _ in range(5)]

    def frames(dt, method="rk4", compiled=True, rtol=1e-12):
        s = RunSettings(tau_end=TAU_END, dt_tau=dt, frame_every_tau=0.5)
        return solve(p, s, method, rtol=rtol, compiled=compiled)[1]

    def vel(y):
        return y[:, 2 * n:].reshape(len(y), n, 2) / scene.v0_bar

    def heavy_error(v, truth):
        return float(np.linalg.norm(v - truth, axis=-1)[:, heavy].max())

    frames(0.01)  # warm the compiled RK4 loop
    truth = vel(frames(0.00125))
    truth_check = heavy_error(vel(frames(0.0025)), truth)

    rows = []
    t_rk4c = timed(lambda: frames(0.01))
    rows.append(("reference RK4, compiled, dt 0.01", t_rk4c, heavy_error(vel(t_rk4c[3]), truth)))
    t_rk4n = timed(lambda: frames(0.01, compiled=False), repeats=1)
    rows.append(("reference RK4, numpy, dt 0.01", t_rk4n, heavy_error(vel(t_rk4n[3]), truth)))
    t_dop = timed(lambda: frames(0.01, method="dop853"), repeats=1)
    rows.append(("reference DOP853, rtol 1e-12", t_dop, heavy_error(vel(t_dop[3]), truth)))
    t_rk4c2 = timed(lambda: frames(0.02))
    rows.append(("reference RK4, compiled, dt 0.02", t_rk4c2, heavy_error(vel(t_rk4c2[3]), truth)))

    lammps_rows = []
    for dt in (0.01, 0.001, 0.0005, 0.0004):
        settings = RunSettings(tau_end=TAU_END, dt_tau=dt, frame_every_tau=0.5)
        t = timed(lambda: run_lammps(p, None, settings, progress=False), repeats=3 if dt < 0.001 else 1)
        s = t[3]
        err = heavy_error(np.stack([s.vx, s.vy], -1) / scene.v0_m_s, truth)
        lammps_rows.append((f"LAMMPS dt {dt:g} (whole run_lammps; loop {s.attrs['loop_time_s']:.2f} s)", t, err))

    ok_ref = [r for r in rows if r[2] < TARGET]
    ok_lmp = [r for r in lammps_rows if r[2] < TARGET]
    best_ref = min(ok_ref, key=lambda r: r[1][0])
    best_lmp = min(ok_lmp, key=lambda r: r[1][0]) if ok_lmp else None

    def fmt(r):
        (med, lo, hi, _), err = r[1], r[2]
        return f"| {r[0]} | {med:.3f} | {lo:.3f}-{hi:.3f} | {err:.2e} |"

    lines = [
        "# Reference solver speed",
        "",
        f"Regenerate: `python validation/bench_reference.py` (granlmp {granlmp.__version__}, Python "
        f"{platform.python_version()}, numba {__import__('numba').__version__}; {cpu_model()}, "
        f"{len(os.sched_getaffinity(0))} cores).",
        "",
        f"Scene paper-homogeneous ({n} beads, {eq.pair_i.size} pair and {eq.wall_bead.size} wall contacts).",
        "",
        "## One right-hand-side evaluation",
        "",
        "- numpy definition (`granlmp.engines.reference.equations.Equations.accelerations`): "
        f"median {statistics.median(rhs_np) * 1e6:.1f} us "
        f"(min-max of 5 batches {min(rhs_np) * 1e6:.1f}-{max(rhs_np) * 1e6:.1f})",
        "- compiled kernel (`granlmp.engines.reference.kernels.accelerations`): "
        f"median {statistics.median(rhs_c) * 1e6:.2f} us "
        f"({min(rhs_c) * 1e6:.2f}-{max(rhs_c) * 1e6:.2f}), "
        f"{statistics.median(rhs_np) / statistics.median(rhs_c):.0f} times faster",
        "",
        f"## Whole solves to tau = {TAU_END:g} and the error they reach",
        "",
        "Error: max |dv| / V0 over heavy beads and frames (every 0.5 tau), against RK4 at dt = 0.00125 tau, "
        f"whose own error is about the difference to dt = 0.0025: {truth_check:.1e}.",
        "",
        "| run | median (s) | min-max (s) | heavy-bead error |",
        "|---|---|---|---|",
        *[fmt(r) for r in rows + lammps_rows],
        "",
        f"## Equal accuracy: heavy-bead error below {TARGET:g} V0",
        "",
        f"- cheapest reference: {best_ref[0]}, {best_ref[1][0]:.3f} s (error {best_ref[2]:.1e})",
    ]
    if best_lmp:
        lines += [f"- cheapest LAMMPS: {best_lmp[0]}, {best_lmp[1][0]:.3f} s (error {best_lmp[2]:.1e})",
                  f"- **ratio reference / LAMMPS = {best_ref[1][0] / best_lmp[1][0]:.3f}**"]
    else:
        lines += ["- no LAMMPS dt tried reached the target"]
    lines += [
        "",
        "Notes: a LAMMPS timing is the whole `run_lammps` call into a temporary directory (deck, LAMMPS "
        "start-up and run, dump writing and reading, series.h5); a reference timing is the solve to frames "
        "(`granlmp.engines.reference.integrators.solve`; building its Series adds a few hundredths of a second). "
        "The compiled kernel is loaded from "
        "numba's on-disk cache, so the first call in a process costs about half a second more; it is "
        "warmed before the timings. DOP853 is far slower than RK4 here and no more accurate: the Hertz "
        "force's (3/2) power makes the right-hand side non-smooth where contacts open and close, which "
        "defeats a high-order method's error estimate (see reference.md).",
    ]
    (HERE / "bench_reference.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

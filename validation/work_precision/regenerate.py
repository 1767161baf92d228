"""Regenerate validation/work_precision/: the work-precision benchmark of the presets and tolerance.md.

    python validation/work_precision/regenerate.py                   # about 25 minutes on 2 cores
    python validation/work_precision/regenerate.py --skip-tolerance  # the benchmark only (about 8 minutes)
    python validation/work_precision/regenerate.py --tau-end 10 --repeats 1 --out /tmp/wp  # a smoke test

For each preset it does what `granlmp bench PRESET --tau-end 400 --out validation/work_precision`
does (PRESET.csv, PRESET.json, PRESET.png), then writes README.md from the results (machine, the cheapest
run of each method at 1e-3 and 1e-6 V0, the stability limits), then runs validation/tolerance_check.py.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
from pathlib import Path

from granlmp import prepare, preset
from granlmp.machine import machine_info
from granlmp.studies.bench import BenchConfig, run_bench, summary_lines, write_outputs

HERE = Path(__file__).parent
PRESETS = ("paper-homogeneous", "paper-heterogeneous", "chain-1d")
LEVELS = (1e-3, 1e-6)
NAMES = {"lammps": "LAMMPS", "rk4": "RK4 (compiled)", "dop853": "DOP853"}


def cheapest(points, method, level, whole=False):
    """The fastest ok point of ``method`` whose heavy-bead error is <= level, or None."""
    ok = [p for p in points if p.method == method and p.status == "ok" and p.max_dv_heavy <= level]
    return min(ok, key=lambda p: p.whole_median_s if whole else p.time_median_s, default=None)


def describe(p, whole=False) -> str:
    if p is None:
        return "none reached it"
    t = p.whole_median_s if whole else p.time_median_s
    lo, hi = (p.whole_min_s, p.whole_max_s) if whole else (p.time_min_s, p.time_max_s)
    par = "dt" if p.parameter == "dt_tau" else "rtol"
    return f"{par} {p.value:g}: {t:.3g} s ({lo:.3g}-{hi:.3g}), error {p.max_dv_heavy:.1e}"


def stability(points, method) -> str:
    ok = [p.value for p in points if p.method == method and p.status == "ok"]
    bad = [p for p in points if p.method == method and p.status != "ok"]
    if not bad:
        return f"all {method} steps ran (largest {max(ok, default=math.nan):g} tau)"
    first = min(bad, key=lambda p: p.value)
    return (f"largest ok {max([v for v in ok if v < first.value], default=math.nan):g} tau; "
            f"{first.value:g} tau failed ({first.reason})")


def readme(results, tau_end, repeats) -> str:
    m = machine_info()
    ref_name = "paper-homogeneous" if "paper-homogeneous" in results else next(iter(results))
    at = [p for p in results[ref_name].points if p.method == "lammps" and p.status == "ok"]
    p01 = min(at, key=lambda p: abs(p.value - 0.01)) if at else None
    extra = p01.whole_median_s - p01.time_median_s if p01 else math.nan
    extra_share = extra / p01.whole_median_s if p01 else math.nan
    lines = [
        "# Work-precision of LAMMPS and the reference solver",
        "",
        "Regenerate everything here with `python validation/work_precision/regenerate.py` (the benchmark of",
        f"one scene alone: `granlmp bench SCENE --tau-end {tau_end:g} --repeats {repeats} --out validation/work_precision`;",
        "the timestep check: `python validation/tolerance_check.py`, see [tolerance.md](tolerance.md)).",
        "",
        f"Machine: {m['nproc']} cores (`nproc`), {m['cpu_model']} (/proc/cpuinfo), Python {m['python']}, "
        f"{m['platform']}. The cores are shared with other work: timings are medians of {repeats} repeats "
        "in one process, with min-max.",
        "",
        f"Each scene runs to tau = {tau_end:g}, frames every 0.5 tau. Error: max |v - v_truth| / V0 over heavy "
        "beads and frames (also over all beads, and the peak transmitted force's relative error, in the CSV), "
        "against compiled RK4 at about 1/11600 of the scene's shortest contact time (0.000625 tau for the "
        "2D scenes); the plot's dotted line is that truth's own error, estimated from twice its step. "
        "LAMMPS time: the loop time (time-stepping and dump writing; solid line) and the whole `run_lammps` "
        "call (deck, library start-up, dump reading, series; dotted). Reference time: the solve to frames. "
        "Failed points (unstable, V0-sized errors, or lost atoms) are listed in each plot's title and CSV.",
        "",
    ]
    for name, r in results.items():
        pts = r.points
        lines += [f"## {name}", "", f"![{name}]({name}.png)", "",
                  f"Files: [{name}.csv]({name}.csv), [{name}.json]({name}.json). Shortest contact time "
                  f"{r.contact_time_tau:.3g} tau; truth RK4 dt {r.truth['dt_tau']:.3g} tau, its own error "
                  f"{r.truth['max_dv_heavy_of_twice_its_step']:.1e}.", "",
                  "| heavy-bead error | LAMMPS loop | LAMMPS whole run | RK4 | DOP853 | cheapest |",
                  "|---|---|---|---|---|---|"]
        for level in LEVELS:
            cands = {"LAMMPS (whole run)": cheapest(pts, "lammps", level, whole=True),
                     "RK4": cheapest(pts, "rk4", level), "DOP853": cheapest(pts, "dop853", level)}
            times = {k: (p.whole_median_s if k.startswith("LAMMPS") else p.time_median_s)
                     for k, p in cands.items() if p is not None}
            best = min(times, key=times.get) if times else "none"
            lines.append(f"| <= {level:g} | {describe(cheapest(pts, 'lammps', level))} | "
                         f"{describe(cands['LAMMPS (whole run)'], whole=True)} | {describe(cands['RK4'])} | "
                         f"{describe(cands['DOP853'])} | {best} |")
        lines += ["", f"Stability: LAMMPS {stability(pts, 'lammps')}; RK4 {stability(pts, 'rk4')}.", ""]
    lines += [
        "## Reading",
        "",
        "- The compiled reference RK4 is the cheapest way to any accuracy on these scenes, by one to two "
        "orders of magnitude against LAMMPS: its step costs a few microseconds for 59 beads and, at order "
        "about 2.5, it reaches 1e-6 V0 at a step of about 0.01 tau, where velocity Verlet (order 2) "
        "needs about 0.0005 tau on the 2D scenes. It is a reference for the equations of granlmp's "
        "scenes, not a DEM code: LAMMPS finds its own contacts and scales to large systems and to MPI.",
        f"- Among LAMMPS runs, the whole run adds an about fixed {extra:.2g} s to the loop (library start-up, "
        f"deck, dump reading, series; {extra_share:.0%} of the whole run at dt 0.01 on {ref_name}), so it "
        "matters at 1e-3 V0 and not at 1e-6 V0, where the loop dominates. Velocity Verlet's error falls "
        "exactly as dt^2 on every scene (the error constant "
        "column of the CSV is flat for dt up to 0.05 tau), which is what `granlmp run --tol` relies on.",
        "- DOP853 is the most expensive at equal accuracy: the Hertz force's 3/2 power makes the "
        "right-hand side non-smooth where contacts open and close, so the adaptive high-order method "
        "takes small steps there and its tolerance does not map to the error reached.",
        "- The 2D scenes' errors are 10-100 times the 1D chain's at equal dt to tau = 400: their light "
        "coupling beads rattle between four heavy beads after the first transit, and the error grows "
        "exponentially from then on (see tolerance.md and granlmp/physics/timestep.py).",
        "",
    ]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tau-end", type=float, default=400.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--presets", default=",".join(PRESETS), help="comma-separated presets (default: all three)")
    parser.add_argument("--out", type=Path, default=HERE, help="output directory (default: this one)")
    parser.add_argument("--skip-tolerance", action="store_true", help="do not run validation/tolerance_check.py")
    args = parser.parse_args()
    results = {}
    for name in [n.strip() for n in args.presets.split(",") if n.strip()]:
        result = run_bench(prepare(preset(name)), BenchConfig(tau_end=args.tau_end, repeats=args.repeats),
                           log=lambda m: print(m, file=sys.stderr, flush=True))
        write_outputs(result, args.out, stem=name)
        print("\n".join(summary_lines(result)), flush=True)
        results[name] = result
    (args.out / "README.md").write_text(readme(results, args.tau_end, args.repeats), encoding="utf-8")
    if not args.skip_tolerance:
        return subprocess.call([sys.executable, str(HERE.parent / "tolerance_check.py"), "--tau-end",
                                f"{args.tau_end:g}", "--repeats", str(args.repeats), "--out", str(args.out)])
    return 0


if __name__ == "__main__":
    sys.exit(main())

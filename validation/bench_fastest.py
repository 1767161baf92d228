"""A sweep of many paper-scene variants with ``engine = "fastest"``: wall time, where each point's time goes,
and each checked point's error against its own reference.

The sweep: ``--points`` variants (a side x side grid) of ``paper-heterogeneous``, V0_bar from 1e-4 to 5e-4
by Young's modulus from 180 to 230 GPa, to tau 400 with frames every 0.5 tau, at run.tol (default 1e-3,
chain beads), run by ``granlmp sweep ... --jobs J`` in a fresh process. Steps:

1. the sweep file is loaded here once (its engine fastest measured on its samples), to know the states;
2. ``granlmp sweep`` runs it in a fresh process (it loads and measures again, as a user's run does): the wall
   time from the command's start to its end, and the time it took to load and measure;
3. every result.json: the per-point stages (median and sum) and the engine that ran;
4. the summary table written again here, at the sweep's size;
5. ``--check`` points drawn at random (seed 0) from those that were not samples, each run again here and
   compared with its own RK4 reference (accuracy.reference_solution at REFERENCE_SHARE of tol): max |dv| / V0
   on the chain beads and on the heavy beads.

Writes validation/bench_fastest.md, and beside it figures/bench_fastest_peak_force.png (the peak force over
the grid).

    python validation/bench_fastest.py [--points 10000] [--jobs 2] [--check 12] [--keep-series]
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
STAGES = ("loop_s", "series_s", "write_s", "engine_other_s", "summary_s")
STAGE_TEXT = {"loop_s": "the engine's loop (solve)", "series_s": "the series from the frames",
              "write_s": "series.h5", "engine_other_s": "the rest of the engine's run (set-up, model checks)",
              "summary_s": "the summary", "records_s": "point.json, result.json, events (the rest)"}


#: The grid's ranges: V0_bar and the steel's Young's modulus (Pa), each from low to high in side steps.
V0_BAR = (1e-4, 5e-4)
YOUNGS_PA = (180e9, 230e9)


def sweep_text(side: int, tau_end: float, tol: float, keep_series: bool) -> str:
    v0 = [round(V0_BAR[0] + (V0_BAR[1] - V0_BAR[0]) * i / max(side - 1, 1), 9) for i in range(side)]
    e = [float(round(YOUNGS_PA[0] + (YOUNGS_PA[1] - YOUNGS_PA[0]) * i / max(side - 1, 1))) for i in range(side)]
    return (f'name = "fastest"\nbase = "paper-heterogeneous"\nengine = "fastest"\n'
            f'keep_series = {"true" if keep_series else "false"}\n'
            f'[run]\ntau_end = {tau_end}\ntol = {tol}\nframe_every_tau = 0.5\n'
            f'[[grid]]\nv0_bar = {v0}\n"materials.steel.youngs_modulus_pa" = {e}\n')


def check_points(sweep, samples: set[int], n: int, tol: float, work: Path) -> list[dict]:
    """Run ``n`` random non-sample points again (nothing kept in ``work``) and compare each with its own
    reference."""
    import warnings

    from granlmp.analysis.comparison import compare
    from granlmp.studies import accuracy
    from granlmp.studies.sweep.runner import run_state

    rng = random.Random(0)
    pool = [k for k in range(len(sweep.points)) if k not in samples]
    rows = []
    for k in sorted(rng.sample(pool, min(n, len(pool)))):
        state = sweep.points[k].state
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            series, settings, _ = run_state(state, work, False, keep_series=False)
            ref = accuracy.reference_solution(series.prepared, accuracy.frame_grid(settings), tol)
        c = compare(series, ref.series)
        rows.append({"point": k + 1, "parameters": sweep.points[k].parameters, "engine": series.engine,
                     "dt_tau": settings.dt_tau, "chain": c.max_dv_chain, "heavy": c.max_dv_heavy,
                     "reference_error": ref.error_estimate})
        print(f"  point {k + 1}: {series.engine} dt {settings.dt_tau:.4g}: chain beads {c.max_dv_chain:.2e}, "
              f"heavy {c.max_dv_heavy:.2e}", flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000, help="points (a square number)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--tau-end", type=float, default=400.0)
    parser.add_argument("--tol", type=float, default=1e-3)
    parser.add_argument("--check", type=int, default=12, help="points checked against their own reference")
    parser.add_argument("--keep-series", action="store_true", help="keep every point's series.h5")
    parser.add_argument("--out", type=Path, default=HERE / "bench_fastest.md")
    args = parser.parse_args()
    side = round(args.points ** 0.5)
    if side * side != args.points:
        raise SystemExit(f"--points must be a square number, got {args.points}")

    from granlmp.studies.sweep import load_sweep, plot_sweep, summary_rows, write_summary

    with tempfile.TemporaryDirectory(prefix="granlmp-bench-fastest-") as tmp:
        path = Path(tmp) / "fastest.toml"
        path.write_text(sweep_text(side, args.tau_end, args.tol, args.keep_series), encoding="utf-8")
        lines: list[str] = []
        start = time.perf_counter()
        sweep = load_sweep(path, log=lines.append)
        load_s = time.perf_counter() - start
        print("\n".join(lines), flush=True)
        out = Path(tmp) / "out"
        command = [sys.executable, "-m", "granlmp.cli", "sweep", str(path), "--out", str(out),
                   "--jobs", str(args.jobs), "--quiet"]
        start = time.perf_counter()
        done = subprocess.run(command, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - start
        print(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "", done.stdout.strip(), flush=True)
        results = [json.loads(p.read_text()) for p in (out / "points").glob("*/result.json")]
        if len(results) != len(sweep.points):
            raise SystemExit(f"expected {len(sweep.points)} finished points, found {len(results)}")
        disk = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
        start = time.perf_counter()
        write_summary(out)
        summary_s = time.perf_counter() - start
        start = time.perf_counter()
        figure = plot_sweep(out, "peak_force_n", "excitation.v0_bar", "materials.steel.youngs_modulus_pa",
                            path=args.out.parent / "figures" / f"{args.out.stem}_peak_force.png")
        plot_s = time.perf_counter() - start
        states = [row["state"] for row in summary_rows(out)[1]]
        if states.count("done") != len(sweep.points):
            raise SystemExit(f"the summary has {states.count('done')} points done of {len(sweep.points)}")
        # the sample points, as the choice picked them
        (positions, choice), = sweep.choices
        samples = {positions[k] for k in choice.samples}
        print(f"checking {args.check} points against their own reference", flush=True)
        checked = check_points(sweep, samples, args.check, args.tol, Path(tmp))
    for r in results:
        r["timings"]["records_s"] = r["run_time_s"] - sum(r["timings"][k] for k in STAGES
                                                          if not math.isnan(r["timings"][k]))
    sample_rows = []
    for n, k in enumerate(choice.samples):
        ratio = {c.engine: c.ratios[n][1] for c in choice.candidates}
        sample_rows.append({"point": positions[k] + 1, "parameters": sweep.points[positions[k]].parameters,
                            "hardness": choice.candidates[0].ratios[n][0], **ratio})
    write_report(args, lines, load_s, wall, results, disk, summary_s, checked, sample_rows,
                 (figure, plot_s))
    print(f"wrote {args.out}")


def write_report(args, lines, load_s, wall, results, disk, summary_s, checked, sample_rows, plot) -> None:
    from granlmp.machine import machine_text
    from granlmp.studies.accuracy import REFERENCE_SHARE
    from granlmp.studies.fastest import MARGIN

    n = len(results)
    engines = sorted({r["engine"] for r in results})
    run_sum = sum(r["run_time_s"] for r in results)
    per_point = statistics.median(r["run_time_s"] for r in results)
    worst = max(checked, key=lambda r: r["chain"]) if checked else None
    passed = sum(r["chain"] <= args.tol for r in checked)
    command = (f"python validation/bench_fastest.py --points {args.points} --jobs {args.jobs} --check {args.check}"
               + (f" --tau-end {args.tau_end:g}" if args.tau_end != 400.0 else "")
               + (f" --tol {args.tol:g}" if args.tol != 1e-3 else "") + (" --keep-series" if args.keep_series else ""))
    out = [
        f"# {n:,} points: a sweep with engine fastest",
        "",
        f"Written by `{command}`; {machine_text()}.",
        "",
        f"The sweep: {n} variants of `paper-heterogeneous` (V0_bar {V0_BAR[0]:g} to {V0_BAR[1]:g} by Young's "
        f"modulus {YOUNGS_PA[0] / 1e9:g} to {YOUNGS_PA[1] / 1e9:g} GPa), tau_end {args.tau_end:g}, frames every 0.5 tau, `engine = \"fastest\"` at run.tol {args.tol:g} "
        f"(max |dv| / V0 on the chain beads), keep_series = {'true' if args.keep_series else 'false'}, "
        f"run by `granlmp sweep FILE --out DIR --jobs {args.jobs}` in a fresh process.",
        "",
        "## Result",
        "",
        f"- **Wall time: {wall:.1f} s** for {n} points ({wall / 60:.2f} min), from the command's start to its "
        f"end: loading and validating the {n} points and measuring engine fastest ({load_s:.1f} s when done "
        "here, in this process), every point, the summary.",
        f"- **The engine that ran:** {', '.join(engines)}. The choice, as the sweep printed it:",
        "",
        *[f"  > {line}" for line in lines if line.startswith("engine fastest for")],
        "",
        f"- **Accuracy:** {passed} of {len(checked)} points drawn at random (not samples) meet tol on the "
        "chain beads against their own RK4 reference"
        + (f"; the worst is point {worst['point']} at {worst['chain']:.2e} V0 (table below)." if worst else "."),
        f"- **Per point:** median {per_point * 1e3:.1f} ms; the points' wall times sum to {run_sum:.1f} s, so "
        f"the {args.jobs} workers were busy {run_sum / args.jobs / wall * 100:.0f} % of the wall time.",
        f"- **Summary table** (summary.csv and summary.h5 of {n} points, written again here): {summary_s:.2f} s; "
        f"the figure below (`granlmp sweep --plot DIR --metric peak_force_n --x v0_bar --y "
        f"materials.steel.youngs_modulus_pa`): {plot[1]:.2f} s.",
        f"- **Disk:** {disk / 1e6:.1f} MB for the sweep directory.",
        "",
        "## Where a point's time goes",
        "",
        "From each point's result.json (`timings`): median over the points, and the sum over them.",
        "",
        "| stage | median (ms) | sum (s) | share |",
        "|---|---|---|---|",
    ]
    for k in STAGES + ("records_s",):
        values = [r["timings"][k] for r in results if not math.isnan(r["timings"][k])]
        if not values:
            continue
        out.append(f"| {STAGE_TEXT[k]} | {statistics.median(values) * 1e3:.2f} | {sum(values):.1f} | "
                   f"{sum(values) / run_sum * 100:.0f} % |")
    out.append(f"| **the point** | {per_point * 1e3:.2f} | {run_sum:.1f} | 100 % |")
    out += ["", f"![peak transmitted force of every point](figures/{plot[0].name})", "", "## The samples", "",
            "The points engine fastest measured (at the quantiles of hardness, the heavy-bead error model's "
            f"log C(T)): the largest dt / t_c that met tol / {MARGIN:g} on the chain beads, per method (t_c: the "
            "point's shortest contact time). Each other point takes its sample's, or the smaller of the two around "
            "it.", ""]
    out += _point_table(sample_rows, ("hardness", "RK4 dt / t_c", "Verlet dt / t_c", "RK4 / Verlet"),
                        lambda r: (f"{r['hardness']:.3g}", f"{r['rk4']:.3g}", f"{r['verlet']:.3g}",
                                   f"{r['rk4'] / r['verlet']:.1f}"))
    out += ["", "## The checked points", "",
            "Each run again here with its state point, and compared with RK4 on its frames at a dt whose own "
            f"Richardson estimate is {REFERENCE_SHARE:g} of tol (`accuracy.reference_solution`).", ""]
    out += _point_table(checked, ("engine", "dt (tau)", "chain beads", "heavy beads", "reference's estimate"),
                        lambda r: (r["engine"], f"{r['dt_tau']:.4g}", f"{r['chain']:.2e}", f"{r['heavy']:.2e}",
                                   f"{r['reference_error']:.1e}"))
    args.out.write_text("\n".join(out) + "\n", encoding="utf-8")


def _point_table(rows: list[dict], heads: tuple[str, ...], cells) -> list[str]:
    """A table of points (their number, V0_bar, E) and ``heads``, each row's own cells from ``cells(row)``."""
    lines = ["| point | V0_bar | E (Pa) | " + " | ".join(heads) + " |", "|---" * (3 + len(heads)) + "|"]
    for r in rows:
        prm = r["parameters"]
        lines.append(f"| {r['point']} | {prm['excitation.v0_bar']:.4g} | {prm['materials.steel.youngs_modulus_pa']:.4g} | "
                     + " | ".join(cells(r)) + " |")
    return lines


if __name__ == "__main__":
    main()

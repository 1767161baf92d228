"""Overhead of a sweep: the whole ``granlmp sweep`` process against its points' bare LAMMPS loops.

A sweep of N variants of the paper's homogeneous system (V0_bar x Young's
modulus, tau_end 400, dt 0.01 tau) runs with ``--jobs J`` in a fresh
process. The ideal is the sum of the points' LAMMPS loop times
(``loop_time_s`` of each series) over J; the ratio of the measured wall time
to it is the overhead factor. The points' own wall times (``run_time_s``:
deck, LAMMPS, dump reading, series.h5, analysis) split the overhead into the
per-run pipeline and the sweep machinery (process start, workers,
scheduling, summary). Then bare ``lmp -in`` runs every point's deck, J at a
time on the same cores, and the sweep's wall time is set against that too.
Writes validation/bench_sweep.md.

    python validation/bench_sweep.py [--points 64] [--jobs 2] [--frame-every 0.5 2.0]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from granlmp.machine import machine_text

HERE = Path(__file__).parent


def sweep_text(n_points: int, tau_end: float, frame_every: float) -> str:
    side = int(round(n_points ** 0.5))
    if side * side != n_points:
        raise SystemExit(f"--points must be a square number (a side x side grid), got {n_points}")
    v0 = [round(1e-4 * (1 + 0.25 * i), 6) for i in range(side)]
    e = [round(180e9 + 5e9 * i) for i in range(side)]
    return (f'name = "bench"\nbase = "paper-homogeneous"\n[run]\ntau_end = {tau_end}\ndt_tau = 0.01\n'
            f'frame_every_tau = {frame_every}\n[[grid]]\nv0_bar = {v0}\n'
            f'"materials.steel.youngs_modulus_pa" = {[float(x) for x in e]}\n')


def measure(n_points: int, jobs: int, tau_end: float, frame_every: float, work: Path) -> dict:
    sweep = work / f"bench-{frame_every:g}.toml"
    sweep.write_text(sweep_text(n_points, tau_end, frame_every), encoding="utf-8")
    out = work / f"out-{frame_every:g}"
    command = [sys.executable, "-m", "granlmp.cli", "sweep", str(sweep), "--out", str(out),
               "--jobs", str(jobs), "--quiet"]
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - start
    results = [json.loads(p.read_text()) for p in (out / "points").glob("*/result.json")]
    if len(results) != n_points:
        raise SystemExit(f"expected {n_points} finished points, found {len(results)}")
    loop = sum(r["loop_time_s"] for r in results)
    run = sum(r["run_time_s"] for r in results)
    bare = bare_lmp_wall(out, jobs, work / f"bare-{frame_every:g}")
    return {"frame_every": frame_every, "points": n_points, "jobs": jobs, "wall_s": wall, "sum_loop_s": loop,
            "sum_run_s": run, "ideal_s": loop / jobs, "ratio": wall / (loop / jobs),
            "pipeline_ratio": run / loop, "machinery_ratio": wall / (run / jobs),
            "frames": results[0]["n_frames"], "bare_s": bare, "bare_ratio": wall / bare}


def bare_lmp_wall(out: Path, jobs: int, work: Path) -> float:
    """Wall time of bare ``lmp -in`` on every point's deck, ``jobs`` at a time (each in a copy of its deck
    directory, as the sweep's points wrote them: binary dumps), after the sweep, on the same cores."""
    from concurrent.futures import ThreadPoolExecutor

    from granlmp.engines.lammps.contract import INPUT_FILE

    points = [point for point in sorted((out / "points").iterdir()) if point.is_dir()]
    decks = []
    for point in points:
        if (point / INPUT_FILE).is_file():
            copy = work / point.name
            shutil.copytree(point, copy, ignore=shutil.ignore_patterns("series.h5", "*.json", "log.lammps"))
            decks.append(copy)
    if len(decks) != len(points):
        raise SystemExit(f"{len(points) - len(decks)} point(s) of {out} kept no deck ({INPUT_FILE}) to run bare")
    lmp = str(Path(sys.executable).parent / "lmp") if (Path(sys.executable).parent / "lmp").is_file() else "lmp"

    def run(directory: Path) -> None:
        subprocess.run([lmp, "-in", INPUT_FILE, "-log", "none", "-screen", "none"], cwd=directory, check=True,
                       capture_output=True)

    start = time.perf_counter()
    with ThreadPoolExecutor(jobs) as pool:
        list(pool.map(run, decks))
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=64)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--tau-end", type=float, default=400.0)
    parser.add_argument("--frame-every", type=float, nargs="+", default=[0.5, 2.0])
    parser.add_argument("--out", type=Path, default=HERE / "bench_sweep.md")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="granlmp-bench-sweep-") as tmp:
        rows = [measure(args.points, args.jobs, args.tau_end, f, Path(tmp)) for f in args.frame_every]
    for r in rows:
        print(f"frame every {r['frame_every']:g} tau ({r['frames']} frames): wall {r['wall_s']:.1f} s, "
              f"ideal {r['ideal_s']:.1f} s (sum of loops {r['sum_loop_s']:.1f} s / {r['jobs']}): "
              f"ratio {r['ratio']:.2f}x (per-run pipeline {r['pipeline_ratio']:.2f}x, "
              f"sweep machinery {r['machinery_ratio']:.2f}x); bare lmp on every deck, {r['jobs']} at a time: "
              f"{r['bare_s']:.1f} s, ratio {r['bare_ratio']:.2f}x")
    write_report(args, rows)
    print(f"wrote {args.out}")


def write_report(args, rows: list[dict]) -> None:
    lines = [
        "# Sweep overhead",
        "",
        "Generated by `python validation/bench_sweep.py "
        f"--points {args.points} --jobs {args.jobs} --frame-every {' '.join(f'{f:g}' for f in args.frame_every)}`.",
        "",
        f"Machine: {machine_text()}.",
        "",
        f"The sweep: {args.points} variants of `paper-homogeneous` (V0_bar x Young's modulus), "
        f"tau_end {args.tau_end:g}, dt 0.01 tau, run by `granlmp sweep ... --jobs {args.jobs}` in a fresh "
        "process (start-up, worker start, every point, the summary table). Ideal: the sum of the points' "
        f"LAMMPS loop times (`loop_time_s`) / {args.jobs}. Per-run pipeline: the sum of the points' own wall "
        "times (`run_time_s`: deck, LAMMPS, dump reading, series.h5, analysis) over the sum of their loops. "
        "Sweep machinery: the process's wall time over the sum of the points' wall times / jobs.",
        "",
        "Bare lmp: after the sweep, `lmp -in` on every point's deck (in a copy of its directory, binary dump "
        f"as the sweep wrote it), {args.jobs} at a time on the same cores: the wall time, and the sweep's over it.",
        "",
        "| frame interval (tau) | frames | wall (s) | ideal (s) | **ratio to ideal** | per-run pipeline | sweep machinery "
        "| bare lmp (s) | **ratio to bare lmp** |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['frame_every']:g} | {r['frames']} | {r['wall_s']:.1f} | {r['ideal_s']:.1f} | "
                     f"**{r['ratio']:.2f}x** | {r['pipeline_ratio']:.2f}x | {r['machinery_ratio']:.2f}x | "
                     f"{r['bare_s']:.1f} | **{r['bare_ratio']:.2f}x** |")
    from granlmp.engines.lammps.engine import FOLLOW_MIN_NUMBERS

    faster = all(r["bare_ratio"] < 1 for r in rows)
    bare = ("Against bare `lmp -in`, the sweep is faster" if faster else
            "Against bare `lmp -in`, the sweep is not faster at every frame interval (the table)")
    lines += ["", ANALYSIS.replace("{bare_sentence}", bare).replace(
        "{follow_min_millions}", f"{FOLLOW_MIN_NUMBERS / 1e6:g}")]
    args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")


#: From the stages of one paper-homogeneous point (tau_end 400, frames every 0.5 tau) on this machine
#: (validation/overhead.py) and side-by-side measurements of each change.
ANALYSIS = """## Where the overhead goes, and what was done

The table above splits the ratio into the per-run pipeline (the points' own
wall times over their loops) and the sweep machinery (one process, workers
forked once that each load LAMMPS once, results as small JSON files, the
summary table). {bare_sentence}: every `lmp`
process starts LAMMPS, reads its data file and sets up, which a worker does
once. What was done to the pipeline, each change measured side by side with
the code before it, with series arrays bit-identical (the figures of each
stage today: validation/overhead.md, `python validation/overhead.py`):

- reading the text dump: the atom lines of many frames go to one
  `np.loadtxt` call (`granlmp/io/dump/text.py`);
- rendering the deck: the Jinja2 environment and templates are compiled
  once per process (`granlmp/engines/lammps/deck.py`);
- the series from the dump: contact energies a block of frames at a time,
  `np.take`, no `np.add.at`, and only the near pairs the beads' moves could
  close are searched for unmodelled contacts (`granlmp/physics/energies.py`);
- series.h5: its dimension scales are attached through the handles of the
  datasets just written, not looked up by name (`granlmp/io/series.py`); a
  point's series is far below `COMPRESS_ABOVE_BYTES`, so it is written plain
  (validation/series_compression.md);
- sweep points write their dump in LAMMPS's binary format (the dump is
  deleted once series.h5 is written, so nobody reads its text): the same
  doubles, with no `%.17g` formatting inside the LAMMPS loop and no parsing
  after it (tests/test_lammps.py checks the series are bit-identical); a
  serial run's binary dump is an array of equal records and is read through
  one memory map.

Parsing the dump in a thread while LAMMPS runs (`granlmp/io/dump/follower.py`
`DumpFollower`) is not used for sweep points: their dumps are small (under
{follow_min_millions} million numbers), and with --jobs equal to the cores there is no core for
the thread.
"""


if __name__ == "__main__":
    main()

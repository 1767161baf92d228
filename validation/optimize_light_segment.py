"""Where should the light segment sit, and how light should it be? ``granlmp optimize`` against a grid.

The study is validation/optimize_light_segment.toml: the paper's heterogeneous channel with the light segment
starting after a heavy beads (1 to 11) and light radius R3 / R1 in [0.3, 0.8], the peak force on the far wall
minimized with optuna's TPE. The grid covers the same space: a in 1, 3, ..., 11 by R3 / R1 in 0.3, 0.4, ...,
0.8 (36 points, the study's budget), run as a sweep of the study's base, engine and run settings.

Writes validation/optimize_light_segment.md and validation/figures/optimize_light_segment.png.

    python validation/optimize_light_segment.py [--trials 36] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
STUDY_FILE = HERE / "optimize_light_segment.toml"
STARTS = [1, 3, 5, 7, 9, 11]
RATIOS = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8]


def grid_sweep(study) -> dict:
    """The grid over the study's space, with its base, engine and run settings (the layouts of the base)."""
    from granlmp.studies.sweep import sweep_from_dict

    segments = json.loads(sweep_from_dict(dict(study.sweep_data)).points[0].state_json)["scene"]["layout"]["segments"]
    layouts = {}
    for a in STARTS:
        params = study.parameters({"layout.segments.0.count": a})
        layout = [dict(s) for s in segments]
        for n in (0, 2):
            layout[n]["count"] = params[f"layout.segments.{n}.count"]
        layouts[f"a={a}"] = layout
    return dict(study.sweep_data, name="grid",
                grid=[{"kinds.light.radius_over_r1": RATIOS, "layout.segments": layouts}])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=36)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=HERE / "optimize_light_segment.md")
    args = parser.parse_args()

    from dataclasses import replace

    from granlmp.studies.optimize import load_study, run_optimize
    from granlmp.studies.sweep import run_sweep, summary_rows, sweep_from_dict

    study = replace(load_study(STUDY_FILE), trials=args.trials)
    quiet = lambda message: None  # noqa: E731
    with tempfile.TemporaryDirectory(prefix="granlmp-optimize-") as tmp:
        start = time.perf_counter()
        run_sweep(sweep_from_dict(grid_sweep(study)), Path(tmp) / "grid", jobs=args.jobs, progress=False,
                  log=quiet)
        grid_s = time.perf_counter() - start
        _, rows = summary_rows(Path(tmp) / "grid")
        grid = [r for r in rows if r["state"] == "done"]
        best_grid = min(grid, key=lambda r: r["peak_force_n"])
        start = time.perf_counter()
        report = run_optimize(study, Path(tmp) / "study", jobs=args.jobs, progress=False, log=quiet)
        study_s = time.perf_counter() - start
        history = Path(tmp) / "study" / "plots" / "optimize-history.png"
        (HERE / "figures").mkdir(exist_ok=True)
        shutil.copyfile(history, HERE / "figures" / "optimize_light_segment.png")
        best = json.loads((Path(tmp) / "study" / "optimize.json").read_text())
    # the first trial (by number) at or below the grid's best, if any
    reached = next((number + 1 for number, value in report.history if value <= best_grid["peak_force_n"]), None)
    write_report(args, study, grid, best_grid, grid_s, report, best, study_s, reached)
    print(f"grid best {best_grid['peak_force_n']:.4g} N at {best_grid['layout.segments']}, R3/R1 "
          f"{best_grid['kinds.light.radius_over_r1']}; optimizer best {best['value']:.4g} N at {best['parameters']}")
    print(f"wrote {args.out}")


def write_report(args, study, grid, best_grid, grid_s, report, best, study_s, reached) -> None:
    from granlmp.machine import machine_text
    from granlmp.studies.sweep import sweep_from_dict
    from granlmp.studies.sweep.summary import metric_label

    p = best["parameters"]
    a = p["layout.segments.0.count"]
    run = study.sweep_data["run"]
    v0_bar = sweep_from_dict(dict(study.sweep_data)).points[0].state["scene"]["excitation"]["v0_bar"]
    space = {d.path: d for d in study.space}
    starts, ratios = space["layout.segments.0.count"], space["kinds.light.radius_over_r1"]
    lines = [
        "# The light segment that transmits the least force: granlmp optimize against a grid",
        "",
        f"Written by `python validation/optimize_light_segment.py --trials {args.trials} --jobs {args.jobs}`; "
        f"{machine_text()}.",
        "",
        "The paper's heterogeneous channel, per chain from the struck end: a heavy beads with coupling beads, "
        "6 light beads of radius R3, 12 - a heavy beads, 5 heavy beads with coupling beads (23 beads; the "
        f"paper has a = 7, R3 = R1 / 2). V0_bar {v0_bar:g}, tau 0 to {run['tau_end']:g}, reference "
        f"{study.sweep_data['engine'].upper()} at dt {run['dt_tau']:g} tau. Metric: the "
        f"{metric_label(study.metric)}, {study.direction}d. The study: `validation/optimize_light_segment.toml`; the "
        "grid: the same base, engine and run settings over the same space (`validation/optimize_light_segment.py`).",
        "",
        "| search | points run | wall (s) | best peak force (N) | a | R3 / R1 |",
        "|---|---|---|---|---|---|",
        f"| grid: a in {', '.join(map(str, STARTS))} by R3 / R1 in {', '.join(map(str, RATIOS))} | {len(grid)} | "
        f"{grid_s:.1f} | {best_grid['peak_force_n']:.4g} | {best_grid['layout.segments']} | "
        f"{best_grid['kinds.light.radius_over_r1']} |",
        f"| `granlmp optimize` (TPE, seed {study.seed}, a in {starts.low:g}..{starts.high:g}, R3 / R1 in "
        f"[{ratios.low:g}, {ratios.high:g}]) | {report.trials} | {study_s:.1f} | "
        f"{best['value']:.4g} | a={a} | {p['kinds.light.radius_over_r1']:.3f} |",
        "",
        (f"The optimizer's best is {(1 - best['value'] / best_grid['peak_force_n']) * 100:+.1f} % below the "
         f"grid's best" if best["value"] <= best_grid["peak_force_n"] else
         f"The optimizer's best is {(best['value'] / best_grid['peak_force_n'] - 1) * 100:.1f} % above the "
         "grid's best") + (f"; trial {reached} was the first at or below the grid's "
                           f"best." if reached else "; no trial reached the grid's best."),
        "",
        _where_best(best_grid),
        "",
        "![every trial's peak force and the best so far](figures/optimize_light_segment.png)",
        "",
        f"The grid's {len(grid)} points (peak force, N):",
        "",
        "| a \\ R3 / R1 | " + " | ".join(map(str, RATIOS)) + " |",
        "|---|" + "---|" * len(RATIOS),
    ]
    for start in STARTS:
        cells = []
        for r in RATIOS:
            row = next(g for g in grid if g["layout.segments"] == f"a={start}"
                       and abs(g["kinds.light.radius_over_r1"] - r) < 1e-12)
            cells.append(f"{row['peak_force_n']:.4g}")
        lines.append(f"| {start} | " + " | ".join(cells) + " |")
    args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _where_best(best_grid) -> str:
    """Whether the grid's best is inside the space or on its edge (then a search can at most match it)."""
    a = int(best_grid["layout.segments"].split("=")[1])
    r = best_grid["kinds.light.radius_over_r1"]
    edges = []
    if a in (min(STARTS), max(STARTS)):
        edges.append(f"a = {a}, the {'latest' if a == max(STARTS) else 'earliest'} start")
    if r in (min(RATIOS), max(RATIOS)):
        edges.append(f"R3 / R1 = {r:g}, the {'lightest' if r == min(RATIOS) else 'heaviest'} beads")
    if not edges:
        return "The grid's best lies inside the space."
    return (f"The grid's best lies on the edge of the space ({'; '.join(edges)} allowed): the grid holds that "
            "point exactly, so it is the best a search can match there, and the optimizer's continuous R3 / R1 "
            "can only approach it from inside.")


if __name__ == "__main__":
    main()

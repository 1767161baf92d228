"""A sweep: the light beads' radius against the impact speed, on the paper's heterogeneous channel.

Twelve points (R3 / R1 = 0.3 to 0.8 by V0_bar = 1e-4 and 1e-3) run in parallel worker processes with
engine "fastest" (the cheapest engine that meets 1e-3 V0 on the chain beads, measured on a few of the points),
keeping each point's summary only. Then the summary table (summary.csv, summary.h5) and two figures: the
peak force on the far wall against R3 / R1, a line per V0_bar, and as a heat map.

    python examples/03_sweep.py [--out runs/examples/sweep] [--tau-end 400] [--jobs 2]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from granlmp.studies import sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/examples/sweep"))
    parser.add_argument("--tau-end", type=float, default=400.0)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    plan = sweep.sweep_from_dict({
        "name": "light-radius", "base": "paper-heterogeneous", "engine": "fastest", "keep_series": False,
        "run": {"tau_end": args.tau_end, "tol": 1e-3, "frame_every_tau": 0.5},
        "grid": [{"kinds.light.radius_over_r1": [0.3, 0.4, 0.5, 0.6, 0.7, 0.8], "v0_bar": [1e-4, 1e-3]}],
    }, log=print)
    report = sweep.run_sweep(plan, args.out, jobs=args.jobs, progress=False, log=print)
    print(report.text())
    with open(args.out / sweep.SUMMARY_CSV, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    print(f"{'R3 / R1':>8} {'V0_bar':>8} {'engine':>15} {'peak force (N)':>15}")
    for row in rows:
        print(f"{row['kinds.light.radius_over_r1']:>8} {row['excitation.v0_bar']:>8} {row['engine']:>15} "
              f"{float(row['peak_force_n']):>15.4g}")
    for y in (None, "excitation.v0_bar"):
        print("figure:", sweep.plot_sweep(args.out, "peak_force_n", "kinds.light.radius_over_r1", y))


if __name__ == "__main__":
    main()

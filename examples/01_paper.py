"""Reproduce the paper (Wang et al. 2023): its two channels run in LAMMPS, their figures and numbers.

The homogeneous channel (2 x 20 steel beads, coupled throughout) and the heterogeneous one (a segment of
six light beads of R1 / 2 in each chain), struck at V0_bar = 1e-4, tau 0 to 400. For each: the run (its dt
chosen for the default tolerance, 1e-3 V0 on the chain beads, and checked against the reference), the
paper's figures (velocities, peak velocities along the chains, bead x time maps, energies, the transmitted
force), the arrangement to scale, and the summary quantities.

    python examples/01_paper.py [--out runs/examples/paper] [--tau-end 400]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import granlmp
from granlmp import plots
from granlmp.analysis import summarize
from granlmp.studies import accuracy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/examples/paper"))
    parser.add_argument("--tau-end", type=float, default=400.0, help="duration in tau (default 400, the paper's)")
    args = parser.parse_args()
    for name in ("paper-homogeneous", "paper-heterogeneous"):
        scene = granlmp.preset(name)
        p = granlmp.prepare(scene)
        run_dir = args.out / name
        # as `granlmp run` does without --dt: dt for the default tolerance (1e-3 V0 on the chain beads up to the
        # run's horizon), and the run checked against the reference (its numbers go into series.h5's attributes)
        plan = accuracy.plan_run(p, granlmp.RunSettings(tau_end=args.tau_end), dt_given=False)
        series, plan = accuracy.run_checked(plan, run_dir, force=True)
        print(f"{name}: dt {plan.settings.dt_tau:.4g} tau, {plan.how}")
        print("\n".join(f"  {line}" for line in plan.check_lines))
        figures = plots.plot_series(series, run_dir / "figures")
        plots.layout(scene, run_dir / "figures" / "layout.png")
        print(summarize(series).text())
        print(f"  figures: {len(figures)} in {run_dir / 'figures'}")


if __name__ == "__main__":
    main()

"""DEM against the reference: one scene in LAMMPS and in the in-repo ODE solver, compared in numbers and plots.

The paper's heterogeneous channel at V0_bar = 1e-3 (ten times the paper's impact), LAMMPS at a dt measured
for 1e-3 V0 on the chain beads, against DOP853 at rtol 1e-10 (its error far below LAMMPS's). Printed: the
largest velocity difference over the chain beads and over the coupling beads, the peak-force error and the
pulse's arrival shift; drawn: the velocities of three beads of both runs, overlaid.

    python examples/04_dem_vs_reference.py [--out runs/examples/compare] [--tau-end 400]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import granlmp
from granlmp import plots
from granlmp.analysis import compare
from granlmp.studies import accuracy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/examples/compare"))
    parser.add_argument("--tau-end", type=float, default=400.0)
    args = parser.parse_args()
    scene = granlmp.paper_heterogeneous(v0_bar=1e-3)
    p = granlmp.prepare(scene)
    # dt for 1e-3 V0 on the chain beads up to the horizon, and the run checked, as `granlmp run` does without --dt
    plan = accuracy.plan_run(p, granlmp.RunSettings(tau_end=args.tau_end), dt_given=False)
    dem, plan = accuracy.run_checked(plan, args.out / "lammps", force=True)
    # the reference on the LAMMPS run's frames: the same frame interval and duration
    ref_settings = granlmp.RunSettings(dt_tau=0.01, tau_end=float(dem.tau[-1]),
                                       frame_every_tau=float(dem.tau[1] - dem.tau[0]))
    reference = granlmp.get_engine("dop853").run(p, args.out / "dop853", ref_settings, force=True, rtol=1e-10)
    result = compare(dem, reference)
    print(result.text())   # past the horizon the two part whatever their accuracy: see its line
    figure = plots.overlay(dem, reference, [(1, 1), (1, 10), (2, 20)], args.out / "overlay.png")
    print(f"LAMMPS dt {plan.settings.dt_tau:.4g} tau ({plan.how}); overlay: {figure}")


if __name__ == "__main__":
    main()

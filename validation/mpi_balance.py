"""Why and how much the MPI decks balance the ranks' work; writes validation/mpi_balance.md.

The 40,001-bead coupled chains (2,000 steps, two frames), serial `lmp -in in.granlmp`, and on 2 ranks
(`mpiexec -n 2 lmp`) with LAMMPS's even split (the serial deck) and with granlmp's weighted balance (the
deck `render_deck(..., n_ranks=2)` writes), alternating; median (min-max) of LAMMPS's own timings.

    python validation/mpi_balance.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from granlmp import RunSettings, prepare, render_deck, two_chain
from granlmp.engines.lammps.balance import TOUCHING_PAIR_COST, touching_pairs
from granlmp.engines.lammps.contract import INPUT_FILE
from granlmp.engines.lammps.library import mpi_launcher
from granlmp.machine import machine_text

HERE = Path(__file__).parent

def timings(log: Path) -> dict[str, float]:
    text = log.read_text()
    out = {"loop": float(re.findall(r"Loop time of (\S+)", text)[-1])}
    for row in ("Pair", "Comm", "Modify"):
        cells = re.findall(rf"^{row}\s*\|\s*(\S+)\s*\|\s*(\S+)\s*\|\s*(\S+)", text, re.M)[-1]
        out[f"{row} min"], out[f"{row} max"] = float(cells[0]), float(cells[2])
    return out

def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    mpiexec, lmp = mpi_launcher()
    scene = two_chain([("heavy", 13334, True)], v0_bar=1e-4, name="coupled-13334")
    p = prepare(scene)  # once: the network, the pair test and both decks use it
    settings = RunSettings(dt_tau=0.01, tau_end=20.0, frame_every_tau=20.0)
    # the pairs LAMMPS takes as touching at t = 0, in each half of the box
    net, x = p.network, p.position[:, 0]
    left = x[net.pair_i] < 0.5 * (x.min() + x.max())
    pair_touch = touching_pairs(p)
    runs = {"serial": [], "2 ranks, even split": [], "2 ranks, weighted balance (granlmp's MPI deck)": []}
    with tempfile.TemporaryDirectory(prefix="mpi-balance-") as tmp:
        serial = render_deck(p, settings).write(Path(tmp) / "serial")
        balanced = render_deck(p, settings, n_ranks=2).write(Path(tmp) / "balanced")
        commands = {"serial": ([lmp, "-in", INPUT_FILE], serial),
                    "2 ranks, even split": ([mpiexec, "-n", "2", lmp, "-in", INPUT_FILE], serial),
                    "2 ranks, weighted balance (granlmp's MPI deck)": ([mpiexec, "-n", "2", lmp, "-in", INPUT_FILE],
                                                                       balanced)}
        for _ in range(args.repeat):
            for name, (cmd, cwd) in commands.items():
                subprocess.run(cmd, cwd=cwd, check=True, capture_output=True)
                runs[name].append(timings(cwd / "log.lammps"))
                print(name, runs[name][-1], flush=True)

    def cell(values):
        return f"{statistics.median(values):.3g} ({min(values):.3g}-{max(values):.3g})"

    keys = list(runs["serial"][0])
    serial_loop = statistics.median(r["loop"] for r in runs["serial"])
    lines = [
        "# Balancing the MPI ranks' work", "",
        f"Machine: {machine_text()}. Regenerate with `python validation/mpi_balance.py --repeat {args.repeat}`.", "",
        f"{p.n_beads} beads (two coupled chains of 13,334 heavy beads), 2,000 steps, two frames; LAMMPS's "
        "timings (s), median (min-max) of the runs, alternating. Min and max are over the ranks.", "",
        "Pairs that LAMMPS takes as touching at t = 0 (distance below the sum of the radii, so a full force "
        f"evaluation; the beads are placed in exact contact, so rounding decides): {int(pair_touch[left].sum())} "
        f"of {int(left.sum())} in the left half of the box, {int(pair_touch[~left].sum())} of {int((~left).sum())} "
        f"in the right. granlmp's MPI decks weigh each bead 1 + {TOUCHING_PAIR_COST} per half of such a pair "
        "(`bead_costs`, granlmp/engines/lammps/balance.py) and run `balance 1.0 shift x 20 1.0 weight var cost` "
        "before the run.", "",
        "| run | " + " | ".join(keys) + " | speed-up |", "|---|" + "---|" * (len(keys) + 1),
    ]
    for name, rs in runs.items():
        loop = statistics.median(r["loop"] for r in rs)
        lines.append(f"| {name} | " + " | ".join(cell([r[k] for r in rs]) for k in keys)
                     + f" | {serial_loop / loop:.2f} |")
    (HERE / "mpi_balance.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {HERE / 'mpi_balance.md'}")
    return 0

if __name__ == "__main__":
    sys.exit(main())

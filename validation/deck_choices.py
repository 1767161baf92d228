"""Measure each deck choice with LAMMPS's own timing breakdown; writes validation/deck_choices.md.

Each variant is the deck granlmp renders with one choice undone (text edits of
in.granlmp), run with `lmp -in in.granlmp` in its own directory; the variants
run interleaved, several times, and the table gives the median (min-max) of
the "MPI task timing breakdown" sections of log.lammps. Every variant's dump
is compared with the current deck's: the choices must not change the result.

    python validation/deck_choices.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from granlmp import RunSettings, chain_1d, prepare, preset, render_deck, two_chain
from granlmp.engines.lammps.contract import INPUT_FILE
from granlmp.io.dump import read_dump

HERE = Path(__file__).parent
# this Python's lmp first: a PATH entry (a pyenv shim) may belong to another environment
LMP = str(Path(sys.executable).with_name("lmp")) if Path(sys.executable).with_name("lmp").is_file() \
    else (shutil.which("lmp") or "lmp")
SECTIONS = ("Pair", "Neigh", "Comm", "Output", "Modify", "Other")


def granular_pairs(text: str) -> str:
    """pair_style granular hertz/material instead of gran/hertz/history (the paper scenes are steel)."""
    return re.sub(r"pair_style      gran/hertz/history .*\npair_coeff      \* \*\n",
                  "pair_style      granular\npair_coeff      1 1 hertz/material 193000000000.0 0.0 0.3 "
                  "tangential linear_nohistory 0.0 0.0\n", text)


def walls_on_all(text: str) -> str:
    """Every wall fix on every bead (no groups of the beads that can reach a wall)."""
    text = re.sub(r"group           near_\S+ id .*\n", "", text)
    return re.sub(r"(fix             wall_\S+ )near_\S+", r"\1all", text)


def dump_xyz(text: str) -> str:
    """x y z in the dump, as MDAnalysis's DumpReader requires."""
    return text.replace("${dump_file} id vx", "${dump_file} id x y z vx")


def check_every_step(text: str) -> str:
    return re.sub(r"neigh_modify    delay 0 every \d+ check yes", "neigh_modify    delay 0 every 1 check yes", text)


def with_enforce2d(text: str) -> str:
    """fix enforce2d after fix nve, as 2D decks usually have it."""
    return text.replace("fix             integrate all nve\n",
                        "fix             integrate all nve\nfix             plane all enforce2d\n")


def no_dump(text: str) -> str:
    return re.sub(r"\ndump(_modify)? .*", "", text)


def breakdown(log: Path) -> dict[str, float]:
    text = log.read_text()
    section = text.rsplit("MPI task timing breakdown:", 1)[1].splitlines()[3:9]
    out = {line.split("|")[0].strip(): float(line.split("|")[2]) for line in section}
    out["Loop"] = float(re.findall(r"Loop time of (\S+)", text)[-1])
    return out


def variants(text: str) -> dict[str, str]:
    full = with_enforce2d(text)
    before = check_every_step(dump_xyz(walls_on_all(granular_pairs(full))))
    return {
        "before (granular pairs, walls on all beads, x y z dumped, check every step, enforce2d)": before,
        "+ gran/hertz/history pairs": check_every_step(dump_xyz(walls_on_all(full))),
        "+ wall fixes on the beads that can reach them": check_every_step(dump_xyz(full)),
        "+ dump without x y z": check_every_step(full),
        "+ neighbour check every N steps": full,
        "+ no fix enforce2d (= granlmp's deck)": text,
        "(granlmp's deck without any dump, for scale)": no_dump(text),
    }


def measure(label, scene, settings, repeat, work: Path) -> list[str]:
    p = prepare(scene)
    deck = render_deck(p, settings)
    runs = variants(deck.files[INPUT_FILE])
    times: dict[str, list[dict]] = {name: [] for name in runs}
    for _ in range(repeat):
        for n, (name, text) in enumerate(runs.items()):
            d = work / f"{label}-{n}"
            shutil.rmtree(d, ignore_errors=True)
            dataclasses.replace(deck, files={**deck.files, INPUT_FILE: text}).write(d)
            # lmp -in in.granlmp in the deck's directory: the deck's ${data_file} and ${dump_file} default to
            # the file names there
            subprocess.run([LMP, "-in", INPUT_FILE], cwd=d, check=True, capture_output=True)
            times[name].append(breakdown(d / "log.lammps"))
    # the choices change no number of the dump
    ref = read_dump(work / f"{label}-{len(runs) - 2}" / deck.dump_file, deck.dump_columns)
    worst = 0.0
    for n in range(len(runs) - 2):
        other = read_dump(work / f"{label}-{n}" / deck.dump_file, deck.dump_columns)
        for c in deck.dump_columns:
            scale = max(np.abs(ref.columns[c]).max(), 1e-300)
            worst = max(worst, float(np.abs(other.columns[c] - ref.columns[c]).max() / scale))
    lines = [f"### {label}: {p.n_beads} beads, {deck.n_steps} steps, "
             f"{deck.n_steps // deck.frame_stride + 1} frames, {repeat} runs each",
             "", "| deck | Loop (s) | " + " | ".join(SECTIONS) + " |", "|---|---|" + "---|" * len(SECTIONS)]
    for name, runs_ in times.items():
        cells = []
        for key in ("Loop",) + SECTIONS:
            v = [r[key] for r in runs_]
            cells.append(f"{statistics.median(v):.3g} ({min(v):.3g}-{max(v):.3g})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", f"Largest difference of any dumped column against granlmp's deck, relative to the column's "
                  f"largest value: {worst:.2g}.", ""]
    print("\n".join(lines), flush=True)
    return lines


def machine() -> str:
    from granlmp.machine import machine_text

    return machine_text()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "deck_choices.md"))
    args = parser.parse_args()
    lammps_version = subprocess.run([LMP, "-h"], capture_output=True, text=True).stdout.splitlines()[1].strip()
    body = []
    with tempfile.TemporaryDirectory(prefix="deck-choices-") as work:
        body += measure("paper-homogeneous", preset("paper-homogeneous"), RunSettings(), args.repeat, Path(work))
        big = two_chain([("heavy", 1000, True)], name="two-chain-1000")
        body += measure("two-chain, 1000 heavy beads per chain", big, RunSettings(tau_end=100.0), args.repeat,
                        Path(work))
        body += measure("one chain of 40,000 beads", chain_1d(n=40000, name="chain-40000"),
                        RunSettings(tau_end=20.0, frame_every_tau=1.0), args.repeat, Path(work))
    head = [
        "# Deck choices, measured",
        "",
        f"Machine: {machine()}; {lammps_version}; one MPI rank. Regenerate with "
        "`python validation/deck_choices.py`.",
        "Times are seconds of LAMMPS's own \"MPI task timing breakdown\" (log.lammps), median (min-max) over "
        "runs interleaved with the other variants; the machine is shared, so read differences of a few "
        "per cent as noise. Each row adds one choice to the row above.",
        "",
    ]
    Path(args.out).write_text("\n".join(head + body) + "\n" + NOTES, encoding="utf-8")
    print(f"wrote {args.out}")


NOTES = """
## What was chosen, and why

- **Pairs: `pair_style gran/hertz/history Kn 0 0 0 0 0` when all beads are of one material.** It computes
  F = Kn delta sqrt(delta R*) (R* = R_i R_j / (R_i + R_j)), which is eq. 2 with Kn = 4/3 E*,
  E* = E / (2 (1 - nu^2)); zero tangential stiffness, damping and friction leave only that force. It has one
  Kn for all pairs, so scenes of several bead materials keep `pair_style granular` with hertz/material per
  type. Per-atom forces at random compressions equal eqs. 1-3 (tests/test_lammps.py), and a 10,000-step
  run gives the granular run's velocities to about 1e-15 relative (test_hertz_history_pairs_equal_granular_pairs).
  The two styles round the same force in a different order, so over 40,000 steps the difference grows to the
  ~1e-9 in the table above (relative to the largest value of a column; the other choices change no bit).
- **Walls: kept `fix wall/gran granular hertz/material ... tangential linear_nohistory 0 0`.** `fix wall/gran
  hertz/history Kn 0 0 0 xmu 0` was tried: with a zero tangential stiffness it turns the velocities into NaN
  in the first steps (any xmu), so it is not usable for frictionless walls.
- **Wall fixes act only on the beads that can reach the wall** (gap to the wall within twice the energy
  bound V0 sqrt(m_struck / m_i) t_end on a bead's travel), and a wall no bead can reach has no fix at all
  (its force is zero; series.h5 still has its wall_force dataset, all zeros). Same dump, bit for bit.
- **Dump: `id vx vy c_u[1] c_u[2]` and the kept walls' force columns only.** Positions are x0 + u (float64),
  so x y z are not needed; MDAnalysis's DumpReader (2.11) does require them ("No coordinate information
  detected"), which is why granlmp reads dumps with its own streaming numpy reader (granlmp/io/dump/text.py,
  checked against MDAnalysis bit for bit in tests/test_lammps.py).
- **Neighbour list: `neigh_modify delay 0 every N check yes`** with N (at most 1000) such that no bead covers a
  quarter of the skin in N steps. Displacements are micrometres against a skin of 0.1 R_min, so the list of
  t = 0 is never rebuilt either way ("Neighbor list builds = 0"); checking less often only removes the
  per-step check from "Other". On the 6,000-bead scene a skin of 0.01 or 0.5 R_min changed neither the
  neighbour count nor the Pair time, so 0.1 R_min stays.
- **No `fix enforce2d`.** Every bead starts at z = 0 with vz = 0; frictionless Hertz pairs (delz = 0) and
  in-plane walls give no z force and, with zero tangential stiffness and friction, no torque, so nothing ever
  moves a bead out of the plane and the fix only zeroes zeros each step. Without it the dump is the same bit
  for bit (tests/test_lammps.py test_enforce2d_changes_no_bit, on coupled chains with walls and on the 1D
  chain; the table's last difference column), and the Modify row loses the fix's pass over every atom's
  v, f, omega and torque, which matters most on the 40,000-bead chain, where those arrays no longer fit
  in the cache (the table above measures the loop with and without it). `render_deck(..., prune=False)` keeps it.
- **MPI decks (1,000 beads or more) balance the ranks' work, not their bead counts.** Zero-overlap
  contacts that rounding places a hair inside each other cost a full force evaluation, and there are twice
  as many of them in the right half of a long box as in the left. Each bead's cost (1 + 0.4 per half of
  such a pair, from the data file's own doubles) goes into the data file, and `balance 1.0 shift x 20 1.0
  weight var cost` moves the cut before the run (validation/mpi_balance.md measures the loop of 40,001 beads
  on 2 ranks with LAMMPS's even split and balanced: `python validation/mpi_balance.py`). Serial decks have neither.
- **Not changed:** `fix nve` (frictionless: no torques, nve/sphere would only add work); thermo every
  n_steps / 10 with one compute (negligible: its removal did not show in the breakdown); no `atom_modify`
  (atom sorting happens at re-neighbouring, which never occurs here); material groups no longer exist
  (wall groups are by atom id and material), and there are no coupling groups.
"""


if __name__ == "__main__":
    main()

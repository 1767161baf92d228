"""Whole-process wall time of `granlmp run` against bare `lmp -in in.granlmp` of the same deck.

For each scene, `granlmp run SCENE --out DIR --force --quiet` and `lmp -in in.granlmp` (in a copy of the
deck directory granlmp wrote) run alternately, several times; the table gives median (min-max) wall
times and their ratio, and where granlmp's time beyond the LAMMPS loop goes (one profiled in-process run:
dump reading, series building, series.h5 writing). Writes validation/overhead.md.

    python validation/overhead.py [--repeat 3] [--big-tau-end 100]
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
BIN = Path(sys.executable).parent
GRANLMP = shutil.which("granlmp") or str(BIN / "granlmp")
LMP = shutil.which("lmp") or str(BIN / "lmp")


def big_scene_toml(path: Path, tau_end: float) -> Path:
    from granlmp import RunSettings, two_chain

    scene = two_chain([("heavy", 2000, True)], name="two-chain-2000")
    path.write_text(scene.to_toml(RunSettings(tau_end=tau_end, frame_every_tau=tau_end / 1000)), encoding="utf-8")
    return path


def wall(cmd, cwd=None) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def stages(scene_spec: str, work: Path) -> dict[str, float]:
    """Seconds of each stage of one in-process run (the same calls as granlmp run)."""
    from granlmp.deck import DUMP_FILE, render_deck
    from granlmp.dump import read_dump
    from granlmp.lammps_run import load_lammps, run_deck
    from granlmp.scene import RunSettings, load
    from granlmp.series import Series

    t = {}
    start = time.perf_counter()
    load_lammps()
    t["load lammps module"] = time.perf_counter() - start
    scene, settings = load(scene_spec)
    settings = settings or RunSettings()
    start = time.perf_counter()
    deck = render_deck(scene, settings)
    d = deck.write(work / "stages", overwrite=True)
    t["render and write deck"] = time.perf_counter() - start
    t["LAMMPS steps (loop)"] = run_deck(d, deck.n_steps, progress=False)
    start = time.perf_counter()
    raw = read_dump(d / DUMP_FILE, deck.dump_columns)
    t["read dump"] = time.perf_counter() - start
    start = time.perf_counter()
    series = Series.from_lammps_dump(raw, scene, deck)
    t["build series"] = time.perf_counter() - start
    start = time.perf_counter()
    series.to_h5(d / "series.h5")
    t["write series.h5"] = time.perf_counter() - start
    t["dump size (MB)"] = (d / DUMP_FILE).stat().st_size / 1e6
    return t


def measure(label: str, spec: str, repeat: int, work: Path) -> list[str]:
    out = work / label
    g, lmp = [], []
    for _ in range(repeat):
        g.append(wall([GRANLMP, "run", spec, "--out", str(out), "--force", "--quiet"]))
        copy = work / f"{label}-lmp"
        shutil.rmtree(copy, ignore_errors=True)
        copy.mkdir()
        for name in ("in.granlmp", "data.granlmp"):
            shutil.copy(out / name, copy / name)
        lmp.append(wall([LMP, "-in", "in.granlmp"], cwd=copy))
    ratios = [a / b for a, b in zip(g, lmp)]
    st = stages(spec, work)

    def cell(v):
        return f"{statistics.median(v):.3g} ({min(v):.3g}-{max(v):.3g})"

    row = f"| {label} | {cell(g)} | {cell(lmp)} | {cell(ratios)} | " + \
          ", ".join(f"{k} {v:.3g}" for k, v in st.items()) + " |"
    print(row, flush=True)
    return [row]


def machine() -> str:
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor())
    return f"{os.cpu_count()} cores (nproc), {cpu}, Python {platform.python_version()}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--big-tau-end", type=float, default=100.0,
                        help="duration of the 4,000-bead run in tau (1,000 frames either way)")
    parser.add_argument("--out", default=str(HERE / "overhead.md"))
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="overhead-") as work:
        work = Path(work)
        rows += measure("paper-homogeneous (tau_end 400, 801 frames)", "paper-homogeneous", args.repeat, work)
        big = big_scene_toml(work / "two-chain-2000.toml", args.big_tau_end)
        rows += measure(f"two-chain 2 x 2000 heavy + 1999 coupling (tau_end {args.big_tau_end:g}, 1001 frames)",
                        str(big), args.repeat, work)
    text = "\n".join([
        "# Overhead of `granlmp run` over bare LAMMPS",
        "",
        f"Machine: {machine()}. Regenerate with `python validation/overhead.py --repeat {args.repeat} "
        f"--big-tau-end {args.big_tau_end:g}`.",
        "",
        "Whole-process wall time (s), median (min-max) over runs alternating between",
        "`granlmp run SCENE --out DIR --force --quiet` and `lmp -in in.granlmp` in a copy of DIR's deck; the",
        "machine is shared with other jobs, so single runs can be slow. Stages: seconds of one in-process run.",
        "",
        "| scene | granlmp run | lmp -in | ratio | stages of one run (s) |",
        "|---|---|---|---|---|",
        *rows, "",
    ])
    Path(args.out).write_text(text + NOTES, encoding="utf-8")
    print(f"wrote {args.out}")


NOTES = """
## Where the time went, and what was done

- Dump reading was MDAnalysis's DumpReader: about 1 s to import MDAnalysis (it pulls in scipy) and a
  Python loop over every atom line (about 1.2 s for paper-homogeneous's 801 frames; minutes for 4,000 beads
  with 1,000 frames). granlmp/dump.py now streams the dump in 8 MB blocks and parses each frame with
  `np.loadtxt` (numpy's C parser, correctly rounded: the same doubles as MDAnalysis's float64
  `additional_columns`, checked bit for bit by tests/test_lammps.py), so neither MDAnalysis nor scipy is
  imported by `granlmp run`; parsing `%.17g` text (about 100 ns a number) is now the cost of reading.
- The dump lost its x y z columns (positions are x0 + u), which cuts LAMMPS's Output time and the text to
  parse by about a third (validation/deck_choices.md).
- Series building (energies from the contact network, granlmp/series.py from_motion and
  granlmp/contacts.py) and series.h5 writing are vectorized numpy over frames already; for the 4,000-bead
  scene they take the seconds shown above.

Targets were ratio <= 2.5 on paper-homogeneous (met) and <= 1.2 on the 4,000-bead scene (not met: the
dump's 1,001 frames x 5,999 atoms of `%.17g` text take about 8 s to parse and the series' energies about
7 s, against about 30 s of LAMMPS). What would close the gap: parsing frames in a second thread while
LAMMPS writes them (the lammps module's ctypes calls release the GIL), and computing the series' contact
overlaps (granlmp/contacts.py pair_overlaps / near_overlaps) frame block by frame block.
"""


if __name__ == "__main__":
    main()

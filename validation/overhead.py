"""Whole-process wall time of `granlmp run` against bare `lmp -in in.granlmp` of the same deck.

For each scene, `granlmp run SCENE --out DIR --force --quiet` as a user runs it (dt chosen, the run
checked), the same at that dt with `--no-check` (the pipeline alone), and `lmp -in in.granlmp` in a copy of
the pipeline's deck run alternately, several times; the table gives median (min-max) wall times and their
ratios, and where the pipeline's time beyond the LAMMPS loop goes (one profiled run in this process, LAMMPS
in its worker process where granlmp run uses one: dump reading, series building, series.h5 writing).
Writes validation/overhead.md.

    python validation/overhead.py [--repeat 3] [--big-tau-end 100]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
BIN = Path(sys.executable).parent


def beside_python(name: str) -> str:
    """The entry point ``name`` of this Python's environment; PATH only if it has none (a PATH entry, such as
    a pyenv shim, may run another environment's copy of granlmp)."""
    return str(BIN / name) if (BIN / name).is_file() else (shutil.which(name) or name)


GRANLMP = beside_python("granlmp")
LMP = beside_python("lmp")


def big_scene_toml(path: Path, tau_end: float) -> Path:
    from granlmp import RunSettings, two_chain

    scene = two_chain([("heavy", 2000, True)], name="two-chain-2000")
    path.write_text(scene.to_toml(RunSettings(tau_end=tau_end, frame_every_tau=tau_end / 1000)), encoding="utf-8")
    return path


def wall(cmd, cwd=None) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def stages(scene_spec: str, work: Path, dt_tau: float, binary: bool = False) -> dict[str, float]:
    """Seconds of each stage of one run at ``dt_tau`` (the same calls as granlmp run --dt DT --no-check
    [--binary-dump]), timed in this process."""
    from granlmp.engines.lammps.contract import UX_COLUMN, UY_COLUMN
    from granlmp.engines.lammps.deck import render_deck
    from granlmp.engines.lammps.engine import dump_numbers_at_most, follow_dump, series_from_dump, use_worker
    from granlmp.engines.lammps.library import load_lammps
    from granlmp.engines.lammps.session import run_deck
    from granlmp.engines.lammps.worker import LammpsWorker
    from granlmp.io.dump import DumpFollower, read_binary_dump, read_dump
    from granlmp.model import RunSettings, load
    from granlmp.physics import prepare
    from granlmp.physics.energies import MotionEnergies

    t = {}
    from dataclasses import replace

    scene, settings = load(scene_spec)
    settings = replace(settings or RunSettings(), dt_tau=dt_tau)
    # as in granlmp.engines.lammps.engine (LammpsEngine.run): the scene is prepared once, before anything else
    start = time.perf_counter()
    p = prepare(scene)
    t["prepare scene"] = time.perf_counter() - start
    start = time.perf_counter()
    # a big text dump runs in a worker process, which loads LAMMPS meanwhile
    worker = None
    if not binary and use_worker(dump_numbers_at_most(p, settings)):
        worker = LammpsWorker()
    else:
        load_lammps()
    t["start worker" if worker else "load lammps module"] = time.perf_counter() - start
    start = time.perf_counter()
    deck = render_deck(p, settings, binary_dump=binary)
    shutil.rmtree(work / "stages", ignore_errors=True)
    d = deck.write(work / "stages", overwrite=True)
    t["render and write deck"] = time.perf_counter() - start
    if worker is not None:
        start = time.perf_counter()
        worker.loaded()
        t["then wait for the worker's LAMMPS"] = time.perf_counter() - start
    expected = deck.n_frames
    follower = energies = None
    if not binary and follow_dump(expected * p.n_beads * len(deck.dump_columns)):
        # as in the engine: the follower's thread also computes the contact energies of what it parsed
        energies = MotionEnergies(p, expected)
        follower = DumpFollower(d / deck.dump_file, deck.dump_columns, expected,
                                on_frames=lambda c, n: energies.extend(c[UX_COLUMN], c[UY_COLUMN], n))
    if worker is not None:
        with worker:
            t["LAMMPS steps (loop)"] = worker.run(d, deck.n_steps, progress=False, follower=follower,
                                                  dump_file=deck.dump_file)
    else:
        t["LAMMPS steps (loop)"] = run_deck(d, deck.n_steps, progress=False, follower=follower,
                                            dump_file=deck.dump_file)
    start = time.perf_counter()
    if follower is not None:
        followed = follower._stream.parser.n_frames if follower._stream is not None else 0
        computed = energies.done
        raw = follower.result()
        t["frames parsed during the loop"] = followed
        t["their energies computed during the loop"] = computed
    elif binary:
        raw = read_binary_dump(d / deck.dump_file, deck.dump_columns)
    else:
        raw = read_dump(d / deck.dump_file, deck.dump_columns, expected_frames=expected)
    t["read dump (after the loop)"] = time.perf_counter() - start
    start = time.perf_counter()
    series = series_from_dump(raw, p, deck, energies=energies)
    t["build series (after the loop)"] = time.perf_counter() - start
    start = time.perf_counter()
    series.to_h5(d / "series.h5")
    t["write series.h5"] = time.perf_counter() - start
    t["dump size (MB)"] = (d / deck.dump_file).stat().st_size / 1e6
    return t


def measure(label: str, spec: str, repeat: int, work: Path, binary: bool = False) -> list[str]:
    """The default run (dt chosen, checked), the run at that dt without the check (the pipeline), and bare
    lmp on the pipeline's deck, alternating."""
    from granlmp import Series

    out, checked_out = work / label, work / f"{label}-checked"
    flags = ["--binary-dump"] if binary else []
    default = [GRANLMP, "run", spec, "--out", str(checked_out), "--force", "--quiet", *flags]
    wall(default)   # the dt the default run chooses, which the other two then run at
    dt_tau = float(Series.from_h5(checked_out / "series.h5").attrs["dt_tau"])
    pipeline = [GRANLMP, "run", spec, "--out", str(out), "--force", "--quiet", "--dt", repr(dt_tau), "--no-check",
                *flags]
    d, g, lmp = [], [], []
    for _ in range(repeat):
        d.append(wall(default))
        g.append(wall(pipeline))
        copy = work / f"{label}-lmp"
        shutil.rmtree(copy, ignore_errors=True)
        copy.mkdir()
        for name in ("in.granlmp", "data.granlmp"):
            shutil.copy(out / name, copy / name)
        lmp.append(wall([LMP, "-in", "in.granlmp"], cwd=copy))
    ratios = [a / b for a, b in zip(g, lmp)]
    checked = [a / b for a, b in zip(d, g)]
    st = stages(spec, work, dt_tau, binary)

    def cell(v):
        return f"{statistics.median(v):.3g} ({min(v):.3g}-{max(v):.3g})"

    row = (f"| {label} | {dt_tau:.4g} | {cell(d)} | {cell(g)} | {cell(lmp)} | {cell(ratios)} | "
           f"{cell(checked)} | {cell([a / b for a, b in zip(d, lmp)])} | "
           + ", ".join(f"{k} {v:.3g}" for k, v in st.items()) + " |")
    print(row, flush=True)
    return [row], ratios, checked


def reference_start(repeat: int) -> list[float]:
    """Seconds a process that has imported granlmp and numpy takes to import numba and load its first cached
    kernel: the reference side's fixed start (granlmp.studies.accuracy.plan.REFERENCE_START_S cites it)."""
    code = ("import time, numpy, granlmp.physics; t = time.perf_counter(); "
            "from granlmp.engines.reference.integrators import solve; from granlmp import preset, RunSettings; "
            "solve(preset('chain-1d'), RunSettings(tau_end=1.0), 'verlet'); print(time.perf_counter() - t)")
    return [float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                                 text=True).stdout.split()[-1]) for _ in range(repeat)]


def machine() -> str:
    from granlmp.machine import machine_text

    return machine_text()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--big-tau-end", type=float, default=100.0,
                        help="duration of the 6,000-bead run in tau (1,000 frames either way)")
    parser.add_argument("--out", default=str(HERE / "overhead.md"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="overhead-") as work:
        work = Path(work)
        rows, small, small_checked = measure("paper-homogeneous (tau_end 400, 801 frames)", "paper-homogeneous",
                                             args.repeat, work)
        big = big_scene_toml(work / "two-chain-2000.toml", args.big_tau_end)
        big_rows, large, large_checked = measure(f"two-chain 2 x 2000 heavy + 1999 coupling (tau_end "
                                                 f"{args.big_tau_end:g}, 1001 frames)", str(big), args.repeat, work)
        rows += big_rows
        bin_rows, large_bin, _ = measure(f"the same with `--binary-dump` (tau_end {args.big_tau_end:g}, 1001 frames)",
                                         str(big), args.repeat, work, binary=True)
        rows += bin_rows
        start = reference_start(args.repeat)

    def verdict(ratios, target):
        med = statistics.median(ratios)
        return f"{'met' if med <= target else '**not met**'} (median {med:.2f}, best {min(ratios):.2f})"
    text = "\n".join([
        "# Overhead of `granlmp run` over bare LAMMPS",
        "",
        f"Machine: {machine()}. Regenerate with `python validation/overhead.py --repeat {args.repeat} "
        f"--big-tau-end {args.big_tau_end:g}`.",
        "",
        "Whole-process wall time (s), median (min-max) over runs alternating between `granlmp run SCENE --out "
        "DIR --force --quiet` as a user runs it (its dt chosen for the default tolerance and the run checked "
        "against the reference: granlmp/studies/accuracy/), the pipeline alone at that dt (`--dt DT "
        "--no-check`), and `lmp -in in.granlmp` in a copy of the pipeline's deck. *ratio*: the pipeline over "
        "bare lmp; *checked / pipeline*: the default run over the pipeline at its dt, side by side (the cost of "
        "choosing dt and checking); *with accuracy*: the default run over bare lmp. Stages: seconds of one "
        "pipeline run with the same calls, timed in-process.",
        "",
        "| scene | dt (tau) | granlmp run | --dt DT --no-check | lmp -in | ratio | checked / pipeline | with accuracy | "
        "stages of one run (s) |",
        "|---|---|---|---|---|---|---|---|---|",
        *rows, "",
        f"Targets for choosing dt and checking, the default run over the pipeline at its dt: <= 1.6 on "
        f"paper-homogeneous: {verdict(small_checked, 1.6)}; <= 1.3 on the 6,000-bead scene: "
        f"{verdict(large_checked, 1.3)}.", "",
        f"Targets, for the pipeline: ratio <= 2.5 on paper-homogeneous: {verdict(small, 2.5)}. Ratio <= 1.2 on the 6,000-bead "
        f"scene (2 chains of 2,000 heavy beads and 1,999 coupling beads): {verdict(large, 1.2)} with the default "
        f"text dump, {verdict(large_bin, 1.2)} with "
        "`--binary-dump`.", "",
        f"**Reference start-up**: a process that has imported granlmp and numpy takes {statistics.median(start):.2g} s "
        f"({min(start):.2g}-{max(start):.2g}) to import numba and load the reference's first compiled kernel from "
        "its cache, a fixed cost of every checked run (granlmp.studies.accuracy.plan.REFERENCE_START_S takes it "
        "from here). Short runs pay it beside LAMMPS: their dt comes from the error model, and the reference "
        "solves beside the run, on the other core.", "",
    ])
    from granlmp.io.series import COMPRESS_ABOVE_BYTES

    Path(args.out).write_text(text + NOTES.replace("{compress_mb}", f"{COMPRESS_ABOVE_BYTES / 1e6:g}"),
                              encoding="utf-8")
    print(f"wrote {args.out}")


NOTES = """
## Where the time went, and what was done

Each change below was measured side by side with the code before it when it was made, on this machine,
and leaves the series arrays bit-identical (checked on both scenes with `np.array_equal` against the arrays
of the code before it). Their figures then are not repeated here: today's are the tables above, which this
script measures.

- **Dump reading** moved from MDAnalysis (a Python loop over atom lines, and its imports) to numpy's C parser
  (`np.loadtxt`, correctly rounded: the same doubles as MDAnalysis's float64 `additional_columns`, checked
  bit for bit by tests/test_lammps.py), and the dump lost its x y z columns (positions are x0 + u). Frames
  are checked header by header, but their atom lines go to `np.loadtxt` many frames to a call. On big frames
  the cost is the parsing of `%.17g` numbers itself; `np.fromstring(sep=" ")` and `float()` of
  `bytes.split()` give the same doubles but were slower than `np.loadtxt`. A frame whose last line lacks its
  newline is reported as incomplete (its last number may have been cut short) instead of read.
- **Series building** (granlmp/physics/energies.py `MotionEnergies`, used by granlmp/engines/motion.py
  `series_from_motion`): the pair, wall and near-pair overlaps and energies are computed a block of frames
  at a time (about 2^18 contacts a block) with `np.take` along the bead axis, and the per-bead potential
  energy is summed through a (rank x bead) table of each bead's terms instead of `np.add.at`, in the order
  `np.add.at` summed them (the whole-array form made (frames x near pairs x 2) temporaries of hundreds of
  MB on the 6,000-bead scene). The blocks go to a thread pool (numpy releases the GIL in them; the blocks
  write disjoint frames, so the numbers are the same), and only the near pairs the beads' moves could
  close are searched for unmodelled contacts.
- **Parsing while LAMMPS runs** (`DumpFollower`, granlmp/io/dump/follower.py, started by `run_deck`
  (granlmp/engines/lammps/session.py) and `LammpsWorker.run` (granlmp/engines/lammps/worker.py) for
  `granlmp run` when the dump will hold at least 2 million numbers, so never for the paper's scenes or
  sweep points): a thread parses the frames that the next frame's `ITEM: TIMESTEP` shows complete, and
  computes their contact energies (a frame's numbers do not depend on when or in which block it is
  computed; tests/test_lammps.py checks the series bit for bit against the one rebuilt from the finished
  dump); the last frames, or all of them should the thread fail, are read after the run. With a core free
  the parse is hidden; with both cores busy a first version slowed the loop by more than it hid, so the
  thread parses only while /proc/stat shows an idle core (counting its own use), and otherwise leaves the
  frames to after the run.
- **LAMMPS in a process free of numpy** (`LammpsWorker`, granlmp/engines/lammps/worker.py). The same deck
  through the same lammps module spends longer in LAMMPS's Output row in a process that has imported numpy
  (validation/printf_check.md, `python validation/printf_check.py`, measures both). Loading numpy's bundled
  libquadmath alone does it: its constructor registers printf handlers for `%f %e %g`, after which glibc
  formats every number on its slow path. So a run with a text dump of 4 million numbers or more goes
  through a worker process that imports only the standard library, granlmp.engines.lammps.session and
  .worker (granlmp's package imports are lazy) and the lammps module; it starts while the deck renders,
  reports progress, errors and the energy guard as the in-process run does, dies with its parent
  (`PR_SET_PDEATHSIG`) and writes the same dump bit for bit (tests/test_lammps.py, tests/test_guards.py).
  Smaller runs stay in-process, where the lammps module stays loaded from run to run and no worker has to
  start.
- **The measurement itself.** The script once ran `granlmp` and `lmp` found on PATH; on this machine those
  were pyenv shims running another environment's, older, copy of granlmp. It runs the entry points beside
  the Python that runs it (validation/deck_choices.py too).
- **Deck rendering** (granlmp/engines/lammps/deck.py): the Jinja2 environment and templates are compiled
  once per process (`functools.lru_cache`). It matters for sweeps, not here.
- **series.h5**: written plain, or, when its per-frame arrays hold more than {compress_mb} MB
  (`COMPRESS_ABOVE_BYTES`, granlmp/io/series.py), chunked by frames and gzip-1 compressed: a file a few
  percent of the size, for what validation/series_compression.md measures. The write is in the breakdown
  above.

With `--binary-dump` a big run takes far less time (LAMMPS spends most of its text-dump loop formatting
`%.17g` numbers, and nothing is left to parse), but its ratio to bare `lmp` is larger, because bare `lmp`
of the binary deck is as much faster and granlmp's fixed costs (series, series.h5, start-up, deck) stay.

What is left of the text run's time over bare `lmp` is in the stages column: the loop is slower than bare
`lmp`'s whole run while the follower parses beside it (the two cores share the cache and the memory bus),
then series.h5 (its time varies from run to run with the page cache, not with h5py), the rest of the series
(kinetic energies, wall forces, the last frames' contact energies), the deck, and Python's start-up and
imports. Less of it needs less text to parse: a faster exact decimal parser (an Eisel-Lemire conversion
compiled with numba, with its own bit-exactness tests), or frames taken from the running instance with the
dump kept only as the contract's record.
"""


if __name__ == "__main__":
    main()

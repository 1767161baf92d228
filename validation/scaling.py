"""Time per bead-step from the paper's 59 beads to about 40,000, serial and on 2 MPI ranks.

    python validation/scaling.py                 # about 10 minutes on 2 cores; writes scaling.md/.csv/.png
    python validation/scaling.py --quick         # a smoke run on small scenes (scaling-quick.*, not kept)

Scenes: the paper's two coupled chains lengthened (2 N heavy beads + N - 1
coupling beads) and single 1D chains of N beads, up to about 40,000 beads.
Each run is `granlmp run` through the Python API (default dt = 0.01 tau)
with a step count that keeps it a few seconds long, and two frames (what
frames cost is overhead.md's subject); time per bead-step is LAMMPS's loop
time / (beads x steps). Serial runs use the lammps module in-process (what
`granlmp run` does), parallel ones
`mpiexec -n 2 lmp` (`granlmp run --np 2`), side by side, alternating, median
of the repeats. The 40,000-bead run is also made as a separate
`granlmp run` process, whose peak memory (max RSS) is reported.
"""

from __future__ import annotations

import argparse
import csv
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from granlmp import RunSettings, chain_1d, prepare, run_lammps, two_chain

HERE = Path(__file__).parent
BEAD_STEPS = 2.0e7          # beads x steps of one run: a few seconds of LAMMPS
COUPLED_N = (20, 100, 333, 1000, 3333, 13334)      # heavy beads per chain: 59 ... 40,001 beads
CHAIN_N = (20, 200, 2000, 20000, 40000)


def machine() -> str:
    from granlmp.machine import machine_text

    return machine_text()


def scenes(quick: bool):
    coupled = COUPLED_N[:3] if quick else COUPLED_N
    chains = CHAIN_N[:2] if quick else CHAIN_N
    for n in coupled:
        yield "two coupled chains", two_chain([("heavy", n, True)], v0_bar=1e-4, name=f"coupled-{n}")
    for n in chains:
        yield "one chain", chain_1d(n=n, name=f"chain-{n}")


def settings_for(n_beads: int, bead_steps: float) -> RunSettings:
    # Two frames (t = 0 and the end): the cost of a step, not of writing frames, which depends on how
    # often a user asks for them (validation/overhead.md measures that side).
    steps = max(2000, int(round(bead_steps / n_beads / 100.0)) * 100)
    tau_end = steps * 0.01
    return RunSettings(dt_tau=0.01, tau_end=tau_end, frame_every_tau=tau_end)


def timed(scene, settings, ranks: int) -> float:
    series = run_lammps(scene, None, settings, progress=False, n_ranks=ranks)
    return float(series.attrs["loop_time_s"])


def peak_memory_of_run(scene, settings, workdir: Path) -> tuple[float, float]:
    """(max RSS in MB, wall s) of `granlmp run` of ``scene`` as its own process."""
    path = workdir / "big.toml"
    path.write_text(scene.to_toml(settings), encoding="utf-8")
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "granlmp.cli", "run", str(path), "--out", str(workdir / "big"),
                    "--quiet", "--force"], check=True, capture_output=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(after, before) / 1024.0, wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small scenes only (a smoke run)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    bead_steps = BEAD_STEPS / (20 if args.quick else 1)
    rows = []
    for family, scene in scenes(args.quick):
        scene = prepare(scene)  # once, for all its runs
        n = scene.n_beads
        settings = settings_for(n, bead_steps)
        times = {1: [], 2: []}
        for _ in range(args.repeats):
            for ranks in (1, 2):      # alternating, so that a slow spell of the machine hits both
                times[ranks].append(timed(scene, settings, ranks))
        serial, parallel = statistics.median(times[1]), statistics.median(times[2])
        per = lambda t: t / (n * settings.n_steps) * 1e9   # ns per bead-step  # noqa: E731
        rows.append({"family": family, "beads": n, "steps": settings.n_steps,
                     "serial_s": serial, "serial_min_s": min(times[1]), "serial_max_s": max(times[1]),
                     "np2_s": parallel, "np2_min_s": min(times[2]), "np2_max_s": max(times[2]),
                     "serial_ns_per_bead_step": per(serial), "np2_ns_per_bead_step": per(parallel),
                     "speedup": serial / parallel})
        r = rows[-1]
        print(f"{family:20s} {n:6d} beads x {settings.n_steps:7d} steps: serial {serial:.3g} s "
              f"({r['serial_ns_per_bead_step']:.1f} ns/bead-step), 2 ranks {parallel:.3g} s, "
              f"speed-up {r['speedup']:.2f}", flush=True)
    biggest = max((s for _, s in scenes(args.quick)), key=lambda s: len(s.beads))
    with tempfile.TemporaryDirectory() as tmp:
        rss_mb, wall = peak_memory_of_run(biggest, settings_for(len(biggest.beads), bead_steps), Path(tmp))
    stem = "scaling-quick" if args.quick else "scaling"
    with open(HERE / f"{stem}.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, HERE / "figures" / f"{stem}.png")
    write_report(rows, rss_mb, wall, biggest, HERE / f"{stem}.md", args)
    return 0


def plot(rows, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for n, family in enumerate(sorted({r["family"] for r in rows})):
        rs = [r for r in rows if r["family"] == family]
        b = [r["beads"] for r in rs]
        ax.loglog(b, [r["serial_ns_per_bead_step"] for r in rs], "o-", color=f"C{n}", label=f"{family}, serial")
        ax.loglog(b, [r["np2_ns_per_bead_step"] for r in rs], "s--", color=f"C{n}", label=f"{family}, 2 ranks")
        ax2.semilogx(b, [r["speedup"] for r in rs], "o-", color=f"C{n}", label=family)
    ax.set_xlabel("beads")
    ax.set_ylabel("LAMMPS loop time per bead-step (ns)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax2.axhline(1.6, color="k", ls=":", lw=1, label="target 1.6 at 40,000 beads")
    ax2.axhline(2.0, color="0.6", ls="--", lw=1, label="ideal")
    ax2.set_xlabel("beads")
    ax2.set_ylabel("speed-up on 2 MPI ranks")
    ax2.set_ylim(0, 2.2)
    ax2.grid(alpha=0.3, which="both")
    ax2.legend(fontsize=8)
    fig.suptitle("cost of a bead-step against the size of the scene", fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


NOTES = """What limited the 2-rank speed-up of the coupled chains, and what was done (validation/mpi_balance.md,
`python validation/mpi_balance.py`: the 40,001-bead deck, LAMMPS's own timings, serial and on 2 ranks):

- Uneven pair work. The beads touch at t = 0 with zero overlap, so whether a pair counts as touching
  (distance below the sum of the radii, and then costs a full force evaluation) is decided by the rounding
  of its positions, and about twice as many pairs touch in the right half of the box, where the coordinates
  are larger, as in the left (mpi_balance.md counts them). With LAMMPS's even split the ranks own as many
  beads each but their Pair times differ, the faster one waiting in Comm. MPI decks of 1,000 beads or more
  therefore weigh each bead 1 + 0.4 per half of a touching pair (granlmp/engines/lammps/balance.py `bead_costs`, LAMMPS's own
  test repeated on the data file's doubles) and run `balance 1.0 shift x 20 1.0 weight var cost` before
  the run (mpi_balance.md: the loop with the even split, balanced, and serial). The series stays the serial
  one to 1e-10 (tests/test_mpi.py).
- Shared memory bandwidth. The per-atom fixes (nve, the wall fixes) are streaming loops, and on 2 ranks
  each takes more than half the serial Modify time: both cores share one 8 MB L3 and one memory bus.
- The wall fixes' `contacts` arrays, which give every bead's wall force for the dump, are rewritten every
  step. They are kept: the wall forces in series.h5 are LAMMPS's own.

The one-chain family has no coupling beads and no side walls, so of the three only the second applies to it.
"""


def write_report(rows, rss_mb, wall, biggest, path: Path, args):
    families = sorted({r["family"] for r in rows})
    spread = {fam: [r["serial_ns_per_bead_step"] for r in rows if r["family"] == fam] for fam in families}
    lines = [
        "# Scaling: time per bead-step, serial and on 2 MPI ranks",
        "",
        f"Regenerate with `python validation/scaling.py{' --quick' if args.quick else ''}`. Machine: {machine()}.",
        "",
        "LAMMPS loop time / (beads x steps), median of "
        f"{args.repeats} runs alternating serial (the lammps module in-process) and `--np 2` "
        "(`mpiexec -n 2 lmp`); min-max in the CSV. dt = 0.01 tau, two frames a run (t = 0 and the end).",
        "",
        "| scene | beads | steps | serial (ns/bead-step) | 2 ranks (ns/bead-step) | speed-up |",
        "|---|---|---|---|---|---|",
        *[f"| {r['family']} | {r['beads']} | {r['steps']} | {r['serial_ns_per_bead_step']:.1f} | "
          f"{r['np2_ns_per_bead_step']:.1f} | {r['speedup']:.2f} |" for r in rows],
        "",
        "Serial cost per bead-step, largest over smallest, per family (target: within 1.5x): "
        + "; ".join(f"{fam} {max(v) / min(v):.2f}x ({min(r['beads'] for r in rows if r['family'] == fam)}-"
                    f"{max(r['beads'] for r in rows if r['family'] == fam)} beads)" for fam, v in spread.items())
        + ". A bead of the 2D system has more contacts (two chain neighbours, a wall, coupling beads) than one "
        "of a 1D chain, hence the two levels. Speed-up on 2 ranks at the largest size (target: at least 1.6): "
        + "; ".join(f"{fam} {r['speedup']:.2f} ({r['beads']} beads)" for fam in families
                    for r in [max((r for r in rows if r["family"] == fam), key=lambda r: r["beads"])]) + ".",
        "",
        NOTES,
        f"Peak memory of `granlmp run` of the {len(biggest.beads)}-bead scene ({biggest.name}) as its own process: "
        f"{rss_mb:.0f} MB max RSS ({wall:.1f} s whole process). The dump is read in blocks, never whole.",
        "",
        f"![scaling](figures/{path.stem}.png)",
        "",
    ]
    path.write_text("\n".join(lines), encoding="utf-8")


if __name__ == "__main__":
    raise SystemExit(main())

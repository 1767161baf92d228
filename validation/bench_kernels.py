"""How fast the reference's compiled kernels step the paper scene, per contact evaluation, beside LAMMPS.

    python validation/bench_kernels.py [--repeat 5]      # about a minute on 2 cores

On the paper's homogeneous scene (176 contacts: 134 pairs and 42 bead-wall contacts) to tau 400 at
dt = 0.01 tau (40,000 steps), each solve timed ``--repeat`` times after a warm-up (compilation is cached on
disk): the compiled RK4 (four right-hand sides a step) and velocity Verlet (one a step) as
``granlmp.engines.reference.integrators.solve`` runs them, and LAMMPS's loop time of the same run
(``loop_time_s``). Each time is divided by the contact evaluations it made. Writes
validation/bench_kernels.md; no number in it is typed by hand. (A timing is never asserted in a test.)
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import granlmp
from granlmp import RunSettings, prepare
from granlmp.engines.reference.integrators import solve

HERE = Path(__file__).parent


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    p = prepare(granlmp.preset("paper-homogeneous"))
    settings = RunSettings(tau_end=400.0, dt_tau=0.01, frame_every_tau=0.5)
    contacts = p.network.n_pairs + p.network.n_wall_contacts
    steps = settings.n_steps
    rows = []
    for method, per_step in (("rk4", 4), ("verlet", 1)):
        solve(p, RunSettings(tau_end=1.0), method)   # compile (or load the cache)
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            solve(p, settings, method)
            times.append(time.perf_counter() - start)
        rows.append((f"reference {method}, compiled", per_step, times))
    times = []
    with __import__("warnings").catch_warnings():
        __import__("warnings").simplefilter("ignore")
        for _ in range(args.repeat):
            times.append(granlmp.get_engine("lammps").run(p, None, settings, progress=False).attrs["loop_time_s"])
    rows.append(("LAMMPS (loop time)", 1, times))
    out = ["# The reference's compiled kernels per contact evaluation, beside LAMMPS", "",
           f"Written by `python validation/bench_kernels.py --repeat {args.repeat}`; granlmp {granlmp.__version__}, "
           f"Python {platform.python_version()}, {os.cpu_count()} cores, {platform.platform()}.", "",
           f"Paper homogeneous scene, {contacts} contacts, {steps} steps (tau 400 at dt 0.01 tau, a frame every "
           f"0.5 tau). Median (min-max) over {args.repeat} runs; per contact evaluation = time / (steps x "
           "right-hand sides a step x contacts).", "",
           "| engine | right-hand sides a step | solve (s) | per step (us) | per contact evaluation (ns) |",
           "|---|---|---|---|---|"]
    for name, per_step, t in rows:
        med = statistics.median(t)
        per_contact = [x / (steps * per_step * contacts) * 1e9 for x in t]
        out.append(f"| {name} | {per_step} | {med:.3f} ({min(t):.3f}-{max(t):.3f}) | {med / steps * 1e6:.2f} | "
                   f"{statistics.median(per_contact):.1f} ({min(per_contact):.1f}-{max(per_contact):.1f}) |")
        print(out[-1], flush=True)
    out += ["", "The solve times include the frames' copies (801 frames) and the energy guard at each frame; "
            "LAMMPS's loop time includes its neighbour checks, wall fixes and dump.", ""]
    (HERE / "bench_kernels.md").write_text("\n".join(out))
    print(f"wrote {HERE / 'bench_kernels.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

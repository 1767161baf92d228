"""Whole-process `granlmp reference` against its solve, on the paper's homogeneous scene; writes bench_process.md.

    python validation/bench_process.py [--repeat 5]      # about a minute on 2 cores

Each command runs ``--repeat`` times as a new process (the commands alternate, so that a slow moment of a
shared machine falls on all of them), timed from outside, against the solve time its series records
(``solve_time_s``, which includes loading the compiled kernel from numba's cache on a process's first
call). Then, in one process, where the rest goes: importing the command and the reference engine, the
first solve (the cache load and the kernel) against a second one (the kernel alone), and writing
series.h5. Run it with a regular (not editable) install: an editable one adds its import finder. No
number in the report is typed by hand. (A timing is never asserted in a test.)
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from granlmp.machine import machine_text

HERE = Path(__file__).parent
SCENE = "paper-homogeneous"
COMMANDS = {
    "rk4 --dt 0.01": ["--method", "rk4", "--dt", "0.01"],
    "verlet --dt 0.01": ["--method", "verlet", "--dt", "0.01"],
    "rk4 (dt chosen for tol 1e-3)": ["--method", "rk4"],
    "dop853 (the default method)": [],
}


def whole_process(args: list[str], out: Path) -> tuple[float, float]:
    """(wall time of the command, its series' solve_time_s), seconds."""
    from granlmp import Series

    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "granlmp.cli", "reference", SCENE, *args, "--out", str(out), "--force"],
                   check=True, capture_output=True)
    wall = time.perf_counter() - start
    return wall, float(Series.from_h5(out / "series.h5").attrs["solve_time_s"])


BREAKDOWN = r"""
import time, json, sys
t0 = time.perf_counter()
import granlmp.cli
t1 = time.perf_counter()
from granlmp import RunSettings, prepare, preset
from granlmp.engines.reference.integrators import solve
from granlmp.engines.reference.engine import series_from_frames
t2 = time.perf_counter()
p = prepare(preset("paper-homogeneous")); s = RunSettings(dt_tau=0.01)
t3 = time.perf_counter()
taus, frames = solve(p, s, "rk4")
t4 = time.perf_counter()
solve(p, s, "rk4")
t5 = time.perf_counter()
series = series_from_frames(p, s, taus, frames, "rk4")
t6 = time.perf_counter()
series.to_h5(sys.argv[1])
t7 = time.perf_counter()
print(json.dumps({"import the command": t1 - t0, "import the reference engine (numba, scipy)": t2 - t1,
                  "prepare the scene": t3 - t2, "first solve (cache load + kernel)": t4 - t3,
                  "second solve (kernel alone)": t5 - t4, "series from the frames": t6 - t5,
                  "write series.h5": t7 - t6}))
"""


def main(argv=None) -> int:
    import json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    times = {name: [] for name in COMMANDS}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        whole_process(COMMANDS["rk4 --dt 0.01"], tmp / "warm")   # fills numba's cache if it is empty
        for _ in range(args.repeat):
            for name, cmd in COMMANDS.items():
                times[name].append(whole_process(cmd, tmp / "run"))
        parts = [json.loads(subprocess.run([sys.executable, "-c", BREAKDOWN, str(tmp / "b.h5")], check=True,
                                           capture_output=True, text=True).stdout) for _ in range(args.repeat)]
    lines = ["# Whole-process `granlmp reference` against its solve", "",
             f"Written by `python validation/bench_process.py --repeat {args.repeat}`; {machine_text()}.", "",
             f"`granlmp reference {SCENE} ... --out DIR --force`, each a new process, medians (min-max) over "
             f"{args.repeat} runs; *solve* is the series' `solve_time_s` (on a process's first call it includes "
             "loading the compiled kernel from numba's cache).", "",
             "| command | whole process (s) | solve (s) | whole / solve |", "|---|---|---|---|"]
    for name, runs in times.items():
        wall = [w for w, _ in runs]
        solve = [s for _, s in runs]
        ratio = [w / s for w, s in runs]
        lines.append(f"| {name} | {statistics.median(wall):.3f} ({min(wall):.3f}-{max(wall):.3f}) | "
                     f"{statistics.median(solve):.3f} ({min(solve):.3f}-{max(solve):.3f}) | "
                     f"{statistics.median(ratio):.2f} ({min(ratio):.2f}-{max(ratio):.2f}) |")
        print(lines[-1], flush=True)
    lines += ["", "Where the time of `rk4 --dt 0.01` goes, in one process (medians over "
              f"{args.repeat} processes):", "", "| step | s |", "|---|---|"]
    for key in parts[0]:
        lines.append(f"| {key} | {statistics.median(p[key] for p in parts):.3f} |")
    lines.append("")
    (HERE / "bench_process.md").write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines[-10:]))
    print(f"wrote {HERE / 'bench_process.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Whole-process `granlmp reference` against its solve, on the paper's homogeneous scene; writes bench_process.md.

    python validation/bench_process.py [--repeat 5]      # about two minutes on 2 cores

Each command runs ``--repeat`` times as a new process (the commands alternate, so that a slow moment of a
shared machine falls on all of them), timed from outside, against the solve time its series records
(``solve_time_s``, which includes numba's import and set-up and loading the compiled kernel from its cache
on a process's first call). Then, in one process, where the rest goes: importing numpy and h5py, the command, numba, the
first solve (numba's set-up, the cache load and the kernel) against a second one (the kernel alone), and
writing series.h5; processes that only start (a bare Python, one importing numpy and h5py, one importing
numba); and the run to longer tau_end, against its solve and the kernel alone, to show the part of a
process that does not grow with its run and from which length the whole process is within 1.3x. Run it with a
regular (not editable) install: an editable one adds its import finder. No number in the report is typed
by hand, the sentences under the tables included. (A timing is never asserted in a test.)
"""

from __future__ import annotations

import argparse
import json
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
import numpy, h5py
t1 = time.perf_counter()
import granlmp.cli
from granlmp import RunSettings, prepare, preset
from granlmp.engines.reference.integrators import solve
from granlmp.engines.reference.engine import series_from_frames
t2 = time.perf_counter()
import numba
t3 = time.perf_counter()
from granlmp.engines.reference import kernels
t4 = time.perf_counter()
p = prepare(preset("paper-homogeneous")); s = RunSettings(dt_tau=0.01, tau_end=float(sys.argv[2]))
t5 = time.perf_counter()
taus, frames = solve(p, s, "rk4")
t6 = time.perf_counter()
solve(p, s, "rk4")
t7 = time.perf_counter()
series = series_from_frames(p, s, taus, frames, "rk4")
t8 = time.perf_counter()
series.to_h5(sys.argv[1])
t9 = time.perf_counter()
print(json.dumps({"import numpy and h5py": t1 - t0, "import the command and the reference engine": t2 - t1,
                  "import numba": t3 - t2, "import the kernels (numba's decorators)": t4 - t3,
                  "prepare the scene": t5 - t4,
                  "first solve: numba's set-up on a first call, the cache load and the kernel": t6 - t5,
                  "second solve: the kernel alone": t7 - t6, "series from the frames": t8 - t7,
                  "write series.h5": t9 - t8}))
"""

#: Run lengths (tau_end) of `rk4 --dt 0.01` whose whole process is set against its kernel alone.
LENGTHS = (400.0, 1600.0, 6400.0)
#: The bound the report holds the whole process to, against its solve and against its kernel.
TARGET = 1.3


def process_time(code: str) -> float:
    """Wall time of ``python -c code`` as a new process, seconds."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    return time.perf_counter() - start


def breakdown(path: Path, tau_end: float) -> dict:
    return json.loads(subprocess.run([sys.executable, "-c", BREAKDOWN, str(path), str(tau_end)], check=True,
                                     capture_output=True, text=True).stdout)


def _spread(values) -> str:
    return f"{statistics.median(values):.3f} ({min(values):.3f}-{max(values):.3f})"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    times = {name: [] for name in COMMANDS}
    floors = {"python -c pass": "pass", "python -c 'import numpy, h5py'": "import numpy, h5py",
              "python -c 'import numba'": "import numba"}
    floor_times = {name: [] for name in floors}
    lengths = {t: [] for t in LENGTHS}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        whole_process(COMMANDS["rk4 --dt 0.01"], tmp / "warm")   # fills numba's cache if it is empty
        for _ in range(args.repeat):
            for name, cmd in COMMANDS.items():
                times[name].append(whole_process(cmd, tmp / "run"))
            for name, code in floors.items():
                floor_times[name].append(process_time(code))
            for tau_end in LENGTHS:
                wall, solve = whole_process(["--method", "rk4", "--dt", "0.01", "--tau-end", f"{tau_end:g}"],
                                            tmp / "len")
                kernel = breakdown(tmp / "b.h5", tau_end)["second solve: the kernel alone"]
                lengths[tau_end].append((wall, solve, kernel))
        parts = [breakdown(tmp / "b.h5", 400.0) for _ in range(args.repeat)]
        longest = 4 * LENGTHS[-1]   # can the scene run long enough for the bound? (its network may not hold)
        probe = subprocess.run([sys.executable, "-m", "granlmp.cli", "reference", SCENE, "--method", "rk4", "--dt",
                                "0.01", "--tau-end", f"{longest:g}", "--out", str(tmp / "long"), "--force"],
                               capture_output=True, text=True)
        refused = probe.stderr.strip().splitlines()[-1] if probe.returncode else ""
    lines = ["# Whole-process `granlmp reference` against its solve", "",
             f"Written by `python validation/bench_process.py --repeat {args.repeat}`; {machine_text()}.", "",
             f"`granlmp reference {SCENE} ... --out DIR --force`, each a new process, medians (min-max) over "
             f"{args.repeat} runs; *solve* is the series' `solve_time_s` (on a process's first call it includes "
             "numba's set-up and loading the compiled kernel from its cache).", "",
             "| command | whole process (s) | solve (s) | whole / solve |", "|---|---|---|---|"]
    for name, runs in times.items():
        lines.append(f"| {name} | {_spread([w for w, _ in runs])} | {_spread([s for _, s in runs])} | "
                     f"{_spread([w / s for w, s in runs])} |")
        print(lines[-1], flush=True)

    median = {key: statistics.median(p[key] for p in parts) for key in parts[0]}
    lines += ["", f"Where the time of `rk4 --dt 0.01` (to tau 400) goes, in one process (medians over "
              f"{args.repeat} processes):", "", "| step | s |", "|---|---|"]
    lines += [f"| {key} | {value:.3f} |" for key, value in median.items()]
    lines += ["", "Processes that do nothing but start (medians (min-max) over "
              f"{args.repeat}):", "", "| process | s |", "|---|---|"]
    lines += [f"| `{name}` | {_spread(runs)} |" for name, runs in floor_times.items()]

    lines += ["", "`rk4 --dt 0.01 --tau-end T`: the whole process against the kernel alone (a second solve of "
              "the same run in one process), medians (min-max):", "",
              "| tau_end | whole process (s) | solve (s) | kernel (s) | whole - kernel (s) | whole / solve "
              "| whole / kernel |", "|---|---|---|---|---|---|---|"]
    for tau_end, runs in lengths.items():
        lines.append(f"| {tau_end:g} | {_spread([w for w, _, _ in runs])} | {_spread([s for _, s, _ in runs])} | "
                     f"{_spread([k for _, _, k in runs])} | {_spread([w - k for w, _, k in runs])} | "
                     f"{_spread([w / s for w, s, _ in runs])} | {_spread([w / k for w, _, k in runs])} |")
        print(lines[-1], flush=True)

    # what the figures say, from the figures
    def ratio(tau_end, of) -> float:   # the median whole / solve (of = 1) or whole / kernel (of = 2)
        return statistics.median(run[0] / run[of] for run in lengths[tau_end])

    def first_within(of) -> str:   # the shortest length from which every longer one is within TARGET too
        met = [t for k, t in enumerate(LENGTHS) if all(ratio(u, of) <= TARGET for u in LENGTHS[k:])]
        return (f"from tau_end {met[0]:g} on" if met else
                f"at none of the lengths measured ({ratio(LENGTHS[-1], of):.2f} at tau_end {LENGTHS[-1]:g})")

    rest = [statistics.median(w - k for w, _, k in lengths[t]) for t in LENGTHS]
    kernel_400 = statistics.median(k for _, _, k in lengths[LENGTHS[0]])
    start_up = median["import numba"] + (median["first solve: numba's set-up on a first call, the cache load and "
                                                "the kernel"] - median["second solve: the kernel alone"])
    floor = statistics.median(floor_times["python -c 'import numpy, h5py'"])
    margin = TARGET - 1
    lines += ["", f"Outside its kernel the process takes {rest[0]:.2f} s at tau_end {LENGTHS[0]:g} and "
              f"{rest[-1]:.2f} s at {LENGTHS[-1]:g} (medians; the spread is in the table): of that, numba's import "
              f"and its set-up on a first call (the cache load included) are {start_up:.2f} s, and a Python that "
              f"imports numpy and h5py and does nothing else takes {floor:.2f} s. The whole process is within "
              f"{TARGET}x of its solve (as the series records it, numba's set-up included) {first_within(1)}, and "
              f"of its kernel alone {first_within(2)}"
              + (f"; a run of this scene to tau {longest:g} is refused ({refused})." if refused else ".")
              + f" The paper's run to tau {LENGTHS[0]:g} is a {kernel_400:.2f}-s kernel and its whole process "
              f"{ratio(LENGTHS[0], 2):.1f}x that"
              + (f": a process that only imports numpy and h5py ({floor:.2f} s) is already more than {margin:.1f} "
                 f"times that kernel, so no process that writes series.h5 can be within {TARGET}x of it."
                 if floor > margin * kernel_400 else "."), ""]
    (HERE / "bench_process.md").write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines[-3:]))
    print(f"wrote {HERE / 'bench_process.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

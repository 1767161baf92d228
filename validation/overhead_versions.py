"""Is this version of `granlmp run` as fast as another? Whole-process wall times, side by side in one run.

A refactoring is held to its speed. This script runs `granlmp run` of this environment and of another
(its entry point given by ``--other``, e.g. a virtual environment holding the previous version) on the
same scenes, alternating the two run by run so that both see the same machine, and writes the medians,
their ranges and the ratio this / other:

    python validation/overhead_versions.py --other /path/to/old-venv/bin/granlmp [--repeat 3]

Scenes: those of validation/overhead.py (the paper's homogeneous scene to tau 400; two chains of 2,000
heavy beads and 1,999 coupling beads to tau 100 with 1,001 frames, with the default text dump, which runs
in the worker process with the dump follower, and with ``--binary-dump``). Writes
validation/overhead_versions.md.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
from overhead import GRANLMP, big_scene_toml, machine  # noqa: E402  (the same scenes and entry point)


def wall(cmd) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def version(granlmp: str) -> str:
    """The granlmp package a `granlmp` entry point runs: where it is installed."""
    python = Path(granlmp).with_name("python")
    code = "import granlmp, pathlib; print(pathlib.Path(granlmp.__file__).parent)"
    out = subprocess.run([str(python), "-c", code], capture_output=True, text=True, cwd="/")
    return out.stdout.strip() or "unknown"


def measure(label: str, spec: str, flags: list[str], this: str, other: str, repeat: int, work: Path) -> str:
    times = {"this": [], "other": []}
    for n in range(repeat):
        # alternate which goes first, so that neither always meets a warmer or colder machine
        order = (("this", this), ("other", other)) if n % 2 == 0 else (("other", other), ("this", this))
        for name, granlmp in order:
            times[name].append(wall([granlmp, "run", spec, "--out", str(work / name), "--force", "--quiet", *flags]))
    ratios = [a / b for a, b in zip(times["this"], times["other"])]

    def cell(v):
        return f"{statistics.median(v):.3g} ({min(v):.3g}-{max(v):.3g})"

    row = f"| {label} | {cell(times['this'])} | {cell(times['other'])} | {cell(ratios)} |"
    print(row, flush=True)
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--other", required=True, help="the other version's `granlmp` entry point")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--big-tau-end", type=float, default=100.0)
    parser.add_argument("--out", default=str(HERE / "overhead_versions.md"))
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="overhead-versions-") as work:
        work = Path(work)
        big = str(big_scene_toml(work / "two-chain-2000.toml", args.big_tau_end))
        # the paper scene's run takes under a second: three times the repeats for the same care
        for label, spec, flags, repeat in (
                ("paper-homogeneous (tau_end 400, 801 frames)", "paper-homogeneous", [], 3 * args.repeat),
                (f"two-chain 2 x 2000 heavy + 1999 coupling (tau_end {args.big_tau_end:g}, 1001 frames)", big, [],
                 args.repeat),
                ("the same with `--binary-dump`", big, ["--binary-dump"], args.repeat)):
            rows.append(measure(label, spec, flags, GRANLMP, args.other, repeat, work))
    text = "\n".join([
        "# `granlmp run` of this version against another, side by side",
        "",
        f"Machine: {machine()}. Regenerate with `python validation/overhead_versions.py --other OTHER "
        f"--repeat {args.repeat} --big-tau-end {args.big_tau_end:g}`.",
        "",
        f"This: {version(GRANLMP)}. Other: {version(args.other)}.",
        "",
        "Whole-process wall time (s) of `granlmp run SCENE --out DIR --force --quiet`, median (min-max) over",
        f"{args.repeat} runs of each ({3 * args.repeat} of the paper scene), the two versions alternating run by",
        "run; ratio = this / other, run by run. Both versions installed with `pip install .` (an editable install",
        "under PYTHONDONTWRITEBYTECODE=1 compiles every module of the package again at each start).",
        "",
        "| scene | this | other | ratio |",
        "|---|---|---|---|",
        *rows, "",
    ])
    Path(args.out).write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

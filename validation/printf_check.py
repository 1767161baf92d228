"""LAMMPS's text-dump output in a process without numpy and in one that has imported it; writes
validation/printf_check.md.

The same deck (two coupled chains of 2,000 heavy beads, 2,000 steps, a frame every 10 steps) through the
same lammps module, in a fresh Python that imports only `granlmp.engines.lammps.session` and `.worker` (as
granlmp's LAMMPS worker does) and in one that imports numpy first, alternating; LAMMPS's own Output and
Loop timings. numpy's wheel brings libquadmath, whose printf handlers put every %.17g on glibc's slow path.

    python validation/printf_check.py [--repeat 3]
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
from granlmp.machine import machine_text

HERE = Path(__file__).parent
# run in the deck's directory ('.'; the session gives LAMMPS the absolute paths of its files)
RUN = ("{pre}import sys; from granlmp.engines.lammps.session import run_deck; "
       "from granlmp.engines.lammps.worker import has_printf_hooks; "
       "run_deck('.', {steps}, progress=False, dump_file={dump_file!r}); print(has_printf_hooks())")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    p = prepare(two_chain([("heavy", 2000, True)], name="two-chain-2000"))
    deck = render_deck(p, RunSettings(tau_end=20.0, frame_every_tau=0.1))
    variants = {"without numpy": "", "after `import numpy`": "import numpy; "}
    found = {name: [] for name in variants}
    hooks = {}
    with tempfile.TemporaryDirectory(prefix="printf-check-") as tmp:
        d = deck.write(Path(tmp) / "deck")
        for _ in range(args.repeat):
            for name, pre in variants.items():
                code = RUN.format(pre=pre, steps=deck.n_steps, dump_file=deck.dump_file)
                out = subprocess.run([sys.executable, "-c", code], cwd=d,
                                     check=True, capture_output=True, text=True).stdout.split()
                hooks[name] = out[-1]
                text = (d / "log.lammps").read_text()
                output = float(re.findall(r"^Output\s*\|\s*(\S+)", text, re.M)[-1])
                loop = sum(float(v) for v in re.findall(r"Loop time of (\S+)", text))
                found[name].append((output, loop))
                print(name, output, loop, flush=True)

    def cell(values):
        return f"{statistics.median(values):.3g} ({min(values):.3g}-{max(values):.3g})"

    lines = ["# LAMMPS's dump output with and without numpy in the process", "",
             f"Machine: {machine_text()}. Regenerate with `python validation/printf_check.py --repeat {args.repeat}`.",
             "", f"{p.n_beads} beads, {deck.n_steps} steps, {deck.n_steps // deck.frame_stride + 1} frames "
             "of `%.17g` text; seconds, median (min-max).", "",
             "| process | libquadmath's printf handlers loaded | Output | Loop |", "|---|---|---|---|"]
    for name, rows in found.items():
        lines.append(f"| {name} | {hooks[name]} | {cell([o for o, _ in rows])} | {cell([lp for _, lp in rows])} |")
    (HERE / "printf_check.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {HERE / 'printf_check.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

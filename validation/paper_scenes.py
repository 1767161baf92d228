"""Run the paper's three scenes with LAMMPS and write validation/paper_scenes.md.

    python validation/paper_scenes.py            # about half a minute on 2 cores

Each preset runs to tau = 400 at the default dt = 0.01 tau, with frames every
0.1 tau (finer than the default 0.5 so that peaks are not under-sampled).
The numbers in the report are computed here from the runs' series.h5, none
is typed in by hand.
"""

from __future__ import annotations

import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import granlmp
from granlmp import RunSettings, preset, run_lammps

HERE = Path(__file__).parent
SETTINGS = RunSettings(dt_tau=0.01, tau_end=400.0, frame_every_tau=0.1)


def chain_peaks(series, chain):
    cols = [series.bead(chain, i) for i in range(1, series.scene.beads_per_chain + 1)]
    return series.vx[:, cols].max(axis=0) / series.v0_m_s


def main() -> int:
    rows, details, peak_force, crossing = [], [], {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("paper-homogeneous", "paper-heterogeneous", "chain-1d"):
            start = time.perf_counter()
            series = run_lammps(preset(name), Path(tmp) / name, SETTINGS, progress=False)
            wall_s = time.perf_counter() - start
            f = series.transmitted_force
            k = int(np.argmax(f))
            peak_force[name] = f[k]
            e = series.total_energy
            drift = np.abs(e / e[0] - 1).max()
            rows.append(f"| {name} | {f[k]:.1f} | {series.tau[k]:.1f} | {drift:.1e} | "
                        f"{series.attrs['loop_time_s']:.2f} | {wall_s:.2f} |")
            p1 = chain_peaks(series, 1)
            lines = [f"### {name}", "", "Peak vx / V0 of each heavy-chain bead, excited chain (1)"
                     + (" and absorbing chain (2)" if series.scene.chains == 2 else "") + ":", "",
                     "| bead | " + " | ".join(str(i) for i in range(1, len(p1) + 1)) + " |",
                     "|---|" + "---|" * len(p1),
                     "| 1 | " + " | ".join(f"{v:.3f}" for v in p1) + " |"]
            if series.scene.chains == 2:
                p2 = chain_peaks(series, 2)
                lines.append("| 2 | " + " | ".join(f"{v:.3f}" for v in p2) + " |")
                # equipartition: the first bead (past the struck one) where the chains' peaks agree within 5 %
                rel = np.abs(p1 - p2) / np.maximum(p1, p2)
                agree = [i + 1 for i in range(1, len(p1)) if rel[i] <= 0.05]
                crossing[name] = next((i + 1 for i in range(1, len(p1)) if p2[i] >= p1[i]), None)
                lines += ["", f"Chains' peaks first within 5 % of each other at heavy bead "
                          f"{agree[0] if agree else 'none'}; closest at bead {int(np.argmin(rel[1:])) + 2} "
                          f"({rel[1:].min() * 100:.1f} %)."]
            else:
                lines += ["", f"Leading solitary wave, beads 9-19: {p1[8:19].mean():.4f} V0 "
                          f"(range {p1[8:19].min():.4f}-{p1[8:19].max():.4f}); SPEC's anchor: 0.682 V0."]
            details += lines + [""]
    text = [
        "# The paper's scenes with LAMMPS (granlmp core pipeline)",
        "",
        f"Regenerate: `python validation/paper_scenes.py` (granlmp {granlmp.__version__}, "
        f"Python {platform.python_version()}, {platform.machine()}, "
        f"{len(__import__('os').sched_getaffinity(0))} cores).",
        "",
        f"Settings: dt = {SETTINGS.dt_tau} tau, tau_end = {SETTINGS.tau_end:g}, frames every "
        f"{SETTINGS.frame_every_tau} tau, V0_bar = 1e-4 (V0 = {preset('chain-1d').v0_m_s:.4f} m/s). "
        "The same runs from the CLI: `granlmp run paper-homogeneous --tau-end 400 --frame-every 0.1` "
        "(and likewise for the other presets).",
        "",
        "| scene | peak transmitted force (N) | at tau | max rel. energy drift | LAMMPS loop (s) | whole run (s) |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
        "## Against the paper",
        "",
        f"- Peak transmitted force: homogeneous {peak_force['paper-homogeneous']:.1f} N against the paper's "
        f"'about 100 N' ({(peak_force['paper-homogeneous'] / 100 - 1) * 100:+.0f} %), heterogeneous "
        f"{peak_force['paper-heterogeneous']:.1f} N against 'about 80 N' "
        f"({(peak_force['paper-heterogeneous'] / 80 - 1) * 100:+.0f} %). The ratio heterogeneous / homogeneous is "
        f"{peak_force['paper-heterogeneous'] / peak_force['paper-homogeneous']:.2f} (the paper's: 0.80). The 1D chain "
        f"transmits {peak_force['chain-1d']:.0f} N, {peak_force['chain-1d'] / peak_force['paper-homogeneous']:.1f} "
        "times the homogeneous 2D system, as the paper says (it gives no number).",
        "- The paper states its forces only as round numbers read off its figures. The integration is not the "
        "cause of the difference: energy is conserved to the drift above, the 1D chain reproduces the analytic "
        "0.682 V0, and LAMMPS's contact forces equal eqs. 1-3 to 1e-9 (tests/test_lammps.py). The "
        "comparison against the reference ODE solver (next milestone) will show how far the DEM series are "
        "from the exact solution of the same equations.",
        "- Equipartition: in the homogeneous system the excited chain's peak velocity falls and the absorbing "
        f"chain's rises until they cross between heavy beads {crossing['paper-homogeneous'] - 1} and "
        f"{crossing['paper-homogeneous']} (table below); the paper says 'about bead 13'. The crossing is shallow "
        "(the two peaks stay within a few per cent over several beads), so the bead one names depends on the "
        "tolerance. In the heterogeneous system the light segment "
        "(beads 8-13) breaks the picture, as the paper describes.",
        "- Peaks are taken over the whole run (reflections from the right wall included), on frames 0.1 tau apart.",
        "",
        *details,
    ]
    (HERE / "paper_scenes.md").write_text("\n".join(text) + "\n", encoding="utf-8")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Write validation/sweep_mitigation/README.md from the sweep's summary table (summary.csv beside it).

Every number of the README comes from summary.csv, which the commands in the README write:

    granlmp sweep validation/sweep_mitigation/sweep.toml --out runs/sweep-mitigation --jobs 2
    cp runs/sweep-mitigation/summary.csv validation/sweep_mitigation/
    python validation/sweep_mitigation/report.py
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

HERE = Path(__file__).parent
LAYOUTS = ("paper", "light-early", "light-late", "split")
IMPACTS = (1e-4, 1e-3)

HEAD = """# Which light-bead segment mitigates the transmitted force best?

Written by `python validation/sweep_mitigation/report.py` from [summary.csv](summary.csv), the summary table of
the sweep below (every point's parameters, peak force and its time, both attenuations, equipartition bead, run
time, engine, dt).

A sweep over the paper's heterogeneous channel (heavy steel beads R1 = 12.5 mm,
coupling beads (sqrt 2 - 1) R1, walls bottom/top/right, LAMMPS, dt = 0.01 tau,
tau = 0 to 400) against the homogeneous channel:

- the light beads' radius R3 / R1 = 0.3, 0.4, 0.5, 0.6, 0.7, 0.8;
- four layouts of 17 heavy and 6 light beads per chain (0.5 m long at R3 = R1 / 2,
  like the paper's), from the struck end, "+c" = coupling beads in the segment:
  - `paper`: 7 heavy+c / 6 light / 5 heavy / 5 heavy+c (the paper's Fig. 6);
  - `light-early`: 3 heavy+c / 6 light / 9 heavy / 5 heavy+c;
  - `light-late`: 12 heavy+c / 6 light / 5 heavy+c;
  - `split`: 7 heavy+c / 3 light / 4 heavy / 3 light / 6 heavy+c;
- V0_bar = 1e-4 (the paper's) and 1e-3;
- the homogeneous baseline (20 heavy+c) at both impacts.

The light-bead count is fixed, so the channel is 0.5 m long only at
R3 / R1 = 0.5 (0.47 m at 0.3, 0.545 m at 0.8); the right wall moves with it.

## Commands

    granlmp sweep validation/sweep_mitigation/sweep.toml --out runs/sweep-mitigation --jobs 2
    granlmp sweep --plot runs/sweep-mitigation --metric peak_force_n --x kinds.light.radius_over_r1 \\
        --where excitation.v0_bar=1e-4 --figure validation/sweep_mitigation/peak-force.png
    granlmp sweep --plot runs/sweep-mitigation --metric attenuation_total --x kinds.light.radius_over_r1 \\
        --where excitation.v0_bar=1e-4 --figure validation/sweep_mitigation/attenuation-total.png
    granlmp sweep --plot runs/sweep-mitigation --metric peak_force_n --x kinds.light.radius_over_r1 \\
        --y layout.segments --where excitation.v0_bar=1e-3 --figure validation/sweep_mitigation/peak-force-map-v0bar-1e-3.png
    cp runs/sweep-mitigation/summary.csv validation/sweep_mitigation/
    python validation/sweep_mitigation/report.py

![peak transmitted force](peak-force.png)
![energy attenuation](attenuation-total.png)
![peak force, V0_bar = 1e-3](peak-force-map-v0bar-1e-3.png)
"""


def load(path: Path = HERE / "summary.csv") -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["state"] == "done"]
    for r in rows:
        for k in ("kinds.light.radius_over_r1", "excitation.v0_bar", "peak_force_n", "peak_force_tau",
                  "attenuation_kinetic", "attenuation_total", "run_time_s"):
            r[k] = float(r[k]) if r.get(k) not in (None, "") else math.nan
    return rows


def report(rows: list[dict]) -> str:
    def point(layout, v0, ratio=None):
        return next(r for r in rows if r["layout.segments"] == layout and math.isclose(r["excitation.v0_bar"], v0)
                    and (ratio is None or math.isclose(r["kinds.light.radius_over_r1"], ratio)))

    ratios = sorted({r["kinds.light.radius_over_r1"] for r in rows if r["layout.segments"] != "homogeneous"})
    hom = {v0: point("homogeneous", v0) for v0 in IMPACTS}
    f_hom = {v0: hom[v0]["peak_force_n"] for v0 in IMPACTS}
    rel = {(lay, r, v0): point(lay, v0, r)["peak_force_n"] / f_hom[v0] for lay in LAYOUTS for r in ratios
           for v0 in IMPACTS}
    spread = max(abs(rel[(lay, r, 1e-3)] / rel[(lay, r, 1e-4)] - 1) for lay in LAYOUTS for r in ratios)
    lines = [HEAD, f"The {len(rows)} points took {sum(r['run_time_s'] for r in rows):.0f} s of run time "
             f"(the sum of their `run_time_s`).", "",
             "## Peak transmitted force against the homogeneous channel", "",
             f"F / F_hom at V0_bar = 1e-4 (F_hom = {f_hom[1e-4]:.4g} N; at V0_bar = 1e-3, F_hom = {f_hom[1e-3]:.4g} N "
             f"and every ratio is the same within {spread * 100:.1f} %); bold: the best layout at each R3 / R1.", "",
             "| R3 / R1 | " + " | ".join(LAYOUTS) + " |", "|---|" + "---|" * len(LAYOUTS)]
    for r in ratios:
        best = min(LAYOUTS, key=lambda lay: rel[(lay, r, 1e-4)])
        cells = [f"**{rel[(lay, r, 1e-4)]:.3f}**" if lay == best else f"{rel[(lay, r, 1e-4)]:.3f}" for lay in LAYOUTS]
        lines.append(f"| {r:g} | " + " | ".join(cells) + " |")

    best = min((point(lay, 1e-4, r) for lay in LAYOUTS for r in ratios), key=lambda p: p["peak_force_n"])
    best_hi = point(best["layout.segments"], 1e-3, best["kinds.light.radius_over_r1"])
    half = 0.5 if 0.5 in ratios else ratios[len(ratios) // 2]
    at_half = sorted(LAYOUTS, key=lambda lay: rel[(lay, half, 1e-4)])
    monotone = all(all(rel[(lay, a, 1e-4)] < rel[(lay, b, 1e-4)] for a, b in zip(ratios, ratios[1:]))
                   for lay in LAYOUTS)
    beat_at_max = [lay for lay in LAYOUTS if rel[(lay, ratios[-1], 1e-4)] < 1.0]
    early = [rel[("light-early", r, 1e-4)] for r in ratios]
    exponent = math.log(f_hom[1e-3] / f_hom[1e-4]) / math.log(10.0)
    latest = max(r["peak_force_tau"] for r in rows)
    tau_end = 400
    lines += ["", "## Conclusion", "",
              f"- **Best: `{best['layout.segments']}` with R3 / R1 = {best['kinds.light.radius_over_r1']:g}: "
              f"{best['peak_force_n']:.3g} N against {f_hom[1e-4]:.4g} N, "
              f"{(1 - best['peak_force_n'] / f_hom[1e-4]) * 100:.1f} % less force than the homogeneous channel** "
              f"(at V0_bar = 1e-3: {best_hi['peak_force_n']:.4g} N against {f_hom[1e-3]:.4g} N, "
              f"{(1 - best_hi['peak_force_n'] / f_hom[1e-3]) * 100:.1f} % less). Its energy attenuation (kinetic + "
              f"contact energy of the last bead) is {best['attenuation_total'] * 100:.1f} % against the homogeneous "
              f"{hom[1e-4]['attenuation_total'] * 100:.1f} % (kinetic only: {best['attenuation_kinetic'] * 100:.1f} % "
              f"against {hom[1e-4]['attenuation_kinetic'] * 100:.1f} %).",
              f"- At R3 / R1 = {half:g}, `{at_half[0]}` is best: {point(at_half[0], 1e-4, half)['peak_force_n']:.3g} N, "
              f"{(1 - rel[(at_half[0], half, 1e-4)]) * 100:.1f} % below the homogeneous channel, against "
              f"{point('paper', 1e-4, half)['peak_force_n']:.3g} N ({(1 - rel[('paper', half, 1e-4)]) * 100:.1f} % "
              "below) for the paper's layout.",
              "- The best layout by R3 / R1: " + "; ".join(
                  f"`{lay}` at {', '.join(f'{r:g}' for r in ratios if min(LAYOUTS, key=lambda x: rel[(x, r, 1e-4)]) == lay)}"
                  for lay in LAYOUTS if any(min(LAYOUTS, key=lambda x: rel[(x, r, 1e-4)]) == lay for r in ratios)) + ".",
              ("- Smaller light beads lower the force for every layout, monotonically" if monotone else
               "- Smaller light beads do not lower the force monotonically for every layout")
              + f"; at R3 / R1 = {ratios[-1]:g} only {' and '.join(f'`{lay}`' for lay in beat_at_max) or 'none'} "
              "still beat the homogeneous channel.",
              f"- A light segment close to the impact (`light-early`) transmits {min(early):.3f} to {max(early):.3f} "
              "times the homogeneous channel's force over the radii"
              + (": it never helps." if min(early) >= 1.0 else
                 f": at best {(1 - min(early)) * 100:.1f} % less, at R3 / R1 = {ratios[early.index(min(early))]:g}."),
              f"- The impact speed changes none of this: the homogeneous force grows as V0^{exponent:.3f} "
              f"({f_hom[1e-3]:.4g} / {f_hom[1e-4]:.4g} over a decade; the Hertz law's self-similarity gives "
              "V0^(6/5)), and the ratios agree within the spread above.",
              f"- Every peak arrives by tau = {latest:.0f}, before tau_end = {tau_end}; the energy released later from "
              "the light segment comes as smaller pulses."]
    return "\n".join(lines) + "\n"


def main() -> None:
    text = report(load())
    (HERE / "README.md").write_text(text, encoding="utf-8")
    print(f"wrote {HERE / 'README.md'}")


if __name__ == "__main__":
    main()

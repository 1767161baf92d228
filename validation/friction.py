"""Does friction change what the paper measures? The paper's channels and a hexagonal strip with Coulomb friction.

    python validation/friction.py          # about a minute on 2 cores; writes validation/friction.md and its figure

Steel on steel has mu of about 0.1-0.3; the paper's contacts have none. Here every contact (bead-bead and
bead-wall) gets Mindlin's tangential spring (k_t = 8 G* a) capped at mu F_n (granlmp/model/friction.py), for mu =
0, 0.1, 0.3 and 0.5, in LAMMPS (the reference solver has no friction yet, so these runs are not checked against
it: each is run again at half its dt, and the table says by how much the two differ). Measured, per scene and mu:
the peak force on the right wall (the paper's transmitted force), the light segment's mitigation (the
heterogeneous channel's peak over the homogeneous one's), the share of the energy the absorbing chain holds at
the end, the share in the beads' spins, and what is neither kinetic nor the contacts' normal energy (the energy
sliding took plus the contacts' tangential elastic energy, which LAMMPS does not report apart).

Every number below is computed by this script.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import granlmp
from granlmp import Friction, RunSettings, engines
from granlmp.analysis import quantities as q
from granlmp.analysis.waves import analyse_waves
from granlmp.machine import machine_text

HERE = Path(__file__).parent
MUS = (0.0, 0.1, 0.3, 0.5)
SETTINGS = RunSettings(dt_tau=0.05, tau_end=700.0, frame_every_tau=0.5)


def with_friction(scene, mu: float):
    return scene.with_changes(friction=(Friction(("steel", "steel"), mu),) if mu else ())


def measure(scene, settings=SETTINGS) -> dict:
    s = engines.run("lammps", scene, None, settings, progress=False)
    e0 = s.total_energy[0]
    share = q.chain_energy_share(s)
    others = q.other_chains(s)
    spin = s.rotational_energy.sum(axis=1)[-1] / e0
    kinetic_and_normal = (s.kinetic_energy.sum(axis=1) + s.potential_energy.sum(axis=1))[-1] / e0
    peak, when = q.peak_transmitted_force(s)
    return {"series": s, "peak": peak, "when": when,
            "absorbing": float(sum(share[c][-1] for c in others if c in share)) if others else float("nan"),
            "spin": float(spin), "lost": float(1.0 - kinetic_and_normal - spin)}


HALF = RunSettings(dt_tau=SETTINGS.dt_tau / 2, tau_end=SETTINGS.tau_end, frame_every_tau=SETTINGS.frame_every_tau)
#: The largest change of a table's numbers at half the dt: the peak forces' (relative) and the shares' (of E0).
CHANGE = {"peak": 0.0, "shares": 0.0}


def measured(scene) -> dict:
    """:func:`measure` of ``scene``, and the same at half the dt, which only feeds CHANGE (the runs are not checked
    against the reference, which has no friction yet, so they are held to their own refinement)."""
    m, h = measure(scene), measure(scene, HALF)
    CHANGE["peak"] = max(CHANGE["peak"], abs(h["peak"] / m["peak"] - 1))
    CHANGE["shares"] = max(CHANGE["shares"], *(abs(h[k] - m[k]) for k in ("absorbing", "spin", "lost")
                                               if np.isfinite(m[k])))
    return m


def channels() -> tuple[list[str], dict]:
    hom, het = granlmp.preset("paper-homogeneous"), granlmp.preset("paper-heterogeneous")
    rows, data = [], {}
    for mu in MUS:
        a, b = measured(with_friction(hom, mu)), measured(with_friction(het, mu))
        data[mu] = (a, b)
        rows.append(f"| {mu:g} | {a['peak']:.4g} ({a['when']:.0f}) | {b['peak']:.4g} ({b['when']:.0f}) | "
                    f"{b['peak'] / a['peak']:.4f} | "
                    f"{a['absorbing']:.4f} | {b['absorbing']:.4f} | {a['spin']:.4f} | {b['spin']:.4f} | "
                    f"{a['lost']:.4f} | {b['lost']:.4f} |")
    return ["## 1. The paper's channels", "",
            f"The paper's homogeneous and heterogeneous channels (V0_bar = 1e-4, tau to {SETTINGS.tau_end:g}, LAMMPS "
            f"at dt = {SETTINGS.dt_tau:g} tau). Shares are of E0, at the run's end.", "",
            "| mu | peak force (N; at tau), homogeneous | heterogeneous | mitigation het / hom | absorbing chain's share, "
            "hom | het | in spins, hom | het | taken by sliding and held tangentially, hom | het |",
            "|---|---|---|---|---|---|---|---|---|---|", *rows], data


def strip() -> tuple[list[str], dict]:
    base = granlmp.hexagonal_strip(rows=7, beads=40, name="strip")
    rows, data = [], {}
    for mu in MUS:
        m = measured(with_friction(base, mu))
        wave = analyse_waves(m["series"]).chains[base.excitation.chain]
        m["arrival"] = float(wave.arrival_tau[34])
        data[mu] = m
        rows.append(f"| {mu:g} | {m['peak']:.4g} ({m['when']:.0f}) | {m['arrival']:.0f} | {m['spin']:.4f} | "
                    f"{m['lost']:.4f} |")
    return ["## 2. A hexagonal strip struck on its axis", "",
            "7 rows of 40 steel beads, the middle row's first bead struck (V0_bar = 1e-4); the peak force on the "
            "right wall is summed over the beads touching it.", "",
            "| mu | peak force on the right wall (N; at tau) | the pulse at the struck row's bead 35 (tau) | in spins | "
            "taken by sliding and held tangentially |", "|---|---|---|---|---|", *rows], data


def figure(channel_data: dict, strip_data: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    mus = list(channel_data)
    ax1.plot(mus, [channel_data[m][0]["peak"] for m in mus], "o-", label="homogeneous channel")
    ax1.plot(mus, [channel_data[m][1]["peak"] for m in mus], "s-", label="heterogeneous channel")
    ax1.plot(mus, [strip_data[m]["peak"] for m in mus], "^-", label="hexagonal strip (sum)")
    ax1.set_xlabel("friction coefficient mu")
    ax1.set_ylabel("peak force on the right wall (N)")
    ax1.legend()
    for k, (label, style) in enumerate((("homogeneous", "o-"), ("heterogeneous", "s-"))):
        ax2.plot(mus, [channel_data[m][k]["spin"] for m in mus], style, label=f"in spins, {label}")
        ax2.plot(mus, [channel_data[m][k]["lost"] for m in mus], style, alpha=0.5,
                 label=f"sliding + tangential, {label}")
    ax2.set_xlabel("friction coefficient mu")
    ax2.set_ylabel("share of E0 at the end")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> int:
    start = time.perf_counter()
    part1, channel_data = channels()
    part2, strip_data = strip()
    figure(channel_data, strip_data, HERE / "figures" / "friction.png")
    minutes = (time.perf_counter() - start) / 60
    text = ["# Friction in the paper's scenes (LAMMPS)", "",
            f"Written by `python validation/friction.py` in {minutes:.1f} min; {machine_text()}. What is measured and "
            "why: the script's docstring.", "", *part1, "", *part2, "",
            f"Every run again at half the dt: the peak forces change by at most {CHANGE['peak']:.1e} of themselves and "
            f"the shares by at most {CHANGE['shares']:.1e} of E0 (pointwise, the frictional channels' later motion is "
            "chaotic, as the frictionless ones' is, and parts at the half dt).", "",
            "Not yet measured (the reference solver and the series' tangential forces come next): the contacts' "
            "tangential elastic energy apart from what sliding took, and an independent solution of these runs.", "",
            "![friction](figures/friction.png)", ""]
    (HERE / "friction.md").write_text("\n".join(text))
    print(f"wrote {HERE / 'friction.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

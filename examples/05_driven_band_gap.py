"""A precompressed diatomic chain driven across its band gap: its bands, then a tone burst in a band and one in the gap.

The chain alternates the paper's heavy and light steel beads (mass ratio 8) and is precompressed by 50 N against
the right wall; it starts at rest, and an actuator pushes its first bead with a tone burst (a sine in a Hann
window) of 0.5 N, 1 % of the precompression, so the chain answers linearly. Its Bloch bands come from the
linearized dynamics of the static state (`granlmp modes SCENE --dispersion` gives the same), and inside the gap
the amplitude falls by exp(-mu) a cell, mu from the cell's transfer matrix. The script runs LAMMPS twice: the
burst at half the acoustic band's top passes along the chain, the one in the middle of the gap dies within a few
cells, at the rate mu (the burst's 40 cycles keep its spectrum inside the gap). It writes the scene file (with its
drive) for `granlmp run`, a figure of each cell's largest speed, and prints the decay fitted against mu.

    python examples/05_driven_band_gap.py [--out runs/examples/driven] [--tau-end 2000]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import granlmp
from granlmp import Precompression, RunSettings
from granlmp.model import ChannelLayout, Segment
from granlmp.model.drives import Drive, Signal
from granlmp.model.impact import Excitation
from granlmp.physics.linear import dispersion

CELLS = 24
F0 = 50.0          # N, the precompression
AMPLITUDE = 0.5    # N, the drive's
VELOCITY_SCALE = 1e-4   # m/s, the order of the driven bead's speed (the runs print it)


def chain() -> granlmp.Scene:
    het = granlmp.preset("paper-heterogeneous")
    layout = ChannelLayout(segments=tuple(Segment(k, 1) for _ in range(CELLS) for k in ("heavy", "light")),
                           chains=1, reference_kind="heavy", coupling_kind=None)
    return het.with_changes(name="diatomic", layout=layout, walls=("right",), precompression=Precompression(F0))


def driven(base: granlmp.Scene, omega: float, cycles: int) -> granlmp.Scene:
    burst = Signal("tone_burst", amplitude=AMPLITUDE, frequency_hz=omega / (2 * math.pi), cycles=cycles)
    # V0 is only the velocity scale (of the tolerance, of the figures): the beads' speeds, about 1e-4 m/s
    at_rest = Excitation(chain=1, index=1, v0_m_s=VELOCITY_SCALE, at_rest=True)
    return base.with_changes(drives=(Drive(1, 1, burst, name="actuator"),), excitation=at_rest)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/examples/driven"))
    parser.add_argument("--tau-end", type=float, default=2000.0,
                        help="the longest a run may last (tau); each lasts its burst and a tenth more")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    base = chain()
    bands = dispersion(granlmp.prepare(base))
    (low, high), = bands.gaps
    print(f"{base.name}: {2 * CELLS} beads; acoustic band up to {low:.5g} rad/s, gap to {high:.5g} rad/s, optical "
          f"band to {bands.omega.max():.5g} rad/s")
    per_tau = math.sqrt(base.zeta)   # rad/s per rad/tau
    runs = {}
    for label, omega, cycles in (("band", 0.5 * low, 12), ("gap", 0.5 * (low + high), 40)):
        scene = driven(base, omega, cycles)
        period_tau = 2 * math.pi / omega * per_tau
        dt = float(f"{period_tau / 100:.3g}")   # 100 steps a period; the contacts' own time is longer
        settings = RunSettings(dt_tau=dt, tau_end=min(args.tau_end, 1.1 * cycles * period_tau),
                               frame_every_tau=10 * dt)
        if label == "gap":
            path = args.out / "diatomic-gap.toml"
            path.write_text(scene.to_toml(settings))
            print(f"scene file: {path} (granlmp run {path})")
        s = granlmp.run_lammps(scene, args.out / label, settings, force=True, progress=False)
        heavy = [s.prepared.bead_position(1, 2 * n - 1) for n in range(1, CELLS + 1)]
        runs[label] = (omega, np.abs(s.vx[:, heavy]).max(axis=0))
        print(f"{label}: omega = {omega:.5g} rad/s, dt = {settings.dt_tau:g} tau; the drive did "
              f"{s.drive_work[-1]:.3g} J of work; largest speed at cell 1 {runs[label][1][0]:.3g} m/s, at cell "
              f"{CELLS // 2} {runs[label][1][CELLS // 2 - 1]:.3g} m/s")
    omega, peak = runs["gap"]
    cells = np.arange(1, CELLS + 1)
    mu = float(bands.decay_per_cell(omega))
    fitted = -np.polyfit(cells[:4], np.log(peak[:4]), 1)[0]   # beyond, the burst's leak past the gap's edges
    print(f"in the gap the amplitude falls by exp(-mu) a cell: mu = {mu:.4f} from the transfer matrix, {fitted:.4f} "
          f"fitted over cells 1-4 ({fitted / mu - 1:+.2%})")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, (w, p) in runs.items():
        ax.semilogy(cells, p, "o-", ms=3, lw=0.8, label=f"{label}: {w:.4g} rad/s")
    ax.semilogy(cells, peak[0] * np.exp(-mu * (cells - 1)), "k--", lw=0.8, label=r"$e^{-\mu n}$, transfer matrix")
    ax.set_ylim(bottom=0.1 * min(p.min() for _, p in runs.values()))   # the line goes on below the burst's floor
    ax.set(xlabel="cell n (heavy bead)", ylabel="largest |vx| (m/s)", title=f"{base.name}: a tone burst of {AMPLITUDE} N")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = args.out / "band-gap.png"
    fig.savefig(path, dpi=120)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()

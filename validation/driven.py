"""A precompressed diatomic chain driven across its band gap; writes validation/driven.md and its figure.

    python validation/driven.py          # a few minutes on 2 cores

The chain: 40 cells of the paper's heavy and light beads (mass ratio 8), precompressed by F0 = 50 N against the
right wall, at rest; bead 1 driven by a force along the chain of 1 % of F0 (linear: the contacts' overlaps
change by about 1 %). Its bands come from the linearized dynamics of the static state (granlmp/physics/linear.py:
the Bloch bands of the cell and, inside a gap, the decay rate mu per cell of its transfer matrix). Checked:

1. Transmission spectrum: a linear chirp across both bands and the gap; the spectrum of the contact force
   30 cells in over the drive's spectrum (granlmp/analysis/spectra.py). Pass bands transmit, the gap does not.
2. Decay inside the gap: tone bursts of 40 cycles at frequencies across the gap; the largest velocity of each
   cell's heavy bead falls as exp(-mu n) with the cell number n, mu from the transfer matrix; fitted over the
   first cells, where the amplitude stands above the leak of the burst's band-edge content.
3. The engines: LAMMPS against the reference's velocity Verlet at the same dt (the same trajectory to the static
   state's rounding in LAMMPS's coordinates), against DOP853, and each engine's energy balance E(t) = W(t), the
   drive's work.

Every number below is computed by this script (and says which run it comes from).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import granlmp
from granlmp import Precompression, RunSettings, engines
from granlmp.analysis.spectra import spectrum, transmission
from granlmp.machine import machine_text
from granlmp.model import ChannelLayout, Segment
from granlmp.model.drives import Drive, Signal
from granlmp.model.impact import Excitation
from granlmp.physics.linear import dispersion

HERE = Path(__file__).parent
FIGURE = HERE / "figures" / "driven.png"
F0 = 50.0
AMPLITUDE = 0.01 * F0
CELLS = 40
RECEIVER_CELL = 30


def chain():
    """(the undriven precompressed diatomic chain, its Bloch bands)."""
    het = granlmp.preset("paper-heterogeneous")
    layout = ChannelLayout(segments=tuple(Segment(k, 1) for _ in range(CELLS) for k in ("heavy", "light")),
                           chains=1, reference_kind="heavy", coupling_kind=None)
    base = het.with_changes(name="diatomic-driven", layout=layout, walls=("right",), precompression=Precompression(F0))
    return base, dispersion(granlmp.prepare(base))


def driven(base, signal: Signal):
    exc = Excitation(chain=1, index=1, v0_bar=base.v0_bar, at_rest=True)
    return base.with_changes(drives=(Drive(1, 1, signal, name="actuator"),), excitation=exc)


def settings_for(scene, omega_max: float, tau_end: float) -> RunSettings:
    """dt a 1/100 of the shortest period the run holds; frames 10 a period of omega_max."""
    period_tau = 2 * math.pi / omega_max * math.sqrt(scene.zeta)
    dt = float(f"{period_tau / 100:.3g}")
    frame_steps = 10
    return RunSettings(dt_tau=dt, tau_end=tau_end, frame_every_tau=frame_steps * dt)


def part_transmission(base, bands) -> tuple[list[str], dict]:
    top = float(bands.omega.max())
    (low, high), = bands.gaps
    f0, f1 = 0.05 * low / (2 * math.pi), 1.25 * top / (2 * math.pi)
    duration = 2000.0 / f1   # a sweep over 2000 periods of its top frequency
    # in the first half of the run: the second lets the response cross the chain before the record ends
    scene = driven(base, Signal("chirp", amplitude=AMPLITUDE, start_hz=f0, end_hz=f1, duration_s=duration,
                                start_s=0.5 * duration))
    tau_end = 2.0 * duration * math.sqrt(scene.zeta)
    st = settings_for(scene, 1.3 * top, tau_end)
    start = time.perf_counter()
    s = engines.run("lammps", scene, None, st)
    elapsed = time.perf_counter() - start
    tr = transmission(s, f"contact:1:{2 * RECEIVER_CELL - 1}", "drive:actuator")
    w = tr.omega
    acoustic = (w > 0.2 * low) & (w < 0.9 * low)
    gap = (w > low + 0.2 * (high - low)) & (w < high - 0.2 * (high - low))
    optical = (w > high + 0.1 * (top - high)) & (w < top - 0.1 * (top - high))
    median = {k: float(np.median(tr.magnitude[m])) for k, m in (("acoustic", acoustic), ("gap", gap),
                                                                   ("optical", optical))}
    lines = ["## 1. Transmission spectrum", "",
             f"LAMMPS, a linear chirp of {AMPLITUDE:g} N from {f0:.4g} to {f1:.4g} Hz over {duration * 1e3:.3g} ms on "
             f"bead 1, from a quarter of a run twice as long, dt = {st.dt_tau:g} tau, frames every {st.frame_every_tau:g} tau ({elapsed:.0f} s). The "
             f"transmission is |X(f)| of the contact force between beads {2 * RECEIVER_CELL - 1} and "
             f"{2 * RECEIVER_CELL} (cell {RECEIVER_CELL}) over |X(f)| of the drive's force.", "",
             f"Bands of the cell (granlmp/physics/linear.py): acoustic 0 to {low:.6g} rad/s, gap to {high:.6g} rad/s, "
             f"optical to {top:.6g} rad/s (textbook edges sqrt(2k/m_heavy), sqrt(2k/m_light), "
             f"sqrt(2k (1/m_1 + 1/m_2)); tests/test_linear_modes.py holds them to 1e-9).", "",
             "| stretch | median transmission |", "|---|---|"]
    for k in ("acoustic", "gap", "optical"):
        lines.append(f"| {'gap (middle 60 %)' if k == 'gap' else k + ' band'} | {median[k]:.3g} |")
    floor = math.exp(-RECEIVER_CELL * float(bands.decay_per_cell(0.5 * (low + high))))
    lines += ["", f"The gap transmits {median['gap'] / median['acoustic']:.2g} of the acoustic band's median "
              f"({20 * math.log10(median['gap'] / median['acoustic']):.0f} dB). That is the spectra's floor, not the "
              f"chain's: the transfer matrix gives exp(-{RECEIVER_CELL} mu) = {floor:.1g} at the gap's middle, far "
              f"below the leakage of the bands' ringing, which the record cuts off at its end (the transmission "
              f"takes no window, granlmp/analysis/spectra.py says why; part 2 measures the decay itself).", ""]
    return lines, {"tr": tr, "low": low, "high": high, "top": top, "median": median}


def part_decay(base, bands) -> tuple[list[str], dict]:
    (low, high), = bands.gaps
    lines = ["## 2. Decay inside the gap", "",
             "LAMMPS, tone bursts of 40 cycles (Hann window) of the drive's amplitude; the largest |vx| of each cell's "
             "heavy bead over the run, fitted as exp(-mu n) over cells 1-4 (least squares on its logarithm; further "
             "in, below about exp(-8) of cell 1, the burst's spectrum beyond the gap's edges, which its window "
             "does not quite remove, passes and sets the floor the figure shows).", "",
             "| omega (rad/s) | where | mu, transfer matrix | mu, fitted | difference |", "|---|---|---|---|---|"]
    profiles = []
    for share in (0.3, 0.5, 0.7):
        omega = low + share * (high - low)
        f = omega / (2 * math.pi)
        scene = driven(base, Signal("tone_burst", amplitude=AMPLITUDE, frequency_hz=f, cycles=40))
        tau_end = (40 / f) * math.sqrt(scene.zeta) * 1.05
        s = engines.run("lammps", scene, None, settings_for(scene, omega, tau_end))
        p = s.prepared
        heavy = np.array([p.bead_position(1, 2 * n - 1) for n in range(1, CELLS + 1)])
        peak = np.abs(s.vx[:, heavy]).max(axis=0)
        cells = np.arange(1, CELLS + 1)
        fit = cells <= 4
        mu_fit = -np.polyfit(cells[fit], np.log(peak[fit]), 1)[0]
        mu = float(bands.decay_per_cell(omega))
        lines.append(f"| {omega:.6g} | {share:.0%} across | {mu:.4f} | {mu_fit:.4f} | {mu_fit / mu - 1:+.2%} |")
        profiles.append((omega, mu, cells, peak))
    lines += ["", "The floor is the burst's own: its spectrum's reach past the gap's edges falls as the burst grows "
              "longer, and so does the floor (the median over cells 11-40 of the largest |vx|, over cell 1's, at the "
              "gap's middle):", "", "| cycles | floor / cell 1 |", "|---|---|"]
    omega = 0.5 * (low + high)
    for cycles in (20, 40, 80):
        f = omega / (2 * math.pi)
        scene = driven(base, Signal("tone_burst", amplitude=AMPLITUDE, frequency_hz=f, cycles=cycles))
        s = engines.run("lammps", scene, None, settings_for(scene, omega, (cycles / f) * math.sqrt(scene.zeta) * 1.05))
        heavy = np.array([s.prepared.bead_position(1, 2 * n - 1) for n in range(1, CELLS + 1)])
        peak = np.abs(s.vx[:, heavy]).max(axis=0)
        lines.append(f"| {cycles} | {np.median(peak[10:]) / peak[0]:.2g} |")
    lines.append("")
    return lines, {"profiles": profiles}


def part_engines(base, bands) -> list[str]:
    (low, _), = bands.gaps
    f = 0.5 * low / (2 * math.pi)
    scene = driven(base, Signal("tone_burst", amplitude=AMPLITUDE, frequency_hz=f, cycles=6))
    st = RunSettings(dt_tau=0.01, tau_end=300.0, frame_every_tau=0.1)
    runs = {e: engines.run(e, scene, None, st) for e in ("lammps", "verlet", "rk4", "dop853")}
    vmax = np.abs(runs["dop853"].vx).max()
    lines = ["## 3. The engines", "",
             f"A tone burst of 6 cycles at half the acoustic band's top ({f:.5g} Hz), dt = 0.01 tau, tau 300 "
             f"(largest |vx| {vmax:.3g} m/s).", "",
             "| pair | max abs vx difference / max abs vx |", "|---|---|"]
    for a, b in (("lammps", "verlet"), ("lammps", "dop853"), ("verlet", "dop853"), ("rk4", "dop853")):
        lines.append(f"| {a} - {b} | {np.abs(runs[a].vx - runs[b].vx).max() / vmax:.2g} |")
    lines += ["", "| engine | drive's work at the end (J) | max abs(E - E_impact - W) / max E | work integrated |",
              "|---|---|---|---|"]
    for e, s in runs.items():
        balance = np.abs(s.balance_energy - s.balance_energy[0]).max() / s.total_energy.max()
        lines.append(f"| {e} | {s.drive_work[-1]:.6g} | {balance:.2g} | {s.attrs['drive_work_method']} |")
    weak = driven(base, Signal("tone_burst", amplitude=AMPLITUDE * 1e-5, frequency_hz=f, cycles=6))
    weak_gap = np.abs(engines.run("lammps", weak, None, st).vx - engines.run("verlet", weak, None, st).vx).max()
    gap = np.abs(runs["lammps"].vx - runs["verlet"].vx).max()
    lines += ["", f"LAMMPS and Verlet differ by {gap:.2g} m/s at most; with the drive 1e5 times weaker, by "
              f"{weak_gap:.2g} m/s. The difference does not scale with the drive: it is the motion that the static "
              f"state's rounding in LAMMPS's coordinates (positions of 17 digits in its data file) sets off, not the "
              f"drive's. On a chain without precompression the two agree to 1e-9 V0 (tests/test_drives.py).", ""]
    return lines


def figure(trans: dict, decay: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    tr = trans["tr"]
    a.semilogy(tr.omega, tr.magnitude, lw=0.8, color="C0")
    a.axvspan(trans["low"], trans["high"], color="0.85", label="gap (linear modes)")
    a.axvline(trans["top"], color="0.4", ls="--", lw=0.8, label="optical top")
    a.set(xlim=(0.05 * trans["low"], 1.2 * trans["top"]), xlabel=r"$\omega$ (rad/s)",
          ylabel=f"|X| contact {RECEIVER_CELL} / |X| drive", title="transmission of a chirp")
    a.legend(fontsize=8)
    for n, (omega, mu, cells, peak) in enumerate(decay["profiles"]):
        b.semilogy(cells, peak, "o", ms=3, color=f"C{n}", label=fr"$\omega$ = {omega:.4g} rad/s")
        b.semilogy(cells, peak[0] * np.exp(-mu * (cells - 1)), "-", lw=0.8, color=f"C{n}")
    b.set_ylim(bottom=0.1 * min(p.min() for _, _, _, p in decay["profiles"]))
    b.set(xlabel="cell n", ylabel="largest |vx| of the heavy bead (m/s)",
          title=r"inside the gap: measured (dots), $e^{-\mu n}$ (lines)")
    b.legend(fontsize=8)
    fig.tight_layout()
    FIGURE.parent.mkdir(exist_ok=True)
    fig.savefig(FIGURE, dpi=120)
    plt.close(fig)


def main() -> int:
    start = time.perf_counter()
    base, bands = chain()
    text = ["# A driven precompressed diatomic chain", "",
            f"Written by `python validation/driven.py` ({machine_text()}). {CELLS} cells of heavy and light beads, "
            f"F0 = {F0:g} N, the drive {AMPLITUDE:g} N on bead 1 along the chain.", "",
            "![transmission and gap decay](figures/driven.png)", ""]
    t_lines, trans = part_transmission(base, bands)
    d_lines, decay = part_decay(base, bands)
    text += t_lines + d_lines + part_engines(base, bands)
    figure(trans, decay)
    text.append(f"Total {time.perf_counter() - start:.0f} s.")
    (HERE / "driven.md").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    return 0


if __name__ == "__main__":
    sys.exit(main())

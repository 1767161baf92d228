"""The leading pulse of Hertz chains against the literature; writes validation/waves.md and its figure.

    python validation/waves.py          # about two minutes on 2 cores

Every run is LAMMPS as `granlmp run --dt` makes it (dt scaled with the pulse's duration), analysed by
granlmp/analysis/waves.py. Every expected value names its formula and source; every number is computed here.

1. Nesterenko's solitary wave in a free 40-bead steel chain over four decades of impact speed: the speed
   against V_s = (16/25)^(1/5) c^(4/5) v_m^(1/5), c^2 = 2 E / (pi rho (1 - nu^2)) (Nesterenko, Dynamics of
   Heterogeneous Materials, 2001, sec. 1.1), its exponent fitted over the decades, and the width at half
   height against the continuum wave's cos^4 profile (1.81 diameters) and the Gaussian through a bead's peak
   and its neighbours.
2. The precompressed chain (F0 = 50 N): the solitary wave's speed against the Nesterenko-Daraio curve
   V_s(F_m, F0) = c0 (1 / (f^(2/3) - 1)) [4/15 (3 + 2 f^(5/3) - 5 f^(2/3))]^(1/2), f = F_m / F0 (Daraio,
   Nesterenko, Herbold & Jin, PRE 73, 026610, 2006, eq. 3; F_m the wave's largest contact force), with c0 the
   discrete chain's long-wave sound speed a sqrt(k_lin / m), k_lin = (3/2) k^(2/3) F0^(1/3).
3. A mass interface (the paper's light beads, mass ratio 1/8) crossed both ways: the peak force carried
   across and the energy past it (reported: the literature gives these by figure, not by formula).
4. The leading pulse's decay with distance in a hexagonal strip struck on its axis and along the paper's
   channel: exponential and power-law fits (reported beside the 2D networks' literature: exponential in
   networks of chains, Leonard, Ponson & Daraio 2014; a power law in hexagonal lattices, Leonard, Chong,
   Kevrekidis & Daraio 2014).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import granlmp
from granlmp import Precompression, RunSettings, run_lammps
from granlmp.analysis.waves import CONTINUUM_FWHM_DIAMETERS, analyse_waves
from granlmp.machine import machine_text
from granlmp.model import ChannelLayout, Segment

HERE = Path(__file__).parent
FIGURE = HERE / "figures" / "waves.png"
V0_BARS = (1e-6, 1e-5, 1e-4, 1e-3)
F0 = 50.0


def run(scene, v0_bar: float, beads_reached: int, frames_per_width: int = 40):
    """LAMMPS on ``scene``, dt and frames scaled with the pulse's duration (which goes as V0^(-1/5)), long enough
    for the pulse to cross about ``beads_reached`` beads (7.6 tau a bead at V0_bar 1e-4)."""
    scale = (v0_bar / 1e-4) ** -0.2
    settings = RunSettings(dt_tau=0.01 * scale, tau_end=7.6 * beads_reached * scale,
                           frame_every_tau=12.0 * scale / frames_per_width)
    return run_lammps(scene, None, settings, progress=False)


def nesterenko_c(material) -> float:
    return math.sqrt(2 * material.youngs_modulus_pa / (math.pi * material.density_kg_m3 * (1 - material.poisson_ratio ** 2)))


def part_one() -> tuple[list[str], dict]:
    rows, data = [], {"v_m": [], "speed": []}
    for v0_bar in V0_BARS:
        series = run(granlmp.chain_1d(40, walls=(), v0_bar=v0_bar), v0_bar, 36)
        chain = analyse_waves(series).chains[1]
        (stretch,) = chain.fitted
        inside = np.isin(chain.index, stretch.speed_fit.beads)
        v_m = float(np.mean(chain.peak_v0[inside & (chain.index >= 9)])) * series.v0_m_s
        c = nesterenko_c(series.scene.materials[0])
        expected = (16 / 25) ** 0.2 * c ** 0.8 * v_m ** 0.2
        k = int(np.argmax(series.vx[:, 19]))
        r = float(np.mean(series.vx[k, [18, 20]] / series.vx[k, 19]))
        gaussian = 2 * math.sqrt(2 * math.log(2)) / math.sqrt(2 * math.log(1 / r))
        data["v_m"].append(v_m)
        data["speed"].append(stretch.speed_m_s)
        rows.append(f"| {v0_bar:g} | {series.v0_m_s:.4g} | {v_m:.5g} | {expected:.5g} | {stretch.speed_m_s:.5g} | "
                    f"{stretch.speed_m_s / expected - 1:+.3%} | {stretch.width_diameters:.4g} | {gaussian:.4g} |")
    exponent = float(np.polyfit(np.log(data["v_m"]), np.log(data["speed"]), 1)[0])
    text = ["## 1. Nesterenko's solitary wave: a free 40-bead steel chain", "",
            "Expected: V_s = (16/25)^(1/5) c^(4/5) v_m^(1/5), c^2 = 2 E / (pi rho (1 - nu^2)) (Nesterenko 2001, sec. "
            "1.1); v_m is the wave's peak bead velocity, measured (beads 9 on, where the wave has formed). Widths at "
            "half height in bead diameters: measured (the pulse's duration at half height at each fitted bead "
            "times the speed, median), and the Gaussian through a bead's peak and its two neighbours at that frame "
            f"(bead 20). The continuum wave's cos^4 profile has {CONTINUUM_FWHM_DIAMETERS:.3f}.", "",
            "| V0_bar | V0 (m/s) | v_m (m/s) | V_s expected (m/s) | V_s measured (m/s) | difference | width (diameters) "
            "| Gaussian through 3 beads |", "|---|---|---|---|---|---|---|---|", *rows, "",
            f"Fitted exponent of V_s against v_m over the four decades: **{exponent:.7f}** (expected 1/5). The "
            "discrete chain's wave runs a fixed fraction below the continuum's at every speed, and is narrower "
            "than its cos^4 profile: its peak is close to a Gaussian's, whose width it matches."]
    return text, data


def sound_speed(p) -> float:
    """c0 = a sqrt(k_lin / m) of a 1D chain of the preset's beads under F0."""
    k = float(p.network.pair_k[0])
    k_lin = 1.5 * k ** (2 / 3) * F0 ** (1 / 3)
    return 2 * float(p.radius[0]) * math.sqrt(k_lin / float(p.mass[0]))


def daraio_speed(c0: float, f: float) -> float:
    return c0 / (f ** (2 / 3) - 1) * math.sqrt(4 / 15 * (3 + 2 * f ** (5 / 3) - 5 * f ** (2 / 3)))


def part_two() -> tuple[list[str], dict]:
    rows, data = [], {"f": [], "ratio": []}
    c0 = None
    for v0_bar in (3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3):
        scene = granlmp.chain_1d(60, v0_bar=v0_bar).with_changes(precompression=Precompression(F0))
        series = run(scene, v0_bar, 50)
        c0 = sound_speed(series.prepared)
        chain = analyse_waves(series).chains[1]
        (stretch, *_) = chain.fitted
        inside = np.isin(chain.index, stretch.speed_fit.beads) & (chain.index < 40)
        f_m = float(np.median(chain.peak_force_n[inside] + chain.static_force_n[inside]))
        f = f_m / F0
        expected = daraio_speed(c0, f)
        data["f"].append(f)
        data["ratio"].append(stretch.speed_m_s / c0)
        rows.append(f"| {v0_bar:g} | {f_m:.5g} | {f:.4g} | {expected:.5g} | {stretch.speed_m_s:.5g} | "
                    f"{stretch.speed_m_s / expected - 1:+.3%} |")
    text = ["## 2. The precompressed chain: V_s(F_m, F0)", "",
            f"A 60-bead steel chain under F0 = {F0:g} N against its right wall, struck at the speeds below. F_m: the "
            "leading pulse's largest contact force (its dynamic peak plus F0; median over the fitted contacts before "
            "bead 40). Expected: the Nesterenko-Daraio curve (PRE 73, 026610, 2006, eq. 3) with the discrete "
            f"chain's long-wave sound speed c0 = a sqrt(k_lin / m) = {c0:.5g} m/s, k_lin = (3/2) k^(2/3) F0^(1/3).", "",
            "| V0_bar | F_m (N) | F_m / F0 | V_s expected (m/s) | V_s measured (m/s) | difference |",
            "|---|---|---|---|---|---|", *rows, "",
            "Weak pulses (F_m / F0 near 1) run at the sound speed and spread (the chain is dispersive: their "
            "leading peak lags the long-wave speed); strong ones approach the free chain's solitary wave, whose "
            "speed the curve joins."]
    return text, data


#: Beads past a mass interface where its leading transmitted pulse is taken as formed (its peak steady there).
FORMED_AFTER = 30


def part_three() -> list[str]:
    het = granlmp.preset("paper-heterogeneous")
    rows, steady = [], 0.0
    for first, second in (("heavy", "light"), ("light", "heavy")):
        scene = het.with_changes(name=f"{first}-{second}", walls=(), layout=ChannelLayout(
            segments=(Segment(first, 20), Segment(second, FORMED_AFTER + 10)), chains=1, reference_kind="heavy",
            coupling_kind=None))
        series = run(scene, 1e-4, 100)
        waves = analyse_waves(series)
        (interface,) = waves.interfaces
        (wave,) = waves.chains.values()
        m1, m2 = series.prepared.mass[19], series.prepared.mass[20]
        incident, transmitted = wave.peak_v0[14], wave.peak_v0[19 + FORMED_AFTER]   # beads 15 and 20 + 30
        steady = max(steady, abs(wave.peak_v0[19 + FORMED_AFTER + 5] / transmitted - 1))
        expected = 2 * m1 / (m1 + m2)
        measured = transmitted / incident
        rows.append(f"| {first} -> {second} | {interface.mass_ratio:.4g} | {interface.force_ratio:.4g} | "
                    f"{interface.energy_transmitted:.4g} | {expected:.4g} | {measured:.4g} | "
                    f"{100 * (measured / expected - 1):+.1f}% |")
    return ["## 3. A mass interface", "",
            f"Free chains of 20 beads of one kind then {FORMED_AFTER + 10} of the other (the paper's steel beads, "
            "R2 = R1 / 2), struck on the first bead at V0_bar = 1e-4. Measured (granlmp/analysis/waves.py): the "
            "leading peak force 4 contacts past the interface over 4 contacts before it, the share of the chain's "
            "energy past the interface once the transmitted pulse is 4 beads through, and the leading transmitted "
            f"pulse's peak velocity {FORMED_AFTER} beads past the interface (formed: 5 beads on it differs by "
            f"{steady:.1e}) over the "
            "incident's (bead 15). Expected for the last: the quasi-particle model of Tichler et al. (PRL 111, "
            "048001, 2013: a solitary wave collides with the interface as a particle of an effective mass, "
            "conserving energy and momentum), here in one dimension, where a solitary wave's shape in bead units "
            "is the same in both chains (the Hertz chain's equations scale out m, k and the amplitude), so that "
            "the effective masses are in the ratio of the bead masses and the transmitted wave leaves at "
            "2 m1 / (m1 + m2) of the incident's velocity, as in a binary collision. The literature (Nesterenko "
            "2001, ch. 1; Vergara, PRL 95, 108002, 2005) shows the rest by figure: from heavy to light a train "
            "of solitary waves goes on and nothing comes back compressed; from light to heavy a part is "
            "reflected.", "",
            "| crossing | mass ratio | peak force after / before | energy past it | transmitted velocity, "
            "quasi-particle | measured | difference |", "|---|---|---|---|---|---|---|", *rows, "",
            "The quasi-particle collision, built by its authors for a front parallel to an interface of two "
            "hexagonal lattices, underestimates the leading pulse a one-dimensional chain transmits: the beads at "
            "the interface pass it more than one collision of the two waves' effective masses would."]


def part_four() -> list[str]:
    rows = []
    for label, scene, chain in (("hexagonal strip, 7 rows of 40, struck on its axis",
                                 granlmp.hexagonal_strip(rows=7, beads=40, walls=("bottom", "top")), 4),
                                ("the paper's homogeneous channel, excited chain", granlmp.preset("paper-homogeneous")
                                 .with_changes(walls=("bottom", "top")), 1)):
        series = run(scene, 1e-4, 40)
        wave = analyse_waves(series, [chain]).chains[chain]
        for st in wave.fitted:
            if st.exponential is None:
                continue
            lam = st.decay_length_m / float(np.median(wave.diameter_m))
            rows.append(f"| {label} | {st.first}-{st.last} | {lam:.4g} | {st.exponential.rms:.2g} | "
                        f"{st.decay_exponent:.4g} | {st.power.rms:.2g} | "
                        f"{'exponential' if st.exponential.rms < st.power.rms else 'power law'} |")
    return ["## 4. Decay of the leading pulse in 2D", "",
            "The leading peak velocity against distance from the struck bead, fitted over the beads at least 5 from "
            "either end, as A exp(-d / lambda) and as A d^-p (least squares on ln v; rms residual in ln v). The "
            "literature: exponential decay in networks of chains (Leonard, Ponson & Daraio, 2014), a power law in "
            "hexagonal packings struck on their axis (Leonard, Chong, Kevrekidis & Daraio, 2014).", "",
            "| scene | beads | decay length (diameters) | rms | power-law exponent | rms | the better fit |",
            "|---|---|---|---|---|---|---|", *rows]


def figure(one: dict, two: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.4), constrained_layout=True)
    v = np.array(one["v_m"])
    c = nesterenko_c(granlmp.model.STEEL)
    a.loglog(v, one["speed"], "o", label="LAMMPS, free chain")
    grid = np.geomspace(v.min() / 2, v.max() * 2, 50)
    a.loglog(grid, (16 / 25) ** 0.2 * c ** 0.8 * grid ** 0.2, "-", lw=1, label="Nesterenko: (16/25)^(1/5) c^(4/5) v_m^(1/5)")
    a.set(xlabel="peak bead velocity v_m (m/s)", ylabel="wave speed (m/s)", title="solitary wave speed")
    a.legend(fontsize=8)
    f = np.array(two["f"])
    fine = np.linspace(1.001, f.max() * 1.1, 200)
    b.plot(fine, [daraio_speed(1.0, x) for x in fine], "-", lw=1, label="Nesterenko-Daraio V_s / c0")
    b.plot(f, two["ratio"], "o", label="LAMMPS, F0 = 50 N")
    b.set(xlabel="F_m / F0", ylabel="V_s / c0", title="precompressed chain", xscale="log")
    b.legend(fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3, which="both")
    fig.savefig(FIGURE, dpi=110)
    plt.close(fig)


def main() -> int:
    start = time.perf_counter()
    one, data_one = part_one()
    two, data_two = part_two()
    three, four = part_three(), part_four()
    FIGURE.parent.mkdir(exist_ok=True)
    figure(data_one, data_two)
    text = ["# The leading pulse of Hertz chains against the literature", "",
            f"Written by `python validation/waves.py` in {(time.perf_counter() - start) / 60:.1f} min; "
            f"{machine_text()}. Definitions of every measured quantity: granlmp/analysis/waves.py.", "",
            *one, "", *two, "", "![speeds](figures/waves.png)", "", *three, "", *four, ""]
    (HERE / "waves.md").write_text("\n".join(text), encoding="utf-8")
    print(f"wrote {HERE / 'waves.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

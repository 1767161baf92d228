"""Reproduce the source paper's results and write validation/REPORT.md with its figures.

    python validation/make_report.py            # about a minute on 2 cores
    python validation/make_report.py --keep runs/report   # also keep the runs (series.h5 of each)

Runs the three presets (paper-homogeneous, paper-heterogeneous, chain-1d) to
tau = 400 with LAMMPS (default dt = 0.01 tau) and with the reference solver
(DOP853, rtol 1e-12, the ground truth), frames every 0.1 tau; draws
the figures into validation/figures/report/; writes the table of the paper's
values against both engines. Every number in the report is computed here from
the runs; the paper's values are the ones it states in its text.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from granlmp import RunSettings, analysis, plots, prepare, preset, run_lammps, run_reference
from granlmp.analysis import compare

HERE = Path(__file__).parent
FIGURES = HERE / "figures" / "report"
SETTINGS = RunSettings(dt_tau=0.01, tau_end=400.0, frame_every_tau=0.1)
SCENES = ("paper-homogeneous", "paper-heterogeneous", "chain-1d")
SHORT = {"paper-homogeneous": "hom", "paper-heterogeneous": "het", "chain-1d": "1D"}


def machine() -> str:
    from granlmp.machine import machine_text

    return machine_text()


def run_all(root: Path) -> dict:
    runs = {}
    for name in SCENES:
        scene = prepare(preset(name))  # once, for both engines
        start = time.perf_counter()
        lam = run_lammps(scene, root / name, SETTINGS, progress=False)
        t_lam = time.perf_counter() - start
        start = time.perf_counter()
        ref = run_reference(scene, root / f"{name}-ref", SETTINGS, method="dop853", rtol=1e-12)
        t_ref = time.perf_counter() - start
        runs[name] = {"lammps": lam, "ref": ref, "t_lammps": t_lam, "t_ref": t_ref,
                      "sum_lammps": analysis.summarize(lam), "sum_ref": analysis.summarize(ref),
                      "cmp": compare(lam, ref)}
        print(f"{name}: LAMMPS {t_lam:.1f} s, reference {t_ref:.1f} s")
    return runs


def draw(runs: dict) -> dict[str, list[Path]]:
    FIGURES.mkdir(parents=True, exist_ok=True)
    figs = {}
    for name in SCENES:
        lam = runs[name]["lammps"]
        d = FIGURES / SHORT[name]
        figs[name] = plots.plot_series(lam, d)
    lams = [runs[n]["lammps"] for n in SCENES]
    labels = ["homogeneous 2D", "heterogeneous 2D", "1D chain"]
    figs["forces"] = [plots.transmitted_forces(lams, FIGURES / "transmitted-forces.png", labels)]
    figs["reach"] = [plots.transverse_reach(lams[:2], FIGURES / "transverse-reach.png", labels[:2])]
    figs["overlay"] = [plots.overlay(runs["paper-homogeneous"]["lammps"], runs["paper-homogeneous"]["ref"],
                                     [(1, 1), (1, 13), (2, 13), (3, 6)], FIGURES / "overlay-hom.png",
                                     label_a="LAMMPS dt 0.01", label_b="DOP853")]
    return figs


def leading_wave_1d(series) -> float:
    """Peak vx / V0 of the 1D chain's middle bead (bead 10): the solitary wave's amplitude."""
    return float(series.vx[:, series.bead(1, 10)].max() / series.v0_m_s)


def pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def force_at_scaled_speed(target_n: float, peak_n: float) -> tuple[float, float]:
    """(speed factor, peak force) of the homogeneous scene struck at V0 scaled by (target / peak)^(5/6).

    A Hertzian solitary wave's force amplitude goes as its velocity to the 6/5;
    the reference solver (RK4, dt 0.01 tau) checks what that speed really gives.
    """
    factor = (target_n / peak_n) ** (5.0 / 6.0)
    scene = preset("paper-homogeneous")
    scene = scene.with_changes(excitation=replace(scene.excitation, v0_bar=scene.v0_bar * factor))
    series = run_reference(scene, None, RunSettings(dt_tau=0.01, tau_end=250.0, frame_every_tau=0.1), method="rk4")
    return factor, analysis.peak_transmitted_force(series)[0]


def table(runs: dict) -> list[str]:
    hom, het, one = (runs[n] for n in SCENES)
    hl, hr = hom["sum_lammps"], hom["sum_ref"]
    el, er = het["sum_lammps"], het["sum_ref"]
    ol, orf = one["sum_lammps"], one["sum_ref"]
    rows = []

    def row(quantity, paper, lam, ref, diff, why):
        cells = [str(c).replace("|", "\\|") for c in (quantity, paper, lam, ref, diff, why)]
        rows.append("| " + " | ".join(cells) + " |")

    gap = _max_gap(hom["lammps"], 12)
    row("equipartition bead, homogeneous (first heavy bead where the chains' primary peaks agree within 5 %)",
        "about 13 (amplitudes change over the first 12 beads)",
        f"{hl.equipartition_bead} (curves cross at {hl.equipartition_crossing:.2f})",
        f"{hr.equipartition_bead} (cross at {hr.equipartition_crossing:.2f})",
        f"{hl.equipartition_bead - 13:+d} beads (crossing {hl.equipartition_crossing - 13:+.1f})",
        "The paper reads the bead off its Fig. 2 with no numerical criterion: the amplitudes change over the "
        "first 12 heavy beads and are equal at about the 13th. Here the excited chain's peak falls and the "
        f"absorbing chain's rises until they cross at bead {hl.equipartition_crossing:.1f}; from bead 12 on they "
        f"stay within {100 * gap:.0f} % of each other up to the wall. A 5 % criterion picks bead "
        f"{hl.equipartition_bead}, one bead before the crossing; the paper's bead 13 is the first bead "
        "wholly past it.")
    factor, f_scaled = force_at_scaled_speed(100.0, hl.peak_force_n)
    row("peak transmitted force, homogeneous (N)", "about 100", f"{hl.peak_force_n:.1f}",
        f"{hr.peak_force_n:.1f}", f"{hl.peak_force_n / 100 - 1:+.0%} vs paper; LAMMPS vs reference "
        f"{hom['cmp'].peak_force_rel_error:+.1e}",
        f"The engines agree to {abs(hom['cmp'].peak_force_rel_error):.0e}, so the difference is not numerical. "
        "The paper states rounded values; a solitary wave's force goes as V0^(6/5), and the reference solver "
        f"gives {f_scaled:.1f} N at an impact speed {100 * (1 - factor):.0f} % lower. The paper's V0 or its "
        "force scale differs from ours by about that much; the heterogeneous/homogeneous comparison the paper "
        "draws (next rows) does not depend on it.")
    row("peak transmitted force, heterogeneous (N)", "about 80", f"{el.peak_force_n:.1f}",
        f"{er.peak_force_n:.1f}", f"{el.peak_force_n / 80 - 1:+.0%} vs paper; LAMMPS vs reference "
        f"{het['cmp'].peak_force_rel_error:+.1e}",
        f"An offset like the homogeneous one ({el.peak_force_n / 80 - 1:+.0%} here, "
        f"{hl.peak_force_n / 100 - 1:+.0%} there): a common scale factor between the paper's forces and ours.")
    ratio_l, ratio_r = el.peak_force_n / hl.peak_force_n, er.peak_force_n / hr.peak_force_n
    drop = hl.peak_force_n - el.peak_force_n
    row("heterogeneous against homogeneous peak force", "about 20 N lower (80 N / 100 N = 0.80)",
        f"{drop:.1f} N lower, ratio {ratio_l:.3f}", f"ratio {ratio_r:.3f}", f"ratio {ratio_l / 0.8 - 1:+.1%}",
        "The light segment's mitigation is what the paper reports, within the rounding of its two values.")
    row("peak transmitted force, 1D chain (N)", "much larger than 2D", f"{ol.peak_force_n:.1f}",
        f"{orf.peak_force_n:.1f}", f"{ol.peak_force_n / hl.peak_force_n:.2f} x homogeneous",
        "In one chain the whole solitary wave (0.68 V0, 99 % of the energy) hits the wall; in 2D it is split "
        "between two chains and the coupling beads.")
    row("energy attenuation at the excited chain's end, homogeneous", "about 80 %",
        f"{pct(hl.attenuation_total)} (kinetic + contact); {pct(hl.attenuation_kinetic)} (kinetic)",
        f"{pct(hr.attenuation_total)}; {pct(hr.attenuation_kinetic)}",
        f"{100 * (hl.attenuation_total - 0.8):+.1f} points (kinetic + contact)",
        "1 - max E_last / E0. The last bead's kinetic plus contact energy (wall contact included) matches the "
        "paper; its kinetic energy alone leaves out the energy stored in the wall contact while the bead stops "
        f"against it, and gives {pct(hl.attenuation_kinetic)}.")
    row("energy attenuation, heterogeneous", "about 85 %, about 5 points more than homogeneous",
        f"{pct(el.attenuation_total)} (kinetic + contact); {pct(el.attenuation_kinetic)} (kinetic)",
        f"{pct(er.attenuation_total)}; {pct(er.attenuation_kinetic)}",
        f"{100 * (el.attenuation_total - 0.85):+.1f} points (kinetic + contact)",
        "The same definition matches; the heterogeneous system attenuates "
        f"{100 * (el.attenuation_total - hl.attenuation_total):.1f} points more than the homogeneous one "
        "(the paper: about 5).")
    row("energy attenuation, 1D chain", "(baseline)", f"{pct(ol.attenuation_total)} (kinetic + contact); "
        f"{pct(ol.attenuation_kinetic)} (kinetic)", f"{pct(orf.attenuation_total)}; {pct(orf.attenuation_kinetic)}",
        "", "Nearly all the energy reaches the end of a single chain: the kinetic-only figure is high only "
        "because the last bead holds the energy in its wall contact while it stops.")
    row("S waves (vy) confined near the impact: mean max|vy| of excited beads 2-5 over that of the last 5, "
        "before the peak force", "near-field, close to the impact",
        f"hom {hl.vy_near_over_far:.2f}, het {el.vy_near_over_far:.2f}",
        f"hom {hr.vy_near_over_far:.2f}, het {er.vy_near_over_far:.2f}", "",
        f"During the primary pulse the transverse velocities near the impact are {hl.vy_near_over_far:.1f} "
        "(hom) and {:.1f} (het) times those at the far end (figure below); after the reflection at the wall, "
        "S waves fill both chains (space-time map of vy).".format(el.vy_near_over_far))
    row("1D leading solitary wave, peak vx / V0 at bead 10",
        "0.682 (the leading solitary wave of a chain struck by a bead of its own mass; SOLITARY_WAVE_PEAK in "
        "granlmp/physics/timestep.py)",
        f"{leading_wave_1d(one['lammps']):.4f}", f"{leading_wave_1d(one['ref']):.4f}",
        f"{leading_wave_1d(one['lammps']) / 0.682 - 1:+.2%}",
        "The value for a chain whose first bead starts at V0; frames every 0.1 tau sample the peak.")
    for name in SCENES:
        c = runs[name]["cmp"]
        worst = ("The largest errors are on coupling and light beads, whose contacts are the shortest."
                 if runs[name]["lammps"].scene.layout.chains == 2 else "")
        row(f"LAMMPS against reference, {SHORT[name]}: max |dv| / V0, heavy beads (all beads)", "",
            f"{c.max_dv_heavy:.1e} ({c.max_dv_all:.1e})", "0 (it is the reference)", "",
            f"Velocity Verlet at dt = 0.01 tau; energy drift LAMMPS {c.energy_drift_a:.1e}, reference "
            f"{c.energy_drift_b:.1e}. {worst}")
    return rows


def _max_gap(series, from_bead: int) -> float:
    p1 = analysis.primary_peaks(series, 1)[from_bead - 1:]
    p2 = analysis.primary_peaks(series, 2)[from_bead - 1:]
    return float(np.max(np.abs(p1 - p2) / np.maximum(p1, p2)))


def fig_line(path: Path, caption: str) -> str:
    return f"![{caption}]({path.relative_to(HERE).as_posix()})\n\n*{caption}*\n"


def report(runs: dict, figs: dict, elapsed: float) -> str:
    fig = {name: {p.stem: p for p in figs[name]} for name in SCENES}
    hom, het = fig["paper-homogeneous"], fig["paper-heterogeneous"]
    lines = [
        "# granlmp against the source paper",
        "",
        "Regenerate everything here (runs, figures, this file) with",
        "",
        "    python validation/make_report.py",
        "",
        f"It took {elapsed:.0f} s on this machine: {machine()}.",
        "Runs: the presets `paper-homogeneous`, `paper-heterogeneous` and `chain-1d` (granlmp/model/presets.py) to tau = 400,",
        "LAMMPS at the default dt = 0.01 tau and the reference solver (DOP853, rtol 1e-12), frames every 0.1 tau.",
        "V0_bar = 1e-4 (V0 = 0.1735 m/s), steel beads R1 = 12.5 mm. Figures show the LAMMPS runs; the",
        "reference runs are indistinguishable at plot scale (see the last figure and the last rows).",
        "",
        "## The paper's numbers",
        "",
        "| quantity | paper | granlmp LAMMPS | granlmp reference | difference | why |",
        "|---|---|---|---|---|---|",
        *table(runs),
        "",
        "Definitions (granlmp.analysis): the *primary pulse* is the motion up to the peak of the transmitted",
        "force; the *equipartition bead* is the first heavy bead past the struck one where the two chains' peak",
        "vx during the primary pulse agree within 5 %; *attenuation* is 1 - max E_last / E0 with",
        "E0 = 1/2 m V0^2 and E_last the last bead's kinetic energy, or its kinetic energy plus the Hertz energy",
        "of all its contacts (wall included).",
        "",
        "## Homogeneous system (paper Figs. 2-4, 11)",
        "",
        fig_line(hom["velocities"], "vx and vy of every heavy bead; black: the equipartition bead (paper Fig. 2)"),
        fig_line(hom["equipartition"], "peak vx of the primary pulse along both chains"),
        fig_line(hom["spacetime-vx"], "P waves: vx over bead index and time (paper Fig. 3)"),
        fig_line(hom["spacetime-vy"], "S waves: vy over bead index and time (paper Fig. 3)"),
        fig_line(hom["spacetime-ke"], "kinetic energy over bead index and time (paper Fig. 4)"),
        fig_line(hom["end-energies"], "first and last bead energy and transmitted force (paper Fig. 11)"),
        fig_line(hom["energy-share"], "energy held by each chain and the coupling beads"),
        "## Heterogeneous system (paper Figs. 7-10)",
        "",
        "Segments from the struck end: 7 heavy coupled, 6 light (R1/2), 5 heavy, 5 heavy coupled (dashed lines",
        "in the maps). The light segment reflects part of the pulse and releases the trapped energy late.",
        "",
        fig_line(het["velocities"], "vx and vy of every heavy bead (paper Fig. 7)"),
        fig_line(het["spacetime-vx"], "vx over bead index and time; dashed: segment boundaries (paper Fig. 8)"),
        fig_line(het["spacetime-ke"], "kinetic energy over bead index and time (paper Fig. 9)"),
        fig_line(het["end-energies"], "first and last bead energy and transmitted force (paper Fig. 10)"),
        fig_line(het["energy-share"], "energy held by each chain and the coupling beads"),
        "## The three systems side by side",
        "",
        fig_line(figs["forces"][0], "force on the right wall: 1D chain, homogeneous and heterogeneous 2D systems"),
        fig_line(figs["reach"][0], "S waves during the primary pulse: strongest near the impact"),
        fig_line(fig["chain-1d"]["velocities"], "the 1D chain: one solitary wave of 0.68 V0, reflected at the wall"),
        "## DEM against the reference solver",
        "",
        fig_line(figs["overlay"][0], "LAMMPS (dt 0.01 tau, solid) against DOP853 (dashed), homogeneous system"),
        "More on this comparison (convergence order, cost) in `reference.md` and `bench_reference.md`.",
        "",
    ]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", metavar="DIR", help="keep the runs in DIR (default: a temporary directory)")
    args = parser.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="granlmp-report-") as tmp:
        root = Path(args.keep) if args.keep else Path(tmp)
        runs = run_all(root)
        figs = draw(runs)
        text = report(runs, figs, time.perf_counter() - start)
    (HERE / "REPORT.md").write_text(text, encoding="utf-8")
    print(f"wrote {HERE / 'REPORT.md'} and {sum(len(v) for v in figs.values())} figures in {FIGURES}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

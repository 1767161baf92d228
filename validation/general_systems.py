"""The general 2D systems checked at length; writes validation/general_systems.md and its figures.

    python validation/general_systems.py            # about 10 minutes on 2 cores

1. LAMMPS against the reference (DOP853, rtol 1e-12) on every new scene class, at dt = 0.01 and 0.005 tau:
   the error should fall four-fold (velocity Verlet's dt^2).
2. A small pulse in precompressed long chains: its front speed against the linear sound speed
   c0 = a sqrt(K / m) of the linearised precompressed contacts, for three F0.
3. Strikers of mass ratio 1/4 to 8 on a long chain: the solitary waves of the train, their number and
   amplitudes, against the literature (Job, Melo, Sokolow & Sen 2007).
4. A study the paper could not do: the transmitted force against the number of coupled chains, and how
   damping and precompression change the light-segment mitigation.

Every number in the report is computed here; the report says which command made it.
"""

from __future__ import annotations

import math
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import granlmp
from granlmp import RunSettings, prepare
from granlmp.analysis import compare
from granlmp.model import BeadKind, Excitation, Material, Struck
from granlmp.model.dissipation import Damping
from granlmp.model.layouts import ChannelLayout, Intruder
from granlmp.model.loading import Precompression

HERE = Path(__file__).parent
FIGURES = HERE / "figures" / "general_systems"
R1 = granlmp.model.PAPER_R1_M
STEEL = granlmp.model.STEEL


def run(engine, scene, settings, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # drift warnings are measured here, not printed
        return granlmp.get_engine(engine).run(scene, None, settings, **options)


# ----- 1. the scene classes
def scene_classes() -> dict[str, tuple[str, granlmp.Scene]]:
    """name -> (what it is, scene)."""
    light = BeadKind("light", 0.5 * R1, "steel")
    heavy = BeadKind("heavy", R1, "steel")
    glass = Material("glass", 63e9, 0.2, 2500.0)
    het = granlmp.preset("paper-heterogeneous")
    paper_row = [("heavy", 7, True), ("light", 6), ("heavy", 5), ("heavy", 5, True)]
    open_row = [("heavy", 7, True), ("light", 6), ("heavy", 10)]
    square = [(R1 + 2 * R1 * i, R1 + 2 * R1 * j, "heavy", j + 1) for j in range(3) for i in range(8)]
    return {
        "three-chains": ("3 coupled chains of 20, the middle one struck",
                         granlmp.channel([("heavy", 20, True)], 3, struck_chain=2, name="three-chains")),
        "four-chains-own-rows": ("4 chains: 1-2 the paper's heterogeneous rows, 3-4 without its last coupled segment",
                                 granlmp.channel([paper_row, paper_row, open_row, open_row], 4, name="four-chains")),
        "hexagonal": ("close-packed strip, 5 rows of 16, struck on the axis",
                      granlmp.hexagonal_strip(5, 16, name="hexagonal")),
        "bead-list": ("a square packing of 3 x 8 from an explicit list, left wall open",
                      granlmp.bead_list(square, kinds=(heavy,), walls=("bottom", "top", "right"), name="square")),
        "intruders": ("paper heterogeneous with two glass intruders in chain 2",
                      het.with_changes(name="intruders", materials=het.materials + (glass,),
                                       kinds=het.kinds + (BeadKind("glass", R1, "glass"),),
                                       layout=ChannelLayout(het.layout.segments, 2, coupling_kind="coupling",
                                                            intruders=(Intruder(2, 3, "glass"),
                                                                       Intruder(2, 16, "glass"))))),
        "oblique-two-struck": ("paper homogeneous, chain 1 struck at 20 deg and chain 2 head-on at 0.5 V0",
                               granlmp.preset("paper-homogeneous").with_changes(
                                   name="oblique", excitation=Excitation(
                                       v0_bar=1e-4, direction=(math.cos(0.35), math.sin(0.35)),
                                       also=(Struck(2, 1, (0.5, 0.0)),)))),
        "striker-heavy": ("1D chain of 20 struck by a steel striker of twice the radius 0.1 mm away",
                          granlmp.with_striker(granlmp.chain_1d(20, name="striker-heavy"),
                                               BeadKind("big", 2 * R1, "steel"), gap_m=1e-4)),
        "striker-light": ("1D chain of 20 struck by a light striker (R1 / 2)",
                          granlmp.with_striker(granlmp.chain_1d(20, name="striker-light"), light)),
        "damped-restitution": ("paper heterogeneous, coeff_restitution e = 0.8",
                               het.with_changes(name="damped-e", damping=(
                                   Damping(("steel", "steel"), "coeff_restitution", 0.8),))),
        "damped-viscoelastic": ("paper homogeneous, viscoelastic eta_n = 2e7 /(m s)",
                                granlmp.preset("paper-homogeneous").with_changes(name="damped-visco", damping=(
                                    Damping(("steel", "steel"), "viscoelastic", 2e7),))),
        "precompressed-1d": ("1D chain of 20 under F0 = 50 N",
                             granlmp.chain_1d(20, name="pre-1d").with_changes(precompression=Precompression(50.0))),
        "precompressed-2d": ("paper heterogeneous under F0 = 10 N per chain",
                             het.with_changes(name="pre-2d", precompression=Precompression(10.0))),
    }


def engines_agree(out: list[str]) -> None:
    base = {"tau_end": 250.0, "frame_every_tau": 0.5}
    rows = []
    for name, (what, scene) in scene_classes().items():
        p = prepare(scene)
        t0 = time.perf_counter()
        truth = run("dop853", p, RunSettings(**base), rtol=1e-12)
        t_ref = time.perf_counter() - t0
        errors, peaks = [], []
        for dt in DTS:
            lmp = run("lammps", p, RunSettings(dt_tau=dt, **base))
            c = compare(lmp, truth)
            errors.append(c.max_dv_heavy if math.isfinite(c.max_dv_heavy) else math.nan)
            peaks.append(abs(c.peak_force_rel_error))
        dissipated = (f"{truth.dissipated_energy[-1] / truth.balance_energy[0]:.3f}"
                      if truth.dissipated_energy is not None else "-")
        drift = float(np.abs(truth.balance_energy / truth.balance_energy[0] - 1).max())
        rows.append((name, what, p.n_beads, p.network.n_pairs, errors, peaks, dissipated, drift, t_ref))
        print(f"  {name}: {' -> '.join(f'{e:.2e}' for e in errors)} V0", flush=True)
    out += ["## 1. LAMMPS against the reference on every new scene class", "",
            f"LAMMPS at dt = {', '.join(map(str, DTS))} tau against DOP853 (rtol 1e-12), to tau = 250, frames every",
            "0.5 tau: max |dv| / V0 over the heavy (reference-kind) beads of the chains, the ratio of successive",
            "errors (4 for an error in dt^2, 2 for one in dt), the peak transmitted force's relative error at dt =",
            "0.01, and the reference's own energy balance max |(E + dissipated) / E0 - 1| (E counted from the static",
            "state where precompressed).",
            "",
            "| scene | what | beads | pairs | max dv/V0, dt 0.01 | dt 0.005 | dt 0.0025 | ratios | peak force err "
            "| dissipated (of E0) | reference balance | DOP853 s |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, what, n, pairs, e, pk, diss, drift, t in rows:
        ratios = ", ".join(f"{a / b:.2f}" if b > 0 else "-" for a, b in zip(e[:-1], e[1:]))
        out.append(f"| {name} | {what} | {n} | {pairs} | {e[0]:.2e} | {e[1]:.2e} | {e[2]:.2e} | {ratios} | "
                   f"{pk[0]:.1e} | {diss} | {drift:.1e} | {t:.1f} |")
    damped = [r for r in rows if r[6] != "-"]
    if damped:
        out += ["", "The damped scenes' LAMMPS error falls only as dt (ratios near 2): LAMMPS's velocity Verlet",
                "evaluates each step's forces with the half-step velocities, so a force that depends on the",
                "velocity (the damping) is integrated to first order. The reference integrates the same law to",
                "its own order (RK4, DOP853). On damped scenes, take a LAMMPS dt a few times smaller than on",
                "elastic ones for the same error, or compare against the reference.", ""]
    out.append("")


DTS = (0.01, 0.005, 0.0025)


def static_residuals(out: list[str]) -> None:
    """The static state's largest net force on a bead, in the reference's equations and in LAMMPS's forces at
    step 0, for three F0 on four scenes."""
    import tempfile

    from granlmp.engines.lammps.contract import INPUT_FILE
    from granlmp.engines.lammps.session import LammpsSession
    from granlmp.engines.reference.equations import Equations

    scenes = {"chain-1d (20)": granlmp.chain_1d(20), "paper-homogeneous": granlmp.preset("paper-homogeneous"),
              "paper-heterogeneous": granlmp.preset("paper-heterogeneous"),
              "hexagonal 5 x 16": granlmp.hexagonal_strip(5, 16)}
    forces = (1.0, 10.0, 50.0)
    rows = []
    for name, base in scenes.items():
        cells = []
        for f0 in forces:
            p = prepare(base.with_changes(precompression=Precompression(f0)))
            eq = Equations.of(p)
            zero = np.zeros((p.n_beads, 2))
            unit = p.mass[int(np.argmax(p.is_reference_kind))] * p.scene.r1_m * p.scene.zeta
            ref = float(np.abs(eq.accelerations(zero, zero) / eq.inv_mbar[:, None]).max() * unit)
            with tempfile.TemporaryDirectory() as d:
                granlmp.render_deck(p, RunSettings(tau_end=1.0)).write(d)
                with LammpsSession(d, variables={"nsteps": "0"}) as s:
                    s.file(INPUT_FILE)
                    lmp = float(np.abs(s.lmp.numpy.extract_atom("f")[:, :2]).max())
            cells.append(f"{ref / f0:.1e} / {lmp / f0:.1e} ({p.static.iterations})")
        rows.append((name, cells))
    out += ["## 1b. The static state of precompressed scenes", "",
            "The largest net force on any bead at t = 0, over F0: in the reference's equations / in LAMMPS's own",
            "forces after `run 0`, with the Newton iterations of the static solve in brackets. LAMMPS reads the",
            "static positions as SI coordinates up to 0.5 m, whose rounding (5.5e-17 m) is 1e-10 of a micrometre",
            "overlap: its floor. The paper's heterogeneous scene at 10 N is the hardest: its uncoupled heavy segment",
            "is a compressed line resting on a wall, whose bending mode has no stiffness.", "",
            "| scene | " + " | ".join(f"F0 = {f:g} N" for f in forces) + " |", "|---|" + "---|" * len(forces)]
    out += [f"| {name} | " + " | ".join(cells) + " |" for name, cells in rows]
    out.append("")


# ----- 2. precompressed sound speed
def sound_speed(out: list[str]) -> None:
    rows = []
    n_beads = 600
    for f0 in (1.0, 10.0, 100.0):
        scene = granlmp.chain_1d(n_beads, v0_bar=1e-7).with_changes(precompression=Precompression(f0))
        p = prepare(scene)
        k, m, r = p.network.pair_k[0], p.mass[0], p.radius[0]
        stiffness = 1.5 * k ** (2 / 3) * f0 ** (1 / 3)
        delta0 = (f0 / k) ** (2 / 3)
        c0 = (2 * r - delta0) * math.sqrt(stiffness / m)
        beads_per_tau = math.sqrt(stiffness / m) / math.sqrt(scene.zeta)
        step = 0.025 / beads_per_tau   # 1/40 of a bead's linear time, in tau
        series = run("rk4", p, RunSettings(tau_end=520 / beads_per_tau, dt_tau=step, frame_every_tau=step))
        t = series.time_s

        def front(n):
            v = series.vx[:, n - 1]
            j = int(np.flatnonzero(v >= 0.5 * v.max())[0])
            return t[j - 1] + (0.5 * v.max() - v[j - 1]) / (v[j] - v[j - 1]) * (t[j] - t[j - 1])
        x = series.prepared.position[:, 0]
        speeds = [(x[b - 1] - x[a - 1]) / (front(b) - front(a)) for a, b in ((100, 200), (200, 400), (250, 500))]
        dyn = float(np.abs(series.ux[:, 1:] - series.ux[:, :-1]).max()) / delta0
        rows.append((f0, delta0, c0, speeds, dyn))
        print(f"  F0 = {f0:g} N: {[s / c0 for s in speeds]}", flush=True)
    out += ["## 2. A small pulse in a precompressed chain travels at c0", "",
            f"A chain of {n_beads} steel beads (R1 = 12.5 mm) under F0, struck at V0_bar = 1e-7 (the pulse's overlaps",
            "are a small fraction of the static ones); RK4 at a step of 1/40 of a bead's linear time 1/sqrt(K/m).",
            "The front is where a bead's vx first reaches half its largest value; its speed between two beads against",
            "c0 = a sqrt(K / m), K = dF/d delta = (3/2) k^(2/3) F0^(1/3) the contacts' linearised stiffness, a = 2 R1 - delta0",
            "the beads' spacing (the long-wave speed of a chain of masses m and springs K). The front of a linear",
            "lattice's pulse lags as the pulse spreads, less the farther it goes.",
            "",
            "| F0 (N) | delta0 (m) | c0 (m/s) | beads 100-200 | 200-400 | 250-500 | largest dynamic / static overlap |",
            "|---|---|---|---|---|---|---|"]
    for f0, d0, c0, s, dyn in rows:
        out.append(f"| {f0:g} | {d0:.3e} | {c0:.1f} | {s[0] / c0 - 1:+.2%} | {s[1] / c0 - 1:+.2%} | "
                   f"{s[2] / c0 - 1:+.2%} | {dyn:.1e} |")
    out.append("")


# ----- 3. strikers
def striker_trains(out: list[str]) -> None:
    from granlmp.plots.common import pyplot, save

    ratios = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
    n_beads, probe = 120, 100
    rows, trains = [], {}
    for ratio in ratios:
        with warnings.catch_warnings():   # a density of 8 x steel's is meant, not a unit slip
            warnings.simplefilter("ignore")
            dense = Material("striker", STEEL.youngs_modulus_pa, STEEL.poisson_ratio, ratio * STEEL.density_kg_m3)
        scene = granlmp.with_striker(granlmp.chain_1d(n_beads, walls=()), BeadKind("striker", R1, "striker"),
                                     materials=(dense,))
        series = run("rk4", scene, RunSettings(tau_end=1400.0, dt_tau=0.01, frame_every_tau=0.1))
        v = series.vx[:, probe - 1] / series.v0_m_s
        # the train passing the probe bead: its local maxima above 1 % of the leading one
        inner = (v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:])
        peaks = v[1:-1][inner]
        peaks = peaks[peaks > 0.01 * peaks.max()]
        striker_v = float(series.vx[-1, -1] / series.v0_m_s)
        trains[ratio] = (series.tau, v, peaks)
        rows.append((ratio, len(peaks), peaks[:4], striker_v))
        print(f"  m_s/m = {ratio:g}: {len(peaks)} waves, {np.round(peaks[:4], 3)}", flush=True)
    FIGURES.mkdir(parents=True, exist_ok=True)
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    for ratio in ratios:
        tau, v, peaks = trains[ratio]
        ax1.plot(tau, v, lw=1.0, label=f"$m_s/m$ = {ratio:g}")
        ax2.semilogy(np.arange(1, len(peaks) + 1), peaks, "o-", label=f"$m_s/m$ = {ratio:g}")
    ax1.set_xlabel(r"$\tau = \sqrt{\zeta}\, t$")
    ax1.set_ylabel(f"$v_x / V_0$ of bead {probe}")
    ax1.set_title(f"the train passing bead {probe} of {n_beads}", fontsize=10)
    ax1.legend(fontsize=8)
    ax2.set_xlabel("solitary wave of the train (in order of arrival)")
    ax2.set_ylabel(r"peak $v_x / V_0$")
    ax2.set_title("amplitudes of the train's solitary waves", fontsize=10)
    ax2.axhline(0.682, color="gray", ls=":", lw=1)
    ax2.annotate("0.682: the solitary wave of an equal-mass impact", (1.05, 0.70), fontsize=8, color="gray")
    ax2.legend(fontsize=8)
    path = save(fig, FIGURES / "striker_trains.png")
    out += ["## 3. Strikers: one solitary wave or a train", "",
            f"A free steel-sized striker of mass m_s (its density scaled) at V0 on a chain of {n_beads} beads with no walls;",
            f"RK4 at dt = 0.01 tau to tau = 1400; the solitary waves are the local maxima of bead {probe}'s vx above 1 %",
            "of the leading one (the heaviest striker's train is still arriving at tau = 1400: its count is a floor).",
            "Job, Melo, Sokolow & Sen (2007) report, in experiments and simulations, a single solitary",
            "wave for a striker of the beads' mass and a train of waves of decreasing amplitude for heavier",
            "strikers, more waves the heavier the striker; a lighter striker rebounds. Their analysis has the force",
            "at the struck end unload nearly exponentially, so the train's amplitudes fall nearly geometrically,",
            "more slowly the heavier the striker: the ratio of successive amplitudes below. That is what granlmp gives:",
            "", "| m_s / m | waves | first amplitudes (V0) | successive ratios | striker's final vx (V0) |",
            "|---|---|---|---|---|"]
    for ratio, n, peaks, sv in rows:
        ratios = ", ".join(f"{b / a:.2f}" for a, b in zip(peaks[:-1], peaks[1:])) or "-"
        out.append(f"| {ratio:g} | {n} | {', '.join(f'{x:.3f}' for x in peaks)} | {ratios} | {sv:+.3f} |")
    out += ["", f"![striker trains]({path.relative_to(HERE)})", "",
            "The equal-mass leading wave is the solitary wave of a bead struck by one of its own mass, whose beads",
            "peak at 0.682 V0 (the constant of granlmp/physics/timestep.py, SOLITARY_WAVE_PEAK). The comparison with the",
            "literature is of the trend (number of waves and ordering of amplitudes against mass ratio); Job et",
            "al.'s figures are not digitised here, so no amplitude is compared with theirs number for number.", ""]


# ----- 4. a study the paper could not do
def study(out: list[str]) -> None:
    from granlmp.plots.common import pyplot, save

    settings = RunSettings(tau_end=400.0, frame_every_tau=0.5)
    # a. coupled chains
    chains = (1, 2, 3, 4, 5, 6)
    by_chains = []
    for n in chains:
        scene = granlmp.channel([("heavy", 20, n > 1)], n, name=f"chains-{n}")
        s = run("lammps", scene, settings)
        right = s.wall_force["right"].sum(axis=1)
        by_chains.append((n, float(s.transmitted_force.max()), float(right.max())))
        print(f"  {n} chains: {by_chains[-1][1]:.2f} N", flush=True)
    # b. light-segment mitigation with damping and precompression
    hom, het = granlmp.preset("paper-homogeneous"), granlmp.preset("paper-heterogeneous")
    variants = [("elastic", {}),
                ("e = 0.9", {"damping": (Damping(("steel", "steel"), "coeff_restitution", 0.9),)}),
                ("e = 0.7", {"damping": (Damping(("steel", "steel"), "coeff_restitution", 0.7),)}),
                ("e = 0.5", {"damping": (Damping(("steel", "steel"), "coeff_restitution", 0.5),)}),
                ("F0 = 1 N", {"precompression": Precompression(1.0)}),
                ("F0 = 10 N", {"precompression": Precompression(10.0)}),
                ("F0 = 50 N", {"precompression": Precompression(50.0)})]
    mitigation = []
    for label, change in variants:
        peaks = []
        for scene in (hom, het):
            s = run("lammps", scene.with_changes(**change), settings)
            f0 = change["precompression"].force_n if "precompression" in change else 0.0
            peaks.append(float(s.transmitted_force.max()) - f0)   # the impulse's part of the force
        mitigation.append((label, peaks[0], peaks[1]))
        print(f"  {label}: {peaks}", flush=True)
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    ax1.plot([c for c, _, _ in by_chains], [f for _, f, _ in by_chains], "o-", label="struck chain's last bead")
    ax1.plot([c for c, _, _ in by_chains], [f for _, _, f in by_chains], "s--", label="whole right wall")
    ax1.set_xlabel("coupled chains N (chain 1 struck)")
    ax1.set_ylabel("peak force on the right wall (N)")
    ax1.set_title("transmitted force against the number of coupled chains", fontsize=10)
    ax1.legend(fontsize=8)
    x = np.arange(len(mitigation))
    ax2.bar(x - 0.2, [h for _, h, _ in mitigation], 0.4, label="homogeneous")
    ax2.bar(x + 0.2, [t for _, _, t in mitigation], 0.4, label="heterogeneous (light segment)")
    ax2.set_xticks(x, [label for label, _, _ in mitigation], fontsize=8)
    ax2.set_ylabel("peak transmitted force less F0 (N)")
    ax2.set_title("the light segment's mitigation, with damping and precompression", fontsize=10)
    ax2.legend(fontsize=8)
    path = save(fig, FIGURES / "study.png")
    out += ["## 4. A study the paper could not do", "",
            "LAMMPS at dt = 0.01 tau to tau = 400 (frames every 0.5 tau). (a) Chains of 20 heavy beads, all coupled,",
            "chain 1 struck: the peak force of its last bead on the right wall, and of the whole wall. (b) The paper's",
            "two scenes with damped contacts (coeff_restitution) or precompressed (F0 per chain): the peak transmitted",
            "force less the static F0, and the heterogeneous scene's share of the homogeneous one's.", "",
            "| coupled chains | struck chain's last bead (N) | whole right wall (N) |", "|---|---|---|"]
    out += [f"| {n} | {f:.2f} | {w:.2f} |" for n, f, w in by_chains]
    out += ["", "| variant | homogeneous (N) | heterogeneous (N) | heterogeneous / homogeneous |", "|---|---|---|---|"]
    out += [f"| {label} | {h:.2f} | {t:.2f} | {t / h:.3f} |" for label, h, t in mitigation]
    shares = [t / h for _, h, t in mitigation]
    out += ["", "What it says: coupling spreads the struck chain's pulse over its neighbours, and its last bead's",
            f"force falls from {by_chains[0][1]:.1f} N alone to {by_chains[1][1]:.1f} N with one neighbour and "
            f"{by_chains[-1][1]:.1f} N with {by_chains[-1][0] - 1};",
            "beyond the struck chain's second neighbour more chains change it little (the table). Damping lowers",
            "both scenes' force together, and precompression a little: the light segment's share of the",
            f"homogeneous force stays between {min(shares):.2f} and {max(shares):.2f} in every variant, so its "
            "mitigation neither needs",
            "elastic contacts nor is undone by a static load of up to 50 N.",
            "", f"![study]({path.relative_to(HERE)})", ""]


def main() -> int:
    start = time.perf_counter()
    out = ["# General 2D systems: checks and a study", "",
           "Written by `python validation/general_systems.py` (every number below is computed by it); "
           f"granlmp {granlmp.__version__}, Python {platform.python_version()}, {os.cpu_count()} cores, "
           f"{platform.platform()}.", ""]
    for part in (engines_agree, static_residuals, sound_speed, striker_trains, study):
        print(part.__name__, flush=True)
        part(out)
    out += [f"Run time {time.perf_counter() - start:.0f} s.", ""]
    (HERE / "general_systems.md").write_text("\n".join(out))
    print(f"wrote {HERE / 'general_systems.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

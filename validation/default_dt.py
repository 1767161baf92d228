"""The default timestep against DOP853 on the presets and eight other scene classes; writes validation/default_dt.md.

    python validation/default_dt.py            # about a minute on 2 cores

For each scene, with no dt given (the default of ``granlmp run``): the dt that
granlmp.studies.accuracy.plan_run chooses for the default tolerance (max |dv| / V0 <= 1e-3 on the chain
beads, heavy and light; coupling beads reported apart), the LAMMPS run at that dt against DOP853 (rtol
1e-12) on the same frames, and the check's own figure (against its RK4 reference). Then the largest dt
that meets the tolerance: velocity Verlet (LAMMPS's trajectory to rounding) at dts on the frame grid from
0.7x to 2.5x the chosen one in steps of about 5 %, each against DOP853; the largest that passes is run
with LAMMPS too. The same for the reference's fixed-step methods: RK4 and velocity Verlet without dt
(``granlmp reference --method rk4|verlet``). A figure shows each scene's error against dt.

Every number in the report is computed here; the report says which command made it.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import granlmp
from granlmp import RunSettings, prepare
from granlmp.analysis import compare
from granlmp.machine import machine_text
from granlmp.model import Scene
from granlmp.studies import accuracy

HERE = Path(__file__).parent
FIGURE = HERE / "figures" / "default_dt.png"
TOL = accuracy.DEFAULT_TOL
ALUMINIUM = {"youngs_modulus_pa": 70e9, "poisson_ratio": 0.33, "density_kg_m3": 2700.0}
BRASS = {"youngs_modulus_pa": 100e9, "poisson_ratio": 0.34, "density_kg_m3": 8500.0}


def _preset(name: str) -> dict:
    return copy.deepcopy(granlmp.preset(name).to_dict())


def scene_classes() -> dict[str, tuple[str, Scene, float]]:
    """name -> (what it is, scene, tau_end)."""
    out = {}
    for name in ("paper-homogeneous", "paper-heterogeneous", "chain-1d"):
        out[name] = ("preset", _preset(name), 400.0)
    s = _preset("paper-heterogeneous")
    s["materials"]["aluminium"] = ALUMINIUM
    s["kinds"]["light"]["material"] = "aluminium"
    s["excitation"]["v0_bar"] = 1e-3
    out["aluminium-light"] = ("paper-heterogeneous with aluminium light beads (R1/2), V0_bar 1e-3", s, 400.0)
    s = _preset("paper-heterogeneous")
    s["materials"]["aluminium"] = ALUMINIUM
    s["kinds"]["light"]["material"] = "aluminium"
    heavy = lambda n: {"kind": "heavy", "count": n, "coupled": True}   # noqa: E731
    light = {"kind": "light", "count": 4, "coupled": False}
    s["layout"]["segments"] = [heavy(4), light, heavy(3), light, heavy(3), light, heavy(4)]
    out["three-aluminium-segments"] = ("two chains, three uncoupled aluminium light segments of 4", s, 400.0)
    for v0_bar, tau_end in ((1e-2, 100.0), (1e-6, 400.0)):
        s = _preset("paper-homogeneous")
        s["excitation"]["v0_bar"] = v0_bar
        out[f"homogeneous-V0_bar-{v0_bar:.0e}"] = (
            f"paper-homogeneous at V0_bar {v0_bar:g}" + (" (to tau 100: by tau 400 the chains move more than a "
                                                         "radius, past the reference's fixed network)"
                                                         if v0_bar > 1e-3 else ""), s, tau_end)
    s = _preset("chain-1d")
    s["materials"]["aluminium"] = ALUMINIUM
    s["kinds"]["light"] = {"radius_m": 0.5 * granlmp.model.PAPER_R1_M, "material": "aluminium"}
    s["layout"]["segments"] = [{"kind": "heavy", "count": 10}, {"kind": "light", "count": 10}]
    s["excitation"]["v0_bar"] = 1e-3
    out["1d-aluminium-half"] = ("1D: 10 steel beads then 10 aluminium of R1/2 (mass ratio 1/23), V0_bar 1e-3", s,
                                400.0)
    s = _preset("paper-homogeneous")
    s["layout"]["chains"] = 3
    s["excitation"]["chain"] = 2
    s["materials"]["brass"] = BRASS
    s["kinds"]["coupling"]["material"] = "brass"
    out["three-chains-brass-coupling"] = ("3 coupled steel chains, brass coupling beads, the middle one struck", s,
                                          400.0)
    s = granlmp.model.hexagonal_strip(rows=5, beads=20).to_dict()
    out["hexagonal-5x20"] = ("hexagonal strip, 5 rows of 20, struck on its axis", s, 400.0)
    s = _preset("chain-1d")
    s["kinds"]["light"] = {"radius_m": 0.5 * granlmp.model.PAPER_R1_M, "material": "steel"}
    s["excitation"]["striker"] = {"kind": "light", "count": 2, "gap_m": 1e-5}
    s["damping"] = [{"materials": ["steel", "steel"], "model": "coeff_restitution", "value": 0.9}]
    s["precompression"] = {"force_n": 1.0}
    out["1d-striker-damped-precompressed"] = ("1D chain, a striker of two light beads, e = 0.9, F0 = 1 N", s, 400.0)
    return {name: (what, Scene.from_dict({**data, "name": name.replace(".", "")}), tau_end)
            for name, (what, data, tau_end) in out.items()}


def quiet(engine: str, p, settings):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return granlmp.get_engine(engine).run(p, None, settings, progress=False)


def study(name: str, what: str, scene: Scene, tau_end: float) -> dict:
    p = prepare(scene)
    settings = RunSettings(tau_end=tau_end, frame_every_tau=0.5)
    # the truth: DOP853 at rtol 1e-12, unless a converged RK4 (Richardson estimate 1e-5 V0) disagrees with it by
    # more than a tenth of the tolerance; then DOP853 at rtol 1e-11 shows whether DOP853 is the one that moves
    dop853 = quiet("dop853", p, settings)
    rk4_truth = accuracy.reference_solution(p, accuracy.frame_grid(settings), TOL, share=0.01)
    gap = compare(rk4_truth.series, dop853).max_dv_chain
    dop853_moves = math.nan
    truth, truth_name = dop853, "DOP853"
    if gap > 0.1 * TOL:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            looser = granlmp.get_engine("dop853").run(p, None, settings, progress=False, rtol=1e-11)
        dop853_moves = compare(looser, dop853).max_dv_chain
        if dop853_moves > gap / 2:
            truth, truth_name = rk4_truth.series, f"RK4 dt {rk4_truth.dt_tau:.3g}"
    chain = lambda series: compare(series, truth).max_dv_chain   # noqa: E731

    start = time.perf_counter()
    plan = accuracy.plan_run(p, settings, dt_given=False)
    check_s = time.perf_counter() - start
    start = time.perf_counter()
    run = quiet("lammps", p, plan.settings)
    run_s = time.perf_counter() - start
    check = plan.finish(run)
    chosen = plan.settings.dt_tau
    # LAMMPS against velocity Verlet at the same dt: the same trajectory, up to rounding and what chaos makes of it
    twin = quiet("verlet", p, plan.settings)
    spread = (np.hypot(run.vx - twin.vx, run.vy - twin.vy) / run.v0_m_s)[:, ~p.is_coupling].max(axis=1)
    spread_100 = float(spread[run.tau <= 100.0].max())

    # the largest dt on the frame grid that meets TOL: velocity Verlet from 0.7x to 2.5x the chosen dt
    every = plan.settings.frame_every_tau   # the frame grid the choice's dts divide
    ks = sorted({max(1, round(every / (chosen * 1.05 ** j))) for j in range(-7, 20)}, reverse=True)
    scan = []
    for k in ks:
        dt = every / k
        try:
            scan.append((dt, chain(quiet("verlet", p, accuracy.on_frames(plan.settings, dt)))))
        except granlmp.errors.GranlmpError:   # unstable: the energy guard stopped it
            scan.append((dt, math.inf))
    largest = max((dt for dt, e in scan if e <= TOL), default=math.nan)
    lammps_largest = chain(quiet("lammps", p, accuracy.on_frames(plan.settings, largest))) \
        if math.isfinite(largest) else math.nan

    rk4 = accuracy.reference_solution(p, accuracy.frame_grid(settings), TOL, share=accuracy.RK4_RESULT_SHARE,
                                      largest=True)
    result = {
        "name": name, "what": what, "tau_end": tau_end, "chosen": chosen, "lammps": chain(run),
        "lammps_coupling": compare(run, truth).max_dv_coupling, "check": check.max_dv_chain,
        "probes": len(plan.choice.probes), "check_s": check_s, "run_s": run_s, "largest": largest,
        "lammps_largest": lammps_largest, "scan": scan, "rk4_dt": rk4.dt_tau, "rk4": chain(rk4.series),
        "rk4_estimate": rk4.error_estimate, "reference_error": chain(plan.reference.series),
        "reference_estimate": plan.reference.error_estimate, "truth": truth_name, "gap": gap,
        "dop853_moves": dop853_moves, "lammps_vs_dop853": compare(run, dop853).max_dv_chain,
        "twin_100": spread_100, "twin_end": float(spread.max())}
    print(f"{name}: dt {chosen:.4g} -> {result['lammps']:.2e} V0 (check {result['check']:.2e}); largest "
          f"{largest:.4g} ({largest / chosen:.2f}x); rk4 dt {rk4.dt_tau:.4g} -> {result['rk4']:.2e}; "
          f"check {check_s:.2f} s, run {run_s:.2f} s", flush=True)
    return result


def figure(results: list[dict]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 5.0), constrained_layout=True)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for n, r in enumerate(results):
        dts, errs = zip(*[(d, e) for d, e in r["scan"] if math.isfinite(e)])
        line, = ax.loglog(np.array(dts) / r["chosen"], errs, ".-", lw=0.8, ms=3, label=r["name"],
                          color=colours[(2 * n) % 20 + (2 * n) // 20])
        ax.plot(1.0, r["lammps"], "o", color=line.get_color(), ms=6, mfc="none")
    ax.axhline(TOL, color="k", lw=1.0, ls="--")
    ax.text(0.72, TOL * 1.12, f"tolerance {TOL:g} V0", fontsize=8)
    ax.set_xlabel("dt / the chosen dt")
    ax.set_ylabel("max |dv| / V0 on the chain beads, against the truth")
    ax.set_title("Velocity Verlet (= LAMMPS) around the default dt; circles: LAMMPS at the chosen dt", fontsize=10)
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=150)
    plt.close(fig)


def report(results: list[dict], elapsed: float) -> str:
    ok = all(r["lammps"] <= TOL for r in results)
    worst = max(r["largest"] / r["chosen"] for r in results)
    lines = [
        "# The default timestep against DOP853", "",
        f"Written by `python validation/default_dt.py` in {elapsed:.0f} s; {machine_text()}.", "",
        f"A run given no dt (`granlmp run SCENE`) has its dt chosen for the default tolerance {TOL:g}: max |dv| / V0 "
        "on the chain beads (heavy and light, a striker's), over the whole run, against the reference "
        "(`granlmp/studies/accuracy.py`: velocity Verlet trial runs, which reproduce LAMMPS's trajectory, against "
        "an RK4 solution whose Richardson estimate is a tenth of the tolerance). Here each choice is held "
        "against the truth, DOP853 at rtol 1e-12 (see *truth* below), on the same frames (every 0.5 tau). Coupling beads rattle chaotically "
        "between four neighbours and are reported, not bounded.", "",
        f"**Result:** the default meets the tolerance on {sum(r['lammps'] <= TOL for r in results)} of "
        f"{len(results)} scenes{'' if ok else ' (see the rows above 1e-3)'}; the largest dt on the frame grid "
        f"that meets it is at most {worst:.2f}x the chosen one.", "",
        "| scene | tau_end | chosen dt (tau) | truth | LAMMPS chain beads | the run's check | LAMMPS coupling beads | "
        "largest dt meeting tol | ratio | LAMMPS at it | trials | check s | LAMMPS run s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(
            f"| {r['name']} | {r['tau_end']:g} | {r['chosen']:.4g} | {r['truth']} | {r['lammps']:.2e} | {r['check']:.2e} | "
            f"{r['lammps_coupling']:.1e} | {r['largest']:.4g} | {r['largest'] / r['chosen']:.2f} | "
            f"{r['lammps_largest']:.2e} | {r['probes']} | {r['check_s']:.2f} | {r['run_s']:.2f} |")
    lines += [
        "", "*truth*: DOP853 at rtol 1e-12, unless an RK4 solution converged to a Richardson estimate of 1e-5 V0 "
        "disagrees with it by more than a tenth of the tolerance and DOP853 at rtol 1e-11 moves by at least half "
        "that: then DOP853 is the unconverged one, and the RK4 solution is the truth (below).", "",
        "*chain beads*: max |dv| / V0 against the truth over every frame and every bead but the coupling beads. "
        "*the run's check*: the same against the check's RK4 reference, as `granlmp run` prints it and stores in "
        "series.h5. *largest dt meeting tol*: the largest dt of a scan on the frame grid (0.5 tau / k) from "
        "0.7x to 2.5x the chosen dt, in steps of about 5 %, whose velocity Verlet run meets the tolerance "
        "against the truth; *LAMMPS at it*: LAMMPS's own error there. *check s*: the reference and the trial "
        "runs; *LAMMPS run s*: the LAMMPS run in this process.", "",
        "## The reference's fixed-step methods without dt", "",
        "`granlmp reference --method rk4` without dt takes the largest RK4 dt whose Richardson estimate "
        f"(against twice that dt) is {accuracy.RK4_RESULT_SHARE:g} of the tolerance; `--method verlet` takes the LAMMPS choice "
        "above (its trial runs are velocity Verlet's). The check's RK4 reference is listed with them.", "",
        "Errors against the truth above.", "",
        "| scene | RK4 dt (tau) | RK4 chain beads | its estimate | true / estimate | check reference: chain beads "
        "| its estimate | true / estimate |",
        "|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r['name']} | {r['rk4_dt']:.4g} | {r['rk4']:.2e} | {r['rk4_estimate']:.1e} | "
                     f"{r['rk4'] / r['rk4_estimate']:.2g} | {r['reference_error']:.1e} | "
                     f"{r['reference_estimate']:.1e} | {r['reference_error'] / r['reference_estimate']:.2g} |")
    lines += ["", "## LAMMPS against velocity Verlet at the same dt", "",
              "The trial runs stand for LAMMPS: max |dv| / V0 on the chain beads between the two at the chosen dt.",
              "", "| scene | to tau 100 | to tau_end |", "|---|---|---|"]
    lines += [f"| {r['name']} | {r['twin_100']:.1e} | {r['twin_end']:.1e} |" for r in results]
    chaotic = max(results, key=lambda r: r["twin_end"])
    odd = [r for r in results if r["gap"] > 0.1 * TOL]
    if odd:
        lines += ["", "## Where DOP853 is not the truth", ""]
        for r in odd:
            lines.append(
                f"- **{r['name']}**: DOP853 at rtol 1e-12 and the converged RK4 differ by {r['gap']:.2g} V0 on the "
                f"chain beads; DOP853 at rtol 1e-11 differs from rtol 1e-12 by {r['dop853_moves']:.2g} V0, so the "
                f"truth is {r['truth']}. LAMMPS at the chosen dt against DOP853 would read {r['lammps_vs_dop853']:.2e}.")
    lines += [
        "", "The scenes:", ""] + [f"- **{r['name']}**: {r['what']}" for r in results] + [
        "", f"![error against dt around the default]({FIGURE.relative_to(HERE)})", "",
        "Where light beads rattle, two solutions that differ by rounding alone part after a few hundred tau: "
        f"velocity Verlet and LAMMPS at the same dt agree to {chaotic['twin_100']:.1e} V0 to tau 100 and "
        f"differ by {chaotic['twin_end']:.1e} V0 by tau {chaotic['tau_end']:g} on {chaotic['name']} (table above). "
        "There the error at a dt is known only to that spread, which is why every run is checked after it "
        "ran, not only before.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="scene names (default: all)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    classes = scene_classes()
    results = [study(name, *item) for name, item in classes.items() if not args.only or name in args.only]
    figure(results)
    (HERE / "default_dt.md").write_text(report(results, time.perf_counter() - start), encoding="utf-8")
    print(f"wrote {HERE / 'default_dt.md'} and {FIGURE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The default timestep against DOP853 up to each run's horizon, on the presets and eight other scene classes;
writes validation/default_dt.md.

    python validation/default_dt.py            # about a minute on 2 cores

For each scene, with no dt given: the run ``granlmp run`` makes (granlmp.studies.accuracy.plan_run's dt for
the default tolerance, max |dv| / V0 <= 1e-3 on the chain beads, heavy and light, up to the run's horizon;
coupling beads reported apart), held against DOP853 (rtol 1e-12) on the same frames up to its horizon, and
the check's own figure (against its RK4 reference). Then the measured choice (choose_dt against the run's
reference) and the largest dt that meets the tolerance: velocity Verlet (LAMMPS's trajectory to rounding) at
dts on the frame grid from 0.7x to 2.5x the measured one in steps of about 5 %, each against DOP853 up to the
horizon; the largest that passes is run with LAMMPS too. The same for the reference's fixed-step methods: RK4
and velocity Verlet without dt (``granlmp reference --method rk4|verlet``). A figure shows each scene's error
against dt.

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
from granlmp.analysis.observed import observed_from_series, pointwise
from granlmp.machine import machine_text
from granlmp.model import Scene
from granlmp.studies import accuracy
from granlmp.studies.accuracy.reference import chain_error, observed_solution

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


def default_run(p, settings):
    """The run `granlmp run` makes without dt, in this process: (series, plan, seconds), as granlmp.cli.run does
    it (accuracy.run_checked: its check beside LAMMPS, and again at the measured dt where the error model's
    missed)."""
    start = time.perf_counter()
    plan = accuracy.plan_run(p, settings, dt_given=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        series, plan = accuracy.run_checked(plan, None, progress=False)
    return series, plan, time.perf_counter() - start


def study(name: str, what: str, scene: Scene, tau_end: float) -> dict:
    p = prepare(scene)
    settings = RunSettings(tau_end=tau_end, frame_every_tau=0.5)
    run, plan, default_s = default_run(p, settings)
    horizon = float(run.attrs["horizon_tau"])
    span = min(horizon, tau_end)
    upto = accuracy.frame_grid(RunSettings(tau_end=span, frame_every_tau=0.5))
    # the truth up to the horizon: DOP853 at rtol 1e-12, unless a converged RK4 (Richardson estimate 1e-5 V0)
    # disagrees with it by more than a tenth of the tolerance; then DOP853 at rtol 1e-11 shows whether DOP853
    # is the one that moves
    dop853 = observed_from_series(quiet("dop853", p, upto))
    rk4_truth = accuracy.reference_solution(p, upto, TOL, share=0.01)
    gap = chain_error(p, rk4_truth.observed, dop853)
    dop853_moves = math.nan
    truth, truth_name = dop853, "DOP853"
    if gap > 0.1 * TOL:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            looser = granlmp.get_engine("dop853").run(p, None, upto, progress=False, rtol=1e-11)
        dop853_moves = chain_error(p, observed_from_series(looser), dop853)
        if dop853_moves > gap / 2:
            truth, truth_name = rk4_truth.observed, f"RK4 dt {rk4_truth.dt_tau:.3g}"

    def chain(observed) -> float:
        return chain_error(p, observed, truth, span)

    default = plan.settings.dt_tau
    # LAMMPS against velocity Verlet at the same dt: the same trajectory, up to rounding and what chaos makes of it
    twin = quiet("verlet", p, plan.settings)
    spread = (np.hypot(run.vx - twin.vx, run.vy - twin.vy) / run.v0_m_s)[:, ~p.is_coupling].max(axis=1)
    spread_100 = float(spread[run.tau <= 100.0].max())

    # the measured choice (granlmp run's where it measures first, and its rerun), against the run's reference
    grid = accuracy.frame_grid(settings)
    start = time.perf_counter()
    choice = accuracy.choose_dt(p, grid, plan.reference, TOL)
    choose_s = time.perf_counter() - start
    measured = choice.dt_tau
    # the largest dt on the frame grid that meets TOL up to the horizon: velocity Verlet from 0.7x to 2.5x the
    # measured dt
    every = grid.frame_every_tau
    ks = sorted({max(1, round(every / (measured * 1.05 ** j))) for j in range(-7, 20)}, reverse=True)
    scan = []
    for k in ks:
        dt = every / k
        try:
            scan.append((dt, chain(observed_solution(p, "verlet", accuracy.on_frames(grid, dt), span))))
        except granlmp.errors.GranlmpError:   # unstable: the energy guard stopped it
            scan.append((dt, math.inf))
    largest = max((dt for dt, e in scan if e <= TOL), default=math.nan)
    lammps_largest = chain(observed_from_series(quiet("lammps", p, accuracy.on_frames(grid, largest)), span)) \
        if math.isfinite(largest) else math.nan

    rk4_settings, _, _ = accuracy.fixed_step_settings(p, settings, TOL, "rk4")
    rk4 = accuracy.reference_solution(p, grid, TOL, share=accuracy.RK4_RESULT_SHARE, largest=True, until_tau=span)
    result = {
        "name": name, "what": what, "tau_end": tau_end, "horizon": horizon, "policy": plan.policy,
        "default": default, "measured": measured, "lammps": chain(observed_from_series(run, span)),
        "lammps_coupling": pointwise(p, observed_from_series(run, span), truth, span, arrived=False).max_dv_coupling,
        "check": float(run.attrs["check_max_dv_chain"]), "probes": len(choice.probes), "default_s": default_s,
        "run_s": float(run.attrs["loop_time_s"]), "choose_s": choose_s, "largest": largest,
        "lammps_largest": lammps_largest, "scan": scan, "rk4_dt": rk4_settings.dt_tau, "rk4": chain(rk4.observed),
        "rk4_estimate": rk4.error_estimate, "reference_error": chain(plan.reference.observed),
        "reference_estimate": plan.reference.error_estimate, "truth": truth_name, "gap": gap,
        "dop853_moves": dop853_moves, "lammps_vs_dop853": chain_error(p, observed_from_series(run, span), dop853, span),
        "twin_100": spread_100, "twin_end": float(spread.max())}
    print(f"{name}: horizon {horizon:.4g}; default dt {default:.4g} ({plan.policy}) -> {result['lammps']:.2e} V0 "
          f"(check {result['check']:.2e}); measured {measured:.4g}; largest {largest:.4g} ({largest / measured:.2f}x "
          f"the measured, {largest / default:.2f}x the default); rk4 dt {rk4.dt_tau:.4g} -> {result['rk4']:.2e}",
          flush=True)
    return result


def figure(results: list[dict]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 5.0), constrained_layout=True)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for n, r in enumerate(results):
        dts, errs = zip(*[(d, e) for d, e in r["scan"] if math.isfinite(e)])
        line, = ax.loglog(np.array(dts) / r["measured"], errs, ".-", lw=0.8, ms=3, label=r["name"],
                          color=colours[(2 * n) % 20 + (2 * n) // 20])
        ax.plot(r["default"] / r["measured"], r["lammps"], "o", color=line.get_color(), ms=6, mfc="none")
    ax.axhline(TOL, color="k", lw=1.0, ls="--")
    ax.text(0.72, TOL * 1.12, f"tolerance {TOL:g} V0", fontsize=8)
    ax.set_xlabel("dt / the measured dt")
    ax.set_ylabel("max |dv| / V0 on the chain beads up to the horizon, against the truth")
    ax.set_title("Velocity Verlet (= LAMMPS) around the measured dt; circles: the default run (LAMMPS)", fontsize=10)
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=150)
    plt.close(fig)


def report(results: list[dict], elapsed: float) -> str:
    ok = all(r["lammps"] <= TOL for r in results)
    worst = max(r["largest"] / r["measured"] for r in results)
    model = [r for r in results if r["policy"] == "model"]
    lines = [
        "# The default timestep against DOP853, up to each run's horizon", "",
        f"Written by `python validation/default_dt.py` in {elapsed:.0f} s; {machine_text()}.", "",
        f"A run given no dt (`granlmp run SCENE`) is bounded by the default tolerance {TOL:g}: max |dv| / V0 on the "
        "chain beads (heavy and light, a striker's) up to its *horizon*, where two reference solutions started "
        "tol / 1e3 apart part by tol (granlmp/studies/accuracy/horizon.py; past it the run is held to its "
        "statistics, validation/long_runs.md). Its dt is the heavy-bead error model's, checked beside the run and "
        "run again at the measured dt if it missed (*model*), or measured first by velocity Verlet trial runs "
        "against an RK4 reference where that costs little against the run (*measured*; "
        "granlmp/studies/accuracy/plan.py). Here each run is held against the truth, DOP853 at rtol 1e-12 (see "
        "*truth* below), on the same frames (every 0.5 tau) up to its horizon; the measured choice "
        "(granlmp/studies/accuracy/reference.py: choose_dt) is made for every scene, and its dt set beside the "
        "largest that meets the tolerance. Coupling beads rattle chaotically between four neighbours and are "
        "reported, not bounded.", "",
        f"**Result:** the default meets the tolerance up to the horizon on {sum(r['lammps'] <= TOL for r in results)} "
        f"of {len(results)} scenes{'' if ok else ' (see the rows above 1e-3)'}; the largest dt on the frame grid "
        f"that meets it is at most {worst:.2f}x the measured one"
        + (f", and {min(r['largest'] / r['default'] for r in model):.2f}x to "
           f"{max(r['largest'] / r['default'] for r in model):.2f}x the error model's where the default took it"
           if model else "") + ".", "",
        "| scene | tau_end | horizon (tau) | default dt (tau) | from | truth | LAMMPS chain beads | the run's check | "
        "LAMMPS coupling beads | measured dt | largest dt meeting tol | largest / measured | largest / default | "
        "LAMMPS at it | trials | default run s | trials s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        horizon = "beyond the run" if math.isinf(r["horizon"]) else f"{r['horizon']:.4g}"
        lines.append(
            f"| {r['name']} | {r['tau_end']:g} | {horizon} | {r['default']:.4g} | {r['policy']} | {r['truth']} | "
            f"{r['lammps']:.2e} | {r['check']:.2e} | {r['lammps_coupling']:.1e} | {r['measured']:.4g} | "
            f"{r['largest']:.4g} | {r['largest'] / r['measured']:.2f} | {r['largest'] / r['default']:.2f} | "
            f"{r['lammps_largest']:.2e} | {r['probes']} | {r['default_s']:.2f} | {r['choose_s']:.2f} |")
    lines += [
        "", "*truth*: DOP853 at rtol 1e-12 up to the horizon, unless an RK4 solution converged to a Richardson "
        "estimate of 1e-5 V0 disagrees with it by more than a tenth of the tolerance and DOP853 at rtol 1e-11 moves "
        "by at least half that: then DOP853 is the unconverged one, and the RK4 solution is the truth (below).", "",
        "*chain beads*: max |dv| / V0 against the truth over every frame up to the horizon and every bead but the "
        "coupling beads. *the run's check*: the same against the check's RK4 reference, as `granlmp run` prints it "
        "and stores in series.h5. *largest dt meeting tol*: the largest dt of a scan on the frame grid (0.5 tau / k) "
        "from 0.7x to 2.5x the measured dt, in steps of about 5 %, whose velocity Verlet run meets the tolerance "
        "against the truth up to the horizon; *LAMMPS at it*: LAMMPS's own error there. *default run s*: the whole "
        "default run in this process (its check beside it); *trials s*: the measured choice's trial runs against "
        "the run's reference.", "",
        "## The reference's fixed-step methods without dt", "",
        "`granlmp reference --method rk4` without dt takes the largest RK4 dt whose Richardson estimate "
        f"(against twice that dt) is {accuracy.RK4_RESULT_SHARE:g} of the tolerance up to the horizon; `--method "
        "verlet` takes the measured choice above. The check's RK4 reference is listed with them.", "",
        "Errors against the truth above, up to the horizon.", "",
        "| scene | RK4 dt (tau) | RK4 chain beads | its estimate | true / estimate | check reference: chain beads "
        "| its estimate | true / estimate |",
        "|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r['name']} | {r['rk4_dt']:.4g} | {r['rk4']:.2e} | {r['rk4_estimate']:.1e} | "
                     f"{r['rk4'] / r['rk4_estimate']:.2g} | {r['reference_error']:.1e} | "
                     f"{r['reference_estimate']:.1e} | {r['reference_error'] / r['reference_estimate']:.2g} |")
    lines += ["", "## LAMMPS against velocity Verlet at the same dt", "",
              "The trial runs stand for LAMMPS: max |dv| / V0 on the chain beads between the two at the default dt.",
              "", "| scene | to tau 100 | to tau_end |", "|---|---|---|"]
    lines += [f"| {r['name']} | {r['twin_100']:.1e} | {r['twin_end']:.1e} |" for r in results]
    chaotic = max(results, key=lambda r: r["twin_end"])
    odd = [r for r in results if r["gap"] > 0.1 * TOL]
    if odd:
        lines += ["", "## Where DOP853 is not the truth", ""]
        for r in odd:
            lines.append(
                f"- **{r['name']}**: DOP853 at rtol 1e-12 and the converged RK4 differ by {r['gap']:.2g} V0 on the "
                f"chain beads up to the horizon; DOP853 at rtol 1e-11 differs from rtol 1e-12 by "
                f"{r['dop853_moves']:.2g} V0, so the truth is {r['truth']}. LAMMPS at the default dt against DOP853 "
                f"would read {r['lammps_vs_dop853']:.2e}.")
    lines += [
        "", "The scenes:", ""] + [f"- **{r['name']}**: {r['what']}" for r in results] + [
        "", f"![error against dt around the measured dt]({FIGURE.relative_to(HERE)})", "",
        "Two solutions that differ by rounding alone part too, later: velocity Verlet and LAMMPS at the same dt "
        f"agree to {chaotic['twin_100']:.1e} V0 to tau 100 and differ by {chaotic['twin_end']:.1e} V0 by tau "
        f"{chaotic['tau_end']:g} on {chaotic['name']} (table above), far past its horizon.", ""]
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

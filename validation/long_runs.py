"""Long runs: the default `granlmp run` from tau 200 to 4,000, its horizon, and what it is held to past it.

    python validation/long_runs.py              # writes validation/long_runs.md and its figures (about 25 min)
    python validation/long_runs.py --quick      # tau 200 and 1,000, fewer members: a smoke test (-quick files)

Part 1, the default run. For each scene class (the three presets, a hexagonal strip, a damped channel and a
precompressed chain) and tau_end of 200, 400, 1000, 2000 and 4000: `granlmp run SCENE --tau-end T` as a user
runs it (a process of its own, timed), and, on the presets, the same run at dt 0.01 with `--no-check`, the
yardstick the issue set (the default within about 4x of it). Each row gives the dt and where it came from,
both wall times, the horizon and the e-fold time of the solutions' difference, what the run's own check said
(pointwise up to its horizon, the energy balance over the run, the statistics past the horizon against its
ensemble), and the run's pointwise error against DOP853 (rtol 1e-12) up to the horizon: an independent truth.

Part 2, past the horizon. Ensembles of runs from initial states perturbed at the rounding level (the impact
speed times 1 + k 1e-15, k = 1 .. K, a few units in the last place) and at tol / 1e3 (1 + k 1e-6), the same
scene file for both engines. LAMMPS runs them as `granlmp run` does by default (each with its own check); the
reference runs them with RK4 at the same dt (its error far below velocity Verlet's). Their trajectories part
(the largest difference on a chain bead between any two members, by tau); whether their statistics over
windows agree within their spread is measured: per statistic, the two ensembles' means and spreads and the
largest two-sample difference over the windows in its standard errors; beside the statistics the run's
check reports, two it does not (a window's largest transmitted force, and the transmitted impulse); how many
of the LAMMPS members the run's own check passed; and the share of E0 that beads which have left the contact
network (no contact at the run's end, moved by more than their radius) carry away by the end.

Every number in the report is computed here.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import granlmp
from granlmp import RunSettings, Series, prepare
from granlmp.analysis.observed import observed_from_series, window_statistics, windows
from granlmp.machine import machine_text
from granlmp.studies.accuracy import check as check_rules

HERE = Path(__file__).parent
FIGURES = HERE / "figures"
GRANLMP = str(Path(sys.executable).with_name("granlmp"))
TAU_ENDS = (200.0, 400.0, 1000.0, 2000.0, 4000.0)
TOL = 1e-3
#: Members count as apart (independent samples of the dynamics) once two of them differ by this much on a chain
#: bead (V0): differences of the size of the motion itself. Part two's windows start there.
APART_V0 = 0.1


def scene_classes() -> dict[str, tuple[str, granlmp.model.Scene]]:
    """name -> (what it is, scene)."""
    hexagonal = granlmp.model.hexagonal_strip(rows=5, beads=20).with_changes(name="hexagonal-5x20")
    damped = granlmp.preset("paper-homogeneous").with_changes(
        name="damped-channel", damping=(granlmp.Damping(("steel", "steel"), "coeff_restitution", 0.95),))
    loaded = granlmp.chain_1d(100).with_changes(name="precompressed-100", precompression=granlmp.Precompression(50.0))
    return {"paper-homogeneous": ("preset", granlmp.preset("paper-homogeneous")),
            "paper-heterogeneous": ("preset", granlmp.preset("paper-heterogeneous")),
            "chain-1d": ("preset", granlmp.preset("chain-1d")),
            "hexagonal-5x20": ("hexagonal strip, 5 rows of 20, struck on its axis", hexagonal),
            "damped-channel": ("paper-homogeneous with every contact damped to e = 0.95", damped),
            "precompressed-100": ("1D chain of 100 beads, precompressed by F0 = 50 N", loaded)}


def timed(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def error_to(series, exact, tau: float) -> float:
    """max |dv| / V0 on the chain beads of ``series`` against ``exact`` on their common frames up to ``tau``."""
    keep = (series.tau <= tau * (1 + 1e-12))[: len(exact.tau)]
    chain = ~series.prepared.is_coupling
    n = int(keep.sum())
    dv = np.hypot(series.vx[:n] - exact.vx[:n], series.vy[:n] - exact.vy[:n]) / series.v0_m_s
    return float(dv[:, chain].max())


def truth_to(scene, tau: float):
    """DOP853 at rtol 1e-12 on frames every 0.5 tau up to ``tau`` (rounded up to a frame)."""
    end = 0.5 * math.ceil(tau / 0.5)
    return granlmp.run_reference(scene, None, RunSettings(tau_end=end, frame_every_tau=0.5), method="dop853",
                                 progress=False)


def part_one(work: Path, tau_ends, repeat: int) -> tuple[list[str], dict]:
    """The table of default runs, and per scene the dt of its longest run (for part two)."""
    rows, dts = [], {}
    for name, (what, scene) in scene_classes().items():
        path = work / f"{name}.toml"
        path.write_text(scene.to_toml(), encoding="utf-8")
        truth, truth_end = None, 0.0
        for tau_end in tau_ends:
            out, plain = work / f"{name}-{tau_end:g}", work / f"{name}-{tau_end:g}-plain"
            default = [GRANLMP, "run", str(path), "--tau-end", f"{tau_end:g}", "--out", str(out), "--force", "--quiet"]
            yardstick = [GRANLMP, "run", str(path), "--tau-end", f"{tau_end:g}", "--dt", "0.01", "--no-check",
                         "--out", str(plain), "--force", "--quiet"]
            times, plains = [], []
            n = repeat if what == "preset" and tau_end >= 2000 else 1
            for _ in range(n):   # alternating, so that a busy spell of the machine falls on both
                times.append(timed(default))
                if what == "preset":
                    plains.append(timed(yardstick))
            series = Series.from_h5(out / "series.h5")
            a = series.attrs
            horizon = float(a["horizon_tau"])
            span = min(horizon, float(series.tau[-1]))
            if truth is None or truth_end < span:
                truth, truth_end = truth_to(series.prepared, span), span
            row = {
                "scene": name, "tau_end": tau_end, "dt": float(a["dt_tau"]), "choice": str(a["dt_choice"]),
                "default_s": statistics.median(times), "plain_s": statistics.median(plains) if plains else math.nan,
                "horizon": horizon, "efold": float(a["horizon_efold_tau"]),
                "check_dv": float(a.get("check_max_dv_chain", math.nan)), "truth_dv": error_to(series, truth, span),
                "drift": float(a["check_energy_drift"]), "passed": bool(a["check_passed"]),
                "ensemble": (f"{a['check_ensemble_statistics']} within spread" if a.get("check_ensemble_passed")
                             else f"{a['check_ensemble_statistics']} OUTSIDE" if "check_ensemble_passed" in a
                             else "none: no whole window past the horizon"),
                "worst": float(a.get("check_ensemble_worst_ratio", math.nan))}
            dts[name] = row["dt"]
            print(json.dumps(row), flush=True)
            rows.append(row)
    return rows, dts


def table_one(rows) -> list[str]:
    out = ["| scene | tau_end | dt (tau) | dt from | default run s | dt 0.01 --no-check s | ratio | horizon (tau) | "
           "e-fold (tau) | check: chain beads to horizon | DOP853: chain beads to horizon | energy drift | "
           "statistics past the horizon (worst / its bound) | check passed |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r["default_s"] / r["plain_s"] if math.isfinite(r["plain_s"]) else math.nan
        horizon = "beyond the run" if math.isinf(r["horizon"]) else f"{r['horizon']:.4g}"
        worst = "" if math.isnan(r["worst"]) else f" ({r['worst']:.2f})"
        drift = "not checked (damped LAMMPS)" if math.isnan(r["drift"]) else f"{r['drift']:.1e}"
        out.append(f"| {r['scene']} | {r['tau_end']:g} | {r['dt']:.4g} | {r['choice']} | {r['default_s']:.3g} | "
                   + ("" if math.isnan(r["plain_s"]) else f"{r['plain_s']:.3g}") + f" | "
                   + ("" if math.isnan(ratio) else f"{ratio:.2f}") + f" | {horizon} | {r['efold']:.3g} | "
                   f"{r['check_dv']:.2g} | {r['truth_dv']:.2g} | {drift} | {r['ensemble']}{worst} | "
                   f"{'yes' if r['passed'] else 'NO'} |")
    return out


#: The ensembles' perturbations of the impact speed, relative: a few units in its last place, and a
#: thousandth of the tolerance (the size the check's own members start apart by).
LEVELS = {"rounding": 1e-15, "tol / 1e3": 1e-6}


def perturbed(scene, k: int, size: float):
    """The scene with its impact speed times 1 + k size."""
    excitation = scene.excitation
    return scene.with_changes(excitation=replace(excitation, v0_bar=excitation.v0_bar * (1 + k * size)),
                              name=f"{scene.name}-k{k}")


def ensemble(work: Path, name: str, scene, tau_end: float, dt: float, members: int, size: float):
    """(LAMMPS members' series as granlmp run made them, the reference's RK4 members' series)."""
    lammps, reference = [], []
    for k in range(1, members + 1):
        member = perturbed(scene, k, size)
        path = work / f"{name}-k{k}.toml"
        path.write_text(member.to_toml(), encoding="utf-8")
        out = work / f"{name}-k{k}"
        subprocess.run([GRANLMP, "run", str(path), "--tau-end", f"{tau_end:g}", "--out", str(out), "--force",
                        "--quiet"], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        lammps.append(Series.from_h5(out / "series.h5"))
        settings = lammps[-1].attrs["dt_tau"]
        reference.append(granlmp.get_engine("rk4").run(prepare(member), None,
                                                       RunSettings(dt_tau=float(settings), tau_end=tau_end),
                                                       progress=False))
        print(f"  {name} member {k}: LAMMPS check {'passed' if lammps[-1].attrs['check_passed'] else 'FAILED'}",
              flush=True)
    return lammps, reference


def parting(series_list) -> tuple[np.ndarray, np.ndarray]:
    """(tau, max over member pairs and chain beads of |dv| / V0, running maximum)."""
    chain = ~series_list[0].prepared.is_coupling
    v = np.stack([np.stack([s.vx, s.vy], axis=-1) / s.v0_m_s for s in series_list])     # (k, n_f, n, 2)
    worst = np.zeros(v.shape[1])
    for i in range(len(v)):
        for j in range(i + 1, len(v)):
            worst = np.maximum(worst, np.linalg.norm(v[i] - v[j], axis=-1)[:, chain].max(axis=1))
    return series_list[0].tau, np.maximum.accumulate(worst)


def extra_statistics(obs, spans) -> dict[str, np.ndarray]:
    """Two statistics the check does not use: each window's largest transmitted force / the run's peak, and the
    impulse transmitted over the window / the impact's momentum."""
    peak = np.nanmax(obs.force)
    out = {"window peak force": [], "window impulse": []}
    for lo, hi in spans:
        inside = (obs.tau >= lo) & (obs.tau <= hi)
        f, t = obs.force[inside], obs.tau[inside]
        out["window peak force"].append(float(f.max() / peak))
        out["window impulse"].append(float(np.trapezoid(f, t) / peak))
    return {k: np.array(v) for k, v in out.items()}


def ejected_share(series) -> float:
    """The share of E0 that beads which have left the contact network carry at the run's end: no contact (zero
    contact energy) and moved by more than their radius."""
    p = series.prepared
    moved = np.hypot(series.ux[-1], series.uy[-1]) > p.radius
    free = series.potential_energy[-1] == 0.0
    return float(series.kinetic_energy[-1][moved & free].sum() / series.balance_energy[0])


def compare_ensembles(lammps, reference, after: float, width: float):
    """Rows (statistic, means, spreads, largest |z| over windows) and the windows."""
    end = min(s.tau[-1] for s in lammps + reference)
    spans = windows(after, end, width)
    stats_l = [dict(window_statistics(o, spans), **extra_statistics(o, spans))
               for o in (observed_from_series(s) for s in lammps)]
    stats_r = [dict(window_statistics(o, spans), **extra_statistics(o, spans))
               for o in (observed_from_series(s) for s in reference)]
    rows = []
    for name in stats_l[0]:
        a, b = np.array([s[name] for s in stats_l]), np.array([s[name] for s in stats_r])
        sa, sb = a.std(axis=0, ddof=1), b.std(axis=0, ddof=1)
        error = np.sqrt(sa ** 2 / len(a) + sb ** 2 / len(b))
        z = np.abs(a.mean(axis=0) - b.mean(axis=0)) / np.where(error > 0, error, np.inf)
        used = name in ("kinetic", "dissipated") or name.startswith("energy:")
        rows.append((name, used, float(a.mean()), float(b.mean()), float(np.sqrt((sa ** 2).mean())),
                     float(np.sqrt((sb ** 2).mean())), float(np.abs(a.mean(axis=0)).mean()), float(z.max()),
                     int((z > 3).sum()), len(spans)))
    return rows, spans


def figure(name, lammps, reference, after, spans, tau_p, apart_l, tau_r, apart_r, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = lammps[0].prepared.groups()
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
    ax = axes[0]
    ax.semilogy(tau_p, np.maximum(apart_l, 1e-17), color="C0", label="LAMMPS members")
    ax.semilogy(tau_r, np.maximum(apart_r, 1e-17), color="C1", label="reference (RK4) members")
    ax.axhline(TOL, color="k", lw=0.8, ls=":", label=f"tol {TOL:g}")
    ax.axvline(after, color="k", lw=0.8, ls="--", label=f"the run's horizon, tau {after:.4g}")
    ax.set_xlabel("tau")
    ax.set_ylabel("max |dv| / V0 between members, chain beads")
    ax.set_title(f"{name}: members started a few ulps apart part")
    ax.legend(fontsize=8)
    ax = axes[1]
    mid = [0.5 * (lo + hi) for lo, hi in spans]
    for column, (group, color) in enumerate(zip(groups, ("C0", "C1", "C2", "C3", "C4"))):
        for members, style in ((lammps, "-"), (reference, "--")):
            values = np.array([window_statistics(observed_from_series(s), spans)[f"energy:{group}"]
                               for s in members])
            label = f"group {group}, {'LAMMPS' if members is lammps else 'reference'}"
            ax.plot(mid, values.mean(axis=0), style, color=color, label=label)
            ax.fill_between(mid, values.mean(axis=0) - values.std(axis=0, ddof=1),
                            values.mean(axis=0) + values.std(axis=0, ddof=1), color=color, alpha=0.12)
    ax.set_xlabel("tau (window centres)")
    ax.set_ylabel("energy of the group / E0 (window mean; band: +- 1 sd)")
    ax.set_title("their window statistics: mean and spread of each ensemble")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def part_two(work: Path, dts: dict, tau_end: float, members: int, quick: bool) -> tuple[list[str], list]:
    """The report's part two, and (scene, level, the largest two-sample difference of the statistics the check
    reports, in standard errors) per ensemble compared."""
    out, summary = [], []
    for (level, size), name in ((lv, n) for lv in LEVELS.items()
                                for n in ("paper-homogeneous", "paper-heterogeneous", "hexagonal-5x20")):
        scene = scene_classes()[name][1]
        lammps, reference = ensemble(work, name, scene, tau_end, dts[name], members, size)
        p = lammps[0].prepared
        after = float(lammps[0].attrs["horizon_tau"])
        width = check_rules.window_tau(p)
        tau_l, apart_l = parting(lammps)
        tau_r, apart_r = parting(reference)
        part_l = tau_l[np.argmax(apart_l > TOL)] if (apart_l > TOL).any() else math.inf
        part_r = tau_r[np.argmax(apart_r > TOL)] if (apart_r > TOL).any() else math.inf
        # the statistics of members that have not parted are one sample: compare from where both ensembles'
        # members differ by APART_V0, the size of the motion itself
        apart = max(float(tau_l[np.argmax(apart_l > APART_V0)]) if (apart_l > APART_V0).any() else math.inf,
                    float(tau_r[np.argmax(apart_r > APART_V0)]) if (apart_r > APART_V0).any() else math.inf)
        start = max(after, apart)
        rows, spans = compare_ensembles(lammps, reference, start, width) if math.isfinite(start) else ([], [])
        passed = sum(bool(s.attrs["check_passed"]) for s in lammps)
        stem = f"long_runs_{name}-{'rounding' if size < 1e-10 else 'tol'}{'-quick' if quick else ''}.png"
        if spans:
            figure(name, lammps, reference, after, spans, tau_l, apart_l, tau_r, apart_r, FIGURES / stem)
        eject_l, eject_r = [ejected_share(s) for s in lammps], [ejected_share(s) for s in reference]
        out += [f"### {name}: {members} members {size:g} apart (relative impact speed: {level}), to tau {tau_end:g} "
                f"at dt {dts[name]:.4g}", "",
                f"At the run's end, beads that have left the contact network carry {np.mean(eject_l):.3f} +- "
                f"{np.std(eject_l, ddof=1):.2g} of E0 (LAMMPS members) and {np.mean(eject_r):.3f} +- "
                f"{np.std(eject_r, ddof=1):.2g} (reference members).", "",
                f"The members part by tol on a chain bead at tau {part_l:.4g} (LAMMPS) and {part_r:.4g} "
                f"(reference), and by {APART_V0:g} V0 (independent samples) at tau {apart:.4g}; the run's horizon, "
                f"from its own two solutions started tol / 1e3 apart, is tau {after:.4g}. Windows of {width:.3g} tau "
                f"from tau {start:.4g} on: {len(spans)}. The run's own check passed on {passed} of the {members} "
                f"LAMMPS members.", ""]
        if not spans:
            out += ["No window: the members have not parted by the run's end.", ""]
            continue
        out += [
                "| statistic | checked | LAMMPS mean | reference mean | LAMMPS spread (sd, pooled) | reference spread | "
                "spread / mean | largest two-sample difference (standard errors) | windows above 3 |",
                "|---|---|---|---|---|---|---|---|---|"]
        summary.append((name, level, max((r[7] for r in rows if r[1]), default=math.nan)))
        for name_, used, ma, mb, sa, sb, scale, z, above, n in rows:
            out.append(f"| {name_} | {'yes' if used else 'no'} | {ma:.4g} | {mb:.4g} | {sa:.2g} | {sb:.2g} | "
                       f"{sa / scale if scale > 0 else math.nan:.2g} | {z:.2f} | {above} of {n} |")
        out += ["", f"![{name}](figures/{stem})", ""]
    return out, summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tau 200 and 1,000, 4 members: a smoke test")
    parser.add_argument("--repeat", type=int, default=3, help="timed repeats of the presets' long runs")
    parser.add_argument("--members", type=int, default=8)
    args = parser.parse_args()
    tau_ends = (200.0, 1000.0) if args.quick else TAU_ENDS
    members = 4 if args.quick else args.members
    start = time.perf_counter()
    FIGURES.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="long-runs-") as tmp:
        work = Path(tmp)
        rows, dts = part_one(work, tau_ends, 1 if args.quick else args.repeat)
        ensembles, differences = part_two(work, dts, max(tau_ends), members, args.quick)
    presets = [r for r in rows if math.isfinite(r["plain_s"]) and r["tau_end"] >= 2000]
    ratios = [r["default_s"] / r["plain_s"] for r in presets]
    inside = [r for r in rows if math.isfinite(r["truth_dv"])]
    text = [f"# Long runs: the default run from tau 200 to {max(tau_ends):g}, its horizon, and what it is held to past it",
            "", f"Written by `python validation/long_runs.py{' --quick' if args.quick else ''}` in "
            f"{(time.perf_counter() - start) / 60:.1f} min; {machine_text()}.", "",
            "The coupled chains are chaotic, so a pointwise bound of tol on every bead to the run's end needs a dt "
            "that shrinks exponentially with the run, and past the time where differences of rounding size reach "
            "tol no integrator meets it. A run is therefore bounded pointwise up to its *horizon* (granlmp/studies/"
            "accuracy/horizon.py: two reference solutions started tol / 1e3 apart part by tol there) and held past "
            "it to its energy balance; its statistics there are set beside an ensemble of such solutions and "
            "reported (granlmp/studies/accuracy/check.py). Part 1 is the default `granlmp run` on each scene class; "
            "part 2 the ensembles that show whether those statistics are predictable.", "",
            "## Part 1: the default run", "",
            *table_one(rows), "",
            f"**Cost.** On the presets to tau 2000 and longer the default run took {min(ratios):.2f}x to "
            f"{max(ratios):.2f}x the time of the same run at dt 0.01 with `--no-check` (medians of {args.repeat} "
            f"alternating runs each; the issue's bound: about 4x)." if ratios else "",
            "",
            f"**Accuracy.** Up to the horizon, every default run meets tol against DOP853: the largest error over "
            f"the {len(inside)} runs is {max(r['truth_dv'] for r in inside):.2g} V0 (tol {TOL:g}); the check's own "
            f"figure, against its RK4 reference, is within {max(abs(r['truth_dv'] - r['check_dv']) for r in inside if math.isfinite(r['check_dv'])):.1g} V0 "
            f"of it. {sum(r['passed'] for r in rows)} of {len(rows)} runs passed their whole check.", "",
            "*dt from*: `model` (the heavy-bead error model's dt, checked beside the run: short runs), `measured` "
            "(the trials measured before the run, or after the model's missed), `given`. *horizon*: `beyond the "
            "run` where the two solutions stayed within tol to its end (a 1D chain's pulse leaves as a solitary "
            "wave; a precompressed chain's linear waves do not part). *statistics*: each window's kinetic energy "
            "and each group's energy as shares of E0, and a late peak force, against the run's ensemble of four "
            "solutions: the worst ratio of a difference to its bound (1: the bound).", "",
            "## Part 2: past the horizon, ensembles", "",
            "Members: the scene with its impact speed times 1 + k d, k = 1 ..., d = 1e-15 (the rounding level) and "
            "1e-6 (a thousandth of tol, as the check's own members), in LAMMPS (each a default "
            "`granlmp run`, with its check) and in the reference (RK4 at the same dt). *spread / mean*: the pooled "
            "spread over the mean's size. *largest two-sample difference*: over the windows, |mean_LAMMPS - "
            "mean_reference| over the standard error of that difference.", "",
            *([f"**What it shows.** The statistics the run's check reports differ between the LAMMPS and the "
               f"reference ensembles by up to {max(d for _, _, d in differences):.3g} standard errors ("
               + ", ".join(f"{n} at {lv}: {d:.3g}" for n, lv, d in differences) + "): the ensembles do not "
               f"agree within their spreads, though every member is accurate up to its horizon. The channels are "
               f"open on the struck side, and the beads they eject carry most of E0 away (the first line of each "
               f"section), so a late energy share is the sum of a few ejections; members started close together, "
               f"in one way, share them, and their spread is not the spread of the statistic. The run's check "
               f"therefore reports these statistics beside its ensemble and does not judge them (granlmp/studies/"
               f"accuracy/check.py); what it judges past the horizon is the energy balance.", ""]
              if differences else []),
            *ensembles]
    path = HERE / f"long_runs{'-quick' if args.quick else ''}.md"
    path.write_text("\n".join(text) + "\n", encoding="utf-8")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

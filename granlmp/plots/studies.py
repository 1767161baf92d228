"""Figures of the studies: the work-precision plot of ``granlmp bench``, the stability maps of ``granlmp stress``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .common import pyplot, save


def work_precision(result, path: str | Path) -> Path:
    """Log-log work-precision plot of a :class:`~granlmp.studies.bench.BenchResult`: heavy-bead error (V0)
    against seconds, one line per engine."""
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(8.5, 6), constrained_layout=True)
    styles = {
        "lammps": ("LAMMPS velocity Verlet, loop time (label: dt in tau)", "C0", "o", "-"),
        "lammps-whole": ("LAMMPS, whole run_lammps call", "C0", "o", ":"),
        "rk4": ("reference RK4, compiled (label: dt in tau)", "C1", "s", "-"),
        "dop853": ("reference DOP853 (label: rtol)", "C2", "^", "-"),
    }
    floor = 1e-12
    for key, (label, colour, marker, ls) in styles.items():
        method = "lammps" if key == "lammps-whole" else key
        pts = [p for p in result.points if p.method == method and p.status == "ok"]
        if not pts:
            continue
        pts.sort(key=lambda p: -p.value)  # along the sweep: larger steps and tolerances first
        t = np.array([p.whole_median_s if key == "lammps-whole" else p.time_median_s for p in pts])
        lo = np.array([p.whole_min_s if key == "lammps-whole" else p.time_min_s for p in pts])
        hi = np.array([p.whole_max_s if key == "lammps-whole" else p.time_max_s for p in pts])
        e = np.maximum([p.max_dv_heavy for p in pts], floor)
        ax.errorbar(t, e, xerr=[t - lo, hi - t], color=colour, marker=marker, ls=ls, ms=5 if ls == "-" else 3,
                    lw=1.3 if ls == "-" else 1.0, capsize=2, label=label, alpha=1.0 if ls == "-" else 0.6)
        if key != "lammps-whole":
            for p, ti, ei in zip(pts, t, e):
                ax.annotate(f"{p.value:g}", (ti, ei), textcoords="offset points", xytext=(4, 4),
                            fontsize=7, color=colour)
    failed = [p for p in result.points if p.status != "ok"]
    ax.set_xscale("log")
    ax.set_yscale("log")
    for level in (1e-3, 1e-6):
        ax.axhline(level, color="0.5", lw=0.7, ls="--")
        ax.annotate(f"{level:g} V0", (1.0, level), xycoords=("axes fraction", "data"), xytext=(-4, 3),
                    textcoords="offset points", ha="right", fontsize=8, color="0.4")
    truth = result.truth
    ax.axhline(max(truth["max_dv_heavy_of_twice_its_step"], floor), color="0.7", lw=0.7, ls=":")
    ax.set_xlabel("wall time (s): median of repeats, bars min-max")
    ax.set_ylabel(r"max $|v - v_\mathrm{truth}|$ / $V_0$ over heavy beads and frames")
    c = result.config
    title = (f"{result.scene_name}: work-precision to tau = {c.tau_end:g} "
             f"(truth RK4 dt {truth['dt_tau']:.3g} tau; dotted grey: its own error)")
    if failed:
        title += "\nfailed: " + ", ".join(f"{p.method} {p.value:g}" for p in failed)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower left")
    return save(fig, path)


#: How the stability maps draw each engine: colour and legend label.
_COLOURS = {"lammps": "C0", "rk4": "C3", "verlet": "C4", "dop853": "C2"}
_LABELS = {"lammps": "LAMMPS (velocity Verlet)", "rk4": "reference RK4", "verlet": "reference velocity Verlet",
           "dop853": "reference DOP853"}


def stability_maps(result, curves: dict, out: Path, stem: str, accurate: float) -> list[Path]:
    """One figure per study of a :class:`~granlmp.studies.stress.StressResult` that ran: ``stem``-dt, -v0, -mass,
    -long.png in ``out``; ``curves`` are the long runs' energy drift curves, ``accurate`` the error (V0) the
    study calls accurate (a line on the dt and V0 maps)."""
    paths = []
    for study, draw in (("dt", _dt_map), ("v0", _v0_map), ("mass", _mass_map)):
        points = [p for p in result.points if p.study == study]
        if points:
            paths.append(draw(result, points, out / f"{stem}-{study}.png", accurate))
    if curves:
        paths.append(_drift_curves(result, curves, out / f"{stem}-long.png"))
    return paths


def _engines(points) -> list[str]:
    return list(dict.fromkeys(p.engine for p in points))


def _axes(ax, xlabel: str, ylabel: str, title: str | None = None, legend: dict | None = None) -> None:
    """Label a log-log panel: axes, title, a grid on both scales, a legend if asked for."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    if legend is not None:
        ax.legend(**legend)


def _dt_map(result, dt_pts, path: Path, accurate: float) -> Path:
    """Error against dt / t_c, where each engine blows up marked."""

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.6), constrained_layout=True)
    for engine in _engines(dt_pts):
        e = [p for p in dt_pts if p.engine == engine]
        if not e:
            continue
        ok = [p for p in e if np.isfinite(p.error_heavy)]
        ax.loglog([p.dt_over_tc for p in ok], [max(p.error_heavy, 1e-16) for p in ok], "o-",
                  color=_COLOURS[engine], label=_LABELS[engine])
        for p in e:
            if p.status in ("unstable", "model", "failed"):
                ax.axvline(p.dt_over_tc, color=_COLOURS[engine], ls=":", lw=1.2)
                ax.annotate(f"{_LABELS[engine].split()[0]} {p.status}\nat dt = {p.dt_tau:g} tau",
                            (p.dt_over_tc, 1e-1), fontsize=7, color=_COLOURS[engine], rotation=90,
                            ha="right", va="center")
    ax.axhline(accurate, color="k", lw=0.8, ls="--", label=f"accuracy limit {accurate:g} V0")
    _axes(ax, r"$dt / t_c$ (shortest Hertz contact time $t_c$ = " f"{dt_pts[0].tc_tau:.3g} " r"$\tau$)",
          r"max $|\Delta v| / V_0$, heavy beads",
          f"{result.scene}: error and stability against the timestep (tau <= {dt_pts[0].tau_end:g})",
          legend={"fontsize": 8, "loc": "lower right"})
    return save(fig, path)


def _v0_map(result, v0_pts, path: Path, accurate: float) -> Path:
    """Error against V0_bar at a fixed dt and at the tolerance's dt; the largest overlap beside it."""

    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for engine in _engines(v0_pts):
        for choice, ls in (("fixed", "-"), ("tol", "--")):
            e = [p for p in v0_pts if p.engine == engine and p.dt_choice.startswith(choice)
                 and np.isfinite(p.error_heavy)]
            if e:
                name = f"dt = {e[0].dt_tau:g} tau" if choice == "fixed" else e[0].dt_choice.replace("tol", "--tol")
                ax.loglog([p.v0_bar for p in e], [max(p.error_heavy, 1e-16) for p in e], "o" + ls,
                          color=_COLOURS[engine], label=f"{_LABELS[engine]}, {name}")
    ax.axhline(accurate, color="k", lw=0.8, ls="--")
    _axes(ax, r"$\bar V_0 = V_0 / (\sqrt{\zeta} R_1)$", r"max $|\Delta v| / V_0$, heavy beads",
          "error against impact speed", legend={"fontsize": 7})
    ov = sorted({(p.v0_bar, p.max_overlap_r1) for p in v0_pts if np.isfinite(p.max_overlap_r1)
                 and p.engine == "rk4" and p.dt_choice == "fixed"})
    if ov:
        ax2.loglog([v for v, _ in ov], [o for _, o in ov], "o-", color="k")
    _axes(ax2, r"$\bar V_0$", r"largest overlap $\delta / R_1$", "largest contact overlap")
    fig.suptitle(f"{result.scene}: impact speeds from 1e-6 to 1e-2", fontsize=10)
    return save(fig, path)


def _mass_map(result, mass_pts, path: Path, accurate: float) -> Path:
    """The largest stable dt against the light beads' mass, in tau and in contact times."""
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for engine in _engines(mass_pts):
        for n, label in enumerate(sorted({p.dt_choice for p in mass_pts})):
            stable = {}
            for p in mass_pts:
                if p.engine == engine and p.dt_choice == label and p.status == "ok":
                    stable[p.mass_ratio] = (max(stable.get(p.mass_ratio, (0.0,))[0], p.dt_tau), p.tc_tau)
            if not stable:
                continue
            ratios = sorted(stable)
            ls = ["-", "--"][n % 2]
            ax.loglog(ratios, [stable[r][0] for r in ratios], "o" + ls, color=_COLOURS[engine],
                      label=f"{_LABELS[engine]}: {label}")
            ax2.semilogx(ratios, [stable[r][0] / stable[r][1] for r in ratios], "o" + ls,
                         color=_COLOURS[engine], label=f"{_LABELS[engine]}: {label}")
    tcs = sorted({(p.mass_ratio, p.tc_tau, p.dt_choice) for p in mass_pts})
    for n, label in enumerate(sorted({t[2] for t in tcs})):
        r = [t for t in tcs if t[2] == label]
        ax.loglog([t[0] for t in r], [t[1] for t in r], "k" + ["-", "--"][n % 2], lw=0.8,
                  label=f"shortest contact time t_c ({label})")
    _axes(ax, "light / heavy bead mass", r"largest stable $dt$ ($\tau$)", legend={"fontsize": 7})
    _axes(ax2, "light / heavy bead mass", r"largest stable $dt / t_c$")
    ax2.set_ylim(0, None)
    fig.suptitle(f"{result.scene}: the stable timestep follows the lightest bead's contact time", fontsize=10)
    return save(fig, path)


def _drift_curves(result, curves: dict, path: Path) -> Path:
    """|E / E0 - 1| of the long runs against tau."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    for engine, (tau, rel) in curves.items():
        ax.semilogy(tau, np.maximum(np.abs(rel), 1e-17), color=_COLOURS[engine], lw=0.8,
                    label=f"{_LABELS[engine]}, dt = 0.01 tau")
    _axes(ax, r"$\tau = \sqrt{\zeta}\, t$", r"$|E / E_0 - 1|$", f"{result.scene}: energy drift over a long run",
          legend={"fontsize": 8})
    return save(fig, path)

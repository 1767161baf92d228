"""The ``granlmp`` command line.

    granlmp scenes                          list the presets
    granlmp deck SCENE --out DIR            render a LAMMPS deck only
    granlmp run SCENE [--out DIR] ...       run LAMMPS, write DIR/series.h5
    granlmp reference SCENE [--out DIR] ... solve the same equations with the reference ODE solver
    granlmp compare A.h5 B.h5 [--json]      error metrics of A against B (and an overlay plot)
    granlmp plot SERIES.h5 --out DIR        the paper's figures of a series
    granlmp summary SERIES.h5 [--json]      peak force, equipartition bead, energy attenuation, ...
    granlmp stress SCENE [--out DIR]        where integration stays right and where it breaks
    granlmp sweep SWEEP.toml --out DIR      run a sweep's points in parallel; --status DIR, --plot DIR
    granlmp bench SCENE [--out DIR]         work-precision benchmark of LAMMPS, RK4 and DOP853

SCENE is a preset name or a TOML scene file. Any user error prints one line
on stderr and exits with status 2; ``--debug`` shows tracebacks.
"""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from dataclasses import replace
from pathlib import Path

from .errors import GranlmpError, SettingsError


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not usage + message
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _scene_and_settings(args):
    from .scene import RunSettings, load

    # Warnings about the scene (units of a suspicious magnitude) are shown only if the scene is valid:
    # an invalid one gets its one-line error alone.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene, file_settings = load(args.scene)
    for w in caught:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    settings = file_settings or RunSettings()
    overrides = {name: value for name, value in
                 (("dt_tau", args.dt), ("tau_end", args.tau_end), ("frame_every_tau", args.frame_every))
                 if value is not None}
    try:
        settings = replace(settings, **overrides)
    except SettingsError as exc:
        # name the flags the user typed, not the fields behind them
        flags = {"dt_tau": "--dt", "tau_end": "--tau-end", "frame_every_tau": "--frame-every"}
        message = str(exc).replace("run setting ", "")
        for field, flag in flags.items():
            if field in overrides:
                message = re.sub(rf"\b{field}\b", flag, message)
        raise SettingsError(message) from None
    return scene, settings


def _cmd_scenes(args) -> int:
    from .scene import PRESETS

    for name, build in PRESETS.items():
        scene = build()
        n_coupling = sum(1 for b in scene.beads if b.chain == 3)
        print(f"{name:22s} {scene.chains} chain(s) x {scene.beads_per_chain} beads, {n_coupling} coupling beads, "
              f"walls: {', '.join(scene.walls)}; V0 = {scene.v0_m_s:.4g} m/s (V0_bar = {scene.v0_bar:.3g})")
    return 0


def _cmd_deck(args) -> int:
    from .deck import render_deck
    from .pipeline import SCENE_FILE, staged_directory

    scene, settings = _scene_and_settings(args)
    deck = render_deck(scene, settings)
    with staged_directory(args.out, force=args.force) as tmp:
        deck.write(tmp)
        (tmp / SCENE_FILE).write_text(scene.to_toml(settings), encoding="utf-8")
    print(f"deck of {scene.name} written to {args.out} ({deck.n_steps} steps of {deck.dt_s:.6g} s); "
          f"run it with: cd {args.out} && lmp -in in.granlmp")
    return 0


def _cmd_run(args) -> int:
    from .pipeline import run_lammps

    scene, settings = _scene_and_settings(args)
    how = ""
    if args.tol is not None:
        settings, how = _settings_for_tolerance(scene, settings, args)
    out = Path(args.out) if args.out else Path("runs") / scene.name
    series = run_lammps(scene, out, settings, force=args.force, progress=not args.quiet, resume=args.resume,
                        n_ranks=args.np, binary_dump=args.binary_dump)
    if args.resume and series.attrs.get("resumed"):
        print(f"{out} already holds this run; nothing to do (use --force to run it again)")
        return 0
    print(_summary(scene, settings, series,
                   f"LAMMPS dt = {settings.dt_tau:g} tau{how}, loop {series.attrs['loop_time_s']:.3g} s", out))
    return 0


def _settings_for_tolerance(scene, settings, args):
    """The settings with the dt that --tol asks for (see granlmp.timestep), and a note saying so."""
    from .timestep import check_tolerance, dt_for_tolerance, on_frame_grid, predicted_error

    tol = check_tolerance(args.tol)
    if args.dt is not None:
        raise SettingsError("give --dt or --tol, not both (--tol chooses the timestep)")
    # dt divides the frame interval, so frames fall on the grid a reference run of these settings has
    dt = on_frame_grid(dt_for_tolerance(scene, tol, settings.tau_end), settings.frame_every_tau)
    try:
        settings = replace(settings, dt_tau=dt)
    except SettingsError as exc:
        raise SettingsError(f"--tol {tol:g}: {str(exc).replace('run setting ', '')}") from None
    return settings, (f" (from --tol {tol:g}: predicted heavy-bead error "
                      f"{predicted_error(scene, dt, settings.tau_end):.2g} V0)")


def _cmd_bench(args) -> int:
    from .bench import BenchConfig, run_bench, summary_lines, write_outputs
    from .scene import load

    scene, _ = load(args.scene)
    lists = {name: _number_list(getattr(args, name), flag) for name, flag in
             (("lammps_dt", "--lammps-dt"), ("rk4_dt", "--rk4-dt"), ("rtol", "--rtol"))}
    config = BenchConfig(tau_end=args.tau_end, frame_every_tau=args.frame_every, repeats=args.repeats,
                         **{field: lists[name] for field, name in (("lammps_dt_tau", "lammps_dt"),
                                                                   ("rk4_dt_tau", "rk4_dt"),
                                                                   ("dop853_rtol", "rtol"))
                            if lists[name] is not None})
    out = Path(args.out) if args.out else Path("runs") / f"{scene.name}-bench"
    log = (lambda message: None) if args.quiet else (lambda message: print(message, file=sys.stderr, flush=True))
    result = run_bench(scene, config, log=log)
    paths = write_outputs(result, out, stem=scene.name)
    print("\n".join(summary_lines(result)))
    print(f"  wrote {', '.join(str(p) for p in paths)}")
    return 0


def _cmd_stress(args) -> int:
    import math

    from .scene import load
    from .stress import ENGINES, STUDIES, run_stress, summary_lines, write_outputs

    scene, _ = load(args.scene)
    studies = [x.strip() for x in args.studies.split(",") if x.strip()]
    engines = [x.strip() for x in args.engines.split(",") if x.strip()]
    for given, valid, flag in ((studies, STUDIES, "--studies"), (engines, ENGINES, "--engines")):
        bad = [x for x in given if x not in valid]
        if bad or not given:
            raise SettingsError(f"{flag}: {', '.join(bad) or 'nothing'} is not valid. Please choose from: "
                                f"{', '.join(valid)}")
    for value, flag in ((args.tau_end, "--tau-end"), (args.long_tau_end, "--long-tau-end")):
        if not (math.isfinite(value) and value > 0):
            raise SettingsError(f"{flag} must be a finite number > 0, got {value!r}")
    out = Path(args.out) if args.out else Path("runs") / f"{scene.name}-stress"
    log = (lambda message: None) if args.quiet else (lambda message: print(message, file=sys.stderr, flush=True))
    result, curves = run_stress(scene, studies=studies, engines=engines, tau_end=args.tau_end,
                                long_tau_end=args.long_tau_end, report=log)
    paths = write_outputs(result, curves, out, stem=scene.name)
    print("\n".join(summary_lines(result)))
    print(f"  wrote {', '.join(str(p) for p in paths)}")
    return 0


def _number_list(text, flag):
    """'0.01,0.02' -> (0.01, 0.02); '' -> () (skip that method); None -> None (the default sweep)."""
    if text is None:
        return None
    try:
        return tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise SettingsError(f"{flag} must be a comma-separated list of numbers, got {text!r}") from None


def _summary(scene, settings, series, engine_line: str, out: Path) -> str:
    from .analysis import pulse_arrived
    from .analysis import refined_peak as peak
    from .compare import energy_drift
    from .pipeline import SERIES_FILE

    lines = [f"{scene.name}: {series.n_frames} frames to tau = {series.tau[-1]:.6g}, {engine_line}",
             f"  max relative energy drift {energy_drift(series):.2e}"]
    if pulse_arrived(series):
        f, t = peak(series.tau, series.transmitted_force)
        lines.append(f"  peak transmitted force {f:.4g} N at tau = {t:.4g}")
    elif "right" in scene.walls:
        lines.append(f"  the pulse has not reached the right wall by tau = {series.tau[-1]:.4g}")
    lines.append(f"  wrote {out / SERIES_FILE}")
    return "\n".join(lines)


def _cmd_reference(args) -> int:
    from .errors import GranlmpError
    from .pipeline import run_reference

    scene, settings = _scene_and_settings(args)
    if not (args.rtol > 0 and args.rtol < 1):
        raise GranlmpError(f"--rtol must lie in (0, 1), got {args.rtol!r}")
    out = Path(args.out) if args.out else Path("runs") / f"{scene.name}-{args.method}"
    series = run_reference(scene, out, settings, method=args.method, rtol=args.rtol, force=args.force,
                           resume=args.resume)
    if args.resume and series.attrs.get("resumed"):
        print(f"{out} already holds this run; nothing to do (use --force to run it again)")
        return 0
    how = (f"RK4 dt = {settings.dt_tau:g} tau" if args.method == "rk4" else f"DOP853 rtol = {args.rtol:g}")
    print(_summary(scene, settings, series, f"{how}, solved in {series.attrs['solve_time_s']:.3g} s", out))
    return 0


def _cmd_compare(args) -> int:
    import json

    from .compare import compare, parse_beads
    from .plots import overlay
    from .series import Series

    a, b = Series.from_h5(args.a), Series.from_h5(args.b)
    result = compare(a, b)
    print(json.dumps(result.as_dict(), indent=2) if args.json else result.text())
    if args.plot:
        beads = parse_beads(args.beads, a.scene) if args.beads else _default_beads(a.scene)
        overlay(a, b, beads, args.plot, label_a="A", label_b="B")
        if not args.json:
            print(f"  overlay plot: {args.plot}")
    return 0


def _cmd_plot(args) -> int:
    from .plots import STANDARD_FIGURES, plot_series
    from .series import Series

    series = Series.from_h5(args.series)
    paths = plot_series(series, args.out, fmt=args.format, si=args.si, progress=True)
    print(f"{len(paths)} figures of {series.scene.name} ({series.engine}) in {args.out}:")
    for path in paths:
        print(f"  {path.name:22s} {STANDARD_FIGURES[path.stem]}")
    return 0


def _cmd_summary(args) -> int:
    import json

    from .analysis import summarize
    from .series import Series

    if not (args.rtol > 0 and args.rtol < 1):
        raise GranlmpError(f"--rtol must lie in (0, 1), got {args.rtol!r}")
    summary = summarize(Series.from_h5(args.series), rtol=args.rtol)
    print(json.dumps(summary.as_dict(), indent=2) if args.json else summary.text())
    return 0


def _cmd_sweep(args) -> int:
    import signal

    from . import sweep as sw

    modes = [m for m, given in (("SWEEP.toml", args.sweep), ("--status", args.status), ("--plot", args.plot))
             if given]
    if len(modes) != 1:
        raise sw.SweepError("give one of SWEEP.toml (with --out DIR), --status DIR and --plot DIR")
    if args.status:
        print(sw.status_text(args.status))
        return 0
    if args.plot:
        if not args.metric or not args.x:
            raise sw.SweepError("--plot needs --metric METRIC and --x PARAM")
        where = {}
        for item in args.where or []:
            key, sep, value = item.partition("=")
            if not sep:
                raise sw.SweepError(f"--where takes PARAM=VALUE, got {item!r}")
            where[key.strip()] = value.strip()
        path = sw.plot_sweep(args.plot, args.metric, args.x, args.y, path=args.figure, where=where)
        print(f"wrote {path}")
        return 0
    if not args.out:
        raise sw.SweepError("granlmp sweep SWEEP.toml needs --out DIR (the sweep directory)")
    sweep = sw.load_sweep(args.sweep)  # every point is validated before anything runs
    executor = client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise sw.SweepError("--scheduler needs Dask: pip install 'granlmp[dask]'") from None
        try:
            client = Client(args.scheduler, timeout=30)
        except (OSError, TimeoutError) as exc:
            raise sw.SweepError(f"cannot reach the Dask scheduler {args.scheduler}: {exc}") from None
        executor = client.get_executor()

    # SIGTERM (a batch system's stop) stops the sweep the way Ctrl-C does.
    def _terminate(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        report = sw.run_sweep(sweep, args.out, executor=executor, jobs=args.jobs, progress=not args.quiet)
    finally:
        signal.signal(signal.SIGTERM, previous)
        if client is not None:
            client.close()
    print(report.text())
    if report.interrupted:
        return 130
    return 1 if report.failed else 0


def _default_beads(scene) -> list[tuple[int, int]]:
    """The struck bead's chain at its start, middle and end, and the absorbing chain's middle."""
    n = scene.beads_per_chain
    beads = [(1, 1), (1, (n + 1) // 2), (1, n)]
    if scene.chains == 2:
        beads.append((2, (n + 1) // 2))
    return beads


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="granlmp", description="LAMMPS-backed DEM of granular chains with Hertzian contacts.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def debug_option(p):
        # also accepted after the subcommand; SUPPRESS keeps a top-level --debug from being reset
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks of errors")

    p = sub.add_parser("scenes", help="list the preset scenes")
    debug_option(p)
    p.set_defaults(func=_cmd_scenes)

    def scene_options(p, out_required: bool, resumable: bool = True):
        p.add_argument("scene", metavar="SCENE", help="preset name (see 'granlmp scenes') or scene .toml file")
        p.add_argument("--out", required=out_required, metavar="DIR",
                       help="output directory" + ("" if out_required else " (default runs/<scene name>)"))
        p.add_argument("--tau-end", type=float, metavar="T", help="simulated duration in tau (default 400)")
        p.add_argument("--dt", type=float, metavar="DT_TAU", help="timestep in tau (default 0.01)")
        p.add_argument("--frame-every", type=float, metavar="TAU",
                       help="interval between frames in tau (default 0.5); the run is rounded up to whole frames")
        p.add_argument("--force", action="store_true", help="replace an existing output directory")
        if resumable:
            p.add_argument("--resume", action="store_true",
                           help="skip the run if DIR already holds it; after an interrupted run, start it again "
                                "(runs cannot continue from where they stopped)")
        debug_option(p)

    p = sub.add_parser("deck", help="render the LAMMPS deck of a scene (no run)")
    scene_options(p, out_required=True, resumable=False)
    p.set_defaults(func=_cmd_deck)

    p = sub.add_parser("run", help="run a scene with LAMMPS and write series.h5")
    scene_options(p, out_required=False)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--tol", type=float, metavar="TOL",
                   help="choose dt so that max |dv| / V0 on heavy beads stays under TOL, in (0, 1) "
                        "(from the scene's shortest Hertz contact time and velocity Verlet's measured "
                        "error constant); not with --dt")
    p.add_argument("--np", type=int, default=1, metavar="N",
                   help="MPI ranks (default 1: the lammps module, in a worker process for big text dumps; "
                        "N > 1: mpiexec -n N lmp)")
    p.add_argument("--binary-dump", action="store_true",
                   help="write the dump in LAMMPS's binary format (dump.granlmp.bin): the same series, faster "
                        "for big scenes; read it as text with LAMMPS's tools/binary2txt")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("reference", help="solve a scene with the reference ODE solver and write series.h5")
    scene_options(p, out_required=False)
    p.add_argument("--method", choices=("rk4", "dop853"), default="dop853",
                   help="rk4: fixed step --dt (the paper's method); dop853: adaptive, order 8 (default)")
    p.add_argument("--rtol", type=float, default=1e-12, help="relative tolerance of dop853 (default 1e-12)")
    p.set_defaults(func=_cmd_reference)

    p = sub.add_parser("compare", help="error metrics of series A against series B (B: the reference)")
    p.add_argument("a", metavar="A.h5")
    p.add_argument("b", metavar="B.h5")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--plot", metavar="FILE", help="write an overlay plot (PNG, PDF or SVG by the file's suffix)")
    p.add_argument("--beads", metavar="C:I,...", help="beads to plot as chain:index, e.g. 1:1,1:13,2:13")
    debug_option(p)
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("plot", help="draw the paper's figures of a series (velocities, space-time maps, energies)")
    p.add_argument("series", metavar="SERIES.h5")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="directory for the figures (created if missing; figures of the same name are replaced)")
    p.add_argument("--format", choices=("png", "pdf", "svg"), default="png", help="figure format (default png)")
    p.add_argument("--si", action="store_true", help="SI axes (us, m/s, mJ) instead of tau, v/V0, E/E0")
    debug_option(p)
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("summary", help="analysis quantities of a series (peak force, equipartition, attenuation)")
    p.add_argument("series", metavar="SERIES.h5")
    p.add_argument("--json", action="store_true", help="print the quantities as JSON")
    p.add_argument("--rtol", type=float, default=0.05,
                   help="tolerance of the equipartition bead: chains' peak vx within this fraction (default 0.05)")
    debug_option(p)
    p.set_defaults(func=_cmd_summary)

    p = sub.add_parser("bench", help="work-precision benchmark: LAMMPS dt, RK4 dt and DOP853 rtol "
                                     "against a tight reference (CSV, JSON, PNG)")
    p.add_argument("scene", metavar="SCENE", help="preset name (see 'granlmp scenes') or scene .toml file")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/<scene name>-bench); "
                                                "writes SCENE.csv, SCENE.json and SCENE.png there")
    p.add_argument("--tau-end", type=float, default=400.0, metavar="T", help="simulated duration in tau (default 400)")
    p.add_argument("--frame-every", type=float, default=0.5, metavar="TAU",
                   help="frame interval in tau of the error comparison (default 0.5)")
    p.add_argument("--repeats", type=int, default=3, metavar="N", help="timed repeats per point (default 3)")
    p.add_argument("--lammps-dt", metavar="DT,...", help="LAMMPS timesteps in tau (default 0.002 to 0.5; '' skips)")
    p.add_argument("--rk4-dt", metavar="DT,...", help="reference RK4 steps in tau (default 0.005 to 0.5; '' skips)")
    p.add_argument("--rtol", metavar="RTOL,...", help="DOP853 tolerances (default 1e-4 to 1e-12; '' skips)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    debug_option(p)
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("stress", help="stability map: dt, impact speed, mass ratio and long runs, "
                                      "on LAMMPS and the reference RK4 (CSV, JSON, PNG)")
    p.add_argument("scene", metavar="SCENE", help="preset name (see 'granlmp scenes') or scene .toml file")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/<scene name>-stress)")
    p.add_argument("--studies", default="dt,v0,mass,long", metavar="LIST",
                   help="which studies, comma-separated, of dt, v0, mass, long (default all)")
    p.add_argument("--engines", default="lammps,rk4", metavar="LIST", help="lammps, rk4 or both (default)")
    p.add_argument("--tau-end", type=float, default=200.0, metavar="T",
                   help="duration in tau of the dt, v0 and mass studies (default 200)")
    p.add_argument("--long-tau-end", type=float, default=1e4, metavar="T",
                   help="duration in tau of the long runs (default 1e4)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    debug_option(p)
    p.set_defaults(func=_cmd_stress)

    p = sub.add_parser("sweep", help="run a sweep file's points in parallel (finished points are kept), "
                                     "or show a sweep directory's status or plot its summary")
    p.add_argument("sweep", nargs="?", metavar="SWEEP.toml", help="the sweep file (see granlmp.sweep)")
    p.add_argument("--out", metavar="DIR", help="the sweep directory (points/<hash>/, summary.csv, summary.h5)")
    p.add_argument("--jobs", type=int, metavar="N", help="worker processes (default: the number of CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask distributed scheduler (e.g. tcp://host:8786) instead of local processes; "
                        "its workers must see DIR at the same path and run one thread each")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--status", metavar="DIR", help="list the points of a sweep directory: done, failed, pending")
    p.add_argument("--plot", metavar="DIR", help="plot a metric of a sweep directory's summary (PNG)")
    p.add_argument("--metric", metavar="METRIC", help="with --plot: a summary column, e.g. peak_force_n")
    p.add_argument("--x", metavar="PARAM", help="with --plot: the parameter along x")
    p.add_argument("--y", metavar="PARAM", help="with --plot: a second parameter: a heat map instead of lines")
    p.add_argument("--where", action="append", metavar="PARAM=VALUE",
                   help="with --plot: keep only points with this parameter value (repeatable)")
    p.add_argument("--figure", metavar="FILE", help="with --plot: the figure's path "
                                                    "(default DIR/plots/METRIC-vs-PARAM.png)")
    debug_option(p)
    p.set_defaults(func=_cmd_sweep)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    # A warning is for the user, like an error: one line, no source location.
    print(f"granlmp: warning: {message}", file=sys.stderr)


def _terminated(signum, frame):
    # SIGTERM (kill, a batch system's time limit) cleans up like Ctrl-C: no half-written output stays.
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    parser = build_parser()
    args = parser.parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminated)
    if not args.debug:
        warnings.showwarning = _one_line_warning
    try:
        return args.func(args)
    except GranlmpError as exc:
        if args.debug:
            raise
        print(f"granlmp: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("granlmp: interrupted; nothing was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

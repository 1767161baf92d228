"""granlmp scenes, deck, run and reference: a scene rendered, run with LAMMPS, or solved with the reference."""

from __future__ import annotations

from pathlib import Path

from ..errors import SettingsError
from .common import RK4_AS_COMMAND, debug_option, scene_and_settings, scene_argument, vocabulary


def scenes(args) -> int:
    from ..model import PRESETS, preset
    from ..model.layouts import ROLE_COUPLING

    if args.toml is not None:   # a starter scene file: granlmp scenes --toml NAME > my-scene.toml
        print(preset(args.toml).to_toml(), end="")
        return 0

    for name, build in PRESETS.items():
        scene = build()
        layout = scene.layout
        chains = layout.chain_numbers()
        n_coupling = sum(1 for b in scene.beads if b.role == ROLE_COUPLING)
        print(f"{name:22s} {len(chains)} chain(s) x {layout.chain_length(chains[0])} beads, {n_coupling} coupling "
              f"beads, walls: {', '.join(scene.walls)}; V0 = {scene.v0_m_s:.4g} m/s (V0_bar = {scene.v0_bar:.3g})")
    return 0


def deck(args) -> int:
    from ..engines.lammps.deck import render_deck
    from ..io import rundir

    p, settings = scene_and_settings(args)
    deck = render_deck(p, settings)
    with rundir.staged_directory(args.out, force=args.force) as tmp:
        deck.write(tmp)
        rundir.write_run_files(tmp, p.scene, settings)
    print(f"deck of {p.scene.name} written to {args.out} ({deck.n_steps} steps of {deck.dt_s:.6g} s); "
          f"run it with: cd {args.out} && lmp -in in.granlmp")
    return 0


def run(args) -> int:
    from .. import engines

    p, settings = scene_and_settings(args)
    how = ""
    if args.tol is not None:
        settings, how = _settings_for_tolerance(p, settings, args)
    out = Path(args.out) if args.out else Path("runs") / p.scene.name
    series = engines.get("lammps").run(p, out, settings, force=args.force, progress=not args.quiet,
                                       resume=args.resume, n_ranks=args.np, binary_dump=args.binary_dump)
    if args.resume and series.attrs.get("resumed"):
        print(f"{out} already holds this run; nothing to do (use --force to run it again)")
        return 0
    print(_summary(series, f"LAMMPS dt = {settings.dt_tau:g} tau{how}, loop {series.attrs['loop_time_s']:.3g} s",
                   out))
    return 0


def _settings_for_tolerance(p, settings, args):
    """The settings with the dt that --tol asks for (granlmp.physics.timestep), and a note saying so."""
    from ..physics.timestep import check_tolerance, predicted_error, settings_for_tolerance

    tol = check_tolerance(args.tol)
    if args.dt is not None:
        raise SettingsError("give --dt or --tol, not both (--tol chooses the timestep)")
    settings = settings_for_tolerance(p, settings, tol)
    return settings, (f" (from --tol {tol:g}: predicted heavy-bead error "
                      f"{predicted_error(p, settings.dt_tau, settings.tau_end):.2g} V0)")


def reference(args) -> int:
    from .. import engines

    p, settings = scene_and_settings(args)
    engine = engines.get(args.method)
    options = {"rtol": args.rtol} if "rtol" in engine.options else {}
    out = Path(args.out) if args.out else Path("runs") / f"{p.scene.name}-{args.method}"
    series = engine.run(p, out, settings, force=args.force, resume=args.resume, **options)
    if args.resume and series.attrs.get("resumed"):
        print(f"{out} already holds this run; nothing to do (use --force to run it again)")
        return 0
    how = {"rk4": f"RK4 dt = {settings.dt_tau:g} tau", "verlet": f"velocity Verlet dt = {settings.dt_tau:g} tau"}.get(
        args.method, f"DOP853 rtol = {args.rtol:g}")
    print(_summary(series, f"{how}, solved in {series.attrs['solve_time_s']:.3g} s", out))
    return 0


def _summary(series, engine_line: str, out: Path) -> str:
    from ..analysis import energy_drift, pulse_arrived
    from ..analysis import refined_peak as peak
    from ..io.rundir import SERIES_FILE

    from ..physics.guards import INTEGRATED_WITH_MOTION

    lines = [f"{series.scene.name}: {series.n_frames} frames to tau = {series.tau[-1]:.6g}, {engine_line}"]
    static = series.prepared.static
    if static is not None:
        f0 = series.scene.precompression.force_n
        lines.append(f"  precompressed by F0 = {f0:g} N: static state balanced to {static.residual_n:.2g} N "
                     f"({static.residual_n / f0:.1g} F0)")
    if series.dissipated_energy is None:
        lines.append(f"  max relative energy drift {energy_drift(series):.2e}")
    else:
        e0 = series.balance_energy[0]
        lines.append(f"  dissipated {series.dissipated_energy[-1] / e0:.1%} of E0 = {e0:.4g} J")
        if series.attrs.get("dissipated_energy_method") == INTEGRATED_WITH_MOTION:
            lines.append(f"  max relative drift of kinetic + contact + dissipated energy {energy_drift(series):.2e}")
        else:
            lines.append(f"  kinetic + contact + dissipated energy within {energy_drift(series):.2e} of E0 (the "
                         f"dissipated energy summed over the frames afterwards: denser frames tighten it)")
    if pulse_arrived(series):
        f, t = peak(series.tau, series.transmitted_force)
        lines.append(f"  peak transmitted force {f:.4g} N at tau = {t:.4g}")
    elif "right" in series.scene.walls:
        lines.append(f"  the pulse has not reached the right wall by tau = {series.tau[-1]:.4g}")
    lines.append(f"  wrote {out / SERIES_FILE}")
    return "\n".join(lines)


def add_parsers(sub) -> None:
    from .. import engines
    from ..engines import DOP853_RTOL

    p = sub.add_parser("scenes", help="list the preset scenes, or print one as a scene file to start from")
    p.add_argument("--toml", metavar="NAME", help="print preset NAME as a scene file (granlmp scenes --toml "
                                                  "paper-heterogeneous > my-scene.toml), to edit and run")
    debug_option(p)
    p.set_defaults(func=scenes)

    p = sub.add_parser("deck", help="render the LAMMPS deck of a scene (no run)")
    _scene_options(p, out_required=True, resumable=False)
    p.set_defaults(func=deck, **vocabulary(p))

    p = sub.add_parser("run", help="run a scene with LAMMPS and write series.h5")
    _scene_options(p, out_required=False)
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
    p.set_defaults(func=run, **vocabulary(p, RK4_AS_COMMAND))

    p = sub.add_parser("reference", help="solve a scene with the reference ODE solver and write series.h5")
    _scene_options(p, out_required=False)
    p.add_argument("--method", choices=engines.REFERENCE_METHODS, default=engines.DEFAULT_REFERENCE,
                   help="rk4: fixed step --dt (the paper's method); dop853: adaptive, order 8 "
                        f"(default {engines.DEFAULT_REFERENCE})")
    p.add_argument("--rtol", type=float, default=DOP853_RTOL,
                   help=f"relative tolerance of dop853 (default {DOP853_RTOL:g})")
    p.set_defaults(func=reference, **vocabulary(p))


def _scene_options(p, out_required: bool, resumable: bool = True):
    scene_argument(p)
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


"""The ``granlmp`` command line: a parser, and a module per group of commands.

    granlmp scenes                          list the presets
    granlmp deck SCENE --out DIR            render a LAMMPS deck only
    granlmp run SCENE [--out DIR] ...       run LAMMPS, write DIR/series.h5
    granlmp reference SCENE [--out DIR] ... solve the same equations with the reference ODE solver
    granlmp compare A.h5 B.h5 [--json]      error metrics of A against B (and an overlay plot)
    granlmp plot SERIES.h5 --out DIR        the paper's figures of a series
    granlmp summary SERIES.h5 [--json]      peak force, equipartition bead, energy attenuation, ...
    granlmp waves SERIES.h5 [--plot F]      the leading pulse: arrival, peak, speed, width, decay, interfaces
    granlmp spectrum SERIES.h5 [--of S]     the spectrum of a force or a velocity of the series
    granlmp modes SCENE [--dispersion]      a precompressed scene's linear modes, a periodic chain's band gaps
    granlmp animate RUN [--out wave.gif]    a film of the run, beads coloured by speed
    granlmp stress SCENE [--out DIR]        where integration stays right and where it breaks
    granlmp sweep SWEEP.toml --out DIR      run a sweep's points in parallel; --status DIR, --plot DIR
    granlmp optimize STUDY.toml --out DIR   minimize a summary metric over a parameter space (optuna)
    granlmp bench SCENE [--out DIR]         work-precision benchmark of LAMMPS, RK4 and DOP853

    run.py      scenes, deck, run, reference
    series.py   compare, plot, summary, waves, export, animate
    studies.py  bench, stress, sweep, optimize
    spectra.py  modes, spectrum
    common.py   the one-line parser, SCENE arguments, library terms as flags

SCENE is a preset name or a TOML scene file. Any user error prints one line
on stderr and exits with status 2; ``--debug`` shows tracebacks.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from dataclasses import replace

from ..errors import GranlmpError
from .common import Parser, Vocabulary, flags, warning_text


def build_parser() -> argparse.ArgumentParser:
    from . import run, series, spectra, studies

    from .. import __version__

    parser = Parser(prog="granlmp", description="LAMMPS-backed DEM of granular chains with Hertzian contacts.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    parser.add_argument("--version", action="version", version=f"granlmp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    run.add_parsers(sub)
    series.add_parsers(sub)
    studies.add_parsers(sub)
    spectra.add_parsers(sub)
    parser.commands = sub.choices   # name -> its parser: an unknown flag is the command's to refuse
    return parser


def parse(parser, argv):
    """The arguments; an unknown flag refused by the command it was given to, pointing to its own --help."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        parser.commands[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    # A warning is for the user, like an error: one line, no source location, in the flags' terms.
    print(f"granlmp: warning: {warning_text(message)}", file=sys.stderr)


def _terminated(signum, frame):
    # SIGTERM (kill, a batch system's time limit) cleans up like Ctrl-C: no half-written output stays.
    raise KeyboardInterrupt


def process_main() -> None:
    """The ``granlmp`` command as a process: :func:`main`, then its exit code.

    Before exiting, every object left is frozen out of the garbage collector: its last pass at exit would
    walk them all (after a reference solve numba's typing tables are many) to free memory the operating
    system takes back anyway. The exit still runs the atexit handlers and closes the files. (:func:`main`
    itself returns, for callers in a process that goes on.)
    """
    import gc

    if len(sys.argv) > 1 and sys.argv[1] == "run" and "--no-check" not in sys.argv and "--help" not in sys.argv:
        # the reference side's process starts first and warms up (numba, the kernels) while this one imports
        # and reads the scene: most runs are checked (granlmp/studies/accuracy/side_process.py)
        from ..studies.accuracy import side_process
        side_process.warm()
    code = main()
    gc.freeze()
    sys.exit(code)


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    parser = build_parser()
    args = parse(parser, argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminated)
    if not args.debug:
        warnings.showwarning = _one_line_warning
    try:
        vocab = getattr(args, "vocabulary", Vocabulary())
        typed = tuple(v for v in vars(args).values() if isinstance(v, str))
        with flags(replace(vocab, verbatim=typed)):
            return args.func(args)
    except GranlmpError as exc:
        if args.debug:
            raise
        print(f"granlmp: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("granlmp: interrupted; nothing was written", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of the output went away (granlmp scenes | head): no traceback, and none at exit either
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141

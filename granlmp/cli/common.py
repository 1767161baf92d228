"""What the commands share: the one-line parser, the SCENE argument, and library terms turned into flags.

The library names settings and options as the Python API does (``run setting dt_tau``, ``n_ranks``,
``tol``); a command that took them from flags says them back as its flags (``--dt``, ``--np``,
``--tol``): :func:`in_flags`, applied by :func:`flags` to the errors and warnings of the calls it wraps.
"""

from __future__ import annotations

import argparse
import contextlib
import re
import warnings
from dataclasses import replace

from ..errors import GranlmpError, SettingsError

#: Library names -> the flags of the commands that run a scene (run, reference, deck).
SCENE_FLAGS = {"dt_tau": "--dt", "tau_end": "--tau-end", "frame_every_tau": "--frame-every", "tol": "--tol",
               "n_ranks": "--np", "rtol": "--rtol"}
#: Phrases of the library and what the command line says instead: the reference solver's fixed-step engine
#: and the command that runs it, and the keyword arguments that are flags here.
_PHRASES = {"the reference engine rk4": "`granlmp reference --method rk4`", "force=True": "--force",
            "resume=True": "--resume"}
#: The flags in force for warnings (set by :func:`flags` while it wraps a call).
_active: list[dict] = []


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not usage + message
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def in_flags(message: str, names: dict[str, str] = SCENE_FLAGS) -> str:
    """A library message in the flags' terms: 'run setting dt_tau must ...' -> '--dt must ...',
    'try dt_tau = 0.02' -> 'try --dt 0.02', 'tol 1e-3' -> '--tol 1e-3'."""
    if names:
        words = "|".join(map(re.escape, names))
        message = re.sub(rf"\brun setting ({words})\b", lambda m: names[m.group(1)], message)
        message = re.sub(rf"(?<![-\w.])({words})\b( = )?",
                         lambda m: names[m.group(1)] + (" " if m.group(2) else ""), message)
    for phrase, flag in _PHRASES.items():
        message = message.replace(phrase, flag)
    return message


@contextlib.contextmanager
def flags(names: dict[str, str] = SCENE_FLAGS):
    """Within the block, library errors and warnings name ``names``' flags instead of the library's fields."""
    _active.append(names)
    try:
        yield
    except GranlmpError as exc:
        # a scene file's own keys (its [run] dt_tau) keep their names: the file says them so
        if exc.args and isinstance(exc.args[0], str) and not getattr(exc, "from_file", False):
            exc.args = (in_flags(exc.args[0], names),) + exc.args[1:]
        raise
    finally:
        _active.pop()


def warning_text(message) -> str:
    """A warning's text, in the flags of the call being made (if any)."""
    return in_flags(str(message), _active[-1]) if _active else str(message)


def debug_option(p):
    # also accepted after the subcommand; SUPPRESS keeps a top-level --debug from being reset
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks of errors")


def scene_argument(p):
    p.add_argument("scene", metavar="SCENE", help="preset name (see 'granlmp scenes') or scene .toml file")


def load_scene(spec: str):
    """The prepared scene and the file's [run] settings of a SCENE argument (a preset or a .toml file).

    Warnings about the scene (units of a suspicious magnitude) are shown only if the scene is valid: an
    invalid one gets its one-line error alone. A scene file's geometry errors name the file.
    """
    from ..model import load
    from ..physics.prepared import prepare

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            scene, file_settings = load(spec)
        except GranlmpError as exc:
            exc.from_file = True
            raise
        try:
            p = prepare(scene)
        except GranlmpError as exc:
            if spec.endswith(".toml"):
                raise type(exc)(f"{spec}: {exc}") from None
            raise
    for w in caught:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return p, file_settings


def scene_and_settings(args):
    """The prepared scene of ``args.scene`` and its run settings: the file's [run], then the flags."""
    from ..model import RunSettings

    p, file_settings = load_scene(args.scene)
    settings = file_settings or RunSettings()
    overrides = {name: value for name, value in
                 (("dt_tau", args.dt), ("tau_end", args.tau_end), ("frame_every_tau", args.frame_every))
                 if value is not None}
    try:
        settings = replace(settings, **overrides)
    except SettingsError as exc:
        # name the flags the user typed, not the fields behind them
        raise SettingsError(in_flags(str(exc), {k: SCENE_FLAGS[k] for k in overrides})) from None
    return p, settings


def number_list(text, flag):
    """'0.01,0.02' -> (0.01, 0.02); '' -> () (skip that engine); None -> None (the default sweep)."""
    if text is None:
        return None
    try:
        return tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise SettingsError(f"{flag} must be a comma-separated list of numbers, got {text!r}") from None


def check_fraction(value: float, flag: str) -> float:
    """A value in (0, 1), or a one-line error naming the flag."""
    if not (value > 0 and value < 1):
        raise SettingsError(f"{flag} must lie in (0, 1), got {value!r}")
    return value

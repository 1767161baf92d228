"""What the commands share: the one-line parser, the SCENE argument, and library terms turned into flags.

The library names settings and options as the Python API does (``run setting dt_tau``, ``n_ranks``,
``tol``); a command that took them from flags says them back as its flags (``--dt``, ``--np``,
``--tol``): :func:`in_flags`, applied by :func:`flags` to the errors and warnings of the calls it wraps.
Each command says only the flags it has (:func:`vocabulary`), and what the user typed (paths, names) is
never rewritten.
"""

from __future__ import annotations

import argparse
import contextlib
import re
import warnings
from dataclasses import dataclass, field, replace

from ..errors import GranlmpError, SettingsError

#: Library names -> the flags that set them, over every command; a command uses those it has.
FLAG_NAMES = {"dt_tau": "--dt", "tau_end": "--tau-end", "frame_every_tau": "--frame-every", "tol": "--tol",
              "n_ranks": "--np", "rtol": "--rtol", "repeats": "--repeats", "jobs": "--jobs",
              "lammps_dt_tau": "--lammps-dt", "rk4_dt_tau": "--rk4-dt", "dop853_rtol": "--rtol",
              "long_tau_end": "--long-tau-end", "studies": "--studies", "engines": "--engines"}
#: Keyword arguments of the library that are flags of the commands that have them.
FLAG_PHRASES = {"force=True": "--force", "resume=True": "--resume", "force_check=True": "--check",
                "check=False": "--no-check"}
#: The library's name of the reference solver's fixed-step engine (physics/timestep.py's advice), as each
#: kind of command reaches it.
RK4_AS_COMMAND = {"the reference engine rk4": "`granlmp reference --method rk4`"}
RK4_IN_SWEEP_FILE = {"the reference engine rk4": 'engine = "rk4"'}
#: A library name is a flag where it is used as one: before ' = ', ' must', ' (', ')', a number, or after
#: 'run setting'; names with an underscore anywhere (they are not English words).
_AS_SETTING = r"(?= = | must\b| \(|\)| [-+]?\.?\d)"
#: The vocabulary in force for warnings (set by :func:`flags` while it wraps a call).
_active: list["Vocabulary"] = []


@dataclass(frozen=True)
class Vocabulary:
    """How one command says the library's terms: ``names`` (field -> flag), ``phrases`` (text -> its text),
    and ``verbatim``, the strings the user typed, which are never rewritten."""

    names: dict = field(default_factory=dict)
    phrases: dict = field(default_factory=dict)
    verbatim: tuple = ()


def vocabulary(parser: argparse.ArgumentParser, phrases: dict | None = None) -> dict:
    """set_defaults() keywords that give the command ``parser`` its vocabulary: the library names of the flags
    it has, the keyword phrases of its flags, and ``phrases`` of its own."""
    options = {s for action in parser._actions for s in action.option_strings}
    return {"vocabulary": Vocabulary(
        names={name: flag for name, flag in FLAG_NAMES.items() if flag in options},
        phrases={**{k: f for k, f in FLAG_PHRASES.items() if f in options}, **(phrases or {})})}


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, not usage + message
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def in_flags(message: str, vocab: Vocabulary) -> str:
    """A library message in the command's terms: 'run setting dt_tau must ...' -> '--dt must ...',
    'try dt_tau = 0.02' -> 'try --dt 0.02', 'tol 1e-3' -> '--tol 1e-3'; the user's own strings unchanged."""
    names = vocab.names
    words = "|".join(map(re.escape, sorted(names, key=len, reverse=True)))
    # shield what the user typed that holds a name or phrase (an output path .../tol), to put it back at the end
    terms = [*names, *vocab.phrases]
    kept = sorted((s for s in vocab.verbatim if s in message and any(w in s for w in terms)), key=len, reverse=True)
    for n, s in enumerate(kept):
        message = message.replace(s, f"\x00{n}\x00")
    if names:
        edge, end = r"(?<![-\w./\\])", r"(?![-\w./\\])"
        message = re.sub(rf"\brun setting ({words}){end}", lambda m: names[m.group(1)], message)

        def flag(m):
            name, equals = m.group(1), m.group(2)
            if "_" not in name and not re.match(_AS_SETTING, message[m.end(1):]):
                return m.group(0)
            return names[name] + (" " if equals else "")
        message = re.sub(rf"{edge}({words}){end}( = )?", flag, message)
    for phrase, text in vocab.phrases.items():
        message = message.replace(phrase, text)
    for n, s in enumerate(kept):
        message = message.replace(f"\x00{n}\x00", s)
    return message


@contextlib.contextmanager
def flags(vocab: Vocabulary):
    """Within the block, library errors and warnings are said in ``vocab``'s flags instead of the library's
    fields."""
    _active.append(vocab)
    try:
        yield
    except GranlmpError as exc:
        # a scene file's own keys (its [run] dt_tau) keep their names: the file says them so
        if exc.args and isinstance(exc.args[0], str) and not getattr(exc, "from_file", False):
            exc.args = (in_flags(exc.args[0], vocab),) + exc.args[1:]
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
    return p, replace(settings, **overrides)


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

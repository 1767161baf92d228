"""Running a deck through the `lammps` Python module.

The PyPI wheel's ``liblammps.so`` needs ``libmpi.so.12`` from the ``mpich``
wheel, which is not on the loader's path: :func:`load_lammps` loads it with
RTLD_GLOBAL before importing ``lammps`` (the ``lmp`` entry point sets
LD_LIBRARY_PATH itself instead).

:class:`LammpsSession` is a context manager around one LAMMPS instance
running inside a deck directory, writing its log there; every LAMMPS ERROR
becomes one :class:`~granlmp.errors.LammpsError` carrying the message, the
deck directory and the log tail. :func:`run_deck` runs a deck's steps in
chunks, so that a progress bar can follow long runs; the chunks continue one
integration (``run N pre no``), so the trajectory is the one ``lmp -in
in.granlmp`` computes. :class:`LammpsWorker` runs :func:`run_deck` in a
child process that never imports numpy (granlmp/lammps_worker.py): numpy's
libquadmath makes the ``%.17g`` of text dumps about 30 % slower in any
process that has loaded it.

This module runs decks; it neither writes nor reads them.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from .layout import INPUT_FILE, LOG_FILE
from .errors import GranlmpError, LammpsError, LammpsUnavailableError

#: The deck's step-count variable; the runner sets it to 0 and runs the steps itself.
STEPS_VARIABLE = "nsteps"


@functools.lru_cache(maxsize=1)
def load_lammps():
    """Import and return the ``lammps`` module, loading the mpich wheel's MPI library first.

    Raises
    ------
    LammpsUnavailableError
        If the module or the MPI library it links against cannot be loaded.
    """
    mpi_library = _mpich_library()
    if mpi_library is not None:
        try:
            ctypes.CDLL(str(mpi_library), mode=ctypes.RTLD_GLOBAL)
        except OSError as exc:
            raise LammpsUnavailableError(f"cannot load the MPI library {mpi_library}: {exc}; "
                                         "reinstall it with: pip install --force-reinstall mpich") from None
    try:
        import lammps
        probe = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
        probe.close()
    except (ImportError, OSError) as exc:
        raise LammpsUnavailableError(f"LAMMPS is not importable ({exc}); install it with: pip install 'lammps[mpi]'") from None
    return lammps


def _mpich_library() -> Path | None:
    """Path of libmpi.so.12 inside the installed mpich wheel, or None."""
    from importlib import metadata
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        return None
    for f in files:
        if str(f).endswith("libmpi.so.12"):
            return Path(f.locate()).resolve()
    return None


def lammps_version() -> str:
    """The LAMMPS version (e.g. '20250722') of the importable module."""
    return str(load_lammps().__version__)


def log_tail(path: Path, n_lines: int = 25) -> str:
    """The last ``n_lines`` lines of a log file ('' if it does not exist)."""
    try:
        lines = Path(path).read_text(encoding="utf-8", errors="replace").splitlines()
    except FileNotFoundError:
        return ""
    return "\n".join(lines[-n_lines:])


class LammpsSession:
    """One LAMMPS instance working in ``run_dir``, its log in ``run_dir/log.lammps``.

    Use as a context manager; it closes the instance and returns to the
    previous working directory on exit. Relative paths in the deck (data,
    dump) resolve inside ``run_dir``.

    Parameters
    ----------
    run_dir : path
    variables : mapping of str to str, optional
        Index-style variables passed as ``-var NAME VALUE``.
    """

    def __init__(self, run_dir: str | Path, variables: dict[str, str] | None = None):
        self.run_dir = Path(run_dir).resolve()
        self.variables = dict(variables or {})
        self._lmp = None
        self._cwd = None

    def __enter__(self) -> "LammpsSession":
        lammps = load_lammps()
        args = ["-screen", "none", "-log", LOG_FILE, "-nocite"]
        for name, value in self.variables.items():
            args += ["-var", name, str(value)]
        self._cwd = contextlib.chdir(self.run_dir)
        self._cwd.__enter__()
        try:
            self._lmp = lammps.lammps(cmdargs=args)
        except Exception:
            self._cwd.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        if self._lmp is not None:
            self._lmp.close()
            self._lmp = None
        if self._cwd is not None:
            self._cwd.__exit__(None, None, None)
            self._cwd = None

    @property
    def lmp(self):
        """The underlying ``lammps.lammps`` instance."""
        return self._lmp

    def _guard(self, action, *args):
        try:
            return action(*args)
        except Exception as exc:  # the lammps module raises plain Exception for a LAMMPS ERROR
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            message = str(exc)
            self.close()  # flushes the log
            raise LammpsError(message, self.run_dir, log_tail(self.run_dir / LOG_FILE)) from None

    def command(self, line: str) -> None:
        """Run one LAMMPS command."""
        self._guard(self._lmp.command, line)

    def file(self, name: str) -> None:
        """Run an input file (path relative to ``run_dir``)."""
        self._guard(self._lmp.file, name)


class GuardHalt(GranlmpError):
    """The deck's energy guard (``fix guard ... halt``) stopped the run.

    Attributes: ``step`` reached, ``time_s`` of that step, ``ke_ratio`` (kinetic energy / E0 there).
    """

    def __init__(self, step: int, time_s: float, ke_ratio: float):
        self.step, self.time_s, self.ke_ratio = step, time_s, ke_ratio
        super().__init__(f"the energy guard stopped the run at step {step}: kinetic energy {ke_ratio:.3g} E0")


@contextlib.contextmanager
def _stepping(n_steps: int, progress: bool, follower=None, desc: str = "LAMMPS"):
    """The progress bar of a run's steps (shown for runs over 2 s), with ``follower`` parsing the dump
    meanwhile: started on entry, stopped on exit, however the steps end."""
    from tqdm import tqdm

    with contextlib.ExitStack() as following, \
            tqdm(total=n_steps, unit="step", unit_scale=True, delay=2.0, disable=not progress,
                 desc=desc, leave=False) as bar:
        if follower is not None:
            following.callback(follower.stop)
            follower.start()
        yield bar


def run_deck(deck_dir: str | Path, n_steps: int, progress: bool = True, follower=None, on_chunk=None) -> float:
    """Run the deck in ``deck_dir`` for ``n_steps`` steps; return the wall time (s) of the steps.

    The deck's own ``run ${nsteps}`` is made a ``run 0`` (setup and the frame
    at t = 0); the steps follow in chunks continuing the same integration.
    A progress bar appears on stderr for runs that last more than 2 s.
    A ``follower`` (:class:`granlmp.dump.DumpFollower`) parses the dump in a
    thread during the steps, and is stopped when they end or fail (the
    instance is closed, and the dump with it, only after that).
    ``on_chunk(steps_done)`` is called after every chunk.

    In a process that has imported numpy, the dump's ``%.17g`` formatting is
    about 30 % slower (granlmp/lammps_worker.py says why); :class:`LammpsWorker`
    runs this function in a child process free of numpy.

    Raises
    ------
    GuardHalt
        If the deck's energy guard stopped a chunk early (``error soft`` ends the
        chunk and lets the script go on; a chunk that ends short is the sign).
    """
    chunk = max(1000, n_steps // 100)
    with LammpsSession(deck_dir, variables={STEPS_VARIABLE: "0"}) as session:
        session.file(INPUT_FILE)
        start = time.perf_counter()
        with _stepping(n_steps, progress, follower) as bar:
            done = 0
            while done < n_steps:
                steps = min(chunk, n_steps - done)
                last = done + steps == n_steps
                session.command(f"run {steps} pre no post {'yes' if last else 'no'}")
                done += steps
                reached = int(session.lmp.get_thermo("step"))
                if reached < done:
                    raise GuardHalt(reached, float(session.lmp.get_thermo("time")),
                                    float(session.lmp.extract_variable("ke_ratio")))
                bar.update(steps)
                if on_chunk is not None:
                    on_chunk(done)
        return time.perf_counter() - start


class LammpsWorker:
    """A child process that runs one deck through the lammps module, free of numpy.

    In a process that has imported numpy, glibc's printf is slow (granlmp/lammps_worker.py says why),
    and with it LAMMPS's ``%.17g`` text dumps; the child formats them as fast as bare ``lmp``, and this
    process can parse the dump on another core meanwhile. Start the worker early: it loads LAMMPS
    while this process renders the deck. Then :meth:`loaded` (the LAMMPS version), then :meth:`run`
    once. :meth:`close` (also on leaving a ``with`` block) ends it if it is still running; it also
    dies with this process.
    """

    def __init__(self):
        import json
        import os

        self._json = json
        # The child gets this process's sys.path: the same granlmp and the same lammps module.
        code = ("import json, sys; sys.path[:] = json.loads(sys.argv[1]); "
                "from granlmp.lammps_worker import main; sys.exit(main(sys.argv[2:]))")
        try:
            self._proc = subprocess.Popen([sys.executable, "-c", code, json.dumps(sys.path), str(os.getpid())],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, encoding="utf-8",
                                          start_new_session=True)
        except OSError as exc:
            raise LammpsUnavailableError(f"cannot start the LAMMPS worker process ({sys.executable}): {exc}") from None
        self._loaded: dict | None = None
        self._ran = False
        #: The worker's last message of a finished run: 'loop_s', and 'numpy' / 'printf_hooks' as they were
        #: at the end of the run.
        self.report: dict | None = None

    def __enter__(self) -> "LammpsWorker":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """End the process (at once if it is still running) and wait for it."""
        if self._proc.poll() is None:
            self._proc.kill()
        self._proc.wait()
        for pipe in (self._proc.stdin, self._proc.stdout):
            with contextlib.suppress(OSError):
                pipe.close()

    def _message(self) -> dict | None:
        """The worker's next message, or None if it has exited (or died in the middle of a line)."""
        line = self._proc.stdout.readline()
        try:
            return self._json.loads(line) if line else None
        except ValueError:  # not one of its messages: it is dying or broken; make sure it is gone
            self._proc.kill()
            return None

    def _exit_status(self) -> str:
        code = self._proc.wait()
        if code < 0:
            import signal
            with contextlib.suppress(ValueError):
                return f"killed by {signal.Signals(-code).name}"
        return f"exit status {code}"

    def loaded(self) -> dict:
        """What the worker reported after loading LAMMPS: 'version', and whether it imported 'numpy' or
        has 'printf_hooks' (both False unless something broke its isolation).

        Raises
        ------
        LammpsUnavailableError
            If the lammps module or its MPI library cannot be loaded there.
        """
        if self._loaded is None:
            message = self._message()
            if message is None:
                raise LammpsUnavailableError(f"the LAMMPS worker process ended before loading LAMMPS "
                                             f"({self._exit_status()}; its own message, if any, is above)")
            if message["event"] == "unavailable":
                raise LammpsUnavailableError(message["message"])
            self._loaded = message
        return self._loaded

    def run(self, deck_dir: str | Path, n_steps: int, progress: bool = True, follower=None) -> float:
        """:func:`run_deck` in the worker: the same arguments, result and errors.

        Raises
        ------
        LammpsError
            LAMMPS stopped with an ERROR, or the worker process died (a crash of LAMMPS itself).
        GuardHalt
            The deck's energy guard stopped the run.
        """
        if self._ran:
            raise RuntimeError("a LammpsWorker runs one deck")
        self._ran = True
        self.loaded()
        deck_dir = Path(deck_dir).resolve()
        with contextlib.suppress(BrokenPipeError):  # a worker that has died is reported below
            self._proc.stdin.write(self._json.dumps({"deck_dir": str(deck_dir), "n_steps": int(n_steps)}) + "\n")
            self._proc.stdin.flush()
        with _stepping(n_steps, progress, follower) as bar:
            while True:
                message = self._message()
                if message is None:
                    raise LammpsError(f"the LAMMPS process ended without finishing the run ({self._exit_status()})",
                                      deck_dir, log_tail(deck_dir / LOG_FILE))
                event = message["event"]
                if event == "step":
                    bar.update(message["done"] - bar.n)
                elif event == "finished":
                    self.report = message
                    try:
                        self._proc.wait(timeout=60)
                    except subprocess.TimeoutExpired:  # the run is complete and its dump closed
                        self._proc.kill()
                    return float(message["loop_s"])
                elif event == "halt":
                    raise GuardHalt(message["step"], message["time_s"], message["ke_ratio"])
                elif event == "lammps_error":
                    raise LammpsError(message["message"], Path(message["deck_dir"]), message["log_tail"])
                else:  # "crash": a bug in the worker, not a LAMMPS error; its traceback comes along
                    raise RuntimeError(f"the LAMMPS worker process failed:\n{message.get('traceback', message)}")


def mpi_launcher() -> tuple[str, str]:
    """Paths of ``mpiexec`` (mpich wheel) and the ``lmp`` entry point (lammps wheel).

    Both are installed beside the running Python; PATH is the fallback.
    """
    here = Path(sys.executable).parent
    found = []
    for name in ("mpiexec", "lmp"):
        path = here / name if (here / name).is_file() else shutil.which(name)
        if path is None:
            raise LammpsUnavailableError(f"{name} is not installed beside {sys.executable} nor on PATH; "
                                         "install it with: pip install 'lammps[mpi]' mpich")
        found.append(str(path))
    return found[0], found[1]


_HALT = re.compile(r"Fix halt condition for fix-id guard met on step (\d+) with value (\S+)")
_LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps")


def run_deck_mpi(deck_dir: str | Path, n_steps: int, n_ranks: int, dt_s: float, progress: bool = True) -> float:
    """Run the deck with ``mpiexec -n n_ranks lmp -in in.granlmp``; return LAMMPS's loop time (s).

    The deck runs unchanged (its own ``run ${nsteps}``). The progress bar
    follows the thermo lines of the log. ``dt_s`` converts the step the
    energy guard stopped at into a time.

    Raises
    ------
    LammpsError
        If LAMMPS exits with an error (message from the log's ERROR line).
    GuardHalt
        If the deck's energy guard stopped the run.
    """
    mpiexec, lmp = mpi_launcher()
    deck_dir = Path(deck_dir).resolve()
    log = deck_dir / LOG_FILE
    cmd = [mpiexec, "-n", str(n_ranks), lmp, "-in", INPUT_FILE, "-var", STEPS_VARIABLE, str(n_steps),
           "-log", LOG_FILE, "-screen", "none", "-nocite"]
    proc = subprocess.Popen(cmd, cwd=deck_dir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with _stepping(n_steps, progress, desc=f"LAMMPS x{n_ranks}") as bar:
            while proc.poll() is None:
                time.sleep(0.25)
                if progress:
                    step = _last_thermo_step(log)
                    if step is not None and step > bar.n:
                        bar.update(min(step, n_steps) - bar.n)
        output = proc.stdout.read()
    except BaseException:
        proc.terminate()
        proc.wait(timeout=30)
        raise
    text = log.read_text(encoding="utf-8", errors="replace") if log.is_file() else ""
    if proc.returncode != 0 or "ERROR" in text:
        errors = [line for line in (text + "\n" + output).splitlines() if "ERROR" in line]
        message = errors[0] if errors else f"mpiexec exited with status {proc.returncode}: {output.strip()[-300:]}"
        raise LammpsError(message, deck_dir, log_tail(log))
    halt = _HALT.search(text)
    if halt:
        step = int(halt.group(1))
        raise GuardHalt(step, step * dt_s, float(halt.group(2)))
    loops = _LOOP.findall(text)
    return float(loops[-1][0]) if loops else float("nan")


def _last_thermo_step(log: Path) -> int | None:
    """The step of the last thermo line of a log being written ('Step Time c_ke' columns)."""
    try:
        with open(log, "rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - 4096))
            lines = f.read().decode("utf-8", "replace").splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        words = line.split()
        if len(words) == 3 and words[0].isdigit():
            return int(words[0])
    return None

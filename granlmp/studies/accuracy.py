"""Accurate by default: the timestep a tolerance needs, measured on the scene, and every run checked.

A run's error is measured on its own scene rather than modelled from others. The reference solver's
velocity Verlet integrates the same equations with LAMMPS's integrator and reproduces LAMMPS's trajectory
to rounding (about 1e-9 V0 to tau 100, tests/test_engines_agree.py), so its error against an accurate
solution at a trial dt *is* LAMMPS's error at that dt, at about a sixth of a LAMMPS loop's cost
(validation/bench_kernels.md: 5.5 against 34 ns per contact and step).

    reference_solution   RK4 on the run's frames, at a dt whose own error on the chain beads (Richardson:
                         RK4's error goes as dt^p, so that of v(dt) is about |v(dt) - v(2 dt)| / (2^p - 1))
                         is at most REFERENCE_SHARE of the tolerance; dt is halved until it is. p is RK4's
                         order on Hertz contacts, 2.5, not 4 (RK4_ORDER)
    choose_dt            velocity Verlet at trial dts against that solution, dt <- dt sqrt(aim / error),
                         until the chain beads' error lies in [tol / ACCEPT_BAND, tol]; where the error
                         goes as dt^2 that dt is within sqrt(ACCEPT_BAND) = 1.22x of the largest that meets tol
    check_run            the finished run against the same solution: max |dv| / V0 on the chain beads and
                         on the coupling beads, the peak transmitted force's relative error, the arrival shift

The tolerance bounds the chain beads, heavy and light (and a striker's): the beads whose series a user
reads. Coupling beads rattle chaotically between four neighbours; their error is reported, not bounded.

What it costs is estimated before anything runs (:func:`estimate`), from the per-contact costs of
validation/bench_kernels.md; a check estimated at more than CHECK_MAX_SHARE of the run (and over
CHECK_FREE_S) is skipped unless asked for (big scenes on many MPI ranks, whose serial reference would
dominate), and the timestep then comes from the heavy-bead error model of granlmp.physics.timestep.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

from ..errors import GranlmpError, InstabilityError, SettingsError

#: RK4's order on these equations: 2.5, not 4, because the Hertz force is not smooth where a contact opens
#: (validation/reference.md: fitted 2.59 on the paper scene). Richardson's estimates use it.
RK4_ORDER = 2.5
#: The tolerance a run meets when none is given: max |dv| / V0 on the chain beads, over the whole run.
DEFAULT_TOL = 1e-3
#: The reference solution's own error may be at most this share of the tolerance (so that a run measured
#: at tol against it is within tol (1 +- 0.1) of the exact solution).
REFERENCE_SHARE = 0.1
#: An RK4 run that is the result (``granlmp reference --method rk4`` without dt) meets this share of the
#: tolerance by its Richardson estimate. At tens of steps a contact the estimate is not yet asymptotic, and
#: damped contacts lower RK4's order further: validation/default_dt.md lists each scene's true error over
#: the estimate, up to 2.7 for these runs and 4.1 for the check's finer reference on the damped scene; 0.2
#: leaves room for 5.
RK4_RESULT_SHARE = 0.2
#: choose_dt aims the error at tol / AIM and accepts a dt whose error lies in [tol / ACCEPT_BAND, tol].
AIM = 1.2
ACCEPT_BAND = 1.5
#: Trial dts before choose_dt takes the largest that met tol (or gives up if none did).
MAX_PROBES = 8
#: The order in dt of each fixed-step method's error, from which choose_dt predicts its next trial.
ORDER = {"verlet": 2.0, "rk4": RK4_ORDER}
#: choose_dt's first RK4 trial is this many times the heavy-bead model's Verlet dt: at one error RK4 takes
#: a dt 11-18 times Verlet's on paper-scene variants to tau 400 (validation/bench_fastest.md), and the trials
#: grow by up to 4x.
RK4_FIRST_TRIAL = 4.0
#: The reference RK4's first dt: the shortest contact time over this many steps (the paper's scenes,
#: whose shortest contact, coupling-heavy, lasts 7.27 tau, then start at 0.0192 tau, where their reference
#: is 1.2e-6 to 1.7e-6 V0 from the truth on the chain beads: validation/default_dt.md).
RK4_STEPS_PER_CONTACT = 360
#: Costs per contact and step, seconds (validation/bench_kernels.md, the paper scene's medians):
#: RK4 (four right-hand sides), velocity Verlet, and LAMMPS's loop.
COST_S = {"rk4": 4 * 5.0e-9, "verlet": 5.5e-9, "lammps": 34.1e-9}
#: A check estimated at more than this share of the run's LAMMPS loop, and at more than CHECK_FREE_S,
#: is skipped unless asked for.
CHECK_MAX_SHARE = 2.0
CHECK_FREE_S = 10.0
#: plan_run says that it solves the reference when that is estimated to take longer than this.
LOG_ABOVE_S = 2.0
#: ``granlmp deck`` without dt measures it only if that is estimated to take at most this long.
DECK_BUDGET_S = 10.0


@dataclass(frozen=True)
class Reference:
    """An accurate solution of a scene on a run's frames, and how accurate it is."""

    series: object               # the RK4 series
    series_settings: object      # its RunSettings
    error_estimate: float        # Richardson estimate of its max |dv| / V0 on the chain beads

    @property
    def dt_tau(self) -> float:
        return self.series_settings.dt_tau


@dataclass(frozen=True)
class Choice:
    """The timestep a tolerance chose, and the trials that chose it."""

    dt_tau: float
    tol: float
    error: float                                   # the chosen dt's measured chain-bead error, V0
    probes: tuple = field(default=())              # (dt_tau, error) of each trial, in order


@dataclass(frozen=True)
class Check:
    """A run against the reference solution: what ``series.h5`` records and the run prints."""

    tol: float
    max_dv_chain: float
    max_dv_coupling: float             # nan without coupling beads
    worst_bead: str                    # "chain:index" of the chain bead with the largest error
    peak_force_rel_error: float        # nan where the pulse has not reached the right wall (or there is none)
    arrival_shift_tau: float
    reference_dt_tau: float
    reference_error: float

    @property
    def passed(self) -> bool:
        return self.max_dv_chain <= self.tol

    def attrs(self) -> dict:
        """The root attributes of series.h5 (names begin with ``check_``)."""
        return {"check_tol": self.tol, "check_max_dv_chain": self.max_dv_chain,
                "check_max_dv_coupling": self.max_dv_coupling, "check_worst_bead": self.worst_bead,
                "check_peak_force_rel_error": self.peak_force_rel_error,
                "check_arrival_shift_tau": self.arrival_shift_tau, "check_reference": "reference-rk4",
                "check_reference_dt_tau": self.reference_dt_tau, "check_reference_error": self.reference_error,
                "check_passed": self.passed}

    def line(self) -> str:
        coupling = "" if math.isnan(self.max_dv_coupling) else f", coupling beads {self.max_dv_coupling:.2g}"
        force = ("" if math.isnan(self.peak_force_rel_error) else
                 f"; peak force {self.peak_force_rel_error:+.1e}, arrival {self.arrival_shift_tau:+.1e} tau")
        verdict = "within" if self.passed else "ABOVE"
        return (f"checked against the reference (RK4 dt {self.reference_dt_tau:.3g} tau): max |dv| / V0 chain "
                f"beads {self.max_dv_chain:.2g} ({verdict} tol {self.tol:g}){coupling}{force}")


def check_tol(tol) -> float:
    """``tol`` as a float if it lies in (0, 1) (units of V0, on the chain beads), else SettingsError."""
    from ..physics.timestep import check_tolerance

    return check_tolerance(tol, bound="max |dv| / V0 on the chain beads")


def _frames(settings) -> tuple[float, float]:
    """(frame interval, duration) in tau of a run of ``settings``: the grid its frames fall on (to 12 digits,
    so that a grid computed twice is the same)."""
    every = float(f"{settings.frame_stride * settings.dt_tau:.12g}")
    return every, (settings.n_frames - 1) * every


def on_frames(settings, dt_tau: float):
    """Settings of dt_tau (rounded down to divide the frame interval) on the frames of ``settings``."""
    from ..model import RunSettings

    every, end = _frames(settings)
    steps = max(1, math.ceil(every / dt_tau * (1 - 1e-12)))
    return RunSettings(dt_tau=every / steps, tau_end=end, frame_every_tau=every)


def _solve(method: str, p, settings):
    from .. import engines

    with warnings.catch_warnings():   # trial runs: their drift is measured here, not warned about
        warnings.simplefilter("ignore")
        return engines.get(method).run(p, None, settings, progress=False)


def _chain_error(a, b) -> float:
    from ..analysis.comparison import compare
    return compare(a, b).max_dv_chain


def _first_reference_dt(p, every: float) -> float:
    """The reference RK4's first dt (tau): the shortest contact over RK4_STEPS_PER_CONTACT, at most the frame
    interval ``every`` (a scene in which nothing touches: a fiftieth of it)."""
    from ..physics.timestep import shortest_contact_time_tau

    tc = shortest_contact_time_tau(p)
    return min(tc / RK4_STEPS_PER_CONTACT, every) if math.isfinite(tc) else every / 50


def reference_solution(p, settings, tol: float = DEFAULT_TOL, *, share: float = REFERENCE_SHARE,
                       largest: bool = False) -> Reference:
    """RK4 on the frames of ``settings`` whose estimated chain-bead error is at most ``share`` x tol.

    The estimate is Richardson's against RK4 at twice the dt (module docstring). It starts at the shortest
    contact time over RK4_STEPS_PER_CONTACT and halves dt until the estimate is met; with ``largest`` it
    then tries the larger dt that the dt^RK4_ORDER law predicts for share x tol / AIM (an RK4 run meant to be the
    result rather than a reference), then the square and fourth roots of that factor, keeping the first whose
    own estimate is met. Raises the reference's own
    errors (ModelBreakdown where its contact network of t = 0 stops describing the scene) and GranlmpError
    if no dt down to 1e-5 of the frame interval meets the estimate.
    """
    tol = check_tol(tol)
    every, _ = _frames(settings)
    solved: dict[int, object] = {}

    def run(steps: int):
        """RK4 at every / steps (None if unstable), solved once."""
        if steps not in solved:
            try:
                solved[steps] = _solve("rk4", p, on_frames(settings, every / steps))
            except InstabilityError:
                solved[steps] = None
        return solved[steps]

    def estimate(steps: int) -> float:   # steps is even: the coarse run takes every other step
        fine = run(steps)
        coarse = run(steps // 2) if fine is not None else None
        return _chain_error(fine, coarse) / (2.0 ** RK4_ORDER - 1.0) if coarse is not None else math.inf

    steps = 2 * max(1, math.ceil(every / (2 * _first_reference_dt(p, every)) * (1 - 1e-12)))
    while (error := estimate(steps)) > share * tol:
        if steps >= 100_000:
            raise GranlmpError(f"the reference RK4 does not reach {share * tol:.2g} V0 on this scene at any "
                               f"dt down to {every / steps:.3g} tau; give dt_tau and check with granlmp compare")
        steps *= 2
    if largest and error > 0:
        # the larger dt the dt^RK4_ORDER law predicts, then, if it misses, the factor's square and fourth roots
        grow = (share * tol / AIM / error) ** (1.0 / RK4_ORDER)
        for root in (1, 2, 4):
            bigger = 2 * max(1, math.ceil(steps / grow ** (1 / root) / 2 * (1 - 1e-12)))
            if bigger < steps and (e := estimate(bigger)) <= share * tol:
                steps, error = bigger, e
                break
    return Reference(run(steps), on_frames(settings, every / steps), error)


def choose_dt(p, settings, reference: Reference, tol: float = DEFAULT_TOL, *, method: str = "verlet") -> Choice:
    """The largest dt (on the frame grid) whose run of ``method`` (velocity Verlet, or RK4) meets ``tol`` on the
    chain beads against ``reference``, found by trial runs (module docstring); SettingsError if none down to
    1e-6 tau does."""
    from ..physics.timestep import dt_for_tolerance

    tol = check_tol(tol)
    if method not in ORDER:
        raise SettingsError(f"choose_dt chooses the dt of {', '.join(ORDER)}, not of {method!r}")
    order = ORDER[method]
    every, _ = _frames(settings)
    try:
        dt = dt_for_tolerance(p, tol, settings.tau_end, check_floor=False)
        dt = min(dt * (RK4_FIRST_TRIAL if method == "rk4" else 1.0), every)
    except SettingsError:
        dt = reference.dt_tau * 4
    probes: list[tuple[float, float]] = []
    for _ in range(MAX_PROBES):
        trial = on_frames(settings, dt)
        if any(abs(trial.dt_tau - d) < 1e-12 * d for d, _ in probes):
            break   # the grid gives back a dt already tried: nothing new to learn
        try:
            error = _chain_error(_solve(method, p, trial), reference.series)
        except InstabilityError:
            error = math.inf
        probes.append((trial.dt_tau, error))
        if tol / ACCEPT_BAND <= error <= tol:
            break
        gain = tol / AIM / max(error, 1e-300)
        # the dt that meets tol / AIM where the error goes as dt^order (sqrt for Verlet: its trials as ever)
        gain = math.sqrt(gain) if order == 2.0 else gain ** (1.0 / order)
        factor = 0.5 if not math.isfinite(error) else min(max(gain, 0.25), 4.0)
        dt = min(trial.dt_tau * factor, every)
        if dt < 1e-6:
            break
    passing = [(d, e) for d, e in probes if e <= tol]
    if not passing:
        raise SettingsError(f"no timestep found that meets tol {tol:g} on the chain beads (trials: "
                            + ", ".join(f"dt {d:.3g}: {e:.2g}" for d, e in probes) + "); give dt_tau")
    dt, error = max(passing)
    return Choice(dt, tol, error, tuple(probes))


def check_run(series, reference: Reference, tol: float = DEFAULT_TOL) -> Check:
    """``series`` (any engine's) against ``reference`` on their common frames."""
    from ..analysis.comparison import compare
    from ..analysis.quantities import pulse_arrived

    c = compare(series, reference.series)
    # before the pulse reaches the right wall its "peak" is the last frame's rounding-size force: no peak to compare
    arrived = pulse_arrived(reference.series)
    return Check(tol=tol, max_dv_chain=c.max_dv_chain, max_dv_coupling=c.max_dv_coupling, worst_bead=c.worst_chain_bead,
                 peak_force_rel_error=c.peak_force_rel_error if arrived else math.nan,
                 arrival_shift_tau=c.arrival_shift_tau if arrived else math.nan,
                 reference_dt_tau=reference.dt_tau, reference_error=reference.error_estimate)


@dataclass(frozen=True)
class Estimate:
    """Seconds that a check (reference and trials) and the run's LAMMPS loop are expected to take."""

    check_s: float
    run_s: float

    @property
    def affordable(self) -> bool:
        return self.check_s <= max(CHECK_MAX_SHARE * self.run_s, CHECK_FREE_S)


def estimate(p, settings, *, choosing: bool, n_ranks: int = 1) -> Estimate:
    """What the check of a run of ``settings`` would cost, and its LAMMPS loop (validation/bench_kernels.md's
    per-contact costs; the reference at its first dt, run at it and at twice it; three trials)."""
    from ..physics.timestep import dt_for_tolerance

    contacts = max(p.network.n_pairs + p.network.n_wall_contacts, 1)
    dt_ref = _first_reference_dt(p, settings.frame_every_tau)
    dt_run = settings.dt_tau
    if choosing:
        try:
            guess = dt_for_tolerance(p, DEFAULT_TOL, settings.tau_end, check_floor=False)
            dt_run = guess if 0.0 < guess < math.inf else dt_run
        except SettingsError:
            pass
    check = 1.5 * settings.tau_end / dt_ref * contacts * COST_S["rk4"]
    if choosing:
        check += 3 * settings.tau_end / dt_run * contacts * COST_S["verlet"]
    return Estimate(check, settings.tau_end / dt_run * contacts * COST_S["lammps"] / max(n_ranks, 1))


def frame_grid(settings):
    """Settings whose step is the frame interval of ``settings`` and whose duration is its tau_end rounded up
    to whole frames: the grid a run of any dt chosen for it stores its frames on."""
    from ..model import RunSettings
    from ..model.settings import MIN_DT_TAU

    every = min(settings.frame_every_tau, settings.tau_end)
    if every < MIN_DT_TAU:
        raise SettingsError(f"run setting frame_every_tau ({settings.frame_every_tau!r}) is below the smallest "
                            f"timestep, {MIN_DT_TAU:g} tau: a run whose dt is chosen stores its frames at that interval")
    frames = math.ceil(settings.tau_end / every * (1 - 1e-12))
    return RunSettings(dt_tau=every, tau_end=frames * every, frame_every_tau=every)


@dataclass
class RunPlan:
    """How a run is set up to be accurate and checked (:func:`plan_run`), and, once it ran, its check."""

    settings: object                 # the RunSettings to run
    how: str                         # where its dt came from, for the run's first line
    dt_given: bool
    tol: float
    reference: Reference | None      # None: the run is not checked (``skipped`` says why)
    choice: Choice | None
    skipped: str = ""
    check_line: str = ""
    check: Check | None = None       # set by finish

    def attrs(self) -> dict:
        """The choice's root attributes of series.h5."""
        attrs = {"dt_choice": "given" if self.dt_given else "measured" if self.choice else "heavy-bead model",
                 "dt_choice_tol": self.tol}
        if self.choice is not None:
            attrs["dt_choice_error"] = self.choice.error
            attrs["dt_choice_trials"] = "; ".join(f"dt {d:.6g}: {e:.3g}" for d, e in self.choice.probes)
        return attrs

    def finish(self, series) -> Check | None:
        """Check ``series`` (the run of :attr:`settings`) against the reference; record both in its attrs (the
        engine calls it before it writes series.h5: ``annotate``)."""
        series.attrs.update(self.attrs())
        if self.reference is not None:
            try:
                self.check = check_run(series, self.reference, self.tol)
            except GranlmpError as exc:   # e.g. frame grids that do not meet: the run itself is kept
                self.reference, self.skipped = None, f"its frames cannot be compared: {exc}"
        if self.check is None:
            series.attrs["check_skipped"] = self.skipped
            self.check_line = f"not checked against the reference: {self.skipped}"
            return None
        series.attrs.update(self.check.attrs())
        self.check_line = self.check.line()
        return self.check


def plan_run(p, settings, *, dt_given: bool, tol: float | None = None, check: bool = True,
             force_check: bool = False, n_ranks: int = 1, budget_s: float | None = None, log=None) -> RunPlan:
    """The settings of an accurate, checked LAMMPS run of ``p``.

    Without ``dt_given``, dt is chosen for ``tol`` (default :data:`DEFAULT_TOL`) by trial runs against the
    reference solution (:func:`choose_dt`); the same solution checks the run afterwards
    (:meth:`RunPlan.finish`). ``check=False``, or a check estimated to cost more than CHECK_MAX_SHARE of the
    run's loop (and over CHECK_FREE_S) without ``force_check``, or over ``budget_s`` seconds (a deck that is
    only written), leaves the reference out: dt then comes from the heavy-bead error model
    (granlmp.physics.timestep), which does not bound light beads. ``log`` is told when the reference is
    estimated to take more than LOG_ABOVE_S.
    """
    from ..engines.reference.equations import ModelBreakdown
    from ..physics.timestep import check_reachable, settings_for_tolerance

    if not check and force_check:
        raise SettingsError("check=False and force_check=True ask for opposite things: give one of them")
    explicit = tol is not None
    tol = check_tol(DEFAULT_TOL if tol is None else tol)
    if explicit:
        check_reachable(p, tol, settings.tau_end)   # LAMMPS's own rounding floor, which trials cannot see
    base = settings if dt_given else frame_grid(settings)
    cost = estimate(p, settings, choosing=not dt_given, n_ranks=n_ranks)
    reference, skipped = None, ""
    if not check:
        skipped = "asked not to (check=False)"
    elif not (force_check or cost.affordable):
        skipped = (f"it would take about {cost.check_s:.3g} s, more than {CHECK_MAX_SHARE:g}x the run's estimated "
                   f"loop ({cost.run_s:.3g} s); force_check=True runs it")
    elif budget_s is not None and cost.check_s > budget_s:
        skipped = f"it would take about {cost.check_s:.3g} s, more than {budget_s:g} s"
    else:
        if log and cost.check_s > LOG_ABOVE_S:
            log(f"solving the reference (RK4, about {cost.check_s:.2g} s) to "
                + ("check the run against" if dt_given else "choose dt against"))
        try:
            reference = reference_solution(p, base, tol)
        except ModelBreakdown as exc:
            skipped = f"the reference cannot solve this scene: {exc}"
    choice = None
    if dt_given:
        how = "given"
    elif reference is not None:
        choice = choose_dt(p, base, reference, tol)
        settings = on_frames(base, choice.dt_tau)
        how = (f"chosen for tol {tol:g} on the chain beads: {choice.error:.2g} V0 in "
               f"{len(choice.probes)} trial run(s)")
    else:
        settings = settings_for_tolerance(p, settings, tol, check_floor=explicit)
        how = f"from the heavy-bead error model for tol {tol:g}; light beads not bounded"
    return RunPlan(settings, how, dt_given, tol, reference, choice, skipped)

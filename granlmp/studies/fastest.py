"""The fastest engine that meets a tolerance, measured once for many runs of related scenes (a sweep).

A sweep of ten thousand variants cannot afford what ``granlmp run`` does for one run (a fine RK4 reference
and trial runs against it, several times the run's own cost). Its points are variants of one scene, so the
measurement is made on a few of them (samples) and carried to the rest:

1. each point's hardness h: the heavy-bead error model's log C(T) (:mod:`granlmp.physics.timestep`), whose
   error at one dt / t_c grows with it (T = tau_end / t_ref: a larger V0 shortens the contacts in tau and
   lengthens the run in contact times); the samples are the points at SAMPLE_QUANTILES of h, and the points
   of the shortest and longest t_c (a light bead's radius changes t_c, which h does not see);
2. on each sample, the check's RK4 reference (:func:`~granlmp.studies.accuracy.reference_solution`), and for
   each fixed-step method the largest dt whose trial runs meet tol / MARGIN on the chain beads against it
   (:func:`~granlmp.studies.accuracy.choose_dt`), as dt / t_c, t_c the sample's shortest contact time;
3. each point's dt / t_c is its sample's, or, between samples, the smaller of the two around it (the model's
   order of hardness, not its numbers: its dt falls faster with V0 than the trials' do, and
   validation/bench_fastest.md lists the samples' measured dt / t_c), times its own t_c;
4. each engine's cost over the points, steps x contacts x its cost per contact and step
   (:data:`~granlmp.studies.accuracy.COST_S`, validation/bench_kernels.md), and the cheapest engine.

The candidates are fixed-step: their cost is known before they run. LAMMPS integrates as the reference's
velocity Verlet does, to rounding, so it has Verlet's dt and about six times its cost per step: listed, and
chosen only if asked for by name. DOP853's cost depends on its step control and is not predicted.

MARGIN (1.5 in error: 1.2 in RK4's dt, 1.22 in Verlet's) covers the spread of the error between a point and
the sample it takes its dt from: the late error growth of these scenes is chaotic.
validation/bench_fastest.md measures the points' errors against their own references.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import SettingsError

#: The candidates, in order of preference where costs tie.
CANDIDATES = ("rk4", "verlet", "lammps")
#: The samples meet tol / MARGIN, so that the other points, whose error at the same dt / t_c spreads
#: around their sample's, meet tol.
MARGIN = 1.5
#: The samples: the points at these quantiles of hardness (fewer where points share a hardness), and those of
#: the shortest and longest contact time.
SAMPLE_QUANTILES = (0.0, 0.25, 0.5, 0.75, 1.0)
#: The integrator each candidate's dt is measured with (LAMMPS's is velocity Verlet's, to rounding).
_MEASURED_WITH = {"rk4": "rk4", "verlet": "verlet", "lammps": "verlet"}


def hardness(p, tau_end: float) -> float:
    """The heavy-bead error model's log C(T) of the prepared scene ``p`` run to ``tau_end``: the order in which
    points need smaller dt / t_c. Computed once per scene and duration (the choice, then each point's dt)."""
    from ..physics.timestep import error_constant, reference_contact_time_tau, scene_class

    def compute(p):
        t_ref = reference_contact_time_tau(p)
        return math.log(error_constant(scene_class(p), tau_end / t_ref)) if math.isfinite(t_ref) else 0.0

    return p.derived(f"hardness to tau {tau_end!r}", compute)


def contact_time(p) -> float:
    """The shortest contact time (tau) of the prepared scene ``p``, the unit of dt carried between points."""
    from ..physics.timestep import shortest_contact_time_tau

    tc = shortest_contact_time_tau(p)
    if not math.isfinite(tc):
        raise SettingsError("engine fastest scales its dt with the shortest contact time, and nothing touches at "
                            "t = 0 in this scene; give the engine and dt_tau")
    return tc


def pick_samples(hardnesses: list[float], contact_times: list[float] | None = None) -> list[int]:
    """Positions of the samples among points of these hardnesses: those at SAMPLE_QUANTILES, each once; and,
    given the points' contact times, the points of the shortest and of the longest, unless a sample of that
    contact time and hardness is in already (a light bead's radius changes t_c, not the model's hardness,
    which sees heavy beads)."""
    order = sorted(range(len(hardnesses)), key=lambda k: (hardnesses[k], k))
    picks = [order[round(q * (len(order) - 1))] for q in SAMPLE_QUANTILES]
    out: list[int] = []
    for k in picks:
        if all(hardnesses[k] != hardnesses[o] for o in out):
            out.append(k)
    if contact_times is not None:
        for k in (min(range(len(contact_times)), key=lambda k: (contact_times[k], k)),
                  max(range(len(contact_times)), key=lambda k: (contact_times[k], -k))):
            if all(not math.isclose(contact_times[k], contact_times[o], rel_tol=1e-9)
                   or hardnesses[k] != hardnesses[o] for o in out):
                out.append(k)
    return out


@dataclass(frozen=True)
class Candidate:
    engine: str
    ratios: tuple            # (hardness, dt / t_c) of each sample: the largest that met tol / MARGIN on it
    cost_s: float            # its estimated loop time per point, s (the points' mean)


@dataclass(frozen=True)
class FastestChoice:
    """What ``engine = "fastest"`` chose: an engine, and each point's dt in units of its contact time."""

    tol: float
    engine: str
    candidates: tuple[Candidate, ...]
    samples: tuple[int, ...] = ()    # positions of the sample points among the points it was chosen for

    def _candidate(self, engine: str) -> Candidate:
        return next(c for c in self.candidates if c.engine == engine)

    def dt_over_tc(self, h: float, engine: str | None = None) -> float:
        """dt / t_c of a point of hardness ``h``: a sample's of that hardness, else the smaller of the two
        samples around it (the harder one's, unless the error's chaotic spread made the easier one's smaller)."""
        ratios = self._candidate(engine or self.engine).ratios
        same = [r for hs, r in ratios if abs(hs - h) <= 1e-12 * max(abs(h), 1.0)]
        if same:
            return min(same)
        below = max(((hs, r) for hs, r in ratios if hs < h), default=None)
        above = min(((hs, r) for hs, r in ratios if hs > h), default=None)
        return min(pair[1] for pair in (below, above) if pair is not None)

    def dt_tau(self, p, settings, engine: str | None = None) -> float:
        """The chosen dt (tau) of the prepared scene ``p`` run with ``settings``, on its frame grid."""
        from ..physics.timestep import on_frame_grid

        every = min(settings.frame_every_tau, settings.tau_end)
        return on_frame_grid(self.dt_over_tc(hardness(p, settings.tau_end), engine) * contact_time(p), every)

    def state(self, p, settings) -> dict:
        """The choice's part of a point's state point (plain data)."""
        return {"rule": "fastest", "tol": self.tol, "engine": self.engine,
                "dt_over_tc": self.dt_over_tc(hardness(p, settings.tau_end)), "samples": len(self.candidates[0].ratios)}

    def text(self) -> str:
        rows = ", ".join(f"{c.engine} dt {min(r for _, r in c.ratios):.3g}-{max(r for _, r in c.ratios):.3g} t_c, "
                         f"~{c.cost_s * 1e3:.3g} ms a point" for c in self.candidates)
        return (f"engine fastest for tol {self.tol:g} on the chain beads (measured on "
                f"{len(self.candidates[0].ratios)} sample point(s), margin {MARGIN:g}): {self.engine} [{rows}]")


def choose_fastest(points, tol: float, log=None) -> FastestChoice:
    """The fastest candidate meeting ``tol`` on the chain beads, for ``points``, a list of (PreparedScene,
    RunSettings) whose frames and duration are the runs'; see the module docstring."""
    from . import accuracy

    tol = accuracy.check_tol(tol)
    if not points:
        raise SettingsError("engine fastest needs at least one point")
    hard = [hardness(p, settings.tau_end) for p, settings in points]
    samples = pick_samples(hard, [contact_time(p) for p, _ in points])
    ratios: dict[str, list] = {m: [] for m in ("rk4", "verlet")}
    for n, k in enumerate(samples, start=1):
        p, settings = points[k]
        if log:
            log(f"engine fastest: measuring sample {n} of {len(samples)} (point {k + 1}, hardness {hard[k]:.3g})")
        tc = contact_time(p)
        base = accuracy.frame_grid(settings)
        reference = accuracy.reference_solution(p, base, tol / MARGIN)
        for method in ratios:
            choice = accuracy.choose_dt(p, base, reference, tol / MARGIN, method=method)
            ratios[method].append((hard[k], choice.dt_tau / tc))
    draft = FastestChoice(tol, "rk4", tuple(Candidate(e, tuple(ratios[_MEASURED_WITH[e]]), 0.0) for e in CANDIDATES))
    candidates = tuple(Candidate(c.engine, c.ratios, sum(_cost(p, s, draft.dt_tau(p, s, c.engine), c.engine)
                                                         for p, s in points) / len(points))
                       for c in draft.candidates)
    best = min(candidates, key=lambda c: (c.cost_s, CANDIDATES.index(c.engine)))
    return FastestChoice(tol, best.engine, candidates, tuple(samples))


def _cost(p, settings, dt_tau: float, engine: str) -> float:
    """Estimated loop time (s) of a run of ``engine`` at ``dt_tau``: steps x contacts x its per-contact cost."""
    from ..engines import estimated_seconds

    return estimated_seconds(p, settings.tau_end, dt_tau, engine)

"""What a check compares of a run, frame by frame, and the comparisons: pointwise, and over windows.

A run of a chaotic scene is predictable bead by bead only up to its horizon (granlmp/studies/accuracy/
horizon.py); later, what two correct solutions share are averages. :class:`Observed` holds, per frame, what
both kinds of comparison need, in a form both engines give: every bead's velocity (while it is compared
pointwise), the transmitted force, the kinetic and contact energy of each group of beads (each chain, each
row of coupling beads, a striker) and the dissipated energy. :func:`observed_from_series` makes one from a
series; the reference's solutions make theirs from their frames, a stretch at a time.

- :func:`pointwise`: max |dv| / V0 on the chain beads and on the coupling beads, the peak transmitted
  force and its arrival, up to a time;
- :func:`window_statistics`: over windows past a time, the kinetic energy and each group's energy as shares
  of E0 (their means over each window), and the peak transmitted force if it comes there;
- :func:`against_ensemble`: one run's statistics against those of an ensemble of solutions, within
  the ensemble's spread.

Energies are shares of E0, the impact's energy (a precompressed scene's contact energies count from its
static state, so a group's share can be negative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .quantities import refined_peak


@dataclass(frozen=True, eq=False)
class Observed:
    """Per-frame quantities of one solution of a scene.

    Attributes
    ----------
    tau : (n_f,)
    velocity : (n_v, n_beads, 2) or None
        Velocities / V0 of the first n_v frames (the stretch compared pointwise), or None.
    force : (n_f,) N
        The transmitted force (nan without a right wall).
    energy : (n_f, n_groups)
        Kinetic plus contact energy of each group of :attr:`groups`, / E0 (None if not computed).
    kinetic : (n_f,)
        The whole scene's kinetic energy / E0 (None if not computed).
    dissipated : (n_f,) or None
        The energy the damping took since t = 0, / E0 (None for elastic contacts).
    groups : tuple of int
        The /beads/chain numbers of the groups, in the columns' order.
    """

    tau: np.ndarray
    velocity: np.ndarray | None
    force: np.ndarray
    energy: np.ndarray | None
    kinetic: np.ndarray | None
    dissipated: np.ndarray | None
    groups: tuple

    @property
    def n_frames(self) -> int:
        return len(self.tau)


def group_energies(prepared, kinetic_j: np.ndarray, potential_j: np.ndarray) -> np.ndarray:
    """(n_f, n_groups) kinetic plus contact energy (J) of each group of ``prepared.groups()``, from per-bead
    kinetic and potential energies (n_f, n_beads)."""
    total = kinetic_j + potential_j
    return np.stack([total[:, members].sum(axis=1) for members in prepared.groups().values()], axis=1)


def observed_from_series(series, velocity_until: float | None = None, energies: bool = True) -> Observed:
    """The :class:`Observed` of a series; velocities kept up to ``velocity_until`` (tau; None: all), energies
    unless ``energies`` is False (a check with no statistics to compare needs none)."""
    p = series.prepared
    e0 = float(series.balance_energy[0])
    keep = len(series.tau) if velocity_until is None else int(np.searchsorted(series.tau, velocity_until * (1 + 1e-12),
                                                                             side="right"))
    velocity = np.empty((keep, p.n_beads, 2))
    np.divide(series.vx[:keep], series.v0_m_s, out=velocity[..., 0])
    np.divide(series.vy[:keep], series.v0_m_s, out=velocity[..., 1])
    return Observed(tau=series.tau, velocity=velocity, force=series.transmitted_force,
                    energy=group_energies(p, series.kinetic_energy, series.potential_energy) / e0 if energies else None,
                    kinetic=series.kinetic_energy.sum(axis=1) / e0 if energies else None,
                    dissipated=None if series.dissipated_energy is None else series.dissipated_energy / e0,
                    groups=tuple(p.groups()))


def _common(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the frames the two time grids share (to 1e-9 tau)."""
    ia = np.clip(np.searchsorted(b, a - 1e-9), 0, len(b) - 1)
    keep = np.abs(b[ia] - a) <= 1e-9 * max(1.0, abs(a[-1]) if len(a) else 1.0)
    return np.flatnonzero(keep), ia[keep]


@dataclass(frozen=True)
class Pointwise:
    """A solution against a reference frame by frame, up to ``until_tau``."""

    until_tau: float
    max_dv_chain: float                # max |dv| / V0 over the chain beads (all but the coupling beads)
    max_dv_coupling: float             # nan without coupling beads
    worst_bead: str                    # "chain:index" of the chain bead with the largest |dv|
    peak_force_rel_error: float        # nan where the pulse does not reach the wall by until_tau
    arrival_shift_tau: float


def pointwise(prepared, a: Observed, b: Observed, until_tau: float, *, arrived: bool) -> Pointwise:
    """``a`` against ``b`` on their common frames up to ``until_tau``; the peak force and its arrival only if
    ``arrived`` (the pulse reaches the right wall within that span: before, a "peak" is rounding)."""
    ia, ib = _common(a.tau, b.tau)
    upto = a.tau[ia] <= until_tau * (1 + 1e-12)
    ia, ib = ia[upto], ib[upto]
    n_a, n_b = len(a.velocity), len(b.velocity)
    within = (ia < n_a) & (ib < n_b)
    worst_dv = _largest_difference(a.velocity, b.velocity, ia[within], ib[within])   # per bead, over frames
    coupling = prepared.is_coupling
    chain = np.flatnonzero(~coupling)
    found = len(chain) and within.any()
    worst = prepared.beads[int(chain[np.argmax(worst_dv[chain])])] if found else None
    force_error = shift = math.nan
    if arrived and np.isfinite(b.force[ib]).any():
        fa, ta = refined_peak(a.tau[ia], a.force[ia])
        fb, tb = refined_peak(b.tau[ib], b.force[ib])
        force_error, shift = (fa - fb) / fb, ta - tb
    return Pointwise(until_tau=float(until_tau),
                     max_dv_chain=float(worst_dv[chain].max()) if found else math.nan,
                     max_dv_coupling=float(worst_dv[coupling].max()) if coupling.any() and within.any() else math.nan,
                     worst_bead="" if worst is None else f"{worst.chain}:{worst.index}",
                     peak_force_rel_error=float(force_error), arrival_shift_tau=float(shift))


def _largest_difference(va: np.ndarray, vb: np.ndarray, ia: np.ndarray, ib: np.ndarray,
                        block_elements: int = 1 << 18) -> np.ndarray:
    """max over the frame pairs (ia, ib) of |va - vb| (the 2D norm), per bead: a block of frames at a time, so
    that thousands of beads over a thousand frames need no (frames, beads, 2) temporaries."""
    n = va.shape[1]
    out = np.zeros(n)
    step = max(1, block_elements // max(1, 2 * n))
    for lo in range(0, len(ia), step):
        d = va[ia[lo:lo + step]] - vb[ib[lo:lo + step]]
        np.multiply(d, d, out=d)
        np.maximum(out, np.sqrt(d[..., 0] + d[..., 1]).max(axis=0), out=out)
    return out


def windows(start_tau: float, end_tau: float, width_tau: float) -> list[tuple[float, float]]:
    """[lo, hi) windows of ``width_tau`` from ``start_tau`` on; the last one ends at ``end_tau`` and is kept if
    it is at least half a width (else it joins the one before)."""
    if not end_tau > start_tau:
        return []
    edges = list(np.arange(start_tau, end_tau, width_tau)) + [end_tau]
    if len(edges) > 2 and edges[-1] - edges[-2] < 0.5 * width_tau:
        del edges[-2]
    return [(float(lo), float(hi)) for lo, hi in zip(edges[:-1], edges[1:])]


def window_statistics(obs: Observed, spans: list[tuple[float, float]]) -> dict[str, np.ndarray]:
    """name -> (n_windows,) means over each window: ``kinetic`` (KE / E0), ``energy:<group>`` (a group's
    energy / E0) and ``dissipated`` (damped scenes: its value at the window's end)."""
    out: dict[str, list] = {}
    for lo, hi in spans:
        inside = (obs.tau >= lo) & (obs.tau <= hi)
        out.setdefault("kinetic", []).append(float(obs.kinetic[inside].mean()))
        for column, group in enumerate(obs.groups):
            out.setdefault(f"energy:{group}", []).append(float(obs.energy[inside, column].mean()))
        if obs.dissipated is not None:
            out.setdefault("dissipated", []).append(float(obs.dissipated[inside][-1]))
    return {name: np.array(values) for name, values in out.items()}


def late_peak(obs: Observed, after_tau: float) -> tuple[float, float]:
    """(force N, tau) of the largest transmitted force of the whole run, if it comes after ``after_tau``;
    (nan, nan) if it comes earlier or there is no right wall."""
    if not np.isfinite(obs.force).any():
        return math.nan, math.nan
    force, when = refined_peak(obs.tau, obs.force)
    return (force, when) if when > after_tau else (math.nan, math.nan)


#: A window statistic is within the ensemble when it is within SPREAD_FACTOR standard deviations of the
#: ensemble's mean, widened by sqrt(1 + 1/k) for the mean's own uncertainty over k members. The standard
#: deviation of a window is the members' variance pooled over the POOL_WINDOWS windows around it: the spread
#: grows as the members part and then levels off, so it is pooled where it is alike, and four members give a
#: spread to rely on (9 windows x 3 degrees of freedom). 5 standard deviations leave a correct run a chance of
#: about 1e-4 per window of a false alarm (Student's t with 27 degrees of freedom); validation/long_runs.md counts
#: the false alarms over ensembles of LAMMPS runs.
SPREAD_FACTOR = 5.0
POOL_WINDOWS = 9
#: The late peak force and its time are one value each: their spread is that of k members alone (k - 1
#: degrees of freedom), whose tails are wider: PEAK_SPREAD_FACTOR standard deviations.
PEAK_SPREAD_FACTOR = 8.0


@dataclass(frozen=True)
class Agreement:
    """One statistic of a run against an ensemble."""

    name: str
    window: tuple[float, float]       # (lo, hi) tau; for the late peak, (its tau, its tau)
    run: float
    mean: float
    spread: float                     # the ensemble's standard deviation
    bound: float                      # how far the run may be from the mean

    @property
    def ratio(self) -> float:
        """|run - mean| / bound: within the ensemble at most 1."""
        if self.bound > 0:
            return abs(self.run - self.mean) / self.bound
        return 0.0 if self.run == self.mean else math.inf


@dataclass(frozen=True)
class EnsembleCheck:
    """Every statistic of a run past a time against an ensemble of ``members`` solutions."""

    after_tau: float
    members: int
    agreements: tuple = field(default=())

    @property
    def worst(self) -> Agreement | None:
        return max(self.agreements, key=lambda a: a.ratio, default=None)

    @property
    def passed(self) -> bool:
        worst = self.worst
        return worst is None or worst.ratio <= 1.0


def _agreement(name, window, run, values, floor, spread: float, factor: float) -> Agreement:
    values = np.asarray(values, dtype=float)
    bound = max(factor * spread * math.sqrt(1 + 1 / len(values)), floor)
    return Agreement(name, window, float(run), float(values.mean()), spread, bound)


def against_ensemble(run: Observed, members: list[Observed], after_tau: float, width_tau: float,
                     energy_floor: float, time_floor_tau: float) -> EnsembleCheck:
    """The statistics of ``run`` past ``after_tau`` against those of ``members``, on the same windows.

    Each window's mean energy shares: within SPREAD_FACTOR of the members' spread pooled over the POOL_WINDOWS
    windows around it, or within ``energy_floor`` (of E0): just past the horizon the solutions have barely
    parted, and their spread is smaller than what separates any two correct runs. The run's peak transmitted force and its time, where
    it comes past ``after_tau``: within PEAK_SPREAD_FACTOR of the members' spread, or within the same relative
    floor of the force and ``time_floor_tau`` of its time.
    """
    end = min(run.tau[-1], min(m.tau[-1] for m in members))
    spans = windows(after_tau, end, width_tau)
    agreements = []
    if spans:
        ours = window_statistics(run, spans)
        theirs = [window_statistics(m, spans) for m in members]
        for name, values in ours.items():
            table = np.array([t[name] for t in theirs])          # (members, windows)
            variance = table.var(axis=0, ddof=1) if len(members) > 1 else np.zeros(len(spans))
            half = POOL_WINDOWS // 2
            for w, span in enumerate(spans):
                pooled = float(np.sqrt(variance[max(0, w - half):w + half + 1].mean()))
                agreements.append(_agreement(name, span, values[w], table[:, w], energy_floor, pooled,
                                             SPREAD_FACTOR))
    force, when = late_peak(run, after_tau)
    if math.isfinite(force):
        peaks = np.array([refined_peak(m.tau, m.force) for m in members])
        sd = peaks.std(axis=0, ddof=1) if len(members) > 1 else np.zeros(2)
        agreements.append(_agreement("peak force", (when, when), force, peaks[:, 0], energy_floor * abs(force),
                                     float(sd[0]), PEAK_SPREAD_FACTOR))
        agreements.append(_agreement("peak time", (when, when), when, peaks[:, 1], time_floor_tau, float(sd[1]),
                                     PEAK_SPREAD_FACTOR))
    return EnsembleCheck(after_tau=float(after_tau), members=len(members), agreements=tuple(agreements))

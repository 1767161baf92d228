"""Quantities the paper reads off its figures, computed from a series.

- the peak force transmitted to the right wall and its time;
- the equipartition bead: the first heavy bead (past the struck one) where the
  primary pulses of the two chains have peak vx within a stated tolerance;
- the energy attenuation at the struck chain's end, under the two
  definitions of SPEC: 1 - max E_last / E0 with E_last the last bead's kinetic
  energy, or its kinetic energy plus the whole Hertz energy of its contacts
  (the wall's included); E0 = 1/2 m V0^2 is the impact energy;
- the share of the energy in each chain over time;
- how far the transverse (S) waves reach: max |vy| along the chain during the
  primary pulse.

"Primary pulse" means up to the time of the peak transmitted force (when the
leading wave reaches the right wall and before its reflection comes back),
or the whole run without a right wall or before the pulse reaches it.

Which beads are which comes from the series' prepared scene (its layout's chains and roles): the struck
chain is the excitation's, the other chain of a two-chain scene is the absorbing one.

The functions take a :class:`~granlmp.io.series.Series` and return numbers or
arrays; they draw nothing and write nothing.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics import guards

from . import EQUIPARTITION_RTOL  # defined with the package: the command line's help reads it


def refined_peak(tau: np.ndarray, f: np.ndarray) -> tuple[float, float]:
    """Value and time of the maximum of f, refined by a parabola through the highest frame and its neighbours."""
    return refined_at(tau, f, int(np.nanargmax(f)))


def refined_at(tau: np.ndarray, f: np.ndarray, k: int) -> tuple[float, float]:
    """Value and time of the local maximum of f at frame ``k``, refined by a parabola through it and its
    neighbours (frame k itself where it is an end, or the frames are not uniform)."""
    if 0 < k < len(f) - 1:
        y0, y1, y2 = f[k - 1], f[k], f[k + 1]
        h = tau[k + 1] - tau[k]
        denom = y0 - 2 * y1 + y2
        if denom < 0 and abs(tau[k] - tau[k - 1] - h) < 1e-9 * h:
            s = 0.5 * (y0 - y2) / denom
            return float(y1 - 0.25 * (y0 - y2) * s), float(tau[k] + s * h)
    return float(f[k]), float(tau[k])


def peak_transmitted_force(series) -> tuple[float, float]:
    """(peak force in N, its time in tau); (nan, nan) without a right wall."""
    f = series.transmitted_force
    if not np.isfinite(f).any():
        return math.nan, math.nan
    return refined_peak(series.tau, f)


#: A pulse has reached the right wall once the transmitted force has risen above its start (a precompressed
#: wall's static load) by this share of the impact's force scale, the largest force of two heavy beads meeting
#: at V0 (Hertz: 168 N for the paper's beads; the paper's transmitted peaks are 90-116 N): far above the
#: rounding-size forces of touching contacts (1e-15 N) and the precursor a linear wave sends ahead of its front
#: in a precompressed chain, far below any pulse that arrives.
ARRIVAL_SHARE = 1e-4


def impact_force_scale(prepared) -> float:
    """The largest force (N) of two beads of the reference kind meeting at V0
    (:meth:`~granlmp.physics.hertz.HertzLaw.collision_peak_force_n`)."""
    i = int(np.argmax(prepared.is_reference_kind))
    m, r = float(prepared.mass[i]), float(prepared.radius[i])
    e_eff = prepared.law.effective_modulus(prepared.E[i], prepared.nu[i], prepared.E[i], prepared.nu[i])
    return float(prepared.law.collision_peak_force_n(m / 2, r / 2, e_eff, prepared.scene.v0_m_s))


def pulse_arrived_within(series, frames: np.ndarray | None = None, *, rising: bool = True) -> bool:
    """Whether a pulse reached the right wall in ``frames`` (a boolean mask; default all): the force rose above
    its start by ARRIVAL_SHARE of :func:`impact_force_scale`. With ``rising=False``, a peak at the last of
    those frames does not count (the pulse is still arriving: its peak lies beyond them)."""
    f = series.transmitted_force if frames is None else series.transmitted_force[frames]
    tau = series.tau if frames is None else series.tau[frames]
    if not np.isfinite(f).any():
        return False
    peak_at = int(np.nanargmax(f))
    if not rising and peak_at == len(f) - 1:
        return False
    return float(f[peak_at] - f[0]) > ARRIVAL_SHARE * impact_force_scale(series.prepared) and len(tau) > 0


def pulse_arrived(series) -> bool:
    """Whether a pulse reached the right wall by the run's end (:func:`pulse_arrived_within`, every frame)."""
    return pulse_arrived_within(series)


def primary_window(series) -> np.ndarray:
    """Boolean mask of the frames of the primary pulse (up to the peak transmitted force)."""
    _, t_peak = peak_transmitted_force(series)
    if not pulse_arrived(series):  # no right wall, or the pulse has not reached it
        return np.ones(series.n_frames, dtype=bool)
    return series.tau <= t_peak


def struck_chain(series) -> int:
    """The number of the chain the impact strikes."""
    return series.prepared.struck_chain


def other_chain(series) -> int | None:
    """The chain the struck chain passes its pulse to, the one the equipartition compares it with: the
    absorbing chain of two, and of more chains the struck chain's neighbour (the one below it, if it has
    one); None for one chain."""
    chains = series.prepared.chain_numbers
    if len(chains) < 2:
        return None
    struck = struck_chain(series)
    others = [c for c in chains if c != struck]
    # the nearest chain number, the lower one of two as near (a bead list may number its chains with gaps)
    return min(others, key=lambda c: (abs(c - struck), c))


def other_chains(series) -> list[int]:
    """Every chain but the struck one (the absorbing chains), in order."""
    return [c for c in series.prepared.chain_numbers if c != struck_chain(series)]


def chain_columns(series, chain: int) -> np.ndarray:
    """Columns of the beads of ``chain`` (1-based index order)."""
    return series.prepared.chain_columns(chain)


def primary_peaks(series, chain: int) -> np.ndarray:
    """Peak vx / V0 of each bead of ``chain`` during the primary pulse (index order)."""
    window = primary_window(series)
    return series.vx[window][:, chain_columns(series, chain)].max(axis=0) / series.v0_m_s


def equipartition_bead(series, rtol: float = EQUIPARTITION_RTOL) -> int | None:
    """First bead index i >= 2 where both chains' primary peaks agree within ``rtol``
    (|p1 - p2| <= rtol * max(p1, p2)) and both are heavy; None for one chain or no agreement."""
    other = other_chain(series)
    if other is None:
        return None
    struck = struck_chain(series)
    p1, p2 = primary_peaks(series, struck), primary_peaks(series, other)
    heavy = series.prepared.is_reference_kind[chain_columns(series, struck)]
    for i in range(1, min(len(p1), len(p2))):   # chains may differ in length
        if heavy[i] and abs(p1[i] - p2[i]) <= rtol * max(p1[i], p2[i]):
            return i + 1
    return None


def energy_drift(series) -> float:
    """max |E(t) / E(0) - 1| of the scene's total energy (with the dissipated energy, less the drives' work);
    for a driven scene, max |E(t) - E(0)| over the most energy the scene held (its E(0) may be zero)."""
    return guards.series_energy_drift(series)


def equipartition_crossing(series) -> float:
    """Fractional bead index where the struck chain's primary peak first falls to the absorbing chain's.

    Linear interpolation of p1 - p2 between the two beads where it changes
    sign; nan for one chain or if the peaks never cross.
    """
    other = other_chain(series)
    if other is None:
        return math.nan
    p1, p2 = primary_peaks(series, struck_chain(series)), primary_peaks(series, other)
    n = min(len(p1), len(p2))   # chains may differ in length
    d = p1[:n] - p2[:n]
    for i in range(1, len(d)):
        if d[i - 1] > 0 >= d[i]:
            return float(i + d[i - 1] / (d[i - 1] - d[i]))   # 1-based: bead i at d[i-1], bead i+1 at d[i]
    return math.nan


def impact_energy(series) -> float:
    """E0 = 1/2 m V0^2 of the struck bead (J), as the series holds it at t = 0."""
    return float(series.kinetic_energy[0].sum())


def bead_contact_energy(series, column: int) -> np.ndarray:
    """Whole Hertz energy (J) of every contact of one bead, walls included, per frame."""
    pairs, walls = series.prepared.network.bead_contacts(column)
    return series.pair_energy[:, pairs].sum(axis=1) + series.wall_energy[:, walls].sum(axis=1)


def end_beads(series) -> tuple[int, int]:
    """Columns of the struck chain's first bead and of its last (the one pushing on the right wall)."""
    p = series.prepared
    return p.bead_position(p.struck_chain, 1), p.transmitting_bead


def end_energies(series) -> dict[str, np.ndarray]:
    """Energy series (J) of the struck chain's first and last beads: kinetic, and kinetic plus contact energy."""
    first, last = end_beads(series)
    return {
        "first_kinetic": series.kinetic_energy[:, first],
        "first_total": series.kinetic_energy[:, first] + bead_contact_energy(series, first),
        "last_kinetic": series.kinetic_energy[:, last],
        "last_total": series.kinetic_energy[:, last] + bead_contact_energy(series, last),
    }


def energy_attenuation(series) -> dict[str, float]:
    """1 - max E_last / E0 under both definitions (kinetic; kinetic plus contact energy); nan where nothing was
    struck (a driven scene at rest: no E0 to attenuate)."""
    e0 = impact_energy(series)
    if not e0 > 0.0:
        return {"kinetic": math.nan, "total": math.nan}
    e = end_energies(series)
    return {"kinetic": float(1.0 - e["last_kinetic"].max() / e0),
            "total": float(1.0 - e["last_total"].max() / e0)}


def chain_energy_share(series) -> dict[int, np.ndarray]:
    """Share of the scene's energy held by each chain and by the coupling beads per frame (bead-attributed
    energies, their spins' included), keyed by their /beads/chain number."""
    per_bead = series.kinetic_energy + series.potential_energy
    if series.spin is not None:
        per_bead = per_bead + series.rotational_energy
    total = per_bead.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):   # nan where the scene holds nothing (a driven one at rest)
        return {c: per_bead[:, members].sum(axis=1) / total for c, members in series.prepared.groups().items()}


def coupling_groups(series) -> list[int]:
    """The /beads/chain numbers of the coupling beads' groups."""
    p = series.prepared
    return [c for c, members in p.groups().items() if p.is_coupling[members].all()]


def transverse_reach(series) -> np.ndarray:
    """max |vy| / V0 of each struck-chain bead during the primary pulse (index order)."""
    window = primary_window(series)
    return np.abs(series.vy[window][:, chain_columns(series, struck_chain(series))]).max(axis=0) / series.v0_m_s

"""Quantities the paper reads off its figures, computed from a series.

- the peak force transmitted to the right wall and its time;
- the equipartition bead: the first heavy bead (past the struck one) where the
  primary pulses of the two chains have peak vx within a stated tolerance;
- the energy attenuation at the excited chain's end, under the two
  definitions of SPEC: 1 - max E_last / E0 with E_last the last bead's kinetic
  energy, or its kinetic energy plus the whole Hertz energy of its contacts
  (the wall's included); E0 = 1/2 m V0^2 is the impact energy;
- the share of the energy in each chain over time;
- how far the transverse (S) waves reach: max |vy| along the chain during the
  primary pulse.

"Primary pulse" means up to the time of the peak transmitted force (when the
leading wave reaches the right wall and before its reflection comes back),
or the whole run without a right wall or before the pulse reaches it.

The functions take a :class:`~granlmp.series.Series` and return numbers or
arrays; they draw nothing and write nothing.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .scene import CHAIN_ABSORBING, CHAIN_COUPLING, CHAIN_EXCITED

#: Default tolerance of the equipartition bead: peaks within 5 % of each other.
EQUIPARTITION_RTOL = 0.05


def refined_peak(tau: np.ndarray, f: np.ndarray) -> tuple[float, float]:
    """Value and time of the maximum of f, refined by a parabola through the highest frame and its neighbours."""
    k = int(np.nanargmax(f))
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


def pulse_arrived(series) -> bool:
    """Whether a pulse reached the right wall: the peak force exceeds 1e-6 E0 / R1.

    E0 / R1 (about 0.08 N for the paper's beads) is the force scale of the
    impact; the contacts of t = 0 carry forces of rounding size (1e-15 N)
    before the pulse arrives.
    """
    force, _ = peak_transmitted_force(series)
    return math.isfinite(force) and force > 1e-6 * impact_energy(series) / series.scene.r1_m


def primary_window(series) -> np.ndarray:
    """Boolean mask of the frames of the primary pulse (up to the peak transmitted force)."""
    _, t_peak = peak_transmitted_force(series)
    if not pulse_arrived(series):  # no right wall, or the pulse has not reached it
        return np.ones(series.n_frames, dtype=bool)
    return series.tau <= t_peak


def chain_columns(series, chain: int) -> list[int]:
    """Columns of the beads of ``chain`` (1-based index order)."""
    scene = series.scene
    n = scene.beads_per_chain if chain in (CHAIN_EXCITED, CHAIN_ABSORBING) else \
        sum(1 for b in scene.beads if b.chain == chain)
    return [scene.bead_position(chain, i) for i in range(1, n + 1)]


def primary_peaks(series, chain: int) -> np.ndarray:
    """Peak vx / V0 of each bead of ``chain`` during the primary pulse (index order)."""
    window = primary_window(series)
    return series.vx[window][:, chain_columns(series, chain)].max(axis=0) / series.v0_m_s


def equipartition_bead(series, rtol: float = EQUIPARTITION_RTOL) -> int | None:
    """First bead index i >= 2 where both chains' primary peaks agree within ``rtol``
    (|p1 - p2| <= rtol * max(p1, p2)) and both are heavy; None for one chain or no agreement."""
    scene = series.scene
    if scene.chains != 2:
        return None
    p1, p2 = primary_peaks(series, CHAIN_EXCITED), primary_peaks(series, CHAIN_ABSORBING)
    for i in range(1, len(p1)):
        heavy = scene.beads[scene.bead_position(CHAIN_EXCITED, i + 1)].kind == scene.reference_kind
        if heavy and abs(p1[i] - p2[i]) <= rtol * max(p1[i], p2[i]):
            return i + 1
    return None


def energy_drift(series) -> float:
    """max |E(t) / E(0) - 1| of the scene's total energy."""
    e = series.total_energy
    return float(np.max(np.abs(e / e[0] - 1.0)))


def equipartition_crossing(series) -> float:
    """Fractional bead index where the excited chain's primary peak first falls to the absorbing chain's.

    Linear interpolation of p1 - p2 between the two beads where it changes
    sign; nan for one chain or if the peaks never cross.
    """
    if series.scene.chains != 2:
        return math.nan
    d = primary_peaks(series, CHAIN_EXCITED) - primary_peaks(series, CHAIN_ABSORBING)
    for i in range(1, len(d)):
        if d[i - 1] > 0 >= d[i]:
            return float(i + d[i - 1] / (d[i - 1] - d[i]))   # 1-based: bead i at d[i-1], bead i+1 at d[i]
    return math.nan


def impact_energy(series) -> float:
    """E0 = 1/2 m V0^2 of the struck bead (J)."""
    return float(series.kinetic_energy[0].sum())


def bead_contact_energy(series, column: int, network=None) -> np.ndarray:
    """Whole Hertz energy (J) of every contact of one bead, walls included, per frame."""
    from .contacts import build_network

    net = network or build_network(series.scene)
    pairs = (net.pair_i == column) | (net.pair_j == column)
    walls = net.wall_bead == column
    return series.pair_energy[:, pairs].sum(axis=1) + series.wall_energy[:, walls].sum(axis=1)


def end_energies(series) -> dict[str, np.ndarray]:
    """Energy series (J) of the excited chain's first and last beads: kinetic, and kinetic plus contact energy."""
    from .contacts import build_network

    first = series.bead(CHAIN_EXCITED, 1)
    last = series.bead(CHAIN_EXCITED, series.scene.beads_per_chain)
    net = build_network(series.scene)
    return {
        "first_kinetic": series.kinetic_energy[:, first],
        "first_total": series.kinetic_energy[:, first] + bead_contact_energy(series, first, net),
        "last_kinetic": series.kinetic_energy[:, last],
        "last_total": series.kinetic_energy[:, last] + bead_contact_energy(series, last, net),
    }


def energy_attenuation(series) -> dict[str, float]:
    """1 - max E_last / E0 under both definitions (kinetic; kinetic plus contact energy)."""
    e0 = impact_energy(series)
    e = end_energies(series)
    return {"kinetic": float(1.0 - e["last_kinetic"].max() / e0),
            "total": float(1.0 - e["last_total"].max() / e0)}


def chain_energy_share(series) -> dict[int, np.ndarray]:
    """Share of the scene's energy held by each chain (1, 2, 3) per frame (bead-attributed energies)."""
    per_bead = series.kinetic_energy + series.potential_energy
    total = per_bead.sum(axis=1)
    chains = np.array([b.chain for b in series.scene.beads])
    return {c: per_bead[:, chains == c].sum(axis=1) / total
            for c in (CHAIN_EXCITED, CHAIN_ABSORBING, CHAIN_COUPLING) if (chains == c).any()}


def transverse_reach(series) -> np.ndarray:
    """max |vy| / V0 of each excited-chain bead during the primary pulse (index order)."""
    window = primary_window(series)
    return np.abs(series.vy[window][:, chain_columns(series, CHAIN_EXCITED)]).max(axis=0) / series.v0_m_s


@dataclass(frozen=True)
class Summary:
    """The analysis quantities of one series (SI and tau)."""

    scene: str
    engine: str
    peak_force_n: float
    peak_force_tau: float
    equipartition_bead: int | None
    equipartition_rtol: float
    equipartition_crossing: float  # fractional bead index where the chains' primary peaks cross
    attenuation_kinetic: float
    attenuation_total: float
    final_share_excited: float
    final_share_absorbing: float
    final_share_coupling: float
    vy_near_over_far: float       # mean max|vy| of beads 2-5 over that of the last 5 beads, primary pulse (nan in 1D)
    energy_drift: float

    def as_dict(self) -> dict:
        """The fields; quantities that do not apply to the scene (nan) are None, so the dict is valid JSON."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}

    def text(self) -> str:
        eq = (f"bead {self.equipartition_bead}" if self.equipartition_bead is not None
              else "none (one chain, or the chains' peaks never agree)")
        rows = [
            ("peak transmitted force", f"{self.peak_force_n:.4g} N at tau = {self.peak_force_tau:.4g}"),
            (f"equipartition (peaks within {self.equipartition_rtol:.0%})", eq),
            ("chains' primary peaks cross at bead", f"{self.equipartition_crossing:.2f}"),
            ("energy attenuation at the excited chain's end",
             f"{self.attenuation_kinetic:.1%} (kinetic), {self.attenuation_total:.1%} (kinetic + contact)"),
            ("final energy share", f"excited {self.final_share_excited:.3f}, absorbing "
                                   f"{self.final_share_absorbing:.3f}, coupling {self.final_share_coupling:.3f}"),
            ("S-wave reach: max|vy| beads 2-5 / last 5", f"{self.vy_near_over_far:.3g}"),
            ("energy drift max |E/E0 - 1|", f"{self.energy_drift:.2e}"),
        ]
        width = max(len(k) for k, _ in rows)
        return "\n".join([f"{self.scene} ({self.engine})"] + [f"  {k:<{width}}  {v}" for k, v in rows])


def _ratio(a: float, b: float) -> float:
    """a / b, inf for a > 0 = b, nan for 0 / 0 or missing values."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    return a / b if b > 0 else (math.inf if a > 0 else math.nan)


def summarize(series, rtol: float = EQUIPARTITION_RTOL) -> Summary:
    """All analysis quantities of ``series``."""
    force, when = peak_transmitted_force(series)
    att = energy_attenuation(series)
    share = chain_energy_share(series)
    reach = transverse_reach(series)
    far = reach[-5:].mean() if series.scene.chains == 2 else math.nan
    return Summary(
        scene=series.scene.name, engine=series.engine, peak_force_n=force, peak_force_tau=when,
        equipartition_bead=equipartition_bead(series, rtol), equipartition_rtol=rtol,
        equipartition_crossing=equipartition_crossing(series),
        attenuation_kinetic=att["kinetic"], attenuation_total=att["total"],
        final_share_excited=float(share[CHAIN_EXCITED][-1]),
        final_share_absorbing=float(share.get(CHAIN_ABSORBING, np.zeros(1))[-1]),
        final_share_coupling=float(share.get(CHAIN_COUPLING, np.zeros(1))[-1]),
        vy_near_over_far=_ratio(float(reach[1:5].mean()), far),
        energy_drift=energy_drift(series))

"""The summary of a series: every quantity of :mod:`quantities` in one record (``granlmp summary``)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from . import EQUIPARTITION_RTOL
from . import quantities as q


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
    dissipated_fraction: float = math.nan   # energy the damping took by the end, of E0 (nan: elastic contacts)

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
        ]
        if math.isfinite(self.dissipated_fraction):
            rows += [("dissipated by the end", f"{self.dissipated_fraction:.1%} of E0"),
                     ("energy balance max |(E + dissipated)/E0 - 1|", f"{self.energy_drift:.2e}")]
        else:
            rows.append(("energy drift max |E/E0 - 1|", f"{self.energy_drift:.2e}"))
        width = max(len(k) for k, _ in rows)
        return "\n".join([f"{self.scene} ({self.engine})"] + [f"  {k:<{width}}  {v}" for k, v in rows])


def ratio(a: float, b: float) -> float:
    """a / b, inf for a > 0 = b, nan for 0 / 0 or missing values."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    return a / b if b > 0 else (math.inf if a > 0 else math.nan)


def summarize(series, rtol: float = EQUIPARTITION_RTOL) -> Summary:
    """All analysis quantities of ``series``."""
    force, when = q.peak_transmitted_force(series)
    att = q.energy_attenuation(series)
    share = q.chain_energy_share(series)
    reach = q.transverse_reach(series)
    other = q.other_chain(series)
    # S waves run between chains: a single chain has none, and no ratio
    far = reach[-5:].mean() if other is not None else math.nan
    coupling = q.coupling_groups(series)
    return Summary(
        scene=series.scene.name, engine=series.engine, peak_force_n=force, peak_force_tau=when,
        equipartition_bead=q.equipartition_bead(series, rtol), equipartition_rtol=rtol,
        equipartition_crossing=q.equipartition_crossing(series),
        attenuation_kinetic=att["kinetic"], attenuation_total=att["total"],
        final_share_excited=float(share[q.struck_chain(series)][-1]),
        final_share_absorbing=float(sum(share[c][-1] for c in q.other_chains(series) if c in share)),
        final_share_coupling=float(sum(share[c][-1] for c in coupling)) if coupling else 0.0,
        vy_near_over_far=ratio(float(reach[1:5].mean()), far),
        energy_drift=q.energy_drift(series),
        dissipated_fraction=(float(series.dissipated_energy[-1] / series.balance_energy[0])
                             if series.dissipated_energy is not None else math.nan))

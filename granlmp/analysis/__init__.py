"""The analysis layer: what a series says, in numbers.

    quantities  peak transmitted force, equipartition, attenuation, energy shares, S-wave reach
    summary     Summary: all of them in one record (granlmp summary)
    compare     Comparison: one series against another (DEM against reference, two timesteps)

It reads series; it draws nothing and writes nothing.
"""

from .compare import Comparison, common_frames, compare, parse_beads
from .quantities import (EQUIPARTITION_RTOL, bead_contact_energy, chain_columns, chain_energy_share, coupling_groups,
                         end_beads, end_energies, energy_attenuation, energy_drift, equipartition_bead,
                         equipartition_crossing, impact_energy, other_chain, peak_transmitted_force, primary_peaks,
                         primary_window, pulse_arrived, refined_peak, struck_chain, transverse_reach)
from .summary import Summary, summarize

__all__ = ["Comparison", "common_frames", "compare", "parse_beads", "EQUIPARTITION_RTOL", "bead_contact_energy",
           "chain_columns", "chain_energy_share", "coupling_groups", "end_beads", "other_chain", "struck_chain",
           "end_energies", "energy_attenuation", "energy_drift", "equipartition_bead", "equipartition_crossing",
           "impact_energy", "peak_transmitted_force", "primary_peaks", "primary_window", "pulse_arrived",
           "refined_peak", "transverse_reach", "Summary", "summarize"]

"""The plots layer: figures of series, of comparisons and of studies (matplotlib, no display needed).

    common    units of the axes (the paper's or SI), atomic saving, chain names
    series    the paper's figures of one series (velocities, space-time maps, end energies, shares)
    compare   two series of one scene overlaid (DEM against reference)
    studies   work-precision (granlmp bench) and stability maps (granlmp stress)
    sweep     a sweep's metric against its parameters

It draws; the numbers it marks come from granlmp.analysis.
"""

from .common import FORMATS
from .compare import overlay
from .series import (SPACE_TIME_QUANTITIES, STANDARD_FIGURES, end_energies, energy_share, equipartition, plot_series,
                     space_time, transmitted_forces, transverse_reach, velocities)

__all__ = ["FORMATS", "overlay", "SPACE_TIME_QUANTITIES", "STANDARD_FIGURES", "end_energies", "energy_share",
           "equipartition", "plot_series", "space_time", "transmitted_forces", "transverse_reach", "velocities"]

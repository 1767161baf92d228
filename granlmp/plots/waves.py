"""The figure of a wave analysis (granlmp/analysis/waves.py): where and when the leading pulse peaks, how it
decays, how wide it is, chain by chain.

Three panels: the leading peak's time against distance, with the fitted speed's line; the leading peak velocity
against distance on log axes, with the exponential and power-law fits over the fitted beads; the pulse's
half-height width in bead diameters, with Nesterenko's continuum value. Numbers come from the analysis.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis.waves import CONTINUUM_FWHM_DIAMETERS
from .common import pyplot, save


def waves_figure(waves, path) -> Path:
    """Draw ``waves`` (a granlmp.analysis.waves.Waves) into ``path``."""
    plt = pyplot()
    fig, (ax_t, ax_v, ax_w) = plt.subplots(1, 3, figsize=(14.0, 4.4), constrained_layout=True)
    root = math.sqrt(waves.zeta)
    for n, (chain, w) in enumerate(waves.chains.items()):
        color, ok = f"C{n}", np.isfinite(w.peak_tau)
        d_mm = w.distance_m * 1e3
        ax_t.plot(d_mm[ok], w.peak_tau[ok], "o", ms=3, color=color, label=f"chain {chain}")
        positive = ok & (w.peak_v0 > 0) & (w.distance_m > 0)
        ax_v.loglog(d_mm[positive], w.peak_v0[positive], "o", ms=3, color=color, label=f"chain {chain}")
        for st in w.fitted:
            fitted = np.isin(w.index, st.speed_fit.beads)
            x = w.distance_m[fitted]
            ax_t.plot(x * 1e3, (st.speed_fit.a + st.speed_fit.b * x) * root, "-", color=color, lw=1,
                      label=f"chain {chain}, {st.kind}: {st.speed_m_s:.4g} m/s")
            if st.exponential is not None and st.power is not None:
                ax_v.loglog(x * 1e3, np.exp(st.exponential.a + st.exponential.b * x), "-", color=color, lw=1,
                            label=f"exp, length {st.decay_length_m * 1e3:.3g} mm")
                ax_v.loglog(x * 1e3, np.exp(st.power.a + st.power.b * np.log(x)), "--", color=color, lw=1,
                            label=f"power, exponent {st.decay_exponent:.3g}")
            width = w.fwhm_tau[fitted] / root * st.speed_m_s / w.diameter_m[fitted]
            ax_w.plot(w.index[fitted], width, "o-", ms=3, lw=0.8, color=color, label=f"chain {chain}, {st.kind}")
    ax_w.axhline(CONTINUUM_FWHM_DIAMETERS, color="0.4", ls=":", lw=1, label="Nesterenko's continuum wave")
    ax_t.set(xlabel="distance from the struck bead (mm)", ylabel=r"leading peak's time $\tau$",
             title="arrival of the leading peak")
    ax_v.set(xlabel="distance from the struck bead (mm)", ylabel=r"leading peak velocity / $V_0$",
             title="decay of the leading pulse")
    ax_w.set(xlabel="bead index", ylabel="width at half height (bead diameters)", title="width of the leading pulse")
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for axis in (ax_v.xaxis, ax_v.yaxis):   # numbers within each decade labelled (a pulse decays by less than one)
        axis.set_minor_formatter(NullFormatter())
        axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0) if axis is ax_v.xaxis else
                                          (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)))
        axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    for ax in (ax_t, ax_v, ax_w):
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(f"{waves.scene} ({waves.engine}): the leading pulse, V0 = {waves.v0_m_s:.4g} m/s", fontsize=10)
    return save(fig, path)

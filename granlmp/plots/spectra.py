"""Figures of frequencies: a series' spectrum (granlmp/analysis/spectra.py) and a precompressed scene's linear
modes (granlmp/physics/linear.py): the density of states and, for a periodic chain, its Bloch bands and gaps.

Frequencies in kHz. Where the scene's linear analysis is known, the spectrum marks its band edges, so that a
driven or struck run's content can be set against what the chain passes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .common import pyplot, save


def spectrum_figure(spectrum, path, *, edges_hz=(), title: str = "") -> Path:
    """|X(f)| of ``spectrum`` on a log scale, with vertical lines at ``edges_hz`` (band edges, a cutoff)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4.2), constrained_layout=True)
    f = spectrum.frequency_hz[1:] / 1e3
    m = spectrum.magnitude[1:]
    ax.semilogy(f, np.where(m > 0, m, np.nan), lw=1.0, color="C0", label=spectrum.what)
    for n, edge in enumerate(edges_hz):
        ax.axvline(edge / 1e3, color="C3", ls="--", lw=0.8, label="band edges (linear modes)" if n == 0 else None)
    ax.set_xlabel("frequency (kHz)")
    ax.set_ylabel(f"|X(f)| ({spectrum.unit})")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title or f"spectrum of {spectrum.what}", fontsize=10)
    return save(fig, path)


def modes_figure(modes, path, *, dispersion=None, title: str = "") -> Path:
    """The density of states of ``modes`` and, with ``dispersion``, the Bloch bands with their gaps shaded."""
    plt = pyplot()
    panels = 2 if dispersion is not None else 1
    fig, axes = plt.subplots(1, panels, figsize=(5.5 * panels + 1.0, 4.4), squeeze=False, constrained_layout=True)
    ax = axes[0, 0]
    centres, density = modes.density_of_states()
    ax.bar(centres / (2e3 * math.pi), density * 2e3 * math.pi, width=np.diff(centres[:2]).item() / (2e3 * math.pi)
           if len(centres) > 1 else 1.0, color="C0", alpha=0.8)
    ax.set_xlabel("frequency (kHz)")
    ax.set_ylabel("modes per kHz")
    unstable = int((modes.omega < 0).sum())
    ax.set_title(f"density of states: {len(modes.omega)} modes" + (f", {unstable} unstable" if unstable else ""),
                 fontsize=9)
    if dispersion is not None:
        ax = axes[0, 1]
        for band in range(dispersion.omega.shape[1]):
            ax.plot(dispersion.q / math.pi, dispersion.omega[:, band] / (2e3 * math.pi), color=f"C{band}", lw=1.2)
        for low, high in dispersion.gaps:
            ax.axhspan(low / (2e3 * math.pi), high / (2e3 * math.pi), color="0.85", label="band gap")
            axes[0, 0].axvspan(low / (2e3 * math.pi), high / (2e3 * math.pi), color="0.85")
        ax.set_xlabel(r"wavenumber $q a_{cell} / \pi$")
        ax.set_ylabel("frequency (kHz)")
        ax.set_title(f"Bloch bands of the cell {'-'.join(dispersion.kinds)}", fontsize=9)
        if dispersion.gaps:
            ax.legend(fontsize=8)
    for a in axes[0]:
        a.grid(alpha=0.3)
    fig.suptitle(title or "linear modes about the static state", fontsize=10)
    return save(fig, path)

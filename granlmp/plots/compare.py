"""Two series of one scene on one figure: DEM against the reference solver, or two timesteps."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.comparison import common_frames
from .common import pyplot, save, scales, v_label


def overlay(a, b, beads: list[tuple[int, int]], path, label_a: str = "A", label_b: str = "B",
            *, si: bool = False) -> Path:
    """vx and vy of the chosen beads, A solid and B dashed, with |v_A - v_B| below (log scale)."""
    plt = pyplot()
    ia, ib = common_frames(a, b)
    sc = scales(a, si)
    t = sc.t[ia]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True, constrained_layout=True)
    for n, (chain, index) in enumerate(beads):
        col = a.bead(chain, index)
        c = f"C{n % 10}"
        label = f"chain {chain} bead {index}"
        axes[0].plot(t, a.vx[ia, col] / sc.v_unit, color=c, lw=1.2, label=f"{label} ({label_a})")
        axes[0].plot(t, b.vx[ib, col] / sc.v_unit, color=c, lw=1.2, ls="--", label=f"{label} ({label_b})")
        axes[1].plot(t, a.vy[ia, col] / sc.v_unit, color=c, lw=1.2)
        axes[1].plot(t, b.vy[ib, col] / sc.v_unit, color=c, lw=1.2, ls="--")
        dv = np.hypot(a.vx[ia, col] - b.vx[ib, col], a.vy[ia, col] - b.vy[ib, col]) / sc.v_unit
        axes[2].semilogy(t, np.maximum(dv, 1e-16 * (1.0 if not si else a.v0_m_s)), color=c, lw=1.0)
    axes[0].set_ylabel(v_label(sc, "x"))
    axes[1].set_ylabel(v_label(sc, "y"))
    axes[2].set_ylabel(r"$|v_A - v_B| / V_0$" if not si else r"$|v_A - v_B|$ (m/s)")
    axes[2].set_xlabel(sc.t_label)
    axes[0].legend(fontsize=7, ncol=2, loc="upper right")
    axes[0].set_title(f"{a.scene.name}: {label_a} ({a.engine}, solid) vs {label_b} ({b.engine}, dashed)",
                      fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
    return save(fig, path)

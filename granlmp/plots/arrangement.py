"""The arrangement of a scene, drawn to scale: beads by kind and role, walls, the impact, the load.

:func:`layout` draws what a scene file describes, so that a layout can be checked by eye before (or after)
it runs: every bead as a circle of its radius (coloured by kind, outlined by role: coupling beads dashed,
strikers thick), the walls as thick lines, the struck beads' (or the striker's) velocities as arrows and a
precompression's force as arrows at the chains' first beads. Lengths in mm.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.layouts import ROLE_COUPLING, ROLE_STRIKER
from ..physics.prepared import as_prepared
from .common import pyplot, save


def layout(scene, path, *, title: str | None = None) -> Path:
    """Draw ``scene`` (a Scene, PreparedScene or a Series' prepared scene) into ``path``."""
    plt = pyplot()
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    p = as_prepared(getattr(scene, "prepared", scene))
    mm = 1e3
    pos, radius = p.position * mm, p.radius * mm
    lo, hi = (pos - radius[:, None]).min(axis=0), (pos + radius[:, None]).max(axis=0)
    span = hi - lo
    width = float(np.clip(0.3 * span[0] / max(radius.max(), 1e-12), 8.0, 18.0))
    height = float(np.clip(width * span[1] / max(span[0], 1e-12) + 2.0, 3.0, 12.0))
    fig, ax = plt.subplots(figsize=(width, height), constrained_layout=True)
    kinds = sorted({b.kind for b in p.beads})
    colour = {k: f"C{n % 10}" for n, k in enumerate(kinds)}
    for role, style in ((None, {"linewidth": 0.6, "linestyle": "-"}), (ROLE_COUPLING, {"linewidth": 0.6, "linestyle": "--"}),
                        (ROLE_STRIKER, {"linewidth": 2.0, "linestyle": "-"})):
        members = [n for n, b in enumerate(p.beads)
                   if (b.role == role if role else b.role not in (ROLE_COUPLING, ROLE_STRIKER))]
        if not members:
            continue
        patches = [Circle(tuple(pos[n]), radius[n]) for n in members]
        ax.add_collection(PatchCollection(patches, facecolors=[colour[p.beads[n].kind] for n in members],
                                          edgecolors="black", alpha=0.75, **style))
    for k in kinds:
        ax.scatter([], [], s=60, color=colour[k], label=k)
    draw_walls(ax, p, lo, hi, mm)
    scale = 2.5 * radius.max()
    velocity = p.initial_velocity_v0
    for n in p.moving_beads:
        ax.annotate("", xy=tuple(pos[n] + scale * velocity[n]), xytext=tuple(pos[n]),
                    arrowprops={"arrowstyle": "->", "color": "crimson", "linewidth": 2.0})
    ax.plot([], [], color="crimson", linewidth=2.0, label=f"impact, V0 = {p.scene.v0_m_s:.3g} m/s")
    if p.load is not None:
        for n in np.flatnonzero(np.any(p.load != 0.0, axis=1)):
            ax.annotate("", xy=tuple(pos[n] - [radius[n], 0.0]), xytext=tuple(pos[n] - [radius[n] + scale, 0.0]),
                        arrowprops={"arrowstyle": "-|>", "color": "navy", "linewidth": 1.5})
        ax.plot([], [], color="navy", linewidth=1.5,
                label=f"precompression F0 = {p.scene.precompression.force_n:g} N per chain")
    ax.set_aspect("equal")
    pad = 1.5 * radius.max()
    ax.set_xlim(lo[0] - pad - (scale if p.load is not None else 0.0), hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    n_chain = len(p.chain_numbers)
    ax.set_title(title or f"{p.scene.name}: {p.n_beads} beads in {n_chain} chain(s), {p.network.n_pairs} contacts, "
                          f"walls: {', '.join(p.scene.walls) or 'none'}", fontsize=10)
    fig.legend(fontsize=8, loc="outside lower center", ncol=6, frameon=False)
    return save(fig, path)


def draw_walls(ax, p, lo, hi, mm) -> None:
    """Each wall as a thick grey line across the beads' extent, its name beside it."""
    for wall in p.walls:
        at = wall.position_m * mm
        if wall.axis == "x":
            ax.plot([at, at], [lo[1], hi[1]], color="dimgray", linewidth=4, solid_capstyle="butt")
        else:
            ax.plot([lo[0], hi[0]], [at, at], color="dimgray", linewidth=4, solid_capstyle="butt")
    if p.walls:
        ax.plot([], [], color="dimgray", linewidth=4, label="walls")

"""Figures of contact forces: what the scene's sensor beads read, beside the two contact forces they average.

:func:`sensor_forces` draws, per sensor (granlmp/model/sensors.py), its force (the mean of its bead's two
contact forces along its chain) and, thin, the two contact forces themselves, its peak marked: the difference
an embedded-sensor experiment has to account for is there to be seen. Numbers come from granlmp.analysis.
"""

from __future__ import annotations

from pathlib import Path

from .. import analysis
from ..errors import GranlmpError
from ..model import units
from .common import pyplot, save, scales, title


def sensor_forces(series, path, *, si: bool = False) -> Path:
    """One panel per sensor: its force and its two contact forces (N) against time."""
    sensors = series.scene.sensors
    if not sensors:
        raise GranlmpError(f"scene {series.scene.name!r} has no sensors: add [[sensors]] entries (chain, index) "
                           f"to its scene file")
    plt = pyplot()
    sc = scales(series, si)
    forces = series.sensor_force
    peaks = analysis.sensor_peaks(series)
    pairs = series.prepared.sensor_pairs
    fig, axes = plt.subplots(len(sensors), 1, figsize=(8.5, 1.2 + 2.4 * len(sensors)), sharex=True,
                             squeeze=False, constrained_layout=True)
    for ax, n, sensor in zip(axes[:, 0], range(len(sensors)), sensors):
        before, after = pairs[n]
        ax.plot(sc.t, series.pair_force[:, before], color="0.55", lw=0.8,
                label=f"contact with bead {sensor.index - 1}")
        ax.plot(sc.t, series.pair_force[:, after], color="0.55", lw=0.8, ls="--",
                label=f"contact with bead {sensor.index + 1}")
        force, when = peaks[sensor.name]
        ax.plot(sc.t, forces[:, n], color="C0", lw=1.3, label=f"sensor (their mean): peak {force:.4g} N")
        ax.plot([units.seconds_from_tau(when, series.scene.zeta) * 1e6 if si else when], [force], "o", color="C0")
        ax.set_ylabel("force (N)")
        ax.set_title(f"sensor {sensor.name}: chain {sensor.chain}, bead {sensor.index}", fontsize=9)
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(sc.t_label)
    fig.suptitle(title(series, "sensor forces (compression positive)"), fontsize=10)
    return save(fig, path)

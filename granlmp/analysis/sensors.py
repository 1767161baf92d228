"""What the scene's sensor beads read (granlmp/model/sensors.py), from the pair forces of a series.

A sensor's force is the mean of the normal forces of its bead's two contacts along its chain (the pairs
``prepared.sensor_pairs`` names; granlmp/physics/forces.py: sensor_forces), in N, positive in compression:
what a force sensor embedded in that bead measures. It is not either contact's force: as a solitary wave
passes, the two contacts peak one after the other, and the mean peaks lower (0.70 of a contact's peak in a
monatomic chain: tests/test_sweep.py measures it).
"""

from __future__ import annotations

from .quantities import refined_peak


def sensor_peaks(series) -> dict[str, tuple[float, float]]:
    """{sensor name: (its peak force in N, the peak's time in tau)}, the peak refined between frames."""
    forces = series.sensor_force
    return {s.name: refined_peak(series.tau, forces[:, n]) for n, s in enumerate(series.scene.sensors)}

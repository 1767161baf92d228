"""Driven beads: each drive's force in time, the energy the drives can put in, and the work they did.

The signals are those of granlmp/model/drives.py; :func:`signal_force_n` evaluates one (N at times in s), for
both engines: the reference solver samples it (the compiled kernels read it at every half step,
granlmp/engines/reference/kernels.py; DOP853's right-hand side evaluates it where it is called), and LAMMPS
evaluates the same formula (granlmp/engines/lammps/drives.py, held equal to this one by the tests).

A driven scene's energy is not its impact's: E(t) = E_impact + W(t), W the work the drives did, which the series
carry. Before a run, W is bounded (:func:`energy_bound_j`): a drive of force F(t) on a bead of mass m puts in
power F v <= |F| sqrt(2 E / m) (its kinetic energy is at most E), so sqrt(E) grows at most by |F| / sqrt(2 m) and
E(t) <= (sqrt(E_impact) + sum over drives of I / sqrt(2 m))^2, I = integral of |F| dt (:func:`impulse_bound_n_s`).
It needs the scene's energy past its start to be its kinetic energy and more: so it is for contacts and walls that
store energy >= 0 (Hertz's do; damping takes energy), and for a precompressed scene, whose energies are measured
from its static state, as long as that state is the minimum of its potential the motion stays near (a 1D chain's
is convex; a 2D packing's only near it). It is what the in-run guards, the box and the neighbour checks use; a
pushed free mass reaches it.

This module computes; the drives' descriptions and their checks of input are the model's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError, SettingsError
from ..model.drives import Signal


def signal_force_n(signal: Signal, t_s) -> np.ndarray:
    """The force (N) of ``signal`` at the times ``t_s`` (s, any shape): zero before its start and from its end on."""
    t = np.asarray(t_s, dtype=float)
    s = t - signal.start_s
    on = (s >= 0.0) & (s < signal.length_s)
    two_pi = 2.0 * math.pi
    if signal.kind == "table":
        f = np.interp(s, np.asarray(signal.times_s), np.asarray(signal.forces_n))
        return np.where((s >= signal.times_s[0]) & on, f, 0.0)
    if signal.kind == "harmonic":
        f = np.sin(two_pi * signal.frequency_hz * s)
    elif signal.kind == "tone_burst":
        f = np.sin(two_pi * signal.frequency_hz * s) * (0.5 - 0.5 * np.cos(two_pi * signal.frequency_hz * s
                                                                          / signal.cycles))
    elif signal.kind == "chirp":
        rate = (signal.end_hz - signal.start_hz) / signal.duration_s
        f = np.sin(two_pi * (signal.start_hz * s + 0.5 * rate * s * s))
    else:   # half_sine
        f = np.sin(math.pi * s / signal.duration_s)
    return np.where(on, signal.amplitude_n * f, 0.0)


def impulse_bound_n_s(signal: Signal) -> float:
    """An upper bound of the integral of |F| dt over the signal (N s): amplitude x length for the sines (the
    Hann window's mean, 1/2, for a tone burst; 2/pi for the one half-sine), each row's segment for a table."""
    a = signal.amplitude_n
    if signal.kind in ("harmonic", "chirp"):
        return a * signal.length_s
    if signal.kind == "tone_burst":
        return 0.5 * a * signal.length_s
    if signal.kind == "half_sine":
        return 2.0 / math.pi * a * signal.length_s
    t, f = np.asarray(signal.times_s), np.abs(np.asarray(signal.forces_n))
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


@dataclass(frozen=True)
class SceneDrives:
    """A scene's drives resolved to its beads: ``bead`` (n_d,) positions in the prepared scene's beads,
    ``direction`` (n_d, 2) unit vectors, the ``signals`` and ``names``."""

    bead: np.ndarray
    direction: np.ndarray
    signals: tuple
    names: tuple

    def forces_n(self, time_s) -> np.ndarray:
        """(len(time_s), n_d) N: each drive's force (along its direction) at the times ``time_s`` (s)."""
        t = np.atleast_1d(np.asarray(time_s, dtype=float))
        return np.stack([signal_force_n(s, t) for s in self.signals], axis=1)

    def power_w(self, time_s, vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
        """(n_frames,) W: the power the drives put in, sum of F(t) d . v of the driven beads (vx, vy (n_frames,
        n_beads) m/s)."""
        along = vx[:, self.bead] * self.direction[:, 0] + vy[:, self.bead] * self.direction[:, 1]
        return (self.forces_n(time_s) * along).sum(axis=1)

    @property
    def highest_frequency_hz(self) -> float | None:
        found = [s.highest_frequency_hz for s in self.signals if s.highest_frequency_hz is not None]
        return max(found) if found else None

    @property
    def end_s(self) -> float:
        """When the last drive stops (s)."""
        return max(s.end_s for s in self.signals)


def scene_drives(scene) -> SceneDrives | None:
    """The drives of ``scene`` resolved to its beads, or None without drives; SceneError naming a drive whose
    bead the scene does not have."""
    if not scene.drives:
        return None
    beads = []
    for d in scene.drives:
        if (d.chain, d.index) not in scene.sites:
            raise SceneError(f"drive {d.name!r} names chain {d.chain}, bead {d.index}, which this scene does not have")
        beads.append(scene.sites[(d.chain, d.index)])
    return SceneDrives(bead=np.array(beads, dtype=np.int64), direction=np.array([d.direction for d in scene.drives]),
                       signals=tuple(d.signal for d in scene.drives), names=tuple(d.name for d in scene.drives))


#: A drive's largest force must exceed a precompressed scene's static residual force (the net force its static
#: state leaves on a bead, granlmp/physics/statics.py) this many times, so that the run shows the drive's motion.
RESIDUAL_MARGIN = 1e4


def check_above_residual(drives: SceneDrives | None, residual_n: float) -> None:
    """SceneError for a drive whose largest force is within RESIDUAL_MARGIN of the static residual force: the
    motion the residual sets off would be as large as the drive's (and exceed its energy bound)."""
    if drives is None:
        return
    for name, s in zip(drives.names, drives.signals):
        peak = max(abs(f) for f in s.forces_n) if s.kind == "table" else s.amplitude_n
        if peak < RESIDUAL_MARGIN * residual_n:
            raise SceneError(f"drive {name!r}: its largest force, {peak:.3g} N, is less than {RESIDUAL_MARGIN:g} "
                             f"times the force the static state leaves on a bead ({residual_n:.3g} N): the run "
                             f"would show that residual's motion as much as the drive's; drive harder")


def energy_bound_j(impact_energy_j: float, drives: SceneDrives | None, mass: np.ndarray) -> float:
    """The most energy the scene can hold at any time (J): the impact's, plus what the drives can put in (the
    module's bound)."""
    if drives is None:
        return impact_energy_j
    root = math.sqrt(impact_energy_j)
    for b, s in zip(drives.bead, drives.signals):
        root += impulse_bound_n_s(s) / math.sqrt(2.0 * mass[b])
    return root * root


def check_resolved(drives: SceneDrives | None, frame_every_s: float, end_s: float) -> None:
    """SettingsError if a drive's signal carries a frequency above what the frames resolve (their Nyquist
    frequency, 1 / (2 x the frame interval)): its spectrum could not be read from them; or if it starts only after
    the run's end ``end_s`` (s)."""
    if drives is None:
        return
    nyquist = 0.5 / frame_every_s
    for name, s in zip(drives.names, drives.signals):
        if s.start_s >= end_s:
            raise SettingsError(f"drive {name!r} starts at {s.start_s:.4g} s, after the run ends ({end_s:.4g} s): it "
                                f"would do nothing; a longer run (tau_end) or an earlier start_s")
        f = s.highest_frequency_hz
        if f is not None and f > nyquist:
            raise SettingsError(f"drive {name!r}: its {s.kind} reaches {f:.4g} Hz, above the {nyquist:.4g} Hz the "
                                f"frames resolve (a frame every {frame_every_s:.3g} s); store frames at least every "
                                f"{0.5 / f:.3g} s (a smaller frame_every_tau)")

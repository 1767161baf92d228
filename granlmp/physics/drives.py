"""Driven beads and moved walls: each drive's signal in time, the energy the drives can put in, and their work.

The signals are those of granlmp/model/drives.py; :func:`signal_value` evaluates one (a force in N or a wall's
displacement in m at times in s) and :func:`signal_rate` its rate, for both engines: the reference solver samples
them (the compiled kernels read them at every half step, granlmp/engines/reference/kernels.py; DOP853's
right-hand side evaluates them where it is called), and LAMMPS evaluates the same formulas
(granlmp/engines/lammps/drives.py, held equal to these by the tests).

A driven scene's energy is not its impact's: E(t) = E_impact + W(t), W the work the drives and the moved walls
did, which the series carry. Before a run, W is bounded (:func:`energy_bound_j`): a drive of force F(t) on a bead
of mass m puts in power F v <= |F| sqrt(2 E / m) (its kinetic energy is at most E), so sqrt(E) grows at most by
|F| / sqrt(2 m), and E(t) <= (sqrt(E_impact) + sum over drives of I / sqrt(2 m))^2, I = integral of |F| dt
(:func:`impulse_bound_n_s`). A wall moving at u'(t) puts in power F_w u', and each of its Hertz contacts, at
overlap delta0 + x (delta0 its overlap at t = 0), holds x <= (5 E / 2 k)^(2/5) (its energy past delta0 is at least
2/5 k x^(5/2), Hertz's force being convex, and at most E), so its force is at most k (delta0 + x_max(E))^(3/2):
with walls, E stays below the largest root of E = E_impact + sum I sqrt(2 E / m) + sum over walls of their
travel (:func:`travel_bound_m`) x sum of F_max(E) over their contacts (:func:`largest_root`). It needs the scene's energy past its start to be its
kinetic energy and more: so it is for contacts and walls that store energy >= 0 (Hertz's do; damping takes energy
from the contacts' relative motion, though a damped moving wall's damping force also does work, which the bound
leaves out), and for a precompressed scene, whose energies are measured from its static state, as long as that
state is the minimum of its potential the motion stays near (a 1D chain's is convex; a 2D packing's only near it).
It is what the in-run guards, the box and the neighbour checks use; a pushed free mass reaches it.

This module computes; the drives' descriptions and their checks of input are the model's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError, SettingsError
from ..model.drives import Signal


def _shape(signal: Signal, s: np.ndarray) -> np.ndarray:
    """The signal's shape (its value over its amplitude) at s = t - start_s, for 0 <= s < length."""
    two_pi = 2.0 * math.pi
    if signal.kind == "harmonic":
        return np.sin(two_pi * signal.frequency_hz * s)
    if signal.kind == "tone_burst":
        return np.sin(two_pi * signal.frequency_hz * s) * (0.5 - 0.5 * np.cos(two_pi * signal.frequency_hz * s
                                                                             / signal.cycles))
    if signal.kind == "chirp":
        rate = (signal.end_hz - signal.start_hz) / signal.duration_s
        return np.sin(two_pi * (signal.start_hz * s + 0.5 * rate * s * s))
    if signal.kind == "ramp":
        return s
    return np.sin(math.pi * s / signal.duration_s)   # half_sine


def _shape_rate(signal: Signal, s: np.ndarray) -> np.ndarray:
    """d(shape)/ds at s, for 0 <= s < length (a table's: its segments' slopes)."""
    two_pi = 2.0 * math.pi
    if signal.kind == "harmonic":
        return two_pi * signal.frequency_hz * np.cos(two_pi * signal.frequency_hz * s)
    if signal.kind == "tone_burst":
        w = two_pi * signal.frequency_hz
        return (w * np.cos(w * s) * (0.5 - 0.5 * np.cos(w * s / signal.cycles))
                + np.sin(w * s) * 0.5 * w / signal.cycles * np.sin(w * s / signal.cycles))
    if signal.kind == "chirp":
        rate = (signal.end_hz - signal.start_hz) / signal.duration_s
        return two_pi * (signal.start_hz + rate * s) * np.cos(two_pi * (signal.start_hz * s + 0.5 * rate * s * s))
    if signal.kind == "ramp":
        return np.ones_like(s)
    return math.pi / signal.duration_s * np.cos(math.pi * s / signal.duration_s)   # half_sine


def signal_value(signal: Signal, t_s) -> np.ndarray:
    """The value of ``signal`` (a force in N, or a displacement in m) at the times ``t_s`` (s, any shape): zero
    before its start; from its end on, a force is zero and a displacement stays at its last value."""
    t = np.asarray(t_s, dtype=float)
    s = t - signal.start_s
    if signal.unit == "m":   # held at the end: the value at the end, for every time from it on
        s = np.minimum(s, signal.length_s)
        on = s >= 0.0
    else:
        on = (s >= 0.0) & (s < signal.length_s)
    if signal.kind == "table":
        f = np.interp(s, np.asarray(signal.times_s), np.asarray(signal.values))
        return np.where((s >= signal.times_s[0]) & on, f, 0.0)
    return np.where(on, signal.amplitude * _shape(signal, s), 0.0)


def signal_rate(signal: Signal, t_s) -> np.ndarray:
    """d(value)/dt of ``signal`` at the times ``t_s`` (s): zero outside its span (a table's: the slope of the
    segment a time falls in, the later one at a row)."""
    t = np.asarray(t_s, dtype=float)
    s = t - signal.start_s
    on = (s >= 0.0) & (s < signal.length_s)
    if signal.kind == "table":
        times, values = np.asarray(signal.times_s), np.asarray(signal.values)
        slope = np.diff(values) / np.diff(times)
        k = np.clip(np.searchsorted(times, s, side="right") - 1, 0, len(slope) - 1)
        return np.where((s >= times[0]) & on, slope[k], 0.0)
    return np.where(on, signal.amplitude * _shape_rate(signal, np.where(on, s, 0.0)), 0.0)


def signal_force_n(signal: Signal, t_s) -> np.ndarray:
    """The force (N) of a force signal at the times ``t_s`` (s): :func:`signal_value`."""
    return signal_value(signal, t_s)


def impulse_bound_n_s(signal: Signal) -> float:
    """An upper bound of the integral of |F| dt over the signal (N s): amplitude x length for the sines (the
    Hann window's mean, 1/2, for a tone burst; 2/pi for the one half-sine), each row's segment for a table."""
    a = signal.amplitude
    if signal.kind in ("harmonic", "chirp"):
        return a * signal.length_s
    if signal.kind == "tone_burst":
        return 0.5 * a * signal.length_s
    if signal.kind == "half_sine":
        return 2.0 / math.pi * a * signal.length_s
    t, f = np.asarray(signal.times_s), np.abs(np.asarray(signal.values))
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


def fastest_rate(signal: Signal) -> float:
    """The largest |d(value)/dt| of the signal (a wall's fastest speed, m/s): A 2 pi f for a harmonic, at most
    A 2 pi f (1 + 1 / (2 cycles)) for a tone burst, A 2 pi max(f0, f1) for a chirp, A pi / D for a half-sine, the
    steepest segment of a table, a ramp's speed."""
    a = abs(signal.amplitude)
    if signal.kind == "harmonic":
        return a * 2.0 * math.pi * signal.frequency_hz
    if signal.kind == "tone_burst":
        return a * 2.0 * math.pi * signal.frequency_hz * (1.0 + 0.5 / signal.cycles)
    if signal.kind == "chirp":
        return a * 2.0 * math.pi * max(signal.start_hz, signal.end_hz)
    if signal.kind == "half_sine":
        return a * math.pi / signal.duration_s
    if signal.kind == "ramp":
        return a
    return float(np.max(np.abs(np.diff(signal.values) / np.diff(signal.times_s))))


def travel_bound_m(signal: Signal) -> float:
    """An upper bound of the distance a wall travels (the integral of |u'| dt, m): exactly 2 A for a half-sine, the
    rows' steps for a table, |speed| D for a ramp, and the fastest speed times the length for the others."""
    if signal.kind == "half_sine":
        return 2.0 * abs(signal.amplitude)
    if signal.kind == "table":
        return float(np.sum(np.abs(np.diff(signal.values))))
    return fastest_rate(signal) * signal.length_s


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
    """The bead drives of ``scene`` resolved to its beads, or None without any; SceneError naming a drive whose
    bead the scene does not have."""
    drives = scene.bead_drives
    if not drives:
        return None
    beads = []
    for d in drives:
        if (d.chain, d.index) not in scene.sites:
            raise SceneError(f"drive {d.name!r} names chain {d.chain}, bead {d.index}, which this scene does not have")
        beads.append(scene.sites[(d.chain, d.index)])
    return SceneDrives(bead=np.array(beads, dtype=np.int64), direction=np.array([d.direction for d in drives]),
                       signals=tuple(d.signal for d in drives), names=tuple(d.name for d in drives))


@dataclass(frozen=True)
class SceneWallDrives:
    """A scene's moved walls: ``wall`` (n_m,) their positions in the scene's walls, ``sign`` (n_m,) +1 or -1,
    their inward normal along their axis (a displacement u into the beads moves the plane by sign u along it),
    the ``signals`` (displacements, m) and ``names``; ``contact`` (n_w,) for each of the network's wall contacts
    the moved wall it belongs to (-1: a fixed wall)."""

    wall: np.ndarray
    sign: np.ndarray
    signals: tuple
    names: tuple
    contact: np.ndarray

    def displacements_m(self, time_s) -> np.ndarray:
        """(len(time_s), n_m) m: each moved wall's displacement into the beads at the times ``time_s`` (s)."""
        t = np.atleast_1d(np.asarray(time_s, dtype=float))
        return np.stack([signal_value(s, t) for s in self.signals], axis=1)

    def speeds_m_s(self, time_s) -> np.ndarray:
        """(len(time_s), n_m) m/s: each moved wall's speed into the beads at the times ``time_s`` (s)."""
        t = np.atleast_1d(np.asarray(time_s, dtype=float))
        return np.stack([signal_rate(s, t) for s in self.signals], axis=1)

    def contact_shift_m(self, time_s) -> np.ndarray:
        """(len(time_s), n_w) m: how much further each wall contact overlaps than at t = 0 by its wall's move (0
        for a fixed wall)."""
        u = self.displacements_m(time_s)
        return np.where(self.contact >= 0, u[:, np.maximum(self.contact, 0)], 0.0)

    def contact_speed_m_s(self, time_s) -> np.ndarray:
        """(len(time_s), n_w) m/s: the speed into the beads of each wall contact's wall (0 for a fixed wall)."""
        v = self.speeds_m_s(time_s)
        return np.where(self.contact >= 0, v[:, np.maximum(self.contact, 0)], 0.0)

    def power_w(self, time_s, wall_contact_force_n: np.ndarray) -> np.ndarray:
        """(n_frames,) W: the power the moved walls put in, their contacts' forces (n_frames, n_w, N, positive
        in compression) times their walls' speeds, at the frames' times ``time_s``."""
        return (wall_contact_force_n * self.contact_speed_m_s(time_s)).sum(axis=1)

    @property
    def end_s(self) -> float:
        """When the last wall stops (s)."""
        return max(s.end_s for s in self.signals)


def scene_wall_drives(scene, network) -> SceneWallDrives | None:
    """The wall drives of ``scene`` resolved to its walls and to the wall contacts of its contact ``network``
    (granlmp/physics/network.py), or None without any."""
    drives = scene.wall_drives
    if not drives:
        return None
    walls = list(scene.walls)
    index = np.array([walls.index(d.wall) for d in drives], dtype=np.int64)
    objects = scene.wall_objects
    sign = np.array([objects[k].inward_normal[0 if objects[k].axis == "x" else 1] for k in index])
    contact = np.full(len(network.wall_index), -1, dtype=np.int64)
    for m, k in enumerate(index):
        if not (network.wall_index == k).any():
            raise SceneError(f"drive {drives[m].name!r} moves the {drives[m].wall} wall, which touches no bead at t = 0: "
                             f"granlmp's contacts are those of t = 0, so it would push nothing; place the wall against "
                             f"the beads")
        contact[network.wall_index == k] = m
    return SceneWallDrives(wall=index, sign=sign, signals=tuple(d.signal for d in drives),
                           names=tuple(d.name for d in drives), contact=contact)


#: A drive's largest force must exceed a precompressed scene's static residual force (the net force its static
#: state leaves on a bead, granlmp/physics/statics.py) this many times, so that the run shows the drive's motion.
RESIDUAL_MARGIN = 1e4


def check_above_residual(drives: SceneDrives | None, residual_n: float) -> None:
    """SceneError for a drive whose largest force is within RESIDUAL_MARGIN of the static residual force: the
    motion the residual sets off would be as large as the drive's (and exceed its energy bound)."""
    if drives is None:
        return
    for name, s in zip(drives.names, drives.signals):
        peak = max(abs(f) for f in s.values) if s.kind == "table" else s.amplitude
        if peak < RESIDUAL_MARGIN * residual_n:
            raise SceneError(f"drive {name!r}: its largest force, {peak:.3g} N, is less than {RESIDUAL_MARGIN:g} "
                             f"times the force the static state leaves on a bead ({residual_n:.3g} N): the run "
                             f"would show that residual's motion as much as the drive's; drive harder")


def energy_bound_j(impact_energy_j: float, drives: SceneDrives | None, mass: np.ndarray,
                   walls: SceneWallDrives | None = None, wall_k: np.ndarray | None = None,
                   wall_delta0_m: np.ndarray | None = None) -> float:
    """The most energy the scene can hold at any time (J): the impact's, plus what the drives and the moved walls
    can put in (the module's bound; ``wall_k`` the Hertz coefficients of the network's wall contacts and
    ``wall_delta0_m`` their overlaps at t = 0, a precompressed scene's static ones)."""
    if drives is None and walls is None:
        return impact_energy_j   # as it is (the decks write it: a square of its root may differ in the last bit)
    if walls is None:
        root = math.sqrt(impact_energy_j)
        if drives is not None:
            for b, s in zip(drives.bead, drives.signals):
                root += impulse_bound_n_s(s) / math.sqrt(2.0 * mass[b])
        return root * root
    pushes = ([] if drives is None else
              [impulse_bound_n_s(s) * math.sqrt(2.0 / mass[b]) for b, s in zip(drives.bead, drives.signals)])
    contacts = [(travel_bound_m(s), wall_k[walls.contact == m], wall_delta0_m[walls.contact == m])
                for m, s in enumerate(walls.signals)]

    def gain(e: float) -> float:
        """The most energy put in while E stays below e: sum I sqrt(2 e / m) + sum travel x sum F_max(e)."""
        forces = sum(travel * float(np.sum(k * (d0 + (2.5 * e / k) ** 0.4) ** 1.5)) for travel, k, d0 in contacts)
        return sum(pushes) * math.sqrt(e) + forces

    return largest_root(impact_energy_j, gain)


def largest_root(e0: float, gain) -> float:
    """The largest e with e = e0 + gain(e), ``gain`` increasing and growing slower than e (the module's bound of a
    scene with moved walls: E never passes it, as E(t) <= e0 + gain(max E so far)); by bisection in log e."""
    lo = max(e0, 1e-300)
    hi = 2.0 * (e0 + gain(lo)) + 1e-300
    while e0 + gain(hi) > hi:
        lo, hi = hi, 4.0 * hi
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if e0 + gain(mid) > mid:
            lo = mid
        else:
            hi = mid
        if hi <= lo * (1.0 + 1e-12):
            break
    return hi


def check_resolved(drives, frame_every_s: float, end_s: float) -> None:
    """SettingsError if a drive's signal carries a frequency above what the frames resolve (their Nyquist
    frequency, 1 / (2 x the frame interval)): its spectrum could not be read from them; or if it starts only after
    the run's end ``end_s`` (s). ``drives``: a SceneDrives, a SceneWallDrives, None, or a tuple of them."""
    groups = drives if isinstance(drives, tuple) else (drives,)
    nyquist = 0.5 / frame_every_s
    for name, s in ((n, s) for g in groups if g is not None for n, s in zip(g.names, g.signals)):
        if s.start_s >= end_s:
            raise SettingsError(f"drive {name!r} starts at {s.start_s:.4g} s, after the run ends ({end_s:.4g} s): it "
                                f"would do nothing; a longer run (tau_end) or an earlier start_s")
        f = s.highest_frequency_hz
        if f is not None and f > nyquist:
            raise SettingsError(f"drive {name!r}: its {s.kind} reaches {f:.4g} Hz, above the {nyquist:.4g} Hz the "
                                f"frames resolve (a frame every {frame_every_s:.3g} s); store frames at least every "
                                f"{0.5 / f:.3g} s (a smaller frame_every_tau)")

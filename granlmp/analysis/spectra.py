"""The spectrum of a series: what frequencies a force or a velocity holds (``granlmp spectrum``).

A signal is one of a series' time series, named as on the command line:

    transmitted      the force on the right wall from the transmitting beads (N)
    sensor:NAME      a sensor bead's force (granlmp/model/sensors.py; N)
    bead:C:I         bead I of chain C: its velocity along the impact's direction (m/s)
    contact:C:I      the normal force between beads I and I + 1 of chain C (N)
    drive:NAME       a drive's force on its bead (granlmp/model/drives.py; N), or a moved wall's displacement (m)

Forces are taken less their value at t = 0 (a precompressed scene's static force), velocities as they are.
The spectrum is the magnitude of the discrete Fourier transform of the signal times a Hann window, scaled by
the frame interval and by 1 / (the window's mean) so that a sinusoid of amplitude A over the run reads A T / 2
at its frequency (units: the signal's times s); frequencies in Hz (also rad/s and per tau). The frames must
resolve what is asked: the highest frequency is the Nyquist frequency 1 / (2 frame interval).

A transmission spectrum (:func:`transmission`) is one signal's spectrum over another's, frequency by frequency: a
driven run's response over its drive. It takes both without a window: a window weighs a response that comes later
than its drive by another factor than the drive (by w(t + delay) / w(t)), which no ratio undoes; a drive that
starts and ends inside the run needs none, and the response's part past the run's end is what the record lacks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import GranlmpError
from ..model.drives import WallDrive


@dataclass(frozen=True)
class Spectrum:
    """|X(f)| of ``what`` (module docstring), f in Hz from 0 to the Nyquist frequency."""

    what: str
    unit: str
    frequency_hz: np.ndarray
    magnitude: np.ndarray
    zeta: float

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies, rad/s."""
        return 2.0 * math.pi * self.frequency_hz

    @property
    def omega_tau(self) -> np.ndarray:
        """Angular frequencies in the paper's units, rad per tau (omega / sqrt(zeta))."""
        return self.omega / math.sqrt(self.zeta)

    def peak(self) -> tuple[float, float]:
        """(frequency Hz, magnitude) of the largest component past f = 0."""
        k = 1 + int(np.nanargmax(self.magnitude[1:]))
        return float(self.frequency_hz[k]), float(self.magnitude[k])

    def share_above(self, frequency_hz: float) -> float:
        """The share of the spectrum's power (|X|^2 summed) at frequencies above ``frequency_hz``."""
        power = self.magnitude ** 2
        total = power.sum()
        return float(power[self.frequency_hz > frequency_hz].sum() / total) if total > 0 else math.nan


def signal(series, what: str) -> tuple[np.ndarray, str]:
    """(the signal per frame, its unit) named ``what`` (module docstring); GranlmpError, in one line, naming what
    is wrong."""
    p = series.prepared
    parts = what.split(":")
    try:
        if what == "transmitted":
            f = series.transmitted_force
            if not np.isfinite(f).all():
                raise GranlmpError(f"scene {series.scene.name!r} has no right wall: no transmitted force")
            return f - f[0], "N"
        if parts[0] == "sensor" and len(parts) == 2:
            f = series.sensor_force[:, _named(series, "sensor", series.scene.sensors, parts[1])]
            return f - f[0], "N"
        if parts[0] == "drive" and len(parts) == 2:
            scene = series.scene
            drive = scene.drives[_named(series, "drive", scene.drives, parts[1])]
            if isinstance(drive, WallDrive):   # a moved wall: its displacement
                return series.wall_displacement[:, scene.wall_drives.index(drive)], "m"
            return series.drive_force[:, scene.bead_drives.index(drive)], "N"
        if parts[0] in ("bead", "contact") and len(parts) == 3:
            chain, index = int(parts[1]), int(parts[2])
            column = p.bead_position(chain, index)
            if parts[0] == "bead":
                d = np.asarray(series.scene.excitation.direction, dtype=float)
                d = d / np.linalg.norm(d)
                return series.vx[:, column] * d[0] + series.vy[:, column] * d[1], "m/s"
            other = p.bead_position(chain, index + 1)
            n = p.network.pair_between(column, other)
            if n is None:
                raise GranlmpError(f"{p.label(column)} and {p.label(other)} are not in contact at t = 0: no "
                                   f"contact force")
            f = series.pair_force[:, n]
            return f - f[0], "N"
    except ValueError:
        pass
    except GranlmpError:
        raise
    except Exception as exc:   # a bead the scene lacks: its own one-line SceneError
        raise GranlmpError(str(exc)) from None
    raise GranlmpError(f"{what!r} is not a signal: give transmitted, sensor:NAME, bead:CHAIN:INDEX, "
                       f"contact:CHAIN:INDEX or drive:NAME")


def _named(series, kind: str, items, name: str) -> int:
    """The position of the sensor or drive called ``name`` among the scene's ``items``; GranlmpError naming them."""
    names = [item.name for item in items]
    if name not in names:
        raise GranlmpError(f"no {kind} {name!r} in scene {series.scene.name!r} ({kind}s: {', '.join(names) or 'none'})")
    return names.index(name)


def spectrum(series, what: str = "transmitted", window: bool = True) -> Spectrum:
    """The spectrum of the signal ``what`` of ``series`` (module docstring); ``window=False``: none (rectangular)."""
    x, unit = signal(series, what)
    if len(x) < 8:
        raise GranlmpError(f"the series has {len(x)} frames: too few for a spectrum (at least 8)")
    dt = float(series.time_s[1] - series.time_s[0])
    window = np.hanning(len(x)) if window else np.ones(len(x))
    # the window's mean undone: a sinusoid of amplitude A over the run's T reads A T / 2
    magnitude = np.abs(np.fft.rfft(x * window)) * dt / window.mean()
    return Spectrum(what, f"{unit} s", np.fft.rfftfreq(len(x), dt), magnitude, series.scene.zeta)


#: Where the reference's spectrum is below this share of its largest, the transmission is not defined (nan): the
#: drive put nothing there to transmit.
TRANSMISSION_FLOOR = 1e-6


def transmission(series, what: str, against: str) -> Spectrum:
    """|X_what(f)| / |X_against(f)| of ``series``, neither windowed (module docstring): e.g. a sensor's force over a
    drive's, where the drive has content (nan where its spectrum is below :data:`TRANSMISSION_FLOOR` of its
    largest); GranlmpError if ``against`` holds nothing in the run."""
    out, ref = spectrum(series, what, window=False), spectrum(series, against, window=False)
    if not ref.magnitude.max() > 0.0:
        raise GranlmpError(f"{against} is zero throughout the run: nothing to divide by (does it start after the "
                           f"run's end, tau {float(series.tau[-1]):.4g}?)")
    unit_out, unit_ref = out.unit.split()[0], ref.unit.split()[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ref.magnitude > TRANSMISSION_FLOOR * ref.magnitude.max(), out.magnitude / ref.magnitude,
                         np.nan)
    unit = "1" if unit_out == unit_ref else f"{unit_out}/{unit_ref}"
    return Spectrum(f"{what} / {against}", unit, out.frequency_hz, ratio, series.scene.zeta)

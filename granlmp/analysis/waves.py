"""The leading pulse along each chain: when it reaches each bead, how high it peaks, how fast and how wide it
runs, how it decays with distance, and how it splits where the chain changes bead kind (``granlmp waves``).

What each number is, so that it can be set beside a paper's:

    along          the impact's direction (the excitation's unit vector): a bead's velocity along it, s_i(t)
    leading pulse  at a bead, its first hump: the first run of frames in which s_i stays above HUMP_SHARE of the
                   largest s_i of the bead in the run; the hump's peak, refined between frames by a parabola
    arrival        the time s_i first reaches half the leading peak (linear between frames): the pulse's rising
                   edge, blind to the small precursor a precompressed chain sends ahead
    peak force     the same hump of the contact with the next bead along the chain, of its force less its force
                   at t = 0 (a precompressed chain's static F0; the whole peak force is that plus F0)
    speed          1 / slope of the leading peaks' times against the beads' distance along the impact's
                   direction, least squares over the beads at least EDGE_BEADS from either end of the chain and
                   of every stretch of one bead kind (where the pulse has formed and no end reflects it), m/s
    width          the leading pulse's duration at half its peak at a bead (FWHM, between frames) times the speed,
                   in the bead's diameters; the median over the fitted beads. Continuum theory (Nesterenko,
                   Dynamics of Heterogeneous Materials, 2001, sec. 1.1) gives a velocity profile cos^4(sqrt(10)
                   x / 5a) of a Hertz chain of diameter a: 1.81 a at half height, 5 a in all
    decay          the leading peak velocity against the distance from the struck bead over the fitted beads, as
                   A exp(-d / lambda) and as A d^-p (least squares on ln A), each with its rms residual in ln A
    interfaces     between two consecutive beads of a chain of different kinds (a segment's end, an intruder):
                   the leading peak force INTERFACE_BEADS contacts after the interface over that INTERFACE_BEADS
                   before it (transmitted force ratio), and the share of the chain's energy past the interface
                   once the transmitted pulse peaks INTERFACE_BEADS beads past it (transmitted energy; the rest,
                   still on the incident side, reflected or left behind)

A quantity the frames cannot resolve is nan and says why (:attr:`Waves.notes`). Times in tau, distances in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .quantities import impact_force_scale, refined_at

#: The leading pulse at a bead is its first hump above this share of the bead's largest velocity in the run.
HUMP_SHARE = 0.2
#: Beads this close to either end of a chain or of a stretch of one kind are left out of the speed and decay fits.
EDGE_BEADS = 5
#: Contacts (and beads) on each side of an interface at which the pulse is measured.
INTERFACE_BEADS = 4
#: A bead's velocity (a contact's force) must rise above this share of V0 (of the impact's force scale,
#: granlmp.analysis.impact_force_scale) for a pulse to have reached it: far above rounding (1e-15), far below
#: any pulse of the presets, 2D networks' decayed ones included.
REACHED_SHARE = 1e-6
#: A width needs at least this many frames within the pulse's half-height duration.
FRAMES_PER_WIDTH = 4
#: Nesterenko's continuum solitary wave: full width at half height of its velocity profile, in diameters
#: (2 arccos(2^(-1/4)) 5 / sqrt(10)).
CONTINUUM_FWHM_DIAMETERS = 2.0 * math.acos(2.0 ** -0.25) * 5.0 / math.sqrt(10.0)


@dataclass(frozen=True)
class Hump:
    """A series' first hump (module docstring): peak value, its time, and the half-height crossings (tau)."""

    peak: float
    peak_tau: float
    rise_tau: float
    fall_tau: float

    @property
    def fwhm_tau(self) -> float:
        return self.fall_tau - self.rise_tau


NO_HUMP = Hump(math.nan, math.nan, math.nan, math.nan)


def first_hump(tau: np.ndarray, s: np.ndarray, share: float = HUMP_SHARE, floor: float = 0.0) -> Hump:
    """The first hump of ``s`` above ``share`` of its largest value (module docstring); NO_HUMP where s never
    rises above ``floor``, or the hump has not fallen back below half its peak by the last frame (the pulse is
    still passing, or has not come)."""
    s = np.asarray(s, dtype=float)
    top = float(np.max(s)) if len(s) else 0.0
    if not top > 0.0:
        return NO_HUMP
    above = s >= share * top
    k0 = int(np.argmax(above))
    below = np.flatnonzero(~above[k0:])
    k1 = k0 + int(below[0]) if len(below) else len(s)
    k = k0 + int(np.argmax(s[k0:k1]))
    peak, when = refined_at(tau, s, k)
    half = 0.5 * peak
    fall = _crossing(tau, s, k, half, +1)
    if not math.isfinite(fall) or peak < floor:   # still rising or high at the end: the pulse has not passed
        return NO_HUMP
    return Hump(peak, when, _crossing(tau, s, k, half, -1), fall)


def _crossing(tau, s, k: int, level: float, step: int) -> float:
    """The time s crosses ``level`` going from frame k in direction ``step`` (linear between frames); the
    first frame's time where s starts above it (the struck bead), nan where it never falls below it after."""
    side = s[k::-1] if step < 0 else s[k:]
    below = np.flatnonzero(side < level)
    if not len(below):
        return float(tau[0]) if step < 0 else math.nan
    j_out = k + step * int(below[0])   # the first frame below the level, and the one before it above
    j_in = j_out - step
    a, b = s[j_out], s[j_in]
    return float(tau[j_out] + (tau[j_in] - tau[j_out]) * (level - a) / (b - a))


@dataclass(frozen=True)
class Fit:
    """A least-squares line y = a + b x over ``beads`` (1-based indices), with its rms residual."""

    a: float
    b: float
    rms: float
    beads: tuple[int, ...]


def _fit(x, y, beads) -> Fit | None:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return None
    b, a = np.polyfit(x[ok], y[ok], 1)
    rms = float(np.sqrt(np.mean((a + b * x[ok] - y[ok]) ** 2)))
    return Fit(float(a), float(b), rms, tuple(int(i) for i in np.asarray(beads)[ok]))


@dataclass(frozen=True)
class Interface:
    """Where a chain changes bead kind, between beads ``index`` and ``index`` + 1 (module docstring)."""

    chain: int
    index: int
    kinds: tuple[str, str]
    mass_ratio: float              # m(index + 1) / m(index)
    force_ratio: float             # leading peak force INTERFACE_BEADS after over INTERFACE_BEADS before
    energy_transmitted: float      # share of the chain's energy past the interface, once the pulse is through


@dataclass
class Stretch:
    """A run of one bead kind along a chain (beads ``first``..``last``, 1-based) and the pulse fitted over its
    interior (module docstring: speed, width, decay)."""

    kind: str
    first: int
    last: int
    speed_m_s: float = math.nan
    speed_fit: Fit | None = None
    width_diameters: float = math.nan
    exponential: Fit | None = None  # ln(peak / V0) = a + b d: length -1 / b
    power: Fit | None = None        # ln(peak / V0) = a + b ln d: exponent -b

    @property
    def decay_length_m(self) -> float:
        return -1.0 / self.exponential.b if self.exponential and self.exponential.b < 0 else math.inf

    @property
    def decay_exponent(self) -> float:
        return -self.power.b if self.power else math.nan


@dataclass
class ChainWave:
    """The leading pulse along one chain, per bead (index order), and fitted per stretch of one bead kind."""

    chain: int
    index: np.ndarray              # 1-based
    distance_m: np.ndarray         # along the impact's direction, from the struck bead
    diameter_m: np.ndarray
    arrival_tau: np.ndarray
    peak_v0: np.ndarray            # leading peak velocity / V0
    peak_tau: np.ndarray
    fwhm_tau: np.ndarray
    peak_force_n: np.ndarray       # contact with the next bead (index < n): dynamic part
    static_force_n: np.ndarray     # that contact's force at t = 0
    stretches: list[Stretch] = field(default_factory=list)

    @property
    def fitted(self) -> list[Stretch]:
        """The stretches with a speed fitted, in index order."""
        return [st for st in self.stretches if st.speed_fit is not None]


@dataclass
class Waves:
    """The wave analysis of a series: a :class:`ChainWave` per chain, the interfaces, and what could not be
    measured (``notes``)."""

    scene: str
    engine: str
    v0_m_s: float
    zeta: float
    chains: dict[int, ChainWave]
    interfaces: list[Interface] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def analyse_waves(series, chains=None) -> Waves:
    """The leading pulse along ``chains`` (default every chain of the layout) of ``series``."""
    p = series.prepared
    direction = np.asarray(series.scene.excitation.direction, dtype=float)
    direction = direction / np.linalg.norm(direction)
    chains = list(p.chain_numbers if chains is None else chains)
    waves = Waves(series.scene.name, series.engine, series.v0_m_s, series.scene.zeta, {})
    origin = p.position[p.excited_bead]
    frame = float(series.tau[1] - series.tau[0]) if series.n_frames > 1 else math.nan
    for chain in chains:
        wave = _chain_wave(series, chain, direction, origin)
        waves.chains[chain] = wave
        _fit_wave(wave, p, chain, frame, waves.notes)
        waves.interfaces += _interfaces(series, wave, chain)
    return waves


def _chain_wave(series, chain: int, direction, origin) -> ChainWave:
    p = series.prepared
    columns = p.chain_columns(chain)
    tau = series.tau
    along = series.vx[:, columns] * direction[0] + series.vy[:, columns] * direction[1]
    humps = [first_hump(tau, along[:, n], floor=REACHED_SHARE * series.v0_m_s) for n in range(len(columns))]
    pairs = _chain_pairs(p, columns)
    force_floor = REACHED_SHARE * impact_force_scale(p)
    forces = [first_hump(tau, series.pair_force[:, k] - series.pair_force[0, k], floor=force_floor) if k >= 0
              else NO_HUMP for k in pairs]
    static = np.array([series.pair_force[0, k] if k >= 0 else math.nan for k in pairs])
    return ChainWave(
        chain=chain, index=p.index[columns].copy(), distance_m=(p.position[columns] - origin) @ direction,
        diameter_m=2.0 * p.radius[columns], arrival_tau=np.array([h.rise_tau for h in humps]),
        peak_v0=np.array([h.peak for h in humps]) / series.v0_m_s, peak_tau=np.array([h.peak_tau for h in humps]),
        fwhm_tau=np.array([h.fwhm_tau for h in humps]), peak_force_n=np.array([h.peak for h in forces]),
        static_force_n=static)


def _chain_pairs(p, columns) -> list[int]:
    """The network pair of each bead of a chain with the next one (-1 for the last, or where they do not touch)."""
    pairs = [p.network.pair_between(a, b) for a, b in zip(columns[:-1].tolist(), columns[1:].tolist())]
    return [-1 if n is None else n for n in pairs] + [-1]


def stretches(p, chain: int) -> list[tuple[str, int, int]]:
    """(kind, first, last) of each run of one bead kind along ``chain`` (0-based positions along it)."""
    columns = p.chain_columns(chain)
    kinds = [p.beads[c].kind for c in columns]
    out, start = [], 0
    for k in range(1, len(kinds) + 1):
        if k == len(kinds) or kinds[k] != kinds[start]:
            out.append((kinds[start], start, k - 1))
            start = k
    return out


def _fit_wave(wave: ChainWave, p, chain: int, frame_tau: float, notes: list[str]) -> None:
    """Fit the pulse over the interior of each stretch of ``chain``: beads at least EDGE_BEADS from its ends."""
    root = math.sqrt(p.scene.zeta)
    for kind, lo, hi in stretches(p, chain):
        stretch = Stretch(kind, int(wave.index[lo]), int(wave.index[hi]))
        wave.stretches.append(stretch)
        inside = np.zeros(len(wave.index), dtype=bool)
        inside[lo + EDGE_BEADS:hi - EDGE_BEADS + 1] = True
        inside &= np.isfinite(wave.peak_tau)
        if inside.sum() < 3:
            continue
        beads = wave.index[inside]
        # the peaks' times (s) against distance (m): the slope is 1 / speed
        stretch.speed_fit = _fit(wave.distance_m[inside], wave.peak_tau[inside] / root, beads)
        if stretch.speed_fit is None or not stretch.speed_fit.b > 0:
            continue
        stretch.speed_m_s = 1.0 / stretch.speed_fit.b
        fwhm = float(np.nanmedian(wave.fwhm_tau[inside]))
        if fwhm < FRAMES_PER_WIDTH * frame_tau:
            notes.append(f"chain {chain}, beads {stretch.first}-{stretch.last}: the pulse lasts {fwhm:.3g} tau at "
                         f"half height, fewer than {FRAMES_PER_WIDTH} frames of {frame_tau:.3g} tau: no width (give "
                         f"--frame-every {fwhm / FRAMES_PER_WIDTH:.2g} or less)")
        else:
            stretch.width_diameters = float(np.nanmedian(wave.fwhm_tau[inside] / root * stretch.speed_m_s
                                                         / wave.diameter_m[inside]))
        peak, d = wave.peak_v0[inside], wave.distance_m[inside]
        positive = (peak > 0) & (d > 0)
        if positive.sum() >= 3:
            stretch.exponential = _fit(d[positive], np.log(peak[positive]), beads[positive])
            stretch.power = _fit(np.log(d[positive]), np.log(peak[positive]), beads[positive])
    if not wave.fitted:
        notes.append(f"chain {chain}: no stretch of one bead kind holds 3 beads reached by the pulse at least "
                     f"{EDGE_BEADS} beads from its ends: no speed, width or decay fitted")


def _interfaces(series, wave: ChainWave, chain: int) -> list[Interface]:
    p = series.prepared
    columns = p.chain_columns(chain)
    kinds = [p.beads[c].kind for c in columns]
    energy = (series.kinetic_energy + series.potential_energy)[:, columns]
    out, n, k_side = [], len(columns), INTERFACE_BEADS
    for k in range(n - 1):
        if kinds[k] == kinds[k + 1]:
            continue
        before, after = k - k_side, k + k_side   # contacts k - K (beads k-K, k-K+1) and k + K, 0-based
        force_ratio = math.nan
        if before >= 0 and after < n - 1:
            force_ratio = float(wave.peak_force_n[after] / wave.peak_force_n[before])
        transmitted = math.nan
        past = min(k + k_side, n - 1)
        if math.isfinite(wave.peak_tau[past]):
            frame = int(np.searchsorted(series.tau, wave.peak_tau[past]))
            frame = min(frame, series.n_frames - 1)
            total = energy[frame].sum()
            transmitted = float(energy[frame, k + 1:].sum() / total) if total > 0 else math.nan
        out.append(Interface(chain, int(wave.index[k]), (kinds[k], kinds[k + 1]),
                             float(p.mass[columns[k + 1]] / p.mass[columns[k]]), force_ratio, transmitted))
    return out


def _finite(x):
    return None if isinstance(x, float) and not math.isfinite(x) else x


def _fit_dict(fit: Fit | None) -> dict | None:
    return None if fit is None else {"a": fit.a, "b": fit.b, "rms": fit.rms, "beads": list(fit.beads)}


def _stretch_dict(st: Stretch) -> dict:
    return {"kind": st.kind, "first": st.first, "last": st.last, "speed_m_s": _finite(st.speed_m_s),
            "width_diameters": _finite(st.width_diameters), "decay_length_m": _finite(st.decay_length_m),
            "decay_exponent": _finite(st.decay_exponent), "speed_fit": _fit_dict(st.speed_fit),
            "exponential_fit": _fit_dict(st.exponential), "power_fit": _fit_dict(st.power)}


def waves_dict(waves: Waves) -> dict:
    """The analysis as JSON-ready data (nan as None): per chain its stretches' fits and per-bead arrays, the
    interfaces, the notes."""
    chains = {}
    for c, w in waves.chains.items():
        chains[str(c)] = {
            "stretches": [_stretch_dict(st) for st in w.stretches],
            "beads": {name: [_finite(float(x)) for x in getattr(w, name)]
                      for name in ("index", "distance_m", "arrival_tau", "peak_v0", "peak_tau", "fwhm_tau",
                                   "peak_force_n", "static_force_n")},
        }
    return {"scene": waves.scene, "engine": waves.engine, "v0_m_s": waves.v0_m_s,
            "definitions": "granlmp/analysis/waves.py", "chains": chains,
            "interfaces": [{"chain": i.chain, "index": i.index, "kinds": list(i.kinds), "mass_ratio": i.mass_ratio,
                            "force_ratio": _finite(i.force_ratio), "energy_transmitted": _finite(i.energy_transmitted)}
                           for i in waves.interfaces],
            "notes": list(waves.notes)}


def _stretch_lines(st: Stretch, diameter_m: float) -> list[str]:
    b = st.speed_fit.beads
    lines = [f"    beads {st.first}-{st.last} ({st.kind}): speed {st.speed_m_s:.5g} m/s, fitted over beads {b[0]}-{b[-1]} "
             f"(rms {st.speed_fit.rms * 1e9:.3g} ns of the peaks' times)"]
    if math.isfinite(st.width_diameters):
        lines.append(f"      width at half height {st.width_diameters:.3g} bead diameters (Nesterenko's continuum "
                     f"wave: {CONTINUUM_FWHM_DIAMETERS:.3g})")
    if st.exponential is not None and st.power is not None:
        lines.append(f"      decay of the peak: exponential, length {st.decay_length_m / diameter_m:.3g} diameters "
                     f"(rms {st.exponential.rms:.2g} in ln v); power law, exponent {st.decay_exponent:.3g} "
                     f"(rms {st.power.rms:.2g})")
    return lines


def waves_text(waves: Waves, beads: bool = False) -> str:
    """What ``granlmp waves`` prints: per chain and stretch the speed, width and decay, the peaks at its ends,
    then the interfaces; with ``beads`` a line per bead."""
    lines = [f"{waves.scene} ({waves.engine}): the leading pulse (definitions: granlmp/analysis/waves.py), "
             f"V0 = {waves.v0_m_s:.4g} m/s"]
    for c, w in waves.chains.items():
        reached = np.isfinite(w.peak_tau)
        lines.append(f"  chain {c}: {len(w.index)} beads, the pulse passed {int(reached.sum())} of them")
        for st in w.fitted:
            lines += _stretch_lines(st, float(w.diameter_m[st.first - w.index[0]]))
        if reached.any():
            first, last = np.flatnonzero(reached)[[0, -1]]
            lines.append(f"    leading peak {w.peak_v0[first]:.4g} V0 at bead {w.index[first]} (tau "
                         f"{w.peak_tau[first]:.4g}), {w.peak_v0[last]:.4g} V0 at bead {w.index[last]} (tau "
                         f"{w.peak_tau[last]:.4g})")
        if beads:
            lines.append("      bead  arrival(tau)  peak(V0)  peak at(tau)  FWHM(tau)  force to the next (N, dynamic)")
            for n in range(len(w.index)):
                lines.append(f"      {w.index[n]:4d}  {w.arrival_tau[n]:12.5g}  {w.peak_v0[n]:8.4g}  "
                             f"{w.peak_tau[n]:12.5g}  {w.fwhm_tau[n]:9.4g}  {w.peak_force_n[n]:.5g}")
    for i in waves.interfaces:
        lines.append(f"  interface chain {i.chain} beads {i.index}|{i.index + 1} ({i.kinds[0]} -> {i.kinds[1]}, "
                     f"mass ratio {i.mass_ratio:.3g}): peak force {INTERFACE_BEADS} contacts after / before "
                     f"{i.force_ratio:.3g}; energy past it once the pulse is {INTERFACE_BEADS} beads through: "
                     f"{i.energy_transmitted:.3g} of the chain's")
    lines += [f"  note: {n}" for n in waves.notes]
    return "\n".join(lines)

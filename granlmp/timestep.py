"""The LAMMPS timestep that keeps the heavy-bead velocity error under a tolerance.

Velocity Verlet's error is second order in dt, and the scale dt is measured
against is the shortest Hertz contact in the scene: the two-sphere contact
time (Johnson, Contact Mechanics; SPEC sec. 2)

    t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5)

of the stiffest, lightest contact a heavy bead takes part in, at the speed
it is hit with (the tolerance is on heavy beads: faster collisions among
light beads stay among them and reach a heavy bead through a heavy-light
contact). The error model is

    max |dv| / V0 over heavy beads and tau <= tau_end  =  C(tau_end / t_ref) * (dt / t_c)^2

with t_ref the heavy-heavy contact time at V0, the time scale of the pulse,
and C a measured curve (:data:`VERLET_ERROR_CONSTANT`). Every contact time
scales as v^(-1/5), and so does the whole motion of a Hertz system when V0
changes (velocities as V0, times as V0^(-1/5)); measuring dt and tau_end in
units of contact times makes the model exact for a change of V0 up to the
chaotic spread of the late error growth (paper-homogeneous at V0_bar 1e-3 has
twice the C of V0_bar 1e-4 at T = 41, which C covers), and leaves mass ratios
and layouts to the choice of the contact and its speed.

The timestep aims at ``tol / SAFETY_FACTOR`` (:data:`SAFETY_FACTOR`), not at
``tol``: C is the largest of the calibration scenes' curves of the scene's
class (:func:`scene_class`), but the late,
exponential error growth of scenes with light beads depends on their light
segment (one with light aluminium beads grows 2-3 times faster than the steel
presets at 1e-6 V0), and the dt^2 law means that a margin of 1.5 in error
costs only sqrt(1.5) = 1.22 in dt, which leaves the choice within a factor 2
of the largest dt that meets the tolerance whenever the model holds to
within a factor 4 / 1.5 = 2.7 in error.

The rounding floor. LAMMPS integrates in SI doubles, micrometre overlaps on
positions of 0.5 m; its rounding grows with the number of steps, and the
scenes' error growth amplifies it like the truncation error, so below some dt
the error rises again (paper-homogeneous to tau = 400: 8.3e-7 V0 at dt
0.000399 tau, 1.1e-6 at 0.000326, 1.0e-6 at 0.000163). The smallest error any
dt reaches, :data:`ROUNDING_FLOOR`, grows with tau_end like C (about 8e-7 V0 at
tau 400 on the coupled presets, 4e-4 at tau 800); :func:`dt_for_tolerance`
refuses a tol below SAFETY_FACTOR times it (:func:`check_reachable`), since no
dt can then keep the margin: ask for a larger tol, run shorter, or use the
reference solver (RK4 at dt 0.01 tau: 2e-7 V0 on the paper's scenes to tau 400).

A limit the model does not capture: light beads outside the coupling network
(a light segment on the chain axis) make t_c shorter than the calibration's
coupling-heavy contact, and dt shrinks with it, although the measured
heavy-bead error hardly changes: their share of the heavy beads' momentum is
small (with light beads of R1/4, mass 1/64, the largest dt that meets 1e-3 is
that of the R1/2 preset, and the choice is more than 2 times below it). This
errs on the safe side; a rule weighting contacts by the momentum they pass to
heavy beads would give lighter beads a larger dt, which the rule keeps the
other way round on purpose (a light segment can only add error).

Measure the curves again with ``python validation/tolerance_check.py
--measure`` (it prints :data:`VERLET_ERROR_CONSTANT` and
:data:`ROUNDING_FLOOR`); check the rule with
``python validation/tolerance_check.py``.

Pure functions of the scene; nothing here runs LAMMPS or the solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import units
from .contacts import bead_arrays, build_network, effective_modulus, speed_bounds
from .errors import SettingsError
from .scene import CHAIN_COUPLING, Scene

#: Johnson's prefactor of the two-sphere contact time.
CONTACT_TIME_FACTOR = 2.868
#: The timestep aims at tol / SAFETY_FACTOR (see the module docstring): 1.5 in error, 1.22 in dt.
SAFETY_FACTOR = 1.5
#: Peak bead velocity of the leading solitary wave of a chain struck by a bead of equal mass, in V0 (SPEC).
SOLITARY_WAVE_PEAK = 0.682

#: C(T) of the error model, T = tau_end / t_ref: (T, C) pairs, C the heavy-bead error
#: max |dv| / V0 over tau <= tau_end divided by (dt / t_c)^2, for LAMMPS velocity Verlet
#: against a tight RK4 solution. Three curves: scenes with coupling beads, whose light
#: beads rattle between four heavy neighbours and make the error grow exponentially
#: after the first transit; those that also have a light segment on the chains, whose
#: trapped, rattling light beads make it grow faster still beyond T ~ 30 (paper-heterogeneous
#: is 19 times paper-homogeneous at T = 41); and scenes without coupling beads, whose error
#: grows slowly. Measured on the presets to tau = 800 (T = 52) with LAMMPS dt 0.001, 0.002,
#: 0.004 tau; 'coupled' is the largest of paper-homogeneous and of the same scene at V0_bar 1e-3
#: (to T = 52) and 1e-5 (to T = 26), 'coupled-light' the largest of those and paper-heterogeneous,
#: 'uncoupled' chain-1d:  python validation/tolerance_check.py --measure  prints this table and
#: ROUNDING_FLOOR. At each T, C is the largest over the dt whose error is below 1e-2 V0 (beyond,
#: the error saturates) and at least twice the smallest error of the runs at half that dt or less
#: (otherwise rounding, not dt^2, makes it; see ROUNDING_FLOOR).
VERLET_ERROR_CONSTANT: dict[str, tuple[tuple[float, float], ...]] = {
    "coupled": (
        (0.5, 0.145), (0.563, 0.145), (0.634, 0.145), (0.715, 0.145), (0.805, 0.168), (0.907, 0.223),
        (1.02, 0.265), (1.15, 0.267), (1.3, 0.267), (1.46, 0.283), (1.64, 0.313), (1.85, 0.319), (2.09, 0.32),
        (2.35, 0.333), (2.65, 0.333), (2.98, 0.333), (3.36, 0.333), (3.79, 0.338), (4.26, 0.338), (4.8, 0.338),
        (5.41, 0.338), (6.1, 0.35), (6.87, 0.382), (7.74, 1.54), (8.71, 2.03), (9.82, 2.03), (11.1, 5.59),
        (12.5, 5.59), (14, 10.1), (15.8, 13.9), (17.8, 42), (20.1, 143), (22.6, 172), (25.4, 261), (28.7, 657),
        (32.3, 686), (36.4, 1.71e+03), (41, 6.06e+03), (46.2, 1.38e+04), (52, 4.89e+04),
    ),
    "coupled-light": (
        (0.5, 0.145), (0.563, 0.145), (0.634, 0.145), (0.715, 0.145), (0.805, 0.168), (0.907, 0.223),
        (1.02, 0.265), (1.15, 0.267), (1.3, 0.267), (1.46, 0.283), (1.64, 0.313), (1.85, 0.319), (2.09, 0.32),
        (2.35, 0.333), (2.65, 0.333), (2.98, 0.333), (3.36, 0.333), (3.79, 0.338), (4.26, 0.338), (4.8, 0.342),
        (5.41, 0.342), (6.1, 0.35), (6.87, 0.396), (7.74, 1.54), (8.71, 2.03), (9.82, 2.03), (11.1, 5.62),
        (12.5, 5.62), (14, 10.1), (15.8, 13.9), (17.8, 42), (20.1, 143), (22.6, 172), (25.4, 261), (28.7, 691),
        (32.3, 1.13e+03), (36.4, 8.12e+03), (41, 5.49e+04), (46.2, 7.33e+04), (52, 1.06e+05),
    ),
    "uncoupled": (
        (0.5, 0.565), (0.563, 0.565), (0.634, 0.565), (0.715, 0.565), (0.805, 0.62), (0.907, 0.969),
        (1.02, 1.19), (1.15, 1.19), (1.3, 1.19), (1.46, 1.19), (1.64, 1.42), (1.85, 1.42), (2.09, 1.62),
        (2.35, 1.63), (2.65, 1.77), (2.98, 1.77), (3.36, 1.93), (3.79, 2.14), (4.26, 2.33), (4.8, 2.53),
        (5.41, 2.67), (6.1, 3.01), (6.87, 3.05), (7.74, 3.55), (8.71, 3.8), (9.82, 6.36), (11.1, 7.46),
        (12.5, 7.46), (14, 7.46), (15.8, 7.46), (17.8, 8.26), (20.1, 14.5), (22.6, 21.8), (25.4, 21.8),
        (28.7, 21.8), (32.3, 21.8), (36.4, 21.8), (41, 21.8), (46.2, 21.8), (52, 21.8),
    ),
}

#: ROUNDING_FLOOR(T): the smallest heavy-bead error max |dv| / V0 to tau_end = T t_ref over the
#: LAMMPS dt 0.0002 to 0.004 tau, at the calibration's V0_bar = 1e-4. LAMMPS integrates in SI
#: doubles, micrometre overlaps on positions of 0.5 m; its rounding grows with the number of steps
#: and the scenes' error growth amplifies it like the truncation error, so below some dt the error
#: rises again and there is a floor that grows with tau_end. 'coupled': the larger of the two coupled
#: presets (it applies to every scene with coupling beads); 'uncoupled': chain-1d. Same command as C.
ROUNDING_FLOOR: dict[str, tuple[tuple[float, float], ...]] = {
    "coupled": (
        (0.5, 1.14e-10), (0.563, 1.18e-10), (0.634, 1.63e-10), (0.715, 2.16e-10), (0.805, 3.1e-10),
        (0.907, 3.82e-10), (1.02, 4.04e-10), (1.15, 4.04e-10), (1.3, 4.56e-10), (1.46, 5.75e-10),
        (1.64, 6.13e-10), (1.85, 7.92e-10), (2.09, 1.17e-09), (2.35, 1.46e-09), (2.65, 1.46e-09),
        (2.98, 1.58e-09), (3.36, 1.76e-09), (3.79, 1.84e-09), (4.26, 3.69e-09), (4.8, 4.45e-09),
        (5.41, 4.45e-09), (6.1, 4.45e-09), (6.87, 6.23e-09), (7.74, 1.27e-08), (8.71, 1.81e-08),
        (9.82, 2.39e-08), (11.1, 4.79e-08), (12.5, 4.79e-08), (14, 5.08e-08), (15.8, 8.78e-08),
        (17.8, 1.68e-07), (20.1, 5.13e-07), (22.6, 5.13e-07), (25.4, 6.7e-07), (28.7, 2.38e-06),
        (32.3, 7.21e-06), (36.4, 3.2e-05), (41, 0.000213), (46.2, 0.000279), (52, 0.000426),
    ),
    "uncoupled": (
        (0.5, 1.05e-10), (0.563, 1.18e-10), (0.634, 1.51e-10), (0.715, 1.83e-10), (0.805, 2.73e-10),
        (0.907, 3.43e-10), (1.02, 4e-10), (1.15, 4.4e-10), (1.3, 4.97e-10), (1.46, 4.97e-10), (1.64, 4.97e-10),
        (1.85, 6.87e-10), (2.09, 1.39e-09), (2.35, 1.57e-09), (2.65, 1.61e-09), (2.98, 1.84e-09),
        (3.36, 2.15e-09), (3.79, 2.21e-09), (4.26, 2.29e-09), (4.8, 3.17e-09), (5.41, 4.05e-09), (6.1, 4.1e-09),
        (6.87, 4.54e-09), (7.74, 4.54e-09), (8.71, 4.71e-09), (9.82, 7.08e-09), (11.1, 8.18e-09),
        (12.5, 9.46e-08), (14, 1.24e-07), (15.8, 1.63e-07), (17.8, 1.95e-07), (20.1, 2.78e-07),
        (22.6, 2.78e-07), (25.4, 3.62e-07), (28.7, 3.62e-07), (32.3, 4.22e-07), (36.4, 4.34e-07),
        (41, 4.34e-07), (46.2, 4.35e-07), (52, 4.35e-07),
    ),
}
#: The V0_bar ROUNDING_FLOOR was measured at, and how the floor scales with V0_bar: rounding relative
#: to the overlaps (which scale as V0^(4/5)) grows as V0^(-4/5), and rounding b that grows as the number
#: of steps 1/dt against truncation a dt^2 makes a smallest error of order a^(1/3) b^(2/3), so
#: V0^(-8/15). Measured: 3 to 7 times the floor at V0_bar 1e-5 for T = 5 to 26 (this law: 3.4).
FLOOR_V0_BAR = 1e-4
FLOOR_V0_EXPONENT = -8.0 / 15.0


@dataclass(frozen=True)
class ContactTime:
    """One kind of contact of a scene and its Hertz contact time.

    Attributes
    ----------
    label : str
        'heavy-coupling', 'heavy-wall:bottom', ...
    m_eff_kg, r_eff_m, e_eff_pa : float
        m*, R*, E* of the contact (a wall: the bead's mass and radius).
    speed_m_s : float
        Approach speed it is expected to be hit with, m/s.
    time_tau : float
        Contact time t_c, in tau.
    """

    label: str
    m_eff_kg: float
    r_eff_m: float
    e_eff_pa: float
    speed_m_s: float
    time_tau: float


def hertz_contact_time_s(m_eff_kg: float, r_eff_m: float, e_eff_pa: float, speed_m_s: float) -> float:
    """Duration of a two-sphere Hertz collision, in s: 2.868 (m*^2 / (R* E*^2 v))^(1/5).

    m* = m_i m_j / (m_i + m_j) (kg), R* = R_i R_j / (R_i + R_j) (m), E* of
    eq. 2 (Pa), v the approach speed (m/s). A bead on a wall: m* = m, R* = R.
    """
    return CONTACT_TIME_FACTOR * (m_eff_kg**2 / (r_eff_m * e_eff_pa**2 * speed_m_s)) ** 0.2


def expected_speeds(scene: Scene) -> np.ndarray:
    """Expected peak speed of each bead (n_beads,), m/s.

    The struck bead moves at V0. The pulse crosses the struck bead's chain as
    a solitary wave whose beads peak at 0.682 V0; a bead of mass m struck by a
    bead of the struck bead's mass M at that speed leaves at 2 M / (M + m)
    times it, so light beads are faster. Energy caps any bead at
    V0 sqrt(M / m).
    """
    mass = bead_arrays(scene)["mass"]
    struck_mass = mass[scene.excited_bead]
    v0 = scene.v0_m_s
    speeds = np.minimum(2.0 * struck_mass / (struck_mass + mass) * SOLITARY_WAVE_PEAK * v0, speed_bounds(scene))
    speeds[scene.excited_bead] = v0
    return speeds


def contact_times(scene: Scene) -> list[ContactTime]:
    """The contact time of every kind of contact in the scene's network, shortest first.

    A pair is hit at the faster of its two beads' expected speeds
    (:func:`expected_speeds`), a wall at its bead's. Contacts of the same
    kinds (and wall) at the same speed are listed once, as the first of
    them in the network's order.
    """
    net = build_network(scene)
    b = bead_arrays(scene)
    beads = scene.beads
    speeds = expected_speeds(scene)
    sqrt_zeta = math.sqrt(scene.zeta)
    # Bead kinds as codes in name order, so that a pair's (smaller, larger) code is its sorted kinds.
    names = sorted({bead.kind for bead in beads})
    code = np.searchsorted(np.array(names), [bead.kind for bead in beads])
    walls = scene.wall_objects
    mats = {m.name: m for m in scene.materials}
    times: list[ContactTime] = []
    seen: set[tuple] = set()

    def add_first(groups: np.ndarray, contact) -> None:
        """One ContactTime per distinct row of ``groups`` (contacts in network order), from its first contact."""
        if not len(groups):
            return
        _, first = np.unique(groups, axis=0, return_index=True)
        for n in np.sort(first):
            label, m_eff, r_eff, e_eff, speed = contact(int(n))
            key = (label, round(math.log(speed), 9))
            if key not in seen:
                seen.add(key)
                t = hertz_contact_time_s(m_eff, r_eff, e_eff, speed) * sqrt_zeta
                times.append(ContactTime(label, m_eff, r_eff, e_eff, speed, t))

    def speed_keys(speed: np.ndarray) -> np.ndarray:
        """An integer per speed, equal for speeds of equal key round(math.log(speed), 9) (the listing's key)."""
        values, inverse = np.unique(speed, return_inverse=True)
        keys = {}
        ids = np.array([keys.setdefault(round(math.log(v), 9), len(keys)) for v in values.tolist()], dtype=np.int64)
        return ids[inverse.ravel()] if len(values) else np.zeros(0, dtype=np.int64)

    i_all, j_all = net.pair_i, net.pair_j
    pair_speed = np.maximum(speeds[i_all], speeds[j_all])

    def pair(n):
        i, j = int(i_all[n]), int(j_all[n])
        ki, kj = sorted((beads[i].kind, beads[j].kind))
        m_eff = b["mass"][i] * b["mass"][j] / (b["mass"][i] + b["mass"][j])
        r_eff = b["radius"][i] * b["radius"][j] / (b["radius"][i] + b["radius"][j])
        e_eff = effective_modulus(b["E"][i], b["nu"][i], b["E"][j], b["nu"][j])
        return f"{ki}-{kj}", m_eff, r_eff, e_eff, float(pair_speed[n])

    # A kind fixes a bead's mass, radius and material, so kinds and speed fix the contact time.
    add_first(np.column_stack([np.minimum(code[i_all], code[j_all]), np.maximum(code[i_all], code[j_all]),
                               speed_keys(pair_speed)]), pair)

    def wall(n):
        bead, w = int(net.wall_bead[n]), int(net.wall_index[n])
        wm = mats[walls[w].material]
        e_eff = effective_modulus(b["E"][bead], b["nu"][bead], wm.youngs_modulus_pa, wm.poisson_ratio)
        return (f"{beads[bead].kind}-wall:{walls[w].name}", b["mass"][bead], b["radius"][bead], e_eff,
                float(speeds[bead]))

    add_first(np.column_stack([code[net.wall_bead], net.wall_index, speed_keys(speeds[net.wall_bead])]), wall)
    return sorted(times, key=lambda c: c.time_tau)


def heavy_contact_time_tau(scene: Scene) -> float:
    """t_c of the error model: the shortest contact time (:func:`contact_times`) of a contact with a heavy
    bead (the reference kind), in tau; the shortest of all if no contact has one."""
    ref = scene.reference_kind
    times = contact_times(scene)
    if not times:  # no bead touches anything at t = 0: no contact sets a time scale
        return math.inf
    return next((c.time_tau for c in times if ref in c.label.split(":")[0].split("-")), times[0].time_tau)


def shortest_contact_time_tau(scene: Scene) -> float:
    """The shortest contact time of any contact in the scene, in tau: the scale of the stable timestep.

    Stability follows the lightest, stiffest contact (validation/STABILITY.md), accuracy on the heavy
    beads follows :func:`heavy_contact_time_tau`. Infinite for a scene in which nothing touches at t = 0.
    """
    times = contact_times(scene)
    return times[0].time_tau if times else math.inf


def reference_contact_time_tau(scene: Scene) -> float:
    """t_ref: the contact time of two heavy beads (the reference kind) meeting at V0, in tau."""
    b = bead_arrays(scene)
    i = next(n for n, bead in enumerate(scene.beads) if bead.kind == scene.reference_kind)
    e_eff = effective_modulus(b["E"][i], b["nu"][i], b["E"][i], b["nu"][i])
    return hertz_contact_time_s(b["mass"][i] / 2, b["radius"][i] / 2, e_eff, scene.v0_m_s) * math.sqrt(scene.zeta)


def scene_class(scene: Scene) -> str:
    """Which error curve applies: 'uncoupled' without coupling beads; with them 'coupled-light' if
    beads of a kind other than the heavy (reference) one sit on the chains (a light segment), else
    'coupled'."""
    if not any(b.chain == CHAIN_COUPLING for b in scene.beads):
        return "uncoupled"
    light = any(b.chain != CHAIN_COUPLING and b.kind != scene.reference_kind for b in scene.beads)
    return "coupled-light" if light else "coupled"


def _curve_value(table, t: float) -> float:
    """A measured (T, value) curve at T: log-linear between points, the first point's value before
    them, and beyond the last an exponential in T at the mean rate of the table's second half (the
    fastest growth the measurement shows)."""
    ts = np.array([p for p, _ in table])
    logv = np.log([v for _, v in table])
    if t <= ts[-1]:
        return float(np.exp(np.interp(t, ts, logv)))
    mid = int(np.searchsorted(ts, ts[-1] / 2))
    slope = (logv[-1] - logv[mid]) / (ts[-1] - ts[mid])
    return float(np.exp(logv[-1] + max(slope, 0.0) * (t - ts[-1])))


def error_constant(scene_kind: str, t_over_tc: float) -> float:
    """C(T) of the error model for ``scene_kind`` (:func:`scene_class`) at T = tau_end / t_ref.

    Interpolated log-linearly in T between the measured points; before the
    first point C is taken as that point's (the error only grows with time);
    beyond the last it is extrapolated exponentially in T at the mean rate of
    the table's second half, the fastest growth the measurement shows.
    """
    return _curve_value(VERLET_ERROR_CONSTANT[scene_kind], t_over_tc)


def rounding_floor(scene: Scene, tau_end: float) -> float:
    """The smallest heavy-bead error max |dv| / V0 that LAMMPS reaches at any dt on ``scene`` to ``tau_end``.

    :data:`ROUNDING_FLOOR` at T = tau_end / t_ref (read like C, :func:`error_constant`), scaled from the
    calibration's V0_bar to the scene's as V0_bar^(-8/15) (:data:`FLOOR_V0_EXPONENT`), at most 2.
    """
    kind = "uncoupled" if scene_class(scene) == "uncoupled" else "coupled"
    floor = _curve_value(ROUNDING_FLOOR[kind], tau_end / reference_contact_time_tau(scene))
    # capped where the extrapolation loses meaning: the heavy beads' speeds stay below about V0
    # (energy), so two solutions differ by at most about 2 V0
    return min(floor * (scene.v0_bar / FLOOR_V0_BAR) ** FLOOR_V0_EXPONENT, 2.0)


def check_reachable(scene: Scene, tol: float, tau_end: float) -> None:
    """SettingsError if ``tol`` is below SAFETY_FACTOR times the rounding floor of ``scene`` to ``tau_end``.

    No dt meets such a tolerance with the margin the timestep promises: a smaller dt only adds rounding
    (:func:`rounding_floor`). The message gives the floor, the tolerance and the longest run that would
    be accepted, and the reference solver as the way to errors below it.
    """
    floor = rounding_floor(scene, tau_end)
    if tol >= SAFETY_FACTOR * floor:
        return
    # the longest run whose floor still admits tol (the floor only grows with tau_end)
    lo, hi = 0.0, tau_end
    for _ in range(50):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if tol >= SAFETY_FACTOR * rounding_floor(scene, mid) else (lo, mid)
    if lo > 0.01 * tau_end:
        digits = 10.0 ** (math.floor(math.log10(lo)) - 2)  # rounded down to three digits, so that it is accepted
        shorter = f"a --tau-end of at most {math.floor(lo / digits) * digits:.3g}"
    else:
        shorter = "a much shorter --tau-end"
    # the tolerance to suggest, rounded up to two digits so that it is accepted
    step = 10.0 ** (math.floor(math.log10(SAFETY_FACTOR * floor)) - 1)
    need = math.ceil(SAFETY_FACTOR * floor / step * (1 - 1e-12)) * step
    raise SettingsError(
        f"--tol {tol:g} is below what LAMMPS can reach on this scene to tau {tau_end:g}: its heavy-bead error "
        f"does not fall below about {floor:.2g} V0 at any dt (double-precision rounding of the SI positions, "
        f"amplified over the run like any error), and --tol needs {SAFETY_FACTOR:g} times that; ask for "
        f"--tol {need:.2g} or more, {shorter}, or use `granlmp reference --method rk4`, whose error is "
        f"far smaller (2e-7 V0 at its default dt on the paper's scenes, 7e-8 at --dt 0.005)")


def check_tolerance(tol) -> float:
    """``tol`` as a float if it is a velocity tolerance in (0, 1) (units of V0), else SettingsError."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0.0 < tol < 1.0):
        raise SettingsError(f"--tol must be a number in (0, 1) (max |dv| / V0 on heavy beads), got {tol!r}")
    return float(tol)


def predicted_error(scene: Scene, dt_tau: float, tau_end: float) -> float:
    """The model's heavy-bead velocity error max |dv| / V0 of LAMMPS at ``dt_tau`` to ``tau_end`` (both tau)."""
    tc = heavy_contact_time_tau(scene)
    return error_constant(scene_class(scene), tau_end / reference_contact_time_tau(scene)) * (dt_tau / tc) ** 2


def dt_for_tolerance(scene: Scene, tol: float, tau_end: float, *, check_floor: bool = True) -> float:
    """The LAMMPS timestep (tau) whose heavy-bead velocity error stays under ``tol``, with a margin.

    Parameters
    ----------
    scene : Scene
    tol : float
        Tolerance on max |dv| / V0 over heavy beads and over tau <= tau_end, in (0, 1).
    tau_end : float
        Duration of the run, in tau (the error grows with it).
    check_floor : bool
        Refuse (SettingsError, :func:`check_reachable`) a tol below SAFETY_FACTOR times the rounding
        floor; False returns the model's dt regardless (for checking the refusal).

    Returns
    -------
    float
        dt in tau, from dt = t_c sqrt(tol / (SAFETY_FACTOR C(tau_end / t_ref))) (see the module
        docstring): the model's predicted error at that dt is tol / SAFETY_FACTOR.
    """
    tol = check_tolerance(tol)
    if not (math.isfinite(tau_end) and tau_end > 0):
        raise SettingsError(f"tau_end must be a finite number > 0, got {tau_end!r}")
    if check_floor:
        check_reachable(scene, tol, tau_end)
    tc = heavy_contact_time_tau(scene)
    c = error_constant(scene_class(scene), tau_end / reference_contact_time_tau(scene))
    return tc * math.sqrt(tol / (SAFETY_FACTOR * c))


def on_frame_grid(dt_tau: float, frame_every_tau: float) -> float:
    """The largest dt (tau) not above ``dt_tau`` that divides ``frame_every_tau`` into whole steps.

    Frames then fall at exact multiples of the frame interval, the grid a
    reference solution of the same settings has. A dt above the frame
    interval is kept (every step is then a frame).
    """
    if dt_tau >= frame_every_tau:
        return dt_tau
    return frame_every_tau / math.ceil(frame_every_tau / dt_tau * (1 - 1e-12))


def seconds(scene: Scene, tau: float) -> float:
    """``tau`` of the scene in s."""
    return tau * units.seconds_per_tau(scene.zeta)

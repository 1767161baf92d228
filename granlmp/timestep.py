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
units of contact times makes the model exact for a change of V0 and leaves
mass ratios and layouts to the choice of the contact and its speed.

The timestep aims at ``tol / SAFETY_FACTOR`` (:data:`SAFETY_FACTOR`), not at
``tol``: C is the largest of the calibration presets' curves, but the late,
exponential error growth of scenes with light beads depends on their light
segment (one with light aluminium beads grows 2-3 times faster than the steel
presets at 1e-6 V0), and the dt^2 law means that a margin of 1.5 in error
costs only sqrt(1.5) = 1.22 in dt, which leaves the choice within a factor 2
of the largest dt that meets the tolerance whenever the model holds to
within a factor 4 / 1.5 = 2.7 in error.

Two limits the model does not capture (validation/work_precision/tolerance.md):

- Light beads outside the coupling network (a light segment on the chain axis)
  make t_c shorter than the calibration's coupling-heavy contact, and dt
  shrinks with it, although the measured heavy-bead error hardly changes:
  their share of the heavy beads' momentum is small (with light beads of
  R1/4, mass 1/64, the largest dt that meets 1e-3 is that of the R1/2
  preset, and the choice is more than 2 times below it).
- Round-off. LAMMPS integrates in SI units, micrometre overlaps on positions
  of 0.1 m, and its double-precision round-off grows as dt shrinks (more
  steps); the scenes' exponential error growth amplifies it like the
  truncation error. On paper-heterogeneous to tau = 60 the heavy-bead error
  is 1.8e-9 V0 at dt 0.0004 tau and 1.2e-8 at dt 0.00005; to tau = 400 on
  paper-homogeneous it is 8.3e-7 at dt 0.000399, 1.1e-6 at 0.000326 and 1.0e-6
  at 0.000163, and on light aluminium beads 3.6e-6 at 0.0004 and 2.6e-6 at
  0.0002. Near 1e-6 V0 over a few hundred tau on the 2D scenes no dt is
  reliably below the tolerance, and a smaller dt does not help.

Measure the constants again with ``python validation/tolerance_check.py
--measure`` (it prints :data:`VERLET_ERROR_CONSTANT`); check the rule with
``python validation/tolerance_check.py``.

Pure functions of the scene; nothing here runs LAMMPS or the solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import units
from .contacts import bead_arrays, build_network, effective_modulus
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
#: against a tight RK4 solution. Two curves: scenes with coupling beads, whose light
#: beads rattle between four heavy neighbours and make the error grow exponentially
#: after the first transit, and scenes without, whose error grows about linearly.
#: Measured with the benchmark on the presets to tau = 800 (LAMMPS dt 0.002, 0.005, 0.01 tau; the
#: largest C over those dt at each T):  python validation/tolerance_check.py --measure  prints this
#: table; one preset's curve is the ``verlet_error_constant`` entry of the JSON of
#:     granlmp bench PRESET --tau-end 800 --lammps-dt 0.002,0.005,0.01 --rk4-dt '' --rtol ''
#: C is flat in dt (velocity Verlet's dt^2) to within 30 % while the error stays below about 1e-2 V0;
#: beyond, the larger dt saturate, and the largest C is the smaller dt's.
VERLET_ERROR_CONSTANT: dict[str, tuple[tuple[float, float], ...]] = {
    # paper-homogeneous and paper-heterogeneous (the larger C of the two at each T); t_c = 7.27 tau,
    # t_ref = 15.4 tau
    "coupled": (
        (0.487, 0.144), (0.553, 0.144), (0.619, 0.144), (0.681, 0.144), (0.78, 0.144), (0.879, 0.206),
        (0.974, 0.242), (1.11, 0.247), (1.27, 0.247), (1.43, 0.247), (1.59, 0.29), (1.79, 0.29), (2.01, 0.29),
        (2.27, 0.305), (2.57, 0.305), (2.89, 0.309), (3.28, 0.309), (3.67, 0.309), (4.16, 0.309), (4.68, 0.309),
        (5.29, 0.342), (5.96, 0.342), (6.71, 0.396), (7.56, 1.48), (8.56, 2.03), (9.64, 2.03), (10.9, 5.48),
        (12.2, 5.62), (13.8, 9.99), (15.6, 11.6), (17.6, 42), (19.9, 144), (22.4, 172), (25.2, 262), (28.5, 693),
        (32.1, 1.13e+03), (36.2, 6.55e+03), (40.9, 4.36e+04), (46.1, 5.8e+04), (52, 8.26e+04),
    ),
    # chain-1d; t_c = t_ref = 15.4 tau
    "uncoupled": (
        (1.01, 1.18), (1.14, 1.18), (1.23, 1.18), (1.36, 1.18), (1.53, 1.35), (1.69, 1.41), (1.85, 1.41),
        (2.05, 1.54), (2.27, 1.6), (2.5, 1.6), (2.76, 1.77), (3.05, 1.88), (3.38, 1.93), (3.74, 2.09),
        (4.16, 2.24), (4.58, 2.41), (5.07, 2.55), (5.62, 2.7), (6.21, 2.85), (6.86, 3.02), (7.6, 3.33),
        (8.42, 3.54), (9.29, 3.8), (10.3, 7.39), (11.4, 7.39), (12.6, 7.39), (13.9, 7.39), (15.4, 9.9),
        (17.1, 11.3), (18.9, 12.1), (20.9, 21.8), (23.1, 21.8), (25.6, 21.8), (28.3, 21.8), (31.4, 25),
        (34.7, 25.7), (38.4, 25.7), (42.5, 25.7), (47, 25.7), (52, 25.7),
    ),
}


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
    b = bead_arrays(scene)
    mass = b["mass"]
    struck_mass = mass[scene.excited_bead]
    v0 = scene.v0_m_s
    speeds = np.minimum(2.0 * struck_mass / (struck_mass + mass) * SOLITARY_WAVE_PEAK * v0,
                        v0 * np.sqrt(struck_mass / mass))
    speeds[scene.excited_bead] = v0
    return speeds


def contact_times(scene: Scene) -> list[ContactTime]:
    """The contact time of every kind of contact in the scene's network, shortest first.

    A pair is hit at the faster of its two beads' expected speeds
    (:func:`expected_speeds`), a wall at its bead's. Contacts of the same
    kinds (and wall) at the same speed are listed once.
    """
    net = build_network(scene)
    b = bead_arrays(scene)
    beads = scene.beads
    speeds = expected_speeds(scene)
    sqrt_zeta = math.sqrt(scene.zeta)
    seen: dict[tuple, ContactTime] = {}

    def add(label, m_eff, r_eff, e_eff, speed):
        key = (label, round(math.log(speed), 9))
        if key not in seen:
            t = hertz_contact_time_s(m_eff, r_eff, e_eff, speed) * sqrt_zeta
            seen[key] = ContactTime(label, m_eff, r_eff, e_eff, speed, t)

    for i, j in zip(net.pair_i, net.pair_j):
        ki, kj = sorted((beads[i].kind, beads[j].kind))
        m_eff = b["mass"][i] * b["mass"][j] / (b["mass"][i] + b["mass"][j])
        r_eff = b["radius"][i] * b["radius"][j] / (b["radius"][i] + b["radius"][j])
        e_eff = effective_modulus(b["E"][i], b["nu"][i], b["E"][j], b["nu"][j])
        add(f"{ki}-{kj}", m_eff, r_eff, e_eff, max(speeds[i], speeds[j]))
    walls = scene.wall_objects
    mats = {m.name: m for m in scene.materials}
    for bead, w in zip(net.wall_bead, net.wall_index):
        wm = mats[walls[w].material]
        e_eff = effective_modulus(b["E"][bead], b["nu"][bead], wm.youngs_modulus_pa, wm.poisson_ratio)
        add(f"{beads[bead].kind}-wall:{walls[w].name}", b["mass"][bead], b["radius"][bead], e_eff, speeds[bead])
    return sorted(seen.values(), key=lambda c: c.time_tau)


def heavy_contact_time_tau(scene: Scene) -> float:
    """t_c of the error model: the shortest contact time (:func:`contact_times`) of a contact with a heavy
    bead (the reference kind), in tau; the shortest of all if no contact has one."""
    ref = scene.reference_kind
    times = contact_times(scene)
    return next((c.time_tau for c in times if ref in c.label.split(":")[0].split("-")), times[0].time_tau)


def shortest_contact_time_tau(scene: Scene) -> float:
    """The shortest contact time of any contact in the scene, in tau: the scale of the stable timestep.

    Stability follows the lightest, stiffest contact (validation/STABILITY.md), accuracy on the heavy
    beads follows :func:`heavy_contact_time_tau`.
    """
    return contact_times(scene)[0].time_tau


def reference_contact_time_tau(scene: Scene) -> float:
    """t_ref: the contact time of two heavy beads (the reference kind) meeting at V0, in tau."""
    b = bead_arrays(scene)
    i = next(n for n, bead in enumerate(scene.beads) if bead.kind == scene.reference_kind)
    e_eff = effective_modulus(b["E"][i], b["nu"][i], b["E"][i], b["nu"][i])
    return hertz_contact_time_s(b["mass"][i] / 2, b["radius"][i] / 2, e_eff, scene.v0_m_s) * math.sqrt(scene.zeta)


def scene_class(scene: Scene) -> str:
    """'coupled' if the scene has coupling beads, else 'uncoupled': which error curve applies."""
    return "coupled" if any(b.chain == CHAIN_COUPLING for b in scene.beads) else "uncoupled"


def error_constant(scene_kind: str, t_over_tc: float) -> float:
    """C(T) of the error model for ``scene_kind`` ('coupled' or 'uncoupled') at T = tau_end / t_ref.

    Interpolated log-linearly in T between the measured points; before the
    first point C is taken as that point's (the error only grows with time);
    beyond the last it is extrapolated exponentially in T at the mean rate of
    the table's second half, the fastest growth the measurement shows.
    """
    table = VERLET_ERROR_CONSTANT[scene_kind]
    ts = np.array([t for t, _ in table])
    logc = np.log([c for _, c in table])
    if t_over_tc <= ts[-1]:
        return float(np.exp(np.interp(t_over_tc, ts, logc)))
    mid = int(np.searchsorted(ts, ts[-1] / 2))
    slope = (logc[-1] - logc[mid]) / (ts[-1] - ts[mid])
    return float(np.exp(logc[-1] + max(slope, 0.0) * (t_over_tc - ts[-1])))


def check_tolerance(tol) -> float:
    """``tol`` as a float if it is a velocity tolerance in (0, 1) (units of V0), else SettingsError."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0.0 < tol < 1.0):
        raise SettingsError(f"--tol must be a number in (0, 1) (max |dv| / V0 on heavy beads), got {tol!r}")
    return float(tol)


def predicted_error(scene: Scene, dt_tau: float, tau_end: float) -> float:
    """The model's heavy-bead velocity error max |dv| / V0 of LAMMPS at ``dt_tau`` to ``tau_end`` (both tau)."""
    tc = heavy_contact_time_tau(scene)
    return error_constant(scene_class(scene), tau_end / reference_contact_time_tau(scene)) * (dt_tau / tc) ** 2


def dt_for_tolerance(scene: Scene, tol: float, tau_end: float) -> float:
    """The LAMMPS timestep (tau) whose heavy-bead velocity error stays under ``tol``, with a margin.

    Parameters
    ----------
    scene : Scene
    tol : float
        Tolerance on max |dv| / V0 over heavy beads and over tau <= tau_end, in (0, 1).
    tau_end : float
        Duration of the run, in tau (the error grows with it).

    Returns
    -------
    float
        dt in tau, from dt = t_c sqrt(tol / (SAFETY_FACTOR C(tau_end / t_ref))) (see the module
        docstring): the model's predicted error at that dt is tol / SAFETY_FACTOR.
    """
    tol = check_tolerance(tol)
    if not (math.isfinite(tau_end) and tau_end > 0):
        raise SettingsError(f"tau_end must be a finite number > 0, got {tau_end!r}")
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

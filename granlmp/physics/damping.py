"""Normal damping of the contacts: the one place the damping force of LAMMPS's granular models is written.

Every model of ``pair_style granular`` / ``fix wall/gran granular`` (LAMMPS's GRANULAR package,
gran_sub_mod_damping) adds, to the Hertz force k delta^(3/2) of an overlapping contact, a force along the
same normal of

    F_d = gamma d(delta)/dt,   gamma = g delta^p,

(repulsive while the beads close in, attractive while they part: LAMMPS does not clamp the total
unless asked with ``limit_damping``, and neither does granlmp), with, per model (m* the reduced mass, the
bead's for a wall; R* the reduced radius, the bead's for a wall; k the Hertz coefficient):

    velocity            gamma = eta_n                               g = eta_n,            p = 0
    mass_velocity       gamma = eta_n m*                            g = eta_n m*,         p = 0
    viscoelastic        gamma = eta_n m* a,  a = sqrt(R* delta)     g = eta_n m* sqrt R*, p = 1/2
    tsuji               gamma = eta sqrt(m* F_hertz / delta)        g = eta sqrt(m* k),   p = 1/4
                        eta = Marshall's (2009) eq. 53 fit in e
    coeff_restitution   the same, eta = -sqrt 5 ln e / sqrt(pi^2 + ln^2 e)

For coeff_restitution the collision of two free beads then returns e exactly, at every speed (the
motion is self-similar in the speed; tests/test_dissipation.py checks both engines against e). The
energy lost is the integral of the dissipated power sum gamma (d delta / dt)^2 over the contacts.

Who uses it: the reference solver's right-hand sides and the wall forces of its series, the deck (the
model names and coefficients of its pair_coeff and wall fixes), and the dissipated energy of LAMMPS's
series (from its frames).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.dissipation import DAMPING_MODELS, lookup

#: The exponent p of gamma = g delta^p of each model.
EXPONENT = {"velocity": 0.0, "mass_velocity": 0.0, "viscoelastic": 0.5, "tsuji": 0.25, "coeff_restitution": 0.25}
assert set(EXPONENT) == set(DAMPING_MODELS)


def restitution_damping_ratio(e: float) -> float:
    """eta of LAMMPS's coeff_restitution model for Hertz contacts: -sqrt(3/2) 2 sqrt(5/6) ln e /
    sqrt(pi^2 + ln^2 e) = -sqrt 5 ln e / sqrt(pi^2 + ln^2 e); 0 for e = 1."""
    log_e = math.log(e)
    return -math.sqrt(5.0) * log_e / math.sqrt(math.pi**2 + log_e**2)


def tsuji_damping_ratio(e: float) -> float:
    """eta of LAMMPS's tsuji model as the LAMMPS of the ``lammps`` wheel (2025.7.22) computes it: Marshall's
    (2009) eq. 53 fit in e. (Later LAMMPS sources multiply it by sqrt 2, for Tsuji's reduced mass; a
    collision then returns the e asked for, while this fit returns a higher one: 0.778 for e = 0.7. The
    reference follows the LAMMPS it is checked against; tests/test_dissipation.py holds the two equal.)"""
    return 1.2728 - 4.2783 * e + 11.087 * e**2 - 22.348 * e**3 + 27.467 * e**4 - 18.022 * e**5 + 4.8218 * e**6


def damping_factor(model: str, value: float, m_eff_kg, r_eff_m, k):
    """g of gamma = g delta^p (SI: N s / m^(1 + p)) for contacts of reduced masses ``m_eff_kg``, reduced radii
    ``r_eff_m`` and Hertz coefficients ``k`` (floats or arrays)."""
    if model == "velocity":
        return value + 0.0 * np.asarray(k)
    if model == "mass_velocity":
        return value * np.asarray(m_eff_kg)
    if model == "viscoelastic":
        return value * np.asarray(m_eff_kg) * np.sqrt(r_eff_m)
    eta = restitution_damping_ratio(value) if model == "coeff_restitution" else tsuji_damping_ratio(value)
    return eta * np.sqrt(np.asarray(m_eff_kg) * k)


@dataclass(frozen=True, eq=False)
class ContactDamping:
    """g and p of every contact of a network (SI), pairs then walls, in the network's order (0 where undamped)."""

    pair_g: np.ndarray
    pair_p: np.ndarray
    wall_g: np.ndarray
    wall_p: np.ndarray

    def pair_force(self, delta, rate):
        """gamma d(delta)/dt of each pair (N) at overlaps ``delta`` (m, positive in compression) and their rates
        (m/s); zero where apart."""
        return damping_force(self.pair_g, self.pair_p, delta, rate)

    def wall_force(self, delta, rate):
        """The same for the bead-wall contacts."""
        return damping_force(self.wall_g, self.wall_p, delta, rate)


def damping_force(g, p, delta, rate):
    """g delta^p rate where the contact overlaps (delta > 0), else 0: the law, for arrays in any consistent units."""
    on = delta > 0.0
    return np.where(on, g * np.where(on, delta, 1.0) ** p * rate, 0.0)


def contact_damping(prepared) -> ContactDamping | None:
    """The damping of every contact of ``prepared`` (a PreparedScene), or None if no contact dissipates."""
    scene, net = prepared.scene, prepared.network
    entries = [d for d in scene.damping if d.dissipates]
    if not entries:
        return None
    material = [b.material for b in prepared.beads]
    mass, radius = prepared.mass, prepared.radius

    def per_contact(pairs, m_eff, r_eff, k):
        g, p = np.zeros(len(pairs)), np.zeros(len(pairs))
        for n, (ma, mb) in enumerate(pairs):
            d = lookup(scene.damping, ma, mb)
            if d is not None and d.dissipates:
                g[n] = damping_factor(d.model, d.value, m_eff[n], r_eff[n], k[n])
                p[n] = EXPONENT[d.model]
        return g, p

    i, j = net.pair_i, net.pair_j
    pair_g, pair_p = per_contact([(material[a], material[b]) for a, b in zip(i.tolist(), j.tolist())],
                                 mass[i] * mass[j] / (mass[i] + mass[j]),
                                 radius[i] * radius[j] / (radius[i] + radius[j]), net.pair_k)
    walls = prepared.walls
    b = net.wall_bead
    wall_g, wall_p = per_contact([(material[n], walls[w].material) for n, w in zip(b.tolist(), net.wall_index.tolist())],
                                 mass[b], radius[b], net.wall_k)
    return ContactDamping(pair_g=pair_g, pair_p=pair_p, wall_g=wall_g, wall_p=wall_p)


def dissipated_power(prepared, ux, uy, vx, vy, time_s=None) -> np.ndarray:
    """The power the damping takes out of the motion (W) in each frame of displacements u (m) and velocities
    v (m/s), arrays (n_frames, n_beads): sum gamma (d delta / dt)^2 over the contacts; zeros if undamped. A scene
    with moved walls needs the frames' times ``time_s`` (s)."""
    damping = prepared.damping
    n_frames = np.shape(ux)[0]
    if damping is None:
        return np.zeros(n_frames)
    net = prepared.network
    delta, rate = pair_overlap_rates(prepared, ux, uy, vx, vy)
    power = (damping.pair_force(delta, rate) * rate).sum(axis=1)
    b, normal = net.wall_bead, net.wall_normal
    wall_delta = -net.wall_gap_m - (ux[:, b] * normal[:, 0] + uy[:, b] * normal[:, 1])
    wall_rate = -(vx[:, b] * normal[:, 0] + vy[:, b] * normal[:, 1])
    if prepared.wall_drives is not None:
        wall_delta = wall_delta + prepared.wall_shift_m(time_s)
        wall_rate = wall_rate + prepared.wall_drives.contact_speed_m_s(time_s)
    return power + (damping.wall_force(wall_delta, wall_rate) * wall_rate).sum(axis=1)


def pair_overlap_rates(prepared, ux, uy, vx, vy):
    """(delta, d delta / dt) of every network pair in each frame of displacements u (m) and velocities v (m/s),
    arrays (n_frames, n_beads): the overlaps (m, positive in compression) and their rates (m/s)."""
    net = prepared.network
    i, j = net.pair_i, net.pair_j
    d0 = prepared.offsets(i, j)
    dx = d0[:, 0] + (ux[:, j] - ux[:, i])
    dy = d0[:, 1] + (uy[:, j] - uy[:, i])
    dist = np.sqrt(dx * dx + dy * dy)
    delta = net.pair_contact_m - dist
    rate = -((vx[:, j] - vx[:, i]) * dx + (vy[:, j] - vy[:, i]) * dy) / dist
    return delta, rate


def dissipated_energy_from_frames(time_s: np.ndarray, power_w: np.ndarray) -> np.ndarray:
    """The energy dissipated up to each frame (J): the power integrated over the frames by Simpson's rule
    (cumulative; uniform frames), accurate while the frames resolve the contacts' durations."""
    from scipy.integrate import cumulative_simpson

    if len(time_s) < 3:
        return np.concatenate([[0.0], np.cumsum(0.5 * (power_w[1:] + power_w[:-1]) * np.diff(time_s))])
    return cumulative_simpson(power_w, x=time_s, initial=0.0)

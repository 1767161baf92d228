"""Units: SI inside granlmp, the paper's dimensionless variables as explicit conversions.

The paper (eq. 5) scales lengths by the heavy-bead radius R1 and time by
sqrt(zeta), with

    zeta = E / (2 sqrt(2) pi rho R1^2 (1 - nu^2))       [1/s^2]

which makes the heavy-heavy Hertz coefficient divided by the heavy mass equal
to one in the scaled equations. Then

    tau    = sqrt(zeta) * t
    V0_bar = V0 / (sqrt(zeta) * R1)

The conversions between SI and these variables are the functions below; the other modules call them
rather than write sqrt(zeta) themselves. Two forms of tau -> s exist on purpose: :func:`seconds_from_tau`
divides by sqrt(zeta), :func:`seconds_per_tau` is the factor 1 / sqrt(zeta) for products; they differ in
the last bit, and each stage keeps the one it has always used, so that decks and series stay the same
bit for bit.
"""

from __future__ import annotations

import math


def zeta(youngs_modulus_pa: float, density_kg_m3: float, poisson_ratio: float,
         radius_m: float) -> float:
    """Time-scale factor zeta of the paper's eq. 5, in 1/s^2."""
    return youngs_modulus_pa / (
        2.0 * math.sqrt(2.0) * math.pi * density_kg_m3 * radius_m**2 * (1.0 - poisson_ratio**2)
    )


def seconds_per_tau(zeta_per_s2: float) -> float:
    """Duration of one unit of dimensionless time tau, in s (the factor of a product)."""
    return 1.0 / math.sqrt(zeta_per_s2)


def seconds_from_tau(tau, zeta_per_s2: float):
    """A time (float or array) in tau, in s: tau / sqrt(zeta)."""
    return tau / math.sqrt(zeta_per_s2)


def tau_from_seconds(t_s, zeta_per_s2: float):
    """A time (float or array) in s, in tau: t sqrt(zeta)."""
    return t_s * math.sqrt(zeta_per_s2)


def velocity_scale(zeta_per_s2: float, radius_m: float) -> float:
    """The velocity that V0_bar = 1 stands for: sqrt(zeta) * R1, in m/s."""
    return math.sqrt(zeta_per_s2) * radius_m


def v0_from_v0_bar(v0_bar: float, zeta_per_s2: float, radius_m: float) -> float:
    """Impact velocity in m/s from the paper's dimensionless V0_bar."""
    return v0_bar * velocity_scale(zeta_per_s2, radius_m)


def v0_bar_from_v0(v0_m_s: float, zeta_per_s2: float, radius_m: float) -> float:
    """The paper's dimensionless V0_bar from an impact velocity in m/s."""
    return v0_m_s / velocity_scale(zeta_per_s2, radius_m)


def hertz_coefficient_scale(r1_m: float, zeta_per_s2: float, m1_kg: float) -> float:
    """Factor from a Hertz coefficient k (N/m^1.5) to the paper's kbar: sqrt(R1) / (zeta m1), m1 the
    reference bead's mass (kbar / mbar of two heavy beads is then exactly 1)."""
    return math.sqrt(r1_m) / (zeta_per_s2 * m1_kg)


def energy_scale(zeta_per_s2: float, r1_m: float, m1_kg: float) -> float:
    """J per unit of the dimensionless energy 1/2 mbar q'^2 (mbar = m / m1, q = u / R1, time tau): m1 zeta R1^2."""
    return m1_kg * zeta_per_s2 * r1_m**2


def force_scale(r1_m: float, zeta_per_s2: float, m1_kg: float) -> float:
    """Factor from a force (N) to the units of kbar delta^1.5 in the reference's equations: 1 / (m1 R1 zeta)."""
    return 1.0 / (m1_kg * r1_m * zeta_per_s2)


def damping_coefficient_scale(r1_m: float, zeta_per_s2: float, m1_kg: float, p):
    """Factor from a damping factor g of gamma = g delta^p (N s / m^(1 + p)) to the reference's gbar, so that
    gbar delta_bar^p delta_bar' is the damping force in the units of kbar delta^1.5: R1^p / (sqrt(zeta) m1)
    (the force g (R1 delta_bar)^p R1 sqrt(zeta) delta_bar', over m1 R1 zeta)."""
    return r1_m**p / (math.sqrt(zeta_per_s2) * m1_kg)

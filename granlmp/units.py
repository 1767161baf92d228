"""Units: SI inside granlmp, the paper's dimensionless variables as explicit conversions.

The paper (eq. 5) scales lengths by the heavy-bead radius R1 and time by
sqrt(zeta), with

    zeta = E / (2 sqrt(2) pi rho R1^2 (1 - nu^2))       [1/s^2]

which makes the heavy-heavy Hertz coefficient divided by the heavy mass equal
to one in the scaled equations. Then

    tau    = sqrt(zeta) * t
    V0_bar = V0 / (sqrt(zeta) * R1)

Every conversion between SI and these variables goes through this module.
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
    """Duration of one unit of dimensionless time tau, in s."""
    return 1.0 / math.sqrt(zeta_per_s2)


def velocity_scale(zeta_per_s2: float, radius_m: float) -> float:
    """The velocity that V0_bar = 1 stands for: sqrt(zeta) * R1, in m/s."""
    return math.sqrt(zeta_per_s2) * radius_m


def v0_from_v0_bar(v0_bar: float, zeta_per_s2: float, radius_m: float) -> float:
    """Impact velocity in m/s from the paper's dimensionless V0_bar."""
    return v0_bar * velocity_scale(zeta_per_s2, radius_m)


def v0_bar_from_v0(v0_m_s: float, zeta_per_s2: float, radius_m: float) -> float:
    """The paper's dimensionless V0_bar from an impact velocity in m/s."""
    return v0_m_s / velocity_scale(zeta_per_s2, radius_m)

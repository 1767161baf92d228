"""Analytic anchors that several test files use, computed here independently of granlmp.

The two-sphere collision (Hertz; Johnson, Contact Mechanics; SPEC sec. 2): two spheres closing at
speed v under F = k delta^1.5 obey m* delta'' = -k delta^1.5. Energy conservation gives the largest overlap
delta_max = (5 m* v^2 / (4 k))^(2/5) and, for the compression from v to rest,
t = (delta_max / v) * int_0^1 dx / sqrt(1 - x^(5/2)) = (delta_max / v) * (2/5) B(2/5, 1/2); the contact lasts twice
that. With k = 4/3 E* sqrt(R*) this is t_c = CONTACT_TIME_FACTOR (m*^2 / (R* E*^2 v))^(1/5), where the factor is
2 (2/5) B(2/5, 1/2) (15/16)^(2/5) = 2.8682657 exactly; Johnson prints it rounded, 2.868 (9.3e-5 below).
"""

from __future__ import annotations

import math

from scipy.special import beta

#: 2 (2/5) B(2/5, 1/2) (15/16)^(2/5) = 2.8682656991953315 (Johnson's 2.868, unrounded).
CONTACT_TIME_FACTOR = 2.0 * 0.4 * float(beta(0.4, 0.5)) * (15.0 / 16.0) ** 0.4


def e_star(e1, nu1, e2, nu2):
    """Eq. 2's effective modulus E* = E1 E2 / (E1 (1 - nu2^2) + E2 (1 - nu1^2)), Pa."""
    return e1 * e2 / (e1 * (1 - nu2**2) + e2 * (1 - nu1**2))


def contact_time_s(m_eff, r_eff, e_eff, v):
    """Duration of a two-sphere Hertz collision at approach speed v (SI), from the exact factor above."""
    return CONTACT_TIME_FACTOR * (m_eff**2 / (r_eff * e_eff**2 * v)) ** 0.2


def max_overlap_m(m_eff, r_eff, e_eff, v):
    """Largest overlap of that collision, (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) (SPEC sec. 2), m."""
    return (15.0 * m_eff * v**2 / (16.0 * e_eff * math.sqrt(r_eff))) ** 0.4


def nesterenko_speed_m_s(youngs_pa, poisson, density, v_max):
    """Speed of Nesterenko's solitary wave in a chain of equal spheres whose largest bead velocity is v_max (SPEC
    sec. 2): V_s = (16/25)^(1/5) c^(4/5) v_max^(1/5), c^2 = 2 E / (pi rho (1 - nu^2)); m/s."""
    c = math.sqrt(2.0 * youngs_pa / (math.pi * density * (1.0 - poisson**2)))
    return (16.0 / 25.0) ** 0.2 * c**0.8 * v_max**0.2

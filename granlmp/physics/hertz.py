"""The Hertz contact law: the one place its force, energy, stiffness, coefficients and contact time are written.

Normal force only (paper eqs. 1-3): F = k delta_+^(3/2), delta the overlap (zero when apart), with

    sphere-sphere   k   = 4/3 E* sqrt(R_i R_j / (R_i + R_j))
    sphere-wall     k_w = 4/3 E* sqrt(R_b)            (the wall's curvature radius to infinity)
    E* = E_1 E_2 / (E_1 (1 - nu_2^2) + E_2 (1 - nu_1^2))

potential energy (2/5) k delta^(5/2), stiffness dF/d delta = (3/2) k delta^(1/2), and the two-sphere
collision's contact time at approach speed v (Johnson, Contact Mechanics; SPEC sec. 2):
2.86827 (m*^2 / (R* E*^2 v))^(1/5) (Johnson prints 2.868), and its largest overlap
(15 m* v^2 / (16 E* sqrt(R*)))^(2/5), at which the force peaks.

Who uses it: the contact network (coefficients), the energies of every series, the reference solver's
numpy right-hand side (:meth:`HertzLaw.force`) and its compiled kernels (:meth:`HertzLaw.force_of_overlap`,
compiled by numba from this very function), the LAMMPS deck (its pair and wall models are named here:
:attr:`HertzLaw.lammps_normal_model`), and the timestep rule (contact times). A new contact law is a new
class with these methods.
"""

from __future__ import annotations

import math

import numpy as np


class HertzLaw:
    """Frictionless, undamped Hertz contact (paper eqs. 1-3). Floats or numpy arrays throughout."""

    #: The 4/3 of k = 4/3 E* sqrt(R*).
    PREFACTOR = 4.0 / 3.0
    #: The two-sphere contact time's prefactor, exact: 2 (2/5) B(2/5, 1/2) (15/16)^(2/5) = 2.86827 (twice the time
    #: of a mu x'' = -k x^1.5 compression from speed v to rest, in the units of Johnson's 2.868, which it rounds).
    CONTACT_TIME_FACTOR = 2.0 * 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9) * (15.0 / 16.0) ** 0.4
    #: LAMMPS's granular normal model of this law: F = 4/3 E* sqrt(R*) delta^1.5 with E* from each pair's E
    #: and nu (pair_style granular, fix wall/gran granular); a damping and a tangential model must be named
    #: beside it, and zero coefficients switch them off.
    lammps_normal_model = "hertz/material"
    lammps_switched_off = "tangential linear_nohistory 0.0 0.0"
    #: The single-stiffness pair style of the same force for scenes of one material: F = Kn delta sqrt(R* delta)
    #: with Kn = 4/3 E*, about twice as fast as pair_style granular (validation/deck_choices.md).
    lammps_history_style = "gran/hertz/history"

    @staticmethod
    def effective_modulus(e1_pa, nu1, e2_pa, nu2):
        """E* = E1 E2 / (E1 (1 - nu2^2) + E2 (1 - nu1^2)), in Pa."""
        return e1_pa * e2_pa / (e1_pa * (1.0 - nu2**2) + e2_pa * (1.0 - nu1**2))

    def pair_coefficient(self, e1_pa, nu1, r1_m, e2_pa, nu2, r2_m):
        """Sphere-sphere coefficient k of eq. 2, in N/m^1.5."""
        return self.PREFACTOR * self.effective_modulus(e1_pa, nu1, e2_pa, nu2) * np.sqrt(r1_m * r2_m / (r1_m + r2_m))

    def wall_coefficient(self, e_bead_pa, nu_bead, r_bead_m, e_wall_pa, nu_wall):
        """Sphere-plane coefficient k_w of eq. 3, in N/m^1.5."""
        return self.PREFACTOR * self.effective_modulus(e_bead_pa, nu_bead, e_wall_pa, nu_wall) * np.sqrt(r_bead_m)

    def history_stiffness(self, e_star_pa: float) -> float:
        """Kn of LAMMPS's gran/hertz/history for a pair of effective modulus E*: 4/3 E* (Pa)."""
        return self.PREFACTOR * e_star_pa

    @staticmethod
    def force(k, delta):
        """Normal force magnitude k delta_+^(3/2), N."""
        return k * np.maximum(delta, 0.0) ** 1.5

    @staticmethod
    def force_of_overlap(k: float, delta: float) -> float:
        """The force of one contact known to overlap (delta > 0), in scalar arithmetic: k delta sqrt(delta).

        Plain Python on floats, so that the compiled kernels compile this very function
        (:mod:`granlmp.engines.reference.kernels`).
        """
        return k * delta * math.sqrt(delta)

    @staticmethod
    def energy(k, delta, out=None):
        """Potential energy (2/5) k delta_+^(5/2), J (into ``out`` if given)."""
        return np.multiply(0.4 * k, np.maximum(delta, 0.0) ** 2.5, out=out)

    @staticmethod
    def overlap_of_energy(k, energy):
        """The overlap (m) whose energy is ``energy`` (J): the inverse of :meth:`energy`."""
        return (energy / (0.4 * k)) ** 0.4

    @staticmethod
    def stiffness(k, delta):
        """dF/d delta = (3/2) k delta_+^(1/2), N/m."""
        return 1.5 * k * np.sqrt(np.maximum(delta, 0.0))

    def contact_time_s(self, m_eff_kg, r_eff_m, e_eff_pa, speed_m_s):
        """Duration of a two-sphere collision, s: 2.86827 (m*^2 / (R* E*^2 v))^(1/5).

        m* = m_i m_j / (m_i + m_j) (kg), R* = R_i R_j / (R_i + R_j) (m), E* of eq. 2 (Pa), v the approach
        speed (m/s). A bead on a wall: m* = m, R* = R.
        """
        return self.CONTACT_TIME_FACTOR * (m_eff_kg**2 / (r_eff_m * e_eff_pa**2 * speed_m_s)) ** 0.2

    def collision_peak_force_n(self, m_eff_kg, r_eff_m, e_eff_pa, speed_m_s):
        """The largest force of a two-sphere collision at approach speed v, N: k delta_max^(3/2) with
        delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) (Johnson; the arguments as :meth:`contact_time_s`'s)."""
        delta_max = (15.0 * m_eff_kg * speed_m_s**2 / (16.0 * e_eff_pa * math.sqrt(r_eff_m))) ** 0.4
        return self.PREFACTOR * e_eff_pa * math.sqrt(r_eff_m) * delta_max**1.5


#: The contact law of every scene.
HERTZ = HertzLaw()

"""Friction in the deck: the tangential and rolling words of a pair of materials' contacts (granlmp/model/friction.py).

``pair_style granular`` and ``fix wall/gran`` take, after the normal and damping models, a tangential model
(``tangential mindlin k xgammat mu``: k_t = k a, k = 8 G* of the materials; ``tangential linear_history k_t xgammat
mu``) and optionally ``rolling sds k_r gamma_r mu_r``. A frictionless contact keeps
the law's switched-off tangential model (HertzLaw.lammps_switched_off), so that frictionless decks are what they
were. Beads with friction spin: the deck then integrates with ``fix nve/sphere`` (moment of inertia 2/5 m R^2)
and dumps each bead's spin about z.
"""

from __future__ import annotations

from ...model.friction import friction_between
from ...physics.friction import mindlin_coefficient

#: The dump column of a bead's spin about z (rad/s), in frictional decks.
SPIN_COLUMN = "omegaz"


def _num(x: float) -> str:
    return repr(float(x))


def tangential_words(scene, law, material_a: str, material_b: str) -> str:
    """The tangential (and rolling) models of the contacts between two materials, as pair_coeff and fix wall/gran
    words. Mindlin's k_t / a is given (8 G* of the two materials, granlmp/physics/friction.py), not LAMMPS's NULL,
    which would derive it from the E and nu the deck gives LAMMPS for the normal force (those of a pair of one
    material only)."""
    f = friction_between(scene.friction, material_a, material_b)
    if f is None or not f.acts:
        return law.lammps_switched_off
    if f.model == "mindlin":
        a, b = scene.material(material_a), scene.material(material_b)
        stiffness = _num(mindlin_coefficient(a.youngs_modulus_pa, a.poisson_ratio, b.youngs_modulus_pa,
                                             b.poisson_ratio))
    else:
        stiffness = _num(f.k_t_n_m)
    words = f"tangential {f.model} {stiffness} {_num(f.damping)} {_num(f.mu)}"
    if f.rolls:
        words += f" rolling sds {_num(f.rolling_k)} {_num(f.rolling_damping)} {_num(f.rolling_mu)}"
    return words

"""Friction: the tangential (and rolling) resistance of the contacts between two materials.

A :class:`Friction` names a pair of materials (a bead-wall contact counts as the bead's and the wall's material,
as damping does, granlmp/model/dissipation.py) and LAMMPS's tangential model of ``pair_style granular`` and
``fix wall/gran`` for it (:data:`TANGENTIAL_MODELS`): a spring on the contact's elastic tangential displacement,
which LAMMPS keeps per contact (its history), rotated with the contact and capped by Coulomb's law at mu F_n
(the contact slides there), with a tangential damping ``damping`` times the normal damping's coefficient (zero
for an undamped contact). ``rolling_k``, ``rolling_damping`` and ``rolling_mu`` add LAMMPS's ``rolling sds``
resistance (a spring, a damper and a Coulomb cap on the relative rolling). Contacts of pairs not listed are
frictionless (LAMMPS's ``tangential linear_nohistory 0 0``), as in the paper.

With friction the beads spin: in the plane, about z, with the moment of inertia 2/5 m R^2 of a sphere.

This module describes and validates; it computes no force.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import SceneError
from . import validate as v

#: LAMMPS's tangential models with a history that granlmp takes, and what their stiffness ``k_t`` is.
TANGENTIAL_MODELS = {
    "mindlin": "k_t = 8 G* a (a the contact radius, G* from the materials' E and nu): Mindlin's, for Hertz",
    "linear_history": "k_t in N/m, constant",
}
#: Models LAMMPS has that granlmp does not take (and why), for the error message.
NOT_TAKEN = {"linear_nohistory": "it has no elastic tangential displacement: friction as a viscous force only",
             "mindlin_rescale": "granlmp takes mindlin", "mindlin/force": "granlmp takes mindlin",
             "mindlin_rescale/force": "granlmp takes mindlin"}


@dataclass(frozen=True)
class Friction:
    """Friction of the contacts between ``materials`` (two names, any order; the same twice for a material with
    itself): Coulomb's ``mu`` (>= 0), the tangential ``model`` (:data:`TANGENTIAL_MODELS`), its stiffness
    ``k_t_n_m`` (linear_history only, N/m), the tangential ``damping`` (LAMMPS's xgammat: a multiple of the normal
    damping's coefficient) and the rolling resistance (``rolling_k`` N/m, ``rolling_damping`` N s/m,
    ``rolling_mu``; all zero: none)."""

    materials: tuple[str, str]
    mu: float
    model: str = "mindlin"
    k_t_n_m: float | None = None
    damping: float = 0.0
    rolling_k: float = 0.0
    rolling_damping: float = 0.0
    rolling_mu: float = 0.0

    def __post_init__(self):
        mats = tuple(self.materials) if isinstance(self.materials, (list, tuple)) else (self.materials,)
        if len(mats) != 2 or not all(isinstance(m, str) and m for m in mats):
            raise SceneError(f"friction: materials must be two material names, got {self.materials!r}")
        object.__setattr__(self, "materials", tuple(sorted(mats)))
        where = f"friction of {'-'.join(self.materials)}"
        if self.model not in TANGENTIAL_MODELS:
            why = (f"is not one granlmp takes ({NOT_TAKEN[self.model]})" if self.model in NOT_TAKEN else
                   "is not one of LAMMPS's granular tangential models")
            raise SceneError(f"{where}: tangential model {self.model!r} {why}. Please choose one of: "
                             f"{', '.join(TANGENTIAL_MODELS)}")
        for name in ("mu", "damping", "rolling_k", "rolling_damping", "rolling_mu"):
            value = v.finite(f"{where}: {name}", getattr(self, name))
            if value < 0.0:
                raise SceneError(f"{where}: {name} must be >= 0, got {value!r}")
            object.__setattr__(self, name, value)
        if self.model == "linear_history":
            if self.k_t_n_m is None:
                raise SceneError(f"{where}: linear_history needs its stiffness k_t_n_m (N/m)")
            object.__setattr__(self, "k_t_n_m", v.positive(f"{where}: k_t_n_m", self.k_t_n_m))
        elif self.k_t_n_m is not None:
            raise SceneError(f"{where}: mindlin takes its stiffness from the materials (8 G* a); it takes no k_t_n_m")
        rolling = (self.rolling_k, self.rolling_damping, self.rolling_mu)
        if any(rolling) and not (self.rolling_k > 0.0 and self.rolling_mu > 0.0):
            raise SceneError(f"{where}: rolling resistance needs rolling_k > 0 and rolling_mu > 0 (rolling_damping "
                             f"may be 0), got {rolling}")

    @property
    def rolls(self) -> bool:
        """Whether the contacts resist rolling."""
        return self.rolling_k > 0.0

    @property
    def acts(self) -> bool:
        """Whether the contacts carry any tangential force or rolling torque at all."""
        return self.mu > 0.0 or self.rolls

    def to_dict(self) -> dict:
        out = {"materials": list(self.materials), "mu": self.mu, "model": self.model}
        if self.k_t_n_m is not None:
            out["k_t_n_m"] = self.k_t_n_m
        for name in ("damping", "rolling_k", "rolling_damping", "rolling_mu"):
            if getattr(self, name):
                out[name] = getattr(self, name)
        return out


def friction_from_list(items: Any) -> tuple[Friction, ...]:
    """The [[friction]] tables of a scene file (or Friction objects), one per pair of materials."""
    if not isinstance(items, (list, tuple)):
        raise SceneError(f"friction must be a list of tables of materials and mu, got {items!r}")
    out = []
    for n, item in enumerate(items, start=1):
        if not isinstance(item, Friction):
            item = v.table(f"friction {n}", item)
            v.keys(f"[[friction]] {n}", item, required={"materials", "mu"},
                   optional={"model", "k_t_n_m", "damping", "rolling_k", "rolling_damping", "rolling_mu"})
            item = Friction(**item)
        out.append(item)
    pairs = [f.materials for f in out]
    for pair in pairs:
        if pairs.count(pair) > 1:
            raise SceneError(f"friction of {'-'.join(pair)} is given twice")
    return tuple(sorted(out, key=lambda f: f.materials))


def friction_between(friction: tuple[Friction, ...], material_a: str, material_b: str) -> Friction | None:
    """The friction of contacts between two materials, or None (frictionless)."""
    pair = tuple(sorted((material_a, material_b)))
    for f in friction:
        if f.materials == pair:
            return f
    return None

"""Dissipation: the normal damping of the contacts between two materials (LAMMPS's granular damping models).

A :class:`Damping` names a pair of materials (a bead-wall contact counts as the bead's and the wall's
material), one of LAMMPS's normal damping models of ``pair_style granular`` and ``fix wall/gran``
(:data:`DAMPING_MODELS`) and its coefficient. Every model adds the force gamma(delta) d(delta)/dt to the
Hertz force of an overlapping contact; the physics layer (:mod:`granlmp.physics.damping`) writes the
gamma of each. Contacts of pairs not listed are undamped, and the paper's scenes list none.

This module describes and validates; it computes no force.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import SceneError
from . import validate as v

#: The models, with what their coefficient is (and its unit). coeff_restitution and tsuji take the
#: coefficient of restitution e of a binary collision; the others a damping coefficient eta_n.
DAMPING_MODELS = {
    "coeff_restitution": "e, the coefficient of restitution of a binary collision, in (0, 1]",
    "tsuji": "e in (0, 1], through Marshall's (2009) fit of Tsuji's damping (returns a higher e than asked)",
    "viscoelastic": "eta_n in 1/(m s): gamma = eta_n m* a, a = sqrt(R* delta) the contact radius",
    "mass_velocity": "eta_n in 1/s: gamma = eta_n m*",
    "velocity": "eta_n in N s/m (kg/s): gamma = eta_n",
}
RESTITUTION_MODELS = ("coeff_restitution", "tsuji")


@dataclass(frozen=True)
class Damping:
    """Normal damping of the contacts between ``materials`` (two names, in any order; the same name twice
    for a material with itself): ``model`` (one of :data:`DAMPING_MODELS`) with coefficient ``value``."""

    materials: tuple[str, str]
    model: str
    value: float

    def __post_init__(self):
        mats = tuple(self.materials) if isinstance(self.materials, (list, tuple)) else (self.materials,)
        if len(mats) != 2 or not all(isinstance(m, str) and m for m in mats):
            raise SceneError(f"damping: materials must be two material names, got {self.materials!r}")
        object.__setattr__(self, "materials", tuple(sorted(mats)))
        if self.model not in DAMPING_MODELS:
            raise SceneError(f"damping of {'-'.join(mats)}: model {self.model!r} is not a valid damping model. "
                             f"Please choose one of: {', '.join(DAMPING_MODELS)}")
        value = v.finite(f"damping of {'-'.join(mats)}: value", self.value)
        if self.model in RESTITUTION_MODELS:
            if not 0.0 < value <= 1.0:
                raise SceneError(f"damping of {'-'.join(mats)}: a coefficient of restitution must lie in (0, 1], "
                                 f"got {value!r} (1 is elastic)")
        elif value < 0.0:
            raise SceneError(f"damping of {'-'.join(mats)}: {self.model} takes {DAMPING_MODELS[self.model]}, "
                             f">= 0; got {value!r}")
        object.__setattr__(self, "value", value)

    @property
    def dissipates(self) -> bool:
        """Whether the contacts lose energy at all (e = 1 and eta_n = 0 do not)."""
        return self.value != (1.0 if self.model in RESTITUTION_MODELS else 0.0)

    def to_dict(self) -> dict:
        return {"materials": list(self.materials), "model": self.model, "value": self.value}


def damping_from_list(items: Any) -> tuple[Damping, ...]:
    """The [[damping]] tables of a scene file (or Damping objects), one per pair of materials."""
    if not isinstance(items, (list, tuple)):
        raise SceneError(f"damping must be a list of tables of materials, model and value, got {items!r}")
    out = []
    for n, item in enumerate(items, start=1):
        if not isinstance(item, Damping):
            item = v.table(f"damping {n}", item)
            v.keys(f"[[damping]] {n}", item, required={"materials", "model", "value"})
            item = Damping(**item)
        out.append(item)
    pairs = [d.materials for d in out]
    for pair in pairs:
        if pairs.count(pair) > 1:
            raise SceneError(f"damping of {'-'.join(pair)} is given twice")
    return tuple(sorted(out, key=lambda d: d.materials))


def lookup(damping: tuple[Damping, ...], material_a: str, material_b: str) -> Damping | None:
    """The damping of contacts between two materials, or None (undamped)."""
    pair = tuple(sorted((material_a, material_b)))
    for d in damping:
        if d.materials == pair:
            return d
    return None


def check_materials(entries, known: Mapping[str, Any], what: str = "damping") -> None:
    """SceneError for an entry (a damping, or another property of a pair of materials: ``what``) naming a
    material the scene does not have."""
    for d in entries:
        for m in d.materials:
            if m not in known:
                raise SceneError(f"{what} names material {m!r}, which the scene does not have. Please choose "
                                 f"from: {', '.join(known)}")

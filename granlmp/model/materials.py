"""Materials and bead kinds: what a bead is made of and how big it is (SI units)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import SceneError
from . import validate as v


@dataclass(frozen=True)
class Material:
    """An isotropic elastic material.

    Parameters
    ----------
    name : str
    youngs_modulus_pa : float
        Young's modulus E, in Pa (steel: 193e9; the paper's "193 MPa" is a typo).
    poisson_ratio : float
        nu, in (-1, 0.5).
    density_kg_m3 : float
        rho, in kg/m^3.
    """

    name: str
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float

    def __post_init__(self):
        where = f"material {self.name!r}"
        v.name("material name", self.name)
        object.__setattr__(self, "youngs_modulus_pa", v.positive(f"{where}: youngs_modulus_pa", self.youngs_modulus_pa))
        nu = v.finite(f"{where}: poisson_ratio", self.poisson_ratio)
        if not -1.0 < nu < 0.5:
            raise SceneError(f"{where}: poisson_ratio must lie in (-1, 0.5), got {nu!r}")
        object.__setattr__(self, "poisson_ratio", nu)
        object.__setattr__(self, "density_kg_m3", v.positive(f"{where}: density_kg_m3", self.density_kg_m3))
        v.within(f"{where}: youngs_modulus_pa", self.youngs_modulus_pa, v.POSSIBLE_E_PA, "Pa")
        v.within(f"{where}: density_kg_m3", self.density_kg_m3, v.POSSIBLE_DENSITY_KG_M3, "kg/m^3")
        v.magnitude_warnings(where, self.youngs_modulus_pa, self.density_kg_m3)


@dataclass(frozen=True)
class BeadKind:
    """A kind of bead: its radius (m) and material name."""

    name: str
    radius_m: float
    material: str

    def __post_init__(self):
        v.name("kind name", self.name)
        object.__setattr__(self, "radius_m", v.positive(f"kind {self.name!r}: radius_m", self.radius_m))
        v.within(f"kind {self.name!r}: radius_m", self.radius_m, v.POSSIBLE_RADIUS_M, "m")
        v.radius_warning(f"kind {self.name!r}: radius_m", self.radius_m)
        v.name(f"kind {self.name!r}: material", self.material)


#: The paper's beads: stainless steel (SPEC sec. 2; the paper prints "193 MPa", a typo for GPa).
STEEL = Material("steel", youngs_modulus_pa=193e9, poisson_ratio=0.3, density_kg_m3=7930.0)

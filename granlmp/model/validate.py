"""Validators of the model layer: each checks one value and returns it, naming the field and what would be valid.

Also the plausibility ranges that make a valid value of a suspicious magnitude (a modulus in MPa, a
radius in mm) a :class:`UnitsWarning` rather than an error, and the table/key checks of the TOML readers.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Iterable, Mapping

from ..errors import SceneError


class UnitsWarning(UserWarning):
    """A value is valid but of a magnitude that suggests the wrong unit."""


#: Ranges outside which a value is accepted with a warning that its unit is probably wrong (SI expected).
#: E below 1 GPa is a soft polymer or rubber, not a metal or glass; diamond is 1.1e12 Pa.
#: Density: aerogels ~1e2, osmium 2.3e4 kg/m^3.
PLAUSIBLE_E_PA = (1e9, 2e12)
PLAUSIBLE_DENSITY_KG_M3 = (100.0, 3e4)
PLAUSIBLE_RADIUS_M = (1e-6, 1.0)
#: Hard limits: outside them no material exists, and products of the scales would overflow.
POSSIBLE_E_PA = (1.0, 1e15)
POSSIBLE_DENSITY_KG_M3 = (1e-3, 1e6)
POSSIBLE_RADIUS_M = (1e-9, 1e3)


def finite(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"{where} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(f"{where} must be finite, got {value!r}")
    return value


def positive(where: str, value: Any) -> float:
    value = finite(where, value)
    if value <= 0.0:
        raise SceneError(f"{where} must be > 0, got {value!r}")
    return value


def positive_int(where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(f"{where} must be a whole number, got {value!r}")
    if value < 1:
        raise SceneError(f"{where} must be >= 1, got {value!r}")
    return value


def name(where: str, value: Any, dots: bool = False) -> str:
    """``value`` if it is a name: letters, digits, '-' and '_' (kinds and materials become LAMMPS group and fix
    ids, which allow no more); with ``dots`` also '.', but not first (a scene's name becomes a run directory's:
    'chain100-0.0001' is one, '.hidden' would hide it)."""
    if not isinstance(value, str) or not value.strip():
        raise SceneError(f"{where} must be a non-empty string, got {value!r}")
    allowed = "-_." if dots else "-_"
    if not all(c.isalnum() or c in allowed for c in value) or value.startswith("."):
        extra = ", '.' (not first)" if dots else ""
        raise SceneError(f"{where} may hold only letters, digits, '-', '_'{extra}, got {value!r}")
    return value


def within(where: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    if not bounds[0] <= value <= bounds[1]:
        raise SceneError(f"{where} = {value:.4g} {unit} is outside what any bead can be "
                         f"({bounds[0]:g} to {bounds[1]:g} {unit})")


def unique(what: str, names: list[str]) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise SceneError(f"{what} {n!r} is defined twice")
        seen.add(n)


def magnitude_warnings(where: str, e_pa: float, density: float) -> None:
    """UnitsWarning for a modulus or a density whose magnitude suggests the wrong unit."""
    if e_pa < PLAUSIBLE_E_PA[0]:
        warnings.warn(f"{where}: youngs_modulus_pa = {e_pa:.4g} Pa is the stiffness of a rubber or soft polymer; "
                      f"if it was read in MPa (the paper prints '193 MPa' for steel, a typo for 193 GPa = 193e9 Pa), "
                      f"give it in Pa", UnitsWarning, stacklevel=4)
    elif e_pa > PLAUSIBLE_E_PA[1]:
        warnings.warn(f"{where}: youngs_modulus_pa = {e_pa:.4g} Pa is stiffer than diamond; E is in Pa",
                      UnitsWarning, stacklevel=4)
    if not PLAUSIBLE_DENSITY_KG_M3[0] <= density <= PLAUSIBLE_DENSITY_KG_M3[1]:
        warnings.warn(f"{where}: density_kg_m3 = {density:.4g} is outside {PLAUSIBLE_DENSITY_KG_M3[0]:g}-"
                      f"{PLAUSIBLE_DENSITY_KG_M3[1]:g} kg/m^3 (steel: 7930); was it given in g/cm^3?",
                      UnitsWarning, stacklevel=4)


def radius_warning(where: str, radius_m: float) -> None:
    if not PLAUSIBLE_RADIUS_M[0] <= radius_m <= PLAUSIBLE_RADIUS_M[1]:
        warnings.warn(f"{where} = {radius_m:.4g} m is outside "
                      f"{PLAUSIBLE_RADIUS_M[0]:g}-{PLAUSIBLE_RADIUS_M[1]:g} m (the paper's heavy bead: 0.0125); "
                      f"was it given in mm?", UnitsWarning, stacklevel=4)


def table(where: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise SceneError(f"{where} must be a table, got {value!r}")
    return value


def keys(where: str, data: Mapping[str, Any], required: set[str], optional: Iterable[str] = ()) -> None:
    valid = set(required) | set(optional)
    unknown = sorted(set(data) - valid)
    if unknown:
        raise SceneError(f"{where}: {', '.join(map(repr, unknown))} is not a valid key. "
                         f"Please choose from: {', '.join(sorted(valid))}")
    missing = sorted(set(required) - set(data))
    if missing:
        raise SceneError(f"{where}: missing key {', '.join(map(repr, missing))}")


def unit_vector(where: str, value: Any) -> tuple[float, float]:
    """A unit vector from two numbers (any length but zero)."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SceneError(f"{where} must be two numbers [x, y], got {value!r}")
    x, y = (finite(where, c) for c in value)
    norm = math.hypot(x, y)
    if norm == 0.0:
        raise SceneError(f"{where} must not be [0, 0]")
    if abs(norm - 1.0) <= 4.0 * 2.0**-52:
        # a unit vector (one normalized already, e.g. read back from a scene file) stays as it is: normalizing
        # it again could move its last bit, and a scene would not read back equal to itself
        return (x, y)
    return (x / norm, y / norm)

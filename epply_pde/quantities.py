"""Physical quantities at the boundary: one table of units, one parser.

Scene files, data files and the command line write quantities the way a
rheologist does ("22 s", "0.44 1/s", "12 Pa", "1 %", "2 Hz"); this module turns
them into SI numbers (s, 1/s, Pa, strain fraction, rad/s, Pa s, 1/Pa) once, and
names the dimension that a unit belongs to when it does not fit. Everything inside the
package then works in SI or, after :class:`~epply_pde.units.Scaling`, in model
units.

Why a table and not pint: the set of units that rheometer software and scene files
use is small and closed, and pint reads ``Hz`` as ``1/s`` with the radian
dimensionless, so "2 Hz" would silently become 2 rad/s instead of 4 pi rad/s;
the conversion Hz -> rad/s must stay explicit (x 2 pi, here). The table also
costs nothing at import, where pint's registry takes a few tenths of a second.
"""

from __future__ import annotations

import math
import re

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from typing import NoReturn

__all__ = [
    "DIMENSIONS",
    "UNITS",
    "QuantityError",
    "dimension_of",
    "lookup_unit",
    "parse_quantity",
    "si_unit",
]


class QuantityError(ValueError):
    """A quantity that cannot be read; the message names the value and the fix."""


#: units of each dimension and their factor to the SI unit (the first entry).
#: Matched case-sensitively first (mPa and MPa differ), then case-insensitively
#: when that is unambiguous.
UNITS: dict[str, dict[str, float]] = {
    "time": {
        "s": 1.0,
        "sec": 1.0,
        "seconds": 1.0,
        "ms": 1e-3,
        "min": 60.0,
        "h": 3600.0,
    },
    "rate": {
        "1/s": 1.0,
        "/s": 1.0,
        "s^-1": 1.0,
        "s-1": 1.0,
        "s⁻¹": 1.0,
        "1/sec": 1.0,
        "1/min": 1.0 / 60.0,
    },
    "stress": {
        "Pa": 1.0,
        "mPa": 1e-3,
        "hPa": 1e2,
        "kPa": 1e3,
        "MPa": 1e6,
        "dyn/cm2": 0.1,
        "dyn/cm^2": 0.1,
        "dyn/cm²": 0.1,
    },
    "strain": {"": 1.0, "%": 1e-2, "1": 1.0},
    # angular frequency; Hz is a cycle frequency: x 2 pi, explicitly
    "frequency": {"rad/s": 1.0, "1/s": 1.0, "Hz": 2.0 * math.pi},
    "viscosity": {
        "Pa s": 1.0,
        "Pa.s": 1.0,
        "Pa·s": 1.0,
        "Pas": 1.0,
        "mPa s": 1e-3,
        "mPa.s": 1e-3,
        "mPa·s": 1e-3,
        "cP": 1e-3,
        "P": 0.1,
    },
    # creep compliance J = strain / stress
    "compliance": {
        "1/Pa": 1.0,
        "Pa^-1": 1.0,
        "Pa-1": 1.0,
        "Pa⁻¹": 1.0,
        "1/kPa": 1e-3,
        "1/MPa": 1e-6,
        "cm2/dyn": 10.0,
        "cm^2/dyn": 10.0,
    },
}
# units of quantities the package does not use, known only to name a mismatch
OTHER: dict[str, str] = {
    "°C": "temperature",
    "C": "temperature",
    "K": "temperature",
    "N.m": "torque",
    "N·m": "torque",
    "µN.m": "torque",
    "mN.m": "torque",
    "rad": "angle",
    "N": "force",
}
DIMENSIONS = {
    "time": "a time",
    "rate": "a shear rate",
    "stress": "a stress",
    "strain": "a strain",
    "frequency": "an angular frequency",
    "viscosity": "a viscosity",
    "compliance": "a compliance",
}
EXAMPLES = {
    "time": "22 s",
    "rate": "0.44 1/s",
    "stress": "12 Pa",
    "strain": "1 % (or 0.01)",
    "frequency": "0.5 rad/s (or 0.08 Hz)",
    "viscosity": "1.5 Pa s",
    "compliance": "0.02 1/Pa",
}
# dimensions whose numbers need no unit: a bare number is a fraction
UNITLESS_OK = ("strain",)

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf(?:inity)?)"
_QUANTITY = re.compile(rf"\s*({_NUM})\s*(.*?)\s*", re.IGNORECASE)


def si_unit(dim: str) -> str:
    """str: the SI unit of a dimension ('' for a strain)."""
    return next(iter(UNITS[dim]))


def _clean(unit: str) -> str:
    return " ".join(unit.strip().split())


def lookup_unit(unit: str, dim: str | None = None):
    """Return ``(dimension, factor, canonical unit)`` of `unit`, or None.

    Args:
        unit: the unit as written ("kPa", "1/s", "Pa.s", "%")
        dim: the dimension expected; with it, a unit that belongs to several
            dimensions ("1/s": rate or angular frequency) is read in that one

    Returns:
        None for an unknown unit; ``(other dimension, nan, unit)`` for a unit of a
        quantity the package does not use (temperature, torque); ``("ambiguous",
        choices, unit)`` when only a case-insensitive match exists and it is not
        unique (``"mpa"``: mPa or MPa).
    """
    u = _clean(unit)
    order = [dim] if dim in UNITS else []
    order += [d for d in UNITS if d not in order]
    for d in order:
        if u in UNITS[d] and (u or d == dim):
            return d, UNITS[d][u], u
    if u in OTHER:
        return OTHER[u], math.nan, u
    low = u.lower()
    matches = [(d, k) for d in order for k in UNITS[d] if k and k.lower() == low]
    if dim is not None and any(d == dim for d, _ in matches):
        matches = [(d, k) for d, k in matches if d == dim]
    canon = {k for _, k in matches}
    if len(canon) == 1:
        d, k = matches[0]
        return d, UNITS[d][k], k
    if len(canon) > 1:
        choices = " or ".join(
            f"{k} ({UNITS[d][k]:g} {si_unit(d)})".replace(" )", ")") for d, k in matches
        )
        return "ambiguous", choices, u
    other = [k for k in OTHER if k.lower() == low]
    if other:
        return OTHER[other[0]], math.nan, other[0]
    return None


def dimension_of(unit: str) -> str | None:
    """The dimension a unit belongs to (the first, if several), or None."""
    found = lookup_unit(unit)
    return None if found is None or found[0] == "ambiguous" else found[0]


def _fail(where: str, msg: str) -> NoReturn:
    raise QuantityError(f"{where}: {msg}" if where else msg)


def parse_quantity(
    value: float | str, dim: str, where: str = "", *, unit_required: bool = True
) -> float:
    """Return `value` in the SI unit of `dim` (s, 1/s, Pa, fraction, rad/s, Pa s,
    1/Pa).

    Args:
        value: a number (taken to be SI already) or a string "number unit"
        dim: one of :data:`DIMENSIONS`
        where: where the value stands (a file, a key), put before the message
        unit_required: whether a string must carry a unit (strains never need one)

    Raises:
        QuantityError: for a value that is not a number, a missing unit, an unknown
            unit, or a unit of another dimension (the message names the value and
            the fix)
    """
    if dim not in UNITS:
        msg = f"unknown dimension {dim!r}; use one of {', '.join(UNITS)}"
        raise ValueError(msg)
    example = EXAMPLES[dim]
    if isinstance(value, bool):
        _fail(where, f"{value!r} is not a number; give {example}")
    if isinstance(value, int | float):
        return float(value)
    if not isinstance(value, str):
        _fail(where, f"{value!r} is not a quantity; give e.g. '{example}'")
    m = _QUANTITY.fullmatch(value)
    if not m:
        _fail(where, f"cannot read {value!r}; give e.g. '{example}'")
    number, unit = float(m[1]), _clean(m[2])
    if not unit:
        if dim in UNITLESS_OK or not unit_required:
            return number
        _fail(
            where,
            f"{value!r} has no unit; {DIMENSIONS[dim]} needs one, e.g. '{example}'",
        )
    found = lookup_unit(unit, dim)
    if found is not None and found[0] == dim:
        return number * found[1]
    known = ", ".join(repr(u) for u in UNITS[dim] if u)
    if found is not None and found[0] != "ambiguous":
        _fail(
            where,
            f"{value!r}: '{unit}' is a unit of {found[0]}, but this is "
            f"{DIMENSIONS[dim]}; write e.g. '{example}'",
        )
    if found is not None:  # ambiguous in case
        _fail(where, f"{value!r}: '{unit}' could be {found[1]}; write the unit exactly")
    _fail(
        where,
        f"{value!r}: unknown unit '{unit}' for {DIMENSIONS[dim]}; use {known}"
        + (" or none (a fraction)" if dim == "strain" else ""),
    )

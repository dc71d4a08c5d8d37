"""The parameters of a fit: what they are, their units, transforms and bounds, and
the space a search runs in.

The search runs in transformed coordinates: logarithms of the positive parameters,
:math:`\\nu` and :math:`\\eta_s` linear. :data:`PARAMETERS` gives every parameter's
transform, default bounds (natural units), unit and meaning; :data:`WIDEST` how far
a bound may be widened when an optimum presses against it (the physics' own limits,
see :func:`widened`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from ..model import EPPLY
from ..units import Scaling
from ..wells import check_parameter, well_parameters

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Collection, Iterable, Mapping

# name: (transform, lower, upper, unit, description); bounds in natural units
PARAMETERS: dict[str, tuple[str, float, float, str, str]] = {
    "nu": ("lin", 0.1, 6.0, "", "power-law incline of the well [Owens 2025, eq. 2]"),
    "eps": ("log", 1e-7, 3.0, "1/model time", "background fluidity"),
    "tau": ("log", 1e-3, 1e3, "model time", "yield time outside the well"),
    "width": ("log", 1e-3, 1.0, "l_y", "edge width of the smoothed well"),
    "l0": ("log", 0.03, 3.0, "l_y", "post-hop width"),
    "tau0": ("log", 1e-9, 1e12, "s", "seconds per model time unit"),
    "stress_scale": ("log", 1e-12, 1e15, "Pa", "pascals per model stress unit"),
    "strain_scale": ("log", 1e-4, 1e2, "", "strain per model strain unit"),
    "eta_s": ("lin", 0.0, math.inf, "Pa s", "solvent viscosity, eta_s*rate added"),
    "t_wait": ("log", 1e-3, 1e8, "s", "rest after rejuvenation before the test"),
}
#: how far each bound may go when the optimum presses against it (natural units):
#: eps down to 1e-10 (well below any measured rate), l0 up to 10 l_y (the grid
#: grows with l0), nu in [0.05, 10], the well's time scales and the strain scale
#: by two decades; tau0, stress_scale and t_wait are wide already
WIDEST: dict[str, tuple[float, float]] = {
    "nu": (0.05, 10.0),
    "eps": (1e-10, 10.0),
    "tau": (1e-5, 1e5),
    "width": (1e-4, 1.0),
    "l0": (0.01, 10.0),
    "strain_scale": (1e-6, 1e4),
}
#: an optimum this close to a bound (a fraction of the search range) is retried
#: with the bound widened: a polish slows down and stops short of a bound it
#: presses against
NEAR_BOUND = 0.02
MODEL_ORDER = ("nu", "eps", "tau", "width", "l0")
SCALES = ("tau0", "stress_scale", "strain_scale", "eta_s")
#: the held values of the scales a fit does not free
SCALE_DEFAULTS = {"strain_scale": 1.0, "eta_s": 0.0}


def check_fixed(well: str, fixed: Mapping[str, float] | None) -> dict[str, float]:
    """The user's fixed parameters, validated (names and values)."""
    shape = well_parameters(well)
    out = {}
    for k, v in (fixed or {}).items():
        if k not in PARAMETERS or (k in MODEL_ORDER and k not in shape and k != "l0"):
            known = ", ".join([*shape, "l0", *SCALES, "t_wait"])
            msg = f"cannot fix {k!r}: the parameters of this fit are {known}"
            raise ValueError(msg)
        lo = -math.inf if k == "eta_s" else 0.0
        v = check_parameter(k, v, minimum=lo)
        if PARAMETERS[k][0] == "log" and v == 0 and k != "eps":
            msg = f"{k}=0 is out of range; it must be > 0"
            raise ValueError(msg)
        out[k] = float(v)
    return out


def check_bounds(name: str, bounds: Iterable[float]) -> tuple[float, float]:
    """A pair (lower, upper) in natural units for `name`, checked."""
    tr = PARAMETERS[name][0]
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        msg = f"bounds[{name!r}] = {bounds!r} must be a pair (lower, upper)"
        raise ValueError(msg) from None
    if not (lo < hi) or (tr == "log" and lo <= 0) or math.isnan(lo + hi):
        msg = (
            f"bounds[{name!r}] = {bounds!r} must be increasing (and positive for "
            f"{name})"
        )
        raise ValueError(msg)
    return lo, hi


@dataclasses.dataclass(frozen=True)
class Space:
    """The free parameters of one search, their transformed bounds, and the held
    values of the others (picklable, for process executors).

    Args:
        well: the well name
        names: the free parameters, in order
        fixed: (name, value) of the held parameters
        lower, upper: transformed bounds of the free parameters
    """

    well: str
    names: tuple[str, ...]
    fixed: tuple[tuple[str, float], ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    @classmethod
    def build(
        cls,
        well: str,
        free: Iterable[str],
        bounds: Mapping[str, tuple[float, float]],
        fixed: Mapping[str, float],
    ) -> Space:
        """The space of the `free` parameters not in `fixed` (the scales not freed
        are held at :data:`SCALE_DEFAULTS`); `bounds` override the defaults."""
        held = {k: v for k, v in SCALE_DEFAULTS.items() if k not in free}
        held.update(fixed)
        names = tuple(n for n in free if n not in held)
        unknown = [k for k in (bounds or {}) if k not in names]
        if unknown:
            msg = (
                f"bounds given for {unknown}, which are not free parameters of this "
                f"fit ({', '.join(names)})"
            )
            raise ValueError(msg)
        lower, upper = [], []
        for n in names:
            lo, hi = PARAMETERS[n][1:3]
            if bounds and n in bounds:
                lo, hi = check_bounds(n, bounds[n])
            lower.append(_forward(n, lo))
            upper.append(_forward(n, hi))
        return cls(well, names, tuple(held.items()), tuple(lower), tuple(upper))

    def natural(self, x: np.ndarray) -> dict[str, float]:
        """Every parameter's natural value at the transformed point `x`."""
        vals = dict(self.fixed)
        for n, v in zip(self.names, x):
            vals[n] = math.exp(v) if PARAMETERS[n][0] == "log" else float(v)
        return vals

    def transformed(self, vals: Mapping[str, float]) -> np.ndarray:
        """The transformed point of natural values (clipped into the bounds)."""
        out = [_forward(n, float(vals[n])) for n in self.names]
        return np.clip(np.array(out), self.lower, self.upper)

    def model(self, vals: Mapping[str, float]) -> EPPLY:
        """The material of natural values `vals` (model units)."""
        shape = {k: vals[k] for k in well_parameters(self.well)}
        return EPPLY.from_params(self.well, l0=vals["l0"], **shape)

    @staticmethod
    def scaling(vals: Mapping[str, float]) -> Scaling:
        """The physical scales of natural values `vals`."""
        return Scaling(tau0=vals["tau0"], stress_scale=vals["stress_scale"],
                       strain_scale=vals["strain_scale"])  # fmt: skip

    def at_bound(self, x: np.ndarray, within: float = 1e-3) -> np.ndarray:
        """Which free parameters sit at a bound: within this fraction of the
        search range (trf stays strictly inside; eta_s = 0 within 1e-3 Pa s)."""
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        tol = within * span + 1e-9
        x = np.asarray(x, float)
        return (np.abs(x - lo) < tol) | (np.abs(hi - x) < tol)

    def bound_of(self, x: np.ndarray, i: int) -> tuple[str, float]:
        """("lower" or "upper", the bound in natural units) nearest parameter i."""
        lower = abs(x[i] - self.lower[i]) <= abs(self.upper[i] - x[i])
        b = self.lower[i] if lower else self.upper[i]
        return ("lower" if lower else "upper"), _backward(self.names[i], b)


def widened(
    space: Space, x: np.ndarray, skip: Collection[str] = ()
) -> tuple[Space, dict[str, tuple[str, float, float]]]:
    """The space with every bound that `x` presses against widened to the physics'
    limit (:data:`WIDEST`), and {name: (side, old, new)} of the bounds moved (empty
    when none can move); the names in `skip` stay."""
    lower, upper = list(space.lower), list(space.upper)
    moved = {}
    for i in np.nonzero(space.at_bound(x, NEAR_BOUND))[0]:
        n = space.names[i]
        if n not in WIDEST or n in skip:
            continue
        side, old = space.bound_of(x, int(i))
        lo, hi = WIDEST[n]
        new = lo if side == "lower" else hi
        if (side == "lower" and new < old) or (side == "upper" and new > old):
            if side == "lower":
                lower[i] = _forward(n, new)
            else:
                upper[i] = _forward(n, new)
            moved[n] = (side, old, new)
    out = dataclasses.replace(space, lower=tuple(lower), upper=tuple(upper))
    return out, moved


def _forward(name: str, v: float) -> float:
    return math.log(v) if PARAMETERS[name][0] == "log" else v


def _backward(name: str, v: float) -> float:
    return math.exp(v) if PARAMETERS[name][0] == "log" else v

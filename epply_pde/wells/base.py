"""The interface every yield-rate well implements.

A well is the attempt rate for yielding, :math:`r`, as a function of the *reduced*
local strain :math:`x = \\ell/\\ell_y`. The model (:class:`epply_pde.EPPLY`) supplies
the yield strain :math:`\\ell_y`, so one well object serves every :math:`\\ell_y`.
Rates are in the model's rate unit (the inverse of the model time unit).
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

# 8-point Gauss-Legendre rule on [0, 1], used by the quadrature fall-backs
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


def finite(name: str, value: Any) -> float:
    """Return `value` as a finite float, or raise a ValueError that names the fix."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        msg = f"{name}={value!r} is not a number; give a finite number"
        raise ValueError(msg) from None
    if not math.isfinite(v):
        msg = f"{name}={value!r} is not finite; give a finite number"
        raise ValueError(msg)
    return v


def check_parameter(
    name: str,
    value: Any,
    *,
    minimum: float = 0.0,
    strict: bool = False,
    maximum: float = math.inf,
    why: str = "",
):
    """Return `value` as a float, or raise a ValueError that names the fix.

    Args:
        name: the parameter name shown in the message
        value: the value to check
        minimum: the smallest admissible value
        strict: whether `minimum` itself is excluded
        maximum: the largest admissible value (the end of the range the package
            computes correctly and tests)
        why: what the range is, said when a value is outside it (a positive
            minimum or the maximum)
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        msg = f"{name}={value!r} is not a number; give a finite number >= {minimum:g}"
        raise ValueError(msg) from None
    if not math.isfinite(v):
        msg = f"{name}={value!r} is not finite; give a finite number"
        raise ValueError(msg)
    note = f" ({why})" if why else ""
    if v < minimum or (strict and v == minimum):
        rel = ">" if strict else ">="
        msg = f"{name}={v:g} is out of range; it must be {rel} {minimum:g}"
        raise ValueError(msg + (note if minimum > 0 else ""))
    if v > maximum:
        msg = f"{name}={v:g} is out of range; it must be <= {maximum:g}"
        raise ValueError(msg + note)
    return v


@dataclasses.dataclass(frozen=True)
class Well(ABC):
    """Base class of yield-rate wells :math:`r(x)`, :math:`x = \\ell/\\ell_y`.

    Subclasses are frozen dataclasses whose fields are the shape parameters. They
    implement :meth:`rate` and may override :meth:`integral` (exact antiderivative)
    and :meth:`derivative`; the defaults fall back to Gauss-Legendre quadrature split
    at :attr:`breakpoints` and to central differences.
    """

    name: ClassVar[str] = ""
    """str: the registry name, set by :func:`~epply_pde.wells.register_well`"""

    breakpoints: ClassVar[tuple[float, ...]] = (-1.0, 1.0)
    """tuple: reduced strains where r is not smooth (quadrature splits there)"""

    symmetric: ClassVar[bool] = True
    """bool: whether r(-x) = r(x); the exact reading formula relies on it"""

    @property
    def length_scale(self) -> float | None:
        """The shortest length (reduced strain) on which r varies, which a grid must
        resolve; None if the well has none below l_y."""
        return None

    @property
    def jumps(self) -> tuple[float, ...]:
        """Reduced strains where r itself is discontinuous (the engine ends steps
        where lattice nodes cross them). Default: none."""
        return ()

    kernel_id: ClassVar[int | None] = None
    """int: the built-in compiled kernel of the engine (None: plugin wells run the
    engine's numpy loop, see ``docs/guide/plugins.md``)"""

    # -- to implement ---------------------------------------------------------------
    @abstractmethod
    def rate(self, x: ArrayLike):
        """Return r(x), vectorised over numpy arrays of reduced strain `x`."""

    @property
    def params(self) -> np.ndarray:
        """:class:`~numpy.ndarray`: the shape parameters, in field order."""
        return np.array(
            [float(getattr(self, f.name)) for f in dataclasses.fields(self)]
        )

    # -- derived quantities with fall-backs -----------------------------------------
    @property
    def floor(self) -> float:
        """float: the background rate inside the well (the fluidity epsilon)."""
        return float(getattr(self, "eps", 0.0))

    def integral(self, a: ArrayLike, b: ArrayLike):
        """Return the integral of r from `a` to `b` (reduced strain), vectorised.

        The fall-back splits [a, b] at :attr:`breakpoints` and uses an 8-point
        Gauss-Legendre rule on each piece.
        """
        a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        pieces = [lo]
        for bp in self.breakpoints:
            pieces.append(np.clip(bp, lo, hi))
        pieces.append(hi)
        edges = np.sort(np.stack(pieces), axis=0)
        total = np.zeros_like(lo)
        for k in range(len(edges) - 1):
            x0, x1 = edges[k], edges[k + 1]
            width = x1 - x0
            pts = x0[..., None] + width[..., None] * _GL_X
            total += width * (self.rate(pts) @ _GL_W)
        return np.where(b >= a, total, -total)

    def mean_rate(self, a: ArrayLike, b: ArrayLike):
        """Return the mean rate over [a, b], r(a) where a == b (vectorised)."""
        a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
        width = b - a
        tiny = np.abs(width) <= 1e-300
        safe = np.where(tiny, 1.0, width)
        return np.where(tiny, self.rate(a), self.integral(a, b) / safe)

    def derivative(self, x: ArrayLike):
        """Return dr/dx (vectorised); the fall-back uses central differences."""
        x = np.asarray(x, float)
        h = 1e-6 * np.maximum(1.0, np.abs(x))
        return (self.rate(x + h) - self.rate(x - h)) / (2 * h)

    def replace(self, **changes) -> Well:
        """Return a copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def describe(self) -> str:
        """str: a one-line description with the parameter values."""
        args = ", ".join(
            f"{f.name}={getattr(self, f.name):g}" for f in dataclasses.fields(self)
        )
        return f"{self.name}({args})"

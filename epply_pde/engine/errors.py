"""The engine's error: the distribution reached the edge of the grid.

Its own module because it subclasses py-pde's DomainError, and importing py-pde
costs a second that the engine (numba and numpy only) need not pay: the engine
imports this module when it raises, and ``epply_pde.engine.DomainError`` imports
it on first use.
"""

from __future__ import annotations

from pde.grids.base import DomainError as _PDEDomainError


class DomainError(_PDEDomainError, RuntimeError):
    """The distribution reached the edge of the grid: widen the domain.

    A subclass of py-pde's ``pde.DomainError`` (:mod:`pde.grids.base`, a
    ValueError), so that one ``except pde.DomainError`` catches both; still a
    RuntimeError, as it was before release 0.2.

    Attributes:
        side: ``"lower"`` or ``"upper"``
        mass: the mass found in the outer cells
        position: the strain l of that edge
    """

    def __init__(self, side: str, mass: float, position: float):
        self.side, self.mass, self.position = side, mass, position
        super().__init__(
            f"the distribution reached the {side} edge of the grid (mass {mass:.2g} "
            f"near l={position:.4g}); widen the domain, e.g. with a larger "
            "`strain_range` or explicit `bounds`"
        )

    def __reduce__(self) -> tuple:
        """Pickled by its fields, so that it crosses a process pool (a sweep's
        workers, the explorer's) as itself."""
        return type(self), (self.side, self.mass, self.position)

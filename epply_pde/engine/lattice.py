"""The working state of the engine: P on material nodes that move with the
material, and what it takes to report it on a fixed py-pde grid."""

from __future__ import annotations

import dataclasses

import numpy as np

from .loops import EDGE_CELLS, EDGE_MASS
from .vectorised import relabel, subcell  # numpy twins: nothing to compile

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from pde import ScalarField
    from pde.grids.base import GridBase


@dataclasses.dataclass
class Lattice:
    """The working state: P on material nodes x0 + i*dl, with their history.

    Attributes:
        P: the distribution on the nodes (normalised so that sum(P)*dl = 1)
        x0: the position of node 0; it stays within dl/2 of `anchor`
        dl: the node spacing
        anchor: the cell-0 centre of the py-pde grid the lattice lives on
        strain: the macroscopic strain accumulated so far
        t: the time
    """

    P: np.ndarray
    x0: float
    dl: float
    anchor: float
    strain: float = 0.0
    t: float = 0.0

    @property
    def x(self) -> np.ndarray:
        """The node positions x0 + i dl (strain)."""
        return self.x0 + self.dl * np.arange(len(self.P))

    def copy(self) -> Lattice:
        """A copy with its own P."""
        return dataclasses.replace(self, P=self.P.copy())

    def shift(self, delta: float) -> None:
        """Move every node by `delta` (an exact strain step) and relabel if needed."""
        self.x0 += delta
        self.strain += delta
        self.x0 = relabel(self.P, self.x0, self.anchor, self.dl)

    def check_edges(self, width: int = EDGE_CELLS) -> None:
        """Raise :class:`~.errors.DomainError` if mass has reached the outer cells."""
        from .errors import DomainError  # imports py-pde, which the engine need not

        n = len(self.P)
        w = min(width, max(1, n // 4))
        left = self.P[:w].sum() * self.dl
        right = self.P[-w:].sum() * self.dl
        if left > EDGE_MASS:
            raise DomainError("lower", left, self.x0)
        if right > EDGE_MASS:
            raise DomainError("upper", right, self.x0 + (n - 1) * self.dl)

    def values_on(self, anchor: float) -> np.ndarray:
        """P on the cells anchor + i*dl (any offset): whole cells by relabelling,
        the rest by linear interpolation, exact in mass and stress."""
        P = self.P.copy()
        x0 = relabel(P, self.x0, anchor, self.dl)
        out = np.empty_like(P)
        subcell(P, (x0 - anchor) / self.dl, out)
        return out

    def on_grid(self) -> np.ndarray:
        """P interpolated onto the py-pde cells (anchor + i*dl), linearly.

        Linear interpolation keeps P >= 0 and preserves the mass and the first moment
        (the stress) exactly; it is used only to report states, never fed back.
        """
        f = (self.x0 - self.anchor) / self.dl  # fractional offset in cells
        if f == 0.0:
            return self.P.copy()
        out = np.empty_like(self.P)
        subcell(self.P, f, out)
        return out


def cells(grid: GridBase) -> tuple[np.ndarray, float]:
    """The cell centres and spacing of a 1D grid (EP-PLY lives on one)."""
    if grid.dim != 1:
        msg = f"EP-PLY lives on a 1D grid; got a {grid.dim}D grid"
        raise ValueError(msg)
    return grid.cell_coords[:, 0], float(grid.discretization[0])


def lattice_from_field(
    field: ScalarField, *, strain: float = 0.0, t: float = 0.0
) -> Lattice:
    """Return a :class:`Lattice` whose nodes are the cells of `field`'s grid."""
    x, dl = cells(field.grid)
    data = np.asarray(field.data, float)
    if not np.all(np.isfinite(data)):
        msg = "the state holds NaN or infinite values; start from a finite state"
        raise ValueError(msg)
    if np.any(data < -1e-13 * np.abs(data).max()):
        msg = f"the state has negative values (min {data.min():.3g}); P must be >= 0"
        raise ValueError(msg)
    if not data.sum() > 0:
        msg = "the state holds no mass; P must integrate to 1"
        raise ValueError(msg)
    data = np.maximum(data, 0.0)  # round-off negatives only
    return Lattice(data, float(x[0]), dl, float(x[0]), strain=strain, t=t)

r"""The gap as a py-pde PDE: P(y, l) on a 2-D :class:`~pde.CartesianGrid`.

:class:`GapPDE` is the lab-frame, method-of-lines form of the layered equation,
which any py-pde solver integrates (the package's own run,
``Protocol.run(..., gap=...)``, advects exactly instead; trackers get the same
2-D field from both). Each row y_j of the grid is a layer:

.. math::
    \partial_t P_j + \dot\gamma_j\,\partial_\ell P_j
    = -\lambda_j r P_j + P_0 \lambda_j y_j,

with the local rates :math:`\dot\gamma_j` in closed form
(:func:`~epply_pde.gap.geometry.local_rates`) and the cooperativity's factors
:math:`\lambda_j` (:mod:`~epply_pde.gap.cooperativity`). Each layer's
advection, decay and rebirth are those of :class:`~epply_pde.EPPLYPDE` (its
compiled right-hand side, at the layer's rate), so a homogeneous planar gap is
exactly that PDE in every row. Under an imposed stress the local rates are the
lattice's control law, which the finite-volume advection keeps to
O(dl): the stress drifts at the discretisation error (no post-step correction).
"""

from __future__ import annotations

import numba as nb
import numpy as np
from pde import ScalarField
from pde.pdes.base import PDEBase

from ..drives import KIND_RATE, KIND_STRESS, as_drive, control_law
from ..engine.stepper import node_arrays
from ..equation import _rhs
from ..model import EPPLY
from .cooperativity import activity_factors, operator
from .geometry import Gap, local_rates
from .kernels import wall_rate

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from pde.backends.base import BackendBase


@nb.njit(cache=True)
def _gap_rhs(P, x, r, p0, dl, a, c, b, dkind, dp, t, coop, lo, di, up, wa, out):
    """dP/dt of every layer (rows of P) into `out`; returns the local rates."""
    N, n = P.shape
    ybare, hold = np.empty(N), np.empty(N)
    for j in range(N):
        ybare[j], hold[j] = control_law(P[j], r, p0, x[0], dl)
    lam = np.ones(N)
    if coop:
        activity_factors(ybare, lo, di, up, wa, lam)
    for j in range(N):
        hold[j] *= lam[j]
    rates = np.empty(N)
    local_rates(hold, a, c, b, wall_rate(dkind, dp, t), dkind == KIND_STRESS, rates)
    params = np.zeros(3)
    rj = np.empty(n)
    for j in range(N):
        for i in range(n):
            rj[i] = lam[j] * r[i]
        params[0] = rates[j]
        _rhs(P[j], x, rj, p0, dl, KIND_RATE, params, t, out[j], 0.0)
    return rates


class GapPDE(PDEBase):
    r"""The layered EP-PLY equation across a gap, for any py-pde solver.

    Args:
        model: the material (alpha = 0)
        gap: the :class:`~epply_pde.gap.Gap`; the state's grid has
            ``gap.cells`` rows (y from 0 to 1) and the l-cells as columns
        drive: the wall's drive: a rate, an oscillation or the inner stress
    """

    check_implementation = False

    def __init__(self, model: EPPLY, gap: Gap, drive=0.0):
        super().__init__()
        if not isinstance(model, EPPLY) or not isinstance(gap, Gap):
            msg = "GapPDE(model, gap, drive): give an EPPLY and a Gap"
            raise TypeError(msg)
        if model.alpha > 0:
            raise ValueError("GapPDE: a gap runs without mechanical noise; alpha=0")
        self.model, self.gap, self.drive = model, gap, as_drive(drive)
        self.explicit_time_dependence = self.drive.kind != KIND_RATE

    def __repr__(self):
        return f"GapPDE({self.model.describe()}, {self.gap.describe()}, {self.drive})"

    def _arrays(self, state: ScalarField):
        grid = state.grid
        if grid.dim != 2 or grid.shape[0] != self.gap.cells:
            msg = (
                f"GapPDE needs a 2-D (y, l) grid with {self.gap.cells} rows, not {grid}"
            )
            raise ValueError(msg)
        x = grid.axes_coords[1]
        dl = float(grid.discretization[1])
        r, p0 = node_arrays(self.model, x, dl)
        return x, r, p0, dl

    def local_rates(self, state: ScalarField, t: float = 0.0) -> np.ndarray:
        """The layers' local rates (N,) of `state` at time `t`."""
        return self._evaluate(state, t)[1]

    def _evaluate(self, state, t, compiled=False):
        x, r, p0, dl = self._arrays(state)
        d = self.drive
        out = np.empty_like(state.data)
        fn = _gap_rhs if compiled else _gap_rhs.py_func
        rates = fn(np.ascontiguousarray(state.data), x, r, p0, dl, *self.gap.arrays(),
                   d.kind, d.params, t, self.gap.cooperativity > 0,
                   *operator(self.gap), out)  # fmt: skip
        return out, rates

    def evolution_rate(  # type: ignore[override]  # py-pde's is generic in the field
        self, state: ScalarField, t: float = 0
    ) -> ScalarField:
        """The right-hand side, evaluated by the interpreted kernels."""
        return ScalarField(state.grid, self._evaluate(state, t)[0], label="rate")

    def make_evolution_rate(self, state: ScalarField, backend: BackendBase | str):
        """The compiled right-hand side (numba backend; py-pde >= 0.50 hook)."""
        if getattr(backend, "name", backend) != "numba":
            msg = f"GapPDE compiles only for the numba backend, not {backend}"
            raise NotImplementedError(msg)
        x, r, p0, dl = self._arrays(state)
        a, c, b = self.gap.arrays()
        kind, params = self.drive.kind, self.drive.params
        coop = self.gap.cooperativity > 0
        lo, di, up, wa = operator(self.gap)

        def pde_rhs(state_data: np.ndarray, t: float = 0.0):
            """dP/dt of every layer's state data at time `t` (compiled)."""
            out = np.empty_like(state_data)
            _gap_rhs(state_data, x, r, p0, dl, a, c, b, kind, params, t, coop, lo,
                     di, up, wa, out)  # fmt: skip
            return out

        return pde_rhs


__all__ = ["GapPDE"]

"""Observables as plain functions of a state (a py-pde ScalarField of P on l, or
``FieldCollection([P, strain])``, the state under a stress drive).

Each sum is the midpoint rule on the grid cells, consistent with the discretisation
(mass is conserved exactly in these sums).
"""

from __future__ import annotations

import numpy as np
from pde import FieldCollection, ScalarField

from .drives import hold_rate
from .engine.kernels import edge_masses
from .engine.lattice import cells
from .engine.loops import EDGE_CELLS
from .model import EPPLY

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from pde import FieldCollection
    from pde.fields.base import FieldBase


def distribution(state: FieldBase) -> ScalarField:
    """P: the state itself, or the first member of ``FieldCollection([P, strain])``
    (the state of :class:`~epply_pde.EPPLYPDE` under a stress drive)."""
    if isinstance(state, FieldCollection):
        return state[0]  # type: ignore[return-value]  # P: a ScalarField
    return state  # type: ignore[return-value]  # P itself: a ScalarField


def strain(state: FieldBase) -> float:
    """The strain carried by ``FieldCollection([P, strain])`` (a uniform field)."""
    if not isinstance(state, FieldCollection) or len(state) < 2:
        msg = "only FieldCollection([P, strain]) carries the strain"
        raise TypeError(msg)
    return float(np.mean(state[1].data))


def _coords(state):
    P = distribution(state)
    x, dl = cells(P.grid)
    return x, dl, P.data


def edge_weights(state: FieldBase) -> tuple[float, float]:
    """The weight of P in the outer cells at each end of the grid, (lower, upper):
    the cells the engine watches (``EDGE_CELLS``, at most a quarter of the grid),
    where a distribution that outgrows its grid shows first."""
    _, dl, P = _coords(state)
    width = min(EDGE_CELLS, max(1, P.shape[0] // 4))
    lower, upper = edge_masses(np.ascontiguousarray(P, dtype=float), width, dl)
    return float(lower), float(upper)


def mass(state: FieldBase) -> float:
    """:math:`\\int P\\,d\\ell` (1 for a normalised state)."""
    _, dl, P = _coords(state)
    return float(P.sum() * dl)


def stress(state: FieldBase, model: EPPLY) -> float:
    """:math:`\\sigma = G\\int\\ell P\\,d\\ell` [Owens 2025]."""
    x, dl, P = _coords(state)
    return float(model.modulus * (x * P).sum() * dl)


def yield_rate(state: FieldBase, model: EPPLY) -> float:
    """:math:`Y = \\int r P\\,d\\ell`, the rate of plastic events per element."""
    x, dl, P = _coords(state)
    return float((model.rate(x) * P).sum() * dl)


def local_yielding(state: ScalarField, model: EPPLY) -> ScalarField:
    """The local yielding :math:`r(\\ell)P(\\ell)` as a field (Fig. 3c colours)."""
    x, _, P = _coords(state)
    return ScalarField(state.grid, model.rate(x) * P, label="r P")


def hold_shear_rate(state: ScalarField, model: EPPLY) -> float:
    """The shear rate that holds the present stress constant (exact control law)."""
    model.check_supported("the stress-hold control law")
    x, dl, P = _coords(state)
    return float(hold_rate(x, P, model.rate(x), model.post_hop_on(x, dl), dl))


def summary(state: ScalarField, model: EPPLY) -> dict[str, float]:
    """Mass, stress and yield rate of a state."""
    return {
        "mass": mass(state),
        "stress": stress(state, model),
        "yield_rate": yield_rate(state, model),
    }


def moments(x: np.ndarray, P: np.ndarray, dl: float):
    """(mass, first moment) of P on nodes x (helper for arrays)."""
    P = np.asarray(P)
    return float(P.sum() * dl), float((np.asarray(x) * P).sum() * dl)

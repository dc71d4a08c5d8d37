r"""Cooperativity: a layer's plastic events raise the yield activity of its
neighbours over a length :math:`\xi` (units of the gap width).

**The form.** Each layer's yield rate is scaled by a factor :math:`\lambda_j > 0`,
:math:`r_j(\ell) = \lambda_j r(\ell)`, with its rebirth computed from the scaled
rate, :math:`Y_j = \lambda_j y_j`, :math:`y_j = \int r P_j\,d\ell` (the layer's bare
activity). Loss and rebirth are then equal in every layer, so each layer keeps its
mass exactly. The factor is set by the neighbours' activity through

.. math::
    Y - \xi^2 \nabla^2 Y = y, \qquad \lambda_j = Y_j / y_j,

(:math:`\nabla^2`: :math:`\partial_y^2` in a planar gap,
:math:`\rho^{-1}\partial_y\rho\,\partial_y` in a Couette cell), i.e.
:math:`\lambda_j = 1 + \xi^2\nabla^2 Y_j/y_j`: raised where the neighbours are
more active, lowered where they are less. :math:`(1 - \xi^2\nabla^2)^{-1}` is a
positive operator (an M-matrix on the layers), so :math:`\lambda > 0` always.
:math:`\xi = 0` gives :math:`\lambda = 1`: the layers couple only through the
stress. (Adding :math:`\xi^2\partial_y^2 Y` to the rebirth alone would not keep
the mass.) A layer with no bare activity (:math:`y_j = 0`: all of P inside an
:math:`\varepsilon = 0` well) cannot be scaled and keeps :math:`\lambda_j = 1`;
the factor is capped at :data:`LAMBDA_MAX`.

**Walls.** At each wall either no flux, :math:`\partial_y Y = 0`, or a given wall
fluidity: :math:`Y = m\,y` at the wall, m times the bare activity of the layer
next to it (m > 1: a wall that fluidises, m < 1: one that arrests).

**Its limit, the Bocquet-Colin-Ajdari equation.** A layer in steady flow with
rates :math:`\lambda r` at local rate :math:`\dot\gamma` is the plain steady state
at :math:`\dot\gamma/\lambda` (divide the equation by :math:`\lambda`: time runs
:math:`\lambda` times faster), so :math:`\sigma_j =
\Sigma(\dot\gamma_j/\lambda_j)` with :math:`\Sigma` the flow curve, and
:math:`y_j = y_{ss}(\dot\gamma_j/\lambda_j)`. Write :math:`g(\sigma) =
\Sigma^{-1}(\sigma)` and the bulk fluidity :math:`f_b(\sigma) = g(\sigma)/\sigma`.
Then :math:`\dot\gamma_j = \lambda_j g(\sigma_j)` and the fluidity
:math:`f = \dot\gamma/\sigma = \lambda f_b`. With :math:`Y = \lambda y`:

.. math::
    \lambda y - \xi^2\nabla^2(\lambda y) = y.

In a planar gap :math:`\sigma` and so :math:`y` are uniform and this is exactly
:math:`f - \xi^2\partial_y^2 f = f_b(\sigma)`, the steady Bocquet-Colin-Ajdari
equation [Bocquet, Colin & Ajdari, PRL 103, 036001 (2009)] with cooperativity
length :math:`\xi`. Where :math:`\sigma` varies (Couette), linearising in the
gradients of :math:`y` (slow on the scale :math:`\xi`) gives
:math:`\xi^2\nabla^2 f - (f - f_b(\sigma)) = O(\xi^2\nabla y/y)`: the same
equation, to leading order. Near a wall held at another fluidity the departure
from the bulk decays as :math:`e^{-y/\xi}`: on the layers, the discrete equation
gives :math:`\cosh(\Delta y/\ell) = 1 + \Delta y^2/2\xi^2` per layer
(:func:`decay_length`), :math:`\ell \to \xi` as :math:`\Delta y/\xi \to 0`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .geometry import NO_FLUX, Gap

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

LAMBDA_MAX = 1e6  # the largest factor a layer's rates are scaled by


def operator(gap: Gap) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The tridiagonal system (1 - xi^2 nabla^2) Y = y + wall terms on the layers.

    Returns (lower, diag, upper, walls): row j reads lower_j Y_{j-1} + diag_j Y_j
    + upper_j Y_{j+1} = y_j, plus on an end row with a wall fluidity (Y = m y
    at the wall face, half a layer away) walls_j m y_j / (m - 1); walls holds
    k (m - 1), the term of the system for Z = Y - y."""
    n = gap.cells
    dy = 1.0 / n
    rho_c = gap.radius(gap.positions)
    rho_f = gap.radius(gap.edges)
    alpha = gap.cooperativity**2 * rho_f / dy**2  # (N + 1,) face coefficients
    lower = np.zeros(n)
    upper = np.zeros(n)
    diag = np.ones(n)
    walls = np.zeros(n)
    for j in range(n):
        if j > 0:
            lower[j] = -alpha[j] / rho_c[j]
            diag[j] += alpha[j] / rho_c[j]
        if j < n - 1:
            upper[j] = -alpha[j + 1] / rho_c[j]
            diag[j] += alpha[j + 1] / rho_c[j]
    for row, face, wall in ((0, 0, gap.walls[0]), (n - 1, n, gap.walls[1])):
        if wall != NO_FLUX:  # flux through the face to the wall value m y
            k = 2.0 * alpha[face] / rho_c[row]
            diag[row] += k
            walls[row] += k * (float(wall) - 1.0)
    return lower, diag, upper, walls


@nb.njit(cache=True)
def activity_factors(
    y: np.ndarray,
    lower: np.ndarray,
    diag: np.ndarray,
    upper: np.ndarray,
    walls: np.ndarray,
    out: np.ndarray,
):  # pragma: no cover
    """lambda_j = Y_j / y_j with (1 - xi^2 nabla^2) Y = y, solved for Z = Y - y:
    (1 - xi^2 nabla^2) Z = xi^2 nabla^2 y + the walls' terms (Thomas algorithm:
    the system is an M-matrix, so Y > 0 for y >= 0, y != 0), so that a uniform y
    between no-flux walls gives lambda = 1 exactly; 1 where y_j = 0.

    Args:
        y: (N,) the bare activities int r P_j
        lower, diag, upper, walls: :func:`operator`
        out: (N,) receives lambda
    """
    n = y.shape[0]
    cp = np.empty(n)
    dp = np.empty(n)
    for j in range(n):  # the right-hand side xi^2 nabla^2 y + walls, into dp
        v = walls[j] * y[j]
        if j > 0:
            v -= lower[j] * (y[j - 1] - y[j])
        if j < n - 1:
            v -= upper[j] * (y[j + 1] - y[j])
        dp[j] = v
    cp[0] = upper[0] / diag[0]
    dp[0] = dp[0] / diag[0]
    for j in range(1, n):
        den = diag[j] - lower[j] * cp[j - 1]
        cp[j] = upper[j] / den
        dp[j] = (dp[j] - lower[j] * dp[j - 1]) / den
    Z = np.empty(n)
    Z[n - 1] = dp[n - 1]
    for j in range(n - 2, -1, -1):
        Z[j] = dp[j] - cp[j] * Z[j + 1]
    for j in range(n):
        if y[j] > 0.0:
            out[j] = min(max(1.0 + Z[j] / y[j], 0.0), LAMBDA_MAX)
        else:
            out[j] = 1.0


def factors(gap: Gap, y: ArrayLike) -> np.ndarray:
    """The activity factors lambda of bare activities `y` (N,) (numpy entry)."""
    out = np.empty(gap.cells)
    activity_factors(np.ascontiguousarray(y, float), *operator(gap), out)
    return out


def decay_length(xi: float, cells: int | None = None) -> float:
    """The length over which a departure of the fluidity from the bulk decays in
    a planar gap, in units of the gap: xi (``cells=None``, the continuum), or on
    `cells` layers the discrete equation's cosh(dy/l) = 1 + dy^2/(2 xi^2)."""
    if cells is None:
        return float(xi)
    dy = 1.0 / cells
    return dy / math.acosh(1.0 + 0.5 * (dy / xi) ** 2)


def measured_decay_length(values: np.ndarray, dy: float) -> np.ndarray:
    """The local decay length of a profile u = A e^{-y/l} + B e^{y/l} + C on
    equally spaced points, from its differences d_j = u_{j+1} - u_j (C drops
    out): cosh(dy/l) = (d_{j+1} + d_{j-1}) / (2 d_j). One value per interior
    difference; exact for such profiles, whatever the walls."""
    d = np.diff(np.asarray(values, float))
    ratio = (d[2:] + d[:-2]) / (2.0 * d[1:-1])
    with np.errstate(invalid="ignore"):
        return dy / np.arccosh(ratio)


__all__ = [
    "LAMBDA_MAX",
    "activity_factors",
    "decay_length",
    "factors",
    "measured_decay_length",
    "operator",
]

r"""The stationary state at zero rate, with mechanical noise or rebirth exactly at 0.

At rest the state solves :math:`\alpha Y P'' - rP + P_0 Y = 0`, :math:`Y = \int rP`.
Writing :math:`P = YQ` as for the sheared steady states (:mod:`.steady`),
:math:`(r - DL)Q = P_0` at the noise :math:`D = \alpha Y`, and the state is the root
of :math:`F(D) = D\int Q(D) = \alpha` (normalisation gives :math:`Y = 1/\int Q`).
:math:`F` rises from :math:`F(0^+)` to infinity, so:

* with a background rate (:math:`\varepsilon > 0`) :math:`F(0^+) = 0`: one state,
  with :math:`Y > 0`, for every :math:`\alpha > 0`;
* without it (:math:`\varepsilon = 0`) :math:`F(0^+) = \alpha_c = \int_{|s| < \ell_y}
  P_0(s)(\ell_y^2 - s^2)/2\,ds`, the mean exit time of unit noise times the noise
  (:math:`\ell_y^2/2` for rebirth at 0: HL's :math:`\alpha_c = 1/2`). Above it the
  noise sustains itself: the liquid, :math:`Y > 0` (for HL :math:`D_0 =
  ((\sqrt{4\alpha - 1} - 1)/2)^2`, :func:`.hl.rest_diffusivity`). At or below it no
  state with :math:`Y > 0` exists: Y = 0 at rest (a glass), the noise vanishes and
  every P inside the well is stationary; the rest state is then the one of
  :math:`\alpha = 0`, P0 truncated to the well (the delta itself for ``l0 = 0``).

Without noise and with ``l0 = 0``, :math:`P \propto P_0/r` is the delta at 0.

On a lattice the state is solved exactly for the discrete equations the engine
steps (the three-point Laplacian with zero flux, the cell-averaged rates, the split
delta), so time stepping at rest keeps it to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import brentq

from ..engine.stepper import node_arrays
from ..model import EPPLY


def critical_alpha(model: EPPLY) -> float:
    """alpha_c: above it the noise sustains itself at rest; the formula is
    :attr:`EPPLY.critical_alpha` (on the model, which needs it without importing
    the noise package)."""
    return model.critical_alpha


def _q_of(r, q, dl, D):
    """Q solving (r - D L) Q = q on the nodes (zero flux at the ends)."""
    n = r.size
    c = D / (dl * dl)
    ab = np.zeros((3, n))
    ab[0, 1:] = -c
    ab[2, :-1] = -c
    ab[1] = r + 2.0 * c
    ab[1, 0] -= c
    ab[1, -1] -= c
    return solve_banded((1, 1), ab, q)


def rest_diffusivity_on(model: EPPLY, x: np.ndarray, dl: float) -> float:
    """The noise D = alpha Y of the stationary state at rest on the nodes `x` (0
    when the noise cannot sustain itself, see the module docstring)."""
    if model.alpha == 0:
        return 0.0
    r, q = node_arrays(model, x, dl)

    def F(u: float):
        """ln(D sum(Q) dl) - ln alpha at D = e^u: zero at the self-consistent D."""
        D = math.exp(u)
        return math.log(D * _q_of(r, q, dl, D).sum() * dl) - math.log(model.alpha)

    ly = model.l_y
    lo = math.log(1e-14 * ly * ly)
    if F(lo) >= 0:
        if model.eps > 0:  # noise so weak that D < 1e-14: its effect is round-off
            return 0.0
        return 0.0  # alpha <= alpha_c on these nodes: a glass, Y = 0
    hi = math.log(ly * ly)
    for _ in range(200):
        if F(hi) > 0:
            break
        hi += 2.0
    return math.exp(brentq(F, lo, hi, xtol=1e-14, rtol=1e-15))


def rest_on_nodes(model: EPPLY, x: np.ndarray, dl: float) -> np.ndarray:
    """The stationary state at zero rate on the uniform nodes `x` (spacing `dl`),
    normalised (sum(P) dl = 1); see the module docstring."""
    x = np.asarray(x, float)
    r, q = node_arrays(model, x, dl)
    D = rest_diffusivity_on(model, x, dl)
    if D > 0:
        p = _q_of(r, q, dl, D)
    elif model.eps > 0:
        p = q / r
    else:  # P0 truncated to the well (the split delta for l0 = 0)
        p = np.where(r == 0, q, 0.0)
    p = np.maximum(p, 0.0)
    total = p.sum() * dl
    if not total > 0:
        msg = f"the nodes [{x[0]:.4g}, {x[-1]:.4g}] hold no part of the rest state"
        raise ValueError(msg)
    return p / total

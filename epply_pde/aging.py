r"""An aged sample: rejuvenated, then at rest at zero rate, by exact quadrature.

A rejuvenated sample has every element just reborn, :math:`P(\ell, 0) = P_0(\ell)`.
At zero rate nothing is advected, so with :math:`P = P_0 u` [Owens 2025, eq. 1]

.. math::
    \partial_t u = -r(\ell)\,u + Y(t), \qquad Y(t) = \int r P_0 u\,d\ell,

and u depends on :math:`\ell` only through the rate :math:`r(\ell)`:

.. math::
    u(r, t) = e^{-rt} + \int_0^t e^{-r(t-s)}\,Y(s)\,ds .

The elements outside the well (fast) reach their share of the rest state
:math:`P_0 Y/r` within :math:`1/r`; those inside it (lifetime :math:`1/\varepsilon`)
keep their birth weight and gather the reborn ones, so the state tends to the rest
state :math:`P_0/r` for :math:`t \gg 1/\varepsilon` and in between holds a spectrum
of lifetimes cut off at the age: the aging of a gel at rest.

Numerics. The quadrature nodes are those of the rest state (Gauss-Legendre panels
graded toward the kinks of r, so the thin layer beyond the well edge that survives
longest for :math:`\nu < 1` is resolved). :math:`Y` is advanced on a geometric
time grid (:data:`STEPS_PER_DECADE`) by product integration: over a step, every
:math:`e^{-r(t-s)}` is integrated exactly against the linear interpolant of
:math:`Y`, which makes :math:`u_{k+1} = a + b\,Y_{k+1}` and
:math:`Y_{k+1} = \sum c\,a / (1 - \sum c\,b)` exact for that interpolant (second
order in the step; the mass is conserved to round-off and renormalised). The
readings and moduli after it are the rest state's formulas
(:func:`~epply_pde.response.nodes_response`) with :math:`P_0 u` for :math:`P_0/r`.
"""

from __future__ import annotations

import math

import numpy as np

from .model import EPPLY

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike

__all__ = ["aged_density", "aged_moduli", "aged_nodes", "aged_response"]

#: time steps per decade of the product integration of Y(t)
STEPS_PER_DECADE = 120
#: the first step, in units of the fastest rebirth time 1/max r
FIRST = 1e-3


def _phi(z):
    """((1 - e^-z)/z, (z - 1 + e^-z)/z^2), stable at small z."""
    z = np.asarray(z, float)
    small = z < 1e-4
    zs = np.where(small, 1.0, z)
    e = np.exp(-zs)
    p1 = np.where(small, 1 - z / 2 + z * z / 6, (1 - e) / zs)
    p2 = np.where(small, 0.5 - z / 6 + z * z / 24, (zs - 1 + e) / zs**2)
    return p1, p2


def renewal(
    rates: np.ndarray,
    weights: np.ndarray,
    t_wait: float,
    extra: Sequence[float] | np.ndarray = (),
):
    """u(r, t_wait) at the `rates` of nodes whose birth weights are `weights`
    (P0 w, normalised), and at `extra` rates that carry no weight.

    Returns:
        (u at the rates, u at the extra rates)
    """
    r = np.concatenate([np.asarray(rates, float), np.asarray(extra, float)])
    c = np.concatenate([np.asarray(weights, float) * np.asarray(rates, float),
                        np.zeros(len(extra))])  # fmt: skip
    n = len(rates)
    u = np.ones_like(r)
    y = float(c @ u)
    if t_wait <= 0:
        return u[:n], u[n:]
    h = FIRST / max(float(r.max()), 1.0 / t_wait)
    t, ratio = 0.0, 10.0 ** (1.0 / STEPS_PER_DECADE)
    while t < t_wait:
        h = min(h, t_wait - t)
        e1, e2 = _phi(r * h)
        e1, e2 = h * e1, h * e2
        a = u * np.exp(-r * h) + y * (e1 - e2)
        y = float(c @ a) / (1.0 - float(c @ e2))
        u = a + e2 * y
        t += h
        h = max(h, t) * (ratio - 1.0)
    return u[:n], u[n:]


def _breaks(model: EPPLY, step: float):
    ly, g = model.l_y, float(step)
    kinks = [b * ly for b in model.well.breakpoints]
    span = max(1.5 * ly, 9.0 * model.l0) + 2.0 * abs(g)
    br = {-span, span, -ly, ly, -ly - g, ly - g, *kinks, *(k - g for k in kinks)}
    return np.array(sorted(b for b in br if -span <= b <= span))


def aged_density(model: EPPLY, t_wait: float, x: np.ndarray, w: np.ndarray):
    """The normalised aged density :math:`P_0 u(r(x), t)` on quadrature nodes `x`
    with weights `w`, and the function giving it at other positions."""
    p0 = model.post_hop(x)
    p0 = p0 / (p0 @ w)
    u, _ = renewal(model.rate(x), p0 * w, t_wait)
    norm = float((p0 * u) @ w)

    def at(y: ArrayLike):
        """The normalised aged density at the points `y`."""
        y = np.atleast_1d(np.asarray(y, float))
        _, uy = renewal(model.rate(x), p0 * w, t_wait, model.rate(y))
        return model.post_hop(y) / (model.post_hop(x) @ w) * uy / norm

    return p0 * u / norm, at


def aged_nodes(model: EPPLY, t_wait: float, step: float = 0.0):
    """(nodes, weights, density) of the aged state: graded Gauss-Legendre panels
    over the span of P0 (and the step), the density normalised on them."""
    from .response import graded_nodes

    _check(model, t_wait)
    x, w = graded_nodes(_breaks(model, step))
    p, _ = aged_density(model, t_wait, x, w)
    return x, w, p


def _jumps(model: EPPLY, t_wait: float):
    """(b, P(b-), r(b-), r(b+)) at the jumps of r, for the aged state."""
    if not model.well.jumps:
        return []
    from .response import graded_nodes

    x, w = graded_nodes(_breaks(model, 0.0))
    _, at = aged_density(model, t_wait, x, w)
    out = []
    for b in (j * model.l_y for j in model.well.jumps):
        d = 1e-12 * model.l_y
        rm, rp = float(model.rate(b - d)), float(model.rate(b + d))
        out.append((b, float(at(b - d)[0]), rm, rp))
    return out


def aged_response(
    model: EPPLY, t_wait: float, times: ArrayLike, step: float | None = None
) -> np.ndarray:
    """The reading after a step from the aged state (model units): sigma(t) for a
    `step`, G(t) (in units of the modulus) for None; the rest state's formulas
    (:func:`~epply_pde.response.rest_response`) over the aged density."""
    from .response import nodes_response

    _check(model, t_wait)
    return nodes_response(model, lambda s: aged_nodes(model, t_wait, s), times,
                          step, _jumps(model, t_wait))  # fmt: skip


def aged_moduli(model: EPPLY, t_wait: float, omegas: ArrayLike) -> np.ndarray:
    """The complex modulus G* of the aged state at the model angular frequencies
    (units of the modulus)."""
    from .response import nodes_moduli

    _check(model, t_wait)
    return nodes_moduli(model, aged_nodes(model, t_wait), np.asarray(omegas, float),
                        _jumps(model, t_wait))  # fmt: skip


def _check(model: EPPLY, t_wait: float) -> None:
    if not model.well.symmetric:
        msg = f"the aged state needs a symmetric well; {model.well.name!r} is not"
        raise ValueError(msg)
    if model.l0 == 0 or model.alpha > 0:
        msg = (
            "the aged state needs a Gaussian rebirth (l0 > 0) and no mechanical "
            "noise (alpha = 0)"
        )
        raise ValueError(msg)
    if not (math.isfinite(t_wait) and t_wait >= 0):
        raise ValueError(f"t_wait={t_wait!r} must be a time >= 0 (model units)")

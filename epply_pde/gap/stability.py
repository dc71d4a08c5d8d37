r"""The linear stability of homogeneous start-up across a gap (transient banding).

**The tangent-linear equation.** A planar gap sheared at the wall rate
:math:`\dot\Gamma` from a homogeneous state stays homogeneous, :math:`\bar P(\ell,
t)`, unless perturbed. A perturbation :math:`\delta P(\ell, t)\cos(ky)` of
wavenumber :math:`k \neq 0` (an eigenmode of the layers' Laplacian with no-flux
walls) has zero mean across the gap, so it changes neither the wall rate nor, the
stress being uniform, the stress: :math:`\delta\sigma = 0`. Linearising the
layer equation :math:`\partial_t P + \dot\gamma\,\partial_\ell P = -\lambda r P +
P_0 \lambda y` (:mod:`.cooperativity`: :math:`\lambda = Y/y`,
:math:`Y = (1 - \xi^2\partial_y^2)^{-1} y`) about :math:`\bar P` (where
:math:`\bar\lambda = 1`, :math:`\bar Y = \bar y`) gives

.. math::
    \partial_t\delta P + \dot\Gamma\,\partial_\ell\delta P
    + \delta\dot\gamma\,\partial_\ell\bar P
    = -r\,\delta P - \delta\lambda\, r\bar P + P_0\,\chi\,\delta y,

with :math:`\delta y = \int r\,\delta P\,d\ell`, the cooperativity's damping
:math:`\chi = 1/(1 + \xi^2k^2)`, :math:`\delta Y = \chi\,\delta y`,
:math:`\delta\lambda = (\chi - 1)\,\delta y/\bar y`, and the local rate fixed by
:math:`\delta\sigma = 0` (the control law, linearised; :math:`\int\delta P = 0`):

.. math::
    \delta\dot\gamma = \int\ell\, r\,\delta P\,d\ell
    + \delta\lambda\int\ell\, r\bar P\,d\ell - \delta Y\int\ell P_0\,d\ell.

Without cooperativity every mode grows alike; :math:`\xi` damps the short ones.
The growth is not exponential at a fixed rate (the base state evolves: the
start-up), so :func:`tangent_linear` integrates the pair (:math:`\bar P`,
:math:`\delta P`) along the start-up, in the frame that moves with the base flow
(:math:`s = \ell - \dot\Gamma t`, where the base advection is exact), on its own
uniform grid with fourth-order differences for :math:`\partial_\ell\bar P` and
scipy's DOP853: an independent check of the gap's engine. Its growth rate
:math:`d\ln|\delta\dot\gamma|/dt` is what a seeded gap start-up shows while the
perturbation is small. Where the stress falls with strain after the overshoot it
is positive, as Moorcroft & Fielding's criterion says [PRL 110, 086001 (2013)].

The initial perturbation is that of :class:`~epply_pde.gap.Gap`: a dilation of
layer j's P by :math:`1 + \delta e_j`, i.e. :math:`\delta P(\ell, 0) =
-e_j\delta\,(\bar P + (\ell - \bar m)\,\partial_\ell\bar P)` per unit
:math:`e_j\delta` (:math:`\bar m` the mean of :math:`\bar P`).
"""

from __future__ import annotations

import math

import numpy as np

from ..model import EPPLY

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


def mode_wavenumber(mode: int, cells: int) -> float:
    """The wavenumber k of mode m on `cells` layers with no-flux walls (the
    discrete Laplacian's eigenvalue is -k^2): k^2 = (2 - 2 cos(m pi/N)) N^2
    (-> m pi as N grows)."""
    return cells * math.sqrt(2.0 - 2.0 * math.cos(math.pi * mode / cells))


def _ddx(P: np.ndarray, ds: float) -> np.ndarray:
    """dP/ds by fourth-order central differences (P vanishes at the ends)."""
    out = np.zeros_like(P)
    out[2:-2] = (P[:-4] - 8 * P[1:-3] + 8 * P[3:-1] - P[4:]) / (12 * ds)
    return out


def tangent_linear(
    model: EPPLY,
    rate: float,
    times: ArrayLike,
    *,
    wavenumber: float = 0.0,
    cooperativity: float = 0.0,
    cells_per_l0: float = 40.0,
    rtol: float = 1e-9,
) -> dict[str, np.ndarray]:
    """The tangent-linear start-up from P0 (``initial="post_hop"``): the base
    stress and the local-rate perturbation of a mode of wavenumber k.

    Args:
        model: the material (alpha = 0, l0 > 0)
        rate: the wall rate of the start-up
        times: the output times (model time; sorted, repeats dropped)
        wavenumber: k, in units of 1/gap (:func:`mode_wavenumber`)
        cooperativity: xi, in units of the gap
        cells_per_l0: the resolution of the co-moving grid
        rtol: the integrator's tolerance

    Returns:
        ``time``, ``strain``, ``stress`` (the base's), ``rate_perturbation`` (the
        local rate's, per unit dilation e_j delta) and ``growth_rate``
        (d ln|rate_perturbation|/dt, by differences of the outputs)
    """
    from scipy.integrate import solve_ivp

    model.check_supported("the tangent-linear start-up")
    times = np.unique(np.asarray(times, float))
    chi = 1.0 / (1.0 + (cooperativity * wavenumber) ** 2)
    l0 = model.l0
    ds = l0 / cells_per_l0
    strain = abs(rate) * times[-1]
    s = np.arange(-strain - 8 * l0, 8 * l0 + ds, ds) * (1.0 if rate > 0 else -1.0)
    s = np.sort(s)
    n = s.size
    P0 = model.post_hop_on(s, ds)
    dP0 = -(P0 + s * _ddx(P0, ds))  # the unit dilation (the mean of P0 is 0)

    def terms(t: float, u: np.ndarray):
        """(P, dP, r, q, y, dy, dlam, dgam) at time t: the linearised closure."""
        P, dP = u[:n], u[n:]
        l = s + rate * t
        r = model.rate(l)
        q = model.post_hop_on(l, ds)
        y = (r * P).sum() * ds
        dy = (r * dP).sum() * ds
        dlam = (chi - 1.0) * dy / y if y > 0 else 0.0
        dgam = ((l * r * dP).sum() + dlam * (l * r * P).sum()
                - chi * dy * (l * q).sum()) * ds  # fmt: skip
        return P, dP, r, q, y, dy, dlam, dgam

    def rhs(t: float, u: np.ndarray):
        P, dP, r, q, y, dy, dlam, dgam = terms(t, u)
        out = np.empty_like(u)
        out[:n] = -r * P + q * y
        out[n:] = -dgam * _ddx(P, ds) - r * dP - dlam * r * P + q * chi * dy
        return out

    sol = solve_ivp(rhs, (0.0, times[-1]), np.concatenate([P0, dP0]),
                    method="DOP853", t_eval=times, rtol=rtol, atol=1e-14)  # fmt: skip
    if not sol.success:  # pragma: no cover - the integrator's own failure
        raise RuntimeError(f"the tangent-linear integration failed: {sol.message}")
    stress, gammas = [], []
    for t, u in zip(sol.t, sol.y.T, strict=True):
        P, *_, g = terms(t, u)
        gammas.append(g)
        stress.append(model.modulus * ((s + rate * t) * P).sum() * ds)
    dgam = np.array(gammas)
    with np.errstate(divide="ignore", invalid="ignore"):
        growth = np.gradient(np.log(np.abs(dgam)), sol.t)
    return {
        "time": sol.t,
        "strain": rate * sol.t,
        "stress": np.array(stress),
        "rate_perturbation": dgam,
        "growth_rate": growth,
    }


__all__ = ["mode_wavenumber", "tangent_linear"]

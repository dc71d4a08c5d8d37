r"""Exact steady states with mechanical noise (the Hebraud-Lequeux family) and with
rebirth exactly at 0.

With noise the steady state at a rate :math:`\dot\gamma > 0` solves

.. math::
    \alpha Y P'' - \dot\gamma P' - r P + P_0 Y = 0, \qquad Y = \int r P\,d\ell .

Write :math:`P = YQ`: Q solves the linear equation :math:`DQ'' - \dot\gamma Q' - rQ =
-P_0` at the diffusivity :math:`D = \alpha Y`, normalisation gives :math:`Y =
1/\int Q(D)`, and the steady state is the root of the one-dimensional equation
:math:`D\int Q(D)\,d\ell = \alpha`, solved for :math:`\ln D`. Integrating the
equation for Q over the line gives :math:`\int rQ = \int P_0 = 1`, so that
:math:`\int rP = Y` follows (the solvers report :math:`\int rQ` as a check). For
``l0 = 0`` the source is a delta at 0: :math:`D[Q']_0 = -1`.

Three solvers, chosen by the model:

* the top hat (and the power law with :math:`\nu = 0`), where r is constant on
  three intervals: Q is a sum of exponentials on each, and the Green's function of a
  unit source at s follows from a 3x3 tridiagonal system for Q at the nodes
  :math:`\{-\ell_y, s, \ell_y\}`. Its integrals :math:`A(s) = \int G(\ell, s)\,
  d\ell` (the mean lifetime of an element born at s) and :math:`B(s) = \int \ell
  G\,d\ell` are closed forms of :math:`\varphi`-functions, free of cancellation;
  delta rebirth is then exact (its first moment written in odd quantities, so that
  the Newtonian branch :math:`\sigma = \eta\dot\gamma` keeps its digits as
  :math:`\dot\gamma \to 0`), and Gaussian rebirth is the exact quadrature
  :math:`\int P_0 A\,ds`, graded toward the kinks of A at :math:`\pm\ell_y`;
* every other well: the collocation solver of :mod:`~epply_pde.noise.bvp`;
* no noise with delta rebirth: the characteristic solution :math:`Q =
  \dot\gamma^{-1} e^{-(R(\ell) - R(0))/\dot\gamma}` for :math:`\ell > 0`, integrated
  by Gauss-Legendre on panels of at most one e-fold.

Negative rates follow by mirror symmetry (the mirrored well for an asymmetric one).
The root in :math:`\ln D` is found by secant steps into Brent's method, to
``0.1 rtol``; a flow curve continues D from rate to rate. Accuracy: to rtol, except
that outside the delta-reborn top hat, on the Newtonian branch (:math:`\alpha >
\ell_y^2/2`, :math:`|\dot\gamma| \ll 1`) the stress is a difference of the two
halves of P and keeps about :math:`10^{-16}\langle|\ell|\rangle/|\sigma|` (1e-8
relative at :math:`\dot\gamma = 10^{-8}`). Closed forms of the Hebraud-Lequeux
limits are in :mod:`~epply_pde.noise.hl`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..characteristics import SteadyState, check_rate, panel_steady_state
from ..model import EPPLY
from ..wells.builtin import PowerLaw, TopHat
from . import bvp, exact

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from pde import CartesianGrid

# ----------------------------------------------------------- other wells, no noise


class _Collocation:
    """Any well with noise: the collocation solver, on panels made at the first
    diffusivity it meets and kept (and refined) through the root search."""

    def __init__(self, rate: bvp.Rates, g: float, l0: float, rtol: float):
        self.rate, self.g, self.l0, self.rtol = rate, g, l0, rtol
        self.panels: bvp.Panels | None = None
        self.mesh_d: float | None = None  # the diffusivity the panels were made for
        self.last: bvp.Solution | None = None

    def solution(self, D: float, fresh: bool = False):
        """The collocation solution at the diffusivity `D` (on new panels if
        `fresh`)."""
        if fresh or self.panels is None:
            self.panels, self.mesh_d = None, D
        sol = bvp.solve(self.rate, self.g, D, self.l0, self.rtol, self.panels)
        self.panels, self.last = sol.panels, sol
        return sol

    def moments(self, D: float):
        """(int Q, int l Q, int r Q) at the diffusivity `D`."""
        sol = self.solution(D)
        return sol.m0, sol.m1, sol.mr


class _Advected:
    """No noise, rebirth at 0: Q = exp(-(R(l) - R(0))/g)/g for l > 0, integrated by
    Gauss-Legendre on panels of at most one e-fold, split and graded at kinks."""

    EFOLDS = 60.0

    def __init__(self, rate: bvp.Rates, g: float, rtol: float):
        self.rate, self.g = rate, g
        n = 16 if rtol < 1e-9 else 10
        u, w = np.polynomial.legendre.leggauss(n)
        self.u, self.w = 0.5 * (u + 1.0), 0.5 * w
        ly = rate.l_y
        end, width = 0.0, ly
        for _ in range(400):
            inc = self.decay(end, end + width)
            if inc > 2.0 * self.EFOLDS and width > 1e-12 * (1.0 + end):
                width *= 0.5  # the step would overshoot: shorten it
                continue
            end += width
            if self.decay(0.0, end) >= self.EFOLDS:
                break
            width *= 2.0
        else:
            msg = "the rate does not rise enough for a steady state (Q does not decay)"
            raise ValueError(msg)
        kinks = [k for k in rate.kinks if 0 < k < end]
        edges = np.unique([0.0, end, *kinks])
        for k in kinks:
            steps = ly * 2.0 ** -np.arange(1, 44)
            edges = np.unique(np.concatenate([edges, k - steps, k + steps]))
        edges = edges[(edges >= 0) & (edges <= end)]
        for _ in range(80):
            a, b = edges[:-1], edges[1:]
            pieces = np.maximum(np.ceil(self.decay(a, b)), 1)
            # and bisect where r more than doubles (r's own singularities, e.g.
            # (l - 1)^nu with nu < 1, then sit far from the Gauss points)
            rs = rate(a[:, None] + (b - a)[:, None] * np.linspace(1e-9, 1.0, 5))
            uneven = rs.max(axis=1) > 2.0 * rs.min(axis=1)
            uneven &= (b - a) > 1e-13 * np.maximum(ly, b)
            pieces = np.where(uneven, np.maximum(pieces, 2), pieces).astype(int)
            if np.all(pieces == 1):
                break
            starts = np.repeat(a, pieces)
            step = np.repeat((b - a) / pieces, pieces)
            offs = np.arange(pieces.sum()) - np.repeat(
                np.cumsum(pieces) - pieces, pieces
            )
            edges = np.unique(np.append(starts + offs * step, edges[-1]))
        a, b = edges[:-1], edges[1:]
        self.x = (a[:, None] + (b - a)[:, None] * self.u).ravel()
        self.wt = ((b - a)[:, None] * self.w).ravel()

    def decay(self, a: ArrayLike, b: ArrayLike):
        """int_a^b r dl / gdot: the e-folds between a and b."""
        return self.rate.integral(a, b) / self.g

    def q(self, x: ArrayLike):
        """Q at the points `x` without noise (advected from the source)."""
        x = np.asarray(x, float)
        out = np.zeros_like(x)
        pos = x >= 0
        out[pos] = np.exp(-self.decay(0.0, x[pos])) / self.g
        return out

    def moments(self, D: float = 0.0):
        """(int Q, int l Q, int r Q) without noise (`D` is not used)."""
        q = self.q(self.x) * self.wt
        return float(q.sum()), float(q @ self.x), float(q @ self.rate(self.x))


# ------------------------------------------------------------- self-consistency


def _root(phi, u0: float, xtol: float, slope: float = 1.0):
    """The root of the increasing function phi(u) near u0, and the last slope.

    Secant steps from u0, started with the `slope` guess and at most 8 long, until
    the root is bracketed; then Brent's method on the bracket.
    """
    u, f = u0, phi(u0)
    s = slope
    for _ in range(200):
        if f == 0:
            return u, s
        step = -f / s if s > 0 and math.isfinite(s) else -math.copysign(1.0, f)
        step = max(-8.0, min(8.0, step))
        if abs(step) <= xtol + 4e-16 * abs(u):  # converged (to the spacing of u)
            return u + step, s
        new = min(max(u + step, -690.0), 690.0)
        fn = phi(new)
        if (fn > 0) != (f > 0) or fn == 0:
            lo, hi = sorted((u, new))
            root = brentq(phi, lo, hi, xtol=xtol, rtol=1e-15, maxiter=200)
            return root, (fn - f) / (new - u)
        if new != u and fn != f:
            s = (fn - f) / (new - u)
        u, f = new, fn
    msg = "no self-consistent noise found (the diffusivity search did not converge)"
    raise RuntimeError(msg)


def _is_top_hat(model: EPPLY) -> bool:
    well = model.well
    return isinstance(well, TopHat) or (isinstance(well, PowerLaw) and well.nu == 0)


def _top_hat(model: EPPLY, g: float, rtol: float) -> exact.TopHat:
    well = model.well
    r_out = well.floor + (1.0 / well.tau if isinstance(well, TopHat) else 1.0)
    return exact.TopHat(model.l_y, well.floor, r_out, g, model.l0, rtol)


class _Steady:
    """The self-consistent steady state of one rate: stress, Y, D, and Q(l)."""

    def __init__(
        self, model: EPPLY, shear_rate: float, rtol: float, guess=None, slope=1.0
    ):
        g = float(shear_rate)
        self.sign = 1.0 if g > 0 else -1.0
        ga = abs(g)
        self.model, self.g, self.rtol = model, ga, rtol
        rate = bvp.Rates(model, self.sign)
        self.rate = rate
        self.slope = slope
        if model.alpha == 0:  # delta rebirth without noise
            adv = _Advected(rate, ga, rtol)
            self._finish(0.0, adv.moments(), adv.q)
            return
        self.solver: exact.TopHat | _Collocation
        if _is_top_hat(model):
            self.solver = _top_hat(model, ga, rtol)
        else:
            self.solver = _Collocation(rate, ga, model.l0, rtol)
        scales = [rate.l_y, rate.length_scale or math.inf]
        if model.l0 > 0:
            scales.append(model.l0)
        # below this diffusivity its effect on the moments, ~D/(g L), is round-off
        self.negligible = 1e-3 * min(rtol, 1e-10) * ga * min(scales)
        self._zero = None
        alpha = model.alpha
        cache: dict[float, tuple] = {}

        def moments(u: float):
            """The moments at D = e^u (memoised)."""
            if u not in cache:
                cache[u] = self._moments(math.exp(u))
            return cache[u]

        def phi(u: float):
            """u + ln M0(e^u) - ln alpha: zero at the self-consistent noise."""
            m0 = moments(u)[0]
            return u + math.log(m0) - math.log(alpha)

        if guess is None:
            y0 = 1.0 / (
                rate.l_y / ga + 1.0 / float(rate(np.array([2.0 * rate.l_y]))[0])
            )
            guess = alpha * y0
        xtol = max(0.1 * rtol, 1e-15)
        u, self.slope = _root(phi, math.log(guess), xtol, slope)
        solver = self.solver
        if isinstance(solver, _Collocation):
            if abs(u - math.log(solver.mesh_d or math.exp(u))) > math.log(2.0):
                # the panels were made for a guess far from the root: remake them
                solver.solution(math.exp(u), fresh=True)
                cache.clear()
                u, self.slope = _root(phi, u, xtol, self.slope)
            if solver.last is None or solver.last.D != math.exp(u):
                solver.solution(math.exp(u))
        D = math.exp(u)
        m0, m1, mr = moments(u)
        if isinstance(solver, exact.TopHat) and model.l0 == 0:
            m1 = solver.first_moment(D)  # free of the Newtonian cancellation
        self._finish(D, (m0, m1, mr), None)

    def _moments(self, D):
        if D <= self.negligible and isinstance(self.solver, _Collocation):
            if self._zero is None:
                self._zero = self._zero_noise()
            return self._zero
        return self.solver.moments(D)

    def _zero_noise(self):
        """The moments without noise (the limit of vanishing D)."""
        model = self.model
        if model.l0 == 0:
            return _Advected(self.rate, self.g, self.rtol).moments()
        s = panel_steady_state(model.replace(alpha=0.0), self.g, rtol=self.rtol)
        m0 = 1.0 / s.yield_rate
        return m0, s.stress / model.modulus * m0, 1.0

    def _q_function(self, D):
        solver = self.solver
        if isinstance(solver, exact.TopHat):
            if self.model.l0 == 0:
                return lambda x: solver.q(D, x)
            sol = bvp.solve(self.rate, self.g, D, self.model.l0, self.rtol)
            return sol.q
        if D <= self.negligible:
            if self.model.l0 == 0:
                return _Advected(self.rate, self.g, self.rtol).q
            sol = bvp.solve(self.rate, self.g, D, self.model.l0, self.rtol)
            return sol.q
        return solver.last.q

    def _finish(self, D, moments, q):
        m0, m1, mr = moments
        self.diffusivity = D
        self.yield_rate = 1.0 / m0
        self.stress = self.sign * self.model.modulus * m1 / m0
        self.flux = mr  # the integral of r Q: 1 up to the discretisation
        self._q = q

    def density(self, x: ArrayLike):
        """P at the points x (the mirror image of the solved one for gdot < 0)."""
        if self._q is None:
            self._q = self._q_function(self.diffusivity)
        return self.yield_rate * self._q(self.sign * np.asarray(x, float))


def steady_state(
    model: EPPLY,
    shear_rate: float,
    grid: CartesianGrid | None = None,
    *,
    rtol: float = 1e-14,
) -> SteadyState:
    """The steady state of a model with noise (alpha > 0) or delta rebirth (l0 = 0);
    the arguments and the result are those of :func:`~epply_pde.steady_state`."""
    g = check_rate(shear_rate)
    st = _Steady(model, g, rtol)
    return _result(st, g, grid)


def _result(st: _Steady, g: float, grid) -> SteadyState:
    if grid is None:
        return SteadyState(g, st.stress, st.yield_rate)
    from pde import ScalarField

    x = grid.cell_coords[:, 0]
    dl = grid.discretization[0]
    p = np.maximum(st.density(x), 0.0)
    mass = p.sum() * dl
    if not mass > 0:
        msg = f"the grid {grid} does not cover the steady state at shear rate {g:g}"
        raise ValueError(msg)
    field = ScalarField(grid, p / mass, label="P")
    return SteadyState(g, st.stress, st.yield_rate, field, mass_defect=abs(1.0 - mass))


def flow_curve(
    model: EPPLY, shear_rates: ArrayLike, *, rtol: float = 1e-7
) -> np.ndarray:
    """The steady stress at each rate, continuing the noise from rate to rate."""
    rates = np.atleast_1d(np.asarray(shear_rates, float))
    out = np.empty(rates.size)
    seen: list[tuple[float, float]] = []  # (ln |gdot|, ln D)
    slope = 1.0
    for i, g in enumerate(rates):
        g = check_rate(g)
        guess = None
        if model.alpha > 0 and seen:
            lg = math.log(abs(g))
            if len(seen) >= 2 and seen[-1][0] != seen[-2][0]:
                (x0, y0), (x1, y1) = seen[-2], seen[-1]
                slope = min(max((y1 - y0) / (x1 - x0), -1.0), 2.0)
                guess = math.exp(y1 + slope * (lg - x1))
            else:
                guess = math.exp(seen[-1][1])
        st = _Steady(model, g, rtol, guess, slope)
        slope = st.slope
        if st.diffusivity > 0:
            seen.append((math.log(abs(g)), math.log(st.diffusivity)))
        out[i] = st.stress
    return out

"""Exact steady states under constant shear, by the method of characteristics.

Under a constant rate :math:`\\dot\\gamma > 0` the stationary distribution solves the
linear first-order ODE :math:`\\dot\\gamma P' = -rP + P_0 Y` along :math:`\\ell`, whose
solution is

.. math::
    P(\\ell) = \\frac{Y}{\\dot\\gamma}\\int_{-\\infty}^{\\ell} P_0(s)\\,
    e^{-(R(\\ell)-R(s))/\\dot\\gamma}\\,ds, \\qquad R' = r,

with :math:`Y` fixed by :math:`\\int P = 1`. We write :math:`P = YQ` and march
:math:`Q' = -kQ + f` (:math:`k = r/\\dot\\gamma`, :math:`f = P_0/\\dot\\gamma`) across
panels, accumulating :math:`M_0 = \\int Q` and :math:`M_1 = \\int \\ell Q`; then
:math:`Y = 1/M_0` and :math:`\\sigma = G M_1/M_0`. Each panel is one of two kinds:

* *resolved* (``R``): the decay over the panel is at most ``KAPPA`` e-folds, so the
  exact integrals are smooth and Gauss-Legendre quadrature applies;
* *slow manifold* (``S``): the decay length :math:`1/k` is much shorter than the
  scale :math:`L` on which :math:`P_0/r` varies. There the solution is the slow
  manifold :math:`Q_s = \\sum_n (-D)^n (P_0/r)`, :math:`D = k^{-1} d/d\\ell`, plus the
  exact homogeneous transient :math:`(Q(a) - Q_s(a))e^{-(K(\\ell) - K(a))}`; the series
  is summed by Chebyshev differentiation on the panel.

All exponentials have non-positive arguments, so the method neither overflows nor
underflows harmfully at :math:`\\dot\\gamma = 10^{-6}` or :math:`10^4`. Negative rates
follow by mirror symmetry. The cost is a few hundred panels whatever the rate.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pde import ScalarField

from .model import EPPLY

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from pde import CartesianGrid

    from .wells import Well

STIFF = 100.0  # k * L above which the slow-manifold series is used
SLOW_DECAY = 100.0  # least decay across a slow-manifold panel (series stays stable)
RATIO = 1.5  # largest rate ratio across a panel (unless it barely decays)
SOURCE_TAIL = math.sqrt(2.0 * math.log(1e19))  # P0 < 1e-19 P0(0) beyond this * l0
TAIL_DECAY = 50.0  # e-folds of decay beyond the source that the march covers
# Gauss-Legendre orders of the resolved panels, and the relative error each is
# trusted to: the worst stress errors measured over power-law, top-hat and smoothed
# wells, gdot 1e-5..1e3, were 3e-15 (8 points), 8e-12 (6) and 2.8e-8 (5), except the
# smoothed well of width 0.05 at gdot = 1e-3, 4.9e-10 with 6 points
GL_ORDERS = {8: 1e-14, 6: 1e-11, 5: 3e-8}
# the largest decay (e-folds) across a resolved panel, for each order. Where r is
# constant (the top hat beyond its edge) only this limits a panel, and the
# high-rate stress sits in that exponential tail: n-point Gauss-Legendre integrates
# exp(-x) over kappa e-folds to a relative ~kappa^(2n+1) (n!)^4 / ((2n+1) (2n)!^3),
# so 6 and 5 points need kappa <= 2 and 2.5 (4 and 6 once gave 2e-8 and 6e-5)
KAPPA = {8: 2.0, 6: 2.0, 5: 2.5}
N_CHEB = 16
MAX_SERIES = 14
# near a point where the rate is not analytic (the power law's kink for a
# fractional nu, the smoothed well's complex poles) a panel is at most GRADE times
# its distance to it, unless it decays less than ROUGH times the rule's error:
# GL_ORDERS holds only where the integrand is analytic on a few panel widths
# (a panel touching the kink of nu = 0.1 had cost 1.1e-7 at gdot = 100)
GRADE = 0.3
ROUGH = 100.0


def _gauss(n):
    u, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (u + 1.0), 0.5 * w


_GL = {n: _gauss(n) for n in GL_ORDERS}


def _gl_order(rtol: float) -> int:
    """The cheapest rule whose measured error is below `rtol`."""
    for n in sorted(GL_ORDERS):
        if GL_ORDERS[n] <= rtol:
            return n
    return max(GL_ORDERS)


def lobatto(n: int):
    """Chebyshev-Lobatto points on [0, 1] (increasing), the differentiation matrix,
    Clenshaw-Curtis weights and barycentric weights."""
    j = np.arange(n)
    t = np.cos(np.pi * j / (n - 1))[::-1]  # increasing on [-1, 1]
    c = np.where((j == 0) | (j == n - 1), 2.0, 1.0) * (-1.0) ** j
    c = c[::-1] if n % 2 == 0 else c
    dx = t[:, None] - t[None, :]
    d = np.outer(c, 1 / c) / (dx + np.eye(n))
    d -= np.diag(d.sum(axis=1))
    # Clenshaw-Curtis weights on [-1, 1] for the increasing points
    theta = np.pi * j / (n - 1)
    w = np.zeros(n)
    for k in range(n):
        s = 0.0
        for m in range(1, (n - 1) // 2 + 1):
            b = 1.0 if 2 * m == n - 1 else 2.0
            s += b / (4 * m * m - 1) * math.cos(2 * m * theta[k])
        ck = 1.0 if k in (0, n - 1) else 2.0
        w[k] = ck / (n - 1) * (1 - s)
    w = w[::-1]
    bary = np.where((j == 0) | (j == n - 1), 0.5, 1.0) * (-1.0) ** j
    return 0.5 * (t + 1), 2.0 * d, 0.5 * w, bary


_CH_U, _CH_D, _CH_W, _CH_BARY = lobatto(N_CHEB)


@dataclasses.dataclass(frozen=True)
class SteadyState:
    """The exact steady state at one shear rate.

    Attributes:
        shear_rate (float): the imposed rate
        stress (float): the continuum stress :math:`G\\int\\ell P` (not a grid sum)
        yield_rate (float): the continuum :math:`Y = \\int r P`
        field (ScalarField | None): P on the requested grid, normalised on the grid
        mass_defect (float): :math:`|1 - \\sum_i P(\\ell_i)\\Delta\\ell|` before the
            normalisation: the quadrature error of the grid plus any mass beyond it
            (0 without a grid). Values above ~1e-6 mean the grid is too short or too
            coarse for the rate.
    """

    shear_rate: float
    stress: float
    yield_rate: float
    field: ScalarField | None = None
    mass_defect: float = 0.0


# --------------------------------------------------------------------------- panels


def _split(edges, pieces):
    """Split panel k of `edges` into pieces[k] equal parts."""
    pieces = np.maximum(pieces.astype(int), 1)
    a, b = edges[:-1], edges[1:]
    start = np.repeat(a, pieces)
    width = np.repeat((b - a) / pieces, pieces)
    offset = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    return np.append(start + offset * width, edges[-1])


def _split_panels(a, b, pieces):
    """Split panel k = [a_k, b_k] into pieces[k] equal parts; return the new (a, b)."""
    pieces = np.maximum(pieces.astype(int), 1)
    width = np.repeat((b - a) / pieces, pieces)
    offset = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    start = np.repeat(a, pieces) + offset * width
    end = start + width
    last = np.cumsum(pieces) - 1
    end[last] = b  # exactly, so that neighbours share their edges
    return start, end


def _refine_geometric(edges, points, levels=12):
    """Add edges that approach each kink in `points` geometrically."""
    extra = []
    for p in points:
        gaps = np.abs(edges - p)
        gaps = gaps[gaps > 0]
        if gaps.size == 0:
            continue
        near = gaps.min()
        extra.extend(p + s * near * 0.5**k for k in range(1, levels) for s in (-1, 1))
    return np.unique(np.concatenate([edges, extra]))


def singularities(well: Well, ly: float) -> tuple[float, float, bool]:
    """(sx, sy, outer): the rate of a built-in well is analytic but at
    +-sx +- i sy (in units of l; sx = inf: nowhere but at its breaks, and for
    plugin wells, unknown); `outer`: only on the pieces outside [-sx, sx]. The
    power law's (|x| - 1)^nu is singular at its kink unless nu is a whole number
    (inside the well it is the constant eps); the smoothed well's tanh has poles
    at |x| = 1 +- i pi w / 2."""
    from .wells.builtin import PowerLaw, Smoothed

    # the two wells of these kernels (kernel_id; a subclass keeps its parent's)
    if isinstance(well, PowerLaw) and well.nu != round(well.nu):
        return ly, 0.0, True
    if isinstance(well, Smoothed):
        return ly, 0.5 * math.pi * well.width * ly, False
    return math.inf, 0.0, False


def gap(a: np.ndarray, b: np.ndarray, sx: float, sy: float, outer: bool = False):
    """The distance from the panels [a, b] to the nearest point +-sx +- i sy (see
    :func:`singularities`)."""
    d = np.full(np.shape(a), np.inf)
    for c in (-sx, sx):
        with np.errstate(invalid="ignore"):
            dx = np.minimum(np.abs(a - c), np.abs(b - c))
        dx = np.where((a <= c) & (c <= b), 0.0, dx)
        d = np.minimum(d, np.hypot(dx, sy))
    if outer:
        d = np.where((-sx <= a) & (b <= sx), np.inf, d)
    return d


def inside(a: np.ndarray, b: np.ndarray, x: np.ndarray):
    """The points `x` of the panels [a, b] moved just inside their ends (by 1e-13
    of the panel, and more than round-off): the rate of a well that jumps at a
    break is that of the panel's side there, not the other's (a top hat's outer
    panel from l_y took the inner rate at its first node, and the slow manifold's
    series turned that jump into a spurious odd stress: 10% and of the wrong sign
    at eps = 2.9, gdot = 2e-6)."""
    inset = np.maximum(1e-13 * (b - a), 1e-15 * np.maximum(1.0, np.abs(a) + np.abs(b)))
    lo, hi = a + inset, b - inset
    mid = 0.5 * (a + b)
    return np.where(lo < hi, np.clip(x, lo, hi), mid)


class _Problem:
    """The ODE Q' = -k Q + f of one rate, with the helpers the panels need."""

    def __init__(
        self, model: EPPLY, shear_rate: float, kappa: float = 2.0, rough=1e-12
    ):
        self.model = model
        self.kappa = kappa
        self.rough = rough
        self.sing = singularities(model.well, model.l_y)
        self.g = float(shear_rate)
        self.l0 = model.l0
        self.src = SOURCE_TAIL * model.l0

    def k(self, l: ArrayLike):
        """r(l)/gdot: the decay per unit strain."""
        return self.model.rate(l) / self.g

    def dK(self, a: ArrayLike, b: ArrayLike):
        """Decay (e-folds) from a to b."""
        return self.model.rate_integral(a, b) / self.g

    def f(self, l: ArrayLike):
        """P0(l)/gdot: the source per unit strain."""
        return self.model.post_hop(l) / self.g

    def scale(self, l: ArrayLike, r: ArrayLike):
        """The length on which P0/r varies (smaller of the two scales)."""
        dr = np.abs(self.model.rate_derivative(l))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            lr = np.where(dr > 0, r / dr, np.inf)
        # P0 only matters where it is not negligible
        lp = np.where(
            np.abs(l) < self.src, self.l0**2 / np.maximum(np.abs(l), self.l0), np.inf
        )
        return np.minimum(lr, lp)

    def end(self) -> float:
        """Where the march can stop: TAIL_DECAY e-folds beyond the source."""
        start = max(self.src, 1.5 * self.model.l_y)
        width = max(self.model.l_y, self.src)
        for _ in range(200):
            if self.dK(start, start + width) >= TAIL_DECAY:
                break
            width *= 2.0
        return start + width

    def panels(self):
        """Return panel edges and a boolean 'slow manifold' flag per panel."""
        ly = self.model.l_y
        lo, hi = -self.src, self.end()
        kinks = [ly * p for p in self.model.well.breakpoints if lo < ly * p < hi]
        h_src = min(0.5 * self.l0, 0.25 * ly)
        n0 = max(4, int(math.ceil((self.src - lo) / h_src)))
        edges = np.unique(
            np.concatenate(
                [np.linspace(lo, self.src, n0 + 1), kinks, [0.0, hi], [self.src]]
            )
        )
        edges = edges[(edges >= lo) & (edges <= hi)]
        edges = _refine_geometric(edges, kinks)
        # refine panel by panel: a panel that needs no split is final, so each round
        # only evaluates the panels the previous one created
        a, b = edges[:-1], edges[1:]
        done_a, done_b, done_slow = [], [], []
        for _ in range(80):
            width = b - a
            # the rate and its scale at the ends and the middle, in one batch
            pts = np.stack([a, 0.5 * (a + b), b])
            rs = self.model.rate(inside(a[None, :], b[None, :], pts))
            rmin, rmax = rs.min(axis=0), rs.max(axis=0)
            dk = self.dK(a, b)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(rmin > 0, rmax / rmin, np.inf)
            sc = self.scale(pts, rs).min(axis=0)
            with np.errstate(invalid="ignore", over="ignore"):
                stiff = (rmin / self.g * sc >= STIFF) & (dk >= SLOW_DECAY)
            smooth = ratio <= RATIO
            near = width > GRADE * gap(a, b, *self.sing)
            slow = stiff & smooth & (width <= 2.0 * sc) & ~near
            bumpy = (~smooth & (dk > 1e-3)) | (near & (dk > self.rough))
            in_src = (b > -self.src) & (a < self.src)
            with np.errstate(invalid="ignore"):
                need = np.ceil(np.minimum(dk / self.kappa, 1e6))
            need = np.where(in_src, np.maximum(need, np.ceil(width / h_src)), need)
            pieces = np.where(slow, 1, need)
            # smooth the rate first, then shrink slow panels to their scale
            pieces = np.where(bumpy | (stiff & smooth & ~slow), 2, pieces)
            pieces = np.where(width < 1e-13 * max(1.0, abs(hi)), 1, pieces)
            final = pieces == 1
            done_a.append(a[final])
            done_b.append(b[final])
            done_slow.append(slow[final])
            if np.all(final):
                break
            a, b = _split_panels(a[~final], b[~final], pieces[~final])
        a, b, slow = (np.concatenate(v) for v in (done_a, done_b, done_slow))
        order = np.argsort(a)
        return np.append(a[order], b[order][-1]), slow[order]


# ---------------------------------------------------------------- panel quantities


def _resolved(prob: _Problem, a, b, gl):
    """Panel terms (E, J, H0, H1, I0, I1) of resolved panels by Gauss-Legendre."""
    gl_u, gl_w = gl
    width = (b - a)[:, None]
    s = a[:, None] + width * gl_u  # (P, m)
    w = width * gl_w
    ks = prob.dK(a[:, None], s)  # decay from a to s_j
    kb = prob.dK(a, b)
    fs = prob.f(s)
    e_s = np.exp(-ks)
    J = np.sum(w * np.exp(-(kb[:, None] - ks)) * fs, axis=1)
    H0 = np.sum(w * e_s, axis=1)
    H1 = np.sum(w * s * e_s, axis=1)
    # J at the nodes: inner rule on [a, s_j]
    inner_w = (s - a[:, None])[:, :, None] * gl_w  # (P, m, m)
    inner_s = a[:, None, None] + (s - a[:, None])[:, :, None] * gl_u
    inner_k = prob.dK(a[:, None, None], inner_s)
    Js = np.sum(inner_w * np.exp(-(ks[:, :, None] - inner_k)) * prob.f(inner_s), axis=2)
    I0 = np.sum(w * Js, axis=1)
    I1 = np.sum(w * s * Js, axis=1)
    return np.exp(-kb), J, H0, H1, I0, I1


def _slow(prob: _Problem, a, b):
    """Panel terms and Chebyshev values of Q_s on slow-manifold panels."""
    width = (b - a)[:, None]
    s = a[:, None] + width * _CH_U  # (P, n), s[:, 0] = a, s[:, -1] = b
    r = prob.model.rate(inside(a[:, None], b[:, None], s))
    inv_k = prob.g / r
    deriv = _CH_D[None, :, :] / width[:, :, None]  # d/ds on each panel

    def T(x: np.ndarray):  # T x = (1/k) dx/ds, batched over panels
        """(1/k) dx/ds on every panel: the operator of the slow series (batched over
        panels)."""
        return inv_k * np.einsum("pij,pj->pi", deriv, x)

    g0 = prob.model.post_hop(s) / r  # f/k = P0/r
    Qs = g0.copy()
    term = g0
    sign = -1.0
    for _ in range(MAX_SERIES):
        term = T(term)
        Qs += sign * term
        sign = -sign
        if np.all(np.abs(term) <= 1e-16 * (np.abs(Qs) + 1e-300)):
            break

    def boundary_series(start: np.ndarray):
        """The sum of T^n `start` over n >= 0, to round-off (at most MAX_SERIES
        terms)."""
        total = start.copy()
        term = start
        for _ in range(MAX_SERIES):
            term = T(term)
            total += term
            if np.all(np.abs(term) <= 1e-16 * (np.abs(total) + 1e-300)):
                break
        return total

    C = boundary_series(inv_k.copy())  # sum_n c_n, c_0 = 1/k
    Dm = boundary_series(s * inv_k)  # sum_n d_n, d_0 = s/k
    kb = prob.dK(a, b)
    E = np.exp(-kb)
    H0 = C[:, 0] - C[:, -1] * E
    H1 = Dm[:, 0] - Dm[:, -1] * E
    w = width * _CH_W
    IQ0 = np.sum(w * Qs, axis=1)
    IQ1 = np.sum(w * s * Qs, axis=1)
    J = Qs[:, -1] - Qs[:, 0] * E
    I0 = IQ0 - Qs[:, 0] * H0
    I1 = IQ1 - Qs[:, 0] * H1
    return E, J, H0, H1, I0, I1, Qs


def _march(E, J, H0, H1, I0, I1):
    """Run the panel recurrence; return Q at each panel start, M0 and M1.

    A plain loop over Python floats: a few hundred panels take ~0.1 ms, where
    compiling it took ~0.7 s of a cold start."""
    q_start = [0.0] * (len(E) + 1)
    q = m0 = m1 = 0.0
    for p, (e, j, h0, h1, i0, i1) in enumerate(
        zip(E.tolist(), J.tolist(), H0.tolist(), H1.tolist(), I0.tolist(), I1.tolist())
    ):
        q_start[p] = q
        m0 += q * h0 + i0
        m1 += q * h1 + i1
        q = e * q + j
    q_start[-1] = q
    return np.array(q_start), m0, m1


# --------------------------------------------------------------------------- solver


class _Solution:
    """The marched solution of one rate, able to evaluate Q anywhere."""

    def __init__(self, model: EPPLY, shear_rate: float, rtol: float = 1e-14):
        order = _gl_order(rtol)
        self.gl = _GL[order]
        prob = _Problem(model, shear_rate, KAPPA[order], ROUGH * GL_ORDERS[order])
        edges, slow = prob.panels()
        a, b = edges[:-1], edges[1:]
        E = np.empty(len(a))
        J, H0, H1, I0, I1 = (np.empty(len(a)) for _ in range(5))
        Qs = np.zeros((len(a), N_CHEB))
        res = ~slow
        if np.any(res):
            E[res], J[res], H0[res], H1[res], I0[res], I1[res] = _resolved(
                prob, a[res], b[res], self.gl
            )
        if np.any(slow):
            out = _slow(prob, a[slow], b[slow])
            E[slow], J[slow], H0[slow], H1[slow], I0[slow], I1[slow] = out[:6]
            Qs[slow] = out[6]
        q_start, m0, m1 = _march(E, J, H0, H1, I0, I1)
        self.prob, self.edges, self.slow, self.Qs = prob, edges, slow, Qs
        self.q_start = q_start
        self.m0, self.m1 = m0, m1

    @property
    def yield_rate(self) -> float:
        """The yield rate Y = 1/M0."""
        return 1.0 / self.m0

    @property
    def stress(self) -> float:
        """The stress G M1/M0."""
        return self.prob.model.modulus * self.m1 / self.m0

    def q(self, x: ArrayLike):
        """Return Q at the sorted points `x`."""
        x = np.asarray(x, float)
        prob, edges = self.prob, self.edges
        out = np.zeros_like(x)
        idx = np.searchsorted(edges, x, side="right") - 1
        inside = (idx >= 0) & (idx < len(edges) - 1)
        beyond = idx >= len(edges) - 1
        if np.any(beyond):
            last = edges[-1]
            out[beyond] = self.q_start[-1] * np.exp(-prob.dK(last, x[beyond]))
        ii = np.nonzero(inside)[0]
        if ii.size == 0:
            return out
        p = idx[ii]
        xa = edges[p]
        qa = self.q_start[p]
        slow = self.slow[p]
        # resolved panels: Gauss-Legendre on [a, x]
        rs = ii[~slow]
        if rs.size:
            pa, xr = xa[~slow], x[rs]
            gl_u, gl_w = self.gl
            width = (xr - pa)[:, None]
            s = pa[:, None] + width * gl_u
            kx = prob.dK(pa, xr)
            ks = prob.dK(pa[:, None], s)
            part = np.sum(width * gl_w * np.exp(-(kx[:, None] - ks)) * prob.f(s), 1)
            out[rs] = qa[~slow] * np.exp(-kx) + part
        ss = ii[slow]
        if ss.size:
            pp = p[slow]
            pa, pb = edges[pp], edges[pp + 1]
            u = (x[ss] - pa) / (pb - pa)
            qs = self.Qs[pp]
            val = barycentric(u, qs)
            trans = (qa[slow] - qs[:, 0]) * np.exp(-prob.dK(pa, x[ss]))
            out[ss] = val + trans
        return out


def barycentric(u, values, nodes=_CH_U, bary=_CH_BARY):
    """Evaluate the Chebyshev interpolant of each row of `values` at u (one per
    row), from its values at the Lobatto `nodes` with barycentric weights `bary`
    (:func:`lobatto`; by default the panels' own, ``N_CHEB`` points)."""
    diff = u[:, None] - nodes[None, :]
    exact = np.isclose(diff, 0.0, atol=1e-15)
    with np.errstate(divide="ignore", invalid="ignore"):
        wts = bary / diff
        res = np.sum(wts * values, axis=1) / np.sum(wts, axis=1)
    hit = exact.any(axis=1)
    if np.any(hit):
        res[hit] = values[hit][exact[hit]]
    return res


def panel_steady_state(
    model: EPPLY, g: float, grid: CartesianGrid | None = None, *, rtol: float = 1e-14
) -> SteadyState:
    """The exact steady state without noise (alpha = 0, l0 > 0) by the panels; the
    arguments and result are those of :func:`epply_pde.steady_state`, with the
    rate `g` already checked (:func:`epply_pde.steady.check_rate`)."""
    model.check_rates()  # a plugin well's rate, before the march uses it
    sign = 1.0 if g > 0 else -1.0
    if not model.well.symmetric and g < 0:
        msg = "negative rates need a symmetric well (mirror symmetry is used)"
        raise NotImplementedError(msg)
    sol = _Solution(model, abs(g), rtol)
    Y, sigma = sol.yield_rate, sign * sol.stress
    check_stress(model, g, sigma)
    if grid is None:
        return SteadyState(g, sigma, Y)
    x = grid.cell_coords[:, 0]
    dl = grid.discretization[0]
    q = sol.q(sign * x) if sign > 0 else sol.q(sign * x[::-1])[::-1]
    # the exact P is positive; interpolation on slow-manifold panels can leave
    # round-off negatives (~1e-28) in the far tails
    p = np.maximum(Y * q, 0.0)
    mass = p.sum() * dl
    if not mass > 0:
        msg = f"the grid {grid} does not cover the steady state at shear rate {g:g}"
        raise ValueError(msg)
    field = ScalarField(grid, p / mass, label="P")
    return SteadyState(g, sigma, Y, field, mass_defect=abs(1.0 - mass))


# the range of |gdot| (model units) the steady state computes correctly, and tests
# (tests/test_ranges.py against the low- and high-rate limits). Below REL_MIN r(0)
# the stress is an odd part ~gdot/r(0) of a symmetric state, and round-off in it
# grows as r(0)/gdot (1e-8 r(0): ~1e-8 relative, measured)
RATE_RANGE = (1e-15, 1e12)
REL_MIN = 1e-8
_RATE_FIX = (
    "for gdot -> 0 use rest_state(), rheology.zero_shear_viscosity (eps > 0) or "
    "analytic.yield_stress (eps = 0); for gdot -> infinity the high-rate law"
)


def rate_range(model: EPPLY) -> tuple[float, float]:
    """The range of |gdot| where the steady state of `model` is computed correctly:
    :data:`RATE_RANGE`, and at least :data:`REL_MIN` times r(0)."""
    r0 = float(model.rate(np.zeros(1))[0])
    return max(RATE_RANGE[0], REL_MIN * r0), RATE_RANGE[1]


def check_rate(
    shear_rate: float,
    model: EPPLY | None = None,
    span: tuple[float, float] | None = None,
) -> float:
    """Return the rate as a float, or raise a ValueError that names the value, the
    range of |gdot| computed correctly (:data:`RATE_RANGE`, and with a `model` at
    least :data:`REL_MIN` times the rate r(0) at the centre of the well; `span`:
    that range, already computed by :func:`rate_range`) and the fix."""
    g = float(shear_rate)
    if not math.isfinite(g):
        msg = f"shear_rate={shear_rate!r} is not finite; give a finite rate"
        raise ValueError(msg)
    if g == 0:
        msg = "shear_rate=0 has no sheared steady state; use rest_state() for gdot=0"
        raise ValueError(msg)
    if span is None:
        span = RATE_RANGE if model is None else rate_range(model)
    lo, hi = span
    why = ""
    if lo > RATE_RANGE[0]:
        r0 = lo / REL_MIN
        why = f" ({REL_MIN:g} times the rate r(0) = {r0:g} inside the well)"
    # the ends are accepted within round-off (exp(log(lo)) may land just below lo)
    if not lo * (1 - 1e-12) <= abs(g) <= hi * (1 + 1e-12):
        msg = (
            f"shear_rate={g:g} is out of range; |shear_rate| must be in "
            f"[{lo:g}, {hi:g}]{why} (model units), where the steady state is "
            f"computed correctly; {_RATE_FIX}"
        )
        raise ValueError(msg)
    return g


def check_stress(model: EPPLY, g: float, stress: float) -> None:
    """Refuse a stress that is not finite or not of the rate's sign (never
    returned silently; inside :func:`rate_range` it does not happen)."""
    if not np.sign(stress) == np.sign(g):
        msg = (
            f"the steady stress at shear_rate={g:g} came out {float(stress)!r}, not "
            f"finite with the rate's sign: a bug; please report it with {model!r}"
        )
        raise RuntimeError(msg)

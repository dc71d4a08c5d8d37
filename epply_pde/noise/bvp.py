r"""The steady state with mechanical noise for any well: a collocation BVP solver.

At a fixed diffusivity :math:`D = \alpha Y` and rate :math:`\dot\gamma > 0` the
steady distribution is :math:`P = YQ`, with :math:`Q` the decaying solution of

.. math::
    D Q'' - \dot\gamma Q' - r(\ell) Q = -P_0(\ell),

where for rebirth exactly at 0 (``l0 = 0``) :math:`P_0 = \delta` becomes the jump
condition :math:`D[Q']_0 = -1`. The line is cut into panels; on each, Q is a
Chebyshev-Lobatto interpolant that satisfies the equation at the interior points,
and Q and :math:`Q'` are continuous across panel edges. Each panel is condensed to
its Dirichlet-to-Neumann map (the homogeneous solutions with unit value at one end,
and the particular one), which leaves a tridiagonal system for Q at the panel
edges: the discrete analogue of the exact solution of the top hat in
:mod:`~epply_pde.noise.exact`. Beyond the last edges Q is continued by the decaying
exponential of the end rate, which is exact where r is constant.

The panels follow the scales of the solution: the decay length of the slow mode
:math:`1/|\lambda_-|`, the variation of r, the width :math:`\ell_0`, and near every
point that excites the fast mode (the delta, the kinks and jumps of the well) a
geometric grading down to :math:`\min(1/\lambda_+, 1/|\lambda_-|)`, where
:math:`D\lambda_\pm^2 - \dot\gamma\lambda_\pm - r = 0`. A panel whose trailing
Chebyshev coefficients say it is under-resolved is split, and the solve repeated.
Where the fast mode is a layer at the panel's downstream end thinner than the
Chebyshev points can see (strong shear, weak noise), the panel's Q is the
collocated outer solution, fixed by its upstream value alone, plus the exact layer
:math:`c\,e^{\lambda_+(\ell - b)}`, so that the layer's stiffness is exact. For
symmetric wells at low rates the panels are mirror-symmetric, so that the
discretisation errors of the nearly even Q cancel in its first moment.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded

from ..characteristics import barycentric, lobatto

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

SOURCE_TAIL = math.sqrt(2.0 * math.log(1e19))  # P0 < 1e-19 P0(0) beyond this * l0
TAIL_DECAY = 42.0  # e-folds of decay beyond the outermost structure
RATIO = 2.0  # largest rate ratio across a panel
MAX_PANELS = 20000
# Chebyshev points per panel and the e-folds of the slow mode a panel may span, by
# the relative accuracy asked for
ORDERS = ((1e-12, 20, 3.0), (1e-9, 16, 3.0), (1e-6, 12, 2.5), (1.0, 10, 2.0))


def order_for(rtol: float) -> tuple[int, float]:
    """Return (points per panel, e-folds per panel) for the relative accuracy rtol."""
    for tol, n, kappa in ORDERS:
        if rtol <= tol:
            return n, kappa
    return ORDERS[-1][1], ORDERS[-1][2]


def _chebyshev(n: int):
    """Lobatto points on [0, 1], d/du, Clenshaw-Curtis weights, barycentric weights
    (those of the noise-free panels, :func:`epply_pde.characteristics.lobatto`)
    and the map from values to Chebyshev coefficients."""
    u, d, w, bary = lobatto(n)
    j = np.arange(n)
    theta = np.pi * j / (n - 1)
    # values at t_j -> coefficients of T_k (t increasing: T_k(t_j) = (-1)^k cos(k th))
    vander = np.cos(np.outer(theta, j)) * (-1.0) ** j[None, :]
    return u, d, w, bary, np.linalg.inv(vander)


_CHEB: dict[int, tuple] = {}


def chebyshev(n: int):
    """The Lobatto points, derivative, weights and coefficient map of order `n`
    (:func:`_chebyshev`, computed once per n)."""
    if n not in _CHEB:
        _CHEB[n] = _chebyshev(n)
    return _CHEB[n]


def exponents(g: float, D: float, r: ArrayLike):
    """The local exponents (lambda_+ >= 0 >= lambda_-) of D Q'' - g Q' - r Q = 0."""
    r = np.asarray(r, float)
    s = np.sqrt(g * g + 4.0 * D * r)
    lam_p = (g + s) / (2.0 * D)
    with np.errstate(invalid="ignore", divide="ignore"):
        lam_m = np.where(r > 0, -2.0 * r / (g + s), 0.0)
    return lam_p, lam_m


class Rates:
    """The yield rate seen by a solve at a positive rate: the model's, mirrored
    (r(-l)) for a negative shear rate so that every solver works with gdot > 0."""

    def __init__(self, model, sign: float = 1.0):
        self.model, self.sign = model, float(sign)
        ly = model.l_y
        well = model.well
        pts = sorted({*well.breakpoints, *well.jumps})
        self.kinks = sorted(self.sign * ly * p for p in pts)
        self.jumps = sorted(self.sign * ly * p for p in well.jumps)
        ls = well.length_scale
        self.length_scale = None if ls is None else ly * ls
        self.l_y = ly
        self.symmetric = bool(well.symmetric)

    def __call__(self, l):
        l = np.asarray(l, float)
        return self.model.rate(self.sign * l) if self.sign < 0 else self.model.rate(l)

    def integral(self, a: ArrayLike, b: ArrayLike):
        """The integral of r from a to b."""
        if self.sign < 0:
            return self.model.rate_integral(-np.asarray(b), -np.asarray(a))
        return self.model.rate_integral(a, b)


# ------------------------------------------------------------------------- the mesh


_GL24_U, _GL24_W = np.polynomial.legendre.leggauss(24)
_GL24 = (0.5 * (_GL24_U + 1.0), 0.5 * _GL24_W)


def _march(rate, g, D, start, direction, width0):
    """The distance from `start` along `direction` over which the decaying mode
    loses TAIL_DECAY e-folds (the integral of |lambda| by 24-point Gauss-Legendre
    on doubling intervals)."""
    u, w = _GL24
    total, pos, width = 0.0, start, width0
    for _ in range(400):
        x = pos + direction * width * u
        lp, lm = exponents(g, D, rate(x))
        lam = lp if direction < 0 else -lm
        inc = width * float(lam @ w)
        if inc > 2.0 * (TAIL_DECAY - total) and width > 1e-12 * (1.0 + abs(pos)):
            width *= 0.5  # the last step would overshoot: shorten it
            continue
        total += inc
        pos += direction * width
        if total >= TAIL_DECAY:
            return pos
        width *= 2.0
    msg = (
        f"the well's rate does not rise enough beyond l={start:g} to hold a steady "
        "state (Q does not decay); a steady state needs r > 0 far from the well"
    )
    raise ValueError(msg)


def _grade(p, lo, hi, h0, h_max, ratio=2.0):
    """Edges approaching the point p geometrically, from spacing h0 up to h_max."""
    k = max(0, int(math.ceil(math.log(max(h_max / h0, 1.0)) / math.log(ratio))))
    steps = h0 * ratio ** np.arange(k + 1)
    out = np.concatenate([p - steps, p + steps])
    return out[(out > lo) & (out < hi)]


def mesh(rate: Rates, g: float, D: float, l0: float, kappa: float) -> np.ndarray:
    """Panel edges for the solve at rate g > 0 and diffusivity D."""
    ly = rate.l_y
    src = SOURCE_TAIL * l0
    # from the source outward until the decaying mode has lost TAIL_DECAY e-folds
    # (kinks beyond that are irrelevant)
    left0, right0 = -src, src
    lo = _march(rate, g, D, left0, -1.0, 0.25 * ly)
    hi = _march(rate, g, D, right0, 1.0, 0.25 * ly)
    base = [lo, hi, 0.0, *[k for k in rate.kinks if lo < k < hi]]
    if l0 > 0:
        base += list(np.linspace(-src, src, int(math.ceil(2 * src / (0.5 * l0))) + 1))
    edges = np.unique(np.asarray(base, float))
    # widths allowed by the slow mode, the rate's variation and the source
    h_src = 0.5 * l0 if l0 > 0 else math.inf
    h_len = 2.0 * rate.length_scale if rate.length_scale else math.inf
    for _ in range(60):
        a, b = edges[:-1], edges[1:]
        # sample strictly inside: a jump of r on an edge belongs to neither side
        pts = a[:, None] + (b - a)[:, None] * np.linspace(1e-9, 1.0 - 1e-9, 5)
        rs = rate(pts)
        _, lm = exponents(g, D, rs)
        decay = (b - a) * np.max(-lm, axis=1)
        rmin, rmax = rs.min(axis=1), rs.max(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            bumpy = (rmax > RATIO * rmin) & ((b - a) * rmax / g > 1e-3)
            bumpy |= (rmax > RATIO * rmin) & ((b - a) ** 2 * rmax / D > 1e-3)
        width = b - a
        in_src = (b > -src) & (a < src)
        # the slow mode's decay limits the panels where Q is that mode, away from
        # the source; over the source Q follows P0/r (the fast modes that the
        # kinks excite are graded below)
        pieces = np.minimum(np.ceil(decay / kappa), 64)
        pieces = np.where(in_src, np.ceil(width / h_src), pieces)
        # where r varies, bisect down to the well's own scale (and the ratio RATIO)
        varies = (rmax - rmin > 1e-6 * rmax) & (width > h_len)
        pieces = np.where(bumpy | varies, np.maximum(pieces, 2), pieces)
        tiny = width < 1e-13 * np.maximum(ly, np.maximum(np.abs(a), np.abs(b)))
        pieces = np.where(tiny, 1, pieces)
        pieces = np.maximum(pieces, 1).astype(int)
        if np.all(pieces == 1):
            break
        if edges.size + pieces.sum() > MAX_PANELS:
            msg = f"the steady state needs more than {MAX_PANELS} panels"
            raise RuntimeError(msg)
        starts = np.repeat(a, pieces)
        step = np.repeat(width / pieces, pieces)
        offs = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
        edges = np.unique(np.append(starts + offs * step, hi))
    # geometric grading toward every point that excites the fast mode
    points = [0.0] if l0 == 0 else []
    points += [k for k in rate.kinks if lo < k < hi]
    if points:
        ex = np.asarray(points, float)
        d = 1e-9 * max(ly, 1e-300)
        both = np.concatenate([rate(ex - d), rate(ex + d)])
        lp, lm = exponents(g, D, both)
        with np.errstate(divide="ignore"):
            scale = np.minimum(1.0 / lp, np.where(lm < 0, -1.0 / lm, np.inf))
        h0 = 0.5 * np.minimum(scale[: ex.size], scale[ex.size :])
        h0 = np.maximum(h0, 1e-14 * np.maximum(ly, np.abs(ex)))
        gaps = np.diff(edges)
        idx = np.clip(np.searchsorted(edges, ex), 1, edges.size - 1)
        h_max = np.minimum(gaps[idx - 1], gaps[np.minimum(idx, gaps.size - 1)])
        extra = [_grade(p, lo, hi, h, hm) for p, h, hm in zip(ex, h0, h_max)]
        edges = np.unique(np.concatenate([edges, *extra]))
    keep = [0.0, *[k for k in rate.kinks if lo < k < hi]]
    if rate.symmetric and max(-lo, hi) < 4.0 * min(-lo, hi):
        # a mirror-symmetric mesh makes the discretisation errors of a nearly
        # symmetric Q nearly symmetric too, so that they cancel in m1 with Q
        half = _clean(np.abs(edges), [abs(k) for k in keep])
        return np.unique(np.concatenate([-half, half]))
    return _clean(edges, keep)


def _clean(edges, keep):
    """Sorted edges without near-duplicates (closer than 1e-13 of their size), the
    points in `keep` (0, kinks) exactly."""
    edges = np.unique(np.asarray(edges, float))
    tol = 1e-13 * np.maximum(1.0, np.abs(edges))
    keep = np.unique(np.asarray(keep, float))
    near = np.min(np.abs(edges[:, None] - keep[None, :]), axis=1) <= tol
    edges = np.unique(np.concatenate([edges[~near], keep]))
    gap = np.diff(edges) > 1e-13 * np.maximum(1.0, np.abs(edges[1:]))
    is_kept = np.isin(edges[1:], keep)
    return edges[np.concatenate([[True], gap | is_kept])]


# ------------------------------------------------------------------------- the solve


class Panels:
    """The panels of a solve and everything on them that does not depend on
    (g, D): the Chebyshev points, the rate there, the source, the weights."""

    def __init__(self, rate: Rates, edges, n: int, l0: float):
        self.rate, self.edges, self.n, self.l0 = rate, edges, n, l0
        u, d1, w, self.bary, self.coef = chebyshev(n)
        self.u = u
        a, b = edges[:-1], edges[1:]
        self.h = b - a
        self.x = a[:, None] + self.h[:, None] * u
        # the rate at the end points from inside the panel (a jump of r sits on an
        # edge, and the moments must see the panel's own side of it)
        xin = self.x.copy()
        xin[:, 0], xin[:, -1] = np.nextafter(a, b), np.nextafter(b, a)
        self.r = rate(xin)
        self.src = model_post_hop(self.x[:, 1:-1], l0) if l0 > 0 else None
        self.d1, self.d2 = d1, d1 @ d1
        self.d1i, self.d2i = d1[1:-1, 1:-1], self.d2[1:-1, 1:-1]
        self.d1a, self.d1b = d1[0, 1:-1], d1[-1, 1:-1]
        self.wt = self.h[:, None] * w
        self.r_ends = rate(np.array([a[0], b[-1]]))
        self.j0 = None
        if l0 == 0:
            j0 = int(np.searchsorted(edges, 0.0))
            if j0 >= edges.size or edges[j0] != 0.0:
                msg = "delta rebirth needs a panel edge at l = 0"
                raise RuntimeError(msg)
            self.j0 = j0


class Solution:
    """The collocated Q at one (g, D) on fixed panels, with its moments.

    Attributes:
        m0, m1, mr: the integrals of Q, l Q and r Q (mr = 1 up to the discretisation)
    """

    def __init__(self, panels: Panels, g: float, D: float):
        pn = panels
        self.panels, self.g, self.D = pn, g, D
        self.edges, self.n, self.x = pn.edges, pn.n, pn.x
        n, u, h, r = pn.n, pn.u, pn.h, pn.r
        P = h.size
        hc = h[:, None, None]
        # interior collocation rows of D Q'' - g Q' - r Q
        A = (D / hc**2) * pn.d2i - (g / hc) * pn.d1i
        idx = np.arange(n - 2)
        A[:, idx, idx] -= r[:, 1:-1]
        # the two homogeneous solutions are the linear ones (1 - u, u) plus
        # corrections that vanish at both ends: writing them so keeps round-off
        # relative to the corrections, which are small on short panels
        ui, ri = u[1:-1], r[:, 1:-1]
        rhs = np.empty((P, n - 2, 3))
        rhs[:, :, 0] = ri * (1.0 - ui) - (g / h)[:, None]
        rhs[:, :, 1] = ri * ui + (g / h)[:, None]
        rhs[:, :, 2] = 0.0 if pn.src is None else -pn.src
        corr = np.linalg.solve(A, rhs)
        phi = np.zeros((P, n, 3))
        phi[:, :, 0] = 1.0 - u
        phi[:, :, 1] = u
        phi[:, 1:-1, :] += corr
        # Q'(a) and Q'(b) per basis function: the exact slopes of the linear parts
        # plus the derivative of the corrections
        da = (pn.d1a @ corr) / h[:, None]
        db = (pn.d1b @ corr) / h[:, None]
        slope = 1.0 / h
        da[:, 0] -= slope
        da[:, 1] += slope
        db[:, 0] -= slope
        db[:, 1] += slope
        mom = np.stack([pn.wt, pn.wt * pn.x, pn.wt * r], axis=1)  # (P, 3, n)
        mom = mom @ phi  # (P, 3 moments, 3 basis functions)
        # panels where the fast mode is a layer at b thinner than the points can
        # see: Q = Q_s + c exp(lambda_+ (l - b)), Q_s collocated with its upstream
        # value only, c = Q(b) - Q_s(b); the layer's stiffness is then exact
        lam_b = exponents(g, D, r[:, -1])[0]
        layer = lam_b * h * (1.0 - u[-2]) >= 36.0
        self.layer = layer
        self.c = np.zeros(P)
        self.lam_b = lam_b
        if np.any(layer):
            da[layer], db[layer], mom[layer], phi[layer] = self._layers(
                pn, g, D, np.nonzero(layer)[0], lam_b[layer]
            )
        # the tridiagonal system for the edge values (jumps of Q')
        lam_l, _ = exponents(g, D, pn.r_ends[0])
        _, lam_r = exponents(g, D, pn.r_ends[1])
        self.lam_l, self.lam_r = float(lam_l), float(lam_r)
        N = P + 1
        ab = np.zeros((3, N))
        f = np.zeros(N)
        ab[1, :-1] += da[:, 0]
        ab[0, 1:] = da[:, 1]
        f[:-1] -= da[:, 2]
        ab[1, 1:] -= db[:, 1]
        ab[2, :-1] = -db[:, 0]
        f[1:] += db[:, 2]
        ab[1, 0] -= self.lam_l
        ab[1, -1] += self.lam_r
        if pn.j0 is not None:
            f[pn.j0] -= 1.0 / D
        v = solve_banded((1, 1), ab, f)
        self.v = v
        coef = np.stack([v[:-1], v[1:], np.ones(P)], axis=1)
        self.values = (phi @ coef[:, :, None])[:, :, 0]  # Q_s on layer panels
        self.c = np.where(layer, v[1:] - self.values[:, -1], 0.0)
        m = (mom @ coef[:, :, None])[:, :, 0].sum(axis=0)
        left, right = v[0] / self.lam_l, -v[-1] / self.lam_r
        x0, xN = pn.edges[0], pn.edges[-1]
        self.m0 = float(m[0] + left + right)
        t1 = v[0] * (x0 / self.lam_l - 1.0 / self.lam_l**2)
        t1 += right * xN + v[-1] / self.lam_r**2
        self.m1 = float(m[1] + t1)
        self.mr = float(m[2] + pn.r_ends[0] * left + pn.r_ends[1] * right)

    @staticmethod
    def _layers(pn: Panels, g, D, k, lam):
        """Edge derivatives, moments and Q_s basis of the layer panels k."""
        n, h, x, r = pn.n, pn.h[k], pn.x[k], pn.r[k]
        hc = h[:, None, None]
        op = (D / hc**2) * pn.d2 - (g / hc) * pn.d1
        idx = np.arange(n)
        op[:, idx, idx] -= r
        # Q_s: its value at a, and the equation at every other point (b included)
        rhs = np.zeros((k.size, n - 1, 2))
        rhs[:, :, 0] = -op[:, 1:, 0]
        if pn.l0 > 0:
            rhs[:, :, 1] = -model_post_hop(x[:, 1:], pn.l0)
        sol = np.linalg.solve(op[:, 1:, 1:], rhs)
        phi = np.zeros((k.size, n, 3))
        phi[:, 0, 0] = 1.0
        phi[:, 1:, 0] = sol[:, :, 0]
        phi[:, 1:, 2] = sol[:, :, 1]
        dq = np.einsum("j,pjk->pk", pn.d1[0], phi) / h[:, None]
        dqb = np.einsum("j,pjk->pk", pn.d1[-1], phi) / h[:, None]
        da = dq  # the layer is e^{-lambda h} ~ 0 at a
        qb = phi[:, -1, :]  # Q_s(b) per basis function (vb does not enter Q_s)
        db = dqb - lam[:, None] * qb
        db[:, 1] = lam
        wt = pn.wt[k]
        mom = np.stack([wt, wt * x, wt * r], axis=1) @ phi
        # the layer c e^{lambda (l - b)}, c = vb - Q_s(b): its moments
        b = pn.edges[1:][k]
        lay = np.stack([1.0 / lam, b / lam - 1.0 / lam**2, r[:, -1] / lam], axis=1)
        mom -= lay[:, :, None] * qb[:, None, :]
        mom[:, :, 1] += lay
        return da, db, mom, phi

    def errors(self):
        """Per-panel estimates of the errors in m0 and in m1 (the trailing Chebyshev
        coefficients times the width, and times the largest |l| on the panel), with
        the round-off floor of each panel's coefficients, and the scale of m1 (the
        integral of |l| Q, which m1 may cancel to far below)."""
        c = self.values @ self.panels.coef.T
        tail = np.abs(c[:, -1]) + np.abs(c[:, -2])
        floor = 1e-14 * self.n * np.max(np.abs(self.values), axis=1)
        tail = np.where(tail > floor, tail, 0.0)
        h = self.panels.h
        far = np.maximum(np.abs(self.edges[:-1]), np.abs(self.edges[1:]))
        scale1 = float(np.sum(self.panels.wt * np.abs(self.x * self.values)))
        return tail * h, tail * h * far, scale1

    def q(self, x: ArrayLike) -> np.ndarray:
        """Q at the points x (any order)."""
        x = np.asarray(x, float)
        out = np.zeros_like(x)
        e = self.edges
        left, right = x < e[0], x > e[-1]
        out[left] = self.v[0] * np.exp(self.lam_l * (x[left] - e[0]))
        out[right] = self.v[-1] * np.exp(self.lam_r * (x[right] - e[-1]))
        mid = ~(left | right)
        if np.any(mid):
            xm = x[mid]
            k = np.clip(np.searchsorted(e, xm, side="right") - 1, 0, e.size - 2)
            uu = (xm - e[k]) / (e[k + 1] - e[k])
            pn = self.panels
            val = barycentric(uu, self.values[k], pn.u, pn.bary)
            lay = self.layer[k]
            if np.any(lay):
                kk, dx = k[lay], xm[lay] - e[k[lay] + 1]
                val[lay] += self.c[kk] * np.exp(self.lam_b[kk] * dx)
            out[mid] = val
        return out


def model_post_hop(x: float | np.ndarray, l0: float):
    """The normalised Gaussian post-hop density P0 of width `l0` at `x`."""
    return np.exp(-0.5 * (x / l0) ** 2) / (l0 * math.sqrt(2.0 * math.pi))


def solve(
    rate: Rates,
    g: float,
    D: float,
    l0: float,
    rtol: float,
    panels: Panels | None = None,
) -> Solution:
    """Solve at (g, D) on `panels` (built if None), splitting unresolved panels
    until the estimated errors of m0 and m1 are below rtol; return the Solution
    (its ``panels`` are the refined ones)."""
    n, kappa = order_for(rtol)
    if panels is None:
        panels = Panels(rate, mesh(rate, g, D, l0, kappa), n, l0)
    for _ in range(12):
        sol = Solution(panels, g, D)
        e0, e1, scale1 = sol.errors()
        share = 0.05 * rtol / math.sqrt(e0.size)
        edges = panels.edges
        bad = (e0 > share * sol.m0) | (e1 > share * scale1)
        far = np.maximum(np.abs(edges[:-1]), np.abs(edges[1:]))
        bad &= np.diff(edges) > 1e-12 * np.maximum(rate.l_y, far)
        if not np.any(bad):
            return sol
        a, b = edges[:-1][bad], edges[1:][bad]
        panels = Panels(rate, np.unique(np.concatenate([edges, 0.5 * (a + b)])), n, l0)
    return sol

"""A compiled one-pass march for the steady flow curve, sized from the tolerance.

The steady state at a rate :math:`\\dot\\gamma > 0` is :math:`P = YQ` with
:math:`Q' = -kQ + P_0` (:math:`k = r/\\dot\\gamma`, :math:`Q` scaled by
:math:`\\dot\\gamma`; see :mod:`epply_pde.characteristics`). The march walks panels
:math:`[a, b]` on :math:`\\ell` from the left end of the source. On a panel, with the
decay :math:`K(a, s) = \\int_a^s k` from the well's compiled antiderivative,

.. math::
    Q(s) = e^{-K(a,s)}\\Big[Q(a) + \\int_a^s e^{K(a,t)} P_0(t)\\,dt\\Big],

and the bracket is bounded by :math:`e^{\\kappa}` because a panel decays at most
:math:`\\kappa` e-folds: the form is log-safe. The integrand is interpolated on the
panel's m Gauss-Legendre nodes, so Q at the nodes costs one matrix product and
:math:`M_0 = \\int Q`, :math:`M_1 = \\int\\ell Q` accumulate by the same rule; the
stress is :math:`G M_1/M_0`. Panels are sized as the march goes: at most
:math:`\\kappa` e-folds, a rate ratio of at most ``ratio`` across a panel (unless
it barely decays), at most ``h_src`` inside the source, split at the well's kinks
and jumps, and grown by at most 2 from one panel to the next. Every knob is set
from ``rtol`` by :func:`settings` (measured, ``benchmarks/flow_curve_speed.py``).

Very stiff rates (a background fluidity at a tiny rate, many e-folds inside the
well) would need too many panels; the march gives up and says so, and the
panels of :mod:`epply_pde.characteristics` (slow-manifold panels) serve them.
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np

from .characteristics import MAX_SERIES, lobatto
from .wells.builtin import kernel_integral, kernel_rate

SQRT2PI = math.sqrt(2.0 * math.pi)
MAX_PANELS = 20000  # beyond this the panels method is cheaper (slow manifold)


@dataclasses.dataclass(frozen=True)
class Settings:
    """The knobs of the march for one tolerance (see the module)."""

    nodes: int  # Gauss-Legendre nodes per panel
    kappa: float  # most e-folds of decay across a panel
    ratio: float  # largest rate ratio across a panel that decays more than `flat`
    flat: float  # a panel decaying less than this may have any rate ratio
    h_src: float  # longest panel inside the source, in units of l0
    src: float  # the source's half-width, in units of l0
    tail: float  # e-folds of decay beyond the source that the march covers
    cheb: int  # Chebyshev-Lobatto nodes of a slow-manifold panel
    slow: float  # least decay (e-folds) across a slow-manifold panel
    slow_ratio: float = 1.5  # largest rate ratio across a slow-manifold panel


# (the worst relative stress error measured, settings), tightest first: over power
# law (nu 1.3, 2, 5; eps 0, 1e-3, 0.01), top hat (eps 0, 0.02) and smoothed (width
# 0.05, 0.3) wells, 1e-6 <= gdot <= 1e4, against the panels at rtol 1e-14
_TABLE = (
    (3e-11, Settings(10, 2.0, 1.3, 1e-13, 0.25, 7.6, 40.0, 16, 150.0, 1.5)),
    (1.6e-9, Settings(12, 4.0, 2.5, 1e-13, 0.35, 7.6, 40.0, 16, 100.0, 1.5)),
    (4.6e-8, Settings(10, 6.0, 6.0, 1e-7, 0.7, 5.6, 24.0, 12, 40.0, 2.5)),
    (5.6e-7, Settings(8, 5.0, 6.0, 1e-6, 1.0, 5.6, 20.0, 10, 40.0, 2.5)),
    (7.6e-5, Settings(7, 4.0, 8.0, 1e-5, 1.2, 5.0, 18.0, 8, 30.0, 3.0)),
)
# the margin between a row's measured error and the rtol it serves
MARGIN = 10.0
# below this rtol the panels (exact to round-off) are the default
MARCH_RTOL_MIN = MARGIN * _TABLE[0][0]


def settings(rtol: float) -> Settings:
    """The cheapest settings whose measured error, times :data:`MARGIN`, is within
    `rtol` (the tightest if none is)."""
    best = _TABLE[0][1]
    for err, s in _TABLE:
        if err * MARGIN <= rtol:
            best = s
    return best


def _rules(m: int):
    """m-point Gauss-Legendre nodes and weights on [0, 1], and the matrix S with
    S[j, i] = integral from 0 to u_j of the i-th Lagrange basis polynomial."""
    x, w = np.polynomial.legendre.leggauss(m)
    u, w = 0.5 * (x + 1.0), 0.5 * w
    S = np.empty((m, m))
    for i in range(m):
        others = np.delete(u, i)
        basis = np.poly1d(np.poly(others) / np.prod(u[i] - others))
        anti = basis.integ()
        S[:, i] = anti(u) - anti(0.0)
    return u, w, S


_RULES = {}
_CHEB = {}


def chebyshev(n: int):
    """Chebyshev-Lobatto nodes on [0, 1], d/du and Clenshaw-Curtis weights."""
    if n not in _CHEB:
        cu, cd, cw, _ = lobatto(n)
        _CHEB[n] = tuple(np.ascontiguousarray(v) for v in (cu, cd, cw))
    return _CHEB[n]


def rules(m: int):
    if m not in _RULES:
        _RULES[m] = _rules(m)
    return _RULES[m]


@nb.njit(cache=True)
def _series(T, sign, start, out, tmp, nxt):  # pragma: no cover - compiled
    """out = sum_n sign^n T^n start, the Neumann series of a slow-manifold panel,
    summed until a term is below round-off (at most MAX_SERIES terms)."""
    n = start.shape[0]
    for i in range(n):
        out[i] = start[i]
        tmp[i] = start[i]
    for _ in range(MAX_SERIES):
        big = 0.0
        ref = 0.0
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += T[i, j] * tmp[j]
            nxt[i] = sign * acc
        for i in range(n):
            tmp[i] = nxt[i]
            out[i] += nxt[i]
            big = max(big, abs(nxt[i]))
            ref = max(ref, abs(out[i]))
        if big <= 1e-16 * ref:
            break


@nb.njit(cache=True)
def _one_rate(kind, p, ly, l0, g, breaks, u, w, S, cu, cd, cw, kappa, ratio, flat,
              h_src, src, tail, slow, slow_ratio):  # fmt: skip  # pragma: no cover
    """March one rate g > 0; return (M0, M1, panels), panels = -1 if too stiff."""
    m = u.shape[0]
    nc = cu.shape[0]
    norm = 1.0 / (l0 * SQRT2PI)
    inv_g = 1.0 / g
    phi = np.empty(m)
    kj = np.empty(m)
    T = np.empty((nc, nc))
    cs, ik, g0 = np.empty(nc), np.empty(nc), np.empty(nc)
    qs, cc, dm = np.empty(nc), np.empty(nc), np.empty(nc)
    tmp, nxt = np.empty(nc), np.empty(nc)
    a = -src
    q = 0.0
    m0 = 0.0
    m1 = 0.0
    h = h_src
    decayed = 0.0  # e-folds since the end of the source and the last break
    ib = 0  # the next break
    while breaks[ib] <= a:
        ib += 1
    last = breaks[breaks.shape[0] - 2]  # the last finite break
    n = 0
    while True:
        # a slow-manifold panel first: as long as P0/r is smooth on it (P0 on
        # its scale l0^2/|l|, r by its ratio), if it decays at least `slow`
        # P0 is cut at +-src on both sides alike: an uneven cut would put an
        # odd error in M1 that swamps the stress at low rates
        src_on = norm if a < src else 0.0
        ra = kernel_rate(kind, p, ly, a + 1e-9 * max(1.0, abs(a)))
        done = False
        if ra * inv_g * l0 >= slow:
            bs = a + 0.5 * l0 * min(1.0, l0 / max(abs(a), 1e-300))
            bs = min(bs, breaks[ib])
            for _ in range(60):
                rm = kernel_rate(kind, p, ly, 0.5 * (a + bs))
                rb = kernel_rate(kind, p, ly, bs - 0.01 * (bs - a))
                lo = min(ra, min(rm, rb))
                hi = max(ra, max(rm, rb))
                if hi <= slow_ratio * lo:
                    break
                bs = a + 0.5 * (bs - a)
            dk = kernel_integral(kind, p, ly, a, bs) * inv_g
            if dk >= slow and hi <= slow_ratio * lo:
                hs = bs - a
                for i in range(nc):
                    cs[i] = a + hs * cu[i]
                    # the ends' rates from inside (a jump may sit at an end)
                    ui = min(max(cu[i], 1e-13), 1.0 - 1e-13)
                    r = kernel_rate(kind, p, ly, a + hs * ui)
                    ik[i] = g / r
                    z = cs[i] / l0
                    g0[i] = math.exp(-0.5 * z * z) * src_on * ik[i]
                for i in range(nc):
                    for j in range(nc):
                        T[i, j] = ik[i] * cd[i, j] / hs
                _series(T, -1.0, g0, qs, tmp, nxt)  # Q_s = sum (-T)^n P0/k
                _series(T, 1.0, ik, cc, tmp, nxt)  # C = sum T^n (1/k)
                for i in range(nc):
                    g0[i] = cs[i] * ik[i]
                _series(T, 1.0, g0, dm, tmp, nxt)  # sum T^n (l/k)
                E = math.exp(-dk)
                H0 = cc[0] - cc[nc - 1] * E
                H1 = dm[0] - dm[nc - 1] * E
                iq0 = 0.0
                iq1 = 0.0
                for i in range(nc):
                    iq0 += hs * cw[i] * qs[i]
                    iq1 += hs * cw[i] * cs[i] * qs[i]
                m0 += q * H0 + iq0 - qs[0] * H0
                m1 += q * H1 + iq1 - qs[0] * H1
                q = E * q + qs[nc - 1] - qs[0] * E
                b = bs
                h = hs
                done = True
        if not done:
            b = a + 2.0 * h
            if a < src:
                b = min(b, a + h_src)
            if b > breaks[ib]:
                b = breaks[ib]
            # shrink until the panel decays at most kappa and its rate is smooth
            while True:
                dk = kernel_integral(kind, p, ly, a, b) * inv_g
                if dk > kappa:
                    b = a + max(0.5, 0.9 * kappa / dk) * (b - a)
                    continue
                if dk > flat:
                    # just inside the ends: a jump at an end is not inside the panel
                    ra = kernel_rate(kind, p, ly, a + 0.01 * (b - a))
                    rm = kernel_rate(kind, p, ly, 0.5 * (a + b))
                    rb = kernel_rate(kind, p, ly, b - 0.01 * (b - a))
                    lo = min(ra, min(rm, rb))
                    hi = max(ra, max(rm, rb))
                    if hi > ratio * lo:
                        b = a + 0.5 * (b - a)
                        continue
                break
            h = b - a
            total = 0.0
            for j in range(m):
                s = a + h * u[j]
                kj[j] = kernel_integral(kind, p, ly, a, s) * inv_g
                z = s / l0
                phi[j] = math.exp(kj[j] - 0.5 * z * z) * src_on
                total += w[j] * phi[j]
            for j in range(m):
                acc = 0.0
                for i in range(m):
                    acc += S[j, i] * phi[i]
                qj = math.exp(-kj[j]) * (q + h * acc)
                s = a + h * u[j]
                m0 += h * w[j] * qj
                m1 += h * w[j] * s * qj
            q = math.exp(-dk) * (q + h * total)
        a = b
        n += 1
        if n > MAX_PANELS:
            return m0, m1, -1
        if a >= breaks[ib]:
            ib += 1
        if a >= src and a >= last:
            decayed += dk
            if decayed >= tail:
                break
    return m0, m1, n


@nb.njit(cache=True)
def _many(kind, p, ly, l0, rates, breaks, u, w, S, cu, cd, cw, kappa, ratio, flat,
          h_src, src, tail, slow, slow_ratio, m0, m1,
          panels):  # fmt: skip  # pragma: no cover - compiled
    for i in range(rates.shape[0]):
        m0[i], m1[i], panels[i] = _one_rate(
            kind,
            p,
            ly,
            l0,
            rates[i],
            breaks,
            u,
            w,
            S,
            cu,
            cd,
            cw,
            kappa,
            ratio,
            flat,
            h_src,
            src,
            tail,
            slow,
            slow_ratio,
        )


def march_moments(model, rates, rtol: float, st: Settings | None = None):
    """Return (M0, M1, panels) of the march at the positive `rates` (panels = -1
    where the rate is too stiff for it). The model has a compiled well, alpha = 0
    and l0 > 0."""
    st = settings(rtol) if st is None else st
    u, w, S = rules(st.nodes)
    ly, l0 = model.l_y, model.l0
    src = st.src * l0
    well = model.well
    # r(|l|) has a kink at 0 unless r'(0) = 0 (the smoothed well's is ~e^{-2/w})
    pts = {0.0, src, math.inf, *(ly * x for x in (*well.breakpoints, *well.jumps))}
    breaks = np.array(sorted(x for x in pts if x > -src))
    rates = np.ascontiguousarray(rates, float)
    m0, m1 = np.empty(rates.size), np.empty(rates.size)
    panels = np.empty(rates.size, np.int64)
    cu, cd, cw = chebyshev(st.cheb)
    _many(well.kernel_id, np.ascontiguousarray(well.params, float), ly, l0, rates,
          breaks, u, w, S, cu, cd, cw, st.kappa, st.ratio, st.flat, st.h_src * l0,
          src, st.tail, st.slow, st.slow_ratio, m0, m1, panels)  # fmt: skip
    return m0, m1, panels

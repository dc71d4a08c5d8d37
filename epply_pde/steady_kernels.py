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
and jumps, at most ``grade`` times their distance to a point where the rate is
not analytic (the kink of a fractional power law, the poles of the smoothed
well's edge: :func:`~epply_pde.characteristics.singularities`) unless they decay
less than ``rough``, and grown by at most 2 from one panel to the next. A stiff
stretch takes slow-manifold panels when P0/r is smooth on them: a rate ratio of
at most ``slow_ratio`` at the ends as the Chebyshev nodes see them (and at the
nodes: a panel ending at the kink of a fractional nu once passed a test that
looked 1% inside its ends, took r -> eps at its last node, and its series
diverged: a stress of -1, issue 19), at most ``slow_grade`` times the distance to
a singularity, and a Neumann series that converges. Every knob is set from
``rtol`` (:data:`_TABLE`, measured over the fits' box).

The march also returns :math:`S_1 = \\int|\\ell|Q`: where the stress is a small
difference of large parts (eps > 0 at low rates) its error grows with the spread
:math:`S_1/|M_1|`, and :func:`march_stress` marches such a rate again with a
tighter row, or leaves it, like a rate too stiff to march (the march gives up and
says so) or any result that is not a finite positive state, to the panels of
:mod:`epply_pde.characteristics`.
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np

from .characteristics import MAX_SERIES, lobatto, singularities
from .wells.builtin import kernel_integral, kernel_rate

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from .model import EPPLY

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
    grade: float = 1.0  # widest panel, in units of its distance to a singularity
    slow_grade: float = 1.0  # the same for a slow-manifold panel
    rough: float = 0.0  # a panel decaying less needs no grading (at least `flat`)


# (E, settings), tightest first: E bounds the relative stress error over
# sqrt(S1/|M1|), the spread (see march_stress), measured over the whole box the
# fits accept (power law 0.1 <= nu <= 6, top hat and smoothed 1e-3 <= tau <= 1e3,
# 1e-3 <= width <= 1, eps 0 and 1e-7..3, 0.03 <= l0 <= 3, 1e-6 <= gdot <= 1e4;
# 9600 random points against the panels at rtol 1e-14): the worst were 9.6e-12,
# 1.5e-10, 3.6e-10, 1.6e-8, 3.3e-7 and 1.3e-6 (benchmarks/flow_curve_speed.py
# --box). A source cut at 5.6 l0 had cost 6e-8 (P0 beyond: 2e-8 of the mass).
_TABLE = (
    (
        3e-11,
        Settings(10, 2.0, 1.3, 1e-13, 0.25, 7.6, 40.0, 16, 150.0, 1.5, 1, 0.5, 1e-8),
    ),
    (
        4e-10,
        Settings(12, 4.0, 2.5, 1e-13, 0.35, 7.6, 40.0, 16, 100.0, 1.5, 1, 0.5, 1e-6),
    ),
    (6e-10, Settings(12, 6.0, 6.0, 1e-9, 0.6, 6.5, 30.0, 14, 40.0, 2.5, 1, 0.5, 1e-5)),
    (3e-8, Settings(10, 6.0, 6.0, 1e-7, 0.7, 5.9, 24.0, 12, 40.0, 2.5, 1, 0.5, 1e-3)),
    (6e-7, Settings(8, 5.0, 6.0, 1e-6, 1.0, 5.6, 20.0, 10, 40.0, 2.5, 1, 0.5, 1e-2)),
    (3e-6, Settings(7, 4.0, 8.0, 1e-5, 1.2, 5.0, 18.0, 8, 30.0, 3.0, 0.7, 0.3, 1e-2)),
)
# the margin between a row's measured error and the rtol it serves
MARGIN = 10.0
# below this rtol the panels (exact to round-off) are the default
MARCH_RTOL_MIN = MARGIN * _TABLE[0][0]


def _row(rtol: float, spread: float = 1.0) -> int | None:
    """The index of the cheapest row of :data:`_TABLE` whose error bound, times
    :data:`MARGIN` and sqrt(`spread`), is within `rtol`; None if none is."""
    best = None
    for i, (err, _) in enumerate(_TABLE):
        if err * MARGIN * math.sqrt(spread) <= rtol:
            best = i
    return best


def settings(rtol: float) -> Settings:
    """The cheapest settings whose measured error, times :data:`MARGIN`, is within
    `rtol` (the tightest if none is)."""
    row = _row(rtol)
    return _TABLE[0 if row is None else row][1]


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


_RULES: dict[int, tuple] = {}
_CHEB: dict[int, tuple] = {}


def chebyshev(n: int):
    """Chebyshev-Lobatto nodes on [0, 1], d/du and Clenshaw-Curtis weights."""
    if n not in _CHEB:
        cu, cd, cw, _ = lobatto(n)
        _CHEB[n] = tuple(np.ascontiguousarray(v) for v in (cu, cd, cw))
    return _CHEB[n]


def rules(m: int):
    """The m-point Gauss-Legendre nodes, weights and integration matrix on [0, 1]
    (:func:`_rules`, computed once per m)."""
    if m not in _RULES:
        _RULES[m] = _rules(m)
    return _RULES[m]


@nb.njit(cache=True)
def _series(T, sign, start, out, tmp, nxt):  # pragma: no cover - compiled
    """out = sum_n sign^n T^n start, the Neumann series of a slow-manifold panel,
    summed until a term is below round-off (at most MAX_SERIES terms); return the
    last term's size relative to the sum (above ~1e-12: not converged)."""
    n = start.shape[0]
    for i in range(n):
        out[i] = start[i]
        tmp[i] = start[i]
    big = 0.0
    ref = 1.0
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
    return big / ref if ref > 0.0 else 0.0


@nb.njit(cache=True)
def _gap(a, b, sx, sy, outer):  # pragma: no cover - compiled
    """The distance from [a, b] to the nearest point +-sx +- i sy where the rate is
    not analytic (sx = inf: none; `outer`: only for panels outside [-sx, sx])."""
    if outer and -sx <= a and b <= sx:
        return math.inf
    d = math.inf
    for c in (-sx, sx):
        dx = 0.0 if a <= c <= b else min(abs(a - c), abs(b - c))
        d = min(d, math.sqrt(dx * dx + sy * sy))
    return d


@nb.njit(cache=True)
def _one_rate(kind, p, ly, l0, g, breaks, u, w, S, cu, cd, cw, kappa, ratio, flat,
              h_src, src, tail, slow, slow_ratio, sx, sy, so, grade, slow_grade,
              rough):  # fmt: skip  # pragma: no cover - compiled
    """March one rate g > 0; return (M0, M1, M1 of |l|, panels), panels = -1 if
    too stiff."""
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
    edge = 1e-13  # the slow nodes' ends, just inside (a jump may sit at an end)
    inset = 0.0
    a = -src
    q = 0.0
    m0 = 0.0
    m1n = 0.0  # M1 over l < 0 and over l > 0 (0 is a break)
    m1p = 0.0
    h = h_src
    decayed = 0.0  # e-folds since the end of the source and the last break
    ib = 0  # the next break
    while breaks[ib] <= a:
        ib += 1
    last = breaks[breaks.shape[0] - 2]  # the last finite break
    n = 0
    while True:
        # a slow-manifold panel first, if one fits: P0/r smooth on it (P0 on its
        # scale l0^2/|l|; r by its ratio at the ends, which bound it between
        # breaks, and by the distance to the rate's singularities) and a decay
        # of at least `slow`. P0 is cut at +-src on both sides alike: an uneven
        # cut would put an odd error in M1 that swamps the stress at low rates
        src_on = norm if a < src else 0.0
        ra = kernel_rate(kind, p, ly, a + 1e-9 * max(1.0, abs(a)))
        done = False
        dm1 = 0.0
        if ra * inv_g * l0 >= slow:
            bs = a + 0.5 * l0 * min(1.0, l0 / max(abs(a), 1e-300))
            bs = min(bs, breaks[ib])
            fits = False
            for _ in range(60):
                hs = bs - a
                rm = kernel_rate(kind, p, ly, a + 0.5 * hs)
                # just inside the end, by more than round-off: a jump may sit there
                inset = max(edge * hs, 1e-15 * max(1.0, abs(bs)))
                rb = kernel_rate(kind, p, ly, bs - inset)
                lo = min(ra, min(rm, rb))
                hi = max(ra, max(rm, rb))
                if hi <= slow_ratio * lo and hs <= slow_grade * _gap(a, bs, sx, sy, so):
                    fits = True
                    break
                bs = a + 0.5 * hs
            dk = kernel_integral(kind, p, ly, a, bs) * inv_g
            if fits and dk >= slow:
                hs = bs - a
                lo = math.inf
                hi = 0.0
                for i in range(nc):
                    cs[i] = a + hs * cu[i]
                    x = min(max(cs[i], a + inset), bs - inset)
                    r = kernel_rate(kind, p, ly, x)
                    lo = min(lo, r)
                    hi = max(hi, r)
                    ik[i] = g / max(r, 1e-300)
                    z = cs[i] / l0
                    g0[i] = math.exp(-0.5 * z * z) * src_on * ik[i]
                # what the ends did not see
                fits = lo > 0.0 and hi <= 1.001 * slow_ratio * lo
            if fits and dk >= slow:
                for i in range(nc):
                    for j in range(nc):
                        T[i, j] = ik[i] * cd[i, j] / hs
                bad = _series(T, -1.0, g0, qs, tmp, nxt)  # Q_s = sum (-T)^n P0/k
                bad = max(bad, _series(T, 1.0, ik, cc, tmp, nxt))  # sum T^n (1/k)
                for i in range(nc):
                    g0[i] = cs[i] * ik[i]
                bad = max(bad, _series(T, 1.0, g0, dm, tmp, nxt))  # sum T^n (l/k)
                if bad <= 1e-12:  # else the series did not converge: not slow
                    E = math.exp(-dk)
                    H0 = cc[0] - cc[nc - 1] * E
                    H1 = dm[0] - dm[nc - 1] * E
                    iq0 = 0.0
                    iq1 = 0.0
                    for i in range(nc):
                        iq0 += hs * cw[i] * qs[i]
                        iq1 += hs * cw[i] * cs[i] * qs[i]
                    m0 += q * H0 + iq0 - qs[0] * H0
                    dm1 = q * H1 + iq1 - qs[0] * H1
                    q = E * q + qs[nc - 1] - qs[0] * E
                    b = bs
                    h = hs
                    done = True
        if not done:
            b = a + 2.0 * h
            if a < src:
                b = min(b, a + h_src)
            b = min(b, breaks[ib])
            # shrink until the panel decays at most kappa and, unless it decays
            # less than `flat`, its rate is smooth on it: a ratio of at most
            # `ratio` (sampled just inside the ends: a jump at an end is not
            # inside) and a width of at most `grade` times its distance to the
            # rate's singularities
            tiny = 1e-15 * max(1.0, abs(a))  # a panel this short is accepted
            while True:
                dk = kernel_integral(kind, p, ly, a, b) * inv_g
                if b - a <= tiny:
                    break
                if dk > kappa:
                    b = a + max(0.5, 0.9 * kappa / dk) * (b - a)
                    continue
                if dk > flat:
                    ra = kernel_rate(kind, p, ly, a + 0.01 * (b - a))
                    rm = kernel_rate(kind, p, ly, 0.5 * (a + b))
                    rb = kernel_rate(kind, p, ly, b - 0.01 * (b - a))
                    lo = min(ra, min(rm, rb))
                    hi = max(ra, max(rm, rb))
                    near = dk > rough and b - a > grade * _gap(a, b, sx, sy, so)
                    if hi > ratio * lo or near:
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
                dm1 += h * w[j] * s * qj
            q = math.exp(-dk) * (q + h * total)
        if a < 0.0:
            m1n += dm1
        else:
            m1p += dm1
        a = b
        n += 1
        if n > MAX_PANELS:
            return m0, m1n + m1p, m1p - m1n, -1
        if a >= breaks[ib]:
            ib += 1
        if a >= src and a >= last:
            decayed += dk
            if decayed >= tail:
                break
    return m0, m1n + m1p, m1p - m1n, n


@nb.njit(cache=True)
def _many(kind, p, ly, l0, rates, breaks, u, w, S, cu, cd, cw, kappa, ratio, flat,
          h_src, src, tail, slow, slow_ratio, sx, sy, so, grade, slow_grade,
          rough, m0, m1, spread, panels):  # fmt: skip  # pragma: no cover - compiled
    for i in range(rates.shape[0]):
        m0[i], m1[i], spread[i], panels[i] = _one_rate(
            kind, p, ly, l0, rates[i], breaks, u, w, S, cu, cd, cw, kappa, ratio,
            flat, h_src, src, tail, slow, slow_ratio, sx, sy, so, grade, slow_grade,
            rough,
        )  # fmt: skip


def march_terms(model: EPPLY, rates: np.ndarray, st: Settings):
    """Return (M0, M1, S1, panels) of the march with the settings `st` at the
    positive `rates`: S1 is the integral of |l| Q (the size of the parts M1 is
    the difference of), panels = -1 where the rate is too stiff for the march.
    The model has a compiled well, alpha = 0 and l0 > 0."""
    u, w, S = rules(st.nodes)
    ly, l0 = model.l_y, model.l0
    src = st.src * l0
    well = model.well
    # r(|l|) has a kink at 0 unless r'(0) = 0 (the smoothed well's is ~e^{-2/w})
    pts = {0.0, src, math.inf, *(ly * x for x in (*well.breakpoints, *well.jumps))}
    breaks = np.array(sorted(x for x in pts if x > -src))
    rates = np.ascontiguousarray(rates, float)
    m0, m1, s1 = (np.empty(rates.size) for _ in range(3))
    panels = np.empty(rates.size, np.int64)
    cu, cd, cw = chebyshev(st.cheb)
    sx, sy, outer = singularities(well, ly)
    _many(well.kernel_id, np.ascontiguousarray(well.params, float), ly, l0, rates,
          breaks, u, w, S, cu, cd, cw, st.kappa, st.ratio, st.flat, st.h_src * l0,
          src, st.tail, st.slow, st.slow_ratio, sx, sy, outer, st.grade,
          st.slow_grade, max(st.rough, st.flat), m0, m1, s1, panels)  # fmt: skip
    return m0, m1, s1, panels


def march_moments(
    model: EPPLY, rates: np.ndarray, rtol: float, st: Settings | None = None
):
    """Return (M0, M1, panels) of the march at the positive `rates` for `rtol`
    (see :func:`march_terms`)."""
    m0, m1, _, panels = march_terms(model, rates, settings(rtol) if st is None else st)
    return m0, m1, panels


def march_stress(
    model: EPPLY, rates: np.ndarray, rtol: float
) -> tuple[np.ndarray, np.ndarray]:
    """The steady stress over G at the positive `rates` by the march, to `rtol`,
    and where the march served it (False: the panels must).

    A row's error bound holds for the stress relative to the spread
    sqrt(S1/|M1|) (:func:`march_terms`): a small stress that is the difference of
    large parts (eps > 0 at low rates) errs more. A rate whose spread the row
    cannot serve is marched again by the cheapest row that can; where none can,
    where the march gave up (too stiff), or where it returned anything but a
    finite positive M0 and M1, it is left to the panels."""
    rates = np.ascontiguousarray(rates, float)
    sig = np.full(rates.size, np.nan)
    todo = np.arange(rates.size)
    row = _row(rtol)
    while todo.size and row is not None:
        m0, m1, s1, n = march_terms(model, rates[todo], _TABLE[row][1])
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            valid = (n > 0) & (m0 > 0) & (m1 > 0) & np.isfinite(m0 + m1 + s1)
            spread = np.where(valid, s1 / m1, np.inf)
        good = valid & (_TABLE[row][0] * MARGIN * np.sqrt(spread) <= rtol)
        sig[todo[good]] = m1[good] / m0[good]
        rest = valid & ~good  # served by a tighter row, if one can
        todo = todo[rest]
        tighter = _row(rtol, float(spread[rest].min())) if todo.size else None
        row = tighter if tighter is not None and tighter < row else None
    return sig, np.isfinite(sig)

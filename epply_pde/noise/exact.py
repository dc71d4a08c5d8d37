r"""The exact steady state of the top hat with noise: piecewise exponentials.

Where the rate is constant, :math:`DQ'' - \dot\gamma Q' - rQ = 0` has the solutions
:math:`e^{\lambda_\pm\ell}`, :math:`D\lambda_\pm^2 - \dot\gamma\lambda_\pm - r = 0`,
:math:`\lambda_+ \ge 0 \ge \lambda_-`. On an interval [a, b] of length h we use the
two solutions with unit value at one end and zero at the other,

.. math::
    \psi_a = e^{\lambda_-(\ell - a)}\frac{\mathrm{expm1}(-\Delta(b - \ell))}
    {\mathrm{expm1}(-\Delta h)}, \qquad
    \psi_b = e^{\lambda_+(\ell - b)}\frac{\mathrm{expm1}(-\Delta(\ell - a))}
    {\mathrm{expm1}(-\Delta h)}, \qquad \Delta = \lambda_+ - \lambda_-,

which are bounded by 1 and stay independent when both exponents vanish (diffusion
without decay). For a unit source at s the nodes are :math:`\{-\ell_y, s,
\ell_y\}`; beyond them Q is the decaying exponential of the outer rate. The jumps of
:math:`Q'` at the nodes (0, and :math:`-1/D` at s) give a tridiagonal 3x3 system,
an M-matrix, solved without pivoting. With :math:`p = \lambda_+h`, :math:`q =
\lambda_-h`, the integrals of the basis over [a, b] are :math:`hI(p, q)` and
:math:`hI(-q, -p)`, and the first moments need :math:`K(p, q)`:

.. math::
    I = \frac{e^{-p}[\varphi_1(p) - \varphi_1(q)]}{1 - e^{-(p - q)}}, \qquad
    K = \int_0^1 (1 - t)\psi_b\,dt = \frac{e^{-p}[\varphi_2(p) - \varphi_2(q)]}
    {1 - e^{-(p - q)}},

:math:`\varphi_1(z) = (e^z - 1)/z`, :math:`\varphi_2(z) = (e^z - 1 - z)/z^2`; for
:math:`p - q \le 1/2` the divided differences are summed as series. Everything is
compiled (numba): a steady state costs a few tens of microseconds.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


@nb.njit(cache=True)
def _phi1(z):  # pragma: no cover - compiled
    if z == 0.0:
        return 1.0
    return math.expm1(z) / z


@nb.njit(cache=True)
def _phi2(z):  # pragma: no cover - compiled
    if abs(z) < 1.0:
        s, term = 0.0, 0.5
        for j in range(18):
            s += term
            term *= z / (j + 3)
        return s
    return (math.expm1(z) - z) / (z * z)


@nb.njit(cache=True)
def _e1(p):  # pragma: no cover - compiled
    """e^{-p} phi1(p), p >= 0."""
    if p == 0.0:
        return 1.0
    return -math.expm1(-p) / p


@nb.njit(cache=True)
def _e2(p):  # pragma: no cover - compiled
    """e^{-p} phi2(p), p >= 0."""
    if p < 1.0:
        return math.exp(-p) * _phi2(p)
    return (1.0 - math.exp(-p) * (1.0 + p)) / (p * p)


@nb.njit(cache=True)
def _x_expm1(x):  # pragma: no cover - compiled
    """x / (e^x - 1), x >= 0."""
    if x == 0.0:
        return 1.0
    if x > 50.0:
        return x * math.exp(-min(x, 745.0))
    return x / math.expm1(x)


@nb.njit(cache=True)
def _x_1mexp(x):  # pragma: no cover - compiled
    """x / (1 - e^{-x}), x >= 0."""
    if x == 0.0:
        return 1.0
    return x / -math.expm1(-x)


@nb.njit(cache=True)
def integrals(p: float, q: float):  # pragma: no cover - compiled
    """(I, K) of the basis function psi_b with exponents p >= 0 >= q (see above)."""
    m = p - q
    if m > 0.5:
        den = -math.expm1(-m)
        ep = math.exp(-p)
        return (_e1(p) - ep * _phi1(q)) / den, (_e2(p) - ep * _phi2(q)) / den
    # |p|, |q| <= 1/2: sum_j h_{j-1}(p, q) / (j + k)!, h the complete symmetric
    # polynomials (h_j = p h_{j-1} + q^j)
    h, qpow, dd1, dd2, f1, f2 = 1.0, 1.0, 0.0, 0.0, 2.0, 6.0
    for j in range(1, 22):
        dd1 += h / f1
        dd2 += h / f2
        qpow *= q
        h = p * h + qpow
        f1 *= j + 2
        f2 *= j + 3
    scale = math.exp(-p) / _phi1(-m)
    return dd1 * scale, dd2 * scale


@nb.njit(cache=True)
def exponents(g: float, D: float, r: float):  # pragma: no cover - compiled
    """The roots (lambda_+ >= 0 >= lambda_-) of D lambda^2 - g lambda - r = 0:
    exp(lambda l) solves D Q'' - g Q' - r Q = 0 on an interval of rate r (g the
    shear rate, D the diffusivity); lambda_- written without cancellation."""
    s = math.sqrt(g * g + 4.0 * D * r)
    lp = (g + s) / (2.0 * D)
    lm = -2.0 * r / (g + s) if r > 0 else 0.0
    return lp, lm


@nb.njit(cache=True)
def _region(g, D, r, h):  # pragma: no cover - compiled
    """lambda_+-, c, d, e^{-p}, e^{q}, I_a, K_a, I_b, K_b of an interval."""
    lp, lm = exponents(g, D, r)
    p, q = lp * h, lm * h
    m = p - q
    ib, kb = integrals(p, q)
    ia, ka = integrals(-q, -p)
    c = _x_expm1(m) / h
    d = _x_1mexp(m) / h
    return lp, lm, c, d, math.exp(-p), math.exp(q), ia, ka, ib, kb


@nb.njit(cache=True)
def nodes(
    ly: float, r_in: float, r_out: float, g: float, D: float, s: float
):  # pragma: no cover - compiled
    """The nodes (x1, x2, x3) and values (v1, v2, v3) of the Green's function of a
    unit source at s, and the rates of the two inner intervals."""
    if s < -ly:
        x1, x2, x3, src = s, -ly, ly, 0
    elif s > ly:
        x1, x2, x3, src = -ly, ly, s, 2
    else:
        x1, x2, x3, src = -ly, s, ly, 1
    hmin = 1e-14 * ly
    h1, h2 = max(x2 - x1, hmin), max(x3 - x2, hmin)
    ra = r_in if abs(0.5 * (x1 + x2)) < ly else r_out
    rb = r_in if abs(0.5 * (x2 + x3)) < ly else r_out
    lp1, lm1, c1, d1, ep1, eq1, _, _, _, _ = _region(g, D, ra, h1)
    lp2, lm2, c2, d2, ep2, eq2, _, _, _, _ = _region(g, D, rb, h2)
    lpo, lmo = exponents(g, D, r_out)
    a11 = lm1 - c1 - lpo
    a12 = ep1 * d1
    a21 = eq1 * d1
    a22 = (lm2 - c2) - (lp1 + c1)
    a23 = ep2 * d2
    a32 = eq2 * d2
    a33 = lmo - (lp2 + c2)
    b1 = -1.0 / D if src == 0 else 0.0
    b2 = -1.0 / D if src == 1 else 0.0
    b3 = -1.0 / D if src == 2 else 0.0
    m1 = a21 / a11
    dd2 = a22 - m1 * a12
    b2 -= m1 * b1
    m2 = a32 / dd2
    dd3 = a33 - m2 * a23
    v3 = (b3 - m2 * b2) / dd3
    v2 = (b2 - a23 * v3) / dd2
    v1 = (b1 - a12 * v2) / a11
    return x1, x2, x3, v1, v2, v3, ra, rb


@nb.njit(cache=True)
def lifetimes(
    ly: float,
    r_in: float,
    r_out: float,
    g: float,
    D: float,
    s: np.ndarray,
    out: np.ndarray,
):  # pragma: no cover - compiled
    """out[i] = (A, B, C)(s_i): the integrals of G(l, s_i), l G and r G over l."""
    lpo, lmo = exponents(g, D, r_out)
    for i in range(s.shape[0]):
        x1, x2, x3, v1, v2, v3, ra, rb = nodes(ly, r_in, r_out, g, D, s[i])
        tl, tr = v1 / lpo, -v3 / lmo
        m0 = tl + tr
        m1 = v1 * (x1 / lpo - 1.0 / lpo**2) + v3 * (-x3 / lmo + 1.0 / lmo**2)
        mr = r_out * (tl + tr)
        for k in range(2):
            a, b, va, vb, r = (x1, x2, v1, v2, ra) if k == 0 else (x2, x3, v2, v3, rb)
            h = max(b - a, 1e-14 * ly)
            _, _, _, _, _, _, ia, ka, ib, kb = _region(g, D, r, h)
            i0 = h * (va * ia + vb * ib)
            m0 += i0
            mr += r * i0
            m1 += va * h * (a * ia + h * ka) + vb * h * (b * ib - h * kb)
        out[i, 0] = m0
        out[i, 1] = m1
        out[i, 2] = mr


# composite Gauss-Legendre on [0, 1], graded geometrically toward both ends
_GL_U, _GL_W = np.polynomial.legendre.leggauss(12)
_EDGES = np.unique(
    np.concatenate([2.0 ** -np.arange(45), 1.0 - 2.0 ** -np.arange(1, 45), [0.0]])
)
_V = (_EDGES[:-1, None] + np.diff(_EDGES)[:, None] * 0.5 * (_GL_U + 1.0)).ravel()
_WV = (np.diff(_EDGES)[:, None] * 0.5 * _GL_W).ravel()


def delta_first_moment(ly: float, r_in: float, r_out: float, g: float, D: float):
    r"""The first moment :math:`\int \ell Q` for rebirth at 0, without cancellation.

    Near :math:`\dot\gamma = 0` the integral of :math:`\ell Q` is a small
    difference of the two halves of Q (the Newtonian branch: :math:`\sigma =
    \eta\dot\gamma`). By symmetry it is written in odd quantities only: with the
    node values :math:`v_1, v_2, v_3` at :math:`-\ell_y, 0, \ell_y`,
    :math:`v_3 - v_1 = d\,v_2(e^q - e^{-p})/(\lambda_+ + c - \lambda_-^{out})`
    (the two outer rows differ only through :math:`\lambda_+ + \lambda_- =
    \dot\gamma/D`, the same inside and out), the tails through :math:`1/|\lambda_-|
    - 1/\lambda_+ = \dot\gamma/r`, and the inner integrals through
    :math:`\psi(t; p, q) - \psi(t; -q, -p) = W(t)\,e^{q(1-t)}
    \mathrm{expm1}(-(p + q)(1 - t))`, :math:`p + q = \dot\gamma h/D`, integrated
    by graded Gauss-Legendre.
    """
    _, _, _, _, v2, v3, _, _ = nodes(ly, r_in, r_out, g, D, 0.0)
    h = ly
    lp, lm = exponents(g, D, r_in)
    p, q = lp * h, lm * h
    m = p - q
    sig = g * h / D
    c = _x_expm1(m) / h
    d = _x_1mexp(m) / h
    lpo, lmo = exponents(g, D, r_out)
    so = math.sqrt(g * g + 4.0 * D * r_out)
    gap = math.exp(-p) * math.expm1(sig) if sig < 1.0 else math.exp(q) - math.exp(-p)
    dv = d * v2 * gap / (lp + c - lmo)
    tails = v3 * (g / r_out) * (ly + so / r_out) + dv * (ly / lpo + 1.0 / lpo**2)
    v = _V
    w = np.expm1(-m * (1.0 - v)) / math.expm1(-m) if m > 0 else 1.0 - v
    core = w * np.exp(q * v) * np.expm1(-sig * v)
    dk = float(np.sum(_WV * v * core))  # K(p, q) - K(-q, -p)
    dj = float(np.sum(_WV * (1.0 - v) * core))  # J(p, q) - J(-q, -p), J = I - K
    ia, ka = integrals(-q, -p)
    return tails + h * h * (-v2 * dk + v3 * dj + dv * (ia - ka))


class TopHat:
    """The exact steady state of a piecewise-constant symmetric rate at a rate
    g > 0: r_in for |l| < l_y, r_out beyond (the top hat, the power law with
    nu = 0), for delta (l0 = 0) or Gaussian rebirth."""

    SOURCE_TAIL = math.sqrt(2.0 * math.log(1e19))  # P0 < 1e-19 P0(0) beyond

    def __init__(self, ly: float, r_in: float, r_out: float, g: float, l0, rtol):
        self.ly, self.r_in, self.r_out, self.g, self.l0 = ly, r_in, r_out, g, l0
        self.n_gauss = 16 if rtol < 1e-9 else 10
        self._out = np.empty((1, 3))
        self._zero = np.zeros(1)

    def _args(self, D):
        return self.ly, self.r_in, self.r_out, self.g, D

    def _quadrature(self, D):
        """Gauss-Legendre nodes over the rebirth density and weights times P0,
        graded toward +-l_y, where A(s) and B(s) bend on the scales 1/lambda."""
        l0, ly = self.l0, self.ly
        span = self.SOURCE_TAIL * l0
        edges = list(
            np.linspace(-span, span, 2 * int(math.ceil(span / (0.5 * l0))) + 1)
        )
        scales = []
        for r in (self.r_in, self.r_out):
            lp, lm = exponents(self.g, D, r)
            scales.append(1.0 / lp)
            if lm < 0:
                scales.append(-1.0 / lm)
        h0 = max(0.5 * min(scales), 1e-14 * ly)
        h_max = min(0.5 * l0, ly)
        levels = np.arange(int(math.log2(max(h_max / h0, 1.0))) + 1)
        for k in (-ly, ly):
            if -span < k < span:
                steps = h0 * 2.0**levels
                edges.extend([k, *(k - steps), *(k + steps)])
        edges = np.unique(np.clip(edges, -span, span))
        u, w = np.polynomial.legendre.leggauss(self.n_gauss)
        a, b = edges[:-1], edges[1:]
        s = (0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * u).ravel()
        wt = (0.5 * (b - a)[:, None] * w).ravel()
        return s, wt * np.exp(-0.5 * (s / l0) ** 2) / (l0 * math.sqrt(2.0 * math.pi))

    def moments(self, D: float):
        """(int Q, int l Q, int r Q) at the diffusivity D."""
        if self.l0 == 0:
            lifetimes(*self._args(D), self._zero, self._out)
            return self._out[0, 0], self._out[0, 1], self._out[0, 2]
        s, w = self._quadrature(D)
        out = np.empty((s.size, 3))
        lifetimes(*self._args(D), s, out)
        m = w @ out
        return float(m[0]), float(m[1]), float(m[2])

    def first_moment(self, D: float):
        """int l Q at D, for rebirth at 0 without the cancellation of the
        Newtonian branch (see :func:`delta_first_moment`)."""
        return delta_first_moment(*self._args(D))

    def q(self, D: float, xs: ArrayLike):
        """Q at the points xs, for delta rebirth."""
        x1, x2, x3, v1, v2, v3, ra, rb = nodes(*self._args(D), 0.0)
        xs = np.asarray(xs, float)
        out = np.empty_like(xs)
        lpo, lmo = exponents(self.g, D, self.r_out)
        left, right = xs <= x1, xs >= x3
        out[left] = v1 * np.exp(lpo * (xs[left] - x1))
        out[right] = v3 * np.exp(lmo * (xs[right] - x3))
        for lo, hi, va, vb, r in ((x1, x2, v1, v2, ra), (x2, x3, v2, v3, rb)):
            sel = (xs > lo) & (xs < hi)
            t = xs[sel]
            lp, lm = exponents(self.g, D, r)
            dm = lp - lm
            den = np.expm1(-dm * (hi - lo))
            psi_a = np.exp(lm * (t - lo)) * np.expm1(-dm * (hi - t)) / den
            psi_b = np.exp(lp * (t - hi)) * np.expm1(-dm * (t - lo)) / den
            out[sel] = va * psi_a + vb * psi_b
        out[xs == x2] = v2
        return out

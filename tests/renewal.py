"""The renewal-reward steady stress of any built-in well, by nested adaptive
quadrature (an independent reference: no code shared with the package).

An element born at s moves at the rate gdot > 0 and yields at the rate r(l). Its
mean lifetime and time-integrated strain are

    A(s) = (1/gdot) int_s^inf S(s, l) dl,   B(s) = (1/gdot) int_s^inf l S(s, l) dl,

with the survival S(s, l) = exp(-R(s, l)/gdot), R(s, l) = int_s^l r. Then
sigma = int P0 B / int P0 A and Y = 1 / int P0 A (l_y = G = 1). Both integrals are
scipy's QUADPACK (QAGS): the inner one on segments of at most SEGMENT e-folds, cut
at the kinks of r, until TAIL e-folds have decayed; the outer one over the source
with breakpoints at the kinks and across the boundary layers of A and B.

The rate integrals R(s, l) are written out here again, free of cancellation (the
e-fold count at gdot = 1e-6 reaches 1e10, so a difference of antiderivatives would
lose the exponent's digits).
"""

import math

from scipy.integrate import quad

SEGMENT = 8.0  # the most e-folds of decay inside one inner segment
RISE = 4.0  # the largest rate ratio across an inner segment
FLAT = 1e-12  # unless it decays less than this
TAIL = 46.0  # e-folds after which the survival (1e-20) is dropped
OPTS = {"epsabs": 0.0, "epsrel": 1e-12, "limit": 200}


def _gauss(s, l0):
    return math.exp(-0.5 * (s / l0) ** 2) / (l0 * math.sqrt(2 * math.pi))


def _power_rise(x0, t, m):
    """(x0 + t)**m - x0**m for x0, t >= 0, without cancellation."""
    if x0 == 0.0:
        return t**m
    return x0**m * math.expm1(m * math.log1p(t / x0))


class Well:
    """r(l) and R(a, a + t) = int r over [a, a + t] of a built-in well (l_y = 1)."""

    def __init__(self, name, nu=None, tau=None, width=None, eps=0.0):
        self.name, self.eps = name, float(eps)
        self.nu, self.tau, self.width = nu, tau, width
        self.kinks = (-1.0, 0.0, 1.0)
        if name == "smoothed":  # and across the edges, of width w: no quadrature
            # piece then hides a step of the rate between its nodes
            self.kinks = tuple(
                sorted(
                    {0.0}
                    | {
                        c * (1.0 + n * width)
                        for c in (-1.0, 1.0)
                        for n in (-30, -10, -3, -1, 0, 1, 3, 10, 30)
                        if 1.0 + n * width > 0.0
                    }
                )
            )

    def rate(self, l):
        x = abs(l)
        if self.name == "power_law":
            return self.eps + (max(x - 1.0, 0.0) ** self.nu if x > 1 else 0.0)
        if self.name == "top_hat":
            return self.eps + (1.0 / self.tau if x > 1 else 0.0)
        e = math.exp(-2.0 * abs(x - 1.0) / self.width)  # the logistic, safely
        step = 1.0 / (1.0 + e) if x >= 1.0 else e / (1.0 + e)
        return self.eps + step / self.tau

    def integral(self, a, t):
        """R(a, a + t) for t >= 0, from the length t itself (a + t is rounded to
        the ulp of a: on a segment of 1e-8 that alone would be a 1e-8 noise)."""
        if a < 0.0 < a + t:  # split at 0 into pieces of constant sign
            return self.integral(a, -a) + self.integral(0.0, t + a)
        if a < 0.0:  # mirror
            a = max(-(a + t), 0.0)
        return self.eps * t + self._outer(a, t)

    def _outer(self, a, t):
        """int_a^(a+t) (r - eps) for a >= 0."""
        over = t if a >= 1.0 else max(a + t - 1.0, 0.0)  # the length beyond 1
        if self.name == "top_hat":
            return over / self.tau
        if self.name == "power_law":
            m = self.nu + 1.0
            return _power_rise(max(a - 1.0, 0.0), over, m) / m
        return self._logistic(a, t)

    def _logistic(self, a, t):
        """int 1/(tau (1 + exp(-2 (x - 1)/w))) dx over [a, a + t], a >= 0: short
        pieces by Gauss-Legendre on the rate, long ones from softplus
        differences."""
        w, tau = self.width, self.tau
        if t < 0.02 * w:
            h = 0.5 * t
            nodes = (-0.9061798459386640, -0.5384693101056831, 0.0)
            weights = (0.2369268850561891, 0.4786286704993665, 0.5688888888888889)
            tot = weights[2] * (self.rate(a + h) - self.eps)
            for x, wt in zip(nodes[:2], weights[:2]):
                pair = self.rate(a + (1 + x) * h) + self.rate(a + (1 - x) * h)
                tot += wt * (pair - 2 * self.eps)
            return tot * h
        ya = 2.0 * (a - 1.0) / w
        yb = ya + 2.0 * t / w
        if ya >= 0.0:  # softplus(y) = y + log1p(exp(-y)): the linear part exactly
            diff = 2.0 * t / w + math.log1p(math.exp(-yb)) - math.log1p(math.exp(-ya))
        elif yb <= 0.0:
            diff = math.log1p(math.exp(yb)) - math.log1p(math.exp(ya))
        else:
            diff = yb + math.log1p(math.exp(-yb)) - math.log1p(math.exp(ya))
        return 0.5 * w * diff / tau


def _segment(well, a, gdot, room):
    """The length t (at most `room`) of the next inner segment from a and its
    decay: at most SEGMENT e-folds, and a rate within a factor RISE across it
    unless it decays less than FLAT (a steep rise is then never hidden between the
    quadrature's nodes)."""

    def rate(x):
        return max(well.rate(x), 1e-300)

    ra = rate(a + 1e-12 * max(1.0, abs(a)))
    t = min(SEGMENT * gdot / ra, 1e6, room)
    for _ in range(400):
        seg = well.integral(a, t) / gdot
        rb = rate(a + t * (1 - 1e-12))
        steep = max(ra, rb) > RISE * min(ra, rb) and seg > FLAT
        if seg <= SEGMENT and not steep:
            return t, seg
        t *= 0.5
    return t, well.integral(a, t) / gdot


def _lifetimes(well, s, gdot):
    """(A(s), B(s), B+(s)) by quadrature along the path from s; B+ integrates
    |l| in place of l."""
    kinks = sorted({0.0, *(k for k in well.kinks if k > s)} - {s})
    kinks = [k for k in kinks if k > s]
    a, decayed = s, 0.0
    tot0 = tot1 = tot_abs = 0.0
    while decayed < TAIL:
        t, seg = _segment(well, a, gdot, kinks[0] - a if kinks else math.inf)
        base = math.exp(-decayed)

        def surv(x, a=a):  # x: the distance from a
            return math.exp(-well.integral(a, x) / gdot)

        tot0 += base * quad(surv, 0.0, t, **OPTS)[0]
        part = (
            base * quad(lambda x, surv=surv, a=a: (a + x) * surv(x), 0.0, t, **OPTS)[0]
        )
        tot1 += part
        tot_abs += abs(part)  # the segments keep one sign of l: 0 is a kink
        decayed += seg
        a = kinks.pop(0) if kinks and a + t >= kinks[0] else a + t
    return tot0 / gdot, tot1 / gdot, tot_abs / gdot


def renewal_stress(well, l0, gdot):
    """The steady stress, yield rate and spread (sigma, Y, S) at gdot > 0 for
    `well` (a :class:`Well`), Gaussian rebirth of width l0, by nested quadrature.
    S = int |l| P / |int l P| (to ~1e-3) says how small a difference of large
    parts sigma is: round-off in sigma is ~1e-16 S relative, here as anywhere."""
    cut = 10.0 * l0  # P0 < 2e-22 P0(0) beyond
    cache = {}

    def ab(s):
        if s not in cache:
            cache[s] = _lifetimes(well, s, gdot)
        return cache[s]

    # the layers of A(s), B(s): within a few decay lengths below each kink, on the
    # scale of the rate just below it and of the layer just above it
    pts = {-cut, cut, *(k for k in well.kinks if -cut < k < cut)}
    for k in well.kinks:
        for side in (-1.0, 1.0):
            r = max(well.rate(k + side * 1e-9), 1e-300)
            for n in (0.3, 1, 3, 10, 30):
                p = k - n * gdot / r
                if -cut < p < cut:
                    pts.add(p)
    edges = sorted(pts)
    m0 = m1 = m1_abs = 0.0
    loose = {"epsabs": 0.0, "epsrel": 1e-4, "limit": 50}
    for a, b in zip(edges, edges[1:]):
        m0 += quad(lambda s: _gauss(s, l0) * ab(s)[0], a, b, **OPTS)[0]
        m1 += quad(lambda s: _gauss(s, l0) * ab(s)[1], a, b, **OPTS)[0]
        m1_abs += quad(lambda s: _gauss(s, l0) * ab(s)[2], a, b, **loose)[0]
    return m1 / m0, 1.0 / m0, m1_abs / abs(m1)

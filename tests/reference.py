"""Independent reference solutions used by the tests (no code shared with the package).

* :func:`ode_steady_stress` integrates the characteristic ODE of the steady state,
  ``gdot Q' = -r Q + P0`` together with the moments, by scipy's stiff Radau method.
* :func:`top_hat_stress` evaluates the renewal-reward formula sigma = <B>/<A> with the
  closed-form lifetime integrals A(s), B(s) of a top-hat well, by scipy.integrate.quad.
* :func:`hl_top_hat_stress`: Hebraud-Lequeux (top hat, rebirth at 0, noise
  D = alpha Y) from the backward equations in closed form, with mpmath.
* :func:`noisy_fd_stress`: any symmetric well with noise, by exponentially fitted
  finite volumes and Richardson extrapolation.
"""

import math

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.linalg import solve_banded
from scipy.optimize import brentq


def gaussian(l, l0):
    return math.exp(-0.5 * (l / l0) ** 2) / (l0 * math.sqrt(2 * math.pi))


def ode_steady_stress(rate, l0, gdot, *, l_end, rtol=1e-12):
    """Stress and Y of the steady state for a rate function `rate(l)` (gdot > 0)."""
    lo = -10 * l0

    def rhs(l, y):
        q = y[0]
        return [(-rate(l) * q + gaussian(l, l0)) / gdot, q, l * q]

    sol = solve_ivp(
        rhs,
        (lo, l_end),
        [0.0, 0.0, 0.0],
        method="Radau",
        rtol=rtol,
        atol=1e-300,
        first_step=1e-6 * l0,
    )
    _, m0, m1 = sol.y[:, -1]
    return m1 / m0, 1.0 / m0


def top_hat_stress(l0, gdot, tau=1.0, eps=0.0):
    """Renewal-reward stress of the top-hat well (l_y = 1, G = 1), any l0, eps >= 0.

    An element born at s moves at rate gdot and yields at rate eps + [|l|>1]/tau. Its
    expected lifetime A(s) and time-integrated strain B(s) are closed forms of
    exponentials; sigma = int P0 B / int P0 A.
    """
    ro, ri = eps + 1 / tau, eps  # outer and inner rates

    def seg(l_from, length, rate):
        """(survival, time integral, strain-time integral) over a straight segment."""
        T = length / gdot
        x = rate * T
        S = math.exp(-x)
        if x < 1e-3:  # the series, free of the cancellation in (I0 - T S)/rate
            I0 = T * (1 - x / 2 + x**2 / 6 - x**3 / 24 + x**4 / 120)
            J = T**2 * (1 / 2 - x / 3 + x**2 / 8 - x**3 / 30 + x**4 / 144)
        else:
            I0 = -math.expm1(-x) / rate
            J = (I0 - T * S) / rate  # int_0^T t e^{-rate t} dt
        # int_0^T (l_from + gdot t) e^{-rate t} dt
        return S, I0, l_from * I0 + gdot * J

    def AB(s):
        A = B = 0.0
        surv = 1.0
        l = s
        if l < -1:  # left outer region, up to -1
            S, I0, I1 = seg(l, -1 - l, ro)
            A += surv * I0
            B += surv * I1
            surv *= S
            l = -1.0
        if l < 1:  # inside the well, up to 1
            S, I0, I1 = seg(l, 1 - l, ri)
            A += surv * I0
            B += surv * I1
            surv *= S
            l = 1.0
        # right outer region, to infinity
        A += surv / ro
        B += surv * (l / ro + gdot / ro**2)
        return A, B

    def integrand(s, which):
        return gaussian(s, l0) * AB(s)[which]

    opts = dict(epsabs=0, epsrel=1e-13, limit=400)
    cut = 12 * l0
    # breakpoints at the kinks and across the thin layers of A(s), B(s): width
    # gdot/ro left of -1 and gdot/ri left of +1
    layers = [-1.0, 1.0]
    for k in (1, 3, 10, 30, 100):
        layers.append(-1.0 - k * gdot / ro)
        if ri > 0:
            layers.append(1.0 - k * gdot / ri)
    edges = sorted({-cut, cut, *[p for p in layers if -cut < p < cut]})
    num = sum(
        quad(integrand, a, b, args=(1,), **opts)[0] for a, b in zip(edges, edges[1:])
    )
    den = sum(
        quad(integrand, a, b, args=(0,), **opts)[0] for a, b in zip(edges, edges[1:])
    )
    return num / den, 1.0 / den


def _power_jump(x0, t, m):
    """(x0 + t)**m - x0**m for x0, t >= 0 without cancellation."""
    if x0 == 0.0:
        return t**m
    return x0**m * math.expm1(m * math.log1p(t / x0))


def power_law_stress(nu, l0, gdot):
    """Renewal-reward stress of the power-law well with eps = 0 (l_y = G = 1).

    Elements born at s are advected at rate gdot; outside the well they yield at rate
    (|l| - 1)**nu. A(s) (expected lifetime) and B(s) (time-integrated strain) are
    evaluated by adaptive quadrature along the path; sigma = int P0 B / int P0 A.
    """
    m = nu + 1.0
    c = (m * gdot) ** (1.0 / m)  # boundary-layer width beyond the well edge
    opts = dict(epsabs=0.0, epsrel=1e-13, limit=500)

    def right(x0, power):
        """(1/gdot) int_0^inf (x0 + t)**power e^{-(G(x0+t) - G(x0))/gdot} dt."""
        rate0 = x0**nu if x0 > 0 else 0.0
        scale = min(gdot / rate0, c) if rate0 > 0 else c
        f = lambda t: (x0 + t) ** power * math.exp(-_power_jump(x0, t, m) / (m * gdot))
        pts = [0.0, scale, 3 * scale, 10 * scale, 30 * scale]
        tot = sum(quad(f, a, b, **opts)[0] for a, b in zip(pts, pts[1:]))
        tot += quad(f, pts[-1], math.inf, **opts)[0]
        return tot / gdot

    T0, T1 = right(0.0, 0), right(0.0, 1)

    def AB(s):
        if s >= 1.0:
            x0 = s - 1.0
            a0, a1 = right(x0, 0), right(x0, 1)
            return a0, a0 + a1
        if s >= -1.0:
            return (1 - s) / gdot + T0, (1 - s * s) / (2 * gdot) + T0 + T1
        y0 = -1.0 - s
        rate0 = y0**nu
        scale = min(gdot / rate0, y0) if rate0 > 0 else y0
        # travel from y0 down to 0 (y = -1 - l), survival exp(-(G(y0) - G(y))/gdot)
        surv = lambda t: math.exp(-_power_jump(y0 - t, t, m) / (m * gdot))
        pts = [p for p in (0.0, scale, 3 * scale, 10 * scale, 30 * scale) if p < y0]
        pts.append(y0)
        u0 = sum(quad(surv, a, b, **opts)[0] for a, b in zip(pts, pts[1:])) / gdot
        u1 = (
            sum(
                quad(lambda t: (-1.0 - (y0 - t)) * surv(t), a, b, **opts)[0]
                for a, b in zip(pts, pts[1:])
            )
            / gdot
        )
        S = math.exp(-(y0**m) / (m * gdot))
        return u0 + S * (2 / gdot + T0), u1 + S * (T0 + T1)

    cut = 10 * l0
    layers = [-1.0 - k * c for k in (0, 1, 3, 10, 30)] + [1.0]
    edges = sorted({-cut, cut, 0.0, *[p for p in layers if -cut < p < cut]})
    num = den = 0.0
    for a, b in zip(edges, edges[1:]):
        num += quad(lambda s: gaussian(s, l0) * AB(s)[1], a, b, **opts)[0]
        den += quad(lambda s: gaussian(s, l0) * AB(s)[0], a, b, **opts)[0]
    return num / den, 1.0 / den


# ------------------------------------------------------------ mechanical noise (HL)
# Two more references, for the steady state with noise D = alpha Y: the equation
# D Q'' - gdot Q' - r Q = -P0, Y = 1/int Q, solved with D = alpha Y self-consistent.


def hl_top_hat_stress(alpha, gdot, tau=1.0, dps=60):
    """Hebraud-Lequeux steady state (top hat, l_y = G = 1, rebirth at 0), in closed
    form with mpmath: (sigma, Y, D).

    Backward (adjoint) equations instead of the forward one: the mean lifetime
    A(s) of an element born at s solves D A'' + gdot A' - r A = -1 and its
    time-integrated strain B(s) solves the same with -s; both are exponentials plus
    polynomials on the three intervals of the top hat, matched C^1 at +-1 (a 4x4
    system each), and Y = 1/A(0), sigma = B(0)/A(0), D = alpha/A(0), solved for D by
    a bracketed root search. The Newtonian branch (alpha > 1/2, gdot -> 0) is a
    difference of O(1/gdot) terms: at gdot = 1e-8, 40 digits keep 9 and 60 keep 29.
    """
    import mpmath as mp

    with mp.workdps(dps):
        g, t, a = mp.mpf(gdot), mp.mpf(tau), mp.mpf(alpha)

        def ab0(D):
            r = 1 / t
            sq = mp.sqrt(g**2 + 4 * D * r)
            mum, mup, k = (-g - sq) / (2 * D), 2 * r / (g + sq), g / D
            E = mp.exp(-2 * k)
            # unknowns: outer left, inner constant, inner e^{-k(s+1)}, outer right
            M = mp.matrix(
                [[1, -1, -1, 0], [mup, 0, k, 0], [0, 1, E, -1], [0, 0, -k * E, -mum]]
            )
            # A: tau outside, -s/g inside; B: s tau + g tau^2 outside,
            # -s^2/(2g) + D s/g^2 inside
            A = mp.lu_solve(M, mp.matrix([1 / g - t, -1 / g, t + 1 / g, 1 / g]))

            def pin(s):
                return -(s**2) / (2 * g) + D * s / g**2

            def dpin(s):
                return -s / g + D / g**2

            def pout(s):
                return s * t + g * t**2

            rhs = [pin(-1) - pout(-1), dpin(-1) - t, pout(1) - pin(1), t - dpin(1)]
            B = mp.lu_solve(M, mp.matrix(rhs))
            return A[1] + A[2] * mp.exp(-k), B[1] + B[2] * mp.exp(-k) + pin(0)

        def f(u):
            return u + mp.log(ab0(mp.exp(u))[0]) - mp.log(a)

        u0 = mp.log(a / (1 / g + t))
        lo, hi = u0, u0
        while f(lo) > 0:
            lo -= 2
        while f(hi) < 0:
            hi += 2
        u = mp.findroot(f, (lo, hi), solver="anderson")
        A0, B0 = ab0(mp.exp(u))
        return float(B0 / A0), float(1 / A0), float(mp.exp(u))


def _bernoulli(x):
    """x / (e^x - 1) for every real x."""
    x = np.asarray(x, float)
    out = np.empty_like(x)
    small = np.abs(x) < 1e-6
    out[small] = 1 - x[small] / 2 + x[small] ** 2 / 12
    xb = x[~small]
    e = np.exp(-np.abs(xb))
    out[~small] = np.where(xb > 0, xb * e / (1 - e), -xb / (1 - e))
    return out


def _exponents(g, D, r):
    s = math.sqrt(g * g + 4 * D * r)
    return (g + s) / (2 * D), -2 * r / (g + s)


def _fd_moments(x, rate, g, D, l0):
    """(int Q, int l Q) by finite volumes on the nodes x: Scharfetter-Gummel
    (exponentially fitted) fluxes D Q' - g Q, the rate by the midpoint rule on each
    half cell, exact exponential tails beyond the ends; l0 = 0: delta at x = 0."""
    n = x.size
    h = np.diff(x)
    pe = g * h / D
    up, lo = D / h * _bernoulli(pe), D / h * _bernoulli(-pe)
    rint = np.zeros(n)
    rint[1:] += rate(x[1:] - h / 4) * h / 2
    rint[:-1] += rate(x[:-1] + h / 4) * h / 2
    lp, _ = _exponents(g, D, float(rate(np.array([x[0] - 1e-9]))[0]))
    _, lm = _exponents(g, D, float(rate(np.array([x[-1] + 1e-9]))[0]))
    main = -rint
    main[:-1] -= lo
    main[1:] -= up
    main[0] -= D * lp - g
    main[-1] += D * lm - g
    if l0 > 0:
        cv = np.concatenate([[x[0]], 0.5 * (x[1:] + x[:-1]), [x[-1]]])
        cdf = 0.5 * np.array([math.erf(c / (l0 * math.sqrt(2))) for c in cv])
        f = -(cdf[1:] - cdf[:-1])
    else:
        f = np.where(x == 0.0, -1.0, 0.0)
        assert f.sum() == -1.0
    ab = np.zeros((3, n))
    ab[0, 1:], ab[1], ab[2, :-1] = up, main, lo
    Q = solve_banded((1, 1), ab, f)
    xq = x * Q
    m0 = np.sum(0.5 * (Q[1:] + Q[:-1]) * h) + Q[0] / lp - Q[-1] / lm
    m1 = np.sum(0.5 * (xq[1:] + xq[:-1]) * h)
    m1 += Q[0] * (x[0] / lp - 1 / lp**2) + Q[-1] * (-x[-1] / lm + 1 / lm**2)
    return m0, m1


def _fd_nodes(rate, g, D, l0, flat, width, ratio, c):
    """Nodes at -1, 0 (delta), 1 and the ends, graded geometrically (ratio) from
    c times the smallest decay length at each, at most 0.05, 0.3/|decay rate|,
    l0/10 and width/10 near the edges."""

    def decay(x):
        return _exponents(g, D, float(rate(np.array([x]))[0]))

    def reach(start, direction):  # 40 e-folds of the decaying solution
        x, total, step = start, 0.0, 1e-3
        while total < 40.0:
            lp, lm = decay(x + direction * step / 2)
            total += step * (lp if direction < 0 else -lm)
            x += direction * step
            step = min(1.1 * step, 0.5 * (1 + abs(x)))
        return x

    src = 12 * l0
    left = reach(min(-1.0, -src), -1)
    right = reach(max(1.0, src), 1) if flat is None else max(flat, src)
    pts = sorted({left, -1.0, 1.0, right, *([0.0] if l0 == 0 else [])})
    h0 = {}
    for p in pts:
        scales = []
        for side in (-1e-9, 1e-9):
            lp, lm = decay(p + side)
            scales += [1 / lp] + ([-1 / lm] if lm < 0 else [])
        h0[p] = c * min(scales)

    def hmax(x):
        out = 0.05
        lm = decay(x)[1]
        if lm < 0:
            out = min(out, 0.3 / -lm)
        if l0 > 0 and abs(x) < src:
            out = min(out, 0.1 * l0)
        if width is not None and abs(abs(x) - 1) < 30 * width:
            out = min(out, 0.1 * width)
        return out

    nodes = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:]):
        x = a
        while True:
            step = min(hmax(x), h0[a] + (ratio - 1) * (x - a))
            step = max(min(step, h0[b] + (ratio - 1) * (b - x)), min(h0[a], h0[b]))
            if x + 1.5 * step >= b:
                break
            x += step
            nodes.append(x)
        nodes.append(b)
    return np.array(nodes)


def noisy_fd_stress(rate, alpha, gdot, *, l0=0.0, flat=None, width=None, levels=5):
    """Steady stress with noise D = alpha Y for a yield rate `rate(l)` (vectorised,
    symmetric wells with l_y = G = 1, gdot > 0), by finite volumes and Richardson
    extrapolation: (sigma, estimated error).

    The mesh is refined `levels` times by halving; each level finds its own D (a
    bracketed Brent search on ln D) and stress, and the stresses are extrapolated
    in h^2. `flat`: where r becomes constant (to round-off), so that the exact
    exponential tail can start there; `width`: the edge width of a smoothed well.
    The error estimate is the change of the extrapolation by its last level.
    """
    D = alpha * gdot / (1 + gdot)
    for _ in range(2):  # mesh for a guess of D, then for the D found
        base = _fd_nodes(rate, gdot, D, l0, flat, width, ratio=1.05, c=0.1)
        sig = []
        for k in range(levels):
            t = np.arange(2**k) / 2**k
            x = np.append(
                (base[:-1, None] + np.diff(base)[:, None] * t).ravel(), base[-1]
            )

            def f(u, x=x):
                m0 = _fd_moments(x, rate, gdot, math.exp(u), l0)[0]
                return u + math.log(m0) - math.log(alpha)

            lo = hi = math.log(D)
            while f(lo) > 0:
                lo -= 1.0
            while f(hi) < 0:
                hi += 1.0
            u = brentq(f, lo, hi, xtol=1e-15) if lo < hi else lo
            m0, m1 = _fd_moments(x, rate, gdot, math.exp(u), l0)
            sig.append(m1 / m0)
        D = math.exp(u)

    def extrapolate(values):
        R = np.array(values)
        for j in range(1, R.size):
            R = (4**j * R[1:] - R[:-1]) / (4**j - 1)
        return float(R[0])

    best = extrapolate(sig)
    return best, abs(best - extrapolate(sig[:-1]))

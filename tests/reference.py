"""Independent reference solutions used by the tests (no code shared with the package).

* :func:`ode_steady_stress` integrates the characteristic ODE of the steady state,
  ``gdot Q' = -r Q + P0`` together with the moments, by scipy's stiff Radau method.
* :func:`top_hat_stress` evaluates the renewal-reward formula sigma = <B>/<A> with the
  closed-form lifetime integrals A(s), B(s) of a top-hat well, by scipy.integrate.quad.
"""

import math

from scipy.integrate import quad, solve_ivp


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
        S = math.exp(-rate * T)
        if rate * T < 1e-8:
            I0 = T
            I1 = l_from * T + gdot * T**2 / 2
        else:
            I0 = -math.expm1(-rate * T) / rate
            # int_0^T (l_from + gdot t) e^{-rate t} dt
            I1 = l_from * I0 + gdot * (I0 - T * S) / rate
        return S, I0, I1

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

"""The compiled maths of the engine: collocation, its moments, and the small
pieces of a step that both loops share.

Every function here is compiled once per install (numba ``cache=True``) and called
both from the compiled loops (:mod:`.loops`) and from the numpy loop of
:class:`~epply_pde.engine.stepper.Engine`, so each formula is written once.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..drives import KIND_OSCILLATION, KIND_RATE

NEGATIVE = 1e-13  # a step is rejected if P < -NEGATIVE * max|P| (beyond round-off)
SERIES_SWITCH = 0.5  # below this decay the moments are summed as a Taylor series


@nb.njit(cache=True)
def _moments(a):  # pragma: no cover - compiled
    """mu_m(a) = int_0^1 exp(-a (1 - u)) u^m du for m = 0, 1, 2, and exp(-a)."""
    e = math.exp(-a)
    if a == 0.0:  # a node at rest in the well (the series below gives the same)
        return 1.0, 0.5, 1.0 / 3.0, 1.0
    if abs(a) > SERIES_SWITCH:  # (a < 0 only for the fitted yield, see below)
        m0 = -math.expm1(-a) / a
        m1 = (1.0 - m0) / a
        m2 = (1.0 - 2.0 * m1) / a
        return m0, m1, m2, e
    # Taylor series: mu_m = m! sum_j (-a)^j / (m + j + 1)!
    m0 = 0.0
    m1 = 0.0
    m2 = 0.0
    term = 1.0  # (-a)^j / j!
    for j in range(22):
        # 1/((m+j+1)!/ (m! j!)) = m! j! / (m+j+1)!
        m0 += term / (j + 1)
        m1 += term / ((j + 1) * (j + 2))
        m2 += 2.0 * term / ((j + 1) * (j + 2) * (j + 3))
        term *= -a / (j + 1)
    return m0, m1, m2, e


FIT_MAX = 30.0  # kappa h is clipped here (the weights carry exp(b / 2); Y is ~0)


@nb.njit(cache=True)
def _fitted_moments(a, b):  # pragma: no cover - compiled
    """int_0^1 exp(-a (1 - u) - b u) u^m du for m = 0, 1, 2 (a >= 0, 0 <= b <=
    FIT_MAX): the moments of a node's decay a against the yield's decay b."""
    if b == 0.0:
        m0, m1, m2, _ = _moments(a)
        return m0, m1, m2
    c = a - b
    if c >= 0.0:
        m0, m1, m2, _ = _moments(c)
        f = math.exp(-b)
        return f * m0, f * m1, f * m2
    # exp(-a) int exp(-d u) u^m du, d = -c <= FIT_MAX: the moments reversed in u
    m0, m1, m2, _ = _moments(-c)
    f = math.exp(-a)
    return f * m0, f * (m0 - m1), f * (m0 - 2.0 * m1 + m2)


@nb.njit(cache=True)
def fitted_decay(
    P: np.ndarray, r: np.ndarray, q: np.ndarray, dl: float
):  # pragma: no cover - compiled
    """The decay rate kappa = -Y'/Y of the yield rate Y = sum r P dl at fixed
    rates: kappa = sum r^2 P / sum r P - sum r q dl, clipped at 0 (0 if Y = 0).

    For the top hat (eps = 0) between two node crossings r takes the values 0 and
    1/tau only, so Y(t) = Y(0) exp(-int kappa dt) exactly, with kappa varying only as P0
    moves under the nodes: :func:`collocation_step` then interpolates the slowly
    varying Y exp(kappa t), and a step runs from one crossing to the next.
    """
    rp = 0.0
    rrp = 0.0
    rq = 0.0
    for i in range(P.shape[0]):
        rp += r[i] * P[i]
        rrp += r[i] * r[i] * P[i]
        rq += r[i] * q[i]
    if rp <= 0.0:
        return 0.0
    return max(rrp / rp - rq * dl, 0.0)


@nb.njit(cache=True)
def _combine(mh, fh, eh, m1s, f1s, e1, gh, lamh, lam1):  # pragma: no cover - compiled
    """The collocation weights from a node's moments (see :func:`_weights`): mh, m1s
    the moments of its decays lamh, lam1 against the yield's, fh, f1s those the
    start node's weights take, gh the factor exp(b / 2) of the half node."""
    m1, m2 = mh[1], mh[2]
    f0, f1, f2 = fh[0], fh[1], fh[2]
    wh0 = 0.5 * (f0 - 1.5 * f1 + 0.5 * f2)
    wh1 = 0.5 * (-0.5 * m1 + 0.5 * m2) * gh
    whh = 0.5 * (2.0 * m1 - m2)
    z = lam1 - 2.0 * lamh
    ch1 = math.exp(30.0 if z > 30.0 else (-30.0 if z < -30.0 else z))
    m1, m2 = m1s[1], m1s[2]
    f0, f1, f2 = f1s[0], f1s[1], f1s[2]
    w10 = f0 - 3.0 * f1 + 2.0 * f2
    w1h = (4.0 * f1 - 4.0 * f2) * gh
    t0 = f0 - f1
    w11 = -m1 + 2.0 * m2
    z = lamh - 0.5 * lam1
    c1h = math.exp(30.0 if z > 30.0 else (-30.0 if z < -30.0 else z))
    return wh0, whh, wh1, ch1, eh, w10, w1h, w11, c1h, e1, t0, m1


@nb.njit(cache=True)
def _weights(lamh, lam1):  # pragma: no cover - compiled
    """A node's collocation weights for its decays lamh, lam1 (to theta = 1/2, 1):
    (wh0, whh, wh1, ch1, e^-lamh) for the half step, (w10, w1h, w11, c1h, e^-lam1)
    for the full one, (t0, t1) for its trapezoidal companion; ch1 and c1h are the
    ratios of the node's exact decay to the linear one."""
    mh = _moments(lamh)
    m1 = _moments(lam1)
    return _combine(mh, mh, mh[3], m1, m1, m1[3], 1.0, lamh, lam1)


@nb.njit(cache=True)
def _fitted_weights(lamh, lam1, b):  # pragma: no cover - compiled
    """The weights of :func:`_weights` against the yield's fitted decay b over the
    step: with b > 0 each weight carries the factor exp(-b (u - u_k)) of its
    interpolation node u_k, so the unknowns stay Y (b = 0: :func:`_weights`)."""
    if not b > 0.0:
        return _weights(lamh, lam1)
    mh = _moments(lamh - 0.5 * b)
    fh = _fitted_moments(lamh, 0.5 * b)
    m1 = _moments(lam1 - b)
    f1 = _fitted_moments(lam1, b)
    gh = math.exp(0.5 * b)
    return _combine(mh, fh, math.exp(-lamh), m1, f1, math.exp(-lam1), gh, lamh, lam1)


@nb.njit(cache=True)
def collocation_step(
    P: np.ndarray,
    r0: np.ndarray,
    rh: np.ndarray,
    r1: np.ndarray,
    q0: np.ndarray,
    qh: np.ndarray,
    q1: np.ndarray,
    lamh: np.ndarray,
    lam1: np.ndarray,
    Y0: float,
    h: float,
    dl: float,
    out: np.ndarray,
    kappa: float | None = None,
):
    """One exponential-collocation step; the node paths are fixed by the caller.

    Args:
        P: the distribution at the start (nodes at their start positions)
        r0, rh, r1: the rates at the node positions at theta = 0, 1/2, 1
        q0, qh, q1: P0 normalised on the node positions at theta = 0, 1/2, 1
        lamh, lam1: the exact decays int r dt from the start to theta = 1/2 and 1
        Y0: the yield rate at the start
        h: the step length
        dl: the node spacing (quadrature weight)
        out: receives the distribution at the end
        kappa: the fitted decay rate of the yield (:func:`fitted_decay`): the
            rebirth source is interpolated as exp(-kappa t) times a quadratic;
            0 interpolates Y itself, and None (the default) too, compiling only
            that (numba prunes the fitted branch: the common, cold path)

    Returns:
        (Y_half, Y_end, error): the collocation yield rates and the L1 difference
        between the reborn mass of this step and of its trapezoidal companion.
    """
    n = P.shape[0]
    # accumulate the 2x2 system  y = b + A y  for y = (Y_half, Y_end)
    b1 = 0.0
    b2 = 0.0
    a11 = 0.0
    a12 = 0.0
    a21 = 0.0
    a22 = 0.0
    # the end-point terms, kept for the second pass: reborn = base + yh bh + y1 b1,
    # trapezoid = tbase + y1 t1, survivors = e1 P
    base = np.empty(n)
    bh = np.empty(n)
    bend = np.empty(n)
    tbase = np.empty(n)
    tend = np.empty(n)
    e1s = np.empty(n)
    # the fitted yield: each column of the quadratic interpolant carries the
    # factor exp(-b (u - u_k)) of its node u_k, so the unknowns stay Y_half, Y_end
    b = 0.0 if kappa is None else min(kappa * h, FIT_MAX)
    # the weights depend on the node only through its decays: nodes in a row with
    # the same decays (the top hat's flat parts) share them
    last_h = -1.0
    last_1 = -1.0
    for i in range(n):
        if lamh[i] != last_h or lam1[i] != last_1:
            last_h, last_1 = lamh[i], lam1[i]
            if kappa is None:
                w = _weights(last_h, last_1)
            else:
                w = _fitted_weights(last_h, last_1, b)
            wh0, whh, wh1, ch1, eh, w10, w1h, w11, c1h, e1, t0, t1 = w
        wr_h = rh[i] * dl
        wr_1 = r1[i] * dl
        b1 += wr_h * (eh * P[i] + h * wh0 * q0[i] * Y0)
        a11 += wr_h * h * whh * qh[i]
        a12 += wr_h * h * wh1 * ch1 * q1[i]
        b2 += wr_1 * (e1 * P[i] + h * w10 * q0[i] * Y0)
        a21 += wr_1 * h * w1h * c1h * qh[i]
        a22 += wr_1 * h * w11 * q1[i]
        base[i] = h * w10 * q0[i] * Y0
        bh[i] = h * w1h * c1h * qh[i]
        bend[i] = h * w11 * q1[i]
        tbase[i] = h * t0 * q0[i] * Y0
        tend[i] = h * t1 * q1[i]
        e1s[i] = e1
    det = (1.0 - a11) * (1.0 - a22) - a12 * a21
    if not det > 0.0:
        # a step so long that every node decays completely: 1 - a11 and 1 - a22
        # cancel to round-off and the system is singular; reject the step
        for i in range(n):
            out[i] = P[i]
        return Y0, Y0, math.inf
    yh = ((1.0 - a22) * b1 + a12 * b2) / det
    y1 = (a21 * b1 + (1.0 - a11) * b2) / det
    # the end state: survivors decay exactly; the reborn part is rescaled so that
    # the total mass is restored to round-off; the trapezoidal companion (Y linear
    # between the ends) gives the error estimate
    mass0 = 0.0
    survive = 0.0
    born = 0.0
    err = 0.0
    for i in range(n):
        new = base[i] + bh[i] * yh + bend[i] * y1
        out[i] = new
        mass0 += P[i]
        survive += e1s[i] * P[i]
        born += new
        err += abs(new - (tbase[i] + tend[i] * y1))
    scale = (mass0 - survive) / born if born > 0.0 else 0.0
    if born <= 0.0 and mass0 - survive > 1e-14 * mass0:
        # the step is too long for the collocation weights (very stiff rates give
        # a reborn part <= 0): reject it, rather than lose the yielded mass
        err = math.inf
    for i in range(n):
        out[i] = e1s[i] * P[i] + scale * out[i]
    return yh, y1, err * dl


# ------------------------------------------------- pieces shared by both loops


@nb.njit(cache=True)
def step_factor(err: float, tol: float):  # pragma: no cover - compiled
    """The factor for the next step after an error `err` at tolerance `tol`
    (third-order controller, clipped to [0.2, 4])."""
    if err <= 0.0:
        return 4.0
    return min(4.0, max(0.2, 0.9 * (tol / err) ** (1.0 / 3.0)))


@nb.njit(cache=True)
def negative(P: np.ndarray):  # pragma: no cover - compiled
    """Whether P holds a value below -NEGATIVE max|P|: more than round-off."""
    top = 0.0
    low = 0.0
    for v in P:
        if v > top:
            top = v
        elif v < low:
            low = v
    return low < -NEGATIVE * max(top, -low)


@nb.njit(cache=True)
def path(
    kind: int, dp: np.ndarray, t: float, h: float, rate0: float, slope: float
):  # pragma: no cover - compiled
    """The strain increments (theta = 1/2, theta = 1) of a step of length h.

    A rate drive moves linearly; an oscillation gamma_0 sin(omega t + phi) by the
    difference of sines (written as a product, stable for small h); a stress hold
    along the rate predicted from its value `rate0` and `slope` at the start.
    """
    if kind == KIND_RATE:
        return dp[0] * h * 0.5, dp[0] * h
    if kind == KIND_OSCILLATION:
        a, w, ph = dp[0], dp[1], dp[2]
        mid = w * (t + 0.25 * h) + ph
        half = 2.0 * a * math.cos(mid) * math.sin(0.25 * w * h)
        mid = w * (t + 0.5 * h) + ph
        full = 2.0 * a * math.cos(mid) * math.sin(0.5 * w * h)
        return half, full
    return h * (0.5 * rate0 + 0.125 * slope * h), h * (rate0 + 0.5 * slope * h)


@nb.njit(cache=True)
def corrected_path(h: float, rate0: float, rate1: float):  # pragma: no cover - compiled
    """A stress hold's path from its rates at the step ends (quadratic in time,
    the mid rate their mean): the strain at theta = 1/2 and 1."""
    mid = 0.5 * (rate0 + rate1)
    return h * (5.0 * rate0 + 8.0 * mid - rate1) / 24.0, h * (
        rate0 + 4.0 * mid + rate1
    ) / 6.0


@nb.njit(cache=True)
def simpson_decays(
    h: float,
    r0: np.ndarray,
    rh: np.ndarray,
    r1: np.ndarray,
    lamh: np.ndarray,
    lam1: np.ndarray,
):  # pragma: no cover - compiled
    """The decays int r dt to theta = 1/2 and 1 along a path known only at its
    nodes (quadratic interpolation of r in time)."""
    for i in range(r0.shape[0]):
        lamh[i] = max(h * (5.0 * r0[i] + 8.0 * rh[i] - r1[i]) / 24.0, 0.0)
        lam1[i] = h * (r0[i] + 4.0 * rh[i] + r1[i]) / 6.0


@nb.njit(cache=True)
def next_crossing(
    x0: float, dl: float, jumps: np.ndarray, direction: float
):  # pragma: no cover - compiled
    """The strain (> 0, in `direction`) until a lattice node x0 + i dl next lands on a
    jump of r. Every node crosses a jump at the same phase, one cell apart, so ending
    the steps there keeps each step free of discontinuities."""
    best = np.inf
    for J in jumps:
        d = (J - x0) % dl if direction > 0 else (x0 - J) % dl
        if d < 1e-9 * dl:
            d = dl
        best = min(best, d)
    return best


@nb.njit(cache=True)
def edge_masses(P: np.ndarray, width: int, dl: float):  # pragma: no cover - compiled
    """The mass in the `width` outer cells on each side."""
    n = P.shape[0]
    left = 0.0
    right = 0.0
    for i in range(width):
        left += P[i]
        right += P[n - 1 - i]
    return left * dl, right * dl


@nb.njit(cache=True)
def relabel(
    P: np.ndarray, x0: float, anchor: float, dl: float
):  # pragma: no cover - compiled
    """Relabel the nodes so that x0 stays within dl/2 of anchor (in place).

    An exact permutation: node i takes the value of node i - k. Mass that would
    leave the grid is kept in the outermost cell. Written with plain loops: numba
    compiles ``round`` and array methods here ten times slower. Returns the new x0.
    """
    k = int(math.floor((x0 - anchor) / dl + 0.5))
    if k == 0:
        return x0
    n = P.shape[0]
    if k > 0:
        edge = 0.0
        for i in range(max(n - k, 0), n):
            edge += P[i]
        for i in range(n - 1, -1, -1):
            P[i] = P[i - k] if i - k >= 0 else 0.0
        P[n - 1] += edge
    else:
        k2 = -k
        edge = 0.0
        for i in range(min(k2, n)):
            edge += P[i]
        for i in range(n):
            P[i] = P[i + k2] if i + k2 < n else 0.0
        P[0] += edge
    return x0 - k * dl


@nb.njit(cache=True)
def subcell(P: np.ndarray, f: float, out: np.ndarray):  # pragma: no cover - compiled
    """P moved by a fraction f (|f| <= 1) of a cell onto the same cells, linearly.

    Linear interpolation keeps P >= 0 and preserves the mass and the first moment
    exactly (mass reaching the end cells stays there). The lattice uses it to
    report its state on the py-pde grid, and the py-pde PDE to correct the drift
    of a stress hold.
    """
    n = P.shape[0]
    if f >= 0.0:  # cell i takes from nodes i-1 and i
        out[0] = (1.0 - f) * P[0]
        for i in range(1, n):
            out[i] = (1.0 - f) * P[i] + f * P[i - 1]
        out[n - 1] += f * P[n - 1]
    else:
        g = -f
        for i in range(n - 1):
            out[i] = (1.0 - g) * P[i] + g * P[i + 1]
        out[n - 1] = (1.0 - g) * P[n - 1]
        out[0] += g * P[0]


# ------------------------------------------------------------ mechanical noise
# With alpha > 0 the nodes also diffuse, alpha Y(t) (P_{i+1} - 2 P_i + P_{i-1})/dl^2
# along the lattice (zero flux at its ends), and a step is the exponential implicit
# Euler step below, extrapolated (see noise_step).


@nb.njit(cache=True)
def _factor(k, cp, den):  # pragma: no cover - compiled
    """Factor (I - diag(k) L dl^2) for the Thomas algorithm: row i reads
    -k_i x_{i-1} + (1 + 2 k_i) x_i - k_i x_{i+1} (1 + k_i on the end rows, zero
    flux). It is an M-matrix, diagonally dominant by 1: no pivoting, and every
    multiplier is positive, so a solve of a non-negative right-hand side is
    non-negative in floating point too."""
    n = k.shape[0]
    d = 1.0 + k[0] if n > 1 else 1.0
    den[0] = d
    cp[0] = -k[0] / d if n > 1 else 0.0
    for i in range(1, n):
        diag = 1.0 + (k[i] if i == n - 1 else 2.0 * k[i])
        d = diag + k[i] * cp[i - 1]
        den[i] = d
        cp[i] = -k[i] / d if i < n - 1 else 0.0


@nb.njit(cache=True)
def _solve(k, cp, den, b, out):  # pragma: no cover - compiled
    """Solve the factored system (see :func:`_factor`) for `b` into `out`."""
    n = k.shape[0]
    out[0] = b[0] / den[0]
    for i in range(1, n):
        out[i] = (b[i] + k[i] * out[i - 1]) / den[i]
    for i in range(n - 2, -1, -1):
        out[i] -= cp[i] * out[i + 1]


@nb.njit(cache=True)
def noise_euler(
    P: np.ndarray,
    r1: np.ndarray,
    q1: np.ndarray,
    lam: np.ndarray,
    h: float,
    alpha: float,
    dl: float,
    Y: float,
    out: np.ndarray,
):  # pragma: no cover
    r"""One linearly implicit exponential Euler step with noise.

    With the exact decay e^{-lam} along each node's path and the exponential weight
    phi_i = h (1 - e^{-lam_i})/lam_i of a constant source, solves

    .. math:: P^1 = e^{-\Lambda}P + \phi\,(q_1 c + \alpha Y L P^1)

    (Y: the yield rate at the start, L: the lattice Laplacian with zero flux at the
    ends) as P^1 = U + c V, two solves with one tridiagonal M-matrix: the survivors
    U and the reborn V, both >= 0. The rebirth c restores the mass to round-off;
    at a stationary state c = Y, so the step keeps it exactly, for any h.

    Returns:
        the yield rate sum(r1 P^1) dl at the end
    """
    n = P.shape[0]
    k = np.empty(n)
    cp = np.empty(n)
    den = np.empty(n)
    u0 = np.empty(n)
    V = np.empty(n)
    mass = 0.0
    for i in range(n):
        m0, _, _, e = _moments(lam[i])
        phi = h * m0
        k[i] = alpha * Y * phi / (dl * dl)
        u0[i] = e * P[i]
        V[i] = phi * q1[i]
        mass += P[i]
    _factor(k, cp, den)
    _solve(k, cp, den, u0, out)
    _solve(k, cp, den, V.copy(), V)
    su = 0.0
    sv = 0.0
    for i in range(n):
        su += out[i]
        sv += V[i]
    c = (mass - su) / sv if sv > 0.0 else 0.0
    if c < 0.0:  # survivors above the mass: only round-off can bring us here
        c = 0.0
        for i in range(n):
            out[i] *= mass / su
    y = 0.0
    for i in range(n):
        out[i] += c * V[i]
        y += r1[i] * out[i]
    return y * dl


@nb.njit(cache=True)
def noise_step(
    P: np.ndarray,
    r0: np.ndarray,
    rh: np.ndarray,
    r1: np.ndarray,
    q0: np.ndarray,
    qh: np.ndarray,
    q1: np.ndarray,
    lamh: np.ndarray,
    lam1: np.ndarray,
    Y0: float,
    h: float,
    alpha: float,
    dl: float,
    out: np.ndarray,
):  # pragma: no cover - compiled
    """One step with mechanical noise: the linearly implicit exponential Euler step
    of :func:`noise_euler`, extrapolated (Richardson): 2 E(h/2)E(h/2) - E(h).

    The arguments are those of :func:`collocation_step` plus `alpha`. Each Euler
    step decays exactly, diffuses implicitly and is reborn, keeps P >= 0, conserves
    the mass to round-off and keeps the stationary state exactly (for any step),
    so relaxation to a stationary state takes geometric steps. The extrapolation
    makes it second order; it keeps the mass, and where it would leave a value
    below -NEGATIVE max P the positive E(h/2)E(h/2) is taken instead.

    Returns:
        (Y_half, Y_end, error): the yield rates at the half and the end, and the L1
        difference of E(h/2)E(h/2) and E(h), the estimate of the error
    """
    n = P.shape[0]
    half = np.empty(n)
    a = np.empty(n)
    b = np.empty(n)
    lam2 = np.empty(n)
    for i in range(n):
        lam2[i] = max(lam1[i] - lamh[i], 0.0)
    yh = noise_euler(P, rh, qh, lamh, 0.5 * h, alpha, dl, Y0, half)
    y1 = noise_euler(half, r1, q1, lam2, 0.5 * h, alpha, dl, yh, a)
    noise_euler(P, r1, q1, lam1, h, alpha, dl, Y0, b)
    err = 0.0
    for i in range(n):
        err += abs(a[i] - b[i])
        out[i] = 2.0 * a[i] - b[i]
    if negative(out):
        for i in range(n):
            out[i] = a[i]
    return yh, y1, err * dl


@nb.njit(cache=True)
def noise_factor(err: float, tol: float):  # pragma: no cover - compiled
    """The next step's factor with noise: err estimates the local error of the
    Euler steps (~h^2), hence the exponent 1/2 (clipped to [0.2, 4])."""
    if err <= 0.0:
        return 4.0
    return min(4.0, max(0.2, 0.9 * (tol / err) ** 0.5))


@nb.njit(cache=True)
def delta_split(
    x0: float, dl: float, n: int, out: np.ndarray
):  # pragma: no cover - compiled
    """Rebirth exactly at l = 0 on the nodes x0 + i dl: the unit mass split between
    the two nodes around 0 by linear weights, exact in mass and first moment (and
    in the discrete Laplacian of a kink at 0). Returns False if 0 is off the
    lattice."""
    for i in range(n):
        out[i] = 0.0
    j = int(math.floor(-x0 / dl))
    if j < 0 or j > n - 1:
        return False
    xj = x0 + j * dl
    if xj > 0.0 and j > 0:
        j -= 1
        xj = x0 + j * dl
    if j == n - 1:
        if xj != 0.0:
            return False
        out[j] = 1.0 / dl
        return True
    theta = min(max(-xj / dl, 0.0), 1.0)
    out[j] = (1.0 - theta) / dl
    out[j + 1] = theta / dl
    return True

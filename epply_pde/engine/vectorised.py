"""The numpy twins of the compiled kernels the engine's numpy loop runs.

A short run (the paper's training, the first steps of any moving step) takes a
few hundred steps on a thousand nodes, which numpy does in a fraction of the
~3 s it takes numba to compile the kernels in a fresh process: so the numpy loop
(:meth:`~epply_pde.engine.stepper.Engine._moving`), the lattice's relabelling and
the observables run these, and a cold start compiles nothing. Each is the twin
of the compiled kernel it names, the same formula vectorised (sums in numpy's
order: the two agree to round-off, ``tests/test_vectorised.py``); the compiled
loops (:mod:`.loops`) keep the compiled ones. The scalar pieces of a step
(:func:`.kernels.path` and the like) need no twin: the numpy loop calls their
Python source, ``kernel.py_func``.
"""

from __future__ import annotations

import math

import numpy as np

from .kernels import FIT_MAX, NEGATIVE, SERIES_SWITCH, step_factor

step_factor = step_factor.py_func  # scalar: its Python source serves

_SERIES_TERMS = 22  # at most as many as the compiled series (kernels._moments)
# its coefficients: mu_m = sum_j c[j, m] a^j, c[j, m] = m! (-1)^j / (j! (m + j + 1)...)
_SERIES = np.array(
    [
        [(-1.0) ** j * math.factorial(m) / math.factorial(m + j + 1) for m in range(3)]
        for j in range(_SERIES_TERMS)
    ]
)


def control_law(
    P: np.ndarray, r: np.ndarray, q: np.ndarray, x0: float, dl: float
) -> tuple[float, float]:
    """Twin of :func:`epply_pde.drives.control_law`: (Y, the stress-holding rate)."""
    rp = r * P
    Y = float(rp.sum()) * dl
    x = x0 + np.arange(P.shape[0]) * dl
    return Y, float((x * (rp - Y * q)).sum()) / float(P.sum())


def simpson_decays(
    h: float,
    r0: np.ndarray,
    rh: np.ndarray,
    r1: np.ndarray,
    lamh: np.ndarray,
    lam1: np.ndarray,
) -> None:
    """Twin of :func:`.kernels.simpson_decays` (writes `lamh`, `lam1`)."""
    np.maximum(h * (5.0 * r0 + 8.0 * rh - r1) / 24.0, 0.0, out=lamh)
    lam1[:] = h * (r0 + 4.0 * rh + r1) / 6.0


def negative(P: np.ndarray) -> bool:
    """Twin of :func:`.kernels.negative`."""
    top = max(float(P.max()), 0.0)
    low = min(float(P.min()), 0.0)
    return low < -NEGATIVE * max(top, -low)


def fitted_decay(P: np.ndarray, r: np.ndarray, q: np.ndarray, dl: float) -> float:
    """Twin of :func:`.kernels.fitted_decay`."""
    rp = float((r * P).sum())
    if rp <= 0.0:
        return 0.0
    return max(float((r * r * P).sum()) / rp - float((r * q).sum()) * dl, 0.0)


def relabel(P: np.ndarray, x0: float, anchor: float, dl: float) -> float:
    """Twin of :func:`.kernels.relabel` (in place; returns the new x0)."""
    k = int(math.floor((x0 - anchor) / dl + 0.5))
    if k == 0:
        return x0
    n = P.shape[0]
    if k > 0:
        edge = float(P[max(n - k, 0) :].sum())
        if k < n:
            P[k:] = P[: n - k].copy()
        P[: min(k, n)] = 0.0
        P[n - 1] += edge
    else:
        k2 = -k
        edge = float(P[: min(k2, n)].sum())
        if k2 < n:
            P[: n - k2] = P[k2:].copy()
        P[max(n - k2, 0) :] = 0.0
        P[0] += edge
    return x0 - k * dl


def subcell(P: np.ndarray, f: float, out: np.ndarray) -> None:
    """Twin of :func:`.kernels.subcell` (P moved by a fraction f of a cell)."""
    if f >= 0.0:
        out[0] = (1.0 - f) * P[0]
        out[1:] = (1.0 - f) * P[1:] + f * P[:-1]
        out[-1] += f * P[-1]
    else:
        g = -f
        out[:-1] = (1.0 - g) * P[:-1] + g * P[1:]
        out[-1] = (1.0 - g) * P[-1]
        out[0] += g * P[0]


def moments(a: np.ndarray | float):
    """Twin of :func:`.kernels._moments` over an array of decays `a`:
    (mu_0, mu_1, mu_2, exp(-a)), mu_m = int_0^1 exp(-a (1 - u)) u^m du."""
    a = np.asarray(a, float)
    e = np.exp(-a)
    m0, m1, m2 = np.empty_like(a), np.empty_like(a), np.empty_like(a)
    big = np.abs(a) > SERIES_SWITCH
    if big.any():
        ab = a[big]
        b0 = -np.expm1(-ab) / ab
        b1 = (1.0 - b0) / ab
        m0[big], m1[big], m2[big] = b0, b1, (1.0 - 2.0 * b1) / ab
    small = ~big
    if small.any():  # the Taylor series mu_m = m! sum_j (-a)^j / (m + j + 1)!
        s = a[small]
        # as many terms as change a sum (mu_m >= 0.24 for |a| <= 1/2), by Horner
        largest, k, size = float(np.max(np.abs(s))), 1, 1.0
        while k < _SERIES_TERMS and size >= 1e-18:
            size *= largest / k
            k += 1
        c = _SERIES[:k]
        out = np.broadcast_to(c[-1][:, None], (3, s.size)).copy()
        for j in range(k - 2, -1, -1):
            out *= s
            out += c[j][:, None]
        m0[small], m1[small], m2[small] = out
    return m0, m1, m2, e


def _fitted_moments(a, b: float):
    """Twin of :func:`.kernels._fitted_moments` (array `a`, scalar b > 0)."""
    c = a - b
    m0, m1, m2, _ = moments(np.abs(c))
    up = c >= 0.0
    f = np.where(up, math.exp(-b), np.exp(-a))
    return (
        f * m0,
        f * np.where(up, m1, m0 - m1),
        f * np.where(up, m2, m0 - 2.0 * m1 + m2),
    )


def _clipped_exp(z):
    return np.exp(np.clip(z, -30.0, 30.0))


def weights(lamh: np.ndarray, lam1: np.ndarray, b: float = 0.0):
    """Twin of :func:`.kernels._weights` and :func:`.kernels._fitted_weights`:
    the collocation weights of every node, (wh0, whh, wh1, ch1, eh, w10, w1h,
    w11, c1h, e1, t0, t1)."""
    if b > 0.0:
        mh = moments(lamh - 0.5 * b)
        fh = _fitted_moments(lamh, 0.5 * b)
        m1s = moments(lam1 - b)
        f1s = _fitted_moments(lam1, b)
        gh, eh, e1 = math.exp(0.5 * b), np.exp(-lamh), np.exp(-lam1)
    else:
        mh = fh = moments(lamh)
        m1s = f1s = moments(lam1)
        gh, eh, e1 = 1.0, mh[3], m1s[3]
    wh0 = 0.5 * (fh[0] - 1.5 * fh[1] + 0.5 * fh[2])
    wh1 = 0.5 * (-0.5 * mh[1] + 0.5 * mh[2]) * gh
    whh = 0.5 * (2.0 * mh[1] - mh[2])
    ch1 = _clipped_exp(lam1 - 2.0 * lamh)
    w10 = f1s[0] - 3.0 * f1s[1] + 2.0 * f1s[2]
    w1h = (4.0 * f1s[1] - 4.0 * f1s[2]) * gh
    t0 = f1s[0] - f1s[1]
    w11 = -m1s[1] + 2.0 * m1s[2]
    c1h = _clipped_exp(lamh - 0.5 * lam1)
    return wh0, whh, wh1, ch1, eh, w10, w1h, w11, c1h, e1, t0, m1s[1]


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
    """Twin of :func:`.kernels.collocation_step`: the same arguments, writes
    `out`, returns (Y_half, Y_end, error)."""
    b = 0.0 if kappa is None else min(kappa * h, FIT_MAX)
    wh0, whh, wh1, ch1, eh, w10, w1h, w11, c1h, e1, t0, t1 = weights(lamh, lam1, b)
    wr_h = rh * dl
    wr_1 = r1 * dl
    base = h * w10 * q0 * Y0
    bh = h * w1h * c1h * qh
    bend = h * w11 * q1
    # the 2x2 system y = b + A y for y = (Y_half, Y_end)
    b1 = float((wr_h * (eh * P + h * wh0 * q0 * Y0)).sum())
    a11 = float((wr_h * h * whh * qh).sum())
    a12 = float((wr_h * h * wh1 * ch1 * q1).sum())
    b2 = float((wr_1 * (e1 * P + base)).sum())
    a21 = float((wr_1 * bh).sum())
    a22 = float((wr_1 * bend).sum())
    det = (1.0 - a11) * (1.0 - a22) - a12 * a21
    if not det > 0.0:  # every node decays completely: singular, reject the step
        out[:] = P
        return Y0, Y0, math.inf
    yh = ((1.0 - a22) * b1 + a12 * b2) / det
    y1 = (a21 * b1 + (1.0 - a11) * b2) / det
    new = base + bh * yh + bend * y1
    err = float(np.abs(new - (h * t0 * q0 * Y0 + h * t1 * q1 * y1)).sum())
    mass0 = float(P.sum())
    survivors = e1 * P
    lost = mass0 - float(survivors.sum())
    born = float(new.sum())
    scale = lost / born if born > 0.0 else 0.0
    if born <= 0.0 and lost > 1e-14 * mass0:
        err = math.inf  # too long for the weights (see the compiled kernel)
    np.add(survivors, scale * new, out=out)
    return yh, y1, err * dl


def relax(
    P: np.ndarray,
    r: np.ndarray,
    q: np.ndarray,
    Y: float,
    t: float,
    t_end: float,
    h: float,
    tol: float,
    h_max: float,
    dl: float,
    max_steps: int,
):
    """Twin of :func:`.loops.relax_loop` without noise, for at most `max_steps`
    accepted steps: frozen nodes from t towards t_end (P in place).

    Returns (t, h_next, Y, steps, rejected)."""
    out = np.empty_like(P)
    steps = rejected = 0
    while t < t_end and steps < max_steps:
        hh, last = h, t + h >= t_end
        if last:
            hh = t_end - t
        lam1 = r * hh
        lamh = 0.5 * lam1
        _, _, err = collocation_step(P, r, r, r, q, q, q, lamh, lam1, Y, hh, dl, out)
        neg = negative(out)
        if err <= tol and not neg:
            P[:] = out
            Y = float((r * P).sum()) * dl
            t = t_end if last else t + hh
            steps += 1
        else:
            rejected += 1
        h = min(hh * (0.25 if neg else step_factor(err, tol)), h_max)
        if h < 1e-300:
            break
    return t, h, Y, steps, rejected

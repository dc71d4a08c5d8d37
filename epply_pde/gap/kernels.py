"""The compiled step of a gap: every layer advanced together, one time step at a
time, with the engine's own pieces.

Each layer is a moving lattice (:mod:`epply_pde.engine`) on the shared cells
(one node spacing, one anchor; its own offset x0_j and strain). Its path over a
step is implicit, as in a stress hold: the local rate follows from the state
(:func:`~epply_pde.gap.geometry.local_rates`). A step therefore

1. evaluates each layer's rates, its yield rate and its stress-holding rate at
   the start, and the local rates in closed form;
2. predicts each layer's path from its rate and the rate's slope
   (:func:`epply_pde.engine.kernels.path`), takes the exponential collocation step
   along it (:func:`~epply_pde.engine.kernels.collocation_step`; the exact decay
   along a straight path when the layer's rate is constant, Simpson's along a
   curved one), and corrects the path with the end rates the new states imply;
   under an imposed stress the collocation is repeated on the corrected path,
   exactly as the engine's stress hold does;
3. moves each layer by its path, then restores the constraints exactly by
   moment-exact shifts: the stress profile sigma_j = w_j sigma_i (uniform in a
   planar gap) and, with a rate imposed, the wall strain sum_j a_j gamma_j.

The error of a step is the largest over the layers (the collocation's, and the
path's change on correction in units of l0), so every layer is resolved to the
step tolerance. A homogeneous planar gap takes exactly the steps of one material
point: equal layers have equal rates to the last bit, a constant rate, and the
straight path with its exact decays.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..drives import KIND_OSCILLATION, KIND_RATE, KIND_STRESS, control_law
from ..engine.kernels import (
    collocation_step,
    corrected_path,
    edge_masses,
    negative,
    path,
    relabel,
    simpson_decays,
    step_factor,
)
from ..engine.loops import EDGE_CELLS, EDGE_MASS, _nodes, _post_hop_recurrence
from ..wells.builtin import kernel_integral, kernel_rate
from .cooperativity import activity_factors
from .geometry import local_rates


@nb.njit(cache=True)
def wall_rate(dkind: int, dp: np.ndarray, t: float):  # pragma: no cover - compiled
    """The wall's rate at time t (0 under an imposed stress)."""
    if dkind == KIND_RATE:
        return dp[0]
    if dkind == KIND_OSCILLATION:
        return dp[0] * dp[1] * math.cos(dp[1] * t + dp[2])
    return 0.0


@nb.njit(cache=True)
def _layer_nodes(wkind, wp, ly, l0, x0, shift, dl, r, q):  # pragma: no cover
    """Rates and normalised P0 at one layer's nodes x0 + shift + i dl: P0 by the
    engine's Gaussian recurrence (relative error < 1e-13, a fifth of the cost of
    an exp per node), the split delta for l0 = 0."""
    if l0 == 0.0:
        _nodes(wkind, wp, ly, l0, x0, shift, dl, r, q, False, 0, 0)  # a built-in well
        return
    for i in range(r.shape[0]):
        r[i] = kernel_rate(wkind, wp, ly, x0 + shift + i * dl)
    _post_hop_recurrence(l0, x0 + shift, dl, q)


@nb.njit(cache=True)
def _start(P, x0, dl, wkind, wp, ly, l0, r0, q0, ybare, hold, Y0):  # pragma: no cover
    """Each layer's rates and P0 at its nodes, bare yield rate and holding rate."""
    for j in range(P.shape[0]):
        _layer_nodes(wkind, wp, ly, l0, x0[j], 0.0, dl, r0[j], q0[j])
        Y0[j], hold[j] = control_law(P[j], r0[j], q0[j], x0[j], dl)
        ybare[j] = Y0[j]


@nb.njit(cache=True)
def _scale(lam, r, hold, Y):  # pragma: no cover - compiled
    """Scale each layer's rates (and so Y and its holding rate) by lam_j."""
    for j in range(r.shape[0]):
        hold[j] *= lam[j]
        Y[j] *= lam[j]
        for i in range(r.shape[1]):
            r[j, i] *= lam[j]


@nb.njit(cache=True)
def _decays(hh, x0, dl, dh, d1, r0, rh, r1, straight, scale, wkind, wp, ly, lamh, lam1):
    """The decays of one layer's nodes to theta = 1/2 and 1: exact along a
    straight path (scaled by the layer's constant factor), else Simpson's."""
    if straight and d1 != 0.0:
        for i in range(r0.shape[0]):
            x = x0 + i * dl
            lamh[i] = (
                scale * hh * kernel_integral(wkind, wp, ly, x, x + dh) / (2.0 * dh)
            )
            lam1[i] = scale * hh * kernel_integral(wkind, wp, ly, x, x + d1) / d1
    else:
        simpson_decays(hh, r0, rh, r1, lamh, lam1)


@nb.njit(cache=True)
def _path_weight(hh, d1, P, r0, r1, q0, q1, Y0, dl, scale):  # pragma: no cover
    """The L1 change of a step's decay and rebirth per unit change of the path's
    end: 0.5 h (sum |r1 - r0| P + Y0 sum |q1 - q0|) dl / |d1| (the rates' change
    along the path, linearised); 1/scale for a path that does not move."""
    if d1 == 0.0:
        return 1.0 / scale
    s = 0.0
    for i in range(P.shape[0]):
        s += abs(r1[i] - r0[i]) * P[i] + Y0 * abs(q1[i] - q0[i])
    return 0.5 * hh * s * dl / abs(d1)


@nb.njit(cache=True)
def _constrain(P, x0, strain, dl, anchor, a, c, b, w, dkind, dp, G, moved):
    """Restore the stress profile (and, with a rate imposed, the wall strain:
    the layers' paths sum to `moved`, the wall's exact increment) by moment-exact
    shifts of the layers."""
    n = P.shape[0]
    m = np.empty(n)
    for j in range(n):
        mass = 0.0
        first = 0.0
        for i in range(P.shape[1]):
            mass += P[j, i]
            first += (x0[j] + i * dl) * P[j, i]
        m[j] = first / mass
    if dkind == KIND_STRESS:
        target = dp[0] / G
        for j in range(n):
            _shift(P[j], x0, strain, j, w[j] * target - m[j], anchor, dl)
        return
    # the profile sigma_j = w_j sigma_i with sum_j a_j delta_j = moved (written
    # about layer 0, so that equal layers are not moved apart)
    m0 = m[0]
    s = moved
    for k in range(n):
        s += a[k] * (m[k] - m0)
    for j in range(n):
        _shift(P[j], x0, strain, j, c[j] * s + b[j] * m0 + (m0 - m[j]), anchor, dl)


@nb.njit(cache=True)
def _shift(Pj, x0, strain, j, delta, anchor, dl):  # pragma: no cover - compiled
    x0[j] += delta
    strain[j] += delta
    x0[j] = relabel(Pj, x0[j], anchor, dl)


@nb.njit(cache=True)
def gap_loop(
    P: np.ndarray,
    x0: np.ndarray,
    strain: np.ndarray,
    anchor: float,
    dl: float,
    t: float,
    t_end: float,
    h: float,
    tol: float,
    h_max: float,
    dkind: int,
    dp: np.ndarray,
    wkind: int,
    wp: np.ndarray,
    ly: float,
    l0: float,
    G: float,
    rate_prev: np.ndarray,
    lam_prev: np.ndarray,
    h_prev: float,
    a: np.ndarray,
    c: np.ndarray,
    b: np.ndarray,
    w: np.ndarray,
    coop: bool,
    lower: np.ndarray,
    diag: np.ndarray,
    upper: np.ndarray,
    walls: np.ndarray,
):  # pragma: no cover - compiled
    """Advance every layer of a gap from t to t_end (see the module docstring).

    Args:
        P: (N, n) the layers' distributions on their nodes x0_j + i dl
        x0, strain: (N,) the layers' node offsets and local strains (updated)
        anchor, dl: the shared cells
        t, t_end, h, tol, h_max: times, the trial step, the step tolerance, the
            largest step
        dkind, dp: the wall's drive (its rate, oscillation or the inner stress)
        wkind, wp, ly, l0, G: the material (compiled well, l_y, l0, modulus)
        rate_prev, lam_prev: (N,) each layer's own part of its rate (its local
            rate less c_j times the wall's) and its activity factor at the start
            of the previous step (their slopes predict the paths; updated)
        h_prev: the previous step
        a, c, b, w: the gap's arrays (:meth:`Gap.arrays`, stress weights)
        coop: whether the cooperativity is on; lower, diag, upper, walls: its
            operator (:func:`~epply_pde.gap.cooperativity.operator`)

    Returns:
        (t, h, steps, rejected, status, h_prev): status 0 on success, 1 or 2 when
        the mass of a layer reached the lower or upper edge, 3 on step underflow
    """
    N, n = P.shape
    out = np.empty((N, n))
    r0 = np.empty((N, n))
    q0 = np.empty((N, n))
    rh = np.empty(n)
    qh = np.empty(n)
    r1 = np.empty(n)
    q1 = np.empty(n)
    lamh = np.empty(n)
    lam1 = np.empty(n)
    ybare, hold, Y0 = np.empty(N), np.empty(N), np.empty(N)
    g0, g1, hold1, ybare1 = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    lam0, lamp1, lamq1 = np.ones(N), np.ones(N), np.ones(N)
    dh, d1, e0, pe = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    straight = np.zeros(N, dtype=np.bool_)
    stress = dkind == KIND_STRESS
    scale = l0 if l0 > 0.0 else ly  # the length a path's error is judged by
    width = min(EDGE_CELLS, max(1, n // 4))
    steps = 0
    rejected = 0
    while t < t_end:
        _start(P, x0, dl, wkind, wp, ly, l0, r0, q0, ybare, hold, Y0)
        if coop:
            activity_factors(ybare, lower, diag, upper, walls, lam0)
            _scale(lam0, r0, hold, Y0)
        local_rates(hold, a, c, b, wall_rate(dkind, dp, t), stress, g0)
        hh = min(h, h_max, t_end - t)
        if dkind == KIND_OSCILLATION:
            hh = min(hh, 2.0 * math.pi / (16.0 * dp[1]))
        last = t + hh >= t_end
        if last:
            hh = t_end - t
        drive_h, drive_1 = 0.0, 0.0
        if not stress:  # the wall's part of every path is exact
            drive_h, drive_1 = path(dkind, dp, t, hh, 0.0, 0.0)
        rate_t = wall_rate(dkind, dp, t)
        for j in range(N):
            e0[j] = g0[j] - c[j] * rate_t  # the layer's own part of its rate
            slope = (e0[j] - rate_prev[j]) / h_prev if h_prev > 0.0 else 0.0
            eh, e1 = path(KIND_STRESS, dp, t, hh, e0[j], slope)
            dh[j] = c[j] * drive_h + eh
            d1[j] = c[j] * drive_1 + e1
            lslope = (lam0[j] - lam_prev[j]) / h_prev if coop and h_prev > 0.0 else 0.0
            lamp1[j] = lam0[j] + hh * lslope
            straight[j] = (
                e0[j] == 0.0 and slope == 0.0 and lslope == 0.0 and dkind == KIND_RATE
            )
        err = 0.0
        neg = False
        for _ in range(2 if stress else 1):
            err = 0.0
            neg = False
            for j in range(N):
                lh = 0.5 * (lam0[j] + lamp1[j])
                _layer_nodes(wkind, wp, ly, l0, x0[j], dh[j], dl, rh, qh)
                _layer_nodes(wkind, wp, ly, l0, x0[j], d1[j], dl, r1, q1)
                for i in range(n):
                    rh[i] *= lh
                    r1[i] *= lamp1[j]
                _decays(hh, x0[j], dl, dh[j], d1[j], r0[j], rh, r1, straight[j],
                        lam0[j], wkind, wp, ly, lamh, lam1)  # fmt: skip
                _, _, e = collocation_step(
                    P[j], r0[j], rh, r1, q0[j], qh, q1, lamh, lam1, Y0[j], hh, dl,
                    out[j],
                )  # fmt: skip
                err = max(err, e)
                neg = neg or negative(out[j])
                y1, hb = control_law(out[j], r1, q1, x0[j] + d1[j], dl)
                pe[j] = _path_weight(hh, d1[j], P[j], r0[j], r1, q0[j], q1, Y0[j],
                                     dl, scale)  # fmt: skip
                ybare1[j] = y1 / lamp1[j]
                hold1[j] = hb / lamp1[j]
            if coop:  # the factors the new states imply, against the predicted
                activity_factors(ybare1, lower, diag, upper, walls, lamq1)
                for j in range(N):
                    err = max(err, 0.5 * hh * abs(lamq1[j] - lamp1[j]) * ybare1[j])
                    hold1[j] *= lamq1[j]
                    lamp1[j] = lamq1[j]
            else:
                for j in range(N):
                    hold1[j] *= lamp1[j]
            local_rates(hold1, a, c, b, wall_rate(dkind, dp, t + hh), stress, g1)
            rate_1 = wall_rate(dkind, dp, t + hh)
            for j in range(N):
                e1 = g1[j] - c[j] * rate_1
                if straight[j] and e1 == 0.0:
                    continue  # the straight path stands
                ndh, nd1 = corrected_path(hh, e0[j], e1)
                ndh += c[j] * drive_h
                nd1 += c[j] * drive_1
                # the path's error: in units of l0 under an imposed stress (as the
                # engine's hold), else by what it changes of the yielded mass
                weight = 1.0 / scale if stress else pe[j]
                err = max(err, abs(nd1 - d1[j]) * weight)
                dh[j], d1[j] = ndh, nd1
                straight[j] = False
        if err > tol or neg:
            rejected += 1
            if neg:
                h = hh * 0.25
            else:
                h = hh * max(0.2, 0.9 * (tol / err) ** (1.0 / 3.0))
            if h < 1e-300:
                return t, h, steps, rejected, 3, h_prev
            continue
        moved = drive_1
        for j in range(N):
            for i in range(n):
                P[j, i] = out[j, i]
            moved -= a[j] * d1[j]
            _shift(P[j], x0, strain, j, d1[j], anchor, dl)
        _constrain(P, x0, strain, dl, anchor, a, c, b, w, dkind, dp, G, moved)
        t = t_end if last else t + hh
        for j in range(N):
            rate_prev[j] = e0[j]
            lam_prev[j] = lam0[j]
        h_prev = hh
        steps += 1
        h = hh * step_factor(err, tol)
        for j in range(N):
            left, right = edge_masses(P[j], width, dl)
            if left > EDGE_MASS:
                return t, h, steps, rejected, 1, h_prev
            if right > EDGE_MASS:
                return t, h, steps, rejected, 2, h_prev
    return t, h, steps, rejected, 0, h_prev


@nb.njit(cache=True)
def layer_state(
    P: np.ndarray,
    x0: np.ndarray,
    dl: float,
    wkind: int,
    wp: np.ndarray,
    ly: float,
    l0: float,
    dkind: int,
    dp: np.ndarray,
    t: float,
    a: np.ndarray,
    c: np.ndarray,
    b: np.ndarray,
    coop: bool,
    lower: np.ndarray,
    diag: np.ndarray,
    upper: np.ndarray,
    walls: np.ndarray,
):  # pragma: no cover - compiled
    """The layers' local rates and yield rates (N,) of a state under a drive:
    the closed form of :func:`~epply_pde.gap.geometry.local_rates` on the rates
    the step starts from (so the recorded rates are those the engine uses)."""
    N, n = P.shape
    r0 = np.empty((N, n))
    q0 = np.empty((N, n))
    ybare, hold, Y = np.empty(N), np.empty(N), np.empty(N)
    _start(P, x0, dl, wkind, wp, ly, l0, r0, q0, ybare, hold, Y)
    if coop:
        lam = np.empty(N)
        activity_factors(ybare, lower, diag, upper, walls, lam)
        _scale(lam, r0, hold, Y)
    rates = np.empty(N)
    local_rates(hold, a, c, b, wall_rate(dkind, dp, t), dkind == KIND_STRESS, rates)
    return rates, Y

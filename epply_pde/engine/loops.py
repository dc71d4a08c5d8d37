"""The compiled time loops: relaxation (nodes at rest) and moving lattices.

:func:`moving_loop` is the compiled twin of the numpy loop
:meth:`~epply_pde.engine.stepper.Engine._moving`. Both call the same compiled
pieces (:mod:`.kernels`: the path, its correction, the collocation step, the
negativity test, the step-size factor, the relabelling, and
:func:`epply_pde.drives.control_law`), so they share their arithmetic; what stays
written twice is the loop itself, vectorised in numpy and scalar here, and how the
rates are evaluated (the well's numpy methods there, its compiled kernel here).
Why keep both: the numpy loop serves plugin wells, which have no compiled
kernel, and the first steps of every run (up to 1000, fewer on a large
lattice: ``stepper.INTERPRETED_WORK``), so that a short step such as the
paper's training never waits ~1.5-2.5 s for this loop to compile; per step it is
only ~0.1 ms slower on ~900 cells (0.33 against 0.25 ms, measured on start-up
runs; ``tests/test_pde.py`` checks that both take the same steps to round-off).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..drives import (
    KIND_OSCILLATION,
    KIND_RATE,
    KIND_STRESS,
    control_law,
    stress_target,
)
from ..wells.builtin import (
    KERNEL_ANALYTIC,
    KERNEL_POWER_LAW,
    KERNEL_TOP_HAT,
    kernel_integral,
    kernel_rate,
)
from ..wells.table import call_integral, call_rate
from .kernels import (
    collocation_step,
    corrected_path,
    delta_split,
    edge_masses,
    fitted_decay,
    negative,
    next_crossing,
    noise_factor,
    noise_step,
    path,
    relabel,
    simpson_decays,
    step_factor,
)

EDGE_MASS = 1e-11  # mass allowed in the outer cells before the domain counts as short
EDGE_CELLS = 16  # the outer cells watched for that mass
PATH_REACH = 0.25
"""A step of a stress hold whose predicted or corrected path moves the nodes by
more than this fraction of the lattice is rejected before its rates are taken
(a very long step's corrector can predict a path far off the lattice, where P0
vanishes on every node)."""


@nb.njit(cache=True)
def relax_loop(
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
    alpha: float,
):  # pragma: no cover
    """Advance frozen nodes (no shear) from t to t_end with adaptive steps
    (collocation; with noise, alpha > 0, the extrapolated Euler step).

    Returns (t, h_next, Y, steps, rejected); P is updated in place.
    """
    n = P.shape[0]
    out = np.empty(n)
    lamh = np.empty(n)
    lam1 = np.empty(n)
    steps = 0
    rejected = 0
    while t < t_end:
        last = False
        hh = h
        if t + hh >= t_end:
            hh = t_end - t
            last = True
        for i in range(n):
            lam1[i] = r[i] * hh
            lamh[i] = 0.5 * lam1[i]
        if alpha > 0.0:
            _, _, err = noise_step(
                P, r, r, r, q, q, q, lamh, lam1, Y, hh, alpha, dl, out
            )
        else:
            _, _, err = collocation_step(
                P, r, r, r, q, q, q, lamh, lam1, Y, hh, dl, out
            )
        neg = negative(out)
        if err <= tol and not neg:
            for i in range(n):
                P[i] = out[i]
            Yn = 0.0
            for i in range(n):
                Yn += r[i] * P[i]
            Y = Yn * dl
            t = t_end if last else t + hh
            steps += 1
            if last:
                break
        else:
            rejected += 1
        if neg:
            fac = 0.25
        elif alpha > 0.0:
            fac = noise_factor(err, tol)
        else:
            fac = step_factor(err, tol)
        h = min(hh * fac, h_max)
        if h < 1e-300:
            break
    return t, h, Y, steps, rejected


GAUSS_RESTART = 32  # nodes between exact values of the Gaussian recurrence


@nb.njit(cache=True)
def _rate(kind, wp, ly, l, fr):  # pragma: no cover - compiled
    """r(l) of the well `kind`; a plugin's analytic form by its callback's
    address `fr` (``wells.table.Analytic``)."""
    if kind == KERNEL_ANALYTIC:
        return call_rate(fr, l / ly, wp.ctypes.data)
    return kernel_rate(kind, wp, ly, l)


@nb.njit(cache=True)
def _integral(kind, wp, ly, la, lb, fi):  # pragma: no cover - compiled
    """The integral of r(l) dl from la to lb (see :func:`_rate`)."""
    if kind == KERNEL_ANALYTIC:
        return ly * call_integral(fi, la / ly, lb / ly, wp.ctypes.data)
    return kernel_integral(kind, wp, ly, la, lb)


@nb.njit(cache=True)
def _nodes(kind, wp, ly, l0, x0, shift, dl, r, q, cell, fr, fi):  # pragma: no cover
    """Rates and normalised P0 at the nodes x0 + i dl + shift (for l0 = 0 the
    split delta, :func:`.kernels.delta_split`); with `cell` (noise) the rates
    averaged over each node's cell."""
    n = r.shape[0]
    z = 0.0
    for i in range(n):
        x = x0 + i * dl + shift
        if cell:
            r[i] = _integral(kind, wp, ly, x - 0.5 * dl, x + 0.5 * dl, fi) / dl
        else:
            r[i] = _rate(kind, wp, ly, x, fr)
        if l0 == 0.0:
            continue
        q[i] = math.exp(-0.5 * (x / l0) ** 2)
        z += q[i]
    if l0 == 0.0:
        delta_split(x0 + shift, dl, n, q)
        return
    z *= dl
    if not z > 0.0:  # the nodes lie where P0 underflows: q = 0, the step fails
        return
    for i in range(n):
        q[i] /= z


@nb.njit(cache=True)
def _post_hop_recurrence(l0, x0, dl, q):  # pragma: no cover - compiled
    """P0 (l0 > 0) normalised at the nodes x0 + i dl, by the Gaussian's ratio from
    node to node, exp(-(x dl + dl^2/2)/l0^2), itself multiplied by
    exp(-dl^2/l0^2) and exact every GAUSS_RESTART nodes: relative error < 1e-13,
    at a fifth of the cost of an exp per node (the top hat's steps are so cheap
    that those exps were a third of them)."""
    n = q.shape[0]
    c = math.exp(-((dl / l0) ** 2))
    z = 0.0
    for s in range(0, n, GAUSS_RESTART):
        x = x0 + s * dl
        g = math.exp(-0.5 * (x / l0) ** 2)
        ratio = math.exp(-(x * dl + 0.5 * dl * dl) / (l0 * l0))
        for i in range(s, min(s + GAUSS_RESTART, n)):
            q[i] = g
            z += g
            g *= ratio
            ratio *= c
    z *= dl
    if not z > 0.0:  # the nodes lie where P0 underflows: q = 0, the step fails
        return
    for i in range(n):
        q[i] /= z


@nb.njit(cache=True)
def moving_loop(
    P: np.ndarray,
    x0: float,
    anchor: float,
    dl: float,
    strain: float,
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
    rate_prev: float,
    h_prev: float,
    jumps: np.ndarray,
    alpha: float,
    fr: int,
    fi: int,
    fit: bool = True,
):  # pragma: no cover - compiled
    """Advance a moving lattice (shear, oscillation or stress hold) to t_end
    (with noise, alpha > 0, by the extrapolated Euler step). `fit`: under shear
    across jumps of r, interpolate the yield with its fitted decay factored out
    (:func:`.kernels.fitted_decay`). `fr`, `fi`: the addresses of a plugin's
    analytic form (``wells.table.Analytic.kernels``; 0 for the other wells).

    The compiled twin of :meth:`Engine._moving`. Returns
    (x0, strain, t, h, steps, rejected, status, rate_prev, h_prev) with status 0 on
    success, 1 or 2 when mass reached the lower or upper edge, 3 on step underflow.
    """
    n = P.shape[0]
    out = np.empty(n)
    r0 = np.empty(n)
    q0 = np.empty(n)
    rh = np.empty(n)
    qh = np.empty(n)
    r1 = np.empty(n)
    q1 = np.empty(n)
    lamh = np.empty(n)
    lam1 = np.empty(n)
    steps = 0
    rejected = 0
    width = min(EDGE_CELLS, max(1, n // 4))
    reach = PATH_REACH * n * dl  # a step whose path goes further is rejected
    # with jumps, steps end where nodes sit on a jump: take the rates there as the
    # limits on the side the nodes move into (start) or come from (end)
    crossing = dkind == KIND_RATE and jumps.shape[0] > 0 and dp[0] != 0.0
    side = 1e-10 * dl * (1.0 if dp[0] > 0 else -1.0) if crossing else 0.0
    scale = l0 if l0 > 0.0 else ly  # the length a stress hold's path is judged by
    cell = alpha > 0.0  # noise: P is a density, its rates are cell averages
    fitted = fit and crossing and not cell
    # the built-in wells with jumps (the top hat, the power law at nu = 0) are
    # constant between them, and the steps end at the jumps: along each node's
    # path its rate is then its start rate
    flat = fitted and (
        wkind == KERNEL_TOP_HAT or (wkind == KERNEL_POWER_LAW and wp[0] == 0.0)
    )
    kappa = 0.0
    while t < t_end:
        if flat and l0 > 0.0:
            for i in range(n):
                r0[i] = _rate(wkind, wp, ly, x0 + i * dl + side, fr)
            _post_hop_recurrence(l0, x0 + side, dl, q0)
        else:
            _nodes(wkind, wp, ly, l0, x0, side, dl, r0, q0, cell, fr, fi)
        Y0, rate0 = control_law(P, r0, q0, x0, dl)
        if dkind == KIND_STRESS:  # a moving target adds its elastic rate
            rate0 += stress_target(dp, t)[1] / G
        if fitted:
            kappa = fitted_decay(P, r0, q0, dl)
        hh = min(h, h_max, t_end - t)
        if dkind == KIND_OSCILLATION:
            hh = min(hh, 2.0 * math.pi / (16.0 * dp[1]))
        elif dkind == KIND_STRESS and dp.shape[0] > 4 and dp[3] > 0.0:
            hh = min(hh, 2.0 * math.pi / (16.0 * dp[3]))
        last = t + hh >= t_end
        if last:
            hh = t_end - t
        if crossing:
            cross = next_crossing(x0, dl, jumps, dp[0]) / abs(dp[0])
            if hh > cross * (1.0 + 1e-12):
                hh = cross
                last = False
        slope = (rate0 - rate_prev) / h_prev if h_prev > 0.0 else 0.0
        dh, d1 = path(dkind, dp, t, hh, rate0, slope)
        err = 0.0
        for _ in range(2 if dkind == KIND_STRESS else 1):
            if not abs(d1) < reach:  # the path leaves the lattice (or is nan)
                err = math.inf
                break
            if flat and l0 > 0.0:  # the rates stay those at the start
                _post_hop_recurrence(l0, x0 + dh, dl, qh)
                _post_hop_recurrence(l0, x0 + d1 - side, dl, q1)
                for i in range(n):
                    rh[i] = r0[i]
                    r1[i] = r0[i]
            else:
                _nodes(wkind, wp, ly, l0, x0, dh, dl, rh, qh, cell, fr, fi)
                _nodes(wkind, wp, ly, l0, x0, d1 - side, dl, r1, q1, cell, fr, fi)
            if flat:
                for i in range(n):
                    lamh[i] = 0.5 * hh * r0[i]
                    lam1[i] = hh * r0[i]
            elif dkind == KIND_RATE and d1 != 0.0 and not cell:  # exact along lines
                for i in range(n):
                    x = x0 + i * dl
                    lamh[i] = hh * _integral(wkind, wp, ly, x, x + dh, fi) / (2.0 * dh)
                    lam1[i] = hh * _integral(wkind, wp, ly, x, x + d1, fi) / d1
            else:
                simpson_decays(hh, r0, rh, r1, lamh, lam1)
            if alpha > 0.0:
                _, _, err = noise_step(
                    P, r0, rh, r1, q0, qh, q1, lamh, lam1, Y0, hh, alpha, dl, out
                )
            else:
                _, _, err = collocation_step(
                    P, r0, rh, r1, q0, qh, q1, lamh, lam1, Y0, hh, dl, out, kappa
                )
            if dkind != KIND_STRESS or err == math.inf:
                break
            # correct the path with the end rate the collocation solution implies
            _, g1 = control_law(out, r1, q1, x0 + d1, dl)
            g1 += stress_target(dp, t + hh)[1] / G
            new_dh, new_d1 = corrected_path(hh, rate0, g1)
            err = max(err, abs(new_d1 - d1) / scale)
            dh, d1 = new_dh, new_d1
        neg = negative(out)
        if not err <= tol or neg:  # (a nan error is a rejection too)
            rejected += 1
            if neg:
                h = hh * 0.25
            elif alpha > 0.0:
                h = hh * noise_factor(err, tol)
            else:
                h = hh * max(0.2, 0.9 * (tol / err) ** (1.0 / 3.0))
            if h < 1e-300:
                return x0, strain, t, h, steps, rejected, 3, rate_prev, h_prev
            continue
        for i in range(n):
            P[i] = out[i]
        t = t_end if last else t + hh
        x0 += d1
        strain += d1
        x0 = relabel(P, x0, anchor, dl)
        if dkind == KIND_STRESS:  # exact elastic correction of the drift
            mass = 0.0
            first = 0.0
            for i in range(n):
                mass += P[i]
                first += (x0 + i * dl) * P[i]
            delta = stress_target(dp, t)[0] / G - first / mass
            x0 += delta
            strain += delta
            x0 = relabel(P, x0, anchor, dl)
        rate_prev = rate0
        h_prev = hh
        steps += 1
        h = hh * (noise_factor(err, tol) if alpha > 0.0 else step_factor(err, tol))
        left, right = edge_masses(P, width, dl)
        if left > EDGE_MASS:
            return x0, strain, t, h, steps, rejected, 1, rate_prev, h_prev
        if right > EDGE_MASS:
            return x0, strain, t, h, steps, rejected, 2, rate_prev, h_prev
    return x0, strain, t, h, steps, rejected, 0, rate_prev, h_prev

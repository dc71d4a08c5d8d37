r"""The exact-advection engine behind the package's own solvers.

The distribution is carried on a lattice of material points that moves with the
material: under a strain increment :math:`\Delta` every node moves by :math:`\Delta`,
which is the exact solution of the advection term, for any :math:`\Delta`, sub-grid
ones included. Whenever the lattice has drifted by a whole cell it is relabelled
(an exact permutation), so it stays on the py-pde grid's cells up to a fractional
offset. In the moving frame each node obeys the ODE

.. math::
    \dot P_i = -r(x_i(t))P_i + p_{0,i}(t)\,Y(t), \qquad
    Y = \sum_i r(x_i)P_i\,\Delta\ell,

coupled only through the scalar :math:`Y`. One step of length :math:`h` solves it by
*exponential collocation*: the decay :math:`e^{-\Lambda_i}` along each node's path is
exact (:math:`\Lambda_i = \int r\,dt`, closed form for linear motion), the rebirth
source :math:`p_{0,i}Y` is interpolated quadratically in time through the nodes
:math:`\theta = 0, 1/2, 1` (Lobatto IIIA), and the two unknown yield rates
:math:`Y_{1/2}, Y_1` follow from a 2x2 linear solve (the rebirth term is rank one).
Stiff decay (large r at the domain edges) therefore never limits the step. A
trapezoidal companion gives the error estimate for step-size control, which lets
relaxation take geometrically growing steps: cost grows like :math:`\log t`.
Total mass is restored to round-off after every step by rescaling the reborn part.
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np

from .drives import KIND_OSCILLATION, KIND_RATE, KIND_STRESS
from .model import EPPLY
from .wells.builtin import kernel_integral, kernel_rate

EDGE_MASS = 1e-11  # mass allowed in the outer cells before the domain counts as short
EDGE_CELLS = 16  # the outer cells watched for that mass
ACTIVE = 1e-30  # cells below this fraction of the largest P (and P0) are inactive
NEGATIVE = 1e-13  # a step is rejected if P < -NEGATIVE * max|P| (beyond round-off)
ORDER = {"relax": 4, "shear": 4, "hold": 3, "oscillation": 3}
"""Measured global orders in the step size (``tests/test_pde.py::test_engine_order``):
exponential collocation is fourth order when the node paths are known exactly
(relaxation, constant shear); the predicted path of a stress hold and the
quadrature of the decay along an oscillating path make those third order."""
SERIES_SWITCH = 0.5  # below this decay the moments are summed as a Taylor series
INTERPRETED_STEPS = 1000
"""A moving step runs its first steps in the numpy loop, the rest compiled. The two
loops take the same steps to round-off (``tests/test_pde.py``). Compiling the moving
loop costs ~1.5-2.5 s once per fresh install (then the disk cache loads it in
milliseconds); per step it saves only ~0.1 ms on ~900 cells (0.25 against 0.33 ms,
measured on start-up runs here), since both call the same compiled collocation step.
Short steps, like the paper's training, thus never wait for the compiler."""


class DomainError(RuntimeError):
    """The distribution reached the edge of the grid: widen the domain."""

    def __init__(self, side: str, mass: float, position: float):
        self.side, self.mass, self.position = side, mass, position
        super().__init__(
            f"the distribution reached the {side} edge of the grid (mass {mass:.2g} "
            f"near l={position:.4g}); widen the domain, e.g. with a larger "
            "`strain_range` or explicit `bounds`"
        )


# ------------------------------------------------------------------ compiled maths


@nb.njit(cache=True)
def _moments(a):  # pragma: no cover - compiled
    """mu_m(a) = int_0^1 exp(-a (1 - u)) u^m du for m = 0, 1, 2, and exp(-a)."""
    e = math.exp(-a)
    if a > SERIES_SWITCH:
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


# Small helpers are written out in the loops below rather than as functions of their
# own: each compiled function costs ~0.05-0.1 s of numba compilation on a cold cache,
# which the first run of a fresh install pays.


@nb.njit(cache=True)
def collocation_step(P, r0, rh, r1, q0, qh, q1, lamh, lam1, Y0, h, dl, out):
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
    for i in range(n):
        m0, m1, m2, eh = _moments(lamh[i])
        wh0 = 0.5 * (m0 - 1.5 * m1 + 0.5 * m2)
        whh = 0.5 * (2.0 * m1 - m2)
        wh1 = 0.5 * (-0.5 * m1 + 0.5 * m2)
        z = lam1[i] - 2.0 * lamh[i]
        ch1 = math.exp(30.0 if z > 30.0 else (-30.0 if z < -30.0 else z))
        m0, m1, m2, e1 = _moments(lam1[i])
        w10 = m0 - 3.0 * m1 + 2.0 * m2
        w1h = 4.0 * m1 - 4.0 * m2
        w11 = -m1 + 2.0 * m2
        z = lamh[i] - 0.5 * lam1[i]
        c1h = math.exp(30.0 if z > 30.0 else (-30.0 if z < -30.0 else z))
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
        tbase[i] = h * (m0 - m1) * q0[i] * Y0
        tend[i] = h * m1 * q1[i]
        e1s[i] = e1
    det = (1.0 - a11) * (1.0 - a22) - a12 * a21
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
    for i in range(n):
        out[i] = e1s[i] * P[i] + scale * out[i]
    return yh, y1, err * dl


@nb.njit(cache=True)
def relax_loop(P, r, q, Y, t, t_end, h, tol, h_max, dl):  # pragma: no cover
    """Advance frozen nodes (no shear) from t to t_end with adaptive steps.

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
        _, _, err = collocation_step(P, r, r, r, q, q, q, lamh, lam1, Y, hh, dl, out)
        ok = err <= tol
        # negative beyond round-off (relative to max |P|) rejects the step
        top = 0.0
        low = 0.0
        for i in range(n):
            v = out[i]
            if v > top:
                top = v
            elif v < low:
                low = v
        neg = low < -NEGATIVE * max(top, -low)
        if ok and not neg:
            for i in range(n):
                P[i] = out[i]
            Yn = 0.0
            for i in range(n):
                Yn += r[i] * P[i]
            Y = Yn * dl
            t = t_end if last else t + hh
            steps += 1
        else:
            rejected += 1
        fac = (
            4.0 if err <= 0.0 else min(4.0, max(0.2, 0.9 * (tol / err) ** (1.0 / 3.0)))
        )
        if neg:
            fac = 0.25
        if ok and not neg and last:
            break
        h = min(hh * fac, h_max)
        if h < 1e-300:
            break
    return t, h, Y, steps, rejected


@nb.njit(cache=True)
def _relabel(P, x0, anchor, dl):  # pragma: no cover - compiled
    """Relabel the nodes so that x0 stays within dl/2 of anchor (in place).

    Mass that would leave the grid is kept in the outermost cell. Written with plain
    loops: numba compiles ``round`` and array methods here ten times slower.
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
def _nodes(kind, wp, ly, l0, x0, shift, dl, r, q):  # pragma: no cover - compiled
    """Rates and normalised P0 at the nodes x0 + i dl + shift."""
    n = r.shape[0]
    z = 0.0
    for i in range(n):
        x = x0 + i * dl + shift
        r[i] = kernel_rate(kind, wp, ly, x)
        q[i] = math.exp(-0.5 * (x / l0) ** 2)
        z += q[i]
    z *= dl
    for i in range(n):
        q[i] /= z


@nb.njit(cache=True)
def next_crossing(x0, dl, jumps, direction):  # pragma: no cover - compiled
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
def _hold_rate_nodes(P, x0, dl, r, q):  # pragma: no cover - compiled
    n = P.shape[0]
    Y = 0.0
    for i in range(n):
        Y += r[i] * P[i]
    num = 0.0
    mass = 0.0
    for i in range(n):
        x = x0 + i * dl
        num += x * (r[i] * P[i] - Y * q[i])
        mass += P[i]
    return num / mass


@nb.njit(cache=True)
def moving_loop(
    P,
    x0,
    anchor,
    dl,
    strain,
    t,
    t_end,
    h,
    tol,
    h_max,
    dkind,
    dp,
    wkind,
    wp,
    ly,
    l0,
    G,
    rate_prev,
    h_prev,
    jumps,
):  # pragma: no cover - compiled
    """Advance a moving lattice (shear, oscillation or stress hold) to t_end.

    The compiled twin of :meth:`Engine._moving`, for the built-in wells. Returns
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
    target = dp[0] / G
    steps = 0
    rejected = 0
    width = min(EDGE_CELLS, max(1, n // 4))
    # with jumps, steps end where nodes sit on a jump: take the rates there as the
    # limits on the side the nodes move into (start) or come from (end)
    side = 0.0
    if dkind == KIND_RATE and jumps.shape[0] > 0 and dp[0] != 0.0:
        side = 1e-10 * dl * (1.0 if dp[0] > 0 else -1.0)
    while t < t_end:
        _nodes(wkind, wp, ly, l0, x0, side, dl, r0, q0)
        Y0 = 0.0
        for i in range(n):
            Y0 += r0[i] * P[i]
        Y0 *= dl
        rate0 = _hold_rate_nodes(P, x0, dl, r0, q0)
        hh = min(h, h_max, t_end - t)
        if dkind == KIND_OSCILLATION:
            hh = min(hh, 2.0 * math.pi / (16.0 * dp[1]))
        last = t + hh >= t_end
        if last:
            hh = t_end - t
        if dkind == KIND_RATE and jumps.shape[0] > 0 and dp[0] != 0.0:
            cross = next_crossing(x0, dl, jumps, dp[0]) / abs(dp[0])
            if hh > cross * (1.0 + 1e-12):
                hh = cross
                last = False
        linear = dkind == KIND_RATE
        if dkind == KIND_RATE:
            dh = dp[0] * hh * 0.5
            d1 = dp[0] * hh
        elif dkind == KIND_OSCILLATION:
            a, w, ph = dp[0], dp[1], dp[2]
            dh = a * (math.sin(w * (t + 0.5 * hh) + ph) - math.sin(w * t + ph))
            d1 = a * (math.sin(w * (t + hh) + ph) - math.sin(w * t + ph))
        else:
            slope = 0.0
            if h_prev > 0.0:
                slope = (rate0 - rate_prev) / h_prev
            dh = hh * (0.5 * rate0 + 0.125 * slope * hh)
            d1 = hh * (rate0 + 0.5 * slope * hh)
        passes = 2 if dkind == KIND_STRESS else 1
        err = 0.0
        for _ in range(passes):
            _nodes(wkind, wp, ly, l0, x0, dh, dl, rh, qh)
            _nodes(wkind, wp, ly, l0, x0, d1 - side, dl, r1, q1)
            for i in range(n):
                x = x0 + i * dl
                if linear and d1 != 0.0:
                    lamh[i] = (
                        hh * kernel_integral(wkind, wp, ly, x, x + dh) / (2.0 * dh)
                    )
                    lam1[i] = hh * kernel_integral(wkind, wp, ly, x, x + d1) / d1
                else:
                    lamh[i] = max(hh * (5.0 * r0[i] + 8.0 * rh[i] - r1[i]) / 24.0, 0.0)
                    lam1[i] = hh * (r0[i] + 4.0 * rh[i] + r1[i]) / 6.0
            _, _, err = collocation_step(
                P, r0, rh, r1, q0, qh, q1, lamh, lam1, Y0, hh, dl, out
            )
            if dkind != KIND_STRESS:
                break
            g1 = _hold_rate_nodes(out, x0 + d1, dl, r1, q1)
            gh = 0.5 * (rate0 + g1)
            new_dh = hh * (5.0 * rate0 + 8.0 * gh - g1) / 24.0
            new_d1 = hh * (rate0 + 4.0 * gh + g1) / 6.0
            err = max(err, abs(new_d1 - d1) / l0)
            dh, d1 = new_dh, new_d1
        # negative beyond round-off (relative to max |P|) rejects the step
        top = 0.0
        low = 0.0
        for i in range(n):
            v = out[i]
            if v > top:
                top = v
            elif v < low:
                low = v
        neg = low < -NEGATIVE * max(top, -low)
        if err > tol or neg:
            rejected += 1
            if neg:
                h = hh * 0.25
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
        x0 = _relabel(P, x0, anchor, dl)
        if dkind == KIND_STRESS:
            mass = 0.0
            first = 0.0
            for i in range(n):
                mass += P[i]
                first += (x0 + i * dl) * P[i]
            delta = target - first / mass
            x0 += delta
            strain += delta
            x0 = _relabel(P, x0, anchor, dl)
        rate_prev = rate0
        h_prev = hh
        steps += 1
        if err <= 0.0:
            fac = 4.0
        else:
            fac = min(4.0, max(0.2, 0.9 * (tol / err) ** (1.0 / 3.0)))
        h = hh * fac
        left = 0.0
        right = 0.0
        for i in range(width):
            left += P[i]
            right += P[n - 1 - i]
        if left * dl > EDGE_MASS:
            return x0, strain, t, h, steps, rejected, 1, rate_prev, h_prev
        if right * dl > EDGE_MASS:
            return x0, strain, t, h, steps, rejected, 2, rate_prev, h_prev
    return x0, strain, t, h, steps, rejected, 0, rate_prev, h_prev


# ------------------------------------------------------------------------- lattice


@dataclasses.dataclass
class Lattice:
    """The working state: P on material nodes x0 + i*dl, with their history.

    Attributes:
        P: the distribution on the nodes (normalised so that sum(P)*dl = 1)
        x0: the position of node 0; it stays within dl/2 of `anchor`
        dl: the node spacing
        anchor: the cell-0 centre of the py-pde grid the lattice lives on
        strain: the macroscopic strain accumulated so far
        t: the time
    """

    P: np.ndarray
    x0: float
    dl: float
    anchor: float
    strain: float = 0.0
    t: float = 0.0

    @property
    def x(self) -> np.ndarray:
        return self.x0 + self.dl * np.arange(len(self.P))

    def copy(self) -> Lattice:
        return dataclasses.replace(self, P=self.P.copy())

    def shift(self, delta: float) -> None:
        """Move every node by `delta` (an exact strain step) and relabel if needed."""
        self.x0 += delta
        self.strain += delta
        k = int(round((self.x0 - self.anchor) / self.dl))
        if k == 0:
            return
        n = len(self.P)
        P = self.P
        new = np.zeros_like(P)
        if k > 0:
            if k < n:
                new[k:] = P[: n - k]
                new[-1] += P[n - k :].sum()
            else:
                new[-1] = P.sum()
        else:
            k2 = -k
            if k2 < n:
                new[: n - k2] = P[k2:]
                new[0] += P[:k2].sum()
            else:
                new[0] = P.sum()
        self.P = new
        self.x0 -= k * self.dl

    def check_edges(self, width: int = EDGE_CELLS) -> None:
        """Raise :class:`DomainError` if mass has reached the outer cells."""
        n = len(self.P)
        w = min(width, max(1, n // 4))
        left = self.P[:w].sum() * self.dl
        right = self.P[-w:].sum() * self.dl
        if left > EDGE_MASS:
            raise DomainError("lower", left, self.x0)
        if right > EDGE_MASS:
            raise DomainError("upper", right, self.x0 + (n - 1) * self.dl)

    def on_grid(self) -> np.ndarray:
        """P interpolated onto the py-pde cells (anchor + i*dl), linearly.

        Linear interpolation keeps P >= 0 and preserves the mass and the first moment
        (the stress) exactly; it is used only to report states, never fed back.
        """
        f = (self.x0 - self.anchor) / self.dl  # fractional offset in cells
        if f == 0.0:
            return self.P.copy()
        P = self.P
        out = np.empty_like(P)
        if f > 0:  # node i sits right of cell i: cell i takes from nodes i-1, i
            out[1:] = (1.0 - f) * P[1:] + f * P[:-1]
            out[0] = (1.0 - f) * P[0]
            out[-1] += f * P[-1]
        else:
            g = -f
            out[:-1] = (1.0 - g) * P[:-1] + g * P[1:]
            out[-1] = (1.0 - g) * P[-1]
            out[0] += g * P[0]
        return out


def node_arrays(model: EPPLY, x: np.ndarray, dl: float):
    """Rates and P0 (normalised on the nodes) at positions `x`."""
    return model.rate(x), model.post_hop_on(x, dl)


def yield_rate(model: EPPLY, lat: Lattice) -> float:
    return float((model.rate(lat.x) * lat.P).sum() * lat.dl)


def stress(model: EPPLY, lat: Lattice) -> float:
    return float(model.modulus * (lat.x * lat.P).sum() * lat.dl)


# ------------------------------------------------------------------- the stepper


@dataclasses.dataclass
class Controls:
    """Tolerances of the engine.

    Attributes:
        rtol: the tolerance on the L1 error of P per step (P has unit mass)
        h_max: the largest step
        h_first: the first trial step
    """

    rtol: float = 1e-6
    h_max: float = math.inf
    h_first: float = 1e-9


class Engine:
    """Advance a :class:`Lattice` under one drive of a model.

    Args:
        model: the material
        drive: the drive (rate, oscillation or stress hold)
        controls: the tolerances
    """

    def __init__(self, model: EPPLY, drive, controls: Controls | None = None):
        self.model = model
        self.drive = drive
        self.controls = controls or Controls()
        self.h = self.controls.h_first
        self.steps = 0
        self.rejected = 0
        self._rate_prev = None
        self._h_prev = 0.0
        # True: the compiled loop once `interpreted_steps` steps are done;
        # False: the numpy reference loop throughout (plugin wells always run it)
        self.compiled = True
        self.interpreted_steps = INTERPRETED_STEPS

    def _jumps(self) -> np.ndarray:
        """Positions (in l) where the rate jumps."""
        return np.array([j * self.model.l_y for j in self.model.well.jumps], float)

    # the rate observables at the current state
    def observables(self, lat: Lattice) -> dict[str, float]:
        x = lat.x
        r, q = node_arrays(self.model, x, lat.dl)
        P = lat.P
        dl = lat.dl
        Y = float((r * P).sum() * dl)
        if self.drive.kind == KIND_STRESS:
            mass = P.sum() * dl
            gdot = ((x * r * P).sum() - Y * (x * q).sum()) * dl / mass
        else:
            gdot = self.drive.shear_rate(lat.t)
        return {
            "time": lat.t,
            "strain": lat.strain,
            "stress": float(self.model.modulus * (x * P).sum() * dl),
            "shear_rate": float(gdot),
            "yield_rate": Y,
            "mass": float(P.sum() * dl),
        }

    def advance(self, lat: Lattice, t_end: float) -> None:
        """Advance `lat` in place to `t_end`."""
        if t_end <= lat.t:
            return
        d = self.drive
        if d.kind == KIND_RATE and d.rate == 0.0:
            self._relax(lat, t_end)
        elif self.model.well.kernel_id is not None and self.compiled:
            if self.steps < self.interpreted_steps:
                self._moving(lat, t_end, max_steps=self.interpreted_steps)
            if lat.t < t_end:
                self._moving_compiled(lat, t_end)
        else:
            self._moving(lat, t_end)
        lat.check_edges()

    def _moving_compiled(self, lat: Lattice, t_end: float) -> None:
        m, d, ctl = self.model, self.drive, self.controls
        h_prev = self._h_prev
        rate_prev = self._rate_prev if self._rate_prev is not None else 0.0
        out = moving_loop(
            lat.P, lat.x0, lat.anchor, lat.dl, lat.strain, lat.t, t_end, self.h,
            ctl.rtol, ctl.h_max, d.kind, d.params, m.well.kernel_id, m.well.params,
            m.l_y, m.l0, m.modulus, rate_prev, h_prev, self._jumps(),
        )  # fmt: skip
        x0, strain, t, h, steps, rej, status, rate_prev, h_prev = out
        lat.x0, lat.strain, lat.t = x0, strain, t
        self.h, self._rate_prev, self._h_prev = h, rate_prev, h_prev
        self.steps += steps
        self.rejected += rej
        if status == 3:
            msg = "the step size underflowed; the state is not resolvable"
            raise FloatingPointError(msg)
        if status in (1, 2):
            lat.check_edges()

    def _relax(self, lat: Lattice, t_end: float) -> None:
        r, q = node_arrays(self.model, lat.x, lat.dl)
        dl = lat.dl
        P = lat.P.copy()
        # at zero rate nothing moves: cells holding neither P nor reborn mass stay
        # (numerically) empty, so the loop runs over the active window only
        live = np.nonzero((P > ACTIVE * P.max()) | (q > ACTIVE * q.max()))[0]
        lo, hi = (live[0], live[-1] + 1) if live.size else (0, len(P))
        window = P[lo:hi]
        Y = float((r[lo:hi] * window).sum() * dl)
        ctl = self.controls
        _, h, _, steps, rej = relax_loop(
            window, r[lo:hi], q[lo:hi], Y, lat.t, t_end, self.h, ctl.rtol, ctl.h_max, dl
        )
        lat.P = P
        lat.t = t_end
        self.h = h
        self.steps += steps
        self.rejected += rej

    def _strain_increments(self, lat, h, rate0, rate_prev, h_prev):
        """Strain at theta = 1/2 and 1 of a step, and whether it is linear in time."""
        d = self.drive
        if d.kind == KIND_RATE:
            return d.rate * h * 0.5, d.rate * h, True
        if d.kind == KIND_OSCILLATION:
            return d.strain(lat.t, lat.t + 0.5 * h), d.strain(lat.t, lat.t + h), False
        # stress hold: predict with a linear extrapolation of the rate
        slope = (
            0.0 if rate_prev is None or h_prev <= 0 else (rate0 - rate_prev) / h_prev
        )
        dh = h * (0.5 * rate0 + 0.125 * slope * h)
        d1 = h * (rate0 + 0.5 * slope * h)
        return dh, d1, False

    def _moving(self, lat: Lattice, t_end: float, max_steps=math.inf) -> None:
        """The numpy loop: to `t_end`, or until this engine has taken `max_steps`."""
        model, d, ctl = self.model, self.drive, self.controls
        dl = lat.dl
        n = len(lat.P)
        out = np.empty(n)
        h_prev = self._h_prev
        rate_prev = self._rate_prev
        target = d.params[0] / model.modulus if d.kind == KIND_STRESS else 0.0
        jumps = self._jumps()
        side = 0.0
        if d.kind == KIND_RATE and jumps.size and d.rate != 0.0:
            side = 1e-10 * dl * math.copysign(1.0, d.rate)  # one-sided rates, see loop
        while lat.t < t_end and self.steps < max_steps:
            x = lat.x
            r0, q0 = node_arrays(model, x + side, dl)
            Y0 = float((r0 * lat.P).sum() * dl)
            mass = lat.P.sum() * dl
            rate0 = ((x * r0 * lat.P).sum() - Y0 * (x * q0).sum()) * dl / mass
            h = min(self.h, ctl.h_max, t_end - lat.t)
            if d.kind == KIND_OSCILLATION:
                h = min(h, 2 * math.pi / (16 * d.omega))
            last = lat.t + h >= t_end
            if last:
                h = t_end - lat.t
            if d.kind == KIND_RATE and jumps.size and d.rate != 0.0:
                cross = next_crossing.py_func(lat.x0, dl, jumps, d.rate) / abs(d.rate)
                if h > cross * (1.0 + 1e-12):
                    h, last = cross, False
            dh, d1, linear = self._strain_increments(lat, h, rate0, rate_prev, h_prev)
            for _ in range(2 if d.kind == KIND_STRESS else 1):
                xh, x1 = x + dh, x + d1
                rh, qh = node_arrays(model, xh, dl)
                r1, q1 = node_arrays(model, x1 - side, dl)
                if linear and d1 != 0.0:
                    lamh = (
                        h * model.rate_integral(x, xh) / (2 * dh) if dh else h * r0 / 2
                    )
                    lam1 = h * model.rate_integral(x, x1) / d1
                else:
                    lamh = np.maximum(h * (5 * r0 + 8 * rh - r1) / 24, 0.0)
                    lam1 = h * (r0 + 4 * rh + r1) / 6
                _, y1, err = collocation_step(
                    lat.P, r0, rh, r1, q0, qh, q1, lamh, lam1, Y0, h, dl, out
                )
                if d.kind != KIND_STRESS:
                    break
                # correct the path with the end rate the collocation solution implies
                mass1 = out.sum() * dl
                g1 = ((x1 * r1 * out).sum() - y1 * (x1 * q1).sum()) * dl / mass1
                gh = 0.5 * (rate0 + g1)
                new_dh = h * (5 * rate0 + 8 * gh - g1) / 24
                new_d1 = h * (rate0 + 4 * gh + g1) / 6
                err = max(err, abs(new_d1 - d1) / max(model.l0, 1e-300))
                dh, d1 = new_dh, new_d1
            neg = np.any(out < -NEGATIVE * np.abs(out).max())
            if err > ctl.rtol or neg:
                self.rejected += 1
                self.h = h * (
                    0.25 if neg else max(0.2, 0.9 * (ctl.rtol / err) ** (1 / 3))
                )
                if self.h < 1e-300:
                    msg = "the step size underflowed; the state is not resolvable"
                    raise FloatingPointError(msg)
                continue
            # accept: move the lattice along the path and take the new state
            lat.P = out.copy()
            lat.t = t_end if last else lat.t + h
            lat.shift(d1)
            if d.kind == KIND_STRESS:
                delta = target - (lat.x * lat.P).sum() * dl / (lat.P.sum() * dl)
                lat.shift(delta)  # exact elastic correction of the drift
            rate_prev, h_prev = rate0, h
            self.steps += 1
            fac = (
                4.0
                if err <= 0
                else min(4.0, max(0.2, 0.9 * (ctl.rtol / err) ** (1 / 3)))
            )
            self.h = h * fac
            lat.check_edges()
        self._rate_prev, self._h_prev = rate_prev, h_prev

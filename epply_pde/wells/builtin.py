"""The built-in wells: power law [Owens 2025, eq. 2], top hat and smoothed top hat.

Each well is a frozen dataclass of its shape parameters, registered by name. Each has
a vectorised numpy :meth:`rate`, an exact, cancellation-free :meth:`integral` and a
numba kernel with the same formula (:func:`kernel_rate` by its ``kernel_id``),
cached on disk.
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np

from .base import Well, check_parameter
from .registry import register_well
from .table import (
    Analytic,
    Tabulated,
    kernel_table_integral,
    kernel_table_rate,
    table_integral_array,
    table_rate_array,
)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

# the ranges the package computes correctly, and tests (tests/test_ranges.py)
NU_MAX = 50.0
RATE_SCALE = (1e-6, 1e6)  # tau of the top hat and smoothed well, model time
EPS_MAX = 1e6
WIDTH_RANGE = (1e-4, 10.0)
_NU_WHY = (
    "a flow index n = 1/(1 + nu) >= 0.02, and (|x| - 1)^nu stays representable "
    "over the grids; a steeper well is a top hat"
)
_EPS_WHY = "a background fluidity faster than 1e6 per model time; rescale tau0"
_TAU_WHY = "rescale the model time (tau0) so that tau is near 1"


def _eps(value) -> float:
    return check_parameter("eps", value, maximum=EPS_MAX, why=_EPS_WHY)


def _tau(value) -> float:
    lo, hi = RATE_SCALE
    return check_parameter("tau", value, minimum=lo, maximum=hi, why=_TAU_WHY)


# --------------------------------------------------------------------------- kernels


@nb.njit(cache=True)
def _power_law_kernel(x, p):  # pragma: no cover - compiled
    nu, eps = p[0], p[1]
    ax = abs(x)
    if ax <= 1.0:
        return eps
    return eps + (ax - 1.0) ** nu


@nb.njit(cache=True)
def _top_hat_kernel(x, p):  # pragma: no cover - compiled
    tau, eps = p[0], p[1]
    if abs(x) <= 1.0:
        return eps
    return eps + 1.0 / tau


@nb.njit(cache=True)
def _smoothed_kernel(x, p):  # pragma: no cover - compiled
    width, tau, eps = p[0], p[1], p[2]
    z = (abs(x) - 1.0) / width
    return eps + 0.5 * (1.0 + math.tanh(z)) / tau


def _power(x, m):
    """x**m, by multiplication for small integer m, as the kernels (_pow) do."""
    k = int(m)
    if k == m and 0 <= k <= 8:
        out = np.ones_like(x)
        for _ in range(k):
            out = out * x
        return out
    return x**m


def _same_side_power_integral(u, v, m):
    """Return (v**m - u**m)/m for 0 <= u, v without cancellation when u ~ v
    (the formula of the kernel _power_piece)."""
    out = np.array((_power(v, m) - _power(u, m)) / m, dtype=float)  # 0-d too
    close = (u > 0) & (np.abs(v - u) < 0.5 * u)
    if np.any(close):
        uc, vc = u[close], v[close]
        out[close] = _power(uc, m) * np.expm1(m * np.log1p((vc - uc) / uc)) / m
    return out


def _outer_length(a, b):
    """Return the lengths of [a, b] (a <= b) that lie outside [-1, 1]."""
    right = np.maximum(0.0, b - np.maximum(a, 1.0))
    left = np.maximum(0.0, np.minimum(b, -1.0) - a)
    return right + left


def _ordered(a, b):
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    return np.minimum(a, b), np.maximum(a, b), np.where(b >= a, 1.0, -1.0)


# ----------------------------------------------------------------------------- wells


@register_well("power_law")
@dataclasses.dataclass(frozen=True)
class PowerLaw(Well):
    r"""The EP-PLY power-law well [Owens 2025, eq. 2].

    .. math::
        r(x) = \varepsilon + \begin{cases} (|x| - 1)^\nu & |x| > 1 \\
        0 & |x| \le 1 \end{cases}, \qquad x = \ell/\ell_y

    Args:
        nu (float): the well incline :math:`\nu \ge 0`; ``nu=0`` is a top hat of rate 1
        eps (float): the background fluidity :math:`\varepsilon \ge 0`
    """

    nu: float = 2.0
    eps: float = 0.0

    def __post_init__(self):
        nu = check_parameter("nu", self.nu, maximum=NU_MAX, why=_NU_WHY)
        object.__setattr__(self, "nu", nu)
        object.__setattr__(self, "eps", _eps(self.eps))

    def rate(self, x: ArrayLike):
        """r(x) at reduced strains `x` (vectorised)."""
        ax = np.abs(np.asarray(x, float))
        outer = np.maximum(ax - 1.0, 0.0)
        if self.nu == 0:
            shape = (ax > 1.0).astype(float)
        else:
            shape = outer**self.nu
        return self.eps + shape

    def integral(self, a: ArrayLike, b: ArrayLike):
        """The integral of r from `a` to `b` (reduced strain; vectorised, signed). In
        closed form."""
        lo, hi, sign = _ordered(a, b)
        m = self.nu + 1.0
        total = self.eps * (hi - lo)
        # right branch, x > 1
        u, v = np.maximum(lo - 1.0, 0.0), np.maximum(hi - 1.0, 0.0)
        total = total + _same_side_power_integral(u, v, m)
        # left branch, x < -1, mirrored
        u, v = np.maximum(-hi - 1.0, 0.0), np.maximum(-lo - 1.0, 0.0)
        total = total + _same_side_power_integral(u, v, m)
        return sign * total

    @property
    def jumps(self):
        """(-1, 1) for nu = 0 (r jumps at the edges), else ()."""
        return (-1.0, 1.0) if self.nu == 0 else ()

    def derivative(self, x: ArrayLike):
        """dr/dx at reduced strains `x` (vectorised). In closed form."""
        x = np.asarray(x, float)
        ax = np.abs(x)
        if self.nu == 0:
            return np.zeros_like(x)
        outer = ax > 1.0
        d = np.zeros_like(x)
        d[outer] = np.sign(x[outer]) * self.nu * (ax[outer] - 1.0) ** (self.nu - 1.0)
        return d


@register_well("top_hat")
@dataclasses.dataclass(frozen=True)
class TopHat(Well):
    r"""The top-hat well of classical elastoplastic models (Hebraud-Lequeux at alpha=0).

    .. math::
        r(x) = \varepsilon + \begin{cases} 1/\tau & |x| > 1 \\ 0 & |x| \le 1
        \end{cases}

    Args:
        tau (float): the yielding time outside the well, :math:`\tau > 0`
        eps (float): the background fluidity :math:`\varepsilon \ge 0`
    """

    tau: float = 1.0
    eps: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "tau", _tau(self.tau))
        object.__setattr__(self, "eps", _eps(self.eps))

    def rate(self, x: ArrayLike):
        """r(x) at reduced strains `x` (vectorised)."""
        ax = np.abs(np.asarray(x, float))
        return self.eps + (ax > 1.0) / self.tau

    @property
    def jumps(self):
        """(-1, 1): r jumps at the edges."""
        return (-1.0, 1.0)

    def integral(self, a: ArrayLike, b: ArrayLike):
        """The integral of r from `a` to `b` (reduced strain; vectorised, signed). In
        closed form."""
        lo, hi, sign = _ordered(a, b)
        return sign * (self.eps * (hi - lo) + _outer_length(lo, hi) / self.tau)

    def derivative(self, x: ArrayLike):
        """0 (r is flat between its jumps)."""
        return np.zeros_like(np.asarray(x, float))


@register_well("smoothed")
@dataclasses.dataclass(frozen=True)
class Smoothed(Well):
    r"""A top hat whose edges are smoothed over a width :math:`w`.

    .. math::
        r(x) = \varepsilon + \frac{1}{2\tau}\left[1 + \tanh\frac{|x| - 1}{w}\right]

    As :math:`w \to 0` it tends to :class:`TopHat` with the same :math:`\tau` and
    :math:`\varepsilon` (at :math:`|x| = 1` it takes the mid value
    :math:`\varepsilon + 1/2\tau`). Inside the well the rate above the floor is
    :math:`\approx e^{-2(1-|x|)/w}/\tau`, which vanishes as :math:`w \to 0`. The
    antiderivative is closed-form, :math:`\tfrac{1}{2\tau}[x + w\ln\cosh((x-1)/w)]`.

    Args:
        width (float): the smoothing width :math:`w > 0` in units of :math:`\ell_y`
        tau (float): the yielding time far outside the well, :math:`\tau > 0`
        eps (float): the background fluidity :math:`\varepsilon \ge 0`
    """

    width: float = 0.05
    tau: float = 1.0
    eps: float = 0.0

    breakpoints = ()

    def __post_init__(self):
        lo, hi = WIDTH_RANGE
        narrow = "narrower edges are a top hat: use well 'top_hat'"
        w = check_parameter("width", self.width, minimum=lo, maximum=hi, why=narrow)
        object.__setattr__(self, "width", w)
        object.__setattr__(self, "tau", _tau(self.tau))
        object.__setattr__(self, "eps", _eps(self.eps))

    @property
    def length_scale(self):
        """The edge width (reduced strain)."""
        return self.width

    def rate(self, x: ArrayLike):
        """r(x) at reduced strains `x` (vectorised)."""
        z = (np.abs(np.asarray(x, float)) - 1.0) / self.width
        return self.eps + 0.5 * (1.0 + np.tanh(z)) / self.tau

    def _step_integral(self, lo, hi):
        """The integral of (1 + tanh((x - 1)/w))/2 over [lo, hi], 0 <= lo <= hi:
        (w/2) [softplus(u(hi)) - softplus(u(lo))], u = 2(x - 1)/w, with the linear
        part of softplus on the far side taken exactly. Its error is relative to
        its own size (a difference of ln cosh antiderivatives erred by ~1e-16
        absolutely, 2.5e-8 e-folds once divided by tau gdot = 2e-9)."""
        w = self.width
        ua, ub = 2.0 * (lo - 1.0) / w, 2.0 * (hi - 1.0) / w
        # log1p(exp(-|u|)) is the part of softplus beyond max(u, 0)
        ta, tb = np.log1p(np.exp(-np.abs(ua))), np.log1p(np.exp(-np.abs(ub)))
        linear = np.maximum(ub, 0.0) - np.maximum(ua, 0.0)
        both_out = ua >= 0
        linear = np.where(both_out, 2.0 * (hi - lo) / w, linear)
        return 0.5 * w * (linear + tb - ta)

    def integral(self, a: ArrayLike, b: ArrayLike):
        """The integral of r from `a` to `b` (reduced strain; vectorised, signed). In
        closed form."""
        lo, hi, sign = _ordered(a, b)
        # split at 0 into pieces of one sign, mirrored onto x >= 0
        pos_lo, pos_hi = np.maximum(lo, 0.0), np.maximum(hi, 0.0)
        neg_lo, neg_hi = np.maximum(-hi, 0.0), np.maximum(-lo, 0.0)
        step = self._step_integral(pos_lo, pos_hi) + self._step_integral(neg_lo, neg_hi)
        exact = self.eps * (hi - lo) + step / self.tau
        # for very short intervals the difference of antiderivatives cancels: use
        # Gauss-Legendre on the (smooth) rate instead
        short = (hi - lo) < 1e-2 * self.width
        if np.any(short):
            exact = np.where(short, Well.integral(self, lo, hi), exact)
        return sign * exact

    def derivative(self, x: ArrayLike):
        """dr/dx at reduced strains `x` (vectorised). In closed form."""
        x = np.asarray(x, float)
        e = np.exp(-2.0 * np.abs((np.abs(x) - 1.0) / self.width))
        sech2 = 4.0 * e / (1.0 + e) ** 2  # 1/cosh^2 without overflow
        return np.sign(x) * 0.5 * sech2 / (self.tau * self.width)


# ------------------------------------------------ compiled kernels for the engine
# The engine's compiled loop calls these by kind; each mirrors the numpy method of
# its well (tests compare them), with l_y folded in: x is the local strain l. A
# plugin well runs as its table (.table.Tabulated, KERNEL_TABLE), or by its own
# analytic form (.table.Analytic), which the engine's loops call back.
KERNEL_POWER_LAW, KERNEL_TOP_HAT, KERNEL_SMOOTHED, KERNEL_TABLE = 0, 1, 2, 3
KERNEL_ANALYTIC = 4  # a plugin's own compiled form: the engine's loops call it


@nb.njit(cache=True)
def kernel_rate(
    kind: int, p: np.ndarray, ly: float, l: float
):  # pragma: no cover - compiled
    """r(l / ly) of the built-in well `kind` with packed parameters `p` (scalar)."""
    x = l / ly
    if kind == KERNEL_POWER_LAW:
        return _power_law_kernel(x, p)
    if kind == KERNEL_TOP_HAT:
        return _top_hat_kernel(x, p)
    if kind == KERNEL_TABLE:
        return kernel_table_rate(x, p)
    return _smoothed_kernel(x, p)


@nb.njit(cache=True)
def _pow(x, m):  # pragma: no cover - compiled
    """x**m, by multiplication for small integer m (pow() is several times slower)."""
    k = int(m)
    if k == m and 0 <= k <= 8:
        out = 1.0
        for _ in range(k):
            out *= x
        return out
    return x**m


@nb.njit(cache=True)
def _power_piece(u, v, m):  # pragma: no cover - compiled
    """(v^m - u^m)/m for 0 <= u, v, without cancellation."""
    if u > 0.0 and abs(v - u) < 0.5 * u:
        return _pow(u, m) * math.expm1(m * math.log1p((v - u) / u)) / m
    return (_pow(v, m) - _pow(u, m)) / m


@nb.njit(cache=True)
def _step_integral(lo, hi, w):  # pragma: no cover - compiled
    """Smoothed._step_integral (the same formula, see there), 0 <= lo <= hi."""
    ua, ub = 2.0 * (lo - 1.0) / w, 2.0 * (hi - 1.0) / w
    ta, tb = math.log1p(math.exp(-abs(ua))), math.log1p(math.exp(-abs(ub)))
    if ua >= 0.0:
        linear = 2.0 * (hi - lo) / w
    else:
        linear = max(ub, 0.0)
    return 0.5 * w * (linear + tb - ta)


@nb.njit(cache=True)
def _scaled(la, lb, ly):  # pragma: no cover - compiled
    """The bounds in units of l_y, ordered, and the sign of the integral."""
    a, b = la / ly, lb / ly
    if b < a:
        return b, a, -1.0
    return a, b, 1.0


@nb.njit(cache=True)
def _power_law_integral(p, ly, la, lb):  # pragma: no cover - compiled
    a, b, sign = _scaled(la, lb, ly)
    nu, eps = p[0], p[1]
    m = nu + 1.0
    tot = eps * (b - a)
    tot += _power_piece(max(a - 1.0, 0.0), max(b - 1.0, 0.0), m)
    tot += _power_piece(max(-b - 1.0, 0.0), max(-a - 1.0, 0.0), m)
    return sign * ly * tot


@nb.njit(cache=True)
def _top_hat_integral(p, ly, la, lb):  # pragma: no cover - compiled
    a, b, sign = _scaled(la, lb, ly)
    tau, eps = p[0], p[1]
    outer = max(0.0, b - max(a, 1.0)) + max(0.0, min(b, -1.0) - a)
    tot = eps * (b - a) + outer / tau
    return sign * ly * tot


@nb.njit(cache=True)
def _smoothed_integral(p, ly, la, lb):  # pragma: no cover - compiled
    a, b, sign = _scaled(la, lb, ly)
    w, tau, eps = p[0], p[1], p[2]
    if b - a < 1e-2 * w:  # Gauss-Legendre (3 points) on the smooth rate
        c, h = 0.5 * (a + b), 0.5 * (b - a)
        g = 0.7745966692414834 * h
        s = 5.0 * (_smoothed_kernel(c - g, p) + _smoothed_kernel(c + g, p))
        s += 8.0 * _smoothed_kernel(c, p)
        tot = s * h / 9.0
    else:
        step = _step_integral(max(a, 0.0), max(b, 0.0), w)
        step += _step_integral(max(-b, 0.0), max(-a, 0.0), w)
        tot = eps * (b - a) + step / tau
    return sign * ly * tot


@nb.njit(cache=True)
def kernel_integral(
    kind: int, p: np.ndarray, ly: float, la: float, lb: float
):  # pragma: no cover - compiled
    """The integral of r(l) dl from la to lb."""
    if kind == KERNEL_POWER_LAW:
        return _power_law_integral(p, ly, la, lb)
    if kind == KERNEL_TOP_HAT:
        return _top_hat_integral(p, ly, la, lb)
    if kind == KERNEL_TABLE:
        return kernel_table_integral(p, ly, la, lb)
    return _smoothed_integral(p, ly, la, lb)


PowerLaw.kernel_id = KERNEL_POWER_LAW
TopHat.kernel_id = KERNEL_TOP_HAT
Smoothed.kernel_id = KERNEL_SMOOTHED
Tabulated.kernel_id = KERNEL_TABLE
Analytic.kernel_id = KERNEL_ANALYTIC


# Over flat arrays, one function per well (a cold start compiles only its well's):
# kernel_rate_array[kind](p, ly, l, out), kernel_integral_array[kind](p, ly, a, b, out)


@nb.njit(cache=True)
def _power_law_rate_array(p, ly, l, out):  # pragma: no cover - compiled
    for i in range(l.shape[0]):
        out[i] = _power_law_kernel(l[i] / ly, p)


@nb.njit(cache=True)
def _top_hat_rate_array(p, ly, l, out):  # pragma: no cover - compiled
    for i in range(l.shape[0]):
        out[i] = _top_hat_kernel(l[i] / ly, p)


@nb.njit(cache=True)
def _smoothed_rate_array(p, ly, l, out):  # pragma: no cover - compiled
    for i in range(l.shape[0]):
        out[i] = _smoothed_kernel(l[i] / ly, p)


@nb.njit(cache=True)
def _power_law_integral_array(p, ly, a, b, out):  # pragma: no cover - compiled
    for i in range(a.shape[0]):
        out[i] = _power_law_integral(p, ly, a[i], b[i])


@nb.njit(cache=True)
def _top_hat_integral_array(p, ly, a, b, out):  # pragma: no cover - compiled
    for i in range(a.shape[0]):
        out[i] = _top_hat_integral(p, ly, a[i], b[i])


@nb.njit(cache=True)
def _smoothed_integral_array(p, ly, a, b, out):  # pragma: no cover - compiled
    for i in range(a.shape[0]):
        out[i] = _smoothed_integral(p, ly, a[i], b[i])


kernel_rate_array = {
    KERNEL_POWER_LAW: _power_law_rate_array,
    KERNEL_TOP_HAT: _top_hat_rate_array,
    KERNEL_SMOOTHED: _smoothed_rate_array,
    KERNEL_TABLE: table_rate_array,
}
kernel_integral_array = {
    KERNEL_POWER_LAW: _power_law_integral_array,
    KERNEL_TOP_HAT: _top_hat_integral_array,
    KERNEL_SMOOTHED: _smoothed_integral_array,
    KERNEL_TABLE: table_integral_array,
}

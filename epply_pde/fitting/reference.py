r"""Reference models: the field's standard closed-form models, fitted to the points
an EP-PLY fit uses, for each data kind.

A rheologist judges a model by how it compares with the usual models for that kind
of data. :func:`fit_references` fits each of them to the same points, with the same
residuals and the same information criteria as the EP-PLY fits, so the numbers
compare directly. SI units throughout.

Residuals are :math:`\ln m_i - \ln d_i` (SAOS: the G' and G'' residuals stacked;
start-ups and creeps: every point, the early ones included). With a
``noise_floor`` c they are :math:`\operatorname{asinh}(m_i/c) -
\operatorname{asinh}(d_i/c)`, the log residual where :math:`|d| \gg c`, as EP-PLY
fits a reading through zero. ``k`` counts the free parameters and the noise
variance, and BIC/AIC are :func:`epply_pde.fitting.flow.information_criteria` of
the residuals, as in every EP-PLY fit.

The models, by kind, in the order returned (``name``: formula):

* ``flow_curve`` (rates [1/s] -> stress [Pa]): ``bingham`` :math:`\sigma_y +
  \eta_p\dot\gamma` (HB at n = 1); ``casson`` :math:`(\sqrt{\sigma_y} +
  \sqrt{\eta_c\dot\gamma})^2`; ``herschel_bulkley`` :math:`\sigma_y +
  K\dot\gamma^n`; ``herschel_bulkley_solvent`` :math:`\sigma_y + K\dot\gamma^n +
  \eta_s\dot\gamma`.
* ``relaxation`` (times [s] -> G(t) or stress [Pa]): ``maxwell``
  :math:`G e^{-t/\tau}`; ``stretched_exponential`` (KWW)
  :math:`G e^{-(t/\tau)^\beta}`; ``stretched_exponential_plateau``
  :math:`G_e + G e^{-(t/\tau)^\beta}` (where the data show no plateau, G_e goes
  to its bound and the fit says so); ``power_law_gel`` :math:`S t^{-\alpha}`.
* ``saos`` (omega [rad/s] -> G', G'' [Pa]): ``maxwell``; ``maxwell_plateau`` (a
  Maxwell mode beside an elastic plateau :math:`G_e`); ``power_law_gel``, the
  critical gel :math:`G^* = S\Gamma(1-\alpha)(i\omega)^\alpha` [Winter & Chambon
  1986]; ``fractional_maxwell``, a spring G in series with a spring-pot,
  :math:`G^* = G(i\omega\tau)^\alpha / (1 + (i\omega\tau)^\alpha)`.
* ``startup`` (times [s] -> stress [Pa] at a rate [1/s]): ``saramito`` and
  ``saramito_solvent``, the elasto-viscoplastic model of Saramito with
  Herschel-Bulkley plasticity [Saramito 2009] in simple shear (below), which
  cannot overshoot; ``structural_kinetics``, a thixotropic one (below).
* ``creep`` (times [s] -> strain at a stress [Pa]): ``saramito_solvent``; and
  ``power_law_gel``, the creep of the critical gel, :math:`J(t) = t^\alpha /
  (S\Gamma(1+\alpha)\Gamma(1-\alpha))` (from :math:`\hat G\hat J = s^{-2}`).

The power-law gel's S [Pa s^alpha] is the same quantity in relaxation, SAOS and
creep, so the three kinds compare.

**Saramito in simple shear.** The elastic stress :math:`\tau` obeys
:math:`\dot\tau/G + \varphi(\tau) = \dot\gamma` with the plastic rate
:math:`\varphi(\tau) = \operatorname{sign}\tau\,(\max(0, |\tau| - \sigma_y)/K)^{1/n}`
(the tensor model's :math:`\max(0, (|\tau_d| - \sigma_y)/(K|\tau_d|^n))^{1/n}\tau`
with the normal stresses left out of :math:`|\tau_d|`); the stress is
:math:`\sigma = \tau + \eta_s\dot\gamma`. Its steady flow curve is
``herschel_bulkley_solvent``. Both tests are a scalar autonomous ODE for
:math:`\tau`, so the time to reach a stress is a quadrature (:func:`_plastic_phase`):

* start-up at :math:`\dot\gamma_0`: :math:`\tau = G\dot\gamma_0 t` up to
  :math:`t_y = \sigma_y/(G\dot\gamma_0)`; then :math:`x = \tau - \sigma_y` rises
  as :math:`\dot x = G(\dot\gamma_0 - (x/K)^{1/n})` to :math:`x_\infty =
  K\dot\gamma_0^n`;
* creep at :math:`\sigma_0`: the solvent takes the step, :math:`\dot\gamma =
  (\sigma_0 - \tau)/\eta_s`, so :math:`\tau = \sigma_0(1 - e^{-t/\theta})`,
  :math:`\theta = \eta_s/G`, and the strain is :math:`\tau/G` up to :math:`t_y =
  \theta\ln(\sigma_0/(\sigma_0 - \sigma_y))` (for ever if :math:`\sigma_0 \le
  \sigma_y`); then :math:`\dot x = G((a - x)/\eta_s - (x/K)^{1/n})`, :math:`a =
  \sigma_0 - \sigma_y`, to the root :math:`x_\infty`, and the strain is
  :math:`\tau/G + \int\varphi\,dt`.

Without a solvent a creep at one stress sees only G and one plastic rate, so creep
has the solvent model only. At one rate a start-up fixes G and the plateau
:math:`\sigma_y + K\dot\gamma_0^n`, and :math:`\sigma_y`, K and n apart only through
the shape of the rise (their errors say how well).

**Structural kinetics (start-up).** A structure :math:`\lambda` (1 at rest)
carries the stress linearly [Houska 1981], :math:`\sigma = \sigma_\infty +
\Delta\sigma(\lambda - \lambda_\infty)/(1 - \lambda_\infty)`, and breaks down at
a fixed rate by kinetics with a power of time in front [the form of Dullaert &
Mewis 2006], :math:`\dot\lambda = -\beta t^{\beta-1}t_b^{-\beta}(\lambda -
\lambda_\infty)`, so :math:`\lambda - \lambda_\infty = (1 - \lambda_\infty)
e^{-(t/t_b)^\beta}`; before that envelope is reached the sample is elastic:
:math:`\sigma = \min(G\dot\gamma_0 t, \sigma_\infty + \Delta\sigma
e^{-(t/t_b)^\beta})`, an overshoot where the two meet.

**Method.** Each fit is least squares in the logarithms of the parameters, inside
a box set from the data's scales: from the data-driven starts and a few seeded
ones, the lowest-cost few are searched by Levenberg-Marquardt in a logistic map of
the box, then polished by scipy's bounded trust-region solver (which alone crawls
along a valley near a bound), to a cost change of 0.01 of chi^2. A model that
contains another is started from that one's optimum too. The 1-sigma errors come
from the central-difference Jacobian at the optimum, scaled by the residual
variance; a parameter at a bound, or in a direction the data do not see, has
none (and the others' errors are then conditional on it).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy import optimize, special

from ..analytic import herschel_bulkley

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["KINDS", "ReferenceFit", "fit_reference", "fit_references", "models"]

#: the data each kind takes: arrays first, then the test's control scalar
KEYS = {
    "flow_curve": ("rates", "stress"),
    "relaxation": ("times", "values"),
    "saos": ("omega", "storage", "loss"),
    "startup": ("times", "stress", "rate"),
    "creep": ("times", "strain", "stress"),
}
KINDS = tuple(KEYS)
#: seeded random starts around the best data-driven start (log-normal, this width)
SEEDED_STARTS, SEEDED_WIDTH = 4, 0.7
#: starts polished to convergence (the lowest-cost ones)
POLISHED = 3
#: the plastic-phase quadrature grid: w = ln(x_inf / (x_inf - x)) in [0, 40]
#: (x/x_inf = 1 - e^-40 is 1 in double precision), dense near the yield point
XI_GRID = np.linspace(0.0, 1.0, 601)
W_GRID = 40.0 * XI_GRID**2


def _arr(v) -> str:
    return "(" + ", ".join(f"{x:.3g}" for x in np.ravel(v)[:3]) + ", ...)"


# -- the models --------------------------------------------------------------------


def _bingham(p, g, cond):
    return herschel_bulkley(g, p[0], p[1], 1.0)


def _hb(p, g, cond):
    return herschel_bulkley(g, p[0], p[1], p[2])


def _hb_solvent(p, g, cond):
    return herschel_bulkley(g, p[0], p[1], p[2]) + p[3] * g


def _casson(p, g, cond):
    return (np.sqrt(p[0]) + np.sqrt(p[1] * g)) ** 2


def _kww(p, t, cond):
    return p[0] * np.exp(-((t / p[1]) ** p[2]))


def _maxwell_relax(p, t, cond):
    return _kww((p[0], p[1], 1.0), t, cond)


def _kww_plateau(p, t, cond):
    return p[0] + _kww(p[1:], t, cond)


def _gel_relax(p, t, cond):
    return p[0] * t ** -p[1]


def _fractional_maxwell(p, w, cond):
    r"""G', G'' of :math:`G z/(1 + z)`, :math:`z = (i\omega\tau)^\alpha =
    Z(c + is)`, :math:`Z = (\omega\tau)^\alpha`, :math:`c, s = \cos, \sin(\alpha
    \pi/2)`: multiplying by the conjugate of :math:`1 + z`,
    :math:`G' = GZ(Z + c)/D`, :math:`G'' = GZs/D`, :math:`D = 1 + 2Zc + Z^2`."""
    G, tau, a = p
    z = (w * tau) ** a
    c, s = math.cos(0.5 * math.pi * a), math.sin(0.5 * math.pi * a)
    d = 1.0 + 2.0 * z * c + z * z
    return np.stack([G * z * (z + c) / d, G * z * s / d])


def _maxwell_saos(p, w, cond):
    """The fractional Maxwell model at alpha = 1: G(wt)^2/(1 + (wt)^2), G wt/(...)."""
    return _fractional_maxwell((p[0], p[1], 1.0), w, cond)


def _maxwell_plateau_saos(p, w, cond):
    return _maxwell_saos(p[1:], w, cond) + np.array([[p[0]], [0.0]])


def _gel_saos(p, w, cond):
    r""":math:`G^* = S\Gamma(1-\alpha)(i\omega)^\alpha`, the transform of
    :math:`S t^{-\alpha}` [Winter & Chambon 1986]; tan delta = tan(alpha pi/2)."""
    S, a = p
    amp = S * special.gamma(1.0 - a) * w**a
    return np.stack(
        [amp * math.cos(0.5 * math.pi * a), amp * math.sin(0.5 * math.pi * a)]
    )


def _gel_creep(p, t, cond):
    r""":math:`\sigma_0 J(t)`: :math:`\hat G\hat J = s^{-2}` with :math:`\hat G =
    S\Gamma(1-\alpha)s^{\alpha-1}` gives :math:`J = t^\alpha/(S\Gamma(1+\alpha)
    \Gamma(1-\alpha))`."""
    S, a = p
    return cond["stress"] * t**a / (S * special.gamma(1.0 + a) * special.gamma(1.0 - a))


def _cumulative_simpson(f, h):
    """The running integral of samples `f` (odd length) on a uniform grid of step h:
    Simpson's rule at the even nodes, its half-panel rule (5, 8, -1)/12 between."""
    out = np.zeros_like(f)
    pairs = (h / 3.0) * (f[:-2:2] + 4.0 * f[1:-1:2] + f[2::2])
    out[2::2] = np.cumsum(pairs)
    out[1::2] = out[:-2:2] + (h / 12.0) * (5.0 * f[:-2:2] + 8.0 * f[1:-1:2] - f[2::2])
    return out


def _hermite(xq, x, *pairs):
    """Cubic Hermite interpolants at `xq` of (values, slopes) pairs at increasing x."""
    i = np.clip(np.searchsorted(x, xq) - 1, 0, x.size - 2)
    h = x[i + 1] - x[i]
    s = (xq - x[i]) / h
    s2, s3 = s * s, s * s * s
    b = (2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * h, 3 * s2 - 2 * s3, (s3 - s2) * h)
    return [b[0] * y[i] + b[1] * dy[i] + b[2] * y[i + 1] + b[3] * dy[i + 1]
            for y, dy in pairs]  # fmt: skip


def _plastic_phase(n, x_inf, q_inf, G, c):
    r"""The plastic phase of a Saramito test, tabulated on :data:`W_GRID`.

    :math:`\dot x = G(c(x_\infty - x) + q_\infty - q(x))` with :math:`q =
    (x/K)^{1/n}` (a start-up: c = 0, :math:`q_\infty = \dot\gamma_0`; a creep:
    :math:`c = 1/\eta_s`, :math:`x_\infty` the root), from x = 0. With
    :math:`x = x_\infty(1 - e^{-w})` and :math:`q_\infty - q = q_\infty(1 -
    (1 - e^{-w})^{1/n})` the time is :math:`t(w) = \int_0^w dw'/(G(c +
    q_\infty D/x_\infty))`, :math:`D = (1 - (1 - e^{-w})^{1/n})/e^{-w}`: smooth,
    tending to :math:`1/n` where the stress settles (no difference cancels), by
    Simpson's rule in :math:`\xi = \sqrt{w/40}`.

    Returns:
        t [s] after the yield point, dt/dw, the plastic strain and q, at each w
    """
    e = np.exp(-W_GRID)
    with np.errstate(divide="ignore"):
        lg = np.log1p(-e) / n  # ln((1 - e)^(1/n)); -inf at w = 0
    d = -np.expm1(lg) / e
    dtdw = 1.0 / (G * (c + q_inf * d / x_inf))
    q = q_inf * np.exp(lg)
    dwdxi = 2.0 * W_GRID[-1] * XI_GRID
    t = _cumulative_simpson(dtdw * dwdxi, XI_GRID[1])
    strain = _cumulative_simpson(q * dtdw * dwdxi, XI_GRID[1])
    return t, dtdw, strain, q


def _rise(t_rel, n, x_inf, q_inf, G, c):
    """x and the plastic strain at times `t_rel` after the yield point (>= 0)."""
    tw, dtdw, strain, q = _plastic_phase(n, x_inf, q_inf, G, c)
    inside = t_rel <= tw[-1]
    tt = np.minimum(t_rel, tw[-1])
    w, gp = _hermite(tt, tw, (W_GRID, 1.0 / dtdw), (strain, q))
    x = np.where(inside, x_inf * -np.expm1(-w), x_inf)
    return x, np.where(inside, gp, strain[-1] + q_inf * (t_rel - tw[-1]))


def _saramito_startup(p, t, cond):
    """The start-up stress (module docstring); p = G, sigma_y, K, n[, eta_s]."""
    G, sy, K, n = p[:4]
    eta_s = p[4] if len(p) > 4 else 0.0
    rate = cond["rate"]
    ty = sy / (G * rate)
    x, _ = _rise(np.maximum(t - ty, 0.0), n, K * rate**n, rate, G, 0.0)
    return np.where(t <= ty, G * rate * t, sy + x) + eta_s * rate


def _structural_startup(p, t, cond):
    r"""A structural-kinetics start-up (module docstring): :math:`\min(G\dot\gamma_0
    t, \sigma_\infty + \Delta\sigma\,e^{-(t/t_b)^\beta})`; p = G, sigma_inf,
    delta_sigma, t_b, beta."""
    G, s_inf, ds, tb, beta = p
    return np.minimum(G * cond["rate"] * t, s_inf + ds * np.exp(-((t / tb) ** beta)))


def _saramito_creep(p, t, cond):
    """The creep strain (module docstring); p = G, sigma_y, K, n, eta_s."""
    G, sy, K, n, eta = p
    s0 = cond["stress"]
    theta = eta / G
    elastic = (s0 / G) * -np.expm1(-t / theta)
    if s0 <= sy:
        return elastic
    a = s0 - sy
    ty = -theta * math.log1p(-sy / s0)
    x_inf = optimize.brentq(
        lambda x: (a - x) / eta - (x / K) ** (1.0 / n), 0.0, a, xtol=1e-15 * a
    )
    x, gp = _rise(np.maximum(t - ty, 0.0), n, x_inf, (x_inf / K) ** (1.0 / n), G,
                  1.0 / eta)  # fmt: skip
    return np.where(t <= ty, elastic, (sy + x) / G + gp)


# -- starts and boxes --------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _Data:
    """Validated data: x (rates, times or omega), y (SAOS: G' then G''), the test's
    control scalar, and the residual's floor (None: log residuals)."""

    kind: str
    x: np.ndarray
    y: np.ndarray
    conditions: tuple[tuple[str, float], ...]
    floor: float | None

    @property
    def cond(self) -> dict[str, float]:
        """The curve's conditions as a dict (rate [1/s], step, ...)."""
        return dict(self.conditions)

    @property
    def pos(self) -> np.ndarray:
        """The positive measured values."""
        return self.y[self.y > 0]


def _geom(lo, hi, m=9):
    return np.geomspace(lo, hi, m)


def _k_box(stress, rate, n_lo, n_hi, lo=1e-8, hi=1e3):
    """Bounds of K [Pa s^n] for K rate^n in [lo, hi] * stress at every n."""
    powers = (rate**n_lo, rate**n_hi)
    return lo * stress / max(powers), hi * stress / min(powers)


def _flow_box(d, n=True, solvent=False):
    g, smax = d.x, d.pos.max()
    gm = math.sqrt(g.min() * g.max())
    lo, hi = [1e-9 * smax], [10 * smax]
    if n:
        klo, khi = _k_box(smax, gm, 0.05, 1.5)
        lo += [klo, 0.05]
        hi += [khi, 1.5]
    else:
        lo.append(1e-9 * smax / g.max())
        hi.append(1e3 * smax / g.min())
    if solvent:
        lo.append(1e-9 * smax / g.max())
        hi.append(10 * smax / g.max())
    return np.array(lo), np.array(hi)


def _hb_starts(d):
    g, s = d.x, d.pos
    return [
        [f * s.min(), max(s.max() - f * s.min(), 1e-3 * s.max()) / g.max() ** n, n]
        for f in (0.5, 0.9)
        for n in (0.3, 0.5, 0.8)
    ]


def _bingham_starts(d):
    return [[sy, k] for sy, k, _ in _hb_starts(d)]


def _casson_starts(d):
    g, s = d.x, d.pos
    keep = d.y > 0
    b, a = np.polyfit(np.sqrt(g[keep]), np.sqrt(d.y[keep]), 1)
    a = max(a, 0.1 * math.sqrt(s.min()))
    b = max(b, 1e-3 * math.sqrt(s.max() / g.max()))
    return [[a * a, b * b], *_bingham_starts(d)]


def _hb_solvent_starts(d):
    eta = d.pos.max() / d.x.max()
    return [[*p, f * eta] for p in _hb_starts(d) for f in (1e-3, 0.2)]


def _time_box(d):
    return 1e-3 * d.x.min(), 1e4 * d.x.max()


def _relax_box(d, beta=False, plateau=False):
    lo, hi = [], []
    if plateau:
        lo.append(1e-6 * d.pos.min())
        hi.append(2 * d.pos.max())
    lo += [1e-3 * d.pos.min(), _time_box(d)[0]]
    hi += [1e3 * d.pos.max(), _time_box(d)[1]]
    if beta:
        lo.append(0.05)
        hi.append(2.0)
    return np.array(lo), np.array(hi)


def _taus(d, m=9):
    return _geom(d.x.min(), 1e3 * d.x.max(), m)


def _amplitude(curve, p, d, i=0):
    """p with its multiplicative amplitude p[i] set to zero the mean log residual."""
    p = np.array(p, float)
    p[i] = 1.0
    m = np.ravel(curve(p, d.x, d.cond))
    keep = (d.y > 0) & (m > 0)
    p[i] = math.exp(float(np.mean(np.log(d.y[keep]) - np.log(m[keep]))))
    return p


def _maxwell_relax_starts(d):
    return [_amplitude(_maxwell_relax, [1, tau], d) for tau in _taus(d)]


def _kww_starts(d):
    return [_amplitude(_kww, [1, tau, b], d) for tau in _taus(d)
            for b in (0.1, 0.3, 0.6, 1.0)]  # fmt: skip


def _kww_plateau_starts(d):
    lo, hi = d.pos.min(), d.pos.max()
    return [[f * lo, max(hi - f * lo, 1e-3 * hi), tau, b] for f in (0.3, 0.7, 0.95)
            for tau in _taus(d) for b in (0.3, 0.6, 1.0)]  # fmt: skip


def _gel_relax_starts(d):
    keep = d.y > 0
    slope, _ = np.polyfit(np.log(d.x[keep]), np.log(d.y[keep]), 1)
    return [_amplitude(_gel_relax, [1.0, a], d) for a in
            (float(np.clip(-slope, 1e-3, 0.99)), 0.1, 0.5)]  # fmt: skip


def _gel_box(d):
    """S (1/t)^alpha within 1e-6..1e6 of the modulus seen (a creep's: stress over
    strain) at the middle time (or 1/omega), and 0 < alpha < 1."""
    rate = math.sqrt(d.x.min() * d.x.max())
    rate = rate if d.kind == "saos" else 1.0 / rate
    modulus = d.cond["stress"] / d.pos.max() if d.kind == "creep" else d.pos.max()
    lo, hi = _k_box(modulus, rate, 1e-4, 0.99, 1e-6, 1e6)
    return np.array([lo, 1e-4]), np.array([hi, 0.99])


def _saos_taus(d, m=9):
    return _geom(0.1 / d.x.max(), 10 / d.x.min(), m)


def _saos_box(d, alpha=False, plateau=False):
    lo, hi = (
        [1e-3 * d.pos.min(), 1e-3 / d.x.max()],
        [1e3 * d.pos.max(), 1e3 / d.x.min()],
    )
    if plateau:
        lo.insert(0, 1e-6 * d.pos.min())
        hi.insert(0, 2 * d.pos.max())
    if alpha:
        lo.append(0.01)
        hi.append(1.0)
    return np.array(lo), np.array(hi)


def _tan_delta_alpha(d):
    m = d.x.size
    ratio = np.median(np.abs(d.y[m:]) / np.maximum(np.abs(d.y[:m]), 1e-300))
    return float(np.clip(2.0 / math.pi * math.atan(ratio), 0.02, 0.98))


def _gel_saos_starts(d):
    return [_amplitude(_gel_saos, [1.0, a], d) for a in (_tan_delta_alpha(d), 0.2, 0.6)]


def _maxwell_saos_starts(d):
    return [_amplitude(_maxwell_saos, [1.0, tau], d) for tau in _saos_taus(d)]


def _fm_starts(d):
    alphas = (_tan_delta_alpha(d), 0.3, 0.7, 0.95)
    return [_amplitude(_fractional_maxwell, [1.0, tau, a], d) for tau in _saos_taus(d)
            for a in alphas]  # fmt: skip


def _maxwell_plateau_starts(d):
    m = d.x.size
    g1 = d.y[:m][d.y[:m] > 0]
    lo = g1.min() if g1.size else d.pos.min()
    return [[f * lo, max(d.pos.max() - f * lo, 1e-3 * lo), tau]
            for f in (0.5, 0.9) for tau in _saos_taus(d)]  # fmt: skip


def _startup_box(d, solvent):
    rate, smax, t = d.cond["rate"], d.pos.max(), d.x
    klo, khi = _k_box(smax, rate, 0.05, 1.5)
    lo = [1e-2 * smax / (rate * t.max()), 1e-6 * smax, klo, 0.05]
    hi = [1e6 * smax / (rate * t.min()), 10 * smax, khi, 1.5]
    if solvent:
        lo.append(1e-8 * smax / rate)
        hi.append(10 * smax / rate)
    return np.array(lo), np.array(hi)


def _startup_starts(d, solvent=False):
    rate, s_end, smax = d.cond["rate"], float(d.y[-1]), d.pos.max()
    s_end = s_end if s_end > 0 else smax
    g0 = max(d.y[0], 1e-3 * smax) / (rate * d.x[0])  # the elastic slope, or below
    out = []
    for gf in (1.0, 30.0, 1e3):
        for f in (0.3, 0.7, 0.95):
            for n in (0.3, 0.7, 1.0):
                for e in (1e-3, 0.2) if solvent else (0.0,):
                    rest = s_end * (1 - e)
                    p = [gf * g0, f * rest, (1 - f) * rest / rate**n, n]
                    out.append([*p, e * s_end / rate] if solvent else p)
    return out


def _structural_box(d):
    rate, smax, t = d.cond["rate"], d.pos.max(), d.x
    tb_lo, tb_hi = _time_box(d)
    lo = [1e-2 * smax / (rate * t.max()), 1e-6 * smax, 1e-6 * smax, tb_lo, 0.05]
    hi = [1e6 * smax / (rate * t.min()), 10 * smax, 10 * smax, tb_hi, 2.0]
    return np.array(lo), np.array(hi)


def _structural_starts(d):
    rate, smax = d.cond["rate"], d.pos.max()
    s_end = float(d.y[-1]) if d.y[-1] > 0 else smax
    g0 = max(d.y[0], 1e-3 * smax) / (rate * d.x[0])  # the elastic slope, or below
    return [[gf * g0, f * s_end, max(smax - f * s_end, 1e-3 * smax),
             tb, b] for gf in (1.0, 3.0, 30.0) for f in (0.8, 0.97)
            for tb in _geom(d.x[0], d.x[-1], 7) for b in (0.3, 0.6, 1.0)]  # fmt: skip


def _creep_box(d):
    s0, t, gmax, gmin = d.cond["stress"], d.x, d.pos.max(), d.pos.min()
    rate = gmax / t.max()
    klo, khi = _k_box(s0, rate, 0.05, 1.5)
    lo = [1e-3 * s0 / gmax, 1e-6 * s0, klo, 0.05, 1e-8 * s0 * t.min() / gmax]
    hi = [1e6 * s0 / gmin, 1e3 * s0, khi, 1.5, 1e3 * s0 * t.max() / gmin]
    return np.array(lo), np.array(hi)


def _creep_starts(d):
    """G from the strain at a few early times (the elastic strain sigma_0/G), eta_s
    from the first point (strain <= sigma_0 t/eta_s), the plastic law from the late
    strain rate."""
    s0, t, y = d.cond["stress"], d.x, np.maximum(d.y, d.pos.min())
    m = max(2, t.size // 5)
    late = float(np.polyfit(t[-m:], y[-m:], 1)[0])
    flows = late > 0.1 * y[-1] / t[-1]
    out = []
    for i in (0, t.size // 4, t.size // 2):
        for eta in (s0 * t[0] / y[0], 0.01 * s0 * t[0] / y[0]):
            for f, n in ((0.3, 0.5), (0.8, 1.0)) if flows else ((1.5, 0.5),):
                K = abs(1 - f) * s0 / (late if flows else 1.0) ** n
                out.append([s0 / y[i], f * s0, K, n, eta])
    return out


def _gel_creep_starts(d):
    keep = d.y > 0
    slope, _ = np.polyfit(np.log(d.x[keep]), np.log(d.y[keep]), 1)
    p = [1.0, float(np.clip(slope, 1e-3, 0.98))]
    m = _gel_creep(p, d.x, d.cond)
    p[0] = math.exp(float(np.mean(np.log(m[keep]) - np.log(d.y[keep]))))
    return [p]


@dataclasses.dataclass(frozen=True)
class _Model:
    """One reference model: its parameters (name, unit), its curve (natural
    parameters, x, the test's conditions) -> values (SAOS: shape (2, m)), its
    data-driven starts and its box (natural units); `nests`: the model it
    contains and the map of that one's parameters to its own (the nested optimum
    is a start, so a larger model never fits worse)."""

    name: str
    formula: str
    params: tuple[tuple[str, str], ...]
    curve: Callable
    starts: Callable
    box: Callable
    nests: tuple[str, Callable] | None = None


_PA, _S, _K = "Pa", "s", "Pa s^n"
_SARAMITO = "tau'/G + (max(0, tau - sigma_y)/K)^(1/n) = rate"
_HB_PARAMS = (("sigma_y", _PA), ("K", _K), ("n", ""))
_GEL = (("S", "Pa s^alpha"), ("alpha", ""))
_EVP = (("G", _PA), *_HB_PARAMS)
MODELS: dict[str, tuple[_Model, ...]] = {
    "flow_curve": (
        _Model("bingham", "sigma = sigma_y + eta_p rate",
               (("sigma_y", _PA), ("eta_p", "Pa s")), _bingham, _bingham_starts,
               lambda d: _flow_box(d, n=False)),
        _Model("casson", "sqrt(sigma) = sqrt(sigma_y) + sqrt(eta_c rate)",
               (("sigma_y", _PA), ("eta_c", "Pa s")), _casson, _casson_starts,
               lambda d: _flow_box(d, n=False)),
        _Model("herschel_bulkley", "sigma = sigma_y + K rate^n", _HB_PARAMS, _hb,
               _hb_starts, _flow_box, ("bingham", lambda p: [*p, 1.0])),
        _Model("herschel_bulkley_solvent", "sigma = sigma_y + K rate^n + eta_s rate",
               (*_HB_PARAMS, ("eta_s", "Pa s")), _hb_solvent, _hb_solvent_starts,
               lambda d: _flow_box(d, solvent=True),
               ("herschel_bulkley", lambda p: [*p, 0.0])),
    ),
    "relaxation": (
        _Model("maxwell", "G(t) = G exp(-t/tau)", (("G", _PA), ("tau", _S)),
               _maxwell_relax, _maxwell_relax_starts, _relax_box),
        _Model("stretched_exponential", "G(t) = G exp(-(t/tau)^beta)",
               (("G", _PA), ("tau", _S), ("beta", "")), _kww, _kww_starts,
               lambda d: _relax_box(d, beta=True), ("maxwell", lambda p: [*p, 1.0])),
        _Model("stretched_exponential_plateau", "G(t) = G_e + G exp(-(t/tau)^beta)",
               (("G_e", _PA), ("G", _PA), ("tau", _S), ("beta", "")), _kww_plateau,
               _kww_plateau_starts, lambda d: _relax_box(d, beta=True, plateau=True),
               ("stretched_exponential", lambda p: [0.0, *p])),
        _Model("power_law_gel", "G(t) = S t^-alpha", _GEL, _gel_relax,
               _gel_relax_starts, _gel_box),
    ),
    "saos": (
        _Model("maxwell", "G* = G i w tau / (1 + i w tau)", (("G", _PA), ("tau", _S)),
               _maxwell_saos, _maxwell_saos_starts, _saos_box),
        _Model("maxwell_plateau", "G* = G_e + G i w tau / (1 + i w tau)",
               (("G_e", _PA), ("G", _PA), ("tau", _S)), _maxwell_plateau_saos,
               _maxwell_plateau_starts, lambda d: _saos_box(d, plateau=True),
               ("maxwell", lambda p: [0.0, *p])),
        _Model("power_law_gel", "G* = S Gamma(1 - alpha) (i w)^alpha", _GEL,
               _gel_saos, _gel_saos_starts, _gel_box),
        _Model("fractional_maxwell", "G* = G (i w tau)^alpha / (1 + (i w tau)^alpha)",
               (("G", _PA), ("tau", _S), ("alpha", "")), _fractional_maxwell,
               _fm_starts, lambda d: _saos_box(d, alpha=True),
               ("maxwell", lambda p: [*p, 1.0])),
    ),
    "startup": (
        _Model("saramito", _SARAMITO + ", sigma = tau", _EVP, _saramito_startup,
               _startup_starts, lambda d: _startup_box(d, False)),
        _Model("saramito_solvent", _SARAMITO + ", sigma = tau + eta_s rate",
               (*_EVP, ("eta_s", "Pa s")), _saramito_startup,
               lambda d: _startup_starts(d, True), lambda d: _startup_box(d, True),
               ("saramito", lambda p: [*p, 0.0])),
        _Model("structural_kinetics",
               "sigma = min(G rate t, sigma_inf + delta_sigma exp(-(t/t_b)^beta))",
               (("G", _PA), ("sigma_inf", _PA), ("delta_sigma", _PA), ("t_b", _S),
                ("beta", "")), _structural_startup, _structural_starts,
               _structural_box),
    ),
    "creep": (
        _Model("saramito_solvent", _SARAMITO + ", stress = tau + eta_s rate",
               (*_EVP, ("eta_s", "Pa s")), _saramito_creep, _creep_starts,
               _creep_box),
        _Model("power_law_gel",
               "strain = stress t^alpha / (S Gamma(1 + alpha) Gamma(1 - alpha))", _GEL,
               _gel_creep, _gel_creep_starts, _gel_box),
    ),
}  # fmt: skip


def models(kind: str) -> tuple[str, ...]:
    """The names of the reference models of a data kind."""
    return tuple(m.name for m in MODELS[_check_kind(kind)])


def _check_kind(kind) -> str:
    if kind not in KEYS:
        raise ValueError(f"kind={kind!r}: use one of {', '.join(KINDS)}")
    return kind


# -- the result --------------------------------------------------------------------


def _num(v):
    """A float for JSON, None where it is not finite."""
    return float(v) if v is not None and math.isfinite(v) else None


@dataclasses.dataclass(frozen=True)
class ReferenceFit:
    """One reference model fitted to a curve.

    Attributes:
        name, formula: the model and its one-line formula (SI units)
        parameters: {name: (value, 1-sigma error or None, unit)}; the error is
            None at a bound of the box or where the data do not determine it
        k: free parameters, the noise variance counted (as in EP-PLY's fits)
        n: residuals (SAOS: 2 per frequency)
        rms_log_residual: root mean square of ln(model) - ln(data) (with a noise
            floor, of the asinh residuals)
        aic, bic: :func:`~epply_pde.fitting.flow.information_criteria`
        kind: the data kind
        conditions: the test's control scalar ({"rate": 1/s}, {"stress": Pa}, {})
        notes: one sentence per parameter at a bound or undetermined
        seconds: the fit's wall time
    """

    name: str
    formula: str
    parameters: dict[str, tuple[float, float | None, str]]
    k: int
    n: int
    rms_log_residual: float
    aic: float
    bic: float
    kind: str
    conditions: dict[str, float] = dataclasses.field(default_factory=dict)
    notes: tuple[str, ...] = ()
    seconds: float = 0.0

    def predict(self, x: ArrayLike) -> np.ndarray:
        """The model at `x` (rates [1/s], times [s] or omega [rad/s]): stress
        [Pa], G(t) [Pa], strain, or for SAOS an array (2, len(x)) of G', G''."""
        model = _model(self.kind, self.name)
        p = np.array([v[0] for v in self.parameters.values()])
        return model.curve(p, np.asarray(x, float), self.conditions)

    def to_dict(self) -> dict:
        """A JSON-ready dict (None for a missing or non-finite number)."""
        return {
            "name": self.name,
            "formula": self.formula,
            "parameters": {
                k: {"value": _num(v), "error": _num(e), "unit": u}
                for k, (v, e, u) in self.parameters.items()
            },
            "k": self.k,
            "n": self.n,
            "rms_log_residual": _num(self.rms_log_residual),
            "aic": _num(self.aic),
            "bic": _num(self.bic),
            "conditions": dict(self.conditions),
            "notes": list(self.notes),
        }

    def __str__(self) -> str:
        def one(k: str, v: float, e: float | None, u: str):
            """`k` = `v` (± `e`) `u`: one parameter."""
            err = "" if e is None else f" ± {e:.2g}"
            return f"{k} = {v:.4g}{err}" + (f" {u}" if u else "")

        ps = ", ".join(one(k, *t) for k, t in self.parameters.items())
        return (
            f"{self.name}: rms {self.rms_log_residual:.4g}, k {self.k}, "
            f"BIC {self.bic:.1f}, AIC {self.aic:.1f}; {ps}"
        )


def _model(kind, name) -> _Model:
    for m in MODELS[_check_kind(kind)]:
        if m.name == name:
            return m
    raise ValueError(f"model {name!r} of {kind}: use one of {', '.join(models(kind))}")


# -- validation --------------------------------------------------------------------


def _array(data, key, kind) -> np.ndarray:
    v = np.asarray(data[key], float)
    if v.ndim != 1:
        raise ValueError(f"{kind} {key} has shape {v.shape}: give a 1-D array")
    if not np.all(np.isfinite(v)):
        i = int(np.flatnonzero(~np.isfinite(v))[0])
        raise ValueError(f"{kind} {key}[{i}] = {v[i]}: drop non-finite points")
    return v


def _positive(v, key, kind, fix) -> None:
    bad = np.flatnonzero(v <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{kind} {key}[{i}] = {v[i]:g} is not positive: {fix}")


def _prepare(kind, data, noise_floor) -> _Data:
    """Check the data of a kind (module docstring) and return it as a _Data."""
    keys = KEYS[_check_kind(kind)]
    if not isinstance(data, Mapping) or set(data) != set(keys):
        got = sorted(data) if isinstance(data, Mapping) else type(data).__name__
        raise ValueError(f"{kind} data has keys {got}: give exactly {list(keys)}")
    n_arrays = 3 if kind == "saos" else 2
    arrays = [_array(data, k, kind) for k in keys[:n_arrays]]
    x = arrays[0]
    if any(a.size != x.size for a in arrays):
        sizes = {k: a.size for k, a in zip(keys, arrays)}
        raise ValueError(f"{kind} arrays differ in length {sizes}: give equal lengths")
    if x.size < 4:
        raise ValueError(f"{kind} has {x.size} points: a reference fit needs >= 4")
    _positive(x, keys[0], kind, "drop it (log-spaced data start above zero)")
    if kind in ("relaxation", "startup", "creep") and np.any(np.diff(x) <= 0):
        raise ValueError(f"{kind} times {_arr(x)} must increase strictly")
    if noise_floor is None:
        for k, a in zip(keys[1:], arrays[1:]):
            _positive(a, k, kind, "drop it, or give noise_floor (asinh residuals)")
    elif not (math.isfinite(float(noise_floor)) and noise_floor > 0):
        raise ValueError(f"noise_floor={noise_floor!r}: give a positive value or None")
    cond: tuple[tuple[str, float], ...] = ()
    if n_arrays < len(keys):
        c = keys[-1]
        v = float(data[c])
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{kind} {c}={data[c]!r}: give a positive {c} (its size)")
        cond = ((c, v),)
    y = np.concatenate(arrays[1:])
    if not np.any(y > 0):
        raise ValueError(f"{kind} values {_arr(y)} have no positive value to fit")
    floor = None if noise_floor is None else float(noise_floor)
    return _Data(kind, x, y, cond, floor)


# -- the fit -----------------------------------------------------------------------


def _residual_function(model, d) -> Callable[[np.ndarray], np.ndarray]:
    """r(theta), theta = ln(parameters): ln m - ln d (asinh with a floor)."""
    if d.floor is None:
        target = np.log(d.y)
        tiny = 1e-12 * float(d.y.max())  # as EP-PLY's curves floor a prediction

        def f(v: np.ndarray) -> np.ndarray:
            """ln of the prediction `v`, floored."""
            return np.log(np.maximum(v, tiny))
    else:
        target = np.arcsinh(d.y / d.floor)

        def f(v: np.ndarray) -> np.ndarray:
            """asinh of the prediction `v` over the floor."""
            return np.arcsinh(v / d.floor)

    cond = d.cond

    def resid(theta: np.ndarray):
        """The residuals at log parameters `theta`."""
        with np.errstate(all="ignore"):
            r = f(np.ravel(model.curve(np.exp(theta), d.x, cond))) - target
        return np.nan_to_num(r, nan=1e3, posinf=1e3, neginf=-1e3)

    return resid


def _cost(resid, x) -> float:
    r = resid(x)
    return float(r @ r)


def _starts(model, d, resid, lo, hi, seed, extra=()) -> list[np.ndarray]:
    """The data-driven starts, `extra` ones and seeded ones around the best,
    lowest cost first (natural units in, log parameters out)."""
    inner = (lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    guesses = [np.clip(np.log(np.maximum(np.asarray(p, float), 1e-300)), *inner)
               for p in (*extra, *model.starts(d))]  # fmt: skip
    cost = [_cost(resid, x) for x in guesses]
    best = guesses[int(np.argmin(cost))]
    rng = np.random.default_rng(seed)
    seeded = [np.clip(best + rng.normal(0.0, SEEDED_WIDTH, best.size), *inner)
              for _ in range(SEEDED_STARTS)]  # fmt: skip
    cost += [_cost(resid, x) for x in seeded]
    order = np.argsort(cost, kind="stable")
    every = guesses + seeded
    return [every[i] for i in order]


def _polish(resid, starts, lo, hi, ftol):
    """The lowest-cost least-squares optimum from the first distinct starts.

    Each start is searched by Levenberg-Marquardt in the logistic map of the box,
    theta = lo + (hi - lo)/(1 + e^-u), then polished by the bounded trust-region
    solver in theta itself (which alone crawls along a valley near a bound)."""

    def theta(u: np.ndarray):
        """The bounded parameters of unbounded `u` (a logistic map into [lo, hi])."""
        return lo + (hi - lo) / (1.0 + np.exp(-np.clip(u, -700.0, 700.0)))

    def u_of(x: np.ndarray):
        """The inverse of :func:`theta`."""
        z = np.clip((x - lo) / (hi - lo), 1e-12, 1.0 - 1e-12)
        return np.log(z / (1.0 - z))

    best, tried = None, []
    for x0 in starts:
        if len(tried) == POLISHED:
            break
        if any(np.max(np.abs(x0 - t)) < 0.05 for t in tried):
            continue
        tried.append(x0)
        lm = optimize.least_squares(lambda u: resid(theta(u)), u_of(x0), method="lm",
                                    ftol=ftol, max_nfev=100 * x0.size)  # fmt: skip
        x1 = np.clip(theta(lm.x), lo, hi)
        sol = optimize.least_squares(resid, x1, bounds=(lo, hi), method="trf",
                                     ftol=ftol, x_scale=1.0,
                                     max_nfev=20 * x0.size)  # fmt: skip
        if best is None or sol.cost < best.cost:
            best = sol
    return best


def _errors(resid, sol, lo, hi, n_dof) -> tuple[np.ndarray, np.ndarray]:
    """1-sigma errors of ln(parameters) (nan where undetermined) and the at-bound
    mask, from the central-difference Jacobian at the optimum `sol`."""
    theta = sol.x
    near = np.minimum(theta - lo, hi - theta) < 1e-4 * (hi - lo)
    at = near | (sol.active_mask != 0)
    err = np.full(theta.size, np.nan)
    free = np.flatnonzero(~at)
    r = resid(theta)
    if n_dof < 1 or free.size == 0:
        return err, at
    h = 1e-6
    cols = []
    for i in free:
        e = np.zeros(theta.size)
        e[i] = h
        cols.append((resid(theta + e) - resid(theta - e)) / (2 * h))
    J = np.array(cols).T
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    ok = s > 1e-8 * s[0] if s[0] > 0 else np.zeros_like(s, bool)
    cov = (vt[ok].T / s[ok] ** 2) @ vt[ok] * (r @ r / n_dof)
    null = (
        np.abs(vt[~ok]).max(axis=0) > 1e-3 if np.any(~ok) else np.zeros(free.size, bool)
    )
    sd = np.sqrt(np.diag(cov))
    sd[null] = np.nan
    err[free] = sd
    return err, at


def fit_reference(
    kind: str,
    name: str,
    data: Mapping[str, np.ndarray | float],
    *,
    noise_floor: float | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    starts: Sequence[Sequence[float]] = (),
    seed: int = 0,
) -> ReferenceFit:
    """Fit one reference model (see :func:`fit_references`).

    Args:
        kind, data, noise_floor: as :func:`fit_references`
        name: the model (:func:`models` lists a kind's)
        bounds: {parameter: (lo, hi)} narrowing the default box (natural units)
        starts: further starting points, each all the parameters in order
            (natural units; clipped into the box)
        seed: of the seeded starts (a fit is reproducible)

    Raises:
        ValueError: bad data, an unknown model or parameter, or fewer points than
            the model has parameters
    """
    t0 = time.perf_counter()
    model = _model(kind, name)
    d = _prepare(kind, data, noise_floor)
    if d.y.size <= len(model.params):
        raise ValueError(f"{name} has {len(model.params)} parameters and the data "
                         f"{d.y.size} points: give more points")  # fmt: skip
    lo, hi = (np.log(b) for b in model.box(d))
    names = [p for p, _ in model.params]
    for p, (a, b) in (bounds or {}).items():
        if p not in names or not 0 < a < b:
            raise ValueError(f"bounds[{p!r}] = {(a, b)}: give 0 < lo < hi for one of "
                             f"{names}")  # fmt: skip
        lo[names.index(p)], hi[names.index(p)] = math.log(a), math.log(b)
    resid = _residual_function(model, d)
    # stop when the cost changes by < 0.01 of chi^2 (as the EP-PLY polish)
    ftol = 0.01 / max(d.y.size - lo.size, 1)
    every = _starts(model, d, resid, lo, hi, seed, starts)
    sol = _polish(resid, every, lo, hi, ftol)
    theta = sol.x
    r = resid(theta)
    n_dof = r.size - theta.size
    err, at = _errors(resid, sol, lo, hi, n_dof)
    return _result(model, d, theta, err, at, r, (lo, hi), time.perf_counter() - t0)


def _result(model, d, theta, err, at, r, box, seconds) -> ReferenceFit:
    from .flow import information_criteria  # lazily: flow will import this module

    values, (lo, hi) = np.exp(theta), box
    params, notes = {}, []
    for i, (p, unit) in enumerate(model.params):
        e = None if (at[i] or not math.isfinite(err[i])) else float(values[i] * err[i])
        params[p] = (float(values[i]), e, unit)
        if at[i]:
            side = "lower" if theta[i] - lo[i] < hi[i] - theta[i] else "upper"
            notes.append(f"{p} = {values[i]:.3g} {unit} is at the {side} bound of its "
                         "box: the data do not bound it there")  # fmt: skip
        elif e is None:
            notes.append(f"{p} is not determined by these data (only in a "
                         "combination with others)")  # fmt: skip
    k = len(model.params) + 1
    bic, aic = information_criteria(r, k)
    return ReferenceFit(
        model.name, model.formula, params, k, int(r.size),
        float(np.sqrt(np.mean(r**2))), float(aic), float(bic), d.kind, d.cond,
        tuple(notes), seconds,
    )  # fmt: skip


def fit_references(
    kind: str,
    data: Mapping[str, np.ndarray | float],
    *,
    noise_floor: float | None = None,
) -> tuple[ReferenceFit, ...]:
    """Fit every reference model of a data kind to the same points.

    Args:
        kind: "flow_curve", "relaxation", "saos", "startup" or "creep"
        data: by kind, exactly these keys (SI units, 1-D arrays of equal length):
            flow_curve: rates [1/s], stress [Pa]; relaxation: times [s], values
            [Pa] (G(t) or stress); saos: omega [rad/s], storage [Pa], loss [Pa];
            startup: times [s], stress [Pa], rate [1/s] (a positive number);
            creep: times [s], strain, stress [Pa] (a positive number)
        noise_floor: None: log residuals, the values must be positive; a value c
            (the data's unit): asinh(m/c) - asinh(d/c) residuals, the values may
            cross zero

    Returns:
        one :class:`ReferenceFit` per model of the kind (module docstring), in
        that order; a model with as many parameters as points is left out. A
        model that contains another (HB + solvent contains HB, which contains
        Bingham; KWW contains Maxwell, ...) is started from that one's optimum
        too, so it never fits worse

    Raises:
        ValueError: a one-line message naming the bad value and the fix
    """
    d = _prepare(kind, data, noise_floor)
    fits: dict[str, ReferenceFit] = {}
    for m in MODELS[kind]:
        if d.y.size <= len(m.params):
            continue
        nested = fits.get(m.nests[0]) if m.nests else None
        extra = (
            [m.nests[1]([v[0] for v in nested.parameters.values()])]
            if nested and m.nests
            else []
        )
        fits[m.name] = fit_reference(kind, m.name, data, noise_floor=noise_floor,
                                     starts=extra)  # fmt: skip
    return tuple(fits.values())

r"""Derived rheological quantities: zero-shear viscosity, the epsilon flow-curve form
and the plateau onset. Model units unless a :class:`~epply_pde.units.Scaling` is
given (then Pa s and 1/s).

Zero-shear viscosity, derivation [derived here; the paper's definition is
:math:`\eta_0 = \lim_{\dot\gamma\to0}\sigma/\dot\gamma = \int_0^\infty\sigma\,dt/
\gamma_{step}`, Owens 2025, end matter "Zero-shear viscosity"]. At zero rate the
rest state is :math:`P_r = C u`, :math:`u = P_0/r`, :math:`C = 1/\int u`. A step
:math:`\gamma` shifts it; at zero rate every element relaxes at its own rate and the
reborn ones are symmetric (they carry no stress), so for a symmetric well

.. math::
    \sigma_\gamma(t) = G\int y\,P_r(y - \gamma)\,e^{-r(y)t}\,dy, \qquad
    G(t) = \partial_\gamma\sigma_\gamma\big|_0 = -G\int y\,P_r'(y)\,e^{-r(y)t}dy,

and the linear-response identity gives

.. math::
    \eta_0 = \int_0^\infty G(t)\,dt = -G\int \frac{y\,P_r'(y)}{r(y)}\,dy
    = G\,\frac{\int P_0\,(1 + y^2/\ell_0^2)\,/\,2r^2\;dy}{\int P_0/r\;dy},

the last form by parts (:math:`yP_0r'/r^3 = -yP_0\,(1/2r^2)'`). It needs no
derivative of :math:`r`, and it holds where the rate jumps (top hat): the jump of
:math:`P_r` at an edge :math:`b` contributes :math:`-b\,\Delta P_r(1/r(b^-) +
1/r(b^+))/2` to the middle form (the central derivative), which the boundary terms
of the integration by parts cancel exactly. The same number follows from the first
order of the steady state in :math:`\dot\gamma` (:math:`\dot\gamma P_r' = -rP_1 +
P_0Y_1`, so :math:`\sigma_1 = -\int yP_r'/r`, and the slow steady state gives the
jump sum through its two boundary layers): both routes are implemented
(:func:`zero_shear_viscosity`) and tested against each other and against the
closed form of the top hat.

Small-eps limit (derived). As :math:`\varepsilon \to 0` at fixed :math:`\ell_0`
(:math:`\ell_y = 1`), with :math:`w = \int_{-1}^{1}P_0` the post-hop mass inside the
well,

.. math::
    \varepsilon\,\eta_0 \to G\Big(1 - \frac{P_0(1)}{w}\Big),

for any well that is :math:`\varepsilon` inside and rises outside: the inside gives
:math:`(w - 2P_0(1))/w` and each edge, where the rate climbs from
:math:`\varepsilon`, gives :math:`P_0(1)/2w`. The paper's
:math:`\eta_0 = 2\sigma_y/\varepsilon` [Owens 2025, SI eq. flowcurve] instead has
:math:`2\sigma_y = 1 - \langle s^2\rangle_{well} = 1 - \ell_0^2 + 2\ell_0^2P_0(1)/w`
(end-matter yield stress). The two agree only as :math:`\ell_0 \to 0`; at
:math:`\ell_0 = 0.65` they differ by 3.5 % (:func:`eta0_small_eps`).
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
from scipy import integrate, optimize
from scipy.special import erf

from .model import EPPLY
from .steady import flow_curve, steady_state
from .units import Scaling

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

METHODS = ("linear_response", "flow_curve")


def _check_model(model) -> EPPLY:
    if not isinstance(model, EPPLY):
        msg = f"model must be an EPPLY instance, not {type(model).__name__}"
        raise TypeError(msg)
    if not model.well.symmetric:
        msg = (
            f"the well {model.well.name!r} is not symmetric; the zero-shear "
            "identities here need r(-l) = r(l)"
        )
        raise NotImplementedError(msg)
    model.check_supported("the zero-shear viscosity")
    return model


def _to_pa_s(value: float, scaling: Scaling | None) -> float:
    if scaling is None:
        return float(value)
    if not isinstance(scaling, Scaling):
        msg = f"scaling must be a units.Scaling, not {type(scaling).__name__}"
        raise TypeError(msg)
    return float(scaling.viscosity_pa_s(value))


# ------------------------------------------------------------- zero-shear viscosity


def _split_points(model: EPPLY, hi: float) -> np.ndarray:
    """Points on [0, hi] where quad should split: 0, the breakpoints, and points
    approaching each breakpoint geometrically from both sides (narrow features of
    width ~ eps**(1/nu) sit there)."""
    ly = model.l_y
    bps = {abs(b) * ly for b in model.well.breakpoints} | {ly}
    pts = {0.0, hi}
    for b in bps:
        if not 0 < b < hi:
            continue
        pts.add(b)
        for k in range(1, 40):
            d = ly * 2.0**-k
            pts.update(p for p in (b - d, b + d) if 0 < p < hi)
        d = ly
        while b + d < hi:  # geometric outward, for the rising flank
            pts.add(b + d)
            d *= 2.0
    return np.array(sorted(pts))


def _eta0_linear_response(model: EPPLY) -> float:
    """eta0 = G int P0 (1 + y^2/l0^2) / 2r^2 / int P0/r by adaptive quadrature on
    y >= 0 (both integrands are even; see the module docstring)."""
    l0, G = model.l0, model.modulus
    hi = max(abs(b) for b in (*model.well.breakpoints, 1.0)) * model.l_y + 16.0 * l0
    pts = _split_points(model, hi)

    def p0(y: float):
        """The post-hop density P0(y), unnormalised."""
        return math.exp(-0.5 * (y / l0) ** 2)  # the normalisation cancels

    def rate(y: float):
        """r(y)."""
        return float(model.rate(y))

    def den(y: float):
        """P0/r: the denominator's integrand."""
        return p0(y) / rate(y)

    def num(y: float):
        """P0 (1 + y^2/l0^2) / (2 r^2): the numerator's integrand."""
        return p0(y) * (1.0 + (y / l0) ** 2) / (2.0 * rate(y) ** 2)

    top = bottom = 0.0
    opts = {"epsabs": 0.0, "epsrel": 1e-11, "limit": 200}
    with warnings.catch_warnings():
        # nu < 1 puts an integrable cusp at the edge; quad converges but warns
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        for a, b in zip(pts[:-1], pts[1:]):
            top += integrate.quad(num, a, b, **opts)[0]
            bottom += integrate.quad(den, a, b, **opts)[0]
    return G * top / bottom


def _eta0_flow_curve(model: EPPLY, rel_rate: float = 1e-5) -> float:
    """eta0 from the exact flow curve at gdot = c and 2c (c = rel_rate * eps).

    sigma/gdot = eta0 + a gdot + ...: the linear term is there (the boundary layers
    at the well edges depend on the direction of shear, so sigma is odd but not
    analytic at 0); one Richardson step removes it. The edge layers add slower,
    non-integer powers (visible for nu <= 1), hence the tiny c: the steady state is
    exact there too."""
    c = rel_rate * model.eps
    f1 = steady_state(model, c).stress / c
    f2 = steady_state(model, 2 * c).stress / (2 * c)
    return 2 * f1 - f2


def zero_shear_viscosity(
    model: EPPLY, *, method: str = "linear_response", scaling: Scaling | None = None
) -> float:
    r"""The exact zero-shear viscosity :math:`\eta_0 = \lim_{\dot\gamma\to0}
    \sigma/\dot\gamma` of the model [definition: Owens 2025, end matter].

    Args:
        model: the material (symmetric well)
        method: ``"linear_response"`` (default): :math:`\eta_0 = \int_0^\infty G(t)dt`
            of the rest state in closed form, by adaptive quadrature (see the module
            docstring for the derivation); ``"flow_curve"``: the exact steady stress
            at :math:`\dot\gamma/\varepsilon = 10^{-5}` and :math:`2\cdot10^{-5}`,
            Richardson-extrapolated (:math:`\sigma/\dot\gamma = \eta_0 +
            a\dot\gamma + \ldots`). They agree to ~1e-6 (tested).
        scaling: convert to Pa s (:meth:`Scaling.viscosity_pa_s`)

    Returns:
        :math:`\eta_0` in model units (:math:`G\,\tau_0`), or Pa s with `scaling`.
        For eps = 0 it returns ``math.inf``: elements inside the well never yield
        at rest, the flow curve tends to the yield stress
        (:func:`epply_pde.analytic.yield_stress`), and :math:`\sigma/\dot\gamma`
        diverges as :math:`\sigma_y/\dot\gamma`.

    Raises:
        ValueError: for an unknown method
    """
    model = _check_model(model)
    if method not in METHODS:
        msg = f"method={method!r}: use one of {', '.join(METHODS)}"
        raise ValueError(msg)
    if model.eps <= 0:
        return math.inf
    if method == "linear_response":
        eta = _eta0_linear_response(model)
    else:
        eta = _eta0_flow_curve(model)
    return _to_pa_s(eta, scaling)


def eta0_small_eps(model: EPPLY, *, scaling: Scaling | None = None) -> float:
    r"""The small-eps asymptote :math:`\eta_0 \approx G(1 - P_0(\ell_y)\ell_y/w)
    /\varepsilon`, :math:`w = \mathrm{erf}(\ell_y/\ell_0\sqrt2)` (derived, see the
    module docstring; the relative error vanishes as eps -> 0, like
    :math:`\varepsilon^{1/\nu}` for the power law).

    Returns ``math.inf`` for eps = 0.
    """
    model = _check_model(model)
    if model.eps <= 0:
        return math.inf
    a = model.l0 / model.l_y
    w = erf(1.0 / (a * math.sqrt(2.0)))
    p01 = math.exp(-0.5 / a**2) / (a * math.sqrt(2.0 * math.pi))
    return _to_pa_s(model.modulus * (1.0 - p01 / w) / model.eps, scaling)


def eta0_eps_form(
    sigma_y: float, eps: float, *, scaling: Scaling | None = None
) -> float:
    r""":math:`\eta_0 = 2\sigma_y/\varepsilon`, the paper's route through the SI form
    :math:`\sigma = (\sigma_y + k\dot\gamma^n)/(1 + \varepsilon/2\dot\gamma)`
    [Owens 2025, SI eq. flowcurve and end matter "Zero-shear viscosity"].

    Args:
        sigma_y: the yield stress (model stress units)
        eps: the background fluidity (model rate units, 1/tau0)
        scaling: convert to Pa s: :math:`2\hat\sigma_y\tau_0/\varepsilon`

    It is not the exact :math:`\eta_0` of the model (:func:`zero_shear_viscosity`):
    see the module docstring.
    """
    sy = float(sigma_y)
    e = float(eps)
    if not (math.isfinite(sy) and sy > 0):
        msg = f"sigma_y={sigma_y!r} must be a positive finite number"
        raise ValueError(msg)
    if not (math.isfinite(e) and e >= 0):
        msg = f"eps={eps!r} must be a finite number >= 0"
        raise ValueError(msg)
    if e == 0:
        return math.inf
    return _to_pa_s(2.0 * sy / e, scaling)


# ------------------------------------------------------- eta0 from a relaxation


@dataclasses.dataclass(frozen=True)
class RelaxationIntegral:
    r""":math:`\eta_0 = \int_0^\infty\sigma\,dt/\gamma_{step}` split into what was
    measured and what was extrapolated.

    Attributes:
        eta0: head + measured + tail (stress x time / strain units of the input)
        measured: the integral over the recorded times [t_1, t_N]
        head: :math:`\sigma(t_1)t_1/\gamma`: constant extrapolation to t = 0 (the
            instantaneous response is the elastic plateau)
        tail: the integral of the fitted tail from t_N to infinity (inf if the fit
            does not decay fast enough; 0 with ``tail="none"``)
        tail_model: "exponential", "power_law" or "none"
        tail_params: the fit: ``tau`` (exponential) or ``alpha`` (power law), the
            window start ``fit_from`` and the number of points used
    """

    eta0: float
    measured: float
    head: float
    tail: float
    tail_model: str
    tail_params: dict

    @property
    def tail_fraction(self) -> float:
        """float: tail / eta0: the share of eta0 beyond the last point."""
        return self.tail / self.eta0 if self.eta0 else math.nan

    @property
    def unmeasured_fraction(self) -> float:
        """float: (head + tail) / eta0: the share that was not measured."""
        return (self.head + self.tail) / self.eta0 if self.eta0 else math.nan


TAILS = ("exponential", "power_law", "none")


def eta0_from_relaxation(
    times: ArrayLike,
    stress: ArrayLike,
    step: float,
    *,
    tail: str = "exponential",
    fit_from: float | None = None,
) -> RelaxationIntegral:
    r""":math:`\eta_0 = \int_0^\infty \sigma(t)\,dt/\gamma_{step}` of a measured or
    simulated stress relaxation [Owens 2025, end matter "Zero-shear viscosity"].

    The recorded part is integrated by Simpson's rule in :math:`\ln t` of
    :math:`\sigma t` (4th order on log-spaced data; exact for
    :math:`\sigma \propto t^{-1}`). Before the first point the stress is taken
    constant (:math:`\sigma(t_1)t_1`); after the last point a fit of the points with
    :math:`t \ge` `fit_from` is integrated analytically:

    * ``"exponential"``: :math:`\sigma = B e^{-t/\tau}`, tail
      :math:`\sigma_{fit}(t_N)\tau`;
    * ``"power_law"``: :math:`\sigma = A t^{-\alpha}`, tail
      :math:`\sigma_{fit}(t_N)t_N/(\alpha - 1)`, infinite for :math:`\alpha \le 1`;
    * ``"none"``: no tail (a lower bound for a positive decay).

    For a relaxation modulus G(t) pass ``step=1``. Read
    :attr:`RelaxationIntegral.tail_fraction` before trusting the number: a tail
    fraction of more than a few per cent means the data stop too early.

    Args:
        times: increasing times > 0 (any unit)
        stress: the stress at `times` (any unit; the tail window must not change
            sign)
        step: the step strain (nonzero)
        tail: the tail model
        fit_from: start of the tail window (default: the last half decade,
            :math:`t_N/\sqrt{10}`, and at least the last 5 points)

    Raises:
        ValueError: for bad input (the message names the value and the fix)
    """
    t, s, g = _relaxation_input(times, stress, step, tail)
    measured = float(integrate.simpson(s * t, x=np.log(t)))
    head = float(s[0] * t[0])
    params: dict = {}
    tail_value = 0.0
    if tail != "none":
        tail_value, params = _tail_integral(t, s, tail, fit_from)
    total = head + measured + tail_value
    return RelaxationIntegral(
        eta0=total / g,
        measured=measured / g,
        head=head / g,
        tail=tail_value / g,
        tail_model=tail,
        tail_params=params,
    )


def _relaxation_input(
    times: np.typing.ArrayLike, stress: np.typing.ArrayLike, step: float, tail: str
) -> tuple[np.ndarray, np.ndarray, float]:
    """(times, stress, step) of :func:`eta0_from_relaxation`, checked (ValueError
    naming the bad value and the fix)."""
    t = np.asarray(times, float)
    s = np.asarray(stress, float)
    if t.ndim != 1 or t.shape != s.shape or len(t) < 5:
        msg = "times and stress must be 1D arrays of equal length, >= 5 points"
        raise ValueError(msg)
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(s))):
        raise ValueError("times and stress must be finite (drop NaN rows first)")
    if t[0] <= 0 or np.any(np.diff(t) <= 0):
        msg = "times must be positive and strictly increasing (sort them, drop t<=0)"
        raise ValueError(msg)
    g = float(step)
    if not math.isfinite(g) or g == 0:
        msg = f"step={step!r} must be a finite nonzero strain (use 1 for G(t))"
        raise ValueError(msg)
    if tail not in TAILS:
        msg = f"tail={tail!r}: use one of {', '.join(TAILS)}"
        raise ValueError(msg)
    return t, s, g


def _tail_integral(
    t: np.ndarray, s: np.ndarray, tail: str, fit_from: float | None
) -> tuple[float, dict]:
    """The integral of σ past the last point, t[-1], of the `tail` model
    (``"exponential"`` or ``"power_law"``) fitted to the points from `fit_from`
    (default: the last half decade, at least 5 points), and the fit's
    parameters (see :func:`eta0_from_relaxation`)."""
    start = t[-1] / math.sqrt(10.0) if fit_from is None else float(fit_from)
    sel = t >= start
    if sel.sum() < 5:
        sel = np.zeros_like(sel)
        sel[-5:] = True
    ts, ss = t[sel], s[sel]
    sign = np.sign(ss[-1])
    if sign == 0 or np.any(np.sign(ss) != sign):
        msg = (
            "the stress changes sign (or is zero) in the tail window "
            f"t >= {ts[0]:g}; move fit_from or use tail='none'"
        )
        raise ValueError(msg)
    y = np.log(sign * ss)
    params: dict = {"fit_from": float(ts[0]), "points": int(sel.sum())}
    if tail == "exponential":
        slope, icpt = np.polyfit(ts, y, 1)
        if slope >= 0:
            params["tau"] = math.inf
            return math.inf, params
        tau = -1.0 / slope
        params["tau"] = float(tau)
        return sign * math.exp(icpt + slope * t[-1]) * tau, params
    slope, icpt = np.polyfit(np.log(ts), y, 1)
    alpha = -slope
    params["alpha"] = float(alpha)
    if alpha <= 1:
        return math.inf, params
    fit_end = math.exp(icpt + slope * math.log(t[-1]))
    return sign * fit_end * t[-1] / (alpha - 1.0), params


# --------------------------------------------------------- the eps flow-curve form


@dataclasses.dataclass(frozen=True)
class EpsFormFit:
    r"""A fit of :math:`\sigma = (\sigma_y + k\dot\gamma^n)/(1 + \varepsilon/2
    \dot\gamma)` [Owens 2025, SI eq. flowcurve] to a flow curve.

    Attributes:
        sigma_y, k, n, eps: the parameters (eps fixed unless fitted)
        rates, stress: the fitted flow curve
        max_rel_dev: :math:`\max|\sigma_{fit}/\sigma - 1|` (the "zero error" of the
            paper would be 0)
        rms_rel_dev: the root mean square of :math:`\sigma_{fit}/\sigma - 1`
    """

    sigma_y: float
    k: float
    n: float
    eps: float
    rates: np.ndarray
    stress: np.ndarray
    max_rel_dev: float
    rms_rel_dev: float

    def __call__(self, rates):
        g = np.asarray(rates, float)
        return (self.sigma_y + self.k * g**self.n) / (1.0 + self.eps / (2.0 * g))

    @property
    def eta0(self) -> float:
        r"""float: the form's :math:`\lim\sigma/\dot\gamma = 2\sigma_y/\varepsilon`."""
        return eta0_eps_form(self.sigma_y, self.eps)


def fit_eps_form(
    rates: ArrayLike, stress: ArrayLike, *, eps: float | None = None
) -> EpsFormFit:
    r"""Fit the SI eps form to a flow curve by least squares in :math:`\ln\sigma`.

    Args:
        rates, stress: positive rates and stresses (consistent units)
        eps: hold the fluidity fixed at this value (same rate unit as `rates`);
            ``None`` fits it as a fourth parameter

    Raises:
        ValueError: for fewer points than parameters + 1, or non-positive values
    """
    g = np.asarray(rates, float)
    s = np.asarray(stress, float)
    npar = 3 if eps is not None else 4
    if g.ndim != 1 or g.shape != s.shape or len(g) <= npar:
        msg = f"need more than {npar} (rate, stress) pairs of equal length"
        raise ValueError(msg)
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(s))):
        raise ValueError("rates and stresses must be finite")
    if np.any(g <= 0) or np.any(s <= 0):
        raise ValueError("the eps form needs positive rates and stresses")
    if eps is not None and not (math.isfinite(float(eps)) and float(eps) >= 0):
        msg = f"eps={eps!r} must be a finite number >= 0 (or None to fit it)"
        raise ValueError(msg)
    ls = np.log(s)

    def unpack(p: np.ndarray):
        """(sigma_y, k, n, eps) of the parameter vector `p` (logs of sigma_y, k,
        eps)."""
        e = float(eps) if eps is not None else math.exp(p[3])
        return math.exp(p[0]), math.exp(p[1]), p[2], e

    def resid(p: np.ndarray):
        """ln(eps form) - ln(stress) at the parameters `p`."""
        sy, k, n, e = unpack(p)
        return np.log(sy + k * g**n) - np.log1p(e / (2.0 * g)) - ls

    # start: the plateau from the middle of the curve, the high-rate slope; bounds
    # keep exp() finite (they lie decades beyond any sensible value)
    lo_s, hi_s = math.log(s.min()), math.log(s.max())
    lo_g, hi_g = math.log(g.min()), math.log(g.max())
    lower = [lo_s - 20, -60.0, 0.01] + ([lo_g - 20] if eps is None else [])
    upper = [hi_s + 20, 60.0, 3.0] + ([hi_g + 20] if eps is None else [])
    e0 = 2.0 * g[0] * s[0] / np.median(s) if eps is None else float(eps)
    best = None
    for n0 in (0.2, 0.35, 0.5, 0.8):
        sy0 = float(np.median(s))
        k0 = max(float(s[-1] - sy0), 1e-3 * sy0) / g[-1] ** n0
        p0 = [math.log(sy0), math.log(k0), n0]
        if eps is None:
            p0.append(math.log(max(e0, 1e-300)))
        start = np.clip(p0, np.array(lower) + 1e-9, np.array(upper) - 1e-9)
        sol = optimize.least_squares(
            resid, start, bounds=(lower, upper), x_scale="jac", xtol=1e-14, ftol=1e-14
        )
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None  # four starts were tried
    sy, k, n, e = unpack(best.x)
    fit = (sy + k * g**n) / (1.0 + e / (2.0 * g))
    dev = fit / s - 1.0
    return EpsFormFit(
        sigma_y=sy,
        k=k,
        n=float(n),
        eps=e,
        rates=g,
        stress=s,
        max_rel_dev=float(np.max(np.abs(dev))),
        rms_rel_dev=float(np.sqrt(np.mean(dev**2))),
    )


def default_rates(model: EPPLY, high: float = 1e2, per_decade: int = 8):
    """Rates from 1e-3 eps (the Newtonian branch) to `high`, `per_decade` a decade."""
    lo = 1e-3 * model.eps if model.eps > 0 else 1e-6
    n = int(round(per_decade * math.log10(high / lo))) + 1
    return np.geomspace(lo, high, n)


def fit_eps_flow_curve(
    model: EPPLY, rates: ArrayLike | None = None, *, free_eps: bool = False
) -> EpsFormFit:
    r"""Fit the SI eps form to the model's exact flow curve [Owens 2025, SI: "found
    by fitting EP-PLY model outputs with zero error"].

    Args:
        model: the material (eps > 0)
        rates: the rates of the flow curve (default :func:`default_rates`: from
            1e-3 eps, on the Newtonian branch, to 100)
        free_eps: fit eps too (default: hold it at the model's eps)

    Returns:
        :class:`EpsFormFit`; its ``max_rel_dev`` is the error the paper calls zero.
    """
    model = _check_model(model)
    if model.eps <= 0:
        msg = "the eps form needs eps > 0; for eps = 0 fit Herschel-Bulkley instead"
        raise ValueError(msg)
    g = default_rates(model) if rates is None else np.asarray(rates, float)
    s = flow_curve(model, g)
    return fit_eps_form(g, s, eps=None if free_eps else model.eps)


# ------------------------------------------------------------------ plateau onset


def plateau_onset(
    model: EPPLY,
    fraction: float = 0.9,
    *,
    scaling: Scaling | None = None,
) -> float:
    r"""The rate above which the eps > 0 flow curve is within `fraction` of its
    yield-stress plateau [Owens 2025, SI: "reduces the yield stress plateau in the
    flow curve to begin at approximately gdot >~ 30/eps"].

    The plateau is the eps = 0 flow curve of the same material, so the criterion is
    :math:`\sigma_\varepsilon(\dot\gamma)/\sigma_0(\dot\gamma) \ge` `fraction`
    (the ratio rises monotonically from 0 to 1). For the SI eps form this ratio is
    :math:`1/(1 + \varepsilon/2\dot\gamma)`, whose onset is
    :math:`\dot\gamma = \varepsilon f/(2(1 - f))` (4.5 eps at f = 0.9, 30 eps at
    f = 60/61).

    Args:
        model: the material (eps > 0; its well must have an ``eps`` parameter)
        fraction: the criterion, 0 < fraction < 1
        scaling: return 1/s instead of model rate units

    Raises:
        ValueError: for eps = 0, a fraction outside (0, 1), or no crossing below
            rate min(1e4, 1e4 eps)
    """
    model = _check_model(model)
    f = float(fraction)
    if not (0 < f < 1):
        msg = f"fraction={fraction!r} must lie strictly between 0 and 1"
        raise ValueError(msg)
    if model.eps <= 0:
        msg = "eps = 0 has a true yield stress: the plateau starts at gdot = 0"
        raise ValueError(msg)
    base = model.replace(eps=0.0)

    def gap(lg: float):
        """The steady stress at rate e^lg over that at eps = 0, less `fraction`."""
        g = math.exp(lg)
        return steady_state(model, g).stress / steady_state(base, g).stress - f

    top = min(1e4, 1e4 * model.eps)
    grid = np.linspace(math.log(1e-3 * model.eps), math.log(top), 60)
    vals = np.array([gap(x) for x in grid])
    above = np.nonzero(vals < 0)[0]
    if above.size == 0 or above[-1] == len(grid) - 1:
        msg = f"the flow curve does not reach {f:g} of its plateau below {top:g}"
        raise ValueError(msg)
    i = above[-1]
    lg = optimize.brentq(gap, grid[i], grid[i + 1], xtol=1e-13, rtol=1e-13)
    rate = math.exp(lg)
    return float(scaling.rate_per_s(rate)) if scaling is not None else rate


__all__ = [
    "METHODS",
    "TAILS",
    "EpsFormFit",
    "RelaxationIntegral",
    "default_rates",
    "eta0_eps_form",
    "eta0_from_relaxation",
    "eta0_small_eps",
    "fit_eps_flow_curve",
    "fit_eps_form",
    "plateau_onset",
    "zero_shear_viscosity",
]

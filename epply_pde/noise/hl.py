r"""Closed forms of the Hebraud-Lequeux (HL) model, derived here.

HL [Hebraud & Lequeux, PRL 81, 2934 (1998)] is the EP-PLY top hat (rate
:math:`1/\tau` beyond :math:`|\ell| = \ell_y`, 0 inside) with rebirth exactly at 0
and mechanical noise :math:`D = \alpha Y`: ``EPPLY.from_params("top_hat", tau=tau,
l0=0, l_y=l_y, alpha=alpha)``. In reduced units (:math:`\ell_y = \tau = G = 1`,
:math:`a = \alpha/\ell_y^2`, rate :math:`\dot\gamma\tau/\ell_y`, stress in
:math:`G\ell_y`, viscosity in :math:`G\tau`):

* **yield stress**, :math:`a < 1/2`: as :math:`\dot\gamma \to 0` at fixed a,
  :math:`D = \delta\dot\gamma`; the exit time of a drift-diffusion from 0 out of
  :math:`[-1, 1]` is :math:`T = \tanh(1/2\delta)/\dot\gamma` and the self-consistency
  :math:`DT = a` reads :math:`\delta\tanh(1/2\delta) = a`; Dynkin's formula for
  :math:`\ell^2/2` gives the time-integrated strain :math:`(1/2 - \delta\dot\gamma
  T)/\dot\gamma`, so

  .. math:: \sigma_y = (\tfrac12 - a)\,\delta/a,

  1/2 at a = 0 and :math:`\sqrt{(1/2 - a)/6}` as :math:`a \to 1/2`
  (:func:`yield_stress`);
* **the square root**, :math:`a < 1/2`: the outer layers of width
  :math:`\sqrt{D\tau}` widen the well to :math:`w = 1 + \sqrt{\delta\dot\gamma}`,
  :math:`\sigma(w) = w(w^2/2 - a)\,\delta_w/a` with :math:`\delta_w
  \tanh(1/2\delta_w) = a/w^2`, so :math:`\sigma - \sigma_y \simeq k\sqrt{\dot\gamma}`
  with :math:`k = [(3/2 - a)\delta/a - (1 - 2a)/f'(\delta)]\sqrt\delta`,
  :math:`f(\delta) = \delta\tanh(1/2\delta)` (:func:`root_coefficient`);
* **a = 1/2**: :math:`DT = 1/2 + \sqrt D - \dot\gamma^2/24D^2 + \dots = 1/2` gives
  :math:`D = (\dot\gamma^2/24)^{2/5}` and :math:`\sigma = \dot\gamma/12D =
  (24^{2/5}/12)\,\dot\gamma^{1/5}` (:func:`critical_stress`);
* **Newtonian**, :math:`a > 1/2`: at rest :math:`D_0 = ((\sqrt{4a - 1} - 1)/2)^2`
  (:func:`rest_diffusivity`), and the viscosity, from the first order in
  :math:`\dot\gamma` of the steady state and equally from the linear response at
  zero frequency,

  .. math:: \eta = \frac{2b^4 + 2b^3 + b^2 + b/3 + 1/12}{b^2(2b^2 + 2b + 1)},
      \qquad b = \sqrt{D_0},

  which diverges as :math:`1/12(a - 1/2)^2` (:func:`viscosity`);
* **linear response**, :math:`a > 1/2`: a small step keeps P odd about the rest
  state, so Y and D do not change and the response is the relaxation of the
  self-adjoint :math:`D_0\partial^2 - r`; its Laplace transform, solved piecewise,
  gives the complex modulus :math:`G^*(\omega) = i\omega\hat G(i\omega)`
  (:func:`complex_modulus`), with :math:`G^*/i\omega \to \eta` and
  :math:`G^* \to G`;
* **small noise** at a fixed rate: :math:`\sigma = (1/2 + \dot\gamma +
  \dot\gamma^2)/(1 + \dot\gamma) - a/2(1 + \dot\gamma)^3 + O(a^2)`
  (:func:`small_noise_slope`). The limits do not commute: this needs
  :math:`a \ll \dot\gamma`; at fixed a the yield stress is :math:`1/2 - a`.

Each is checked against the exact steady state in ``tests/test_noise.py``. HL's
yield stress for :math:`a < 1/2`, the exponent 1/2, :math:`\dot\gamma^{1/5}` at
:math:`a = 1/2` and Newtonian flow beyond are as published [Hebraud & Lequeux
1998; Olivier & Renardy, SIAM J. Appl. Math. 71 (2011)]; the prefactors above are
derived here. The aging law :math:`D \sim 1/t^2` [Sollich, Olivier & Bresch, J.
Phys. A 50 (2017)] needs time stepping with noise and is not checked yet.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

CRITICAL = 0.5  # a_c = alpha_c / l_y^2


def _reduced(alpha, l_y):
    a = float(alpha) / float(l_y) ** 2
    if not (math.isfinite(a) and a > 0):
        msg = f"alpha={alpha!r} must be finite and > 0"
        raise ValueError(msg)
    return a


def _f(d):
    return d * math.tanh(0.5 / d)


def _delta(a: float) -> float:
    """The root of delta tanh(1/2 delta) = a, for 0 < a < 1/2."""
    if not 0 < a < CRITICAL:
        msg = f"a yield stress needs 0 < alpha/l_y^2 < 1/2, not {a:g}"
        raise ValueError(msg)
    hi = max(2.0 * a, 1.0 / math.sqrt(24.0 * (CRITICAL - a)))
    while _f(hi) < a:
        hi *= 2.0
    return brentq(lambda d: _f(d) - a, 0.5 * a, hi, xtol=1e-300, rtol=1e-15)


def yield_stress(alpha: float, *, l_y: float = 1.0, modulus: float = 1.0) -> float:
    """The dynamic yield stress of HL, 0 for alpha >= l_y^2/2."""
    a = _reduced(alpha, l_y)
    if a >= CRITICAL:
        return 0.0
    d = _delta(a)
    return modulus * l_y * (0.5 - a) * d / a


def root_coefficient(
    alpha: float, *, tau: float = 1.0, l_y: float = 1.0, modulus: float = 1.0
) -> float:
    """k in sigma - sigma_y ~ k gdot^(1/2) as gdot -> 0, alpha < l_y^2/2."""
    a = _reduced(alpha, l_y)
    d = _delta(a)
    x = 0.5 / d
    fp = math.tanh(x) - x / math.cosh(x) ** 2
    k = ((1.5 - a) * d / a - (1.0 - 2.0 * a) / fp) * math.sqrt(d)
    return modulus * l_y * k * math.sqrt(tau / l_y)


def critical_stress(
    shear_rate: ArrayLike, *, tau: float = 1.0, l_y: float = 1.0, modulus: float = 1.0
):
    """The leading stress at alpha = l_y^2/2: (24^(2/5)/12) gdot^(1/5)."""
    g = np.asarray(shear_rate, float) * tau / l_y
    return modulus * l_y * 24.0**0.4 / 12.0 * np.abs(g) ** 0.2 * np.sign(g)


def critical_diffusivity(shear_rate: ArrayLike, *, tau: float = 1.0, l_y: float = 1.0):
    """The leading noise D = alpha Y at alpha = l_y^2/2: (gdot^2/24)^(2/5)."""
    g = np.asarray(shear_rate, float) * tau / l_y
    return l_y**2 / tau * (g**2 / 24.0) ** 0.4


def rest_diffusivity(alpha: float, *, tau: float = 1.0, l_y: float = 1.0) -> float:
    """D_0 of the liquid at rest, alpha > l_y^2/2 (0 below)."""
    a = _reduced(alpha, l_y)
    if a <= CRITICAL:
        return 0.0
    b = 0.5 * (math.sqrt(4.0 * a - 1.0) - 1.0)
    return l_y**2 / tau * b * b


def viscosity(
    alpha: float, *, tau: float = 1.0, l_y: float = 1.0, modulus: float = 1.0
) -> float:
    """The Newtonian viscosity of HL for alpha > l_y^2/2."""
    a = _reduced(alpha, l_y)
    if a <= CRITICAL:
        msg = f"HL is Newtonian only for alpha/l_y^2 > 1/2, not {a:g}"
        raise ValueError(msg)
    b = 0.5 * (math.sqrt(4.0 * a - 1.0) - 1.0)
    num = 2 * b**4 + 2 * b**3 + b**2 + b / 3 + 1 / 12
    return modulus * tau * num / (b**2 * (2 * b**2 + 2 * b + 1))


def complex_modulus(
    alpha: float,
    omega: ArrayLike,
    *,
    tau: float = 1.0,
    l_y: float = 1.0,
    modulus: float = 1.0,
):
    """G*(omega) = G' + i G'' of the HL liquid at rest (alpha > l_y^2/2).

    Accurate for omega tau >~ 1e-6 (below, G*/(i omega) is the viscosity).
    """
    a = _reduced(alpha, l_y)
    if a <= CRITICAL:
        msg = f"HL has a rest steady state only for alpha/l_y^2 > 1/2, not {a:g}"
        raise ValueError(msg)
    b = 0.5 * (math.sqrt(4.0 * a - 1.0) - 1.0)
    D = b * b
    s = 1j * np.asarray(omega, float) * tau
    beta = 1.0 / (2.0 * D * (1.0 + 1.0 / b + 1.0 / (2.0 * D)))  # Y0 / 2D
    bs = beta / s
    k = np.sqrt(s / D)
    kap = np.sqrt((1.0 + s) / D)
    eps = np.exp(-k)
    # the odd resolvent on l > 0: bs + P e^{-k(1-l)} - (bs + P eps) e^{-kl} inside,
    # bs e^{-(l-1)/b} + E e^{-kap (l-1)} outside, matched at l = 1
    P = bs * ((kap - k) * eps - 1.0 / b) / (k * (1 + eps**2) + kap * (1 - eps**2))
    E = P * (1.0 - eps**2) - bs * eps
    i1 = 1.0 / k + np.expm1(-k) / k**2
    i2 = -(np.expm1(-k) + k * eps) / k**2
    g_hat = 2.0 * (bs * (0.5 + b + D - i2) + P * (i1 - eps * i2))
    g_hat = g_hat + 2.0 * E * (1.0 / kap + 1.0 / kap**2)
    return modulus * s * g_hat


def small_noise_slope(
    shear_rate: ArrayLike, *, tau: float = 1.0, l_y: float = 1.0, modulus: float = 1.0
):
    """d sigma / d alpha at alpha = 0 and a fixed rate: -1/(2 (1 + gdot tau/l_y)^3)
    in reduced units (valid for alpha/l_y^2 << gdot tau/l_y)."""
    g = np.asarray(shear_rate, float) * tau / l_y
    return -modulus / l_y / (2.0 * (1.0 + g) ** 3)

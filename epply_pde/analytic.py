r"""Closed-form results of the EP-PLY model, derived here, beside the paper's printed
formulas. Model units throughout (:math:`\ell_y = G = 1`, unit rate scale) unless an
argument says otherwise.

Renewal-reward form of the steady state. An element born at :math:`s` under a rate
:math:`\dot\gamma > 0` moves as :math:`\ell = s + \dot\gamma t` and survives with
probability :math:`S = e^{-(R(\ell) - R(s))/\dot\gamma}`. With its expected lifetime
:math:`A(s) = \dot\gamma^{-1}\int_s^\infty S\,d\ell` and time-integrated strain
:math:`B(s) = \dot\gamma^{-1}\int_s^\infty \ell S\,d\ell`, the steady state has

.. math::
    Y = 1/\langle A\rangle, \qquad \sigma = G\langle B\rangle / \langle A\rangle,
    \qquad \langle\cdot\rangle = \int P_0(s)\,\cdot\,ds .

Which printed formulas hold (checked numerically in ``tests/test_analytic.py`` and
``docs/validation.md``):

* end-matter yield stress :math:`\sigma_y(\ell_0)`, eps = 0: **holds** for every
  :math:`\nu`, as the limit :math:`\dot\gamma \to 0` (:func:`yield_stress`);
* eq. (nu1), :math:`\nu = 1`, :math:`\ell_0 \to 0`: **holds** (it is
  :func:`flow_curve_l0_zero` at :math:`\nu = 1`);
* eq. (3curve) with its :math:`\beta`: **does not hold** (:func:`paper_three_part`);
  the correct general-:math:`\nu` curve is :func:`flow_curve_l0_zero`;
* the printed high-rate limit :math:`[(\nu+1)^{2-\nu}]^{1/(1+\nu)}
  \dot\gamma^{1/(1+\nu)}`: **does not hold**, not even for eq. (3curve); the
  exponent :math:`n = 1/(1+\nu)` does (:func:`high_rate_limit`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erf, gamma

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


def yield_stress(l0: ArrayLike):
    r"""The dynamic yield stress :math:`\lim_{\dot\gamma\to0}\sigma` at eps = 0
    [Owens 2025, end matter]:

    .. math::
        \sigma_y = \tfrac12(1 - \ell_0^2) + \frac{\ell_0 e^{-1/2\ell_0^2}}
        {\sqrt{2\pi}\,\mathrm{erf}(1/\ell_0\sqrt2)} .

    Derivation: as :math:`\dot\gamma \to 0`, elements born in the well live a time
    :math:`(1 - s)/\dot\gamma \to \infty` while those born outside yield in O(1), so
    only the well contributes: :math:`\sigma_y = \langle(1-s^2)/2\rangle_w /
    \langle 1 - s\rangle_w` over :math:`|s| < 1`. This holds for any well that is
    zero inside and positive outside, hence for any :math:`\nu \ge 0`. The approach
    is slow: :math:`\sigma - \sigma_y \propto \dot\gamma^{1/(1+\nu)}`.
    Limits: 1/2 as :math:`\ell_0 \to 0`, 1/3 as :math:`\ell_0 \to \infty`.
    """
    l0 = np.asarray(l0, float)
    return 0.5 * (1 - l0**2) + l0 * np.exp(-0.5 / l0**2) / (
        math.sqrt(2 * math.pi) * erf(1 / (l0 * math.sqrt(2)))
    )


def beta(shear_rate: ArrayLike, nu: float):
    r""":math:`\beta = ((\nu+1)\dot\gamma)^{1/(\nu+1)}\,\Gamma(1 + 1/(\nu+1))`, the
    mean strain an element spends beyond the well edge (derived)."""
    m = nu + 1.0
    return (m * np.asarray(shear_rate, float)) ** (1 / m) * gamma(1 + 1 / m)


def flow_curve_l0_zero(shear_rate: ArrayLike, nu: float, *, l0: float = 0.0):
    r"""The exact flow curve of the power-law well for :math:`\ell_0 \to 0`, eps = 0,
    any :math:`\nu \ge 0` (derived here):

    .. math::
        \sigma = \frac{\tfrac12 + \beta + \kappa\beta^2}{1 + \beta}, \qquad
        \kappa = \frac{(\nu+1)\,\Gamma(2/(\nu+1))}{\Gamma(1/(\nu+1))^2}.

    All elements are born at 0, load for a strain 1 to the edge, then spend a strain
    :math:`x` beyond it with survival :math:`e^{-x^{\nu+1}/((\nu+1)\dot\gamma)}`;
    :math:`A = (1 + \beta)/\dot\gamma` and :math:`B = (\tfrac12 + \beta +
    \kappa\beta^2)/\dot\gamma`. At :math:`\nu = 0` (top hat, :math:`\tau = 1`) it is
    the Hebraud-Lequeux result :math:`(\tfrac12 + \dot\gamma + \dot\gamma^2)/(1 +
    \dot\gamma)`; at :math:`\nu = 1` it is the paper's eq. (nu1).

    A narrow Gaussian rebirth of width :math:`\ell_0` changes :math:`\tfrac12` into
    :math:`(1 - \ell_0^2)/2`, exactly as long as :math:`P_0` has no weight outside
    the well (pass `l0` for that first correction).
    """
    m = nu + 1.0
    b = beta(shear_rate, nu)
    kappa = m * gamma(2 / m) / gamma(1 / m) ** 2
    return (0.5 * (1 - l0**2) + b + kappa * b**2) / (1 + b)


def top_hat_flow_curve(
    shear_rate: ArrayLike, *, tau: float = 1.0, l_y: float = 1.0, s: float = 0.0
):
    r"""Steady stress of the top-hat well with rebirth of variance :math:`s^2` lying
    entirely inside the well (units :math:`G = 1`):

    .. math::
        \sigma = \frac{(\ell_y^2 - s^2)/2 + \ell_y\dot\gamma\tau + \dot\gamma^2\tau^2}
        {\ell_y + \dot\gamma\tau}.

    With :math:`A(s) = (\ell_y - s)/\dot\gamma + \tau` and
    :math:`B(s) = (\ell_y^2 - s^2)/2\dot\gamma + \ell_y\tau + \dot\gamma\tau^2` for
    :math:`|s| < \ell_y`; :math:`s = 0` is delta rebirth (Hebraud-Lequeux,
    :math:`\alpha = 0`). The condition is that the rebirth density vanishes outside
    the well; for a Gaussian of width :math:`\ell_0` the error is of the order of
    :math:`\mathrm{erfc}(\ell_y/\ell_0\sqrt2)`.
    """
    g = np.asarray(shear_rate, float) * tau
    return ((l_y**2 - s**2) / 2 + l_y * g + g**2) / (l_y + g)


def high_rate_limit(shear_rate: ArrayLike, nu: float):
    r"""The high-rate asymptote of :func:`flow_curve_l0_zero`,
    :math:`\kappa\beta \propto \dot\gamma^{1/(1+\nu)}` (so :math:`n = 1/(1+\nu)`)."""
    m = nu + 1.0
    kappa = m * gamma(2 / m) / gamma(1 / m) ** 2
    return kappa * beta(shear_rate, nu)


def paper_three_part(shear_rate: ArrayLike, nu: float):
    r"""Eq. (3curve) exactly as printed: :math:`(\tfrac12 + \beta_p +
    \beta_p^2/(\nu+1)^2)/(1 + \beta_p)` with :math:`\beta_p =
    (\dot\gamma/(\nu+1)^\nu)^{1/(\nu+1)}`. Does not match the model."""
    g = np.asarray(shear_rate, float)
    bp = (g / (nu + 1) ** nu) ** (1 / (nu + 1))
    return (0.5 + bp + bp**2 / (nu + 1) ** 2) / (1 + bp)


def paper_nu1(shear_rate: ArrayLike):
    r"""Eq. (nu1) as printed: :math:`(\tfrac12 + \sqrt{\pi\dot\gamma/2} +
    \dot\gamma)/(1 + \sqrt{\pi\dot\gamma/2})`. Holds."""
    g = np.asarray(shear_rate, float)
    b = np.sqrt(np.pi * g / 2)
    return (0.5 + b + g) / (1 + b)


def paper_high_rate_limit(shear_rate: ArrayLike, nu: float):
    r"""The printed high-rate limit
    :math:`[(\nu+1)^{-(\nu-2)}]^{1/(1+\nu)}\dot\gamma^{1/(1+\nu)}`."""
    g = np.asarray(shear_rate, float)
    return ((nu + 1.0) ** (-(nu - 2.0))) ** (1 / (1 + nu)) * g ** (1 / (1 + nu))


def herschel_bulkley(shear_rate: ArrayLike, sigma_y: float, k: float, n: float):
    r"""Herschel-Bulkley: :math:`\sigma_y + k\dot\gamma^n`."""
    return sigma_y + k * np.asarray(shear_rate, float) ** n


def eps_flow_curve(
    shear_rate: ArrayLike, sigma_y: float, k: float, n: float, eps: float
):
    r"""The SI form :math:`(\sigma_y + k\dot\gamma^n)/(1 + \varepsilon/2\dot\gamma)`,
    said to fit the model "with zero error"; it implies :math:`\eta_0 =
    2\sigma_y/\varepsilon`."""
    g = np.asarray(shear_rate, float)
    return (sigma_y + k * g**n) / (1 + eps / (2 * g))

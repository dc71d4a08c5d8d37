"""Derived rheological quantities against closed forms derived here and independent
references (tests/reference.py).

Closed form used below (derived for this test). Top hat r = eps inside |l| < 1 and
rho = eps + 1/tau outside, Gaussian births of width l0, w = erf(1/(l0 sqrt 2)) the
births inside, p = P0(1). The rest state is C P0/r with C = 1/(w/eps + (1-w)/rho).
A step gamma relaxes as sigma(t) = int y P_r(y - gamma) exp(-r(y) t) dy; its slope
G(t) has a smooth part, int y^2 P_r exp(-r t)/l0^2 (from P0' = -y P0/l0^2), and one
term per edge, where P_r jumps by C p (1/rho - 1/eps) and the shifted sliver relaxes
at the mean of exp(-eps t) and exp(-rho t). Integrating over t, with
int_{|y|<1} y^2 P0 = l0^2 (w - 2p):

    eta0 = C [ (w - p)/eps^2 + (1 - w + p)/rho^2 ].

Delta-rebirth limit (l0 -> 0): every element sits at l = 0 and lives 1/eps, so
G(t) = exp(-eps t) and eta0 = 1/eps exactly.
"""

import math

import numpy as np
import pytest
from reference import top_hat_stress
from scipy.optimize import brentq
from scipy.special import erf

import epply_pde as ep
from epply_pde import rheology as rh
from epply_pde.protocols import relaxation_modulus
from epply_pde.units import Scaling


def top_hat_eta0(l0, eps, tau):
    """The closed form of the module docstring."""
    rho = eps + 1.0 / tau
    w = erf(1.0 / (l0 * math.sqrt(2.0)))
    p = math.exp(-0.5 / l0**2) / (l0 * math.sqrt(2.0 * math.pi))
    C = 1.0 / (w / eps + (1.0 - w) / rho)
    return C * ((w - p) / eps**2 + (1.0 - w + p) / rho**2)


@pytest.mark.parametrize(
    ("l0", "eps", "tau"), [(0.35, 0.01, 1.0), (0.8, 0.007, 1.0), (2.0, 0.1, 0.5)]
)
def test_top_hat_eta0_closed_form(l0, eps, tau):
    model = ep.EPPLY.from_params("top_hat", tau=tau, eps=eps, l0=l0)
    exact = top_hat_eta0(l0, eps, tau)
    assert rh.zero_shear_viscosity(model) == pytest.approx(exact, rel=1e-9)
    assert rh.zero_shear_viscosity(model, method="flow_curve") == pytest.approx(
        exact, rel=1e-6
    )


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
def test_eta0_is_the_slope_of_an_independent_flow_curve():
    """Renewal-reward quadrature of the top hat (reference.py), at slow rates:
    sigma/gdot = eta0 + a gdot + ..., extrapolated linearly."""
    l0, eps, tau = 0.65, 0.02, 1.0
    model = ep.EPPLY.from_params("top_hat", tau=tau, eps=eps, l0=l0)
    g = 1e-4 * eps
    f1 = top_hat_stress(l0, g, tau, eps)[0] / g
    f2 = top_hat_stress(l0, 2 * g, tau, eps)[0] / (2 * g)
    assert rh.zero_shear_viscosity(model) == pytest.approx(2 * f1 - f2, rel=1e-6)


@pytest.mark.parametrize("well", [{"nu": 1}, {"nu": 2}, {"nu": 3}])
def test_delta_rebirth_limit(well):
    eps = 0.003
    model = ep.EPPLY.from_params("power_law", l0=0.05, eps=eps, **well)
    assert rh.zero_shear_viscosity(model) * eps == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("nu", [1, 2, 3])
@pytest.mark.parametrize(("eps", "l0"), [(0.1, 0.35), (1e-3, 0.8)])
def test_linear_response_equals_flow_curve_limit(nu, eps, l0):
    model = ep.EPPLY.from_params("power_law", nu=nu, eps=eps, l0=l0)
    a = rh.zero_shear_viscosity(model)
    b = rh.zero_shear_viscosity(model, method="flow_curve")
    assert a == pytest.approx(b, rel=1e-5)


def test_eta0_is_the_integral_of_the_relaxation_modulus(young_foam):
    """G(t) of the rest state on a grid (protocols.relaxation_modulus, a separate
    code path), integrated by eta0_from_relaxation."""
    t = np.geomspace(1e-4, 40 / young_foam.eps, 400)
    _, G = relaxation_modulus(young_foam, "rest", t, grid=ep.make_grid((-9, 9), 4000))
    got = rh.eta0_from_relaxation(t, G, 1.0)
    assert got.eta0 == pytest.approx(rh.zero_shear_viscosity(young_foam), rel=3e-4)
    assert got.tail_fraction < 1e-12  # the record reaches 40 e-folds of the slowest


def test_small_eps_asymptote_converges():
    errors = []
    for eps in (1e-3, 1e-5, 1e-7):
        model = ep.EPPLY.from_params("power_law", nu=2, eps=eps, l0=0.65)
        errors.append(
            abs(rh.eta0_small_eps(model) / rh.zero_shear_viscosity(model) - 1)
        )
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3


def test_eps_zero_has_no_zero_shear_viscosity(carbopol):
    assert rh.zero_shear_viscosity(carbopol) == math.inf
    assert rh.zero_shear_viscosity(carbopol, method="flow_curve") == math.inf
    assert rh.eta0_small_eps(carbopol) == math.inf
    assert rh.eta0_eps_form(0.4, 0.0) == math.inf
    with pytest.raises(ValueError, match="eps > 0"):
        rh.fit_eps_flow_curve(carbopol)
    with pytest.raises(ValueError, match="true yield stress"):
        rh.plateau_onset(carbopol)


def test_physical_units(young_foam):
    sc = Scaling(tau0=22.0, stress_scale=30.0)
    eta = rh.zero_shear_viscosity(young_foam)
    assert rh.zero_shear_viscosity(young_foam, scaling=sc) == pytest.approx(
        eta * 22.0 * 30.0, rel=1e-12
    )
    assert rh.eta0_eps_form(0.4, 0.01, scaling=sc) == pytest.approx(
        2 * 0.4 * 30.0 * 22.0 / 0.01
    )
    with pytest.raises(ValueError, match="method"):
        rh.zero_shear_viscosity(young_foam, method="guess")
    with pytest.raises(ValueError, match="sigma_y"):
        rh.eta0_eps_form(-1.0, 0.01)


# ----------------------------------------------------------- relaxation integral


def test_relaxation_integral_of_exponentials():
    """sigma = sum a_i exp(-t/tau_i): int = sum a_i tau_i; the tail window holds
    the slow mode only, so the exponential tail is exact."""
    a, tau = np.array([1.0, 0.5]), np.array([1.0, 100.0])
    t = np.geomspace(1e-3, 300.0, 200)
    s = (a[:, None] * np.exp(-t[None, :] / tau[:, None])).sum(0)
    step = 0.02
    got = rh.eta0_from_relaxation(t, s, step)
    exact = (a * tau).sum() / step
    assert got.eta0 == pytest.approx(exact, rel=1e-6)
    tail = 0.5 * 100.0 * math.exp(-3.0) / step
    assert got.tail == pytest.approx(tail, rel=1e-9)
    assert got.tail_params["tau"] == pytest.approx(100.0, rel=1e-9)
    assert got.tail_fraction == pytest.approx(tail / exact, rel=1e-6)
    assert got.head == pytest.approx(s[0] * t[0] / step)
    none = rh.eta0_from_relaxation(t, s, step, tail="none")
    assert none.tail == 0 and none.eta0 == pytest.approx(exact - tail, rel=1e-6)


def test_relaxation_integral_of_a_power_law():
    t = np.geomspace(1.0, 100.0, 101)
    got = rh.eta0_from_relaxation(t, t**-2.0, 1.0, tail="power_law")
    assert got.measured == pytest.approx(0.99, rel=1e-7)
    assert got.tail == pytest.approx(0.01, rel=1e-9)
    assert got.head == pytest.approx(1.0)  # constant sigma(t1) = 1 over [0, 1]
    slow = rh.eta0_from_relaxation(t, t**-0.5, 1.0, tail="power_law")
    assert slow.tail == math.inf and slow.eta0 == math.inf


def test_relaxation_integral_rejects_bad_input():
    t = np.geomspace(1, 10, 10)
    s = np.exp(-t)
    with pytest.raises(ValueError, match="step"):
        rh.eta0_from_relaxation(t, s, 0.0)
    with pytest.raises(ValueError, match="increasing"):
        rh.eta0_from_relaxation(t[::-1], s, 1.0)
    with pytest.raises(ValueError, match="finite"):
        rh.eta0_from_relaxation(t, np.where(t > 5, np.nan, s), 1.0)
    with pytest.raises(ValueError, match=">= 5 points"):
        rh.eta0_from_relaxation(t[:3], s[:3], 1.0)
    with pytest.raises(ValueError, match="changes sign"):
        rh.eta0_from_relaxation(t, np.cos(t), 1.0)
    with pytest.raises(ValueError, match="tail="):
        rh.eta0_from_relaxation(t, s, 1.0, tail="cubic")


# ------------------------------------------------------------------ the eps form


def test_eps_form_fit_recovers_its_own_parameters():
    g = np.geomspace(1e-5, 100.0, 50)
    truth = {"sigma_y": 0.4, "k": 0.7, "n": 0.33, "eps": 0.01}
    s = (truth["sigma_y"] + truth["k"] * g ** truth["n"]) / (1 + truth["eps"] / (2 * g))
    fixed = rh.fit_eps_form(g, s, eps=0.01)
    free = rh.fit_eps_form(g, s)
    for fit in (fixed, free):
        for name, value in truth.items():
            assert getattr(fit, name) == pytest.approx(value, rel=1e-6)
        assert fit.max_rel_dev < 1e-8
        assert fit(g) == pytest.approx(s, rel=1e-8)
    assert fixed.eta0 == pytest.approx(2 * 0.4 / 0.01)
    with pytest.raises(ValueError, match="positive"):
        rh.fit_eps_form(g, -s)


def test_eps_form_cannot_fit_the_model_exactly():
    """The form's Newtonian limit ties 2 sigma_y/eps to eta0 and its plateau ties
    sigma_y to the yield stress; the model's exact eta0 and yield stress do not obey
    that tie (eps eta0 -> 1 - P0(1)/w, 2 sigma_y = 1 - <s^2>_well), so the best fit
    misses somewhere by more than a per cent."""
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.01, l0=0.65)
    fit = rh.fit_eps_flow_curve(model)
    assert fit.max_rel_dev > 0.01
    assert fit.rates[0] == pytest.approx(1e-5)


# ----------------------------------------------------------------- plateau onset


def test_plateau_onset_against_an_independent_flow_curve():
    l0, eps = 0.35, 0.01

    def gap(lg):
        g = math.exp(lg)
        return top_hat_stress(l0, g, 1.0, eps)[0] / top_hat_stress(l0, g)[0] - 0.9

    ref = math.exp(brentq(gap, math.log(1e-3), math.log(1.0), xtol=1e-12))
    model = ep.EPPLY.from_params("top_hat", tau=1.0, eps=eps, l0=l0)
    assert rh.plateau_onset(model, 0.9) == pytest.approx(ref, rel=1e-8)
    assert rh.plateau_onset(model, 0.9, scaling=Scaling(tau0=22.0)) == pytest.approx(
        ref / 22.0, rel=1e-8
    )
    assert rh.plateau_onset(model, 0.99) > rh.plateau_onset(model, 0.9)
    with pytest.raises(ValueError, match="between 0 and 1"):
        rh.plateau_onset(model, 1.0)

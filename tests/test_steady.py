"""The exact steady state against independent references and derived limits."""

import numpy as np
import pytest
import reference as ref

import epply_pde as ep
from epply_pde import analytic


@pytest.mark.parametrize("l0", [0.3, 0.65, 1.5])
@pytest.mark.parametrize("eps", [0.0, 0.01, 0.1])
@pytest.mark.parametrize("gdot", [1e-6, 1e-3, 1.0, 1e3])
def test_top_hat_against_renewal_reward(l0, eps, gdot):
    """Closed-form lifetimes of the top hat (reference.top_hat_stress)."""
    m = ep.EPPLY.from_params("top_hat", l0=l0, eps=eps)
    s = ep.steady_state(m, gdot)
    sig, Y = ref.top_hat_stress(l0, gdot, eps=eps)
    assert s.stress == pytest.approx(sig, rel=1e-10)
    assert s.yield_rate == pytest.approx(Y, rel=1e-10)


@pytest.mark.parametrize("nu", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("l0", [0.35, 0.8])
@pytest.mark.parametrize("gdot", [1e-5, 1e-2, 1e3])
def test_power_law_against_renewal_reward(nu, l0, gdot):
    """Path quadrature of the power-law lifetimes (reference.power_law_stress)."""
    m = ep.EPPLY.from_params("power_law", nu=nu, l0=l0)
    s = ep.steady_state(m, gdot)
    sig, Y = ref.power_law_stress(nu, l0, gdot)
    assert s.stress == pytest.approx(sig, rel=1e-11)
    assert s.yield_rate == pytest.approx(Y, rel=1e-11)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # inside scipy's Radau
@pytest.mark.parametrize("gdot", [0.03, 1.0, 5.0])
def test_smoothed_against_stiff_ode(gdot):
    """A third, generic method: scipy's Radau on the characteristic ODE."""
    m = ep.EPPLY.from_params("smoothed", width=0.1, l0=0.5, eps=0.01)
    s = ep.steady_state(m, gdot)
    sig, _ = ref.ode_steady_stress(
        lambda l: float(m.rate(l)), 0.5, gdot, l_end=8 + 20 * gdot, rtol=1e-11
    )
    assert s.stress == pytest.approx(sig, rel=1e-8)


@pytest.mark.parametrize("gdot", [1e-4, 0.1, 1.0, 10.0, 1e3])
def test_hebraud_lequeux_limit(gdot):
    """Top hat with delta rebirth: sigma = (1/2 + gdot + gdot^2)/(1 + gdot)."""
    m = ep.EPPLY.from_params("top_hat", l0=1e-4)
    expected = (0.5 + gdot + gdot**2) / (1 + gdot)
    assert ep.steady_state(m, gdot).stress == pytest.approx(expected, rel=1e-8)


@pytest.mark.parametrize("s", [0.05, 0.1, 0.15])
@pytest.mark.parametrize("gdot", [1e-3, 0.3, 30.0])
@pytest.mark.parametrize("tau", [0.5, 2.0])
def test_top_hat_gaussian_rebirth_inside_well(s, gdot, tau):
    """Rebirth of variance s^2 inside the well: l_y^2/2 -> (l_y^2 - s^2)/2.

    Exact when P0 has no weight outside the well; the residual is of the order of
    that weight, erfc(1/(s sqrt 2)): 2.6e-11 at s = 0.15, 1.5e-23 at s = 0.1.
    """
    from scipy.special import erfc

    m = ep.EPPLY.from_params("top_hat", tau=tau, l0=s)
    expected = analytic.top_hat_flow_curve(gdot, tau=tau, s=s)
    leak = erfc(1 / (s * np.sqrt(2)))
    err = abs(ep.steady_state(m, gdot).stress - expected)
    assert err <= 1e-14 * abs(expected) + 2 * leak


@pytest.mark.parametrize("rtol", [None, 1e-7, 1e-10])
@pytest.mark.parametrize("tau", [1.0, 2.0])
def test_flow_curve_meets_its_rtol(rtol, tau):
    """flow_curve(rtol=...) is as accurate as it says, against the closed form.

    The top hat is the hard case for the quadrature: r is constant beyond the edge,
    so only the decay per panel limits the panels, and the whole high-rate stress
    sits in that exponential tail (the default once gave 6e-5 at rtol 1e-7).
    """
    s = 0.1
    m = ep.EPPLY.from_params("top_hat", tau=tau, l0=s)
    rates = np.logspace(-3, 3, 25)
    kw = {} if rtol is None else {"rtol": rtol}
    got = ep.flow_curve(m, rates, **kw)
    expected = analytic.top_hat_flow_curve(rates, tau=tau, s=s)
    assert np.max(np.abs(got / expected - 1)) <= (rtol or 1e-7)


def test_gaussian_rebirth_condition_fails_when_p0_leaks():
    """With P0 reaching beyond the well the formula is off by ~erfc(1/l0 sqrt 2)."""
    from scipy.special import erfc

    l0, gdot = 0.45, 0.3
    m = ep.EPPLY.from_params("top_hat", l0=l0)
    err = abs(ep.steady_state(m, gdot).stress - analytic.top_hat_flow_curve(gdot, s=l0))
    leak = erfc(1 / (l0 * np.sqrt(2)))
    assert 0.05 * leak < err < 2 * leak


@pytest.mark.parametrize("nu", [0.0, 0.5, 1.0, 2.0, 3.0])
@pytest.mark.parametrize("gdot", [1e-6, 1e-3, 1.0, 1e2, 1e4])
def test_l0_zero_flow_curve_derived(nu, gdot):
    """The derived l0 -> 0 curve for general nu (first l0^2 correction included)."""
    l0 = 1e-3
    m = ep.EPPLY.from_params("power_law", nu=nu, l0=l0)
    expected = analytic.flow_curve_l0_zero(gdot, nu, l0=l0)
    assert ep.steady_state(m, gdot).stress == pytest.approx(expected, rel=5e-6)


def test_printed_flow_curves_verdicts():
    """eq. (nu1) holds; eq. (3curve) and the printed high-rate limit do not."""
    g = np.logspace(-4, 4, 17)
    assert np.allclose(
        analytic.paper_nu1(g), analytic.flow_curve_l0_zero(g, 1.0), rtol=1e-13
    )
    for nu in (2.0, 3.0):
        exact = analytic.flow_curve_l0_zero(g, nu)
        printed = analytic.paper_three_part(g, nu)
        assert np.max(np.abs(printed / exact - 1)) > 0.3
        big = np.array([1e8, 1e10])
        assert np.allclose(
            analytic.flow_curve_l0_zero(big, nu) / analytic.high_rate_limit(big, nu),
            1,
            atol=2e-2,
        )
        # the printed prefactor (nu+1)^((2-nu)/(1+nu)) against the derived one: 37%
        # off at nu = 2, but (by coincidence) only 2.3% off at nu = 3
        ratio = analytic.paper_high_rate_limit(big, nu) / analytic.high_rate_limit(
            big, nu
        )
        assert abs(ratio[0] - 1) == pytest.approx(
            {2.0: 0.3717, 3.0: 0.02277}[nu], rel=1e-3
        )
        # the printed limit is not even the limit of the printed eq. (3curve)
        ratio = analytic.paper_three_part(big, nu) / analytic.paper_high_rate_limit(
            big, nu
        )
        assert abs(ratio[-1] - 1) > 0.5


@pytest.mark.parametrize("nu", [0.0, 1.0, 2.0, 3.0])
@pytest.mark.parametrize("l0", [0.3, 0.65, 1.5])
def test_yield_stress_end_matter(nu, l0):
    """sigma -> sigma_y(l0) as gdot -> 0 for any nu, approached like gdot^(1/(1+nu)).

    The approach is slow (at nu = 3 and gdot = 1e-14 sigma is still 2e-4 above the
    limit), so the limit is extrapolated: sigma is a smooth function of
    x = gdot^(1/(1+nu)), fitted by a cubic in x over gdot in [1e-14, 1e-9].
    """
    m = ep.EPPLY.from_params("power_law", nu=nu, l0=l0)
    g = np.logspace(-14, -9, 6)
    x = g ** (1 / (nu + 1))
    s = np.array([ep.steady_state(m, gi).stress for gi in g])
    intercept = np.polyfit(x, s, 3)[-1]
    assert intercept == pytest.approx(analytic.yield_stress(l0), abs=1e-10)
    if nu > 1:
        assert s[0] - analytic.yield_stress(l0) > 1e-6  # slow approach is real


def test_yield_stress_limits():
    assert analytic.yield_stress(1e-3) == pytest.approx(0.5, abs=1e-6)
    assert analytic.yield_stress(1e3) == pytest.approx(1 / 3, abs=1e-6)


@pytest.mark.parametrize("well", ["power_law", "top_hat", "smoothed"])
def test_mirror_symmetry(well):
    m = ep.EPPLY.from_params(well, l0=0.6, eps=0.01)
    grid = ep.make_grid((-8, 8), 320)
    for g in (0.02, 3.0):
        a, b = ep.steady_state(m, g, grid), ep.steady_state(m, -g, grid)
        assert b.stress == pytest.approx(-a.stress, rel=1e-14)
        assert b.yield_rate == pytest.approx(a.yield_rate, rel=1e-14)
        scale = a.field.data.max()
        assert np.allclose(
            b.field.data, a.field.data[::-1], rtol=1e-12, atol=1e-15 * scale
        )


@pytest.mark.parametrize("well", ["power_law", "top_hat", "smoothed"])
@pytest.mark.parametrize("gdot", [1e-6, -1e-6, 1e4, -1e4])
def test_extreme_rates_are_stable(well, gdot):
    params = {"power_law": {"nu": 2}, "top_hat": {}, "smoothed": {"width": 0.01}}[well]
    m = ep.EPPLY.from_params(well, l0=0.5, eps=0.01, **params)
    s = ep.steady_state(m, gdot)
    assert np.isfinite(s.stress) and np.isfinite(s.yield_rate) and s.yield_rate > 0
    assert np.sign(s.stress) == np.sign(gdot)
    if abs(gdot) > 1:
        assert abs(s.stress) > 1  # a viscous branch, not a yield plateau


def test_steady_state_on_grid_is_consistent(carbopol):
    grid = ep.scene_grid(carbopol, rates=[0.01])
    s = ep.steady_state(carbopol, 0.01, grid)
    P = s.field.data
    dl = grid.discretization[0]
    assert P.min() >= 0
    assert P.sum() * dl == pytest.approx(1.0, abs=1e-14)
    assert s.mass_defect < 1e-6
    # the grid sums converge to the exact continuum values
    assert ep.observables.stress(s.field, carbopol) == pytest.approx(s.stress, rel=1e-6)
    assert ep.observables.yield_rate(s.field, carbopol) == pytest.approx(
        s.yield_rate, rel=1e-5
    )


def test_short_grid_is_reported(carbopol):
    s = ep.steady_state(carbopol, 100.0, ep.make_grid((-4, 4), 200))
    assert s.mass_defect > 1e-3


def test_bad_rates():
    m = ep.EPPLY.from_params("power_law", l0=0.5)
    with pytest.raises(ValueError, match="rest_state"):
        ep.steady_state(m, 0.0)
    with pytest.raises(ValueError, match="not finite"):
        ep.steady_state(m, float("nan"))


@pytest.mark.parametrize("eps", [0.0, 0.05])
def test_rest_state(eps):
    m = ep.EPPLY.from_params("power_law", nu=2, eps=eps, l0=0.8)
    grid = ep.make_grid((-6, 6), 600)
    P = ep.rest_state(m, grid)
    x = grid.cell_coords[:, 0]
    assert ep.observables.mass(P) == pytest.approx(1, abs=1e-14)
    assert ep.observables.stress(P, m) == pytest.approx(0, abs=1e-14)
    if eps == 0:
        assert np.all(P.data[np.abs(x) > 1] == 0)  # P0 truncated to the well
    else:  # stationary: -r P + P0 Y = 0 on every cell
        eq = ep.EPPLYPDE(m, 0.0)
        assert np.max(np.abs(eq.evolution_rate(P).data)) < 1e-13


@pytest.mark.parametrize("gdot", [0.3, 3.0])
def test_smoothed_converges_to_top_hat(gdot):
    """The smoothed well tends to the top hat as its width w -> 0, at a measured
    second order in w (the tanh step deviates from the step function by an odd
    function of the distance to the edge, so the first-order term cancels)."""
    th = ep.steady_state(ep.EPPLY.from_params("top_hat", l0=0.5), gdot).stress
    widths = np.array([0.02, 0.01, 0.005, 0.0025])
    errs = np.array(
        [
            abs(
                ep.steady_state(
                    ep.EPPLY.from_params("smoothed", width=w, l0=0.5), gdot
                ).stress
                - th
            )
            for w in widths
        ]
    )
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders > 1.9) and errs[-1] < 1e-5, (errs, orders)

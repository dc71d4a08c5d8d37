"""flow_curve trades accuracy for speed (issue 11, item 1): the compiled march of
epply_pde.steady_kernels stays within rtol for every built-in well, both signs and
1e-6 <= |gdot| <= 1e4, against rtol = 1e-12 and against independent closed forms."""

import sys
from pathlib import Path

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.steady_kernels import march_moments

sys.path.insert(0, str(Path(__file__).parent))
import reference as ref

MODELS = {
    "power_law": ep.EPPLY.from_params("power_law", nu=2.0, l0=0.65),
    "power_law_eps": ep.EPPLY.from_params("power_law", nu=1.3, eps=1e-3, l0=0.3),
    "top_hat": ep.EPPLY.from_params("top_hat", tau=1.0, l0=0.5),
    "top_hat_eps": ep.EPPLY.from_params("top_hat", tau=0.3, eps=0.02, l0=1.2),
    "smoothed": ep.EPPLY.from_params("smoothed", width=0.05, l0=0.65),
    "smoothed_eps": ep.EPPLY.from_params("smoothed", width=0.3, eps=0.01, l0=0.65),
}
RATES = np.logspace(-6, 4, 21)


@pytest.fixture(scope="module")
def exact():
    return {k: ep.flow_curve(m, RATES, rtol=1e-12) for k, m in MODELS.items()}


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("rtol", [1e-3, 1e-6, 1e-8])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_march_within_rtol_of_the_exact_curve(name, rtol, sign, exact):
    got = ep.flow_curve(MODELS[name], sign * RATES, rtol=rtol, method="march")
    assert np.all(np.sign(got) == sign)
    np.testing.assert_allclose(got, sign * exact[name], rtol=rtol, atol=0)


@pytest.mark.parametrize("rtol", [1e-4, 1e-6])
def test_default_auto_matches_the_panels(rtol):
    m = MODELS["power_law"]
    g = np.logspace(-3, 3, 61)
    want = ep.flow_curve(m, g, rtol=1e-12, method="panels")
    np.testing.assert_allclose(ep.flow_curve(m, g, rtol=rtol), want, rtol=rtol)


@pytest.mark.parametrize("rtol", [1e-3, 1e-6, 1e-8])
@pytest.mark.parametrize(("tau", "eps", "l0"), [(1.0, 0.0, 0.5), (0.3, 0.02, 1.2)])
def test_top_hat_against_its_closed_form(rtol, tau, eps, l0):
    m = ep.EPPLY.from_params("top_hat", tau=tau, eps=eps, l0=l0)
    for g in (1e-4, 1e-2, 1.0, 1e2, 1e4):
        want, _ = ref.top_hat_stress(l0, g, tau=tau, eps=eps)
        for s in (1.0, -1.0):
            got = ep.flow_curve(m, [s * g], rtol=rtol, method="march")[0]
            assert got == pytest.approx(s * want, rel=rtol), (g, s)


@pytest.mark.parametrize("rtol", [1e-3, 1e-6, 1e-8])
@pytest.mark.parametrize(("nu", "l0"), [(2.0, 0.65), (1.3, 0.3), (5.0, 1.5)])
def test_power_law_against_the_path_quadrature(rtol, nu, l0):
    m = ep.EPPLY.from_params("power_law", nu=nu, l0=l0)
    for g in (1e-4, 1e-1, 1e2):
        want, _ = ref.power_law_stress(nu, l0, g)
        got = ep.flow_curve(m, [g, -g], rtol=rtol, method="march")
        np.testing.assert_allclose(got, [want, -want], rtol=rtol)


def test_smoothed_against_the_ode():
    """The smoothed well against an independent Radau integration."""
    m = MODELS["smoothed_eps"]
    for g in (1e-2, 1.0):
        want, _ = ref.ode_steady_stress(m.rate, m.l0, g, l_end=60.0 + 20 * g)
        got = ep.flow_curve(m, [g], rtol=1e-6, method="march")[0]
        assert got == pytest.approx(want, rel=1e-6)


def test_cost_falls_as_rtol_loosens():
    """Fewer panels at a looser tolerance (the cost, without timing)."""
    m = MODELS["power_law"]
    g = np.logspace(-3, 3, 61)
    counts = [march_moments(m, g, rt)[2].sum() for rt in (1e-10, 1e-7, 1e-5, 1e-3)]
    assert all(a > b for a, b in zip(counts, counts[1:])), counts


def test_plugin_wells_use_the_panels():
    from epply_pde.wells import Well

    class Plain(Well):  # a plugin well without a compiled kernel
        def rate(self, x):
            return np.maximum(np.abs(np.asarray(x, float)) - 1.0, 0.0) ** 2

    m = ep.EPPLY(Plain(), l0=0.65)
    want = ep.flow_curve(MODELS["power_law"], [0.1, 10.0], rtol=1e-12)
    np.testing.assert_allclose(ep.flow_curve(m, [0.1, 10.0], rtol=1e-6), want, 1e-6)
    with pytest.raises(ValueError, match="compiled"):
        ep.flow_curve(m, [1.0], method="march")
    with pytest.raises(ValueError, match="method='nope' is not known"):
        ep.flow_curve(m, [1.0], method="nope")


def test_noise_dispatch_unchanged():
    m = ep.EPPLY.from_params("top_hat", l0=0.5, alpha=0.3)
    a = ep.flow_curve(m, [0.1, 1.0], rtol=1e-8)
    b = [ep.steady_state(m, g, rtol=1e-8).stress for g in (0.1, 1.0)]
    np.testing.assert_allclose(a, b, rtol=1e-6)


def test_a_few_rates_take_the_panels():
    """'auto' marches from MARCH_MIN_RATES rates on: one or two steady states (a
    probe's conditioning, a grid's tail) take the panels and never compile the
    march in a fresh process; many rates take the march."""
    from epply_pde.steady import MARCH_MIN_RATES

    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.007, l0=0.8)
    few = [0.01, 1.0]
    assert np.array_equal(
        ep.flow_curve(m, few, rtol=1e-6),
        ep.flow_curve(m, few, rtol=1e-6, method="panels"),
    )
    many = np.geomspace(1e-2, 1e2, MARCH_MIN_RATES)
    assert np.array_equal(
        ep.flow_curve(m, many, rtol=1e-6),
        ep.flow_curve(m, many, rtol=1e-6, method="march"),
    )

"""The exact steady flow curve over the whole box the fits accept (issue 19, item 2).

Every built-in well, every parameter within the fits' bounds
(:data:`epply_pde.fitting.parameters.PARAMETERS`: nu 0.1-6, eps 0 and 1e-7-3, tau
1e-3-1e3, width 1e-3-1, l0 0.03-3), both signs, 1e-6 <= |gdot| <= 1e4 and every
rtol offered (the fits search at 1e-8..1e-3 and report at 1e-12). References, none
of them the method under test: the panels at rtol 1e-12 for the march; the top
hat's closed-form lifetimes (reference.top_hat_stress) and the renewal-reward
quadrature of any well (renewal.renewal_stress) for the panels.
"""

import functools
import math

import numpy as np
import pytest
import reference as ref
import renewal
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import epply_pde as ep
from epply_pde.fitting.parameters import PARAMETERS

RATES = (1e-6, 1e4)
FIT_RTOLS = (1e-3, 1e-4, 1e-6, 1e-8)
REPORT_RTOL = 1e-12
WELLS = ("power_law", "top_hat", "smoothed")
# round-off: a stress that is a small difference of large parts (eps > 0 at low
# rates) is known to ~1e-16 of its spread int|l|P / |int lP| (measured <= 3e-16)
ROUND_OFF = 1e-15
# the quadrature references' own error (QUADPACK at epsrel 1e-12..1e-13)
REF_ERR = 1e-11


def _bounds(name):
    return PARAMETERS[name][1], PARAMETERS[name][2]


def _log_uniform(lo, hi):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


def _fit_log(name):
    return _log_uniform(*_bounds(name))


@st.composite
def box_models(draw, wells=WELLS):
    """A model anywhere in the fits' box (eps = 0 included)."""
    well = draw(st.sampled_from(wells))
    p = {"eps": draw(st.one_of(st.just(0.0), _fit_log("eps")))}
    if well == "power_law":
        p["nu"] = draw(st.floats(*_bounds("nu")))
    else:
        p["tau"] = draw(_fit_log("tau"))
    if well == "smoothed":
        p["width"] = draw(_fit_log("width"))
    return ep.EPPLY.from_params(well, l0=draw(_fit_log("l0")), **p)


@st.composite
def rate_sets(draw):
    """8..12 increasing rates over at least a decade of [1e-6, 1e4] ('auto' then
    marches: steady.MARCH_MIN_RATES)."""
    top = math.log10(RATES[1])
    lo = draw(st.floats(math.log10(RATES[0]), top - 1.0))
    hi = draw(st.floats(lo + 1.0, top))
    return np.logspace(lo, hi, draw(st.integers(8, 12)))


def renewal_well(model):
    """The model's well for the renewal quadrature (its own formulas)."""
    w = model.well
    shape = {k: getattr(w, k) for k in ("nu", "tau", "width") if hasattr(w, k)}
    return renewal.Well(w.name, eps=w.eps, **shape)


def check_flow_curve(model, rates, rtol, method):
    """The flow curve at `rtol`: finite, odd, increasing, and within rtol of the
    panels at 1e-12 (an independent path for the march)."""
    got = ep.flow_curve(model, rates, rtol=rtol, method=method)
    assert np.all(np.isfinite(got)), got
    back = ep.flow_curve(model, -rates, rtol=rtol, method=method)
    np.testing.assert_allclose(back, -got, rtol=2 * rtol, atol=0)
    want = np.array([ep.steady_state(model, g, rtol=REPORT_RTOL).stress for g in rates])
    assert np.all(np.diff(want) > 0), want  # the exact curve increases
    assert np.all(np.diff(got) > -rtol * (got[1:] + got[:-1])), got
    np.testing.assert_allclose(got, want, rtol=rtol, atol=0)


FAST = settings(
    max_examples=30,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)


@FAST
@given(
    model=box_models(),
    rates=rate_sets(),
    rtol=st.sampled_from(FIT_RTOLS),
    method=st.sampled_from(["auto", "march"]),
)
def test_flow_curve_over_the_fit_box(model, rates, rtol, method):
    check_flow_curve(model, rates, rtol, method)


@pytest.mark.slow
@settings(FAST, max_examples=600)
@given(
    model=box_models(),
    rates=rate_sets(),
    rtol=st.sampled_from(FIT_RTOLS),
    method=st.sampled_from(["auto", "march"]),
)
def test_flow_curve_over_the_fit_box_many(model, rates, rtol, method):
    check_flow_curve(model, rates, rtol, method)


def check_top_hat(tau, eps, l0, gdot, rtol):
    """The panels at `rtol` against the top hat's closed-form lifetimes."""
    m = ep.EPPLY.from_params("top_hat", tau=tau, eps=eps, l0=l0)
    got = ep.steady_state(m, gdot, rtol=rtol).stress
    back = ep.steady_state(m, -gdot, rtol=rtol).stress
    want, _ = ref.top_hat_stress(l0, gdot, tau=tau, eps=eps)
    spread = max(1.0, l0) / want  # int |l| P <~ max(l0, l_y)
    assert back == -got
    tol = rtol + REF_ERR + ROUND_OFF * spread
    assert abs(got / want - 1) <= tol, (got, want)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@settings(FAST, max_examples=20)
@given(
    tau=_fit_log("tau"),
    eps=st.one_of(st.just(0.0), _fit_log("eps")),
    l0=_fit_log("l0"),
    gdot=_log_uniform(*RATES),
    rtol=st.sampled_from((REPORT_RTOL, *FIT_RTOLS)),
)
def test_panels_against_the_top_hat_closed_form(tau, eps, l0, gdot, rtol):
    check_top_hat(tau, eps, l0, gdot, rtol)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@settings(FAST, max_examples=300)
@given(
    tau=_fit_log("tau"),
    eps=st.one_of(st.just(0.0), _fit_log("eps")),
    l0=_fit_log("l0"),
    gdot=_log_uniform(*RATES),
    rtol=st.sampled_from((REPORT_RTOL, *FIT_RTOLS)),
)
def test_panels_against_the_top_hat_closed_form_many(tau, eps, l0, gdot, rtol):
    check_top_hat(tau, eps, l0, gdot, rtol)


def check_renewal(model, gdot, rtol=REPORT_RTOL):
    """The panels (and the flow curve at rtol) against the renewal quadrature."""
    want, _, spread = renewal.renewal_stress(renewal_well(model), model.l0, gdot)
    tol = rtol + REF_ERR + ROUND_OFF * spread
    got = ep.steady_state(model, gdot, rtol=rtol).stress
    assert abs(got / want - 1) <= tol, (got, want, spread)


# corners that broke (issue 19): a fractional nu's kink (0.1: the panels erred
# by 1.1e-7 at gdot = 100), a narrow smoothed edge at a high rate; and, slower to
# check, the issue's own corner and the smoothed well's edge when tau gdot is
# small (its integral lost ~1e-16/(tau gdot) e-folds: 1.2e-7 of the stress)
CORNERS = [
    ("power_law", {"nu": 0.1, "eps": 1e-5}, 0.65, 100.0),
    ("smoothed", {"width": 1e-3, "tau": 1.0, "eps": 1e-3}, 0.65, 1e2),
]
SLOW_CORNERS = [
    ("power_law", {"nu": 0.1614, "eps": 1e-5}, 0.65, 1e-4),
    ("smoothed", {"width": 0.0135, "tau": 1e-3, "eps": 1e-5}, 0.65, 1e-5),
    ("smoothed", {"width": 0.01352, "tau": 0.001283, "eps": 1.271e-5}, 2.61, 1.57e-6),
]


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize(
    ("well", "params", "l0", "gdot"),
    [*CORNERS, *(pytest.param(*c, marks=pytest.mark.slow) for c in SLOW_CORNERS)],
)
def test_panels_against_the_renewal_quadrature(well, params, l0, gdot):
    check_renewal(ep.EPPLY.from_params(well, l0=l0, **params), gdot)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@settings(FAST, max_examples=40)
@given(model=box_models(), gdot=_log_uniform(*RATES))
def test_panels_against_the_renewal_quadrature_many(model, gdot):
    check_renewal(model, gdot)


# issue 19: a stress of -1 at a positive rate (a waxy crude's flow curve)
ISSUE_19 = [
    (0.1614, 1e-5, 0.65),
    (0.1, 1e-5, 0.65),
    (0.25, 0.08, 1.49),
]
ISSUE_RATES = np.logspace(-4, 2, 21)


@functools.lru_cache
def issue_19_reference(nu, eps, l0):
    m = ep.EPPLY.from_params("power_law", nu=nu, eps=eps, l0=l0)
    return np.array(
        [ep.steady_state(m, g, rtol=REPORT_RTOL).stress for g in ISSUE_RATES]
    )


@pytest.mark.parametrize(("nu", "eps", "l0"), ISSUE_19)
@pytest.mark.parametrize("rtol", [1e-3, 1e-4, 1e-6, 1e-7])
@pytest.mark.parametrize("method", ["auto", "march"])
def test_issue_19_flow_curves(nu, eps, l0, rtol, method):
    """The slow-manifold panel ending at the kink of (|x| - 1)^nu, nu < 1, took the
    rate at its nodes there (r -> eps) while its smoothness test looked 1% inside
    the ends; its series diverged and carried Q ~ 1e15 on: sigma = -1."""
    m = ep.EPPLY.from_params("power_law", nu=nu, eps=eps, l0=l0)
    got = ep.flow_curve(m, ISSUE_RATES, rtol=rtol, method=method)
    assert np.all(got > 0)
    np.testing.assert_allclose(got, issue_19_reference(nu, eps, l0), rtol=rtol, atol=0)


def test_a_march_that_fails_falls_back_to_the_panels(monkeypatch):
    """Whatever the march returns that is not a finite positive state (nan, a
    wrong sign, gave up) is served by the panels: the flow curve never crashes."""
    import epply_pde.steady_kernels as sk

    def broken(model, rates, st):
        n = len(rates)
        bad = np.array([np.nan, -1.0, 1.0, 1.0])[np.arange(n) % 4]
        panels = np.where(np.arange(n) % 4 == 3, -1, 10)
        return np.ones(n), bad, np.ones(n), panels

    m = ep.EPPLY.from_params("power_law", nu=0.3, eps=1e-4, l0=0.65)
    g = np.logspace(-3, 2, 8)
    want = ep.flow_curve(m, g, rtol=1e-6, method="panels")
    monkeypatch.setattr(sk, "march_terms", broken)
    got = ep.flow_curve(m, g, rtol=1e-6, method="march")
    ok = np.arange(g.size) % 4 == 2  # the one the broken march "served"
    np.testing.assert_array_equal(got[~ok], want[~ok])
    np.testing.assert_array_equal(got[ok], m.modulus)


def test_a_small_stress_is_not_left_to_the_march_absolute_error():
    """At eps > 0 and low rates the stress is a small difference of large parts:
    the march's error grows with the spread int|l|P/|int lP|, and a rate whose
    spread its row cannot serve goes to a tighter row or to the panels."""
    m = ep.EPPLY.from_params("top_hat", tau=0.967, eps=2.93, l0=0.758)
    g = np.geomspace(1e-6, 1e-2, 9)
    want = np.array([ref.top_hat_stress(0.758, x, tau=0.967, eps=2.93)[0] for x in g])
    for rtol in (1e-3, 1e-6, 1e-8):
        got = ep.flow_curve(m, g, rtol=rtol, method="march")
        np.testing.assert_allclose(got, want, rtol=rtol, atol=0)


def test_smoothed_integral_is_exact_to_round_off():
    """The smoothed well's decay integral is exact relative to its own size (a
    difference of ln cosh antiderivatives erred by 3e-14 absolutely: with tau
    gdot = 2e-9, 1.5e-5 e-folds)."""
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    w, tau, eps = 0.01352, 0.001283, 1.271e-5
    m = ep.EPPLY.from_params("smoothed", width=w, tau=tau, eps=eps, l0=1.0)

    def exact(a, b):
        def r(x):
            return eps + 1 / (tau * (1 + mp.exp(-2 * (abs(x) - 1) / w)))

        return mp.quad(
            r,
            sorted(
                {mp.mpf(a), mp.mpf(b), *[mp.mpf(c) for c in (-1, 0, 1) if a < c < b]}
            ),
        )

    from epply_pde.wells.builtin import KERNEL_SMOOTHED, kernel_integral

    for a, b in [(0.5, 0.9), (0.9, 0.93), (-0.97, -0.95), (0.99, 1.02), (-1.5, 0.8)]:
        want = exact(a, b)
        numpy_err = float((m.rate_integral(a, b) - want) / want)
        kernel = kernel_integral(KERNEL_SMOOTHED, m.well.params, 1.0, a, b)
        assert abs(numpy_err) < 1e-14
        assert abs(float((kernel - want) / want)) < 1e-14

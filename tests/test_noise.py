"""Mechanical noise (the Hebraud-Lequeux family): the exact steady states against
published results, closed forms derived in ``epply_pde.noise.hl``, and the
independent references of ``tests/reference.py``.

HL is the top hat (tau = l_y = G = 1 here) with rebirth at 0 and D = alpha Y
[Hebraud & Lequeux, PRL 81, 2934 (1998)].
"""

import math

import numpy as np
import pytest
import reference as ref

import epply_pde as ep
from epply_pde import analytic
from epply_pde.noise import hl


def hl_model(alpha, **kw):
    return ep.EPPLY.from_params("top_hat", l0=0.0, alpha=alpha, **kw)


# ------------------------------------------------------------- published results


@pytest.mark.parametrize("alpha", [0.05, 0.2, 0.3, 0.45, 0.49])
def test_yield_stress_below_half(alpha):
    """A dynamic yield stress for alpha < 1/2 [Hebraud & Lequeux 1998; Olivier &
    Renardy, SIAM J. Appl. Math. 71 (2011)], here in the closed form
    sigma_y = (1/2 - alpha) delta/alpha, delta tanh(1/2 delta) = alpha.

    sigma(gdot) is a smooth function of sqrt(gdot) near 0: the intercept of a
    quadratic in sqrt(gdot) through gdot = 1e-14..1e-12.
    """
    g = np.array([1e-14, 1e-13, 1e-12])
    s = [ep.steady_state(hl_model(alpha), x).stress for x in g]
    intercept = np.polyfit(np.sqrt(g), s, 2)[-1]
    assert intercept == pytest.approx(hl.yield_stress(alpha), rel=1e-10)


def test_yield_stress_vanishes_at_half():
    """sigma_y -> 0 as alpha -> 1/2, as sqrt((1/2 - alpha)/6) [derived; HL 1998
    has sigma_y vanishing continuously at alpha = 1/2]; and sigma_y -> 1/2 - alpha
    (not 1/2) as alpha -> 0."""
    for eps in (1e-3, 1e-4, 1e-5):
        ratio = hl.yield_stress(0.5 - eps) / math.sqrt(eps / 6)
        assert ratio == pytest.approx(1.0, abs=3 * eps)
    assert hl.yield_stress(0.5) == 0.0 and hl.yield_stress(0.7) == 0.0
    for a in (1e-3, 0.02):
        assert hl.yield_stress(a) == pytest.approx(0.5 - a, abs=1e-12)
    # the exact steady state at gdot = 1e-14 is within k sqrt(gdot) of the limit
    s = ep.steady_state(hl_model(0.499), 1e-14).stress
    assert s == pytest.approx(hl.yield_stress(0.499), abs=2e-6)
    assert 0.0129 < s < 0.0130


@pytest.mark.parametrize("alpha", [0.1, 0.3])
def test_square_root_approach(alpha):
    """sigma - sigma_y ~ k gdot^(1/2) at low rates for alpha < 1/2 [HL 1998;
    Olivier & Renardy 2011]: the exponent by a log-log fit, and the coefficient k
    of the widened well (derived in noise.hl.root_coefficient)."""
    g = np.logspace(-10, -8, 5)
    s = np.array([ep.steady_state(hl_model(alpha), x).stress for x in g])
    excess = s - hl.yield_stress(alpha)
    slope = np.polyfit(np.log(g), np.log(excess), 1)[0]
    assert slope == pytest.approx(0.5, abs=1e-3)
    assert excess[0] / math.sqrt(g[0]) == pytest.approx(
        hl.root_coefficient(alpha), rel=1e-3
    )


def test_one_fifth_power_at_half():
    """sigma ~ gdot^(1/5) at alpha = 1/2 [HL 1998; Olivier & Renardy 2011], with
    the derived prefactor 24^(2/5)/12 and noise D = (gdot^2/24)^(2/5)."""
    g = np.logspace(-12, -9, 4)
    st = [ep.steady_state(hl_model(0.5), x) for x in g]
    s = np.array([x.stress for x in st])
    assert np.polyfit(np.log(g), np.log(s), 1)[0] == pytest.approx(0.2, abs=1e-4)
    assert s[0] == pytest.approx(hl.critical_stress(g[0]), rel=3e-5)
    assert 0.5 * st[0].yield_rate == pytest.approx(
        hl.critical_diffusivity(g[0]), rel=1e-5
    )


@pytest.mark.parametrize("alpha", [0.6, 1.0, 2.0])
def test_newtonian_above_half(alpha):
    """Newtonian flow for alpha > 1/2 [HL 1998]: sigma/gdot -> eta of the exact
    first-order solution, (2b^4 + 2b^3 + b^2 + b/3 + 1/12)/(b^2 (2b^2 + 2b + 1)),
    b = sqrt(D_0), D_0 = ((sqrt(4 alpha - 1) - 1)/2)^2 the noise at rest."""
    for g in (1e-6, 1e-8, -1e-6):
        s = ep.steady_state(hl_model(alpha), g)
        assert s.stress / g == pytest.approx(hl.viscosity(alpha), rel=1e-7)
        assert alpha * s.yield_rate == pytest.approx(
            hl.rest_diffusivity(alpha), rel=1e-7
        )
    # shear thinning towards sigma ~ gdot at high rates (the outer rate 1/tau)
    s = ep.flow_curve(hl_model(alpha), [1e-3, 1.0, 1e3])
    assert np.all(np.diff(s / [1e-3, 1.0, 1e3]) < 0)


def test_linear_response_of_the_liquid():
    """The complex modulus of the HL liquid at rest (alpha > 1/2), derived in
    closed form (noise.hl.complex_modulus): a small step keeps P odd, so Y and D
    stay fixed and G(t) relaxes under D_0 d^2 - r [the linear-response setting of
    Sollich, Olivier & Bresch, J. Phys. A 50 (2017)]. Its zero-frequency limit
    G''/omega must be the viscosity of the exact steady state (linear response
    theorem) and its high-frequency limit the modulus G."""
    for alpha in (0.6, 1.0, 2.0):
        eta = ep.steady_state(hl_model(alpha), 1e-7).stress / 1e-7
        g_low = hl.complex_modulus(alpha, 1e-5)
        assert g_low.imag / 1e-5 == pytest.approx(eta, rel=1e-6)
        assert g_low.real < 1e-3 * g_low.imag  # liquid: G' ~ omega^2
        assert hl.complex_modulus(alpha, 1e7).real == pytest.approx(1.0, abs=1e-6)
        w = np.logspace(-3, 3, 13)
        gs = hl.complex_modulus(alpha, w)
        assert np.all(np.diff(gs.real) > 0) and np.all(gs.imag > 0)


@pytest.mark.parametrize("gdot", [0.1, 1.0, 10.0])
def test_small_noise_joins_the_closed_form(gdot):
    """alpha -> 0 at a fixed rate joins sigma = (1/2 + gdot + gdot^2)/(1 + gdot)
    (analytic.top_hat_flow_curve; HL at alpha = 0), with the derived slope
    d sigma/d alpha = -1/(2 (1 + gdot)^3); alpha = 0 with l0 = 0 is the closed
    form itself."""
    base = analytic.top_hat_flow_curve(gdot)
    assert ep.steady_state(hl_model(0.0), gdot).stress == pytest.approx(base, rel=1e-14)
    slope = hl.small_noise_slope(gdot)
    for a in (1e-4, 1e-5):
        s = ep.steady_state(hl_model(a), gdot).stress
        # the O(alpha^2) term, measured: ~(3 + 1/gdot) alpha relative to the slope
        assert (s - base) / a == pytest.approx(slope, rel=4 * a * (1 + 1 / gdot))


@pytest.mark.parametrize("nu", [0.5, 1.0, 2.0, 3.0])
def test_delta_rebirth_without_noise(nu):
    """l0 = 0 is exact rebirth at 0: the power law joins the derived l0 -> 0
    curve (analytic.flow_curve_l0_zero) to round-off, for any nu."""
    m = ep.EPPLY.from_params("power_law", nu=nu, l0=0.0)
    for g in (1e-6, 1e-2, 1.0, 1e3):
        expected = analytic.flow_curve_l0_zero(g, nu)
        assert ep.steady_state(m, g).stress == pytest.approx(expected, rel=1e-12)


# ------------------------------------------------------------ independent references


@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.5, 0.7])
def test_top_hat_against_closed_form_reference(alpha):
    """HL flow curves against the backward-equation closed form in mpmath
    (reference.hl_top_hat_stress), 1e-4 <= gdot <= 1e2: the exact solver is exact
    to round-off when asked, and to its rtol by default."""
    rates = [1e-4, 1e-2, 1.0, 1e2]
    exact = ep.flow_curve(hl_model(alpha), rates, rtol=1e-14)
    default = ep.flow_curve(hl_model(alpha), rates)
    for g, s, d in zip(rates, exact, default):
        sig, Y, D = ref.hl_top_hat_stress(alpha, g)
        assert s == pytest.approx(sig, rel=1e-13)
        assert d == pytest.approx(sig, rel=1e-7)
    # the Newtonian branch far below gdot = 1e-4, where sigma is a tiny difference
    sig = ref.hl_top_hat_stress(alpha, 1e-8, dps=90)[0]
    tol = 1e-9 if alpha == 0.5 else 1e-13  # ill-conditioned at alpha = 1/2
    assert ep.steady_state(hl_model(alpha), 1e-8).stress == pytest.approx(sig, rel=tol)
    st = ep.steady_state(hl_model(alpha, tau=2.0), 0.3)
    sig, Y, _ = ref.hl_top_hat_stress(alpha, 0.3, tau=2.0)
    assert st.stress == pytest.approx(sig, rel=1e-12)
    assert st.yield_rate == pytest.approx(Y, rel=1e-12)


WELLS = {
    "power_law": ({"nu": 2.0}, lambda l: np.maximum(np.abs(l) - 1, 0.0) ** 2, None),
    "smoothed": (
        {"width": 0.05},
        lambda l: 0.5 * (1 + np.tanh((np.abs(l) - 1) / 0.05)),
        2.0,  # tanh is 1 to round-off beyond |l| = 1 + 20 w
    ),
}


@pytest.mark.parametrize("well", sorted(WELLS))
@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.7])
def test_wells_against_finite_volume_reference(well, alpha):
    """Flow curves with noise and rebirth at 0 for the power law (nu = 2) and the
    smoothed well against finite volumes with Richardson extrapolation
    (reference.noisy_fd_stress), 1e-4 <= gdot <= 1e2. The issue asks for 1e-4;
    the default rtol is 1e-7 and the reference's own error is below 1e-8."""
    params, rate, flat = WELLS[well]
    m = ep.EPPLY.from_params(well, l0=0.0, alpha=alpha, **params)
    rates = [1e-4, 1e-2, 1.0, 1e2]
    got = ep.flow_curve(m, rates)
    for g, s in zip(rates, got):
        sig, err = ref.noisy_fd_stress(rate, alpha, g, flat=flat, width=0.05)
        assert err < 1e-8 * abs(sig)
        assert s == pytest.approx(sig, rel=3e-7)


@pytest.mark.parametrize("well", ["top_hat", "power_law"])
def test_gaussian_rebirth_against_reference(well):
    """Gaussian rebirth (l0 = 0.3) with noise: the top hat's exact quadrature of
    the Green's function and the power law's collocation against the reference."""
    if well == "top_hat":
        rate, flat = (lambda l: (np.abs(l) > 1) * 1.0), 1.0
    else:
        rate, flat = WELLS[well][1], None
    m = ep.EPPLY.from_params(well, l0=0.3, alpha=0.3)
    for g in (1e-3, 1.0):
        sig, err = ref.noisy_fd_stress(rate, 0.3, g, l0=0.3, flat=flat)
        assert ep.steady_state(m, g).stress == pytest.approx(sig, rel=1e-9)


@pytest.mark.parametrize("rtol", [1e-4, 1e-7, 1e-10])
def test_flow_curve_meets_its_rtol(rtol):
    """flow_curve(rtol=...) is as accurate as it says, as with alpha = 0."""
    params, rate, _ = WELLS["power_law"]
    m = ep.EPPLY.from_params("power_law", l0=0.0, alpha=0.3, **params)
    rates = [1e-3, 0.1, 10.0]
    got = ep.flow_curve(m, rates, rtol=rtol)
    for g, s in zip(rates, got):
        assert s == pytest.approx(ref.noisy_fd_stress(rate, 0.3, g)[0], rel=rtol)


# --------------------------------------------------------- conservation and symmetry


@pytest.mark.parametrize(
    "well,params",
    [("top_hat", {}), ("power_law", {"nu": 2.0}), ("smoothed", {"width": 0.1})],
)
@pytest.mark.parametrize("l0", [0.0, 0.4])
def test_density_is_normalised_and_yields_at_y(well, params, l0):
    """On a fine grid P integrates to 1, its first moment is sigma and the yield
    flux int r P is Y: the normalisation fixes Y, the flux balance follows."""
    m = ep.EPPLY.from_params(well, l0=l0, alpha=0.3, eps=0.01, **params)
    grid = ep.make_grid((-40.0, 40.0), 80000)  # mass beyond: < e^-19 at gdot = 2
    x, dl = grid.cell_coords[:, 0], grid.discretization[0]
    for g in (0.05, -2.0):
        s = ep.steady_state(m, g, grid)
        P = s.field.data
        assert s.mass_defect < 1e-6
        assert np.sum(m.rate(x) * P) * dl == pytest.approx(s.yield_rate, rel=1e-5)
        assert np.sum(x * P) * dl == pytest.approx(s.stress, rel=1e-5)


@pytest.mark.parametrize("well", ["top_hat", "power_law", "smoothed"])
def test_mirror_symmetry_and_extremes(well):
    """Stable from |gdot| = 1e-8 to 1e4 and 0 < alpha <= 2, both signs."""
    for alpha in (1e-3, 0.5, 2.0):
        m = ep.EPPLY.from_params(well, l0=0.0, alpha=alpha)
        for g in (1e-8, 1e4):
            a, b = ep.steady_state(m, g), ep.steady_state(m, -g)
            assert np.isfinite(a.stress) and a.stress > 0 and a.yield_rate > 0
            assert b.stress == pytest.approx(-a.stress, rel=1e-12)
            assert b.yield_rate == pytest.approx(a.yield_rate, rel=1e-12)
        if alpha == 2.0 and well == "top_hat":
            assert a.stress / 1e4 == pytest.approx(1.0, rel=1e-3)


# ---------------------------------------------------------------- the parameter


def test_alpha_is_validated_and_invisible_at_zero():
    """alpha >= 0 and finite; alpha = 0 leaves parameters, description and repr
    (hence every hash) as they were; l0 = 0 is allowed."""
    for bad in (-0.1, math.nan, math.inf, "x"):
        with pytest.raises(ValueError, match="alpha"):
            ep.EPPLY.from_params("top_hat", l0=0.3, alpha=bad)
    plain = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    zero = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8, alpha=0.0)
    assert "alpha" not in plain.parameters and plain.parameters == zero.parameters
    assert plain.describe() == "EPPLY(power_law(nu=2, eps=0.007), l0=0.8, l_y=1, G=1)"
    assert "alpha" not in repr(plain)
    noisy = plain.replace(alpha=0.3)
    assert noisy.parameters["alpha"] == 0.3 and "alpha=0.3" in noisy.describe()
    assert noisy.replace(alpha=0) == plain
    assert ep.steady_state(zero, 0.1) == ep.steady_state(plain, 0.1)


def test_what_still_refuses_noise():
    """The survivor-sum responses assume elements only decay between rebirths;
    with noise they refuse clearly, naming what does support it. The rest state is
    a density only for a glass: the noise-sustained and the delta rest states are
    refused by rest_density, which names rest_state. P0 is not a density at
    l0 = 0, but its split on a lattice is exact in mass and first moment."""
    m = hl_model(0.3)
    with pytest.raises(NotImplementedError, match=r"alpha=0\.3.*Protocol\.run"):
        m.check_supported("the rest-state response")
    with pytest.raises(ValueError, match="delta"):
        m.post_hop(np.zeros(3))
    for use in (
        lambda: ep.response.rest_response(m, [1.0]),
        lambda: ep.response.relaxation_modulus(m, "post_hop", [1.0]),
        lambda: ep.rheology.zero_shear_viscosity(m),
    ):
        with pytest.raises(NotImplementedError, match="does not support"):
            use()
    with pytest.raises(ValueError, match="rest_state"):
        hl_model(0.0).rest_density(np.zeros(3))
    with pytest.raises(ValueError, match="sustains itself"):
        ep.EPPLY.from_params("top_hat", l0=0.3, alpha=0.7).rest_density(np.zeros(3))
    glass = ep.EPPLY.from_params("top_hat", l0=0.3, alpha=0.2)  # alpha_c = 0.455
    assert np.array_equal(
        glass.rest_density([0.5, 1.5]),
        glass.replace(alpha=0.0).rest_density([0.5, 1.5]),
    )
    x = -1.03 + 0.1 * np.arange(30)
    q = m.post_hop_on(x, 0.1)
    assert np.count_nonzero(q) == 2 and q.sum() * 0.1 == pytest.approx(1, abs=1e-15)
    assert abs((x * q).sum()) < 1e-15
    with pytest.raises(ValueError, match="shear_rate=0"):
        ep.steady_state(m, 0.0)


# ----------------------------------------------------------------- time stepping
# The engine's noise step (engine.kernels.noise_step): tested here against the
# exact steady states, the derived HL closed forms and the rest state.


def test_time_stepped_start_up_reaches_the_exact_steady_stress():
    """Start-up of HL (alpha = 0.3, top hat, rebirth at 0) at gdot = 1 from the
    rest state ends within 1e-3 of the exact steady stress (noise.steady), with
    P >= 0 and the mass conserved to round-off throughout (the issue's test);
    delta rebirth without noise (the power law) ends at the l0 -> 0 closed form."""
    from epply_pde.protocols import StartUp

    m = hl_model(0.3)
    res = StartUp(1.0, 10.0, points=20).run(m, accuracy="fast")
    exact = ep.steady_state(m, 1.0).stress
    assert res["stress"][-1] == pytest.approx(exact, rel=1e-3)
    assert np.max(np.abs(res["mass"] - 1)) < 1e-12
    assert min(s.P.min() / s.P.max() for s in res.snapshots) >= -1e-13
    pl = ep.EPPLY.from_params("power_law", nu=2, l0=0.0)
    res = StartUp(1.0, 30.0, points=10).run(pl, accuracy="fast")
    assert res["stress"][-1] == pytest.approx(
        analytic.flow_curve_l0_zero(1.0, 2.0), rel=1e-3
    )


def test_rest_state_with_noise():
    """At rest: the liquid (alpha > 1/2) keeps its noise, D_0 of noise.hl to
    O(dl^2) on the lattice, and time stepping keeps the lattice's rest state to
    round-off in few, geometric steps (the step has exact fixed points); below
    1/2 HL at rest is a glass (Y = 0): the delta at 0. alpha_c for Gaussian
    rebirth is int P0 (1 - s^2)/2 over the well."""
    from epply_pde.noise import rest

    errs = []
    for n in (600, 1200):
        dl = 30.0 / n
        x = -15 + dl * (np.arange(n) + 0.5)
        D = rest.rest_diffusivity_on(hl_model(1.0), x, dl)
        errs.append(abs(D - hl.rest_diffusivity(1.0)))
    assert errs[1] < 1e-3 and errs[0] / errs[1] == pytest.approx(4, rel=0.1)
    grid = ep.make_grid((-15, 15), 600)
    state = ep.rest_state(hl_model(1.0), grid)
    res = ep.protocols.Protocol(["relax for 1000"]).run(
        hl_model(1.0), initial=state, accuracy="fast"
    )
    assert np.max(np.abs(res.final.P - state.data)) < 1e-12
    assert res.info["solver_steps"] < 200
    glass = ep.rest_state(hl_model(0.3), grid).data
    assert np.count_nonzero(glass) == 2
    g = ep.EPPLY.from_params("top_hat", l0=0.3)
    s = np.linspace(-1, 1, 200001)
    p0 = np.exp(-0.5 * (s / 0.3) ** 2) / (0.3 * math.sqrt(2 * math.pi))
    assert rest.critical_alpha(g) == pytest.approx(
        np.trapezoid(p0 * (1 - s**2) / 2, s), rel=1e-8
    )


def test_linear_response_of_the_liquid_in_time():
    """SAOS of the HL liquid (alpha = 1) time-stepped from its rest state at
    strain amplitude 1e-3 meets the derived complex modulus (noise.hl; the setting
    of Sollich, Olivier & Bresch, J. Phys. A 50 (2017)) at three frequencies."""
    from epply_pde.protocols import Oscillate, Protocol, Record
    from epply_pde.response import moduli_from_waveform

    m = hl_model(1.0)
    for w in (0.3, 1.0, 3.0):
        rec = Record(spacing="linear", points=640)
        res = Protocol([Oscillate(1e-3, w, 10, record=rec)]).run(m, accuracy="fast")
        tab = res.step_table("oscillate")
        last = tab["time"] > tab["time"][-1] - 8 * math.pi / w
        gp, gpp = moduli_from_waveform(
            tab["time"][last], tab["strain"][last], tab["stress"][last], w
        )
        exact = hl.complex_modulus(1.0, w)
        assert gp == pytest.approx(exact.real, rel=3e-3)
        assert gpp == pytest.approx(exact.imag, rel=3e-3)


def test_every_protocol_runs_with_noise_and_delta_rebirth():
    """The probe, creep, oscillation, a step and relaxation with alpha > 0 and
    l0 = 0: finite, P >= 0, mass to round-off, the step raises the stress by
    exactly G step, and a hold keeps the stress on the target."""
    from epply_pde.protocols import Hold, Oscillate, Protocol, Relax, StepStrain

    for m in (hl_model(0.3), hl_model(1.0)):
        probe = ep.protocols.ResidualStressProbe(0.05, 10, 0.05, 100)
        res = probe.run(m, accuracy="fast")
        for name, col in res.columns.items():
            assert np.all(np.isfinite(col)), name
        assert np.max(np.abs(res["mass"] - 1)) < 1e-12
        assert min(s.P.min() / s.P.max() for s in res.snapshots) >= -1e-13
        hold = res.step_table("hold")
        assert np.max(np.abs(hold["stress"])) < 1e-12
        jump = res.step_table("step")["stress"][0] - hold["stress"][-1]
        assert jump == pytest.approx(0.05, abs=1e-12)
        steps = ["shear at 0.5 for 4", Hold(0.3, 10.0), Oscillate(0.2, 1, 1)]
        res = Protocol([*steps, StepStrain(0.1), Relax(50)]).run(m, accuracy="fast")
        assert np.allclose(res.step_table("hold")["stress"], 0.3, atol=1e-12)
        assert np.max(np.abs(res["mass"] - 1)) < 1e-12
        assert res.final.P.min() >= -1e-13 * res.final.P.max()


def test_engine_keeps_mass_positivity_and_loops_agree():
    """The noise step on a moving lattice: mass to round-off and P >= 0 at every
    step, for Gaussian and delta rebirth; the compiled loop takes the same steps
    as the numpy loop (both call the same kernels), up to a sliver step."""
    from epply_pde import engine as E

    grid = ep.make_grid((-6, 14), 800)
    for m in (
        hl_model(0.3),
        ep.EPPLY.from_params("power_law", nu=2, l0=0.4, alpha=0.5),
    ):
        start = E.lattice_from_field(ep.steady_state(m, 0.3, grid).field)
        out = []
        for compiled in (True, False):
            lat = start.copy()
            eng = E.Engine(m, ep.ShearRate(0.5), E.Controls(rtol=1e-5))
            eng.compiled, eng.interpreted_steps = compiled, 0
            eng.advance(lat, 2.0)
            assert lat.P.sum() * lat.dl == pytest.approx(1.0, abs=1e-13)
            assert lat.P.min() >= -1e-13 * lat.P.max()
            out.append((lat, eng.steps))
        (a, na), (b, nb) = out
        # the loops agree to round-off, not bit for bit (the numpy loop relabels
        # through Lattice.shift): where a step ends a round-off away from both a
        # node crossing and the end time, one loop may take a last sliver step
        # (1.3e-14 of time measured for the top hat here) that the other does not
        assert abs(na - nb) <= 1 and np.max(np.abs(a.P - b.P)) < 1e-11


def test_aging_after_cessation():
    """After flow stops in the HL glass (alpha < 1/2) the noise dies out as
    D ~ 1/t^2 [Sollich, Olivier & Bresch, J. Phys. A 50 (2017)]: the log-log
    slope of Y(t) over t = 3..100 is -2 (within the pre-asymptotic drift measured
    here, -1.96 to -2.28, on a grid fine enough for the layer sqrt(D) ~ 1/t)."""
    from epply_pde.protocols import Protocol, Record, Relax, Shear

    m = hl_model(0.3)
    acc = ep.LEVELS["default"].replace(cells_per_ly=240)
    rec = Record(points=10, first=1.0)
    steps = [Shear(0.1, until_steady=True), Relax(300.0, record=rec)]
    res = Protocol(steps).run(m, accuracy=acc)
    tab = res.step_table("relax")
    t, Y = tab["time"] - tab["time"][0], tab["yield_rate"]
    late = (t >= 3) & (t <= 100)
    slope = np.polyfit(np.log(t[late]), np.log(Y[late]), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.3)
    assert np.all(np.diff(Y[t > 0]) < 0)


def test_scene_files_take_alpha_and_delta_rebirth(tmp_path):
    """alpha and l0 = 0 in a scene's [material]; sigma_y then scales HL's yield
    stress (noise.hl); a negative alpha is refused naming it."""
    from epply_pde.scenes import load_scene

    text = """
[scene]
name = "hl"
[material]
well = "top_hat"
l0 = 0
alpha = 0.3
tau0 = "10 s"
sigma_y = "{sy}"
[protocol]
steps = ["shear at 0.1 1/s for 20 s"]
"""
    path = tmp_path / "hl.toml"
    path.write_text(text.format(sy="5 Pa"))
    scene = load_scene(path)
    assert scene.model == hl_model(0.3)
    assert scene.sigma_y == pytest.approx(5.0)
    assert scene.scaling.stress_scale == pytest.approx(5.0 / hl.yield_stress(0.3))
    path.write_text(text.format(sy="5 Pa").replace("alpha = 0.3", "alpha = -1"))
    with pytest.raises(ValueError, match="alpha"):
        load_scene(path)

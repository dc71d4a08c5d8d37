"""The top hat sheared slowly (issue 12 item 5): the yield rate interpolated with
its fitted decay factored out, the flat well's shortcuts in the compiled loop, and
their agreement with the way before (``Controls(fit_yield=False)``)."""

import functools

import numpy as np
import pytest
from scipy.integrate import quad

import epply_pde as ep
from epply_pde import engine as E
from epply_pde.engine import kernels as K
from epply_pde.engine import loops as L
from epply_pde.protocols import Hold, Protocol, Relax, Shear, StartUp

TOP_HAT = ep.EPPLY.from_params("top_hat", l0=0.65)


def _old_way(monkeypatch):
    """Protocols build their engine's Controls in the runner: switch the fit off."""
    import epply_pde.protocols.runner as runner

    monkeypatch.setattr(
        runner, "Controls", functools.partial(E.Controls, fit_yield=False)
    )


@pytest.mark.parametrize(
    "a, b", [(0.0, 0.7), (0.3, 0.3), (2.0, 0.4), (0.1, 5.0), (3.0, 29.0)]
)
def test_fitted_moments_against_quadrature(a, b):
    for m, got in enumerate(K._fitted_moments(a, b)):
        want = quad(
            lambda u, m=m: np.exp(-a * (1 - u) - b * u) * u**m,
            0,
            1,
            epsabs=0,
            epsrel=1e-13,
        )[0]
        assert got == pytest.approx(want, rel=1e-12)
    # without a fit they are the plain moments
    assert K._fitted_moments(a, 0.0) == K._moments(a)[:3]


def test_fitted_collocation_is_exact_between_crossings():
    """Frozen nodes of the top hat (r = 0 or 1/tau, P0 fixed): the yield decays as
    exp(-(1/tau - c) t), c the part of P0 where r > 0, so the fitted collocation
    step is exact for a step of any length, and its error estimate vanishes."""
    n, dl, tau = 40, 0.1, 0.7
    x = -2.0 + dl * np.arange(n)
    r = np.where(np.abs(x) > 1.0, 1.0 / tau, 0.0)
    q = np.exp(-0.5 * (x / 0.65) ** 2)
    q /= q.sum() * dl
    P = np.exp(-0.5 * ((x - 0.5) / 0.4) ** 2)
    P /= P.sum() * dl
    Y0 = float((r * P).sum() * dl)
    c = float((r * q).sum() * dl)
    kappa = K.fitted_decay(P, r, q, dl)
    assert kappa == pytest.approx(1 / tau - c, rel=1e-14)
    for h in (0.05, 1.0, 6.0):
        out = np.empty(n)
        yh, y1, err = K.collocation_step(
            P, r, r, r, q, q, q, 0.5 * h * r, h * r, Y0, h, dl, out, kappa
        )
        k = 1 / tau - c
        assert y1 == pytest.approx(Y0 * np.exp(-k * h), rel=1e-12)
        assert yh == pytest.approx(Y0 * np.exp(-0.5 * k * h), rel=1e-12)
        # exact: inside, P + q int Y; outside, P e^{-h/tau} + q int e^{-(h-s)/tau} Y
        inside = Y0 * -np.expm1(-k * h) / k
        outside = Y0 * (np.exp(-k * h) - np.exp(-h / tau)) / (1 / tau - k)
        want = np.where(r > 0, P * np.exp(-h / tau) + q * outside, P + q * inside)
        assert np.max(np.abs(out - want)) < 1e-13 * P.max()
        assert err < 1e-14
        # the interpolation of Y itself is far off on the long steps
        old = np.empty(n)
        *_, err_old = K.collocation_step(
            P, r, r, r, q, q, q, 0.5 * h * r, h * r, Y0, h, dl, old
        )
        assert h < 0.1 or err_old > 1e-5


def test_fitted_collocation_compiled_equals_python():
    rng = np.random.default_rng(5)
    n = 60
    P, q0, qh, q1 = (rng.random(n) for _ in range(4))
    r = rng.random(n) * 3
    lamh, lam1 = 0.5 * r * 0.8, r * 0.8
    args = (P, r, r, r, q0, qh, q1, lamh, lam1, 0.4, 0.8, 0.05)
    out_c, out_p = np.empty(n), np.empty(n)
    got = K.collocation_step(*args, out_c, 1.3)
    want = K.collocation_step.py_func(*args, out_p, 1.3)
    assert np.allclose(got, want, rtol=1e-13)
    assert np.allclose(out_c, out_p, rtol=1e-13, atol=1e-16)


def test_post_hop_recurrence_equals_the_gaussian():
    for l0, dl, x0 in [(0.65, 1 / 480, -5.9), (0.05, 0.004, -3.0), (2.0, 0.1, -40.0)]:
        n = 3001
        q = np.empty(n)
        L._post_hop_recurrence(l0, x0, dl, q)
        x = x0 + dl * np.arange(n)
        want = np.exp(-0.5 * (x / l0) ** 2)
        want /= want.sum() * dl
        held = want > 1e-30 * want.max()
        assert np.max(np.abs(q[held] / want[held] - 1)) < 1e-13
        assert np.max(np.abs(q - want)) < 1e-13 * want.max()
        assert np.all(np.isfinite(q)) and q.min() >= 0.0


def _startup(rtol, fit, rate=0.05, T=40.0, compiled=True):
    grid = ep.make_grid((-6, 8), 700)
    lat = E.lattice_from_field(ep.steady_state(TOP_HAT, 0.2, grid).field)
    eng = E.Engine(TOP_HAT, ep.ShearRate(rate), E.Controls(rtol=rtol, fit_yield=fit))
    eng.compiled, eng.interpreted_steps = compiled, 0
    stress = []
    for t in np.linspace(0, T, 21)[1:]:
        eng.advance(lat, t)
        stress.append(E.stress(TOP_HAT, lat))
        assert lat.P.sum() * lat.dl == pytest.approx(1.0, abs=1e-13)
        assert lat.P.min() >= 0.0
    return lat, np.array(stress), eng.steps


def test_fitted_yield_agrees_with_the_old_way():
    """Slow shear of the top hat from a faster steady state: the fitted path against
    the interpolated yield at tight tolerance, and each against itself tighter.
    About one step per node crossing (one every dl / rate = 0.4 here), where the
    old way takes three or more; mass to round-off and P >= 0 after every
    recorded time."""
    new, s_new, n_new = _startup(1e-9, True)
    old, s_old, n_old = _startup(1e-9, False)
    assert np.max(np.abs(s_new - s_old)) < 1e-11  # measured 2e-13
    assert np.max(np.abs(new.P - old.P)) < 1e-11 * old.P.max()
    crossings = 40.0 / (new.dl / 0.05)
    _, s_fit, n_fit = _startup(1e-5, True)
    _, s_int, n_int = _startup(1e-5, False)
    assert n_fit < 1.4 * crossings and n_int > 3 * n_fit  # measured 134, 425
    # at the same tolerance, as accurate (measured 4.7e-9 against 3.4e-9 here)
    err_fit = np.max(np.abs(s_fit - s_new))
    assert err_fit < 1e-8 and err_fit < 2 * np.max(np.abs(s_int - s_new))


def test_compiled_loop_equals_numpy_loop_on_the_top_hat():
    """The compiled loop's flat-well shortcuts (start rates along the step, P0 by
    its recurrence) against the numpy loop's exact integrals and exps."""
    a, sa, na = _startup(1e-6, True, compiled=True)
    b, sb, nb = _startup(1e-6, True, compiled=False)
    assert na == nb
    assert np.max(np.abs(a.P - b.P)) < 1e-11
    assert np.max(np.abs(sa - sb)) < 1e-12


def test_protocols_agree_with_the_old_way(monkeypatch):
    """Start-up, creep and relaxation of the top hat (the fit is used in shear
    only; creep and relaxation keep the old way, so only the state they start
    from differs) and the mass, at tight tolerance."""
    steps = [Shear(0.02, 30.0), Hold(0.3, 20.0), Relax(50.0)]
    acc = ep.LEVELS["fast"].replace(rtol=1e-9)
    new = Protocol(steps).run(TOP_HAT, accuracy=acc)
    _old_way(monkeypatch)
    old = Protocol(steps).run(TOP_HAT, accuracy=acc)
    for key in ("stress", "strain", "mass"):
        assert np.max(np.abs(new[key] - old[key])) < 2e-9
    assert np.max(np.abs(new["mass"] - 1)) < 1e-12
    assert new.final.P.min() >= 0.0


def test_slow_start_up_reaches_the_exact_steady_stress():
    """StartUp(0.01, 6) on the top hat of rate 1 (power law nu = 0): about one
    step per node crossing (1298 steps for 1206 crossings; 3529 without the fit),
    and the exact steady stress at the end (to 1e-4, the lattice's error)."""
    m = ep.EPPLY.from_params("power_law", nu=0, eps=0.0, l0=0.65)
    res = StartUp(0.01, 6.0, points=20).run(m)
    o = StartUp.overshoot(res)
    assert abs(o["stress_end"] / o["stress_steady"] - 1) < 2e-4
    crossings = 6.0 / res.info["dl"]
    assert res.steps[0].solver_steps < 1.1 * crossings

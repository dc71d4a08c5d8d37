"""The time-dependent equation: py-pde PDE class, the engine and the epply solver."""

import numpy as np
import pytest
from pde import ScalarField

import epply_pde as ep
from epply_pde import engine as E
from epply_pde import observables as obs


def _lattice(field):
    return ep.solvers.lattice_from_field(field)


DRIVES = [0.3, -0.3, ep.HoldStress(0.2), ep.Oscillation(0.5, 2.0)]


@pytest.mark.parametrize("drive", DRIVES, ids=str)
def test_numba_rhs_equals_numpy(young_foam, drive):
    grid = ep.make_grid((-6, 6), 300)
    state = ep.steady_state(young_foam, 0.05, grid).field
    eq = ep.EPPLYPDE(young_foam, drive)
    compiled = eq.make_pde_rhs(state, backend="numba")
    # round-off relative to the largest term (the advective flux / dl, or r P)
    dl = grid.discretization[0]
    scale = state.data.max() * (young_foam.rate(grid.cell_coords[:, 0]).max() + 1 / dl)
    for t in (0.0, 0.7):
        ref = eq.evolution_rate(state, t).data
        got = compiled(state.data, t)
        assert np.max(np.abs(got - ref)) <= 1e-14 * scale
        # the semi-discrete right-hand side conserves mass
        assert abs(got.sum()) * grid.discretization[0] < 1e-15


def test_hold_rate_keeps_stress_stationary(young_foam):
    """Under HoldStress the semi-discrete stress rate is zero (exact control law;
    without the feedback that pulls a state away from the target back to it)."""
    grid = ep.make_grid((-6, 6), 300)
    state = ep.steady_state(young_foam, 0.05, grid).field
    x, dl = grid.cell_coords[:, 0], grid.discretization[0]
    eq = ep.EPPLYPDE(young_foam, ep.HoldStress(0.3), feedback=0.0)
    rate = eq.evolution_rate(state).data
    assert abs((x * rate).sum() * dl) < 1e-15


@pytest.mark.parametrize("solver", ["epply", "euler"])
def test_mass_and_positivity(young_foam, solver):
    grid = ep.make_grid((-6, 6), 240)
    state = ep.rest_state(young_foam, grid)
    eq = ep.EPPLYPDE(young_foam, 0.5)
    kw = {"dt": 1e-3, "backend": "numba"} if solver == "euler" else {}
    out = eq.solve(state, t_range=4.0, solver=solver, tracker=None, **kw)
    assert obs.mass(out) == pytest.approx(1.0, abs=1e-12)
    assert out.data.min() >= -1e-12


def test_engine_conserves_mass_to_roundoff(young_foam):
    grid = ep.make_grid((-6, 6), 300)
    lat = _lattice(ep.steady_state(young_foam, 0.01, grid).field)
    for drive, t in [(ep.HoldStress(0.0), 1.0), (ep.ShearRate(0.0), 1e4), (0.7, 3.0)]:
        eng = E.Engine(young_foam, ep.drives.as_drive(drive), E.Controls(rtol=1e-6))
        eng.advance(lat, lat.t + t)
        assert lat.P.sum() * lat.dl == pytest.approx(1.0, abs=1e-12)
        assert lat.P.min() >= 0.0


def test_engine_kernels_match_python():
    """The compiled collocation step equals its pure-Python source."""
    rng = np.random.default_rng(3)
    n = 50
    P = rng.random(n)
    r0, rh, r1 = rng.random(n) * 3, rng.random(n) * 3, rng.random(n) * 3
    q0, qh, q1 = rng.random(n), rng.random(n), rng.random(n)
    lamh, lam1 = rng.random(n) * 0.7, rng.random(n) * 2.0
    args = (P, r0, rh, r1, q0, qh, q1, lamh, lam1, 0.4, 0.3, 0.05)
    out_c, out_p = np.empty(n), np.empty(n)
    got = E.collocation_step(*args, out_c)
    want = E.collocation_step.py_func(*args, out_p)
    assert np.allclose(got, want, rtol=1e-13)
    assert np.allclose(out_c, out_p, rtol=1e-13, atol=1e-16)
    for a in (0.0, 1e-3, 0.49, 0.51, 3.0, 80.0):
        assert np.allclose(E._moments(a), E._moments.py_func(a), rtol=1e-14)


@pytest.mark.parametrize("a", [0.0, 1e-6, 0.2, 0.5, 0.5000001, 2.0, 40.0, 1e4])
def test_collocation_moments(a):
    """mu_m(a) = int_0^1 exp(-a (1-u)) u^m du, against Gauss-Legendre quadrature."""
    from scipy.integrate import quad

    knee = [max(0.0, 1 - k / a) for k in (1, 10, 40)] if a > 0 else []
    for m, got in enumerate(E._moments(a)[:3]):
        want = quad(
            lambda u, m=m: np.exp(-a * (1 - u)) * u**m,
            0,
            1,
            points=knee or None,
            epsabs=0,
            epsrel=1e-13,
            limit=200,
        )[0]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-300)


def test_relaxation_stress_is_exact_survivor_sum(young_foam):
    """At gdot = 0 reborn elements are symmetric, so sigma(t) = G sum x P e^{-r t}."""
    grid = ep.make_grid((-6, 6), 300)
    lat = _lattice(ep.steady_state(young_foam, 0.01, grid).field)
    lat.shift(0.3)  # half a cell: the lattice stays symmetric about 0
    x, P0 = lat.x.copy(), lat.P.copy()
    eng = E.Engine(young_foam, ep.ShearRate(0.0), E.Controls(rtol=1e-4))
    for t in np.logspace(-2, 4, 7):
        eng.advance(lat, t)
        exact = (x * P0 * np.exp(-young_foam.rate(x) * t)).sum() * lat.dl
        assert E.stress(young_foam, lat) == pytest.approx(exact, rel=1e-12, abs=1e-15)


def test_relaxation_cost_grows_like_log_t(young_foam):
    grid = ep.make_grid((-6, 6), 300)
    steps = []
    for t_end in (1e4, 1e5):
        lat = _lattice(ep.steady_state(young_foam, 0.01, grid).field)
        eng = E.Engine(young_foam, ep.ShearRate(0.0), E.Controls(rtol=1e-5))
        eng.advance(lat, t_end)
        steps.append(eng.steps)
    assert steps[1] < 1.3 * steps[0]


def test_step_strain_is_exact_for_subgrid_shifts(carbopol):
    grid = ep.make_grid((-6, 6), 1200)  # dl = 1e-2
    lat = _lattice(ep.steady_state(carbopol, 0.01, grid).field)
    s0 = E.stress(carbopol, lat)
    for delta in (1e-4, 3.3e-3, 0.0123, -0.5):
        before = E.stress(carbopol, lat)
        lat.shift(delta)
        assert E.stress(carbopol, lat) - before == pytest.approx(delta, abs=1e-14)
    assert lat.P.sum() * lat.dl == pytest.approx(1.0, abs=1e-14)
    assert E.stress(carbopol, lat) - s0 == pytest.approx(
        1e-4 + 3.3e-3 + 0.0123 - 0.5, abs=1e-13
    )


def test_reported_state_preserves_mass_and_stress(carbopol):
    grid = ep.make_grid((-6, 6), 600)
    lat = _lattice(ep.steady_state(carbopol, 0.01, grid).field)
    lat.shift(0.0137)
    P = ep.ScalarField(grid, lat.on_grid()) if hasattr(ep, "ScalarField") else None
    from pde import ScalarField

    P = ScalarField(grid, lat.on_grid())
    assert obs.mass(P) == pytest.approx(1.0, abs=1e-14)
    assert obs.stress(P, carbopol) == pytest.approx(E.stress(carbopol, lat), abs=1e-14)
    assert P.data.min() >= 0


def test_zero_stress_hold(young_foam):
    """Training: |sigma| stays below 1e-10 while the strain recovers."""
    grid = ep.make_grid((-6, 6), 600)
    lat = _lattice(ep.steady_state(young_foam, 0.01, grid).field)
    lat.shift(-E.stress(young_foam, lat))
    eng = E.Engine(young_foam, ep.HoldStress(0.0), E.Controls(rtol=1e-6))
    strains = []
    for t in (0.01, 0.1, 1.0):
        eng.advance(lat, t)
        assert abs(E.stress(young_foam, lat)) < 1e-10
        strains.append(lat.strain)
    assert strains[0] > strains[1] > strains[2]  # recovery continues backwards


@pytest.mark.parametrize("gdot", [0.1, -0.1])
def test_mirror_symmetry_in_time(young_foam, gdot):
    grid = ep.make_grid((-7, 7), 350)
    state = ep.rest_state(young_foam, grid)
    outs = []
    for g in (gdot, -gdot):
        eq = ep.EPPLYPDE(young_foam, g)
        outs.append(eq.solve(state, t_range=3.0, solver="epply", tracker=None))
    assert np.allclose(outs[1].data, outs[0].data[::-1], rtol=1e-10, atol=1e-14)
    s0, s1 = (obs.stress(o, young_foam) for o in outs)
    assert s1 == pytest.approx(-s0, rel=1e-10)


def test_time_stepping_converges_to_exact_steady_state(young_foam):
    """Shear from rest at gdot = 0.1 for a strain of 20; the remaining difference to
    the exact steady state is the grid's quadrature error, which falls as dl^2 or
    faster; the time error is below it at rtol 1e-7."""
    exact = ep.steady_state(young_foam, 0.1)
    errs = []
    for n in (200, 400, 800):
        grid = ep.make_grid((-8, 8), n)
        lat = _lattice(ep.rest_state(young_foam, grid))
        eng = E.Engine(young_foam, ep.ShearRate(0.1), E.Controls(rtol=1e-7))
        eng.advance(lat, 200.0)
        errs.append(abs(E.stress(young_foam, lat) - exact.stress))
    order = np.log2(errs[0] / errs[1]), np.log2(errs[1] / errs[2])
    assert errs[-1] < 1e-7
    assert min(order) > 1.8, (errs, order)


def test_euler_solver_reaches_steady_state(young_foam):
    """py-pde's own Euler on the lab-frame FV form (the comparison path)."""
    grid = ep.make_grid((-6, 6), 240)
    state = ep.rest_state(young_foam, grid)
    eq = ep.EPPLYPDE(young_foam, 0.1)
    out = eq.solve(
        state, t_range=150.0, dt=5e-3, solver="euler", backend="numba", tracker=None
    )
    exact = ep.steady_state(young_foam, 0.1)
    assert obs.stress(out, young_foam) == pytest.approx(exact.stress, rel=2e-3)


def test_domain_error_when_grid_is_too_short(young_foam):
    grid = ep.make_grid((-7, 3), 250)
    lat = _lattice(ep.rest_state(young_foam, grid))
    eng = E.Engine(young_foam, ep.ShearRate(1.0), E.Controls(rtol=1e-4))
    with pytest.raises(ep.DomainError, match="upper edge"):
        eng.advance(lat, 50.0)


def test_bad_states_are_refused(young_foam):
    grid = ep.make_grid((-6, 6), 100)
    bad = ep.rest_state(young_foam, grid)
    bad.data[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        _lattice(bad)
    bad.data[3] = -1.0
    with pytest.raises(ValueError, match="negative"):
        _lattice(bad)


def test_rhs_on_arbitrary_state_conserves_mass(young_foam):
    """A random positive state with mass at the edges: the zero-flux boundaries keep
    all of it (physical states have ~1e-40 there and would not show a leak)."""
    grid = ep.make_grid((-6, 6), 120)
    rng = np.random.default_rng(7)
    state = ep.rest_state(young_foam, grid)
    state.data[:] = rng.random(120)
    dl = grid.discretization[0]
    for drive in DRIVES:
        eq = ep.EPPLYPDE(young_foam, drive)
        ref = eq.evolution_rate(state, 0.2).data
        got = eq.make_pde_rhs(state, backend="numba")(state.data, 0.2)
        assert abs(ref.sum() * dl) < 1e-13
        assert np.allclose(got, ref, rtol=1e-13, atol=1e-13)


def test_koren_faces():
    """Exact for linear data, upwind at extrema, bounded by neighbours (TVD)."""
    faces = ep.equation._koren_faces.py_func
    x = np.arange(10.0)
    assert np.allclose(faces(2 * x + 1, 1.0)[1:], 2 * (x[1:-1] + 0.5) + 1)
    assert np.allclose(faces(2 * x + 1, -1.0)[:-1], 2 * (x[:-2] + 0.5) + 1)
    bump = np.array([0, 0, 1, 3, 1, 0, 0.0])
    f = faces(bump, 1.0)
    assert f[3] == bump[3]  # the maximum: no overshoot
    lo = np.minimum(bump[:-1], bump[1:])
    hi = np.maximum(bump[:-1], bump[1:])
    assert np.all(f >= lo - 1e-15) and np.all(f <= hi + 1e-15)


def test_advection_adds_little_numerical_diffusion():
    """Advect a Gaussian of width 0.1 by 1 (r = 0): first-order upwind spreads its
    variance by gdot dl t (diffusion gdot dl / 2); the Koren scheme by far less."""
    n, dl = 400, 0.01
    x = (np.arange(n) - n / 2 + 0.5) * dl
    P0 = np.exp(-0.5 * ((x + 0.5) / 0.1) ** 2)
    P0 /= P0.sum() * dl
    zeros = np.zeros(n)
    out = np.empty(n)

    def variance(P):
        m = (x * P).sum() * dl
        return ((x - m) ** 2 * P).sum() * dl

    rate_one = np.array([1.0, 0.0, 0.0])

    def rhs(P, limited):
        if limited:  # the package's Koren scheme with r = P0 = 0
            ep.equation._rhs(P, x, zeros, zeros, dl, 0, rate_one, 0.0, out, 0.0)
            return out.copy()
        flux = np.concatenate([[0.0], P[:-1], [0.0]]) / dl  # first-order upwind
        return -np.diff(flux)

    def advect(limited):
        P = P0.copy()
        dt = 0.2 * dl
        for _ in range(int(round(1.0 / dt))):  # SSP-RK2 (Heun)
            Ps = P + dt * rhs(P, limited)
            P = 0.5 * (P + Ps + dt * rhs(Ps, limited))
        return P

    upwind = variance(advect(False)) - variance(P0)
    koren = variance(advect(True)) - variance(P0)
    assert upwind == pytest.approx(dl * 1.0, rel=0.02)  # 2 D t with D = gdot dl / 2
    # measured: the Koren scheme spreads the variance by 3.9e-6 against upwind's
    # 1.0e-2 here (2600 times less), keeps P >= 0, and clips the peak by 2%
    assert abs(koren) < 1e-3 * upwind, koren


def test_relabelling_keeps_mass_that_leaves_the_grid():
    P = np.ones(20)
    for delta in (0.73, -0.57, 1.26, 4.0, -8.0):
        lat = E.Lattice(P.copy(), -0.95, 0.1, -0.95)
        lat.shift(delta)
        assert lat.P.sum() == pytest.approx(20.0, rel=1e-15)
        assert abs(lat.x0 - lat.anchor) <= 0.05 + 1e-12


@pytest.mark.parametrize(
    "name, drive, T",
    [
        ("relax", ep.ShearRate(0.0), 2.0),
        ("shear", ep.ShearRate(0.5), 2.0),
        ("hold", ep.HoldStress(0.0), 1.0),
        ("oscillation", ep.Oscillation(0.5, 2.0), 3.0),
    ],
)
def test_engine_order(young_foam, name, drive, T):
    """Fixed steps h = 0.2 ... 0.05 against h = 1e-3: the error (L1 of P, and the
    strain) falls at the declared order engine.ORDER."""
    grid = ep.make_grid((-6, 6), 600)
    base = _lattice(ep.steady_state(young_foam, 0.01, grid).field)
    base.shift(-E.stress(young_foam, base))

    def run(h):
        lat = base.copy()
        eng = E.Engine(young_foam, drive, E.Controls(rtol=1e300, h_max=h, h_first=h))
        eng.interpreted_steps = 0  # one loop for every h: round-off alike (~1e-13)
        eng.advance(lat, T)
        return lat

    # h = 1e-3: its truncation error is (1e-3/0.05)^3 or ^4 of the finest's, below
    # 1e-13; a finer reference only adds the round-off of its many steps (~1e-12
    # after 2e4 steps, the size of a fourth-order error at h = 0.05)
    ref = run(1e-3)
    errs = []
    for h in (0.2, 0.1, 0.05):
        lat = run(h)
        errs.append(
            max(np.abs(lat.P - ref.P).sum() * lat.dl, abs(lat.strain - ref.strain))
        )
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > E.ORDER[name] - 0.4), (errs, orders)


@pytest.mark.parametrize(
    "drive, T",
    [
        (ep.ShearRate(0.1), 20.0),
        (ep.HoldStress(0.0), 1.0),
        (ep.HoldStress(0.45), 10.0),
        (ep.Oscillation(0.3, 1.0), 7.0),
        (ep.drives.StressRamp(0.05, 0.2), 8.0),
        (ep.drives.StressOscillation(0.3, 1.5, mean=0.1), 6.0),
    ],
    ids=str,
)
def test_compiled_loop_equals_numpy_loop(young_foam, drive, T):
    """The compiled moving loop (built-in wells) against the numpy reference loop
    (which plugin wells run): the same steps, and P, position and strain to
    round-off."""
    grid = ep.make_grid((-6, 8), 350)
    out = []
    for compiled in (True, False):
        lat = _lattice(ep.steady_state(young_foam, 0.01, grid).field)
        eng = E.Engine(young_foam, drive, E.Controls(rtol=1e-6))
        eng.compiled = compiled
        eng.interpreted_steps = 0  # compiled from the first step
        eng.advance(lat, T)
        out.append((lat, eng.steps))
    (a, na), (b, nb) = out
    assert na == nb
    assert np.max(np.abs(a.P - b.P)) < 1e-11
    assert a.x0 == pytest.approx(b.x0, abs=1e-11) and a.strain == pytest.approx(
        b.strain, abs=1e-11
    )


@pytest.mark.parametrize(
    "drive, T", [(ep.ShearRate(0.1), 20.0), (ep.HoldStress(0.45), 10.0)], ids=str
)
def test_handover_from_numpy_to_compiled_loop(young_foam, drive, T):
    """An engine runs its first steps in the numpy loop and the rest compiled; the
    handover (step size, previous rate and step for the stress predictor) must not
    change the run: the same steps and state as the numpy loop throughout."""
    grid = ep.make_grid((-6, 8), 350)
    out = []
    for handover in (7, None):
        lat = _lattice(ep.steady_state(young_foam, 0.01, grid).field)
        eng = E.Engine(young_foam, drive, E.Controls(rtol=1e-6))
        if handover is None:
            eng.compiled = False
        else:
            eng.interpreted_steps = handover
        eng.advance(lat, 0.3 * T)  # several calls, as the recorder makes them
        eng.advance(lat, T)
        out.append((lat, eng.steps))
    (a, na), (b, nb) = out
    assert na == nb > 7
    assert np.max(np.abs(a.P - b.P)) < 1e-11
    assert a.strain == pytest.approx(b.strain, abs=1e-11)


def test_top_hat_shear_steps_align_with_the_jumps():
    """Under shear, nodes cross the top hat's jumps one cell apart; ending the steps
    at those crossings (with one-sided rates) keeps each step smooth. Start-up to a
    strain of 6 at rate 0.01 then takes ~3500 steps without the fitted yield (11100
    across the crossings; 1300 with the fit, tests/test_engine_tophat.py) and
    still ends at the exact steady stress."""
    from epply_pde.protocols import StartUp

    m = ep.EPPLY.from_params("power_law", nu=0, eps=0.0, l0=0.65)
    res = StartUp(0.01, 6.0, points=20).run(m)
    o = StartUp.overshoot(res)
    assert abs(o["stress_end"] / o["stress_steady"] - 1) < 2e-4
    assert res.steps[0].solver_steps < 5000


def test_next_crossing():
    jumps = np.array([-1.0, 1.0])
    assert E.next_crossing(0.013, 0.1, jumps, 1.0) == pytest.approx(0.087)
    assert E.next_crossing(0.013, 0.1, jumps, -1.0) == pytest.approx(0.013)
    assert E.next_crossing(0.0, 0.1, jumps, 1.0) == pytest.approx(0.1)  # on a jump


def test_stress_holds_are_honest_under_py_pde_solvers(young_foam):
    """A stress hold with py-pde's solvers: scipy, which calls no post-step hook,
    runs it too (the strain is part of the state); each records the strain while
    the material flows, keeps the stress on the target and P >= 0; a state away
    from the held stress starts with the exact elastic jump, as under epply."""
    from epply_pde import trackers as T

    grid = ep.make_grid((-6, 10), 320)
    state = ep.steady_state(young_foam, 0.01, grid).field
    held = obs.stress(state, young_foam)  # flows on at about 0.01
    strain = {}
    for drive in (ep.HoldStress(held), ep.HoldStress(held + 0.1)):
        eq = ep.EPPLYPDE(young_foam, drive)
        for solver in ("runge-kutta", "scipy", "epply"):
            st = T.StressTracker(eq, [0.0, 1.0, 2.0])
            kw = {} if solver == "epply" else {"backend": "numpy"}  # (no compile)
            final = eq.solve(state, t_range=2.0, solver=solver, tracker=[st], **kw)
            tab = st.table()
            strain[drive.stress, solver] = tab["strain"]
            assert np.allclose(tab["stress"], drive.stress, rtol=0, atol=1e-12)
            assert final[0].data.min() >= -1e-6 * final[0].data.max(), solver
        for solver in ("runge-kutta", "scipy"):
            assert strain[drive.stress, solver] == pytest.approx(
                strain[drive.stress, "epply"], rel=0.05, abs=1e-4
            )
    assert strain[held, "scipy"][-1] == pytest.approx(0.02, rel=0.1)
    assert strain[held + 0.1, "scipy"][0] == pytest.approx(0.1, abs=1e-12)  # jump


@pytest.mark.parametrize(
    "drive, T",
    [
        (ep.ShearRate(0.0), 2.0),
        (ep.ShearRate(0.5), 2.0),
        (ep.HoldStress(0.0), 1.0),
        (ep.Oscillation(0.5, 2.0), 3.0),
    ],
    ids=str,
)
def test_engine_order_with_noise(young_foam, drive, T):
    """With mechanical noise (alpha = 0.3) every drive takes the extrapolated
    Euler step: fixed steps h = 0.2 ... 0.05 against h = 1e-4 fall at the order
    declared, engine.ORDER["noise"] (smooth well, Gaussian rebirth)."""
    m = young_foam.replace(alpha=0.3)
    grid = ep.make_grid((-6, 6), 600)
    base = _lattice(ep.steady_state(m, 0.3, grid).field)
    base.shift(-E.stress(m, base))

    def run(h):
        lat = base.copy()
        E.Engine(m, drive, E.Controls(rtol=1e300, h_max=h, h_first=h)).advance(lat, T)
        return lat

    ref = run(1e-4)
    errs = []
    for h in (0.2, 0.1, 0.05):
        lat = run(h)
        errs.append(
            max(np.abs(lat.P - ref.P).sum() * lat.dl, abs(lat.strain - ref.strain))
        )
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > E.ORDER["noise"] - 0.4), (errs, orders)


@pytest.mark.parametrize("l0", [0.0, 0.5])
def test_pde_noise_term(l0):
    """EPPLYPDE with alpha > 0: the compiled rhs equals numpy, conserves the mass
    (zero-flux diffusion), the noise part is alpha Y times the second difference,
    and the stress-hold rate keeps the first moment stationary."""
    m = ep.EPPLY.from_params("top_hat", l0=l0, alpha=0.4)
    grid = ep.make_grid((-4, 6), 200)
    x, dl = grid.cell_coords[:, 0], grid.discretization[0]
    state = ScalarField(grid, np.exp(-((x - 0.9) ** 2)) + 0.1 * np.exp(-x * x))
    state /= state.integral
    for drive in (ep.ShearRate(0.7), ep.HoldStress(0.3)):
        eq = ep.EPPLYPDE(m, drive, feedback=0.0)  # (the state is off the target)
        a = eq.evolution_rate(state, 0.1).data
        b = eq.make_pde_rhs(state, backend="numba")(state.data, 0.1)
        assert np.max(np.abs(a - b)) < 1e-11
        assert abs(b.sum() * dl) < 1e-12
        if drive.stress_controlled:
            assert abs((x * b).sum() * dl) < 1e-12
    plain = ep.EPPLYPDE(m.replace(alpha=0.0), 0.7).evolution_rate(state).data
    P = state.data
    r, _ = E.stepper.node_arrays(m, x, dl)
    Y = (r * P).sum() * dl
    second = np.diff(np.concatenate([[0.0], np.diff(P), [0.0]])) / dl**2
    noisy = ep.EPPLYPDE(m, 0.7).evolution_rate(state).data
    r0 = m.rate(x)  # without noise the rates are sampled, with noise averaged
    base = plain + (r0 - r) * P + m.post_hop_on(x, dl) * (Y - (r0 * P).sum() * dl)
    assert np.allclose(noisy - base, 0.4 * Y * second, atol=1e-10)

"""Every drive under every solver: stress holds, ramps and oscillations are part of
the equation, so py-pde's own solvers run them; the default solver; the weight that
reaches the grid's edges."""

import math
import re
import warnings

import numpy as np
import pytest
from pde import FieldCollection, ScalarField

import epply_pde as ep
from epply_pde import observables as obs
from epply_pde import trackers as T
from epply_pde.drives import StressOscillation, StressRamp
from epply_pde.equation import GridEdgeWarning

# py-pde's solvers run with the numpy backend here: the numba backend compiles the
# solver's loop around the right-hand side in every solve (5-40 s on 2 loaded cores);
# the compiled right-hand side equals the numpy one (test_collection_rhs_*)
NUMPY = {"backend": "numpy"}
CREEP_TIMES = [0.0, 1.0, 5.0, 10.0, 20.0]
DENSE = np.linspace(0.0, 20.0, 81)  # the epply runs' record, interpolated to the
# times py-pde's controller hands its trackers (within half a step of the asked)


@pytest.fixture(scope="module")
def foam():
    return ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)


@pytest.fixture(scope="module")
def rest(foam):
    # dl = 0.1: coarse, so that py-pde's explicit solvers stay quick; wide enough
    # that no weight reaches the 16 outer cells (the engine's edge watch)
    return ep.rest_state(foam, ep.make_grid((-6.5, 7.5), 140))


def _creep(foam, rest, solver, times=CREEP_TIMES, **kw):
    eq = ep.EPPLYPDE(foam, ep.HoldStress(0.5))
    st = T.StressTracker(eq, list(times))
    with warnings.catch_warnings():
        warnings.simplefilter("error", GridEdgeWarning)  # none on this grid
        final = eq.solve(rest, t_range=20.0, solver=solver, tracker=[st], **kw)
    return st.table(), final


@pytest.fixture(scope="module")
def creep_epply(foam, rest):
    return _creep(foam, rest, "epply", DENSE)[0]


@pytest.mark.parametrize("solver", ["scipy", "explicit", "implicit", "crank-nicolson"])
def test_creep_under_every_solver(foam, rest, creep_epply, solver):
    """A creep of 20 time units at sigma = 0.5 from rest (the elastic jump, then
    flow) under py-pde's solvers, against the exact-advection solver on the same
    grid (an independent discretisation): strain within 1 %, the stress held to
    1e-3 (to round-off, in fact), the mass kept, the strain in the state."""
    tab, final = _creep(foam, rest, solver, **NUMPY)
    assert isinstance(final, FieldCollection)
    assert np.allclose(tab["time"], CREEP_TIMES, atol=0.5)
    want = np.interp(tab["time"], creep_epply["time"], creep_epply["strain"])
    assert tab["strain"][0] == pytest.approx(0.5, abs=1e-12)  # the elastic jump
    assert want[-1] > 0.9  # it flows
    assert np.allclose(tab["strain"], want, rtol=0.01, atol=0)
    assert np.max(np.abs(tab["stress"] - 0.5)) < 1e-3
    assert np.max(np.abs(creep_epply["stress"] - 0.5)) < 1e-12
    assert np.max(np.abs(tab["mass"] - 1.0)) < 1e-12
    assert obs.strain(final) == pytest.approx(tab["strain"][-1], abs=1e-12)


RAMP_TIMES = tuple(np.linspace(0.0, 12.0, 7))


def _ramp(foam, rest, solver, times=RAMP_TIMES, **kw):
    eq = ep.EPPLYPDE(foam, StressRamp(0.05))
    st = T.StressTracker(eq, list(times))
    eq.solve(rest, t_range=12.0, solver=solver, tracker=[st], **kw)
    return st.table()


@pytest.fixture(scope="module")
def ramp_epply(foam, rest):
    return _ramp(foam, rest, "epply", np.linspace(0.0, 12.0, 49))


@pytest.mark.parametrize("solver", ["scipy", "runge-kutta"])
def test_stress_ramp(foam, rest, ramp_epply, solver):
    """A stress ramp sigma = 0.05 t from rest for 12 time units (through the yield
    stress): under py-pde's solvers and the epply solver the stress follows the
    target, and the strains agree (two independent discretisations)."""
    tab = _ramp(foam, rest, solver, **NUMPY)
    assert np.max(np.abs(tab["stress"] - 0.05 * tab["time"])) < 1e-6
    assert np.max(np.abs(ramp_epply["stress"] - 0.05 * ramp_epply["time"])) < 1e-12
    assert ramp_epply["strain"][-1] > 0.7  # it flows at the end
    want = np.interp(tab["time"], ramp_epply["time"], ramp_epply["strain"])
    assert np.allclose(tab["strain"], want, rtol=0.01, atol=1e-4)


@pytest.mark.parametrize("solver", ["epply", "scipy", "runge-kutta"])
def test_stress_oscillation_is_the_linear_response(foam, solver):
    """A small stress oscillation (0.01 at omega = 2) on the rest state: the strain
    waveform's G' and G'' are those of the state's exact step response
    (response.state_moduli, the survivor transform), to 0.2 % and 2 %."""
    from epply_pde.response import moduli_from_waveform, state_moduli

    w = 2.0
    grid = ep.make_grid((-6.5, 6.5), 130)
    state = ep.rest_state(foam, grid)
    x, dl = grid.cell_coords[:, 0], grid.discretization[0]
    exact = state_moduli(foam, x, state.data * dl, [w])[0]
    eq = ep.EPPLYPDE(foam, StressOscillation(0.01, w))
    period = 2 * math.pi / w
    times = np.linspace(2 * period, 5 * period, 121)
    st = T.StressTracker(eq, [0.0, *times])
    kw = {} if solver == "epply" else NUMPY
    eq.solve(state, t_range=5 * period, solver=solver, tracker=[st], **kw)
    tab = st.table()
    target = 0.01 * np.sin(w * tab["time"])
    assert np.max(np.abs(tab["stress"] - target)) < 1e-6
    g1, g2 = moduli_from_waveform(tab["time"][1:], tab["strain"][1:],
                                  tab["stress"][1:], w)  # fmt: skip
    assert g1 == pytest.approx(exact.real, rel=2e-3)
    assert g2 == pytest.approx(exact.imag, rel=2e-2)


@pytest.mark.parametrize(
    "drive",
    [
        ep.HoldStress(0.3),
        StressRamp(0.2, 0.1, t0=0.5),
        StressOscillation(0.2, 3.0, 0.4),
    ],
    ids=str,
)
@pytest.mark.parametrize("feedback", [0.0, 10.0])
def test_stress_drive_moves_the_stress_as_asked(young_foam, drive, feedback):
    """The semi-discrete stress rate is exactly dsigma_T/dt + k (sigma_T - sigma)
    and the mass rate zero, for a state away from the target (the feedback
    shows); the numpy reference and the compiled kernel agree."""
    grid = ep.make_grid((-6, 6), 300)
    P = ep.steady_state(young_foam, 0.05, grid).field
    x, dl = grid.cell_coords[:, 0], grid.discretization[0]
    eq = ep.EPPLYPDE(young_foam, drive, feedback=feedback)
    state = FieldCollection([P, ScalarField(grid, 0.7)])
    _, r, p0, _ = eq.arrays(P)
    out = np.empty_like(P.data)
    for t in (0.0, 0.9):
        s, ds = drive.target(t)
        want = ds + feedback * (s - obs.stress(P, young_foam))
        ref = eq.evolution_rate(state, t)
        g = ep.equation._rhs(P.data, x, r, p0, dl, drive.kind, drive.params, t, out,
                        0.0, 1.0, feedback)  # fmt: skip
        assert np.max(np.abs(out - ref[0].data)) < 1e-12 * np.abs(out).max()
        assert np.all(ref[1].data == g) and g == eq.shear_rate(state, t)
        assert (x * out).sum() * dl == pytest.approx(want, abs=1e-12)
        assert abs(out.sum() * dl) < 1e-13


def test_collection_rhs_compiled_equals_numpy(young_foam):
    """py-pde's compiled right-hand side of [P, strain] (the numba backend's)
    against the numpy reference: P's rate, and the strain's (the shear rate)."""
    grid = ep.make_grid((-6, 6), 200)
    P = ep.steady_state(young_foam, 0.05, grid).field
    state = FieldCollection([P, ScalarField(grid, -0.2)])
    eq = ep.EPPLYPDE(young_foam, StressOscillation(0.2, 3.0, 0.4))
    compiled = eq.make_pde_rhs(state, backend="numba")
    for t in (0.0, 0.9):
        ref = eq.evolution_rate(state, t).data
        got = compiled(state.data, t)
        assert got.shape == (2, 200)
        assert np.max(np.abs(got - ref)) <= 1e-13 * np.abs(ref).max()


def test_rate_drives_keep_their_state(young_foam):
    """A rate drive solves P alone, as before; with [P, strain] the strain member
    integrates the known rate (epply: exactly; scipy: to its tolerance)."""
    grid = ep.make_grid((-7, 7), 140)
    P = ep.rest_state(young_foam, grid)
    eq = ep.EPPLYPDE(young_foam, ep.Oscillation(0.2, 2.0))
    out = eq.solve(P, t_range=1.0, tracker=None)
    assert not isinstance(out, FieldCollection)
    state = FieldCollection([P, ScalarField(grid, 0.1)])
    want = 0.1 + 0.2 * math.sin(2.0)
    out = eq.solve(state, t_range=1.0, tracker=None)
    assert obs.strain(out) == pytest.approx(want, abs=1e-12)
    out = eq.solve(state, t_range=1.0, tracker=None, solver="scipy", rtol=1e-8,
                   atol=1e-10, **NUMPY)  # fmt: skip
    assert obs.strain(out) == pytest.approx(want, abs=1e-7)


def test_default_solver_is_the_exact_one(young_foam):
    """Without `solver`, solve takes the epply solver at the accuracy's step
    tolerance (1e-5 at "default"), the same run as solver="epply"; py-pde's
    fixed-step solvers take stable_dt without a dt, and it keeps P >= 0."""
    grid = ep.make_grid((-6, 8), 280)
    P = ep.rest_state(young_foam, grid)
    eq = ep.EPPLYPDE(young_foam, 1.0)
    a = eq.solve(P, t_range=5.0, tracker=None)
    assert eq.diagnostics["solver"]["class"] == "EPPLYSolver"
    steps = eq.diagnostics["solver"]["steps"]
    b = eq.solve(P, t_range=5.0, tracker=None, solver="epply", rtol=1e-5)
    assert np.array_equal(a.data, b.data)
    assert eq.diagnostics["solver"]["steps"] == steps
    eq.solve(P, t_range=5.0, tracker=None, accuracy="fast")
    assert eq.diagnostics["solver"]["steps"] < steps  # rtol 1e-3
    dt = eq.stable_dt(P, 5.0)
    out = eq.solve(P, t_range=0.5, tracker=None, solver="implicit", **NUMPY)
    assert eq.diagnostics["solver"]["dt"] == pytest.approx(dt)
    assert out.data.min() >= -1e-14 and obs.mass(out) == pytest.approx(1, abs=1e-12)


def _named_grid(message):
    m = re.search(r"make_grid\(\(([-\d.e+]+), ([-\d.e+]+)\), (\d+)\)", message)
    assert m, message
    return ep.make_grid((float(m[1]), float(m[2])), int(m[3]))


def test_py_pde_solver_warns_at_the_grid_edges(foam):
    """Shear at rate 1 on a grid that holds only the core of P: py-pde's zero-flux
    edges pile the weight up and the stress ends far from the exact one, so the run
    warns, naming the grid it needs; on that grid it does not warn, and the stress
    reaches the exact steady stress."""
    grid = ep.make_grid((-1.5, 1.5), 60)
    eq = ep.EPPLYPDE(foam, 1.0)
    with pytest.warns(GridEdgeWarning, match="edge of the grid") as seen:
        out = eq.solve(ep.rest_state(foam, grid), t_range=10.0, solver="scipy",
                       tracker=None, **NUMPY)  # fmt: skip
    exact = ep.steady_state(foam, 1.0).stress
    assert abs(obs.stress(out, foam) - exact) > 0.05  # the wrong answer it flags
    wide = _named_grid(str(seen[0].message))
    assert wide.discretization[0] == pytest.approx(grid.discretization[0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", GridEdgeWarning)
        out = eq.solve(ep.rest_state(foam, wide), t_range=10.0, solver="scipy",
                       tracker=None, **NUMPY)  # fmt: skip
    assert obs.stress(out, foam) == pytest.approx(exact, rel=3e-3)
    assert max(eq.diagnostics["edge_weight"]) < 1e-5


def test_epply_solver_widens_the_grid(foam):
    """The same run under the epply solver widens the grid (a warning says to
    what) and ends at the exact steady stress; with a tracker of one's own that
    already recorded, it cannot start again, and the DomainError names the grid."""
    grid = ep.make_grid((-1.5, 1.5), 60)
    eq = ep.EPPLYPDE(foam, 1.0)
    with pytest.warns(GridEdgeWarning, match="solving again on make_grid"):
        out = eq.solve(ep.rest_state(foam, grid), t_range=30.0, tracker=None)
    assert out.grid.shape[0] > 60
    assert obs.stress(out, foam) == pytest.approx(
        ep.steady_state(foam, 1.0).stress, rel=2e-3
    )
    st = T.StressTracker(eq, 1.0)
    with pytest.raises(ep.DomainError, match=r"needs make_grid\(\(") as err:
        eq.solve(ep.rest_state(foam, grid), t_range=30.0, tracker=[st])
    wide = _named_grid(str(err.value))
    out = eq.solve(ep.rest_state(foam, wide), t_range=30.0, tracker=None)
    assert out.grid.shape == wide.shape


def test_stress_drive_starts_with_the_elastic_jump(young_foam):
    """P alone under HoldStress: trackers see t = 0 after the exact elastic jump
    (stress on the target, strain = the jump), the same under every solver; P is
    shifted, to O(dl^2) of P(l - delta)."""
    grid = ep.make_grid((-6, 7), 260)
    P = ep.rest_state(young_foam, grid)
    eq = ep.EPPLYPDE(young_foam, ep.HoldStress(0.3))
    start = eq.prepared(P)
    x = grid.cell_coords[:, 0]
    assert obs.stress(start, young_foam) == pytest.approx(0.3, abs=1e-14)
    assert obs.strain(start) == pytest.approx(0.3, abs=1e-14)
    shifted = np.interp(x - 0.3, x, P.data)
    assert np.max(np.abs(start[0].data - shifted)) < 0.02 * P.data.max()
    for solver, kw in [("epply", {}), ("scipy", NUMPY)]:
        st = T.StressTracker(eq, [0.0, 0.5])
        eq.solve(P, t_range=0.5, solver=solver, tracker=[st], **kw)
        row = st.rows[0]
        assert row["time"] == 0 and row["stress"] == pytest.approx(0.3, abs=1e-14)
        assert row["strain"] == pytest.approx(0.3, abs=1e-14), solver

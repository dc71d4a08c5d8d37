"""EP-PLY across the rheometer gap: the closed form, the homogeneous limit,
conservation, Couette steady flow with a plug, cooperativity and transient
banding (issue 24)."""

import math

import numpy as np
import pytest

import epply_pde as ep
from epply_pde import analytic
from epply_pde.gap.geometry import local_rates
from epply_pde.protocols import (
    LAOS,
    Creep,
    Hold,
    Protocol,
    Record,
    Relax,
    ResidualStressProbe,
    Shear,
    StartUp,
    StepStrain,
)

FAST = ep.LEVELS["fast"]


@pytest.fixture
def foam():
    """The young foam (nu = 2, eps = 0.007, l0 = 0.8): no true yield stress."""
    return ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)


# ------------------------------------------------------------ the closed form
@pytest.mark.parametrize("kappa", [None, 1.3, 3.0])
@pytest.mark.parametrize("held", [False, True])
def test_local_rates_close_the_balance(kappa, held):
    """The local rates keep the stress profile's shape (d sigma_j/dt = G(gdot_j -
    h_j) proportional to w_j) and, with a rate imposed, sum to the wall's rate
    (sum a_j gdot_j); with the stress imposed every layer holds its own."""
    geometry = "planar" if kappa is None else "couette"
    gap = ep.Gap(cells=7, geometry=geometry, radius_ratio=kappa)
    a, c, b = gap.arrays()
    w = gap.stress_weights
    h = np.random.default_rng(3).normal(size=7)
    out = np.empty(7)
    local_rates(h, a, c, b, 0.37, held, out)
    if held:
        np.testing.assert_array_equal(out, h)
        return
    assert (a * out).sum() == pytest.approx(0.37, rel=1e-14)
    ratio = (out - h) / w
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-13)
    # equal plastic rates: every layer sheared by c_j times the wall's, exactly
    local_rates(np.full(7, 0.21), a, c, b, 0.37, False, out)
    if kappa is None:
        np.testing.assert_array_equal(out, 0.37)


def test_couette_velocity_of_a_uniform_rate():
    """A uniform local rate gdot in a Couette cell: omega(r) = gdot ln(R_o/r), so
    v/v_inner = rho ln(kappa/rho)/ln kappa; the apparent rate is gdot ln(kappa)
    /(kappa - 1) (both by hand)."""
    kappa = 1.8
    gap = ep.Gap(cells=40, geometry="couette", radius_ratio=kappa)
    rho = gap.radius(gap.positions)
    v = gap.velocity(np.full(40, 2.0))
    np.testing.assert_allclose(v, rho * np.log(kappa / rho) / math.log(kappa), 1e-13)
    assert gap.rate_weights.sum() == pytest.approx(math.log(kappa) / (kappa - 1), 1e-14)
    planar = ep.Gap(cells=4).velocity(np.array([1.0, 1.0, 1.0, 1.0]))
    np.testing.assert_allclose(planar, [0.875, 0.625, 0.375, 0.125], rtol=1e-15)
    assert np.all(np.isnan(ep.Gap(cells=3).velocity(np.zeros(3))))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"geometry": "couette", "radius_ratio": 1.0}, "must be > 1"),
        ({"geometry": "couette", "radius_ratio": 0.5}, "must be > 1"),
        ({"geometry": "couette"}, "needs radius_ratio"),
        ({"radius_ratio": 1.2}, "is for a Couette cell"),
        ({"cells": 1}, "at least 2 layers"),
        ({"cells": 2.5}, "at least 2 layers"),
        ({"cooperativity": -0.1}, "cooperativity=-0.1 is out of range"),
        ({"geometry": "cone"}, "use one of planar, couette"),
        ({"walls": ("no-flux", "sticky")}, "not understood"),
        ({"walls": ("no-flux", -1.0)}, "fluidity ratio=-1 is out of range"),
        ({"perturbation": -1e-3}, "perturbation=-0.001 is out of range"),
        ({"seed": 1.5}, "seed=1.5"),
    ],
)
def test_gap_refusals(kwargs, match):
    with pytest.raises(ValueError, match=match) as err:
        ep.Gap(**kwargs)
    assert "\n" not in str(err.value)


# ------------------------------------------------------- the homogeneous limit
@pytest.mark.parametrize(
    "protocol",
    [
        StartUp(0.1, 3.0, points=30),
        Creep(0.8, 30.0, record=Record(points=5)),
        LAOS(0.5, 1.0, cycles=2, points_per_cycle=16),
        ResidualStressProbe(0.01, 5.0, 0.01, 100.0, reading=Record(points=5)),
        Protocol([StepStrain(0.3), Relax(2.0), Shear(-0.05, 4.0)]),
    ],
    ids=["startup", "creep", "laos", "probe", "step-relax-shear"],
)
def test_homogeneous_planar_gap_is_one_material_point(foam, protocol):
    """Without a perturbation a planar gap stays homogeneous: its wall stress is
    that of a run of one material point to 1e-8, and its local rates are equal
    to 1e-10 (relative to the largest)."""
    one = protocol.run(foam, accuracy=FAST)
    gap = protocol.run(foam, accuracy=FAST, gap=ep.Gap(cells=3))
    assert len(gap) == len(one)
    np.testing.assert_allclose(gap["stress"], one["stress"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(gap["strain"], one["strain"], rtol=0, atol=1e-8)
    rates = gap.profiles["shear_rate"]
    scale = max(np.abs(rates).max(), 1e-300)
    assert np.ptp(rates, axis=1).max() <= 1e-10 * scale
    np.testing.assert_allclose(gap.positions, [1 / 6, 1 / 2, 5 / 6], rtol=1e-15)


# ---------------------------------------------------------------- conservation
@pytest.mark.parametrize(
    "gap",
    [
        ep.Gap(cells=6, perturbation=0.05, seed=2, cooperativity=0.2),
        ep.Gap(cells=6, geometry="couette", radius_ratio=1.4, perturbation=0.05),
    ],
    ids=["planar", "couette"],
)
def test_gap_conserves(foam, gap):
    """Every layer keeps its mass exactly; the wall strain is the integral of the
    local strains and, with a rate imposed, the imposed one; the wall rate is the
    integral of the local rates; the stress profile (uniform, or sigma r^2 in a
    Couette cell) holds at every recorded time; under a stress hold the inner
    wall stress stays on its target."""
    proto = Protocol(
        [Shear(0.2, 5.0, record=Record(spacing="linear", points=10)), Hold(0.3, 5.0)]
    )
    res = proto.run(foam, accuracy=FAST, gap=gap)
    prof = res.profiles
    np.testing.assert_allclose(prof["mass"], 1.0, rtol=0, atol=1e-12)
    a = gap.rate_weights
    np.testing.assert_allclose((a * prof["strain"]).sum(axis=1), res["strain"], 1e-12)
    shear = res.step_table(0)
    np.testing.assert_allclose(shear["strain"], 0.2 * shear["time"], rtol=1e-12)
    np.testing.assert_allclose(
        (a * prof["shear_rate"]).sum(axis=1)[res.steps[0].rows], 0.2, rtol=1e-12
    )
    sr2 = prof["stress"] * gap.radius(gap.positions) ** 2
    assert np.ptp(sr2, axis=1).max() <= 1e-12 * np.abs(sr2).max()
    hold = res.step_table(1)
    np.testing.assert_allclose(hold["stress"], 0.3, rtol=1e-12)
    assert np.ptp(prof["strain"][-1]) > 0  # the layers did shear differently
    final = res.final
    np.testing.assert_allclose(final.P.sum(axis=1) * final.dl, 1.0, atol=1e-12)


# ----------------------------------------------------- Couette flow and its plug
def _couette_plug(cells, duration, rtol):
    """A Couette cell (kappa = 1.5) of a true yield-stress material (eps = 0),
    presheared so that every layer flows, then sheared at an apparent rate at
    which the outer part stands as a plug."""
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.0, l0=0.5)
    gap = ep.Gap(cells=cells, geometry="couette", radius_ratio=1.5)
    record = Record(spacing="linear", points=10)
    proto = Protocol([Shear(0.5, 40.0, record=Record(points=2)),
                      Shear(0.01, duration, record=record)])  # fmt: skip
    res = proto.run(model, accuracy=FAST.replace(rtol=rtol), gap=gap)
    return model, gap, res


def _check_couette_plug(model, gap, res, flowing_above):
    """sigma r^2 is constant; the layers above `flowing_above` sigma_y that have
    flowed sit on the flow curve to 1e-3; below sigma_y the rate dies away; the
    edge is where sigma(r) = sigma_y: beyond it the material moves with the
    outer wall."""
    sigma_y = model.modulus * model.l_y * analytic.yield_stress(model.l0)
    prof = res.profiles
    rho = gap.radius(gap.positions)
    sr2 = prof["stress"] * rho**2
    assert np.ptp(sr2, axis=1).max() <= 1e-6 * np.abs(sr2).max()
    stress, rates = prof["stress"][-1], prof["shear_rate"][-1]
    assert stress[0] > 1.5 * sigma_y > 1.5 * stress[-1]  # flow and plug both there
    start = res.steps[1].rows.start
    strained = prof["strain"][-1] - prof["strain"][start]
    flowing = stress >= flowing_above * sigma_y
    assert flowing.sum() >= 2 and np.all(strained[flowing] > 2 * model.l_y)
    curve = ep.flow_curve(model, rates[flowing], rtol=1e-9)
    np.testing.assert_allclose(stress[flowing], curve, rtol=1e-3)
    plug = stress < sigma_y
    assert plug.sum() >= 2
    half = prof["shear_rate"][(start + len(res)) // 2]
    assert np.all(np.abs(rates[plug]) < 0.8 * np.abs(half[plug]))
    assert np.all(np.abs(rates[plug]) < 1e-2 * rates[0])
    edge = math.sqrt(res["stress"][-1] / sigma_y)  # sigma(r) = sigma_y, r / R_i
    assert np.all(prof["velocity"][-1][rho > edge] < 1e-2)
    assert np.all(prof["velocity"][-1][rho < edge] > prof["velocity"][-1][plug].max())


def test_couette_plug_at_the_yield_stress():
    model, gap, res = _couette_plug(cells=8, duration=1000.0, rtol=1e-3)
    _check_couette_plug(model, gap, res, flowing_above=1.3)


@pytest.mark.slow
def test_couette_plug_at_the_yield_stress_fine():
    model, gap, res = _couette_plug(cells=24, duration=4000.0, rtol=1e-5)
    _check_couette_plug(model, gap, res, flowing_above=1.15)


# ---------------------------------------------------------------- cooperativity
def test_cooperativity_decay_length(foam):
    """Steady planar flow beside a wall that fluidises (m = 3): the fluidity
    gdot/sigma departs from the bulk's near it and the departure decays over the
    cooperativity length, as the Bocquet-Colin-Ajdari equation xi^2 f'' = f - f_b
    (the steady limit of the form, gap/cooperativity.py) says: to 2 % of xi, and
    to 0.3 % of the discrete equation's length on the layers."""
    from epply_pde.gap.cooperativity import decay_length, measured_decay_length

    xi, cells = 0.1, 24
    gap = ep.Gap(cells=cells, cooperativity=xi, walls=(3.0, "no-flux"))
    res = Protocol([Shear(0.1, until_steady=True)]).run(foam, accuracy=FAST, gap=gap)
    fluidity = res.profiles["shear_rate"][-1] / res.profiles["stress"][-1]
    assert fluidity[0] > 2 * fluidity[-1]  # the wall fluidises its neighbours
    ell = measured_decay_length(fluidity, 1.0 / cells)[:8]  # where it departs
    assert np.all(np.abs(ell / xi - 1) < 0.02)
    np.testing.assert_allclose(ell, decay_length(xi, cells), rtol=3e-3)
    # "until steady" is the whole profile's: ten more strain units move no layer
    more = Protocol([Shear(0.1, 100.0)]).run(foam, initial=res, accuracy=FAST, gap=gap)
    rates = res.profiles["shear_rate"][-1]
    drift = np.abs(more.profiles["shear_rate"][-1] - rates).max()
    assert drift < 1e-3 * rates.max()
    # no flux at both walls: the cooperative gap stays homogeneous
    plain = ep.Gap(cells=4, cooperativity=xi)
    res = Protocol([Shear(0.1, 20.0)]).run(foam, accuracy=FAST, gap=plain)
    rates = res.profiles["shear_rate"]
    assert np.ptp(rates, axis=1).max() <= 1e-12 * np.abs(rates).max()


# ------------------------------------------------------------ transient banding
BRITTLE = {"nu": 2, "eps": 0.0, "l0": 0.3}  # a narrow P0 and eps = 0: an overshoot


@pytest.mark.parametrize(("xi", "mode"), [(0.0, 1), (0.15, 2)])
def test_banding_grows_at_the_tangent_linear_rate(xi, mode):
    """A seeded start-up: the perturbation of the local rates in mode m grows at
    the rate of the tangent-linear start-up (gap/stability.py: an independent
    integration of dP/dt and its linearisation with delta sigma = 0 and the
    cooperativity's damping 1/(1 + xi^2 k^2)) while it is small, to 10 %."""
    from epply_pde.gap.geometry import dct_amplitudes, perturbation_factors
    from epply_pde.gap.stability import mode_wavenumber, tangent_linear

    model = ep.EPPLY.from_params("power_law", **BRITTLE)
    rate, cells = 0.05, 8
    gap = ep.Gap(cells=cells, perturbation=1e-5, seed=1, cooperativity=xi)
    res = StartUp(rate, 2.0, initial="post_hop", points=40).run(model, gap=gap)
    t, first = np.unique(res["time"], return_index=True)
    amp = dct_amplitudes(res.profiles["shear_rate"][first])[:, mode]
    assert np.abs(amp).max() < 1e-4 * rate  # small: linear
    amp /= dct_amplitudes(perturbation_factors(gap) - 1.0)[mode]
    k = mode_wavenumber(mode, cells)
    tl = tangent_linear(model, rate, t, wavenumber=k, cooperativity=xi)
    grows = np.gradient(np.log(np.abs(amp)), t)
    window = (tl["strain"] > 0.2) & (tl["strain"] < 1.5)  # to past the overshoot
    assert tl["growth_rate"][window].min() > 0.05
    np.testing.assert_allclose(grows[window], tl["growth_rate"][window], rtol=0.1)


def test_banding_after_the_overshoot_then_healing():
    """The heterogeneity of the local rates, relative to the mean plastic rate
    (the wall rate less the elastic one), falls while the stress rises to its
    overshoot, grows where the stress then falls with strain (Moorcroft &
    Fielding's criterion) and heals in steady flow."""
    model = ep.EPPLY.from_params("power_law", **BRITTLE)
    rate = 0.05
    gap = ep.Gap(cells=8, perturbation=1e-5, seed=1)
    res = StartUp(rate, 30.0, initial="post_hop", points=600).run(
        model, accuracy=FAST, gap=gap
    )
    t, first = np.unique(res["time"], return_index=True)
    stress = res["stress"][first]
    plastic = rate - np.gradient(stress, t) / model.modulus
    spread = res.profiles["shear_rate"][first].std(axis=1) / np.abs(plastic)
    top = int(np.argmax(stress))
    low = top + int(np.argmin(stress[top : top + 40]))  # the end of the first fall
    start = int(np.searchsorted(t * rate, 0.3))
    assert spread[top] < 0.5 * spread[start]  # damped while the stress rises
    assert spread[low] > 2.0 * spread[top]  # grown while it falls with strain
    assert np.all(np.diff(stress[top:low]) < 0)
    assert spread[-1] < 1e-2 * spread[top:].max()  # healed


# ---------------------------------------------------------- scenes and py-pde
GAP_SCENE = """
[material]
well = "power_law"
nu = 2
eps = 0.007
l0 = 0.8
tau0 = "0.5 s"
sigma_y = "12 Pa"

[protocol]
steps = ["shear at 0.2 1/s for 10 s", "relax for 10 s"]

[geometry]
cells = 4
geometry = "couette"
radius_ratio = 1.5
{extra}

[run]
accuracy = "fast"

[output]
kymograph = true
"""


def test_gap_scene_writes_profiles(tmp_path):
    """A scene with a [geometry] table runs across the gap: profiles.csv holds
    (time, y, rate, stress, velocity) for every recorded time and layer, in
    physical units, beside the velocity kymograph and the profiles at times; the
    kymograph files hold P(y, l)."""
    import h5py

    from epply_pde.scenes import load_scene, run_scene

    scene = load_scene(GAP_SCENE.format(extra="perturbation = 0.01"))
    assert scene.gap == ep.Gap(cells=4, geometry="couette", radius_ratio=1.5,
                               perturbation=0.01)  # fmt: skip
    out = run_scene(scene, tmp_path / "out")
    folder = tmp_path / "out"
    for name in ("profiles.csv", "velocity_kymograph.png", "profiles.png"):
        assert (folder / name).stat().st_size > 0
    tab = np.genfromtxt(folder / "profiles.csv", delimiter=",", names=True)
    res = out.result
    assert len(tab) == 4 * len(res)
    sc = scene.scaling
    np.testing.assert_allclose(tab["time_s"], np.repeat(sc.time_s(res["time"]), 4))
    stress = res.profiles["stress"].ravel()
    np.testing.assert_allclose(tab["stress_Pa"], sc.stress_pa(stress), rtol=1e-10)
    np.testing.assert_allclose(tab["y"][:4], res.positions)
    with h5py.File(folder / "kymograph_step0.h5") as f:
        assert f["data"].shape[1:] == (4, res.final.P.shape[1])


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        ("radius_ratio = 1.0", "radius_ratio=1 must be > 1"),
        ("cells = 1", "at least 2 layers"),
        ("cooperativity = -0.5", "cooperativity=-0.5 is out of range"),
        ("walls = ['no-flux']", "give two conditions"),
        ("width = 2", "unknown key 'width'"),
    ],
)
def test_gap_scene_refusals(extra, match):
    """Bad [geometry] values get a one-line refusal naming the table."""
    from epply_pde.scenes import SceneError, load_scene

    text = GAP_SCENE.format(extra=extra)
    for line in ("cells = 4\n", "radius_ratio = 1.5\n"):
        if extra.startswith(line.split()[0]):  # the extra line replaces it
            text = text.replace(line, "")
    with pytest.raises(SceneError, match=match) as err:
        load_scene(text)
    assert "[geometry]" in str(err.value) and "\n" not in str(err.value)


def test_gap_pde_rows_are_the_0d_pde(foam):
    """GapPDE: each row of a homogeneous planar state evolves as EPPLYPDE at the
    wall rate (the same right-hand side, to round-off); the compiled and the
    interpreted paths agree; a Couette cell's rows feel their local rates."""
    from pde import CartesianGrid, ScalarField

    from epply_pde.gap.equation import GapPDE

    line = ep.make_grid((-3.0, 3.0), 96)
    x = line.cell_coords[:, 0]
    p = foam.rest_density(x)
    p /= p.sum() * line.discretization[0]
    grid2 = CartesianGrid([[0, 1], list(line.axes_bounds[0])], [3, 96])
    state = ScalarField(grid2, np.array([p, p, p]))
    pde = GapPDE(foam, ep.Gap(cells=3), 0.3)
    one = ep.EPPLYPDE(foam, 0.3).evolution_rate(ScalarField(line, p)).data
    rate = pde.evolution_rate(state).data
    np.testing.assert_allclose(rate, np.array([one] * 3), rtol=0, atol=1e-12)
    compiled = pde.make_evolution_rate(state, "numba")(state.data, 0.0)
    np.testing.assert_allclose(compiled, rate, rtol=0, atol=1e-12)
    couette = GapPDE(foam, ep.Gap(cells=3, geometry="couette", radius_ratio=2.0), 0.3)
    g = couette.local_rates(state)
    gap = couette.gap
    assert (gap.rate_weights * g).sum() == pytest.approx(0.3, rel=1e-12)
    assert g[0] > g[1] > g[2]  # the stress, and so the rate, falls outwards


def test_gap_pde_with_a_py_pde_solver_and_trackers(foam, tmp_path):
    """A py-pde solver integrates GapPDE to the exact gap run's wall stress (to
    its discretisation error), and py-pde trackers and storage work on gap runs:
    they are handed P(y, l) on the (y, l) grid."""
    from pde import CartesianGrid, MemoryStorage, ScalarField
    from pde.trackers import DataTracker

    from epply_pde.gap.equation import GapPDE
    from epply_pde.trackers import LivePlotTracker, StressTracker

    gap = ep.Gap(cells=3, geometry="couette", radius_ratio=1.5)
    storage = MemoryStorage()
    stress = StressTracker(interrupts=0.5)
    masses = DataTracker(lambda f, t: f.data.sum(axis=1) * f.grid.discretization[1],
                         interrupts=0.5)  # fmt: skip
    proto = Protocol([Shear(0.5, 2.0, record=Record(spacing="linear", points=4))])
    live = LivePlotTracker(tmp_path / "live.png", interrupts=1.0)
    res = proto.run(foam, accuracy=FAST, gap=gap,
                    tracker=[stress, storage.tracker(0.5), masses, live])  # fmt: skip
    assert live.frames_written >= 2 and (tmp_path / "live.png").exists()
    assert np.asarray(storage.data).shape[1:] == (3, res.final.P.shape[1])
    np.testing.assert_allclose(masses.data, 1.0, atol=1e-12)
    np.testing.assert_allclose(stress.table()["stress"], res["stress"][1::1], 1e-12)
    grid = CartesianGrid([[0, 1], list(res.grid.axes_bounds[0])],
                         [3, res.grid.shape[0]])  # fmt: skip
    start = storage[0]
    state = ScalarField(grid, start.data)
    end = GapPDE(foam, gap, 0.5).solve(state, t_range=2.0, dt=2e-3, tracker=None,
                                       solver="euler", backend="numpy")  # fmt: skip
    l = grid.axes_coords[1]
    dl = grid.discretization[1]
    inner = float((l * end.data[0]).sum() * dl) / gap.stress_weights[0]
    assert inner == pytest.approx(res["stress"][-1], rel=2e-2)


def test_gap_figures_import_without_side_effects(tmp_path):
    """examples/gap_figures.py (the figures of docs/gap.md) imports quietly."""
    import subprocess
    import sys
    from pathlib import Path

    examples = Path(__file__).resolve().parent.parent / "examples"
    code = f"import sys; sys.path.insert(0, {str(examples)!r}); import gap_figures"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path,
                         capture_output=True, text=True, check=True)  # fmt: skip
    assert out.stdout == "" and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_gap_figures_fast_run(tmp_path):
    """A fast run of examples/gap_figures.py writes its three PNGs."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
    import gap_figures

    gap_figures.main(tmp_path, fast=True)
    for name in ("couette_plug", "transient_band", "cooperativity"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


def test_gap_creep_continues_steady_flow_exactly(foam):
    """A creep far above the yield stress: once the whole profile flows steadily
    the hold is continued exactly, as for one material point (a homogeneous gap
    stops where one point does, with the same rows to 1e-8), and a Couette cell's
    continued strains agree with time-stepping throughout to 1e-5."""
    hold = Protocol([Hold(1.2, 2000.0, record=Record(points=5))])
    full = Protocol([Hold(1.2, 2000.0, record=Record(points=5), steady_tol=None)])
    one = hold.run(foam, accuracy=FAST)
    gap = hold.run(foam, accuracy=FAST, gap=ep.Gap(cells=3))
    assert one.steps[0].steady_from is not None
    assert gap.steps[0].steady_from == pytest.approx(one.steps[0].steady_from, 1e-12)
    np.testing.assert_allclose(gap["strain"], one["strain"], rtol=1e-8, atol=1e-12)
    couette = ep.Gap(cells=4, geometry="couette", radius_ratio=1.3)
    cont, stepped = (p.run(foam, accuracy=FAST, gap=couette) for p in (hold, full))
    assert cont.steps[0].steady_from is not None
    np.testing.assert_allclose(
        cont.profiles["strain"][-1], stepped.profiles["strain"][-1], rtol=1e-5
    )

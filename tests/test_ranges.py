"""The range where each quantity is computed correctly (issue 13, class 2): inside
it the answers hold against independent references; outside it the package
refuses, in the API, the CLI and scene files, with the value and the fix, before it
allocates or spends time (ν = 300 once asked for a 70 TiB array, l0 = 1e6 hung)."""

import math
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.cli import main
from epply_pde.model import ALPHA_MAX, L0_MAX, SCALE
from epply_pde.wells.builtin import EPS_MAX, NU_MAX, RATE_SCALE, WIDTH_RANGE

sys.path.insert(0, str(Path(__file__).parent))
import reference as ref


@pytest.mark.parametrize("nu", [20.0, NU_MAX])
@pytest.mark.parametrize("l0", [0.05, 5.0])
def test_steep_wells_at_the_end_of_the_range(nu, l0):
    """Up to nu = NU_MAX the steady state matches the independent path quadrature
    (the reference's own error grows with nu: ~1e-10 at 30)."""
    m = ep.EPPLY.from_params("power_law", nu=nu, l0=l0)
    for g in (1e-4, 1e3):
        want, _ = ref.power_law_stress(nu, l0, g)
        assert ep.steady_state(m, g).stress == pytest.approx(want, rel=1e-8), g


@pytest.mark.parametrize("l0", [20.0, L0_MAX])
def test_wide_rebirth_at_the_end_of_the_range(l0):
    """Up to l0 = L0_MAX l_y: the top hat against its closed form, fast."""
    m = ep.EPPLY.from_params("top_hat", l0=l0)
    for g in (1e-3, 1.0, 100.0):
        want, _ = ref.top_hat_stress(l0, g)
        t = time.perf_counter()
        assert ep.steady_state(m, g).stress == pytest.approx(want, rel=1e-10)
        assert time.perf_counter() - t < 30  # not a hang (l0 = 1e6 once was)


def test_time_stepping_at_the_corners():
    """The steepest well, a steep well with a wide P0 (it once lost 1e-3 of the
    mass: a step too long for the collocation weights was accepted with its
    reborn part dropped) and the widest rebirth run a probe: finite, mass kept."""
    for m in (
        ep.EPPLY.from_params("power_law", nu=NU_MAX, eps=0.01, l0=0.3),
        ep.EPPLY.from_params("power_law", nu=10, eps=0.01, l0=2.0),
        ep.EPPLY.from_params("top_hat", eps=0.01, l0=20.0),
    ):
        probe = ep.protocols.ResidualStressProbe(0.01, 1.0, 0.01, 100.0)
        res = probe.run(m, accuracy="fast")
        assert np.all(np.isfinite(res["stress"]))
        assert np.max(np.abs(res["mass"] - 1.0)) < 1e-10, m.describe()


def test_too_stiff_to_time_step_is_refused_before_it_runs():
    """nu = 14 with l0 = 2 puts reborn elements where r ~ 1e17: time stepping would
    take ~1e5 steps per time unit; it is refused at once, naming the rate and the
    fix, while the exact steady state still serves."""
    m = ep.EPPLY.from_params("power_law", nu=14, eps=0.01, l0=2.0)
    t = time.perf_counter()
    with pytest.raises(ValueError, match=r"too stiff to time-step.*lower nu or l0"):
        ep.protocols.ResidualStressProbe(0.01, 1.0, 0.01, 10.0).run(m)
    with pytest.raises(ValueError, match="too stiff"):
        ep.protocols.Protocol(["relax for 1"]).run(m, grid=ep.make_grid((-20, 20), 80))
    assert time.perf_counter() - t < 5.0
    assert 0 < ep.flow_curve(m, [0.01])[0] < 1


OUTSIDE = [
    ("power_law", {"nu": NU_MAX * 6}, "nu=300 is out of range; it must be <= 50"),
    ("power_law", {"nu": 1000.0}, "nu=1000 is out of range"),
    ("power_law", {"eps": EPS_MAX * 10}, "eps=1e+07 is out of range"),
    ("top_hat", {"tau": RATE_SCALE[0] / 10}, "tau=1e-07 is out of range"),
    ("top_hat", {"tau": RATE_SCALE[1] * 10}, "tau=1e+07 is out of range"),
    ("smoothed", {"width": WIDTH_RANGE[0] / 10}, "use well 'top_hat'"),
    ("power_law", {"l0": L0_MAX * 1e4}, "l0=1e+06 is out of range"),
    ("power_law", {"l_y": SCALE[0] * 1e-3}, "l_y=1e-09 is out of range"),
    ("power_law", {"modulus": SCALE[1] * 10}, "modulus=1e+07 is out of range"),
    ("top_hat", {"alpha": ALPHA_MAX * 5}, "alpha=10 is out of range; it must be <= 2"),
]


@pytest.mark.parametrize("well, params, words", OUTSIDE)
def test_outside_the_range_is_refused_at_once(well, params, words, tmp_path, capsys):
    """The API, the CLI and a scene file refuse in one line, before any work."""
    kw = {"l0": 0.5, **params}
    t = time.perf_counter()
    with pytest.raises(ValueError, match="out of range") as err:
        ep.EPPLY.from_params(well, **kw)
    assert time.perf_counter() - t < 1.0 and words in str(err.value)
    flags = []
    for k, v in kw.items():
        flags += [f"--{k.replace('_', '-')}", repr(float(v))]
    code = main(["flow-curve", "--well", well, *flags, "--rates", "1", "--csv",
                 str(tmp_path / "o.csv")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and words in err
    scene = tmp_path / "s.toml"
    material = "\n".join(f"{k} = {float(v)!r}" for k, v in kw.items())
    scene.write_text(
        f'[material]\nwell = "{well}"\n{material}\ntau0 = "1 s"\n'
        'stress_scale = "1 Pa"\n[protocol]\nsteps = ["relax for 1 s"]\n'
    )
    code = main(["run", str(scene), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and words in err
    assert not (tmp_path / "out").exists() and not (tmp_path / "o.csv").exists()


def test_the_range_ends_are_accepted():
    """The limits themselves are inside: nothing is refused that is tested."""
    for well, params in [
        ("power_law", {"nu": NU_MAX, "eps": EPS_MAX}),
        ("top_hat", {"tau": RATE_SCALE[0]}),
        ("top_hat", {"tau": RATE_SCALE[1], "alpha": ALPHA_MAX}),
        ("smoothed", {"width": WIDTH_RANGE[0]}),
        ("smoothed", {"width": WIDTH_RANGE[1]}),
    ]:
        ep.EPPLY.from_params(well, l0=0.5, **params)
    ep.EPPLY.from_params("power_law", l0=L0_MAX, l_y=1.0, modulus=SCALE[1])
    ep.EPPLY.from_params("power_law", l0=L0_MAX * SCALE[0], l_y=SCALE[0])
    fluid = ep.EPPLY.from_params("power_law", l0=0.5, eps=EPS_MAX)
    assert math.isfinite(ep.flow_curve(fluid, [1.0])[0])


def _rest_moduli_by_quadrature(model, w):
    """G*(omega) of the rest state by adaptive quadrature, independent of the
    package's node sets: G* = G int p [iw/(r + iw) - x r' iw/(r + iw)^2] dl with p
    the normalised rest density, for a continuous well (no jump term)."""
    from scipy.integrate import quad

    def density(x):
        return float(model.rest_density(np.array([x]))[0])

    def part(x, k):
        r = float(model.rate(np.array([x]))[0])
        dr = float(model.rate_derivative(np.array([x]))[0])
        iw = 1j * w
        v = density(x) * (iw / (r + iw) - x * dr * iw / (r + iw) ** 2)
        return (v.real, v.imag)[k]

    # symmetric well and density: twice the half line, split towards the edge
    pts = [0.0, 0.5, 1.0, *(1.0 + 10.0**k for k in range(-12, 2)), 30.0]
    pieces = list(zip(pts[:-1], pts[1:]))
    mass = 2 * sum(quad(density, a, b, epsabs=0, epsrel=1e-12)[0] for a, b in pieces)
    out = [
        2
        * sum(
            quad(part, a, b, args=(k,), epsabs=0, epsrel=1e-12, limit=200)[0]
            for a, b in pieces
        )
        for k in (0, 1)
    ]
    return model.modulus * out[0] / mass, model.modulus * out[1] / mass


@pytest.mark.parametrize("eps", [0.0, 0.007])
def test_rest_moduli_over_the_whole_frequency_range(eps):
    """SAOS of the rest state from omega = 1e-30 to 1e30 against quadrature. With
    eps = 0 nothing inside the well relaxes, so G' = G and G'' = 0 exactly at every
    frequency; a spurious jump term at the continuous power-law edge used to take
    11 % off G' at omega = 1e-30 and give G'' = 1.1e-25/omega."""
    model = ep.EPPLY.from_params("power_law", nu=2, eps=eps, l0=0.5)
    omegas = np.array([1e-30, 1e-6, 1e-2, 1.0, 1e6, 1e30])
    m = ep.protocols.saos(model, omegas)
    if eps == 0:
        assert np.all(m.loss == 0.0)
        np.testing.assert_allclose(m.storage, 1.0, rtol=1e-13)
    for w, gp, gpp in zip(omegas, m.storage, m.loss):
        rp, rpp = _rest_moduli_by_quadrature(model, w)
        assert gp == pytest.approx(rp, rel=1e-7, abs=1e-300)
        assert gpp == pytest.approx(rpp, rel=1e-7, abs=1e-300)


# ---------------------------------------------------------------- rates (class 2)
from epply_pde.characteristics import RATE_RANGE, REL_MIN  # noqa: E402


@pytest.mark.parametrize("method", ["march", "panels"])
def test_low_rate_end_tends_to_the_yield_stress(method):
    """eps = 0: at the lowest rates the stress tends to sigma_y from above."""
    from epply_pde.analytic import yield_stress

    m = ep.EPPLY.from_params("power_law", nu=2.0, l0=0.65)
    lo = RATE_RANGE[0]
    s = ep.flow_curve(m, [lo, 1e3 * lo, -lo], rtol=1e-6, method=method)
    sy = yield_stress(0.65)
    assert sy < s[0] < s[1]
    assert s[0] == pytest.approx(sy, rel=1e-4)
    assert s[2] == -s[0]


@pytest.mark.parametrize(
    "params",
    [
        {"well": "power_law", "nu": 2.0, "eps": 0.01},
        {"well": "top_hat", "tau": 1e-6, "eps": 1e6},
        {"well": "smoothed", "width": 0.05, "eps": 1e-6},
    ],
)
def test_low_rate_end_with_eps_is_the_zero_shear_viscosity(params):
    """eps > 0: at REL_MIN r(0) the stress is eta0 gdot (eta0 by linear response,
    independent of the steady state), positive, to 1e-6."""
    from epply_pde.rheology import zero_shear_viscosity

    m = ep.EPPLY.from_params(l0=0.65, **params)
    g = max(RATE_RANGE[0], REL_MIN * float(m.rate(np.zeros(1))[0]))
    eta = zero_shear_viscosity(m)
    s = ep.flow_curve(m, [g, -g], rtol=1e-8)
    assert s[0] > 0 > s[1]
    assert s[0] / g == pytest.approx(eta, rel=1e-6)


def test_high_rate_end_is_on_the_high_rate_law():
    """Power law: sigma -> L Gamma(2/m)/Gamma(1/m), L = (m gdot)^(1/m), m = nu + 1,
    with a correction ~l_y/L (so it falls tenfold per 1e3 in rate at nu = 2); the
    top hat against its closed form at the top of the range."""
    nu, mm = 2.0, 3.0
    m = ep.EPPLY.from_params("power_law", nu=nu, l0=0.65)
    g = np.array([1e9, RATE_RANGE[1]])
    L = (mm * g) ** (1 / mm)
    law = L * math.gamma(2 / mm) / math.gamma(1 / mm)
    for method in ("march", "panels"):
        dev = ep.flow_curve(m, g, rtol=1e-8, method=method) / law - 1
        assert 0 < dev[1] < 1e-4
        assert dev[0] / dev[1] == pytest.approx(10.0, rel=1e-3)
    th = ep.EPPLY.from_params("top_hat", l0=0.5)
    want, _ = ref.top_hat_stress(0.5, RATE_RANGE[1])
    got = ep.flow_curve(th, [RATE_RANGE[1]], rtol=1e-8, method="march")[0]
    assert got == pytest.approx(want, rel=1e-8)


@pytest.mark.parametrize("g", [1e-16, -1e-16, 1e13, 1e100, -1e300])
def test_rates_outside_the_range_are_refused(g):
    m = ep.EPPLY.from_params("power_law", nu=2.0, l0=0.65)
    for call in (
        lambda: ep.flow_curve(m, [1.0, g]),
        lambda: ep.steady_state(m, g),
        lambda: ep.steady_state(m.replace(alpha=0.1), g),
    ):
        with pytest.raises(ValueError, match=r"out of range.*must be in.*rest_state"):
            call()


def test_tiny_rates_with_eps_are_refused_not_negative():
    """eps > 0 below REL_MIN r(0): refused, naming r(0) (it once gave a negative
    stress below ~1e-12)."""
    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.01, l0=0.65)
    with pytest.raises(ValueError, match=r"shear_rate=1e-12 .*r\(0\) = 0.01"):
        ep.flow_curve(m, [1e-12])
    assert ep.flow_curve(m, [1e-10])[0] > 0


def test_zero_rate_still_refused_towards_the_rest_state():
    m = ep.EPPLY.from_params("power_law", nu=2.0, l0=0.65)
    with pytest.raises(ValueError, match="rest_state"):
        ep.steady_state(m, 0.0)


def test_a_wrong_signed_stress_is_refused_not_returned(monkeypatch):
    """The last guard: a stress not of the rate's sign (or nan) raises. (A march
    that returns one leaves the rate to the panels: tests/test_steady_box.py.)"""
    import epply_pde.steady as st
    from epply_pde.characteristics import SteadyState

    def broken(model, g, grid=None, *, rtol=1e-14):
        return SteadyState(g, -1.0, 1.0)

    monkeypatch.setattr(st, "panel_steady_state", broken)
    m = ep.EPPLY.from_params("power_law", nu=2.0, l0=0.65)
    with pytest.raises(RuntimeError, match=r"shear_rate=2 came out -1.0, not finite"):
        ep.flow_curve(m, [2.0], rtol=1e-6, method="panels")


@pytest.mark.parametrize("rtol", [0.5, 2.0, 1e-16])
def test_step_tolerance_outside_its_range_is_refused(rtol, tmp_path, capsys):
    """A step tolerance above 0.1 resolves nothing (rtol = 2 used to run and print a
    reading); below 1e-14 round-off sets the error and only the cost grows."""
    with pytest.raises(ValueError, match=r"rtol=.* is out of range; it must be in"):
        ep.Accuracy(rtol=rtol)
    with pytest.raises(ValueError, match="out of range"):
        ep.protocols.StartUp(1.0, 1.0).run(
            ep.EPPLY.from_params("power_law", l0=0.5),
            accuracy=ep.LEVELS["fast"].replace(rtol=rtol),
        )
    args = ["rsp", "--l0", "0.5", "--rate", "1", "--t-train", "1", "--step", "0.1"]
    args += ["--t-read", "1", "--rtol", str(rtol), "--csv", str(tmp_path / "a.csv")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert (
        "--rtol" in err and "out of range" in err and len(err.strip().splitlines()) == 1
    )
    assert not (tmp_path / "a.csv").exists()


def test_step_tolerance_range_ends_run():
    model = ep.EPPLY.from_params("power_law", l0=0.5)
    for rtol in (0.1, 1e-14):
        acc = ep.Accuracy(rtol=rtol, cells_per_l0=6, cells_per_ly=30)
        res = ep.protocols.StartUp(1.0, 0.2, points=3).run(model, accuracy=acc)
        # elastic at small strain: sigma = G gamma (minus what has yielded, tiny)
        assert 0.15 < res["stress"][-1] <= 0.2

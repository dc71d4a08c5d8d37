"""The wells: formulas, exact integrals, compiled kernels, and the registry."""

import dataclasses
import sys
import textwrap

import numpy as np
import pytest
from scipy.integrate import quad

import epply_pde as ep
from epply_pde import wells
from epply_pde.wells import registry

WELLS = [
    wells.PowerLaw(nu=2.0, eps=0.01),
    wells.PowerLaw(nu=0.5, eps=0.0),
    wells.PowerLaw(nu=0.0, eps=0.1),
    wells.TopHat(tau=0.5, eps=0.02),
    wells.Smoothed(width=0.05, tau=2.0, eps=0.001),
]


def test_power_law_is_eq2():
    w = wells.PowerLaw(nu=2.0, eps=0.1)
    x = np.array([-3.0, -1.5, -1.0, 0.0, 0.7, 1.0, 1.2, 4.0])
    expected = 0.1 + np.where(np.abs(x) > 1, (np.abs(x) - 1) ** 2, 0.0)
    assert np.allclose(w.rate(x), expected, rtol=0, atol=1e-15)


def test_power_law_nu0_is_top_hat():
    x = np.linspace(-3, 3, 61)
    assert np.array_equal(wells.PowerLaw(nu=0.0).rate(x), wells.TopHat().rate(x))


def test_smoothed_definition_and_limit():
    w = wells.Smoothed(width=0.01, tau=1.0)
    assert w.rate(1.0) == pytest.approx(0.5)
    x = np.array([-2.0, -1.1, 0.0, 0.9, 1.1, 3.0])
    assert np.allclose(w.rate(x), wells.TopHat().rate(x), atol=1e-8)


@pytest.mark.parametrize("well", WELLS, ids=lambda w: w.describe())
def test_integral_matches_quadrature(well):
    rng = np.random.default_rng(1)
    a = rng.uniform(-4, 4, 40)
    b = a + rng.normal(0, 1.5, 40)
    got = well.integral(a, b)
    for ai, bi, gi in zip(a, b, got):
        ref = quad(lambda x: well.rate(x), ai, bi, points=[-1, 1], limit=200)[0]
        assert gi == pytest.approx(ref, rel=1e-10, abs=1e-13)


@pytest.mark.parametrize("well", WELLS[:2] + WELLS[4:], ids=lambda w: w.describe())
def test_integral_without_cancellation(well):
    """Tiny intervals far out: the integral equals rate * width to high accuracy."""
    x = np.array([1.7, 3.3, -2.4])
    y = x + 1e-9
    width = y - x  # the representable width, not 1e-9
    mid = well.rate(0.5 * (x + y))
    assert np.allclose(well.integral(x, y) / width, mid, rtol=1e-9)


@pytest.mark.parametrize("well", WELLS, ids=lambda w: w.describe())
def test_integral_is_odd_and_additive(well):
    a, b, c = -2.3, 0.4, 3.1
    assert well.integral(a, b) == pytest.approx(-well.integral(b, a), rel=1e-14)
    total = well.integral(a, b) + well.integral(b, c)
    assert well.integral(a, c) == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("well", WELLS, ids=lambda w: w.describe())
def test_derivative(well):
    x = np.array([-2.5, -1.4, 0.3, 1.3, 2.2])
    h = 1e-6
    fd = (well.rate(x + h) - well.rate(x - h)) / (2 * h)
    assert np.allclose(well.derivative(x), fd, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("well", WELLS, ids=lambda w: w.describe())
def test_jit_kernel_matches_numpy(well):
    from epply_pde.wells.builtin import kernel_rate

    x = np.linspace(-4, 4, 801)
    compiled = np.array([kernel_rate(well.kernel_id, well.params, 1.0, v) for v in x])
    assert np.allclose(compiled, well.rate(x), rtol=1e-14, atol=4e-16)  # round-off


def test_mean_rate_limit():
    w = wells.PowerLaw(nu=2.0)
    assert w.mean_rate(2.0, 2.0) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"nu": -1}, "nu=-1"),
        ({"nu": float("nan")}, "not finite"),
        ({"eps": -0.1}, "eps=-0.1"),
        ({"nu": "two"}, "not a number"),
    ],
)
def test_power_law_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        wells.PowerLaw(**kwargs)


def test_lookup_by_name_and_errors():
    assert isinstance(wells.get_well("power_law", nu=3), wells.PowerLaw)
    assert {"power_law", "top_hat", "smoothed"} <= set(wells.available_wells())
    with pytest.raises(ValueError, match=r"known wells are: .*power_law"):
        wells.get_well("no_such_well")
    with pytest.raises(ValueError, match="does not take nu"):
        wells.get_well("top_hat", nu=2)
    w = wells.PowerLaw()
    assert wells.get_well(w) is w
    with pytest.raises(ValueError, match="replace"):
        wells.get_well(w, nu=3)


def test_register_and_refuse_duplicates(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))

    @wells.register_well("linear_test")
    @dataclasses.dataclass(frozen=True)
    class Linear(wells.Well):
        slope: float = 1.0

        def rate(self, x):
            return self.slope * np.maximum(np.abs(x) - 1, 0)

    assert wells.get_well("linear_test", slope=2).rate(2.0) == 2.0
    # the quadrature fall-back of the base class is exact for this linear rate
    assert wells.get_well("linear_test").integral(0.0, 3.0) == pytest.approx(2.0)
    with pytest.raises(ValueError, match="already registered"):
        wells.register_well("linear_test")(Linear)
    with pytest.raises(ValueError, match="already registered"):
        wells.register_well("power_law")(Linear)
    with pytest.raises(TypeError, match="subclass"):
        wells.register_well("not_a_well")(object)


def test_entry_point_plugin(tmp_path, monkeypatch):
    """A third-party package advertises a well through the entry-point group."""
    pkg = tmp_path / "cubic_well.py"
    pkg.write_text(
        textwrap.dedent(
            """
            import dataclasses
            import numpy as np
            from epply_pde.wells import Well

            @dataclasses.dataclass(frozen=True)
            class Cubic(Well):
                scale: float = 1.0
                def rate(self, x):
                    return self.scale * np.maximum(np.abs(x) - 1, 0) ** 3
            """
        )
    )
    dist = tmp_path / "cubic_well-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: cubic-well\nVersion: 1.0\n"
    )
    (dist / "entry_points.txt").write_text(
        f"[{wells.ENTRY_POINT_GROUP}]\ncubic = cubic_well:Cubic\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    monkeypatch.setattr(registry, "_entry_points_loaded", False)
    assert "cubic" in wells.available_wells()
    w = wells.get_well("cubic", scale=2.0)
    assert w.rate(3.0) == pytest.approx(16.0)
    assert w.name == "cubic"
    sys.modules.pop("cubic_well", None)


# ------------------------------------------------ plugin wells that misbehave


def _plugin(name, rate):
    """A registered plugin well with the given rate(x) (reduced strain)."""
    import dataclasses

    @wells.register_well(name)
    @dataclasses.dataclass(frozen=True)
    class Bad(wells.Well):
        eps: float = 0.0

        def rate(self, x):
            return rate(np.asarray(x, float))

    return Bad


@pytest.mark.parametrize(
    "name, rate, words",
    [
        ("bad_nan", lambda x: np.where(np.abs(x) > 3, np.nan, np.abs(x)), "not finite"),
        ("bad_inf", lambda x: np.where(np.abs(x) > 2, np.inf, 0.0), "not finite"),
        ("bad_neg", lambda x: np.where(np.abs(x) > 1, 1 - np.abs(x), 0.0), "negative"),
        ("bad_zero", lambda x: np.where(np.abs(x) < 4, 0.0, 1.0), "zero beyond"),
        ("bad_none", lambda x: np.zeros_like(x), "zero beyond"),
    ],
)
def test_a_misbehaving_plugin_well_is_named_at_first_use(name, rate, words):
    """nan, infinite, negative, or zero beyond the yield strain: the first use
    (a grid, a steady state, the py-pde PDE, a run) refuses it in one line naming
    the well, the strain and the value, instead of nan results, a grid sized for
    an endless tail, or a run that does not end."""
    _plugin(name, rate)
    m = ep.EPPLY.from_params(name, l0=0.5)
    for use in (
        lambda: ep.scene_grid(m, rates=[0.1]),
        lambda: ep.steady_state(m, 0.1),
        lambda: ep.protocols.ResidualStressProbe(0.01, 1, 0.01, 10).run(m),
        lambda: ep.protocols.Protocol(["relax for 1"]).run(
            m, grid=ep.make_grid((-6, 6), 120)
        ),
        lambda: ep.EPPLYPDE(m, 0.1).evolution_rate(
            ep.rest_state(
                ep.EPPLY.from_params("power_law", l0=0.5), ep.make_grid((-6, 6), 120)
            )
        ),
    ):
        with pytest.raises(ValueError, match=f"well '{name}': r\\(l=") as err:
            use()
        assert words in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("well", WELLS, ids=lambda w: w.describe())
def test_per_well_array_kernels_match_numpy(well):
    """The compiled array kernels of each well (one per kernel_id, so a cold
    start compiles only its own) agree with the numpy methods, rate and exact
    integral, with l_y folded in; model.rate uses them from 64 points on."""
    from epply_pde.wells.builtin import kernel_integral_array, kernel_rate_array

    ly = 0.7
    x = np.linspace(-4, 4, 801) * ly
    out = np.empty(x.size)
    kernel_rate_array[well.kernel_id](well.params, ly, x, out)
    assert np.allclose(out, well.rate(x / ly), rtol=1e-14, atol=4e-16)
    a, b = x[:-1], x[1:] + 0.3 * ly
    kernel_integral_array[well.kernel_id](well.params, ly, a, b, out[:-1])
    exact = ly * well.integral(a / ly, b / ly)
    assert np.allclose(out[:-1], exact, rtol=1e-12, atol=1e-15)

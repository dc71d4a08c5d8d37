"""Plugin wells at built-in speed: a well given only as a plain numpy ``rate(x)``
is tabulated once per grid (epply_pde.wells.table) and runs the compiled loops.

Two plugin wells of our own, one smooth (the smoothed top hat, w = 0.3) and one
steep (the power law at nu = 8), written the way docs/guide/plugins.md shows,
against the same wells built in (their compiled closed forms): the same grid,
the same steps, and stresses that agree far inside the accuracy's tolerance.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pytest

import epply_pde as ep
from epply_pde import engine as E
from epply_pde import wells
from epply_pde.protocols import StartUp
from epply_pde.wells import registry, table


@dataclasses.dataclass(frozen=True)
class SmoothPlugin(wells.Well):
    """The smoothed top hat as a plugin: r = eps + (1 + tanh((|x|-1)/w))/(2 tau)."""

    width: float = 0.3
    tau: float = 1.0
    eps: float = 0.0
    breakpoints = ()  # smooth everywhere, like the built-in

    @property
    def length_scale(self):  # as the built-in says, so both get the same grid
        return self.width

    def rate(self, x):
        z = (np.abs(np.asarray(x, float)) - 1.0) / self.width
        return self.eps + 0.5 * (1.0 + np.tanh(z)) / self.tau


@dataclasses.dataclass(frozen=True)
class SteepPlugin(wells.Well):
    """The power law as a plugin: r = eps + (|x| - 1)^nu outside the well."""

    nu: float = 8.0
    eps: float = 0.0

    def rate(self, x):
        z = np.maximum(np.abs(np.asarray(x, float)) - 1.0, 0.0)
        return self.eps + z**self.nu


PAIRS = {
    "smooth": (SmoothPlugin(0.3, 1.0, 0.01), wells.Smoothed(0.3, 1.0, 0.01)),
    "steep": (SteepPlugin(8.0, 0.01), wells.PowerLaw(8.0, 0.01)),
}


@pytest.fixture
def registered(monkeypatch):
    """The two plugin wells in the registry, by name, as a package would add them."""
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    wells.register_well("smooth_plugin")(SmoothPlugin)
    wells.register_well("steep_plugin")(SteepPlugin)


def _nearby_max(r, half):
    """The largest r within `half` samples on each side of each sample."""
    pad = np.pad(r, half, mode="edge")
    return np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1).max(axis=1)


@pytest.mark.parametrize("kind", PAIRS)
def test_table_meets_the_rate_and_its_integral(kind):
    """The table against the exact rate and integral of the built-in twin, to
    1e-11 of the largest rate within 3.25 (the widest piece; an absolute error
    there shifts a node's decay by ~1e-11 of the rates it meets), and the compiled
    table kernels against the numpy ones."""
    plugin, builtin = PAIRS[kind]
    tab = table.Tabulated(plugin, -12.0, 14.0)
    x = np.linspace(-12, 14, 20001)
    r = builtin.rate(x)
    scale = _nearby_max(r, 2500)
    assert np.all(np.abs(tab.rate(x) - r) <= 1e-11 * scale)
    a = x[:-1]
    b = a + np.random.default_rng(5).uniform(-0.7, 0.7, a.size)
    b = np.clip(b, -12, 14)
    want = builtin.integral(a, b)
    bound = 1e-11 * (np.abs(want) + np.abs(b - a) * scale[:-1]) + 1e-15 * scale[:-1]
    assert np.all(np.abs(tab.integral(a, b) - want) <= bound)
    # the compiled kernels (what the well's methods call) against their numpy twins
    ly = 0.7  # with l_y folded in, as the engine calls them
    rate_c, integral_c = np.empty(a.size), np.empty(a.size)
    wells.builtin.kernel_rate_array[tab.kernel_id](tab.params, ly, ly * a, rate_c)
    wells.builtin.kernel_integral_array[tab.kernel_id](
        tab.params, ly, ly * a, ly * b, integral_c
    )
    xa, xb = (ly * a) / ly, (ly * b) / ly  # what the kernels see
    assert np.allclose(rate_c, table.table_rate(tab.params, xa), rtol=1e-14, atol=0)
    numpy_integral = ly * table.table_integral(tab.params, xa, xb)
    assert np.allclose(integral_c, numpy_integral, rtol=1e-12, atol=1e-300)
    # beyond the table the end rates continue (the engine never asks for them)
    for rate, integral in (
        (tab.rate, tab.integral),
        (
            lambda x: table.table_rate(tab.params, x),
            lambda a, b: table.table_integral(tab.params, a, b),
        ),
    ):
        assert rate(20.0) == rate(14.0)
        assert integral(14.0, 16.0) == pytest.approx(2 * rate(14.0), rel=1e-14)
        assert integral(-13.0, -12.0) == pytest.approx(rate(-12.0), rel=1e-14)


@pytest.mark.parametrize("kind", PAIRS)
def test_plugin_runs_as_the_builtin_well(kind, registered):
    """A start-up and the stress it reaches, by name through the registry: the
    plugin takes the built-in's grid and steps, and its stress agrees to 1e-11
    (measured 5e-15 smooth, 2e-14 steep), where the default accuracy promises
    ~5e-6 sigma_y."""
    plugin, builtin = PAIRS[kind]
    name = f"{kind}_plugin"
    params = {f.name: getattr(plugin, f.name) for f in dataclasses.fields(plugin)}
    runs = []
    for well in (wells.get_well(name, **params), builtin):
        m = ep.EPPLY(well, l0=0.65)
        res = StartUp(1.0, 4.0, points=30).run(m)
        runs.append((res, sum(s.solver_steps for s in res.steps)))
    (plug, n_plug), (ref, n_ref) = runs
    assert plug.info["cells"] == ref.info["cells"]
    assert n_plug == n_ref
    assert np.max(np.abs(plug["stress"] - ref["stress"])) < 1e-11
    assert np.max(np.abs(plug["mass"] - 1.0)) < 1e-12


def test_compiled_and_numpy_loops_agree_on_a_plugin_well():
    """The tabulated plugin in the compiled loop and in the numpy loop: the same
    steps and state to round-off (as for the built-in wells)."""
    m = ep.EPPLY(PAIRS["steep"][0], l0=0.65)
    grid = ep.make_grid((-5, 8), 400)
    out = []
    for compiled in (True, False):
        lat = E.lattice_from_field(ep.rest_state(m, grid))
        eng = E.Engine(m, ep.ShearRate(0.5), E.Controls(rtol=1e-6))
        eng.compiled, eng.interpreted_steps = compiled, 0
        eng.advance(lat, 3.0)
        out.append((lat, eng.steps))
    (a, na), (b, nb) = out
    assert na == nb and np.max(np.abs(a.P - b.P)) < 1e-11


def test_stiffness_looks_only_where_there_is_weight():
    """The exponential well of plugins.md at width 0.2 with l0 = 0.8 reaches r =
    2.9e13 at |l| = 7.2, 9 l0 out, where P0 is e^-40 of its peak: it is no longer
    refused. A well stiff where P0 has weight is, naming the rate, where, and the
    fix; a looser accuracy looks less far."""

    @dataclasses.dataclass(frozen=True)
    class Exponential(wells.Well):
        width: float = 0.5
        eps: float = 0.0

        def rate(self, x):
            z = np.maximum(np.abs(np.asarray(x, float)) - 1.0, 0.0)
            return self.eps + np.expm1(z / self.width)

    from epply_pde.grid import check_stiffness

    m = ep.EPPLY(Exponential(0.2, 0.01), l0=0.8)
    assert m.rate(7.2) > 1e13
    check_stiffness(m, "default")
    # r = 1e13 at |l| = 1 + w ln(1e13); P0 is 1e-3, 1e-5, 1e-8 of its peak at
    # |l| = 2.97, 3.84, 4.86 (fast, default, accurate)
    stiff = ep.EPPLY(Exponential(0.08, 0.01), l0=0.8)  # r = 1e13 at |l| = 3.39
    with pytest.raises(ValueError, match=r"r\(l\) = 1.*e\+13 at \|l\| = 3\.(39|4), wh"):
        check_stiffness(stiff, "default")
    check_stiffness(stiff, "fast")
    less = ep.EPPLY(Exponential(0.12, 0.01), l0=0.8)  # 1e13 at |l| = 4.59
    check_stiffness(less, "default")
    with pytest.raises(ValueError, match="lower nu or l0, make the well less steep"):
        check_stiffness(less, "accurate")


def _guide_wells():
    """The exponential well of docs/guide/plugins.md and its analytic form, as
    the page writes them (its Python blocks that define a class)."""
    import re
    import types
    from pathlib import Path

    page = Path(__file__).parents[1] / "docs" / "guide" / "plugins.md"
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), re.S)
    module = types.ModuleType("plugins_md")
    sys.modules[module.__name__] = module  # dataclasses look their module up
    for block in blocks:
        if "class " in block:
            exec(block, module.__dict__)
    return module.ExponentialWell, module.FastExponentialWell


Exponential, ExponentialAnalytic = _guide_wells()


def test_analytic_form_runs_as_the_table():
    """A plugin that gives its analytic form runs it, by callback, in the
    compiled loop and (through compiled arrays) in the numpy loop: the same
    steps and stresses as its table to 1e-11 (measured ~1e-15), rate and
    integral as its numpy rate and the quadrature of it."""
    exact = ExponentialAnalytic(0.5, 1.0, 0.01)
    runner = table.Analytic(exact)
    x = np.linspace(-9, 9, 2001)
    assert np.allclose(runner.rate(x), exact.rate(x), rtol=1e-14, atol=0)
    want = wells.Well.integral(exact, x[:-1], x[1:] + 0.1)
    assert np.allclose(runner.integral(x[:-1], x[1:] + 0.1), want, rtol=1e-12)
    grid = ep.make_grid((-5, 9), 500)
    for compiled in (True, False):
        out = []
        for well in (Exponential(0.5, 1.0, 0.01), exact):
            m = ep.EPPLY(well, l0=0.65)
            lat = E.lattice_from_field(ep.rest_state(m, grid))
            eng = E.Engine(m, ep.ShearRate(1.0), E.Controls(rtol=1e-6))
            eng.compiled, eng.interpreted_steps = compiled, 0
            eng.advance(lat, 4.0)
            out.append((lat, eng.steps, type(eng._run.well)))
        (a, na, ka), (b, nb, kb) = out
        assert (ka, kb) == (table.Tabulated, table.Analytic)
        assert na == nb and np.max(np.abs(a.P - b.P)) < 1e-11

"""Steady states under constant shear, and the rest state: the public entry points.

Without noise the steady state is exact by the method of characteristics
(:mod:`epply_pde.characteristics`); a flow curve at a loose tolerance uses the
compiled march of :mod:`epply_pde.steady_kernels`, whose cost falls as the
tolerance loosens. With mechanical noise (alpha > 0) or delta rebirth (l0 = 0) the
solvers of :mod:`epply_pde.noise.steady` serve both.
"""

from __future__ import annotations

import math

import numpy as np
from pde import CartesianGrid, ScalarField

from .characteristics import (
    SteadyState,
    check_rate,
    check_stress,
    panel_steady_state,
    rate_range,
)
from .model import EPPLY
from .noise import steady as noisy
from .steady_kernels import MARCH_RTOL_MIN, march_stress

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from pde import CartesianGrid

MARCH_MIN_RATES = 8
"""'auto' marches from this many rates on: below, the panels (~2 ms a rate) cost
less than the march's first compilation in a fresh process (~3 s), which a single
steady state (a probe's conditioning, a grid's tail) should not pay."""

__all__ = ["SteadyState", "flow_curve", "make_grid", "rest_state", "steady_state"]

METHODS = ("auto", "march", "panels")


def steady_state(
    model: EPPLY,
    shear_rate: float,
    grid: CartesianGrid | None = None,
    *,
    rtol: float = 1e-14,
) -> SteadyState:
    """Return the exact steady state at a constant shear rate.

    Args:
        model: the material
        shear_rate: the imposed rate (either sign, not zero; |rate| within
            :data:`epply_pde.characteristics.RATE_RANGE`)
        grid: an optional 1D :class:`~pde.CartesianGrid`; P is then sampled at its
            cells and normalised on them
        rtol: the relative accuracy asked for; it picks the quadrature order (see
            :data:`epply_pde.characteristics.GL_ORDERS`: round-off by default, 1e-11
            and 1e-8 are faster)

    Returns:
        :class:`SteadyState` with the continuum stress and yield rate, and P on the
        grid if one was given.
    """
    if model.alpha > 0 or model.l0 == 0:  # mechanical noise or delta rebirth
        return noisy.steady_state(model, shear_rate, grid, rtol=rtol)
    return panel_steady_state(model, check_rate(shear_rate, model), grid, rtol=rtol)


def flow_curve(
    model: EPPLY, shear_rates: ArrayLike, *, rtol: float = 1e-7, method: str = "auto"
) -> np.ndarray:
    """Return the steady stress at each rate, exact to `rtol`.

    Args:
        model: the material
        shear_rates: the rates (either sign, not zero)
        rtol: the relative accuracy asked for; the cost falls as it loosens (the
            march: ~0.08 ms a rate at 1e-6, ~0.12 ms at 1e-8, for the power law
            nu = 2; see benchmarks/flow_curve_speed.py). A stress that is a small
            difference of large parts (eps > 0 at gdot << eps) is met to about
            max(rtol, 1e-16 int|l|P / |int lP|) (round-off; ~1e-16 r(0)/gdot)
        method: "auto" (the march for a built-in well at rtol >= 3e-10 and at
            least :data:`MARCH_MIN_RATES` rates, else the panels), "march" (the
            compiled one-pass march, :mod:`epply_pde.steady_kernels`; built-in
            wells), or "panels" (:mod:`epply_pde.characteristics`, ~2 ms a rate
            whatever `rtol`). Where the march cannot meet `rtol` (a rate too stiff
            for it, a small stress that is the difference of large parts, or any
            result that is not a finite positive state) the panels serve the
            rate: every method holds over the whole box the fits accept
            (tests/test_steady_box.py).

    Raises:
        ValueError: for a rate outside the range computed correctly
            (:func:`epply_pde.characteristics.rate_range`), or an unknown method
    """
    if method not in METHODS:
        msg = f"method={method!r} is not known; choose one of {', '.join(METHODS)}"
        raise ValueError(msg)
    if model.alpha > 0 or model.l0 == 0:  # mechanical noise or delta rebirth
        return noisy.flow_curve(model, shear_rates, rtol=rtol)
    rates = np.atleast_1d(np.asarray(shear_rates, float))
    span = rate_range(model)
    gs = np.array([check_rate(g, span=span) for g in rates.ravel()])
    out = np.full(gs.size, np.nan)
    todo = np.ones(gs.size, bool)
    compiled = model.well.kernel_id is not None
    auto = rtol >= MARCH_RTOL_MIN and gs.size >= MARCH_MIN_RATES
    march = method == "march" or (method == "auto" and auto)
    march = march and compiled
    if method == "march" and not compiled:
        msg = (
            f"method='march' needs a built-in (compiled) well; well "
            f"{model.well.name!r} has none: use method='auto' or 'panels'"
        )
        raise ValueError(msg)
    if march and (model.well.symmetric or np.all(gs > 0)):
        # where the march cannot meet rtol (too stiff, or a small stress that is
        # the difference of large parts) it leaves the rate to the panels
        sig, served = march_stress(model, np.abs(gs), rtol)
        out[served] = np.sign(gs[served]) * model.modulus * sig[served]
        todo = ~served
    for i in np.nonzero(todo)[0]:  # plugin wells, and rates the march left
        out[i] = panel_steady_state(model, gs[i], rtol=rtol).stress
    for i in np.nonzero(~(np.sign(out) == np.sign(gs)))[0]:  # nan, wrong sign
        check_stress(model, gs[i], out[i])
    return out.reshape(rates.shape)


def rest_state(model: EPPLY, grid: CartesianGrid) -> ScalarField:
    """Return the fully relaxed state: the stationary state at zero rate
    (:meth:`epply_pde.EPPLY.rest_density`), normalised on the grid; with noise or
    rebirth at 0 the exact stationary state of the lattice equations
    (:func:`epply_pde.noise.rest.rest_on_nodes`)."""
    dl = grid.discretization[0]
    if model.alpha > 0 or model.l0 == 0:
        from .noise.rest import rest_on_nodes

        p = rest_on_nodes(model, grid.cell_coords[:, 0], dl)
        return ScalarField(grid, p, label="P")
    p = model.rest_density(grid.cell_coords[:, 0])
    total = p.sum() * dl
    if not total > 0:
        msg = f"the grid {grid} holds no part of the rest state"
        raise ValueError(msg)
    return ScalarField(grid, p / total, label="P")


def make_grid(bounds: tuple[float, float], cells: int) -> CartesianGrid:
    """Return a 1D CartesianGrid over `bounds` with `cells` cells."""
    lo, hi = float(bounds[0]), float(bounds[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        msg = f"grid bounds {bounds!r} must be finite and increasing"
        raise ValueError(msg)
    if int(cells) < 8:
        msg = f"cells={cells!r} is too few; use at least 8"
        raise ValueError(msg)
    return CartesianGrid([(lo, hi)], [int(cells)])

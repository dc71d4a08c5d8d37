"""Choose the l-domain and resolution a scene needs: model only what it requires.

The domain must hold P and P0 at all times of the scene with negligible mass at the
edges, and the grid must resolve l0, the well and, at low rates, the boundary layer
beyond l_y. Under steady shear at rate gdot the tail beyond l_y decays over the
strain delta at which the accumulated yielding int r dl / gdot reaches one e-fold;
for the power law delta = ((nu + 1) gdot)**(1/(nu + 1)), so the tail reaches
l_y (1 + (c (nu + 1) |gdot|)**(1/(nu + 1))) for c e-folds.
"""

from __future__ import annotations

import math

import numpy as np
from pde import CartesianGrid

from .model import EPPLY
from .solvers import preset

TAIL_EFOLDS = 40.0  # P < e^-40 beyond the domain
P0_SIGMAS = 9.0  # P0 < 3e-18 P0(0) beyond this many l0
MAX_CELLS = 2_000_000


def _decay_length(model: EPPLY, gdot: float, efolds: float) -> float:
    """Distance beyond l_y where int_{l_y} r dl / |gdot| reaches `efolds`."""
    ly = model.l_y
    start = ly
    width = 1e-3 * ly
    for _ in range(200):
        if model.rate_integral(start, start + width) / abs(gdot) >= efolds:
            break
        width *= 2.0
    lo, hi = width / 2, width
    for _ in range(60):  # bisect for the crossing
        mid = 0.5 * (lo + hi)
        if model.rate_integral(start, start + mid) / abs(gdot) >= efolds:
            hi = mid
        else:
            lo = mid
    return hi


def scene_grid(
    model: EPPLY,
    *,
    rates=(),
    strain_range=(0.0, 0.0),
    preset_name: str = "default",
    cells_per_l0: float | None = None,
    cells_per_ly: float | None = None,
    bounds: tuple[float, float] | None = None,
    cells: int | None = None,
    max_cells: int = MAX_CELLS,
) -> CartesianGrid:
    """Return a 1D grid for a scene of `model`.

    Args:
        model: the material
        rates: the shear rates the scene imposes (steady tails are made to fit)
        strain_range: (lowest, highest) strain the material is moved by relative to
            a state born by P0 or sheared at `rates` (recovery steps, step strains,
            oscillation amplitudes)
        preset_name: the accuracy preset that sets the resolution
        cells_per_l0, cells_per_ly: override the preset's resolution
        bounds, cells: override the domain and the number of cells

    Raises:
        ValueError: if the scene needs more than `max_cells` cells (the message gives
            the numbers and how to relax them)
    """
    settings = preset(preset_name, cells_per_l0=cells_per_l0, cells_per_ly=cells_per_ly)
    ly, l0 = model.l_y, model.l0
    rates = [float(r) for r in np.atleast_1d(rates) if float(r) != 0.0]
    for r in rates:
        if not math.isfinite(r):
            msg = f"rate {r!r} is not finite"
            raise ValueError(msg)
    lo_s, hi_s = (float(v) for v in strain_range)
    if not (math.isfinite(lo_s) and math.isfinite(hi_s)):
        msg = f"strain_range {strain_range!r} must be finite"
        raise ValueError(msg)
    lo_s, hi_s = min(lo_s, hi_s, 0.0), max(lo_s, hi_s, 0.0)
    # resolution: l0, the well, and the boundary layer at the slowest rate
    dl = min(l0 / settings["cells_per_l0"], ly / settings["cells_per_ly"])
    if model.well.length_scale is not None:  # e.g. the smoothed well's edge width
        dl = min(dl, 30.0 * ly * model.well.length_scale / settings["cells_per_ly"])
    if rates:
        slow = min(abs(r) for r in rates)
        layer = _decay_length(model, slow, 1.0)
        # the layer holds a mass ~ P(l_y) * layer: refine for it, but at most 8x
        dl = min(dl, max(layer / 2.0, dl / 8.0))
    if bounds is None:
        core = max(P0_SIGMAS * l0, 1.5 * ly)
        right = left = core
        for r in rates:
            tail = ly + _decay_length(model, r, TAIL_EFOLDS) + 2 * l0
            if r > 0:
                right = max(right, tail)
            else:
                left = max(left, tail)
        lo, hi = -left + lo_s, right + hi_s
        # symmetric domains keep mirror symmetry exact when the scene is symmetric
        if not rates or (max(rates) > 0 and min(rates) < 0):
            half = max(-lo, hi)
            lo, hi = -half, half
    else:
        lo, hi = (float(b) for b in bounds)
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            msg = f"bounds {bounds!r} must be finite and increasing"
            raise ValueError(msg)
    if bounds is None:
        # room beyond the watched edge cells (engine.EDGE_CELLS), and cell faces on
        # 0 and +-l_y: a rest state truncated at the well edge (eps = 0) is then
        # represented exactly, and it stays on faces when P is shifted by whole cells
        dl = ly / math.ceil(ly / dl)
        lo = dl * math.floor(lo / dl - 32)
        hi = dl * math.ceil(hi / dl + 32)
    n = int(cells) if cells is not None else int(round((hi - lo) / dl))
    if n < 8:
        msg = f"cells={n} is too few; use at least 8"
        raise ValueError(msg)
    if n > max_cells:
        msg = (
            f"the scene needs {n} cells (domain [{lo:.4g}, {hi:.4g}] at spacing "
            f"{(hi - lo) / n:.3g}), more than max_cells={max_cells}; use a coarser "
            "preset, lower cells_per_l0, or a narrower range of rates"
        )
        raise ValueError(msg)
    return CartesianGrid([[lo, hi]], [n])

"""py-pde solvers built for the EP-PLY equation.

``solve(state, t_range, solver="epply")`` integrates an :class:`~epply_pde.EPPLYPDE`
with the exact-advection engine (:mod:`epply_pde.engine`). Its kernels are compiled
once per process (numba ``cache=True``), not once per ``solve``.

During a sheared run the material lattice is offset from the grid by a fraction of a
cell; the state shown to trackers is then linearly interpolated onto the grid, which
preserves P >= 0, the mass and the stress exactly. The solver itself always continues
from its exact internal state, available as :meth:`EPPLYSolver.lattice` after a run.
"""

from __future__ import annotations

import math

import numpy as np
from pde.solvers.base import SolverBase

from .engine import Controls, Engine, Lattice

TIME_RESOLUTION = 2e-9  # relative; see the note in the stepper

PRESETS: dict[str, dict[str, float]] = {
    # step tolerances (L1 error per step of the trapezoidal companion) and grid
    # resolution: cells per l0 and per l_y; chosen on the measured Pareto front
    # (see docs/performance.md and benchmarks/run.py)
    "fast": {"rtol": 1e-3, "cells_per_l0": 6, "cells_per_ly": 30},
    "default": {"rtol": 1e-5, "cells_per_l0": 12, "cells_per_ly": 60},
    "accurate": {"rtol": 1e-8, "cells_per_l0": 24, "cells_per_ly": 120},
}


def preset(name: str = "default", **overrides) -> dict[str, float]:
    """Return the settings of an accuracy preset, with `overrides` applied.

    Raises:
        ValueError: for an unknown preset (the message lists the known ones) or an
            unknown or non-positive override
    """
    if name not in PRESETS:
        msg = f"unknown preset {name!r}; known presets are: {', '.join(PRESETS)}"
        raise ValueError(msg)
    out = dict(PRESETS[name])
    for key, value in overrides.items():
        if value is None:
            continue
        if key not in out:
            msg = f"preset setting {key!r} does not exist; use one of {sorted(out)}"
            raise ValueError(msg)
        v = float(value)
        if not (math.isfinite(v) and v > 0):
            msg = f"{key}={value!r} must be a positive finite number"
            raise ValueError(msg)
        out[key] = v
    return out


def lattice_from_field(field, *, strain: float = 0.0, t: float = 0.0) -> Lattice:
    """Return a :class:`Lattice` whose nodes are the cells of `field`'s grid."""
    grid = field.grid
    if grid.dim != 1:
        msg = f"EP-PLY lives on a 1D grid; got a {grid.dim}D grid"
        raise ValueError(msg)
    x = grid.cell_coords[:, 0]
    dl = float(grid.discretization[0])
    data = np.asarray(field.data, float)
    if not np.all(np.isfinite(data)):
        msg = "the state holds NaN or infinite values; start from a finite state"
        raise ValueError(msg)
    if np.any(data < -1e-13 * np.abs(data).max()):
        msg = f"the state has negative values (min {data.min():.3g}); P must be >= 0"
        raise ValueError(msg)
    data = np.maximum(data, 0.0)  # round-off negatives only
    return Lattice(data, float(x[0]), dl, float(x[0]), strain=strain, t=t)


class EPPLYSolver(SolverBase):
    """Exact advection, exact decay, rank-one implicit rebirth (exponential
    collocation) with adaptive, geometrically growing steps.

    Args:
        pde: an :class:`~epply_pde.EPPLYPDE`
        backend: ignored (the kernels are numba-compiled)
        rtol: the step tolerance (L1 error of P per step); see :data:`PRESETS`
        h_max: the largest step
        lattice: optionally, the exact state to start from (overrides the field)
    """

    name = "epply"

    def __init__(self, pde, *, backend="auto", rtol=1e-5, h_max=math.inf, lattice=None):
        super().__init__(pde, backend="numba")
        self.controls = Controls(rtol=float(rtol), h_max=float(h_max))
        self._start = lattice
        self._lattice: Lattice | None = None
        self.engine: Engine | None = None

    def lattice(self) -> Lattice:
        """The exact internal state at the end of the last run."""
        if self._lattice is None:
            msg = "the solver has not run yet"
            raise RuntimeError(msg)
        return self._lattice

    def make_stepper(self, state, dt=None):
        pde = self.pde
        if self._start is not None:
            lat = self._start.copy()
        else:
            lat = lattice_from_field(state)
        self._lattice = lat
        engine = Engine(pde.model, pde.drive, self.controls)
        if dt is not None:
            engine.h = float(dt)
        self.engine = engine
        self.info["steps"] = 0
        self.info["post_step_data"] = np.array([lat.strain, lat.t, 0.0])
        # the state at the start (trackers read it at t_start, before any step)
        self.info["observables"] = engine.observables(lat)
        reported = {"data": None, "first": True}

        def stepper(field, t_start, t_end):
            if reported["first"]:
                lat.t = t_start
                reported["first"] = False
            elif reported["data"] is not None and not np.array_equal(
                field.data, reported["data"]
            ):
                # the state was changed outside the solver: continue from it
                fresh = lattice_from_field(field, strain=lat.strain, t=t_start)
                lat.P, lat.x0, lat.t = fresh.P, fresh.x0, t_start
            engine.advance(lat, t_end)
            field.data[:] = lat.on_grid()
            reported["data"] = field.data.copy()
            obs = engine.observables(lat)
            # py-pde's controller compares interrupt times with 1e-6 * info["dt"]
            # (1e-12 without it), below the float resolution at large times, so an
            # interrupt at t_end = 1e5 would be missed: publish a relative resolution
            self.info["dt"] = TIME_RESOLUTION * max(abs(t_end), 1e-300)
            self.info["steps"] = engine.steps
            self.info["rejected"] = engine.rejected
            self.info["observables"] = obs
            self.info["post_step_data"] = np.array(
                [obs["strain"], obs["time"], obs["shear_rate"]]
            )
            return t_end

        return stepper

"""The baseline to beat: the EP-PLY probe written the way a user would on plain py-pde.

* the same equation as a ``PDEBase`` with a numpy ``evolution_rate``;
* first-order upwind advection (conservative, zero flux at the ends);
* py-pde's adaptive explicit Euler (``solver="euler", adaptive=True``);
* conditioning started from the exact steady state;
* linear interpolation (``np.interp``) for the recovery and probe steps;
* training at zero stress with the rate from the first-moment control law (what a
  user deriving it would write), without drift correction.

Nothing here is used by the package; it exists to be timed against it.
"""

from __future__ import annotations

import numpy as np
from pde import ScalarField
from pde.pdes.base import PDEBase
from pde.trackers.base import TrackerBase
from pde.trackers.interrupts import FixedInterrupts

import epply_pde as ep


class NaivePDE(PDEBase):
    """dP/dt = -gdot dP/dl - r P + P0 Y with first-order upwind advection."""

    check_implementation = False

    def __init__(self, model, rate=0.0, *, hold=False):
        super().__init__()
        self.model, self.rate, self.hold = model, float(rate), hold
        self._arrays = None

    def _setup(self, grid):
        if self._arrays is None or self._arrays[0] is not grid:
            x = grid.cell_coords[:, 0]
            dl = grid.discretization[0]
            self._arrays = (
                grid,
                x,
                dl,
                self.model.rate(x),
                self.model.post_hop_on(x, dl),
            )
        return self._arrays[1:]

    def evolution_rate(self, state, t=0):
        x, dl, r, p0 = self._setup(state.grid)
        P = state.data
        Y = (r * P).sum() * dl
        if self.hold:
            gdot = ((x * r * P).sum() * dl - Y * (x * p0).sum() * dl) / (P.sum() * dl)
        else:
            gdot = self.rate
        faces = P[:-1] if gdot > 0 else P[1:]
        flux = np.concatenate([[0.0], gdot * faces, [0.0]])
        out = -np.diff(flux) / dl - r * P + p0 * Y
        return ScalarField(state.grid, out)


class _Record(TrackerBase):
    def __init__(self, model, times):
        super().__init__(interrupts=FixedInterrupts(times))
        self.model, self.rows = model, []

    def handle(self, field, t):
        self.rows.append((t, ep.observables.stress(field, self.model)))


def _shift(field, delta):
    """The step as a user would do it: linear interpolation."""
    x = field.grid.cell_coords[:, 0]
    return ScalarField(field.grid, np.interp(x - delta, x, field.data, left=0, right=0))


def probe(
    model, rate, t_train, steps, t_read, times, *, cells=300, bounds=(-6, 6), tol=1e-4
):
    """Reading stresses (one row per step) of the residual stress probe."""
    grid = ep.make_grid(bounds, cells)
    state = ep.steady_state(model, rate, grid).field
    state = _shift(state, -ep.observables.stress(state, model) / model.modulus)
    trained = NaivePDE(model, hold=True).solve(
        state, t_range=t_train, solver="euler", adaptive=True, tolerance=tol,
        tracker=None, backend="numpy",
    )  # fmt: skip
    out = []
    for step in steps:
        start = _shift(trained, step)
        rec = _Record(model, times)
        NaivePDE(model, 0.0).solve(
            start, t_range=times[-1], solver="euler", adaptive=True, tolerance=tol,
            tracker=[rec], backend="numpy",
        )  # fmt: skip
        t, s = np.array(rec.rows).T
        out.append(np.interp(times, t, s))
    return np.array(out)


def startup(model, rate, strain, points, *, cells=300, bounds=(-6, 14), tol=1e-4):
    """Stress against strain in start-up of shear from the rest state."""
    grid = ep.make_grid(bounds, cells)
    state = ep.rest_state(model, grid)
    times = np.linspace(0, strain / rate, points + 1)
    rec = _Record(model, times)
    NaivePDE(model, rate).solve(
        state, t_range=times[-1], solver="euler", adaptive=True, tolerance=tol,
        tracker=[rec], backend="numpy",
    )  # fmt: skip
    t, s = np.array(rec.rows).T
    return np.interp(times, t, s)


def probe_fv(
    model,
    rate,
    t_train,
    steps,
    t_read,
    times,
    *,
    cells=300,
    bounds=(-6, 6),
    solver="euler",
):
    """The probe with py-pde's own solvers on the package's EPPLYPDE (Koren finite
    volumes, exact hold control law with drift correction), steps by interpolation.

    The training (a stress hold) runs on py-pde's adaptive Euler and only the
    readings on scipy (LSODA), as when EPPLYPDE refused stress holds under scipy
    (it runs them now, ``benchmarks/pde_solvers.py``): the recorded figures keep
    their meaning."""
    grid = ep.make_grid(bounds, cells)
    state = ep.steady_state(model, rate, grid).field
    state = _shift(state, -ep.observables.stress(state, model) / model.modulus)
    euler = {
        "solver": "euler",
        "adaptive": True,
        "tolerance": 1e-5,
        "backend": "numba",
    }
    if solver == "euler":
        kw = euler
    else:
        kw = {
            "solver": "scipy",
            "method": "LSODA",
            "rtol": 1e-8,
            "atol": 1e-12,
            "backend": "numba",
        }
    trained = ep.EPPLYPDE(model, ep.HoldStress(0.0)).solve(
        state, t_range=t_train, tracker=None, **euler
    )[0]  # P (the state under a stress drive is [P, strain])
    out = []
    for step in steps:
        start = _shift(trained, step)
        rec = _Record(model, times)
        ep.EPPLYPDE(model, 0.0).solve(start, t_range=times[-1], tracker=[rec], **kw)
        t, s = np.array(rec.rows).T
        out.append(np.interp(times, t, s))
    return np.array(out)

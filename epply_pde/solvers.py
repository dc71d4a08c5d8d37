"""py-pde solvers built for the EP-PLY equation.

``solve(state, t_range, solver="epply")`` integrates an :class:`~epply_pde.EPPLYPDE`
with the exact-advection engine (:mod:`epply_pde.engine`). Its kernels are compiled
once per process (numba ``cache=True``), not once per ``solve``.

During a sheared run the material lattice is offset from the grid by a fraction of a
cell; the state shown to trackers is then linearly interpolated onto the grid, which
preserves P >= 0, the mass and the stress exactly. The solver itself always continues
from its exact internal state, available as :meth:`EPPLYSolver.lattice` after a run.
Under a stress drive the state is ``FieldCollection([P, strain])`` (see
:meth:`epply_pde.EPPLYPDE.prepared`): the solver writes the strain into it.
"""

from __future__ import annotations

import math

import numpy as np
from pde import FieldCollection
from pde.solvers.base import SolverBase

from . import observables as obs
from .engine import Controls, Engine, Lattice, lattice_from_field

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from pde import ScalarField

TIME_RESOLUTION = 2e-9  # relative; see the note in the stepper


class EPPLYSolver(SolverBase):
    """Exact advection, exact decay, rank-one implicit rebirth (exponential
    collocation) with adaptive, geometrically growing steps.

    Args:
        pde: an :class:`~epply_pde.EPPLYPDE`
        backend: ignored (the kernels are numba-compiled)
        rtol: the step tolerance (L1 error of P per step); see
            :data:`epply_pde.accuracy.LEVELS`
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

    def make_stepper(
        self, state: ScalarField | FieldCollection, dt: float | None = None
    ):
        """The stepper of `state` (py-pde's solver hook): the engine's exact steps on
        the state's lattice; `dt`, if given, is the first trial step."""
        pde = self.pde
        P = obs.distribution(state)
        carried = isinstance(state, FieldCollection)  # [P, strain]
        strain = obs.strain(state) if carried else 0.0
        if self._start is not None:
            lat = self._start.copy()
        else:
            lat = lattice_from_field(P, strain=strain)
        self._lattice = lat
        engine = Engine(pde.model, pde.drive, self.controls)
        if dt is not None:
            engine.h = float(dt)
        self.engine = engine
        self.info["steps"] = 0
        # the state at the start (trackers read it at t_start, before any step)
        self.info["observables"] = engine.observables(lat)
        reported = {"data": None, "first": True}

        def stepper(field: ScalarField | FieldCollection, t_start: float, t_end: float):
            """Advance `field` from `t_start` to `t_end` by the engine (in place),
            continuing from the field if it was changed outside the solver; return
            `t_end`."""
            if reported["first"]:
                lat.t = t_start
                self.info["observables"] = engine.observables(lat)
                reported["first"] = False
            elif reported["data"] is not None and not np.array_equal(
                field.data, reported["data"]
            ):
                # the state was changed outside the solver: continue from it
                s = obs.strain(field) if carried else lat.strain
                fresh = lattice_from_field(obs.distribution(field), strain=s, t=t_start)
                lat.P, lat.x0, lat.t, lat.strain = fresh.P, fresh.x0, t_start, s
            engine.advance(lat, t_end)
            obs.distribution(field).data[:] = lat.on_grid()
            if carried:
                field[1].data[:] = lat.strain
            reported["data"] = field.data.copy()
            # py-pde's controller compares interrupt times with 1e-6 * info["dt"]
            # (1e-12 without it), below the float resolution at large times, so an
            # interrupt at t_end = 1e5 would be missed: publish a relative resolution
            self.info["dt"] = TIME_RESOLUTION * max(abs(t_end), 1e-300)
            self.info["steps"] = engine.steps
            self.info["rejected"] = engine.rejected
            self.info["observables"] = engine.observables(lat)
            return t_end

        return stepper

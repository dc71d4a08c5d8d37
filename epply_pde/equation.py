"""The EP-PLY equation as a py-pde :class:`~pde.pdes.base.PDEBase`.

This is the lab-frame, method-of-lines form that any py-pde solver can integrate. The
package's own solver (:mod:`epply_pde.solvers`, ``solver="epply"``, the default)
takes the same object but advects exactly, in the frame that moves with the
material. Every drive is part of the equation: under a stress drive the state is
``FieldCollection([P, strain])`` and the shear rate is the one that makes the
stress follow its target, so every py-pde solver runs a creep, a stress ramp or a
stress-controlled oscillation.
"""

from __future__ import annotations

import math
import warnings

import numba as nb
import numpy as np
from pde import FieldCollection, ScalarField
from pde.pdes.base import PDEBase
from pde.trackers.base import TrackerCollection
from pde.trackers.trackers import ConsistencyTracker, ProgressTracker

from . import observables as obs
from .accuracy import resolve as resolve_accuracy
from .drives import (
    KIND_OSCILLATION,
    KIND_RATE,
    KIND_STRESS,
    as_drive,
    control_law,
    stress_target,
)
from .engine.errors import DomainError
from .engine.lattice import cells, lattice_from_field
from .engine.stepper import node_arrays
from .model import EPPLY
from .solvers import EPPLYSolver as _EPPLYSolver  # noqa: F401 (registers "epply")

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from pde.backends.base import BackendBase
    from pde.solvers.base import SolverBase
    from pde.trackers.base import TrackerCollectionDataType

    from .accuracy import Accuracy

FEEDBACK = 10.0
"""The default gain (per model time) with which a stress drive's state returns to
its target: the error of the time integrator decays as exp(-FEEDBACK t). The exact
discrete control law already holds the stress for the semi-discrete system; this
only removes the integrator's drift, so it is kept well below the rates an explicit
solver resolves anyway (r and the advection rate on the grid)."""
DT_SAFETY = 0.4
"""The default fixed step, as a fraction of 1/(the largest loss rate of a cell):
explicit Euler keeps P >= 0 up to 1, and the fixed-point iteration of py-pde's
implicit solvers converges up to about 1/2."""
EDGE_SAMPLES = 64
"""How often (per run) a run under a py-pde solver measures the weight at the edges."""
EXPLICIT = ("euler", "explicit", "explicit_mpi", "runge-kutta")
"""py-pde's explicit solvers: adaptive when no dt is given (py-pde's own default)."""
WIDENINGS = 6
"""The epply solver widens a too-short grid at most this many times."""


State = ScalarField | FieldCollection
"""What EPPLYPDE solves: P, or under a stress drive FieldCollection([P, strain])."""


class GridEdgeWarning(UserWarning):
    """P reached the edges of the grid: the result is not that of the model."""


@nb.njit(cache=True)
def _koren_faces(P, sign):  # pragma: no cover - compiled
    """Upwind face values P_{i+1/2} (i = 0..N-2) with the Koren limiter.

    `sign` > 0 means transport to the right. The Koren limiter is third-order
    accurate where P is smooth and TVD, so it adds little numerical diffusion and
    keeps P >= 0 under a CFL-limited explicit step.
    """
    n = P.shape[0]
    faces = np.empty(n - 1)
    for i in range(n - 1):
        if sign > 0:
            up, down = i, i + 1
            back = i - 1
        else:
            up, down = i + 1, i
            back = i + 2
        pu = P[up]
        if back < 0 or back > n - 1:
            faces[i] = pu
            continue
        dm = pu - P[back]  # upwind difference
        dp = P[down] - pu  # downwind difference
        corr = 0.0
        if dm * dp > 0.0:
            a = 2.0 * dp
            b = (dm + 2.0 * dp) / 3.0
            c = 2.0 * dm
            if dm > 0.0:
                corr = min(a, min(b, c))
            else:
                corr = max(a, max(b, c))
        faces[i] = pu + 0.5 * corr
    return faces


def koren_faces(P: np.ndarray, sign: float) -> np.ndarray:
    """:func:`_koren_faces` in vectorised numpy (the reference of
    :meth:`EPPLYPDE.evolution_rate`; the compiled loop is checked against it)."""
    P = np.asarray(P, float)
    if sign > 0:
        up, down = P[:-1], P[1:]
        back = np.concatenate([[np.nan], P[:-2]])  # face 0 has no upwind neighbour
    else:
        up, down = P[1:], P[:-1]
        back = np.concatenate([P[2:], [np.nan]])  # nor has the last face
    dm, dp = up - back, down - up
    with np.errstate(invalid="ignore"):
        lo = np.minimum(np.minimum(2 * dp, (dm + 2 * dp) / 3), 2 * dm)
        hi = np.maximum(np.maximum(2 * dp, (dm + 2 * dp) / 3), 2 * dm)
        corr = np.where(dm * dp > 0, np.where(dm > 0, lo, hi), 0.0)
    return up + 0.5 * corr


@nb.njit(cache=True)
def _diffuse(P, c, out):  # pragma: no cover - compiled
    """Add c (P_{i+1} - 2 P_i + P_{i-1}) to `out`, zero flux at the ends (the
    noise term alpha Y P'' with c = alpha Y / dl^2: conservative)."""
    n = P.shape[0]
    for i in range(n - 1):
        f = c * (P[i + 1] - P[i])
        out[i] += f
        out[i + 1] -= f


@nb.njit(cache=True)
def _stress_rate(P, x, r, p0, dl, params, t, alpha, G, gain):  # pragma: no cover
    """The shear rate that makes the stress of the finite-volume form follow the
    target of a stress drive (see :meth:`EPPLYPDE.shear_rate`); returns (gdot, Y)."""
    n = P.shape[0]
    Y, held = control_law(P, r, p0, x[0], dl)
    mass = 0.0
    first = 0.0
    for i in range(n):
        mass += P[i]
        first += x[i] * P[i]
    target, rate = stress_target(params, t)
    # sum_i x_i dP_i/dt = gdot sum(faces) - sum x (rP - Y p0) + alpha Y (P_0 - P_n-1)
    # / dl: set it to (dM_T/dt + gain (M_T - M)) / dl, M = sum x P dl = sigma / G
    num = held * mass + (rate / G + gain * (target / G - first * dl)) / dl
    if alpha > 0.0:
        num -= alpha * Y * (P[0] - P[n - 1]) / dl
    faces = _koren_faces(P, 1.0 if num >= 0.0 else -1.0)
    return num / faces.sum(), Y


@nb.njit(cache=True)
def _rhs(  # pragma: no cover - compiled
    P, x, r, p0, dl, kind, params, t, out, alpha, G=1.0, gain=0.0
):
    """Evaluate dP/dt into `out`; return the shear rate used (the strain rate)."""
    n = P.shape[0]
    if kind == KIND_STRESS:
        gdot, Y = _stress_rate(P, x, r, p0, dl, params, t, alpha, G, gain)
    else:
        Y = 0.0
        for i in range(n):
            Y += r[i] * P[i]
        Y *= dl
        if kind == KIND_OSCILLATION:
            gdot = params[0] * params[1] * math.cos(params[1] * t + params[2])
        else:
            gdot = params[0]
    for i in range(n):
        out[i] = -r[i] * P[i] + p0[i] * Y
    if alpha > 0.0:
        _diffuse(P, alpha * Y / (dl * dl), out)
    if gdot != 0.0:
        faces = _koren_faces(P, gdot)
        c = gdot / dl
        out[0] -= c * faces[0]
        for i in range(1, n - 1):
            out[i] -= c * (faces[i] - faces[i - 1])
        out[n - 1] += c * faces[n - 2]
    return gdot


def _time_range(t_range) -> tuple[float, float]:
    """(t_start, t_end) of py-pde's `t_range` (a number is t_end from 0)."""
    if np.ndim(t_range) == 0:
        return 0.0, float(t_range)
    t0, t1 = (float(v) for v in t_range)
    return t0, t1


class EPPLYPDE(PDEBase):
    r"""The EP-PLY equation [Owens 2025, eq. 1] on a 1D CartesianGrid in local strain.

    .. math::
        \partial_t P + \dot\gamma(t)\,\partial_\ell P = -r(\ell)P + P_0(\ell)Y(t)
        + \alpha Y(t)\,\partial_\ell^2 P, \qquad Y(t) = \int r P\,d\ell,

    with the stress :math:`\sigma = G\int\ell P\,d\ell`. The terms are, left to right,
    elastic loading, plastic yielding, non-local rebirth and, with ``alpha > 0``,
    mechanical noise [Hebraud & Lequeux 1998] (three-point Laplacian, zero flux at
    the edges, so mass is still conserved; explicit solvers need
    :math:`\Delta t \lesssim \Delta\ell^2/(2\alpha Y)`). For ``l0 = 0`` rebirth is
    the split delta of :meth:`~epply_pde.EPPLY.post_hop_on`.

    Discretisation (method of lines): advection is a conservative finite-volume flux
    with Koren-limited upwind faces and zero flux through the outer faces, so no mass
    leaves the domain; rebirth uses :math:`P_0` normalised on the grid and
    :math:`Y = \sum r_i P_i\,\Delta\ell`, so :math:`\sum P_i\Delta\ell` is conserved
    to round-off.

    Stress drives (:class:`~epply_pde.drives.HoldStress`,
    :class:`~epply_pde.drives.StressRamp`,
    :class:`~epply_pde.drives.StressOscillation`) are part of the equation. With
    :math:`\int P = 1` and :math:`\int\ell P_0 = 0` it gives
    :math:`\dot\sigma = G(\dot\gamma - \int\ell rP\,d\ell)`; on the grid, advection
    moves :math:`M = \sum x_iP_i\Delta\ell` by :math:`\dot\gamma\Delta\ell\sum_f P_f`
    (the upwind face values), so the shear rate is

    .. math::
        \dot\gamma = \frac{\sum x_i(r_iP_i - Yp_{0,i}) + [\dot\sigma_T/G +
        k(\sigma_T/G - M)]/\Delta\ell}{\sum_f P_f}

    (plus the noise's flux through the edges): :math:`dM/dt = \dot\sigma_T/G +
    k(\sigma_T/G - M)` exactly for the semi-discrete system, and the feedback `k`
    removes the drift of the time integrator. The strain is the second member of
    the state, ``FieldCollection([P, strain])`` (a uniform field), whose rate is
    :math:`\dot\gamma`: every py-pde solver records it.

    Args:
        model: the material
        drive: a shear rate, or a :mod:`~epply_pde.drives` object
        t_start: under a rate drive, the time at which the accumulated strain is
            zero (what :class:`~epply_pde.trackers.StressTracker` reports)
        feedback: the gain k of a stress drive (per model time, default
            :data:`FEEDBACK`)
    """

    check_implementation = False

    def __init__(
        self, model: EPPLY, drive=0.0, *, t_start: float = 0.0, feedback=FEEDBACK
    ):
        super().__init__()
        self.t_start = float(t_start)
        if not isinstance(model, EPPLY):
            msg = f"model must be an EPPLY instance, not {type(model).__name__}"
            raise TypeError(msg)
        k = float(feedback)
        if not (math.isfinite(k) and k >= 0):
            msg = f"feedback={feedback!r} must be a finite rate >= 0 (per model time)"
            raise ValueError(msg)
        self.model = model
        self.feedback = k
        self.drive = as_drive(drive)
        self.explicit_time_dependence = self.drive.kind != KIND_RATE

    def __repr__(self):
        return f"EPPLYPDE({self.model.describe()}, drive={self.drive})"

    def arrays(self, state: State):
        """Return (x, r, p0, dl) on the cells of `state`'s grid (computed once per
        grid: py-pde's numpy backend asks at every evaluation)."""
        cached = getattr(self, "_arrays", None)
        if cached is not None and cached[0] is state.grid:
            return cached[1]
        x, dl = cells(state.grid)
        self.model.check_rates(x, "on the grid")
        r, p0 = node_arrays(self.model, x, dl)  # (cell-averaged rates with noise)
        self._arrays = (state.grid, (x, r, p0, dl))
        return x, r, p0, dl

    def _rhs_args(self):
        d, m = self.drive, self.model
        return d.kind, d.params, m.alpha, m.modulus, self.feedback

    def evolution_rate(self, state: State, t: float = 0) -> State:
        """The right-hand side in plain numpy (the reference implementation); for a
        ``FieldCollection([P, strain])`` the strain's rate is the shear rate."""
        P_field = obs.distribution(state)
        _, r, p0, dl = self.arrays(P_field)
        P = P_field.data
        Y = np.sum(r * P) * dl
        out = -r * P + p0 * Y
        if self.model.alpha > 0:  # alpha Y P'', zero flux at the edges
            flux = np.concatenate([[0.0], np.diff(P), [0.0]])
            out += self.model.alpha * Y / dl**2 * np.diff(flux)
        gdot = self.shear_rate(state, t)
        if gdot != 0.0:
            faces = koren_faces(P, gdot)
            flux = np.concatenate([[0.0], faces, [0.0]]) * (gdot / dl)
            out -= np.diff(flux)
        rate = ScalarField(state.grid, out, label="evolution rate")
        if isinstance(state, FieldCollection):
            return FieldCollection([rate, ScalarField(state.grid, gdot)])
        return rate

    def shear_rate(self, state: State, t: float = 0) -> float:
        """The shear rate at time `t` (under a stress drive, the one that makes the
        stress follow its target, see the class docstring)."""
        d = self.drive
        if d.kind == KIND_STRESS:
            P = obs.distribution(state)
            x, r, p0, dl = self.arrays(P)
            _, params, alpha, G, k = self._rhs_args()
            data = np.ascontiguousarray(P.data, dtype=float)
            return float(_stress_rate(data, x, r, p0, dl, params, t, alpha, G, k)[0])
        return d.shear_rate(t)

    def make_evolution_rate(self, state: State, backend: BackendBase | str):
        """The compiled right-hand side (numba backend; py-pde >= 0.50 hook)."""
        if getattr(backend, "name", backend) != "numba":
            msg = f"EPPLYPDE compiles only for the numba backend, not {backend}"
            raise NotImplementedError(msg)
        x, r, p0, dl = self.arrays(obs.distribution(state))
        kind, params, alpha, G, k = self._rhs_args()

        if isinstance(state, FieldCollection):

            def pde_rhs(state_data: np.ndarray, t: float = 0.0) -> np.ndarray:
                """d/dt of the state data [P, strain] at time `t` (compiled)."""
                out = np.empty_like(state_data)
                g = _rhs(state_data[0], x, r, p0, dl, kind, params, t, out[0], alpha,
                         G, k)  # fmt: skip
                out[1, :] = g
                return out

            return pde_rhs

        def pde_rhs(state_data: np.ndarray, t: float = 0.0) -> np.ndarray:
            """dP/dt of the state data at time `t` (compiled)."""
            out = np.empty_like(state_data)
            _rhs(state_data, x, r, p0, dl, kind, params, t, out, alpha, G, k)
            return out

        return pde_rhs

    # ------------------------------------------------------------------ solving
    def solve(
        self,
        state: State,
        t_range: float | tuple[float, float],
        dt: float | None = None,
        tracker: TrackerCollectionDataType = "auto",
        *,
        solver: str | SolverBase = "epply",
        accuracy: str | Accuracy = "default",
        **kwargs,
    ):
        """Solve with any py-pde solver (see :meth:`pde.pdes.base.PDEBase.solve`).

        The default is the package's exact solver, ``solver="epply"``, with the step
        tolerance ``rtol`` of `accuracy` (1e-5 at ``"default"``). Without `dt`,
        py-pde's explicit solvers step adaptively (py-pde's default) and its
        fixed-step ones (``"implicit"``, ``"crank-nicolson"``, ...) take
        :meth:`stable_dt`.

        Under a stress drive `state` may be P alone: the strain is added (as
        ``FieldCollection([P, strain])``, what is solved, handed to trackers and
        returned), and P makes the elastic jump to the target stress at the start
        (an exact shift; the strain starts at it). Trackers see the state at the
        start after that jump.

        Every run measures the weight of P in the outer cells of the grid. Under
        the epply solver a grid P reaches is widened (the run starts again on it,
        with a :class:`GridEdgeWarning`) unless trackers of your own already
        recorded from the run; then the :class:`~epply_pde.DomainError` names the
        grid to use. Under py-pde's solvers (zero flux at the edges: the weight
        piles up there) a weight above `accuracy`'s ``rtol`` gives a
        :class:`GridEdgeWarning` naming the grid the run needs.
        """
        acc = resolve_accuracy(accuracy)
        name = solver if isinstance(solver, str) else getattr(solver, "name", "")
        t0, t1 = _time_range(t_range)
        state = self.prepared(state, t0)
        if name == "epply":
            kwargs.setdefault("rtol", acc.rtol)
            return self._solve_epply(state, t_range, dt, tracker, solver, kwargs)
        adaptive = kwargs.get("adaptive", name in EXPLICIT and dt is None)
        if dt is None and not adaptive and name != "scipy":
            dt = self.stable_dt(state, (t0, t1))
        trackers = TrackerCollection.from_data(tracker)
        watch = _edge_watch(t0, t1)
        trackers.trackers.append(watch)
        out = super().solve(state, t_range, dt, trackers, solver=solver, **kwargs)
        final = out[0] if isinstance(out, tuple) else out
        watch.handle(final, t1)
        self._report_edges(watch, final, (t0, t1), acc.rtol, name)
        return out

    def _solve_epply(self, state, t_range, dt, tracker, solver, kwargs):
        """The epply solver, widening a grid P reaches (see :meth:`solve`)."""
        trackers = TrackerCollection.from_data(tracker)
        for _ in range(WIDENINGS):
            try:
                out = super().solve(state, t_range, dt, trackers, solver=solver,
                                    **kwargs)  # fmt: skip
            except DomainError as err:
                bounds, n = self.grid_needed(state, t_range, side=err.side)
                here = _grid_text(state.grid)
                mine = [
                    t for t in trackers.trackers
                    if not isinstance(t, ProgressTracker | ConsistencyTracker)
                ]  # fmt: skip
                if mine:
                    msg = (
                        f"{err}; on {here} this run needs "
                        f"make_grid(({bounds[0]:.6g}, {bounds[1]:.6g}), {n}): solve "
                        "on that grid (the epply solver widens it itself only when "
                        "no tracker of yours records the run)"
                    )
                    err.args = (msg,)
                    raise
                warnings.warn(
                    f"P reached the {err.side} edge of {here}; solving again on "
                    f"make_grid(({bounds[0]:.6g}, {bounds[1]:.6g}), {n})",
                    GridEdgeWarning,
                    stacklevel=3,
                )
                state = _widened(state, bounds, n)
                trackers = TrackerCollection.from_data(tracker)
                continue
            final = out[0] if isinstance(out, tuple) else out
            self.diagnostics["edge_weight"] = obs.edge_weights(final)
            return out
        msg = f"the grid could not be widened enough in {WIDENINGS} tries"
        raise RuntimeError(msg)

    def prepared(self, state: State, t_start: float = 0.0) -> State:
        """The state as this PDE solves it from `t_start`: under a stress drive
        ``FieldCollection([P, strain])`` with P shifted exactly onto the target
        stress (the elastic jump, added to the strain); else `state` itself.

        Raises:
            TypeError: for a state that is neither P nor ``[P, strain]``
        """
        if isinstance(state, FieldCollection):
            if len(state) != 2 or not all(isinstance(f, ScalarField) for f in state):
                msg = (
                    f"a state of {len(state)} fields: give P (a ScalarField) or "
                    "FieldCollection([P, strain])"
                )
                raise TypeError(msg)
        elif not isinstance(state, ScalarField):
            msg = f"state must be P (a ScalarField), not {type(state).__name__}"
            raise TypeError(msg)
        if not self.drive.stress_controlled:
            return state
        P = obs.distribution(state).copy(label="P")
        strain = obs.strain(state) if isinstance(state, FieldCollection) else 0.0
        target = self.drive.target(t_start)[0]
        mass = obs.mass(P)
        delta = (target - obs.stress(P, self.model)) / (self.model.modulus * mass)
        if delta != 0.0:
            lat = lattice_from_field(P)
            lat.shift(delta)
            P.data[:] = lat.values_on(float(P.grid.cell_coords[0, 0]))
            strain += delta
        return FieldCollection([P, ScalarField(P.grid, strain, label="strain")])

    def stable_dt(self, state: State, t_range: float | tuple[float, float]) -> float:
        """The fixed step py-pde's fixed-step solvers take by default:
        :data:`DT_SAFETY` / (the largest loss rate of a cell), with the loss rate
        r + 2|gdot|/dl + 2 alpha Y/dl^2 (decay, Koren-limited advection, noise) at
        the fastest shear rate the run is expected to reach."""
        P = obs.distribution(state)
        _, r, _, dl = self.arrays(P)
        t0, t1 = _time_range(t_range)
        gdot = self._rate_bound(state, t0, t1)
        Y = obs.yield_rate(P, self.model)
        if self.model.alpha > 0 and gdot > 0:
            from .steady import steady_state

            Y = max(Y, steady_state(self.model, gdot, rtol=1e-6).yield_rate)
        loss = float(r.max()) + 2 * gdot / dl + 2 * self.model.alpha * 2 * Y / dl**2
        return DT_SAFETY / loss

    def _rate_bound(self, state, t0: float, t1: float) -> float:
        """The largest |shear rate| expected in [t0, t1]."""
        d = self.drive
        if d.kind == KIND_RATE:
            return abs(d.rate)
        if d.kind == KIND_OSCILLATION:
            return d.amplitude * d.omega
        from .grid import steady_rate

        lo, hi, speed = _target_range(d, t0, t1)
        flow = max(abs(steady_rate(self.model, s)) for s in {lo, hi})
        now = abs(self.shear_rate(self.prepared(state, t0), t0))
        return max(flow, now) + speed / self.model.modulus

    def grid_needed(
        self,
        state: State,
        t_range: float | tuple[float, float],
        side: str | None = None,
    ) -> tuple[tuple[float, float], int]:
        """The grid this run needs, at the resolution of `state`'s grid:
        ((lo, hi), cells). It holds where P goes (:class:`~epply_pde.grid.Reach`,
        as for a protocol) and the present grid; `side` ("lower" or "upper", where
        P was seen at the edge) is doubled if that does not widen it there."""
        from .grid import Reach, scene_grid

        P = obs.distribution(state)
        x, dl = cells(P.grid)
        t0, t1 = _time_range(t_range)
        m = self.model
        reach = Reach.start(m, (x, P.data, obs.stress(P, m)))
        d, T = self.drive, t1 - t0
        if d.kind == KIND_RATE and d.rate != 0:
            reach = reach.sheared(d.rate, d.rate * T)
        elif d.kind == KIND_OSCILLATION:
            reach = reach.oscillated(d.amplitude, d.omega)
        elif d.kind == KIND_STRESS:
            lo, hi, _ = _target_range(d, t0, t1)
            for s in sorted({lo, hi}, reverse=True):
                reach = reach.creep(s, T)
        (glo, ghi), = scene_grid(m, reach=reach).axes_bounds  # fmt: skip
        (a, b), = P.grid.axes_bounds  # fmt: skip
        lo, hi = min(glo, a), max(ghi, b)
        if side == "lower" and lo >= a:
            lo = a - (b - a)
        if side == "upper" and hi <= b:
            hi = b + (b - a)
        n = int(math.ceil((hi - lo) / dl - 1e-9))
        lo = a - dl * math.ceil((a - lo) / dl - 1e-9)  # aligned with the cells
        return (float(lo), float(lo + n * dl)), n

    def _report_edges(self, watch, final, t_range, tol: float, solver: str) -> None:
        """Warn if the weight at the edges exceeded `tol` during the run."""
        self.diagnostics["edge_weight"] = (watch.lower, watch.upper)
        if max(watch.lower, watch.upper) <= tol:
            return
        side = "lower" if watch.lower >= watch.upper else "upper"
        weight = max(watch.lower, watch.upper)
        bounds, n = self.grid_needed(final, t_range, side=side)
        msg = (
            f"weight {weight:.2g} of P reached the {side} edge of "
            f"{_grid_text(final.grid)} under solver {solver!r} (more than the "
            f"accuracy asked for, {tol:g}): the edge holds it, so stress and strain "
            f"are off; this run needs make_grid(({bounds[0]:.6g}, {bounds[1]:.6g}), "
            f"{n}), or use solver='epply', which widens the grid itself"
        )
        warnings.warn(msg, GridEdgeWarning, stacklevel=3)


def _target_range(drive, t0: float, t1: float) -> tuple[float, float, float]:
    """(lowest, highest) target stress of a stress drive over [t0, t1], and the
    largest |d sigma_T / dt| there."""
    c0, c1, a, w, _ = drive.params
    ends = [drive.target(t)[0] for t in (t0, t1)]
    lo, hi = min(ends), max(ends)
    if a > 0:  # the oscillation's extremes, about the (ramped) mean
        means = [c0 + c1 * t for t in (t0, t1)]
        lo, hi = min(lo, min(means) - a), max(hi, max(means) + a)
    return lo, hi, abs(c1) + abs(a * w)


def _edge_watch(t0: float, t1: float):
    from .trackers import EdgeTracker

    return EdgeTracker(interrupts=max(t1 - t0, 1e-300) / EDGE_SAMPLES)


def _grid_text(grid) -> str:
    (a, b), = grid.axes_bounds  # fmt: skip
    return f"the grid ({a:.6g}, {b:.6g}) of {grid.shape[0]} cells"


def _widened(state, bounds, n: int):
    """`state` on the wider grid `bounds` of `n` cells (same spacing, zero P)."""
    from .steady import make_grid

    grid = make_grid(bounds, n)
    P = obs.distribution(state)
    x = grid.cell_coords[:, 0]
    i = int(round((float(P.grid.cell_coords[0, 0]) - float(x[0])) / (x[1] - x[0])))
    data = np.zeros(n)
    data[i : i + P.data.shape[0]] = P.data
    wide = ScalarField(grid, data, label="P")
    if isinstance(state, FieldCollection):
        strain = ScalarField(grid, obs.strain(state), label="strain")
        return FieldCollection([wide, strain])
    return wide

"""The EP-PLY equation as a py-pde :class:`~pde.pdes.base.PDEBase`.

This is the lab-frame, method-of-lines form that any py-pde solver can integrate. The
package's own solvers (:mod:`epply_pde.solvers`) take the same object but advect
exactly, in the frame that moves with the material.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from pde import ScalarField
from pde.pdes.base import PDEBase

from .drives import KIND_OSCILLATION, KIND_STRESS, as_drive, control_law
from .engine.kernels import relabel, subcell
from .engine.lattice import cells
from .engine.stepper import node_arrays
from .model import EPPLY
from .solvers import EPPLYSolver as _EPPLYSolver  # noqa: F401 (registers "epply")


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
def _rhs(P, x, r, p0, dl, kind, params, t, out, alpha):  # pragma: no cover
    """Evaluate dP/dt into `out`; return the shear rate used."""
    n = P.shape[0]
    Y, held = control_law(P, r, p0, x[0], dl)
    if kind == KIND_STRESS:
        # the exact discrete control law of the finite-volume form: advection moves
        # the first moment by gdot * dl * sum(face values) (on the upwind side), not
        # by gdot * sum(P) * dl as on the lattice, so rescale the lattice's rate;
        # the noise moves it by alpha Y (P_0 - P_{n-1}) (zero for decayed edges)
        mass = 0.0
        for i in range(n):
            mass += P[i]
        faces = _koren_faces(P, 1.0 if held >= 0 else -1.0)
        num = held * mass
        if alpha > 0.0:
            num -= alpha * Y * (P[0] - P[n - 1]) / dl
        gdot = num / faces.sum()
    elif kind == KIND_OSCILLATION:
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
    to round-off. Under :class:`~epply_pde.drives.HoldStress` the rate is the exact
    discrete control law, so :math:`d\sigma/dt = 0` for the semi-discrete system; the
    post-step hook removes the drift of the time integrator by a moment-exact shift.

    Args:
        model: the material
        drive: a shear rate, or a :mod:`~epply_pde.drives` object
        t_start: the time at which the accumulated strain is zero (the post-step
            hook integrates the strain from there)
    """

    check_implementation = False

    def __init__(self, model: EPPLY, drive=0.0, *, t_start: float = 0.0):
        super().__init__()
        self.t_start = float(t_start)
        if not isinstance(model, EPPLY):
            msg = f"model must be an EPPLY instance, not {type(model).__name__}"
            raise TypeError(msg)
        self.model = model
        self.drive = as_drive(drive)
        self.explicit_time_dependence = self.drive.kind == KIND_OSCILLATION

    def __repr__(self):
        return f"EPPLYPDE({self.model.describe()}, drive={self.drive})"

    def arrays(self, state: ScalarField):
        """Return (x, r, p0, dl) on the cells of `state`'s grid."""
        x, dl = cells(state.grid)
        if state.grid is not getattr(self, "_checked_grid", None):
            self.model.check_rates(x, "on the grid")
            self._checked_grid = state.grid
        r, p0 = node_arrays(self.model, x, dl)  # (cell-averaged rates with noise)
        return x, r, p0, dl

    def evolution_rate(self, state: ScalarField, t: float = 0) -> ScalarField:
        """The right-hand side in plain numpy (the reference implementation)."""
        _, r, p0, dl = self.arrays(state)
        P = state.data
        Y = np.sum(r * P) * dl
        out = -r * P + p0 * Y
        if self.model.alpha > 0:  # alpha Y P'', zero flux at the edges
            flux = np.concatenate([[0.0], np.diff(P), [0.0]])
            out += self.model.alpha * Y / dl**2 * np.diff(flux)
        gdot = self.shear_rate(state, t)
        if gdot != 0.0:
            faces = _koren_faces.py_func(P, gdot)
            flux = np.concatenate([[0.0], faces, [0.0]]) * (gdot / dl)
            out -= np.diff(flux)
        return ScalarField(state.grid, out, label="evolution rate")

    def shear_rate(self, state: ScalarField, t: float = 0) -> float:
        """The shear rate at time `t` (from the control law under a stress hold)."""
        d = self.drive
        if d.kind == KIND_STRESS:
            x, r, p0, dl = self.arrays(state)
            out = np.empty_like(state.data)
            return _rhs.py_func(
                state.data, x, r, p0, dl, d.kind, d.params, t, out, self.model.alpha
            )
        return d.shear_rate(t)

    def make_evolution_rate(self, state: ScalarField, backend):
        """The compiled right-hand side (numba backend; py-pde >= 0.50 hook)."""
        if getattr(backend, "name", backend) != "numba":
            msg = f"EPPLYPDE compiles only for the numba backend, not {backend}"
            raise NotImplementedError(msg)
        x, r, p0, dl = self.arrays(state)
        kind, params = self.drive.kind, self.drive.params
        alpha = self.model.alpha

        def pde_rhs(state_data, t=0.0):
            out = np.empty_like(state_data)
            _rhs(state_data, x, r, p0, dl, kind, params, t, out, alpha)
            return out

        return pde_rhs

    # py-pde solvers that never call the post-step hook, which integrates the
    # strain and removes the drift of a stress hold
    NO_HOOK_SOLVERS = ("scipy",)
    HOLD_TOL = 1e-9  # relative mismatch of the start and the held stress allowed

    def solve(self, state, t_range, dt=None, tracker="auto", *, solver="euler", **kw):
        """Solve with any py-pde solver (see :meth:`pde.pdes.base.PDEBase.solve`).

        A stress hold needs the post-step hook, which records the strain and keeps
        the stress on the target; solvers that skip it (``"scipy"``) are refused,
        naming the ones that work.
        """
        if self.drive.stress_controlled:
            name = solver if isinstance(solver, str) else getattr(solver, "name", "")
            if name in self.NO_HOOK_SOLVERS:
                msg = (
                    f"solver {name!r} does not call the post-step hook, so under "
                    "HoldStress it would record no strain and let the stress drift; "
                    "use solver='epply' (exact), or 'explicit', 'runge-kutta', "
                    "'implicit' or 'crank-nicolson'"
                )
                raise ValueError(msg)
        return super().solve(state, t_range, dt, tracker, solver=solver, **kw)

    def make_post_step_hook(self, state: ScalarField, backend="numpy"):
        """Accumulate the strain, and correct stress drift under a stress hold.

        The hook data is ``[strain, t_previous, rate_previous]``; trackers read the
        strain from ``info["solver"]["post_step_data"]``. The drift of a stress hold
        (the time integrator's error; the control law itself holds the stress
        exactly) is removed by shifting P by the strain that restores the target:
        whole cells by relabelling, the rest by linear interpolation, which keeps
        P >= 0 and the mass and the stress exact.

        Raises:
            ValueError: under HoldStress, if `state` is not at the held stress (the
                jump to it must be exact: use solver='epply' or shift P first)
        """
        x, r, p0, dl = self.arrays(state)
        kind, params = self.drive.kind, self.drive.params
        target = params[0] / self.model.modulus
        alpha = self.model.alpha
        compiled = getattr(backend, "name", backend) == "numba"
        rhs = _rhs if compiled else _rhs.py_func
        if kind == KIND_STRESS:
            P = state.data
            now = float((x * P).sum() / P.sum())
            if abs(now - target) > self.HOLD_TOL * max(abs(target), self.model.l_y):
                msg = (
                    f"the state's stress is {now * self.model.modulus:.6g}, not the "
                    f"held {params[0]:.6g}: a py-pde solver cannot jump there "
                    "exactly; use solver='epply' (it makes the elastic jump), or a "
                    "protocol step Hold(...)"
                )
                raise ValueError(msg)

        def post_step_hook(state_data, t, post_step_data):
            scratch = np.empty(state_data.shape[0])
            gdot = rhs(state_data, x, r, p0, dl, kind, params, t, scratch, alpha)
            strain = post_step_data[0]
            strain += 0.5 * (gdot + post_step_data[2]) * (t - post_step_data[1])
            if kind == KIND_STRESS:
                delta = target - (x * state_data).sum() / state_data.sum()
                rest = relabel(state_data, x[0] + delta, x[0], dl) - x[0]
                subcell(state_data.copy(), rest / dl, state_data)
                strain += delta
            post_step_data[0] = strain
            post_step_data[1] = t
            post_step_data[2] = gdot
            return state_data, post_step_data

        gdot0 = self.shear_rate(state, self.t_start)
        return post_step_hook, np.array([0.0, self.t_start, gdot0])

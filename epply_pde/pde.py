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

from .drives import KIND_OSCILLATION, KIND_STRESS, as_drive
from .model import EPPLY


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
def _rhs(P, x, r, p0, dl, kind, params, t, out):  # pragma: no cover - compiled
    """Evaluate dP/dt into `out`; return the shear rate used."""
    n = P.shape[0]
    Y = 0.0
    for i in range(n):
        Y += r[i] * P[i]
    Y *= dl
    if kind == KIND_STRESS:
        mass = 0.0
        num = 0.0
        for i in range(n):
            mass += P[i]
            num += x[i] * (r[i] * P[i] * dl - Y * p0[i] * dl)
        # rate from the exact discrete control law: advection moves the first moment
        # by gdot * dl * sum(face values), which depends on the upwind side
        fp = _koren_faces(P, 1.0)
        fm = _koren_faces(P, -1.0)
        gdot = num / (dl * fp.sum()) if num >= 0 else num / (dl * fm.sum())
    elif kind == KIND_OSCILLATION:
        gdot = params[0] * params[1] * math.cos(params[1] * t + params[2])
    else:
        gdot = params[0]
    for i in range(n):
        out[i] = -r[i] * P[i] + p0[i] * Y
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
        \partial_t P + \dot\gamma(t)\,\partial_\ell P = -r(\ell)P + P_0(\ell)Y(t),
        \qquad Y(t) = \int r P\,d\ell,

    with the stress :math:`\sigma = G\int\ell P\,d\ell`. The terms are, left to right,
    elastic loading, plastic yielding and non-local rebirth.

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
        grid = state.grid
        if grid.dim != 1:
            msg = f"EP-PLY lives on a 1D grid; got a {grid.dim}D grid"
            raise ValueError(msg)
        x = grid.cell_coords[:, 0]
        dl = float(grid.discretization[0])
        return x, self.model.rate(x), self.model.post_hop_on(x, dl), dl

    def evolution_rate(self, state: ScalarField, t: float = 0) -> ScalarField:
        """The right-hand side in plain numpy (the reference implementation)."""
        _, r, p0, dl = self.arrays(state)
        P = state.data
        Y = np.sum(r * P) * dl
        out = -r * P + p0 * Y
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
            return _rhs.py_func(state.data, x, r, p0, dl, d.kind, d.params, t, out)
        return d.shear_rate(t)

    def make_evolution_rate(self, state: ScalarField, backend):
        """The compiled right-hand side (numba backend; py-pde >= 0.50 hook)."""
        if getattr(backend, "name", backend) != "numba":
            msg = f"EPPLYPDE compiles only for the numba backend, not {backend}"
            raise NotImplementedError(msg)
        x, r, p0, dl = self.arrays(state)
        kind, params = self.drive.kind, self.drive.params

        def pde_rhs(state_data, t=0.0):
            out = np.empty_like(state_data)
            _rhs(state_data, x, r, p0, dl, kind, params, t, out)
            return out

        return pde_rhs

    def make_post_step_hook(self, state: ScalarField, backend="numpy"):
        """Accumulate the strain, and correct stress drift under a stress hold.

        The hook data is ``[strain, t_previous, rate_previous]``; trackers read the
        strain from ``info["solver"]["post_step_data"]``.
        """
        x, r, p0, dl = self.arrays(state)
        kind, params = self.drive.kind, self.drive.params
        target = params[0] / self.model.modulus
        compiled = getattr(backend, "name", backend) == "numba"
        rhs = _rhs if compiled else _rhs.py_func

        def post_step_hook(state_data, t, post_step_data):
            scratch = np.empty(state_data.shape[0])
            gdot = rhs(state_data, x, r, p0, dl, kind, params, t, scratch)
            strain = post_step_data[0]
            strain += 0.5 * (gdot + post_step_data[2]) * (t - post_step_data[1])
            if kind == KIND_STRESS:
                mass = state_data.sum() * dl
                delta = target - (x * state_data).sum() * dl / mass
                # shift by delta with central differences: exact in mass and stress
                n = state_data.shape[0]
                grad = np.empty(n)
                grad[0] = state_data[1] / (2 * dl)
                grad[n - 1] = -state_data[n - 2] / (2 * dl)
                grad[1 : n - 1] = (state_data[2:] - state_data[: n - 2]) / (2 * dl)
                state_data -= delta * grad
                strain += delta
            post_step_data[0] = strain
            post_step_data[1] = t
            post_step_data[2] = gdot
            return state_data, post_step_data

        gdot0 = self.shear_rate(state, self.t_start)
        return post_step_hook, np.array([0.0, self.t_start, gdot0])

"""The stepper: advance a :class:`~.lattice.Lattice` under one drive of a model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..drives import KIND_OSCILLATION, KIND_RATE, KIND_STRESS
from ..drives import stress_target as _stress_target
from ..model import EPPLY
from ..wells.table import Analytic, Tabulated, has_analytic_form
from . import kernels as K
from . import vectorised
from .lattice import Lattice
from .loops import PATH_REACH, moving_loop, relax_loop
from .vectorised import (
    collocation_step,
    control_law,
    fitted_decay,
    negative,
    simpson_decays,
)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..drives import Oscillation, ShearRate, _StressDrive

# the numpy loop runs the numpy twins of the array kernels (.vectorised) and the
# Python source of the scalar ones: a short run compiles nothing
corrected_path = K.corrected_path.py_func
next_crossing = K.next_crossing.py_func
noise_factor = K.noise_factor.py_func
path = K.path.py_func
step_factor = K.step_factor.py_func
stress_target = _stress_target.py_func

ACTIVE = 1e-30  # cells below this fraction of the largest P (and P0) are inactive
ORDER = {"relax": 4, "shear": 4, "hold": 3, "oscillation": 3, "noise": 2}
"""Measured global orders in the step size (``tests/test_pde.py::test_engine_order``):
exponential collocation is fourth order when the node paths are known exactly
(relaxation, constant shear); the predicted path of a stress hold and the
quadrature of the decay along an oscillating path make those third order. With
mechanical noise (alpha > 0) every drive takes the extrapolated Euler step
(:func:`.kernels.noise_step`), second order (measured 1.9-2.0 on a smooth
well and Gaussian rebirth; 1.6-1.9 for HL, whose rebirth at 0 is a kink)."""
INTERPRETED_STEPS = 1000
"""A step runs its first steps in the numpy loop, the rest compiled (see
:mod:`.loops` for why both exist and what they share): at most this many, and
at most INTERPRETED_WORK node-steps (a large lattice hands over sooner); none
once the compiled loop has run in this process."""
INTERPRETED_WORK = 1_000_000
"""~2.5 s of the numpy loop (~2.5 us per node and step, against ~1.5 compiled, on
900 cells), the order of what the compiled loop costs a fresh process before
its first step: ~1 s to load it from numba's cache, 3-5 s to compile it."""


def _interpreted(loop, nodes: int) -> int:
    """How many steps of a run on `nodes` nodes the numpy loop takes before the
    compiled `loop` does: none once that loop has run in this process."""
    if loop.signatures:
        return 0
    return min(INTERPRETED_STEPS, INTERPRETED_WORK // max(nodes, 1))


def node_arrays(model: EPPLY, x: np.ndarray, dl: float):
    """Rates and P0 (normalised on the nodes) at positions `x`.

    With noise P is a density on the lattice, so each node's rate is its cell's
    average (a jump of r inside a cell is then seen where it is: at rest a
    sub-cell shift of the lattice leaves the well symmetric to O(dl^2)); without
    noise each node is a material element and decays at the rate at its point.
    """
    r = cell_rates(model, x, dl) if model.alpha > 0 else model.rate(x)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = model.post_hop_on(x, dl)
    if not np.all(np.isfinite(q)):  # nodes where P0 underflows: the step fails
        q = np.zeros_like(q)
    return r, q


def cell_rates(model: EPPLY, x: ArrayLike, dl: float) -> np.ndarray:
    """The rate averaged over the cells [x - dl/2, x + dl/2] (exact integrals)."""
    x = np.asarray(x, float)
    return model.rate_integral(x - 0.5 * dl, x + 0.5 * dl) / dl


TABLE_MARGIN = 0.25
"""A plugin well's table reaches this fraction of the lattice's width (and 8
cells) beyond it on each side: past every node's path in a step."""


def kernel_model(model: EPPLY, lat: Lattice) -> EPPLY:
    """The model the engine's loops run on `lat`: `model` itself for a built-in
    well; for a plugin well, its analytic form if it gives one
    (:class:`~epply_pde.wells.table.Analytic`), else the well tabulated once over
    the strains the lattice and its steps reach
    (:class:`~epply_pde.wells.table.Tabulated`): either runs the compiled kernels
    and loops of the built-in wells."""
    if model.well.kernel_id is not None:
        return model
    if has_analytic_form(type(model.well)):
        return dataclasses.replace(model, well=Analytic(model.well))
    n, dl = len(lat.P), lat.dl
    margin = TABLE_MARGIN * n * dl + 8 * dl
    lo, hi = lat.anchor - dl - margin, lat.anchor + n * dl + margin
    well = Tabulated(model.well, lo / model.l_y, hi / model.l_y)
    return dataclasses.replace(model, well=well)


def yield_rate(model: EPPLY, lat: Lattice) -> float:
    """The yield rate Y = sum(r P) dl of the lattice's state (noise: cell rates)."""
    r = node_arrays(model, lat.x, lat.dl)[0] if model.alpha > 0 else model.rate(lat.x)
    return float((r * lat.P).sum() * lat.dl)


def stress(model: EPPLY, lat: Lattice) -> float:
    """The stress G sum(x P) dl of the lattice's state."""
    return float(model.modulus * (lat.x * lat.P).sum() * lat.dl)


def observables(
    model: EPPLY, drive: ShearRate | Oscillation | _StressDrive, lat: Lattice
) -> dict[str, float]:
    """time, strain, stress, shear rate, yield rate and mass of a state under a
    drive (the shear rate of a stress hold from the control law)."""
    x, P, dl = lat.x, lat.P, lat.dl
    r, q = node_arrays(model, x, dl)
    Y, held = control_law(P, r, q, lat.x0, dl)
    if drive.kind == KIND_STRESS:  # holding, plus the elastic rate of the target
        rate = held + stress_target(drive.params, lat.t)[1] / model.modulus
    else:  # a rate or strain drive: its own rate
        rate = drive.shear_rate(lat.t)  # type: ignore[union-attr]
    return {
        "time": lat.t,
        "strain": lat.strain,
        "stress": float(model.modulus * (x * P).sum() * dl),
        "shear_rate": float(rate),
        "yield_rate": float(Y),
        "mass": float(P.sum() * dl),
    }


def hold_rate(model: EPPLY, lat: Lattice) -> float:
    """The shear rate the exact control law gives the lattice's state."""
    r, q = node_arrays(model, lat.x, lat.dl)
    return float(control_law(lat.P, r, q, lat.x0, lat.dl)[1])


@dataclasses.dataclass
class Controls:
    """Tolerances of the engine.

    Attributes:
        rtol: the tolerance on the L1 error of P per step (P has unit mass)
        h_max: the largest step
        h_first: the first trial step
        fit_yield: under shear across the jumps of r (the top hat, alpha = 0),
            interpolate the yield rate with its fitted decay factored out
            (:func:`.kernels.fitted_decay`), so a step runs from one node crossing
            to the next; False interpolates the yield rate itself (the old way)
    """

    rtol: float = 1e-6
    h_max: float = math.inf
    h_first: float = 1e-9
    fit_yield: bool = True


class Engine:
    """Advance a :class:`Lattice` under one drive of a model.

    Args:
        model: the material
        drive: the drive (rate, oscillation or stress hold)
        controls: the tolerances
    """

    def __init__(self, model: EPPLY, drive, controls: Controls | None = None):
        self.model = model
        self.drive = drive
        self.controls = controls or Controls()
        self.h = self.controls.h_first
        self.steps = 0
        self.rejected = 0
        self._rate_prev: float | None = None
        self._h_prev = 0.0
        # True: the compiled loop once `interpreted_steps` steps are done (None:
        # INTERPRETED_STEPS, or INTERPRETED_WORK node-steps if that comes sooner);
        # False: the numpy reference loop throughout
        self.compiled = True
        self.interpreted_steps = None
        # (t, rate): from time t on the state is stationary and the strain grows
        # at `rate` (see :meth:`advance`); None: time-step throughout
        self.settled: tuple[float, float] | None = None
        self._run = model  # what the loops run: a plugin well as its table
        self._run_key: tuple[float, int, float] | None = None

    def _jumps(self, dl: float) -> np.ndarray:
        """Where a node's rate has a kink: the jumps of r (with noise, where a
        cell edge, half a cell from its node, crosses one), and 0 for rebirth
        exactly at 0 (the split delta moves to the next pair of nodes there)."""
        m = self.model
        jumps = [j * m.l_y for j in m.well.jumps]
        if m.alpha > 0:
            jumps = [j + 0.5 * dl for j in jumps]
        if m.l0 == 0:
            jumps.append(0.0)
        return np.array(sorted(set(jumps)), float)

    def observables(self, lat: Lattice) -> dict[str, float]:
        """time, strain, stress, shear rate, yield rate and mass of the state."""
        out = observables(self._run, self.drive, lat)
        if self.settled is not None and lat.t >= self.settled[0]:
            out["shear_rate"] = float(self.settled[1])  # the steady rate, exactly
        return out

    def advance(self, lat: Lattice, t_end: float) -> None:
        """Advance `lat` in place to `t_end`.

        Once the time reaches ``settled[0]`` (when set) the state is stationary:
        P stays, and the strain grows at the steady rate ``settled[1]``, exactly
        (the caller vouches for it, e.g. :func:`epply_pde.protocols.long.settle_time`).
        """
        if t_end <= lat.t:
            return
        if self.settled is not None:
            t_s, rate = self.settled
            if lat.t < t_s < t_end:
                self.advance(lat, t_s)
            if lat.t >= t_s:
                lat.strain += rate * (t_end - lat.t)
                lat.t = t_end
                return
        d = self.drive
        key = (lat.anchor, len(lat.P), lat.dl)
        if key != self._run_key:  # the lattice a table was made for
            self._run, self._run_key = kernel_model(self.model, lat), key
        if d.kind == KIND_RATE and d.rate == 0.0:
            self._relax(lat, t_end)
        elif self.compiled:
            first = self.interpreted_steps
            if first is None:
                first = _interpreted(moving_loop, len(lat.P))
            if self.steps < first:
                self._moving(lat, t_end, max_steps=first)
            if lat.t < t_end:
                self._moving_compiled(lat, t_end)
        else:
            self._moving(lat, t_end)
        lat.check_edges()

    def _moving_compiled(self, lat: Lattice, t_end: float) -> None:
        m, d, ctl = self._run, self.drive, self.controls
        h_prev = self._h_prev
        rate_prev = self._rate_prev if self._rate_prev is not None else 0.0
        out = moving_loop(
            lat.P, lat.x0, lat.anchor, lat.dl, lat.strain, lat.t, t_end, self.h,
            ctl.rtol, ctl.h_max, d.kind, d.params, m.well.kernel_id, m.well.params,
            m.l_y, m.l0, m.modulus, rate_prev, h_prev, self._jumps(lat.dl), m.alpha,
            *(m.well.kernels if isinstance(m.well, Analytic) else (0, 0)),
            ctl.fit_yield,
        )  # fmt: skip
        x0, strain, t, h, steps, rej, status, rate_prev, h_prev = out
        lat.x0, lat.strain, lat.t = x0, strain, t
        self.h, self._rate_prev, self._h_prev = h, rate_prev, h_prev
        self.steps += steps
        self.rejected += rej
        if status == 3:
            msg = "the step size underflowed; the state is not resolvable"
            raise FloatingPointError(msg)
        if status in (1, 2):
            lat.check_edges()

    def _relax(self, lat: Lattice, t_end: float) -> None:
        r, q = node_arrays(self._run, lat.x, lat.dl)
        dl = lat.dl
        P = lat.P.copy()
        # at zero rate nothing moves: cells holding neither P nor reborn mass stay
        # (numerically) empty, so the loop runs over the active window only; noise
        # spreads P, so it runs over every cell
        alpha = self.model.alpha
        live = np.nonzero((P > ACTIVE * P.max()) | (q > ACTIVE * q.max()))[0]
        lo, hi = (live[0], live[-1] + 1) if live.size and not alpha else (0, len(P))
        window = P[lo:hi]
        Y = float((r[lo:hi] * window).sum() * dl)
        ctl = self.controls
        t, h, steps, rej = lat.t, self.h, 0, 0
        first = self.interpreted_steps  # (None: the numpy loop until it is compiled)
        if first is None:
            first = _interpreted(relax_loop, hi - lo)
        first = 0 if alpha else first - self.steps
        if first > 0:
            t, h, Y, steps, rej = vectorised.relax(
                window, r[lo:hi], q[lo:hi], Y, t, t_end, h, ctl.rtol, ctl.h_max, dl,
                first,
            )  # fmt: skip
        if t < t_end:
            _, h, _, more, rej_more = relax_loop(
                window, r[lo:hi], q[lo:hi], Y, t, t_end, h, ctl.rtol, ctl.h_max, dl,
                alpha,
            )  # fmt: skip
            steps, rej = steps + more, rej + rej_more
        lat.P = P
        lat.t = t_end
        self.h = h
        self.steps += steps
        self.rejected += rej

    def _moving(self, lat: Lattice, t_end: float, max_steps=math.inf) -> None:
        """The numpy loop: to `t_end`, or until this engine has taken `max_steps`.

        The same step as :func:`.loops.moving_loop`, vectorised; the rates come
        from the well's numpy methods (plugin wells have nothing else)."""
        model, d, ctl = self._run, self.drive, self.controls
        dl = lat.dl
        n = len(lat.P)
        out = np.empty(n)
        lamh, lam1 = np.empty(n), np.empty(n)
        h_prev = self._h_prev
        rate_prev = self._rate_prev if self._rate_prev is not None else 0.0
        G = model.modulus
        jumps = self._jumps(dl)
        crossing = d.kind == KIND_RATE and jumps.size and d.rate != 0.0
        side = 1e-10 * dl * math.copysign(1.0, d.rate) if crossing else 0.0
        alpha = model.alpha
        scale = model.l0 if model.l0 > 0 else model.l_y  # judges a hold's path
        fitted = ctl.fit_yield and crossing and not alpha
        kappa = None  # the plain step unless fitted (compiles less)
        while lat.t < t_end and self.steps < max_steps:
            x = lat.x
            r0, q0 = node_arrays(model, x + side, dl)
            Y0, rate0 = control_law(lat.P, r0, q0, lat.x0, dl)
            if d.kind == KIND_STRESS:  # a moving target adds its elastic rate
                rate0 += stress_target(d.params, lat.t)[1] / G
            if fitted:
                kappa = fitted_decay(lat.P, r0, q0, dl)
            h, last = self._step_size(lat, t_end, jumps if crossing else None)
            slope = (rate0 - rate_prev) / h_prev if h_prev > 0 else 0.0
            dh, d1 = path(d.kind, d.params, lat.t, h, rate0, slope)
            for _ in range(2 if d.kind == KIND_STRESS else 1):
                if not abs(d1) < PATH_REACH * n * dl:  # leaves the lattice, or nan
                    err = math.inf
                    break
                xh, x1 = x + dh, x + d1
                rh, qh = node_arrays(model, xh, dl)
                r1, q1 = node_arrays(model, x1 - side, dl)
                if d.kind == KIND_RATE and d1 != 0.0 and not alpha:
                    lamh = h * model.rate_integral(x, xh) / (2 * dh)
                    lam1 = h * model.rate_integral(x, x1) / d1
                else:
                    simpson_decays(h, r0, rh, r1, lamh, lam1)
                if alpha > 0:
                    _, _, err = K.noise_step(
                        lat.P, r0, rh, r1, q0, qh, q1, lamh, lam1, Y0, h, alpha, dl,
                        out,
                    )  # fmt: skip
                else:
                    _, _, err = collocation_step(
                        lat.P, r0, rh, r1, q0, qh, q1, lamh, lam1, Y0, h, dl, out,
                        kappa,
                    )  # fmt: skip
                if d.kind != KIND_STRESS or err == math.inf:
                    break
                # correct the path with the end rate the collocation solution implies
                g1 = control_law(out, r1, q1, lat.x0 + d1, dl)[1]
                g1 += stress_target(d.params, lat.t + h)[1] / G
                new_dh, new_d1 = corrected_path(h, rate0, g1)
                err = max(err, abs(new_d1 - d1) / scale)
                dh, d1 = new_dh, new_d1
            neg = negative(out)
            if not err <= ctl.rtol or neg:  # (a nan error is a rejection too)
                self._reject(h, err, neg)
                continue
            self._accept(lat, out, t_end if last else lat.t + h, d1)
            rate_prev, h_prev = rate0, h
            self.steps += 1
            factor = noise_factor if alpha > 0 else step_factor
            self.h = h * factor(err, ctl.rtol)
            lat.check_edges()
        self._rate_prev, self._h_prev = rate_prev, h_prev

    def _step_size(
        self, lat: Lattice, t_end: float, jumps: np.ndarray | None
    ) -> tuple[float, bool]:
        """(h, whether the step ends at `t_end`) of the numpy loop's next trial:
        the controller's h, at most 1/16 of a period of an oscillating drive, and
        ending on the next crossing of a jump of r (`jumps`, under shear)."""
        d, ctl = self.drive, self.controls
        h = min(self.h, ctl.h_max, t_end - lat.t)
        if d.kind == KIND_OSCILLATION:
            h = min(h, 2 * math.pi / (16 * d.omega))
        elif d.kind == KIND_STRESS and len(d.params) > 4 and d.params[3] > 0:
            h = min(h, 2 * math.pi / (16 * d.params[3]))
        last = lat.t + h >= t_end
        if last:
            h = t_end - lat.t
        if jumps is not None:
            cross = next_crossing(lat.x0, lat.dl, jumps, d.rate) / abs(d.rate)
            if h > cross * (1.0 + 1e-12):
                h, last = cross, False
        return h, last

    def _reject(self, h: float, err: float, negative: bool) -> None:
        """Shrink the step after a rejected trial of size `h` with error `err`
        (a quarter if P went `negative`); FloatingPointError if h underflows."""
        ctl = self.controls
        self.rejected += 1
        if negative:
            self.h = h * 0.25
        elif self._run.alpha > 0:
            self.h = h * noise_factor(err, ctl.rtol)
        else:
            self.h = h * max(0.2, 0.9 * (ctl.rtol / err) ** (1 / 3))
        if self.h < 1e-300:
            msg = "the step size underflowed; the state is not resolvable"
            raise FloatingPointError(msg)

    def _accept(self, lat: Lattice, out: np.ndarray, t: float, d1: float) -> None:
        """Take the accepted state `out` at time `t`: move the lattice along the
        path by `d1`, and under a stress correct its elastic drift exactly."""
        d = self.drive
        lat.P = out.copy()
        lat.t = t
        lat.shift(d1)
        if d.kind == KIND_STRESS:
            target = stress_target(d.params, lat.t)[0] / self._run.modulus
            delta = target - (lat.x * lat.P).sum() / lat.P.sum()
            lat.shift(delta)  # exact elastic correction of the drift

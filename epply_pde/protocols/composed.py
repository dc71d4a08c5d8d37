"""The rheometer repertoire, composed from the typed steps.

* :class:`ResidualStressProbe`: conditioning, training at zero stress, a step and
  reading [Owens 2025, Fig. 1a];
* :class:`StartUp`: start-up of steady shear, with the overshoot located;
* :class:`FlowCurveSweep`: a time-stepped flow curve (up, down or both);
* :class:`Creep`: a stress hold and its compliance;
* :func:`relaxation_modulus`, :func:`saos`: the linear response of a state;
* :class:`LAOS`: large-amplitude oscillation with stress waveforms and Lissajous
  data.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..grid import scene_grid
from ..model import EPPLY
from ..steady import flow_curve
from .result import Result
from .runner import Protocol, initial_lattice
from .steps import LOG, Hold, Oscillate, Record, Relax, Shear, StepStrain


def _state_lattice(model, state, *, preset="default", grid=None):
    """The exact lattice of `state` ("rest", "post_hop", a field or a Result)."""
    if isinstance(state, Result):
        return state.final
    grid = grid if grid is not None else scene_grid(model, preset_name=preset)
    return initial_lattice(model, state, grid)


# -------------------------------------------------------- residual stress probe


@dataclasses.dataclass(frozen=True)
class ResidualStressProbe:
    """The paper's Residual Stress Probe [Owens 2025, Fig. 1a].

    Conditioning at `rate` until steady state, training at zero stress for
    `t_train`, a step strain `step`, and reading (relaxation at zero rate) for
    `t_read`. The sign of `rate` sets the notation: ``rate > 0`` is (+,+),
    ``rate < 0`` is (-,+). ``rate = 0`` is (0,+): no conditioning and no training;
    the probe starts from the fully relaxed state (P proportional to P0/r; P0
    truncated to the well for eps = 0).

    Args:
        rate: the conditioning rate (model units)
        t_train: the training time at zero stress
        step: the step strain (positive is the + direction)
        t_read: the reading time
        reading: when to record during the reading (default: 20 per decade from 1e-3)
        shortcut: condition by jumping to the exact steady state (True) or by
            time-stepping until steady (False); the results agree (tested)
    """

    rate: float
    t_train: float
    step: float
    t_read: float
    reading: Record = LOG
    shortcut: bool = True

    @property
    def notation(self) -> str:
        sign = "+" if self.rate > 0 else "-" if self.rate < 0 else "0"
        return f"({sign},{'+' if self.step >= 0 else '-'})"

    @property
    def protocol(self) -> Protocol:
        steps = []
        if self.rate != 0:
            steps.append(Shear(self.rate, until_steady=True, shortcut=self.shortcut))
            if self.t_train > 0:
                steps.append(Hold(0.0, self.t_train))
        steps.append(StepStrain(self.step))
        steps.append(Relax(self.t_read, record=self.reading))
        return Protocol(steps, initial="rest")

    def run(self, model: EPPLY, **kwargs) -> Result:
        """Run the probe; see :meth:`Protocol.run` for the options."""
        return self.protocol.run(model, **kwargs)

    def reading_stress(
        self, model: EPPLY, times, *, steps=None, **kwargs
    ) -> np.ndarray:
        """The reading stress at `times` after the step, without time-stepping the
        reading: the exact survivor sum over the state at the step (symmetric wells).
        The fast path for fitting.

        Args:
            model: the material
            times: times since the step
            steps: optionally several step strains; they share the conditioning and
                the training, and the result has one row per step
            **kwargs: options of :meth:`Protocol.run` (preset, rtol, grid, ...)
        """
        times = np.asarray(times, float)
        many = steps is not None
        step_list = np.atleast_1d(np.asarray(steps if many else self.step, float))
        if not model.well.symmetric:
            rows = []
            for st in step_list:
                res = dataclasses.replace(self, step=float(st)).run(model, **kwargs)
                t, s = res.reading()
                rows.append(np.interp(times, t, s))
            return np.array(rows) if many else rows[0]
        # conditioning and training once; several steps share a grid wide enough
        # for all of them, a single step uses the very grid of the full run
        before = self.protocol.steps[:-2]
        if many:
            lo = min(0.0, float(step_list.min()))
            hi = max(0.0, float(step_list.max()))
            proto = Protocol([*before, StepStrain(lo), StepStrain(hi - lo)])
        else:
            proto = self.protocol
        if "grid" not in kwargs:
            preset = kwargs.get("preset", "default")
            res_kw = {
                k: kwargs[k] for k in ("cells_per_l0", "cells_per_ly") if k in kwargs
            }
            kwargs["grid"] = proto.grid_for(model, preset, **res_kw)
        kwargs.pop("cells_per_l0", None)
        kwargs.pop("cells_per_ly", None)
        if before:
            lat = Protocol(before, initial="rest").run(model, **kwargs).final
        else:  # (0,+): the fully relaxed state
            lat = initial_lattice(model, "rest", kwargs["grid"])
        rows = []
        for st in step_list:
            x = lat.x + st
            decay = np.exp(-np.outer(times, model.rate(x)))
            rows.append(model.modulus * decay @ (x * lat.P) * lat.dl)
        out = np.array(rows)
        return out if many else out[0]


# ------------------------------------------------------------------- start-up


@dataclasses.dataclass(frozen=True)
class StartUp:
    """Start-up of steady shear at `rate` up to a total `strain`.

    Args:
        rate: the shear rate
        strain: the total strain to shear to
        initial: the starting state ("rest", "post_hop", a field or a Result)
        points: the number of recorded points
    """

    rate: float
    strain: float
    initial: object = "rest"
    points: int = 400

    def run(self, model: EPPLY, **kwargs) -> Result:
        duration = abs(self.strain / self.rate)
        step = Shear(
            self.rate, duration, record=Record(spacing="linear", points=self.points)
        )
        return Protocol([step], initial=self.initial).run(model, **kwargs)

    @staticmethod
    def overshoot(result: Result, model: EPPLY | None = None) -> dict[str, float]:
        """Locate the stress maximum; compare with the exact steady stress."""
        tab = result.step_table("shear")
        strain = tab["strain"] - tab["strain"][0]
        stress = tab["stress"] * np.sign(tab["shear_rate"][-1] or 1.0)
        i = int(np.argmax(stress))
        model = model or result.model
        rate = float(tab["shear_rate"][-1])
        steady = abs(float(flow_curve(model, [rate])[0])) if rate else float("nan")
        return {
            "strain_at_max": float(strain[i]),
            "stress_max": float(stress[i]),
            "stress_end": float(stress[-1]),
            "stress_steady": steady,
            "overshoot": float(stress[i] / steady - 1.0),
        }


# ---------------------------------------------------------- time-stepped flow curve


@dataclasses.dataclass(frozen=True)
class FlowCurveSweep:
    """A flow curve measured like a rheometer: shear at each rate for a dwell.

    Args:
        rates: the rates, in the order of the up sweep (increasing magnitudes)
        dwell_strain: the strain sheared at each rate (the dwell time is
            dwell_strain/|rate|); or give `dwell_time`
        dwell_time: the time per rate
        direction: "up", "down" or "up-down"
        initial: the starting state
    """

    rates: tuple[float, ...]
    dwell_strain: float | None = 10.0
    dwell_time: float | None = None
    direction: str = "up"
    initial: object = "rest"

    def __post_init__(self):
        if self.direction not in ("up", "down", "up-down"):
            msg = f"direction={self.direction!r}: use 'up', 'down' or 'up-down'"
            raise ValueError(msg)
        if (self.dwell_strain is None) == (self.dwell_time is None):
            msg = "give either dwell_strain or dwell_time"
            raise ValueError(msg)
        object.__setattr__(self, "rates", tuple(float(r) for r in self.rates))

    def sequence(self) -> list[float]:
        up = list(self.rates)
        return {"up": up, "down": up[::-1], "up-down": up + up[::-1]}[self.direction]

    def run(self, model: EPPLY, **kwargs) -> dict[str, np.ndarray]:
        """Return the rates, the stress at the end of each dwell, the exact steady
        stress, and the full :class:`Result`."""
        seq = self.sequence()
        steps = []
        for r in seq:
            d = (
                self.dwell_time
                if self.dwell_time is not None
                else self.dwell_strain / abs(r)
            )
            steps.append(Shear(r, d, record=Record(spacing="linear", points=20)))
        res = Protocol(steps, initial=self.initial).run(model, **kwargs)
        end = np.array([res.step_table(i)["stress"][-1] for i in range(len(seq))])
        return {
            "shear_rate": np.array(seq),
            "stress": end,
            "exact": flow_curve(model, seq),
            "result": res,
        }


# ---------------------------------------------------------------------- creep


@dataclasses.dataclass(frozen=True)
class Creep:
    """Creep under a constant stress from a chosen state; J(t) = strain/stress."""

    stress: float
    duration: float
    initial: object = "rest"
    record: Record = LOG

    def run(self, model: EPPLY, **kwargs) -> Result:
        step = Hold(self.stress, self.duration, record=self.record)
        return Protocol([step], initial=self.initial).run(model, **kwargs)

    def compliance(self, result: Result) -> tuple[np.ndarray, np.ndarray]:
        """(time since the load, J = creep strain / stress)."""
        tab = result.step_table("hold")
        strain = tab["strain"] - tab["strain"][0]
        keep = tab["step_time"] > 0
        return tab["step_time"][keep], strain[keep] / self.stress


# ------------------------------------------------------------ linear response

_GL_U, _GL_W = np.polynomial.legendre.leggauss(12)
_GL_U, _GL_W = 0.5 * (_GL_U + 1.0), 0.5 * _GL_W


def graded_nodes(breaks, grade=1e-10, ratio=2.0):
    """Gauss-Legendre nodes and weights on the intervals between sorted `breaks`,
    with panels graded geometrically toward every breakpoint (kinks of r and P)."""
    xs, ws = [], []
    for a, b in zip(breaks[:-1], breaks[1:]):
        h = b - a
        if not h > 0:
            continue
        k = int(math.ceil(math.log(0.5 / grade) / math.log(ratio)))
        left = a + 0.5 * h * ratio ** -np.arange(k, -1, -1.0)
        edges = np.unique(np.concatenate([[a], left, b - (left - a)[::-1], [b]]))
        lo, hi = edges[:-1], edges[1:]
        xs.append((lo[:, None] + (hi - lo)[:, None] * _GL_U).ravel())
        ws.append(((hi - lo)[:, None] * _GL_W).ravel())
    return np.concatenate(xs), np.concatenate(ws)


def _rest_density(model, x):
    """The unnormalised rest state P0/r (P0 truncated to the well for eps = 0)."""
    p0 = model.post_hop(x)
    if model.eps > 0:
        return p0 / model.rate(x)
    return np.where(model.rate(x) == 0, p0, 0.0)


def _rest_nodes(model, step=0.0):
    ly, g = model.l_y, float(step)
    kinks = [b * ly for b in model.well.breakpoints]
    if model.eps > 0:
        span = max(1.5 * ly, 9.0 * model.l0) + 2.0 * abs(g)
        br = {-span, span, -ly, ly, -ly - g, ly - g, *kinks, *(k - g for k in kinks)}
        breaks = np.array(sorted(b for b in br if -span <= b <= span))
    else:  # P0 truncated to the well
        br = {-ly, ly, -ly - g, ly - g}
        breaks = np.array(sorted(b for b in br if -ly <= b <= ly))
    x, w = graded_nodes(breaks)
    p = _rest_density(model, x)
    return x, w, p / (p @ w)


def _rest_jumps(model):
    """(position b, P(b-), r(b-), r(b+)) at every jump of r, for the rest state.

    Shifting by gamma moves the elements within gamma below b across it; they then
    decay at r(b+) instead of r(b-), which adds b P(b-) (e^{-r(b+) t} - e^{-r(b-) t})
    to d sigma / d gamma. Continuous wells (power law with nu > 0, smoothed) have
    none; the top hat has two.
    """
    x, w, _ = _rest_nodes(model)
    norm = _rest_density(model, x) @ w
    out = []
    for b in (bp * model.l_y for bp in model.well.breakpoints):
        d = 1e-12 * model.l_y
        rm, rp = float(model.rate(b - d)), float(model.rate(b + d))
        if abs(rp - rm) > 1e-9 * (abs(rp) + abs(rm)):
            out.append((b, float(_rest_density(model, np.array(b - d))) / norm, rm, rp))
    return out


def rest_response(model: EPPLY, times, step=None) -> np.ndarray:
    r"""The reading after a step from the rest state, by exact quadrature.

    After a step :math:`\gamma` at zero rate every element decays at its own rate and
    reborn elements carry no stress [Owens 2025, eq. 1], so

    .. math::
        \sigma(t) = G\int (x+\gamma) P(x) e^{-r(x+\gamma)t}dx, \qquad
        G(t) = G\int P e^{-rt}(1 - x r' t)\,dx
        + G\sum_b b\,P(b^-)\left(e^{-r(b^+)t} - e^{-r(b^-)t}\right),

    the sum running over jumps of r (the top hat's edges). The integrals use
    Gauss-Legendre panels graded toward the kinks of r and P, on nodes that move
    smoothly with the parameters (unlike a grid, so a fit can differentiate it), and
    they resolve the thin layer beyond the well edge for nu < 1.

    Args:
        model: a material with a symmetric well
        times: times since the step (model units)
        step: the step strain; None for the linear relaxation modulus G(t)

    Returns:
        sigma(t) for a step, or G(t) (in units of the modulus) for None
    """
    if not model.well.symmetric:
        msg = f"rest_response needs a symmetric well; {model.well.name!r} is not"
        raise ValueError(msg)
    t = np.asarray(times, float)
    if step is not None:
        x, w, p = _rest_nodes(model, step)
        y = x + float(step)
        ry, weight = model.rate(y), y * p * w
        return model.modulus * _chunked(
            t, lambda tc: np.exp(-np.outer(tc, ry)) @ weight
        )
    x, w, p = _rest_nodes(model)
    r, xdr = model.rate(x), x * model.rate_derivative(x)

    def part(tc):
        return np.exp(-np.outer(tc, r)) * (1.0 - np.outer(tc, xdr)) @ (p * w)

    out = _chunked(t, part)
    for b, pb, rm, rp in _rest_jumps(model):
        out = out + b * pb * (np.exp(-rp * t) - np.exp(-rm * t))
    return model.modulus * out


def _chunked(t, fn, size=2048):
    """Evaluate fn over blocks of the 1D array t (bounds the (times x nodes) memory)."""
    flat = np.atleast_1d(t).ravel()
    out = np.concatenate(
        [fn(flat[i : i + size]) for i in range(0, max(flat.size, 1), size)]
    )
    return out[: flat.size].reshape(np.shape(t))


def _rest_saos(model, w):
    x, wq, p = _rest_nodes(model)
    r, dr = model.rate(x), model.rate_derivative(x)
    iw = 1j * w[:, None]
    smooth = (iw / (r + iw) - x * dr * iw / (r + iw) ** 2) @ (p * wq)
    for b, pb, rm, rp in _rest_jumps(model):
        smooth = smooth + b * pb * (1j * w / (rp + 1j * w) - 1j * w / (rm + 1j * w))
    return model.modulus * smooth


def _survivor_sum(model, lat, shift, kernel):
    x = lat.x + shift
    return model.modulus * kernel(x, model.rate(x)) @ lat.P * lat.dl


def relaxation_modulus(
    model: EPPLY, state="rest", times=None, *, strain=1e-6, **state_kw
):
    r"""The linear relaxation modulus :math:`G(t) = d\sigma(t)/d\gamma` of a state.

    For the rest state (the stationary state of linear viscoelasticity) it is the
    exact quadrature :func:`rest_response`. For any other state (a Result, a field)
    the response to a step :math:`\gamma` at zero rate is the survivor sum over its
    lattice, :math:`\sigma_\gamma(t) = G\sum_i (x_i+\gamma)P_i
    e^{-r(x_i+\gamma)t}\Delta\ell`, and G(t) its central difference in
    :math:`\gamma` (reborn elements carry no stress). That "instantaneous" modulus of
    a non-stationary state depends on its age (aging).

    Returns:
        (times, G(t))
    """
    times = np.logspace(-3, 5, 161) if times is None else np.asarray(times, float)
    if isinstance(state, str) and state == "rest":
        return times, rest_response(model, times)
    lat = _state_lattice(model, state, **state_kw)

    def kernel(x, r):
        return x[None, :] * np.exp(-np.outer(times, r))

    up = _survivor_sum(model, lat, strain, kernel)
    down = _survivor_sum(model, lat, -strain, kernel)
    return times, (up - down) / (2 * strain)


def saos(model: EPPLY, omegas, state="rest", *, strain=1e-6, **state_kw):
    r"""Storage and loss moduli :math:`G'(\omega), G''(\omega)` of a state.

    From the exact relaxation modulus, :math:`G^*(\omega) = i\omega\int_0^\infty
    G(t)e^{-i\omega t}dt`, in closed form: each survivor term :math:`e^{-rt}`
    transforms to :math:`i\omega/(r + i\omega)` (and :math:`t e^{-rt}` to
    :math:`i\omega/(r+i\omega)^2`). The rest state uses the exact quadrature of
    :func:`rest_response`; other states their lattice.

    Returns:
        (omegas, G', G'')
    """
    w = np.asarray(omegas, float)
    if np.any(w <= 0) or not np.all(np.isfinite(w)):
        raise ValueError("omegas must be positive and finite")
    if isinstance(state, str) and state == "rest":
        gstar = _rest_saos(model, w)
        return w, gstar.real, gstar.imag
    lat = _state_lattice(model, state, **state_kw)

    def kernel(x, r):
        iw = 1j * w[:, None]
        return x[None, :] * iw / (r[None, :] + iw)

    gstar = (
        _survivor_sum(model, lat, strain, kernel)
        - _survivor_sum(model, lat, -strain, kernel)
    ) / (2 * strain)
    return w, gstar.real, gstar.imag


def moduli_from_waveform(t, strain, stress, omega):
    """G', G'' (and the offset) by least squares of sigma = gamma0 (G' sin + G''
    cos) + c over whole cycles of a strain waveform gamma0 sin(omega t)."""
    t = np.asarray(t, float)
    A = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    coef_strain = np.linalg.lstsq(A, np.asarray(strain, float), rcond=None)[0]
    gamma0 = math.hypot(coef_strain[0], coef_strain[1])
    phase = math.atan2(coef_strain[1], coef_strain[0])
    A = np.column_stack(
        [np.sin(omega * t + phase), np.cos(omega * t + phase), np.ones_like(t)]
    )
    coef = np.linalg.lstsq(A, np.asarray(stress, float), rcond=None)[0]
    return coef[0] / gamma0, coef[1] / gamma0


# ----------------------------------------------------------------------- LAOS


@dataclasses.dataclass(frozen=True)
class LAOS:
    """Large-amplitude oscillatory shear from a chosen state.

    Args:
        amplitude: the strain amplitude
        omega: the angular frequency
        cycles: the number of cycles
        initial: the starting state
        points_per_cycle: recorded points per cycle
    """

    amplitude: float
    omega: float
    cycles: float = 10.0
    initial: object = "rest"
    points_per_cycle: int = 128

    def run(self, model: EPPLY, **kwargs) -> Result:
        rec = Record(
            spacing="linear", points=int(round(self.points_per_cycle * self.cycles))
        )
        step = Oscillate(self.amplitude, self.omega, self.cycles, record=rec)
        return Protocol([step], initial=self.initial).run(model, **kwargs)

    def lissajous(self, result: Result, cycle: int = -1) -> dict[str, np.ndarray]:
        """Strain, rate and stress over one cycle (default: the last), the
        Lissajous-Bowditch data, with the odd harmonics of the stress."""
        tab = result.step_table("oscillate")
        period = 2 * math.pi / self.omega
        k = int(self.cycles) + cycle if cycle < 0 else cycle
        t = tab["step_time"]
        sel = (t >= k * period - 1e-12) & (t <= (k + 1) * period + 1e-12)
        ts = t[sel]
        harmonics = {}
        for n in (1, 3, 5):
            c = np.trapezoid(tab["stress"][sel] * np.exp(-1j * n * self.omega * ts), ts)
            harmonics[n] = 2 * abs(c) / period
        return {
            "time": ts,
            "strain": tab["strain"][sel] - tab["strain"][0],
            "shear_rate": tab["shear_rate"][sel],
            "stress": tab["stress"][sel],
            "I3/I1": harmonics[3] / harmonics[1] if harmonics[1] else float("nan"),
            "I5/I1": harmonics[5] / harmonics[1] if harmonics[1] else float("nan"),
        }

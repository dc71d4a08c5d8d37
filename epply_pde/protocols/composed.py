"""The rheometer repertoire, composed from the typed steps.

* :class:`ResidualStressProbe`: conditioning, training at zero stress, a step and
  reading [Owens 2025, Fig. 1a];
* :class:`StartUp`: start-up of steady shear, with the overshoot located;
* :class:`FlowCurveSweep`: a time-stepped flow curve (up, down or both);
* :class:`Creep`: a stress hold and its compliance;
* :class:`LAOS`: large-amplitude oscillation with stress waveforms and Lissajous
  data.

Each ``run(model, **options)`` is :meth:`Protocol.run` of its steps: the options
(``accuracy``, ``tracker``, ``kymograph``, ``grid``, ``on_step``...) are the same,
and so is the result, a :class:`Result`. The linear response of a state
(relaxation modulus, SAOS) is in :mod:`epply_pde.response`. Each declares which
of its fields are physical quantities (``quantities``), so that
:meth:`epply_pde.units.Scaling.model_units` converts one given in SI.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..model import EPPLY
from ..response import relaxation_modulus, rest_response, survivor_stress
from ..steady import flow_curve
from ..wells import check_parameter, finite
from .result import Result
from .runner import Initial, Protocol, initial_lattice
from .steps import LOG, Hold, Oscillate, Record, Relax, Shear, StepStrain

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from pde import CartesianGrid

    from ..accuracy import Accuracy
    from ..cache import ResultCache
    from .steps import Step


def _positive(name, value, strict=True) -> float:
    return check_parameter(name, value, strict=strict)


# -------------------------------------------------------- residual stress probe

#: r_min * t_train above which the training has erased the conditioning (the
#: survivors' weight is below exp(-RELAXED))
RELAXED = 80.0


@dataclasses.dataclass(frozen=True)
class ResidualStressProbe:
    """The paper's Residual Stress Probe [Owens 2025, Fig. 1a].

    Conditioning at `rate` until steady state, training at zero stress for
    `t_train`, a step strain `step`, and reading (relaxation at zero rate) for
    `t_read`. The sign of `rate` sets the notation: ``rate > 0`` is (+,+),
    ``rate < 0`` is (-,+). ``rate = 0`` is (0,+): no conditioning and no training
    (`t_train` is not used); the probe starts from the fully relaxed state (P
    proportional to P0/r; P0 truncated to the well for eps = 0).

    The fields are model units; a probe stated in SI (1/s, s, strain) converts
    with :meth:`epply_pde.units.Scaling.model_units`.

    Args:
        rate: the conditioning rate (model units)
        t_train: the training time at zero stress (0: none)
        step: the step strain (positive is the + direction); None: not known, for
            the linear response only (:meth:`reading_modulus`)
        t_read: the reading time
        reading: when to record during the reading (default: 20 per decade from 1e-3)
        shortcut: condition by jumping to the exact steady state (True) or by
            time-stepping until steady (False); the results agree (tested). With
            it, :meth:`reading_stress` and :meth:`reading_modulus` also take a
            training of at least RELAXED (80) slowest yield times as the rest
            state, the limit its time stepping converges to (tested)
        training: when to record during the training; the engine stops at these
            times, so fewer (``Record(times=())``) make the training several
            times cheaper, and change the trained state only at the step
            tolerance (fits do this inside the optimiser)
    """

    rate: float
    t_train: float
    step: float | None
    t_read: float
    reading: Record = LOG
    shortcut: bool = True
    training: Record = LOG

    quantities: ClassVar[dict] = {
        "rate": "rate",
        "t_train": "time",
        "step": "strain",
        "t_read": "time",
    }

    def __post_init__(self):
        object.__setattr__(self, "rate", finite("rate", self.rate))
        object.__setattr__(self, "t_train", _positive("t_train", self.t_train, False))
        if self.step is not None:
            object.__setattr__(self, "step", finite("step", self.step))
        object.__setattr__(self, "t_read", _positive("t_read", self.t_read))

    @property
    def notation(self) -> str:
        """The probe's sign notation, (conditioning, step) as "(+,-)"."""
        sign = "+" if self.rate > 0 else "-" if self.rate < 0 else "0"
        step = "?" if self.step is None else "+" if self.step >= 0 else "-"
        return f"({sign},{step})"

    @property
    def before_step(self) -> list:
        """Conditioning and training: the steps before the step strain."""
        steps: list[Step] = []
        if self.rate != 0:
            steps.append(Shear(self.rate, until_steady=True, shortcut=self.shortcut))
            if self.t_train > 0:
                steps.append(Hold(0.0, self.t_train, record=self.training))
        return steps

    @property
    def protocol(self) -> Protocol:
        """The probe as a :class:`Protocol` of steps (it needs a step strain)."""
        if self.step is None:
            msg = "the probe has no step strain (step=None); give one to run it"
            raise ValueError(msg)
        steps = [*self.before_step, StepStrain(self.step)]
        return Protocol([*steps, Relax(self.t_read, record=self.reading)])

    def run(self, model: EPPLY, **options) -> Result:
        """Run the probe; see :meth:`Protocol.run` for the options."""
        return self.protocol.run(model, **options)

    def _state_at_step(self, model, proto, accuracy, grid, cache=None):
        """The exact lattice just before the step strain (conditioned, trained).

        With a `cache` (:class:`~epply_pde.cache.ResultCache`, owned by the
        caller: a fit makes one per call) it is computed once per (material,
        probe, grid-defining protocol, accuracy), for a caller that asks again for
        the same state with another stress scale or at other times. The lattice
        returned may then be shared: read it, do not change it.
        """
        from ..cache import cached

        def make():
            """The exact lattice just before the step (conditioned and trained)."""
            g = grid if grid is not None else proto.grid_for(model, accuracy)
            before = self.before_step
            if not before or self._relaxed_by_training(model, g):
                return initial_lattice(model, "rest", g)  # (0,+): relaxed state
            return Protocol(before).run(model, accuracy=accuracy, grid=g).final

        if grid is not None:
            return make()
        key = ("probe state", model, self.rate, self.t_train, self.shortcut,
               repr(self.training), repr(proto.steps), repr(accuracy))  # fmt: skip
        return cached(cache, key, make)

    def _relaxed_by_training(self, model, grid) -> bool:
        """Whether the training erases the conditioning to round-off: every element
        yields at least at the smallest rate r_min on the grid, so whatever the
        conditioning left survives the training with weight <= exp(-r_min
        t_train), and the zero-stress hold has relaxed to the rest state (taken
        only with `shortcut`, for r_min t_train >= :data:`RELAXED`)."""
        if not (self.shortcut and self.t_train > 0):
            return False
        r_min = float(np.min(model.rate(grid.cell_coords[:, 0])))
        return r_min * self.t_train >= RELAXED

    def reading_stress(
        self,
        model: EPPLY,
        times: ArrayLike,
        *,
        steps: ArrayLike | None = None,
        accuracy: Accuracy | str = "default",
        grid: CartesianGrid | None = None,
        cache: ResultCache | None = None,
    ) -> np.ndarray:
        """The reading stress at `times` after the step, without time-stepping the
        reading: the exact survivor sum over the state at the step (symmetric wells,
        :func:`~epply_pde.response.survivor_stress`). The fast path for fitting.

        Args:
            model: the material
            times: times since the step
            steps: optionally several step strains; they share the conditioning and
                the training, and the result has one row per step
            accuracy, grid: as for :meth:`Protocol.run`
            cache: a :class:`~epply_pde.cache.ResultCache` keeping the state at
                the step for the caller's later calls (None: computed afresh)
        """
        times = np.asarray(times, float)
        many = steps is not None
        step_list = np.atleast_1d(np.asarray(steps if many else self.step, float))
        if not model.well.symmetric or model.alpha > 0:  # no survivor sum: step it
            rows = []
            for st in step_list:
                res = dataclasses.replace(self, step=float(st)).run(
                    model, accuracy=accuracy, grid=grid
                )
                t, s = res.reading()
                rows.append(np.interp(times, t, s))
            return np.array(rows) if many else rows[0]
        # conditioning and training once; several steps share a grid wide enough
        # for all of them, a single step uses the very grid of the full run
        if many:
            lo = min(0.0, float(step_list.min()))
            hi = max(0.0, float(step_list.max()))
            proto = Protocol([*self.before_step, StepStrain(lo), StepStrain(hi - lo)])
        else:
            proto = self.protocol
        lat = self._state_at_step(model, proto, accuracy, grid, cache)
        w = lat.P * lat.dl
        out = np.array(
            [survivor_stress(model, lat.x, w, times, st) for st in step_list]
        )
        return out if many else out[0]

    def reading_modulus(
        self,
        model: EPPLY,
        times: ArrayLike,
        *,
        accuracy: Accuracy | str = "default",
        grid: CartesianGrid | None = None,
        cache: ResultCache | None = None,
    ) -> np.ndarray:
        """The linear response of the state at the step: G(t) = d sigma(t)/d gamma
        at zero step (units of the modulus), for readings whose step is not known.
        From rest ((0,+)) the exact quadrature, else the survivor sum over the
        trained state (:func:`~epply_pde.response.relaxation_modulus`)."""
        times = np.asarray(times, float)
        if self.rate == 0:
            return rest_response(model, times)
        proto = Protocol([*self.before_step, StepStrain(0.0)])
        lat = self._state_at_step(model, proto, accuracy, grid, cache)
        return relaxation_modulus(model, lat, times).modulus


# ------------------------------------------------------------------- start-up


@dataclasses.dataclass(frozen=True)
class StartUp:
    """Start-up of steady shear at `rate` up to a total `strain`.

    Args:
        rate: the shear rate (non-zero)
        strain: the total strain to shear to (positive)
        initial: the starting state ("rest", "post_hop", a field or a Result)
        points: the number of recorded points
    """

    rate: float
    strain: float
    initial: Initial = "rest"
    points: int = 400

    quantities: ClassVar[dict] = {"rate": "rate", "strain": "strain"}

    def __post_init__(self):
        rate = finite("rate", self.rate)
        if rate == 0:
            raise ValueError("rate=0 does not start any flow; give a non-zero rate")
        object.__setattr__(self, "rate", rate)
        object.__setattr__(self, "strain", _positive("strain", self.strain))
        _points(self.points)

    def run(self, model: EPPLY, **options) -> Result:
        """Run it; see :meth:`Protocol.run` for the options."""
        duration = abs(self.strain / self.rate)
        step = Shear(
            self.rate, duration, record=Record(spacing="linear", points=self.points)
        )
        return Protocol([step], initial=self.initial).run(model, **options)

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


def _points(points) -> int:
    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        msg = f"points={points!r} must be a positive whole number"
        raise ValueError(msg)
    return points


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
    initial: Initial = "rest"

    def __post_init__(self):
        if self.direction not in ("up", "down", "up-down"):
            msg = f"direction={self.direction!r}: use 'up', 'down' or 'up-down'"
            raise ValueError(msg)
        if (self.dwell_strain is None) == (self.dwell_time is None):
            msg = "give either dwell_strain or dwell_time"
            raise ValueError(msg)
        for name in ("dwell_strain", "dwell_time"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _positive(name, getattr(self, name)))
        rates = tuple(finite("rate", r) for r in np.atleast_1d(self.rates))
        if not rates or 0.0 in rates:
            raise ValueError("rates must be non-empty and non-zero")
        object.__setattr__(self, "rates", rates)

    def sequence(self) -> list[float]:
        """The rates in the order they are swept (up, down or up then down)."""
        up = list(self.rates)
        return {"up": up, "down": up[::-1], "up-down": up + up[::-1]}[self.direction]

    def run(self, model: EPPLY, **options) -> Result:
        """Run the sweep; see :meth:`Protocol.run` for the options, and
        :meth:`curve` for the flow curve it measured."""
        steps = []
        for r in self.sequence():
            d = (
                self.dwell_time
                if self.dwell_time is not None
                else float(self.dwell_strain or 0.0) / abs(r)  # one of them is given
            )
            steps.append(Shear(r, d, record=Record(spacing="linear", points=20)))
        return Protocol(steps, initial=self.initial).run(model, **options)

    def curve(self, result: Result) -> tuple[np.ndarray, np.ndarray]:
        """(rates, the stress at the end of each dwell) of a run of this sweep."""
        seq = self.sequence()
        end = np.array([result.step_table(i)["stress"][-1] for i in range(len(seq))])
        return np.array(seq), end


# ---------------------------------------------------------------------- creep


@dataclasses.dataclass(frozen=True)
class Creep:
    """Creep under a constant stress from a chosen state; J(t) = strain/stress."""

    stress: float
    duration: float
    initial: Initial = "rest"
    record: Record = LOG

    quantities: ClassVar[dict] = {"stress": "stress", "duration": "time"}

    def __post_init__(self):
        stress = finite("stress", self.stress)
        if stress == 0:
            raise ValueError("stress=0 is no creep test; give a non-zero stress")
        object.__setattr__(self, "stress", stress)
        object.__setattr__(self, "duration", _positive("duration", self.duration))

    def run(self, model: EPPLY, **options) -> Result:
        """Run it; see :meth:`Protocol.run` for the options."""
        step = Hold(self.stress, self.duration, record=self.record)
        return Protocol([step], initial=self.initial).run(model, **options)

    def compliance(self, result: Result) -> tuple[np.ndarray, np.ndarray]:
        """(time since the load, J = creep strain / stress)."""
        tab = result.step_table("hold")
        strain = tab["strain"] - tab["strain"][0]
        keep = tab["step_time"] > 0
        return tab["step_time"][keep], strain[keep] / self.stress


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
    initial: Initial = "rest"
    points_per_cycle: int = 128

    quantities: ClassVar[dict] = {
        "amplitude": "strain",
        "omega": "frequency",
        "cycles": None,
    }

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _positive("amplitude", self.amplitude))
        object.__setattr__(self, "omega", _positive("omega", self.omega))
        object.__setattr__(self, "cycles", _positive("cycles", self.cycles))
        _points(self.points_per_cycle)

    def run(self, model: EPPLY, **options) -> Result:
        """Run it; see :meth:`Protocol.run` for the options."""
        rec = Record(
            spacing="linear", points=int(round(self.points_per_cycle * self.cycles))
        )
        step = Oscillate(self.amplitude, self.omega, self.cycles, record=rec)
        return Protocol([step], initial=self.initial).run(model, **options)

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

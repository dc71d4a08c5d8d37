"""The typed steps of a protocol. Each step knows how to apply itself to a run.

Rate-controlled steps (:class:`Shear`, :class:`Relax`, :class:`Oscillate`) are
explicit; the stress-controlled :class:`Hold` is implicit (the rate follows from the
exact control law, :func:`epply_pde.drives.hold_rate`). :class:`StepStrain` is an
instantaneous, exact shift of P. Times and rates are in model units; a
:class:`~epply_pde.units.Scaling` converts physical ones.

A step can also be written as a short string, in model units or, with a
:class:`~epply_pde.units.Scaling`, in physical ones; :mod:`.grammar` parses both
into these same objects ("shear at 0.01 until steady", "shear at 0.44 1/s for
100 s"). Options (recording, tolerances) are keyword arguments of the step
classes, never more grammar.

Each step also says how it moves the material (:meth:`Step.reach`), so that the
grid of a protocol is sized for what its steps impose, and which of its fields
are physical quantities (:attr:`Step.quantities`), so that units are converted in
one place.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..drives import Oscillation, ShearRate
from ..wells import check_parameter, finite

if TYPE_CHECKING:
    from ..grid import Reach
    from ..units import Scaling
    from .runner import Run


@dataclasses.dataclass(frozen=True)
class Record:
    """When a step records its observables (and kymograph frames).

    Args:
        spacing: ``"log"`` (geometric in the time since the step start) or
            ``"linear"``
        points: the number of points (per decade for log spacing)
        first: the first recorded time after the step start (log spacing)
        times: explicit times since the step start (override the above)
    """

    spacing: str = "log"
    points: int = 20
    first: float | None = None
    times: tuple[float, ...] | None = None

    def __post_init__(self):
        if self.spacing not in ("log", "linear"):
            msg = f"spacing={self.spacing!r}: use 'log' or 'linear'"
            raise ValueError(msg)
        if int(self.points) < 1:
            msg = f"points={self.points!r} must be a positive integer"
            raise ValueError(msg)
        if self.times is not None:
            t = np.asarray(self.times, float)
            if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(t < 0):
                msg = "record times must be finite, non-negative numbers"
                raise ValueError(msg)
            if np.any(np.diff(t) <= 0):
                msg = "record times must be strictly increasing"
                raise ValueError(msg)
            object.__setattr__(self, "times", tuple(t.tolist()))

    def offsets(self, duration: float) -> np.ndarray:
        """Recording times relative to the step start, from 0 to `duration`."""
        if self.times is not None:
            t = np.asarray(self.times)
            if t.size and t[-1] > duration * (1 + 1e-12):
                msg = (
                    f"record time {t[-1]:g} lies beyond the step duration {duration:g}"
                )
                raise ValueError(msg)
            return np.unique(np.concatenate([[0.0], t, [duration]]))
        if self.spacing == "linear":
            return np.linspace(0.0, duration, int(self.points) + 1)
        first = self.first if self.first is not None else min(1e-3, duration / 10)
        first = min(first, duration) or duration  # (duration / 10 may underflow)
        # the logarithms apart: duration / first overflows near the float range
        lo, hi = math.log10(first), math.log10(duration)
        n = max(2, int(math.ceil(self.points * (hi - lo))) + 1)
        with np.errstate(over="ignore"):  # 10**hi may round past the float range
            t = np.minimum(10.0 ** np.linspace(lo, hi, n), duration)
        t[0], t[-1] = first, duration
        return np.concatenate([[0.0], t])


LOG = Record()


class Step:
    """Base class of protocol steps."""

    #: the label used in results and plots
    kind: str = "step"
    #: the fields that are physical quantities, and their dimensions
    #: (:mod:`epply_pde.quantities`; None: a plain number)
    quantities: ClassVar[dict[str, str | None]] = {}

    def apply(self, run: Run) -> None:  # pragma: no cover - interface
        """Run this step on `run` (its state, time and records advance)."""
        raise NotImplementedError

    #: the step in words, with its quantities as {fields} (see :meth:`describe`)
    template: ClassVar[str] = "step"

    def reach(self, reach: Reach):
        """Where P goes during this step (a :class:`~epply_pde.grid.Reach`)."""
        return reach

    def describe(self, scaling: Scaling | None = None) -> str:
        """The step in words: model units, or physical ones with a scaling."""
        values = {}
        for key, dim in self.quantities.items():
            v = getattr(self, key)
            if v is None or scaling is None or dim is None:
                values[key] = f"{v:g}" if v is not None else ""
            elif dim == "strain":
                values[key] = f"{100 * float(scaling.to_si(v, dim)):g} %"
            else:
                unit = {"time": "s", "rate": "1/s", "stress": "Pa"}.get(dim, "rad/s")
                values[key] = f"{float(scaling.to_si(v, dim)):g} {unit}"
        return self.template.format(**values)

    @property
    def label(self) -> str:
        """str: the step in words, in model units."""
        return self.describe()


@dataclasses.dataclass(frozen=True)
class Shear(Step):
    """Shear at a constant rate, for a duration or until steady.

    Args:
        rate: the shear rate (either sign)
        duration: how long to shear (model time); ``None`` with `until_steady`
        until_steady: shear until the steady state is reached
        shortcut: with `until_steady`, jump straight to the exact steady state
            (:func:`~epply_pde.steady_state`); otherwise time-step until the stress
            and yield rate change by less than `steady_tol` over a unit strain
        steady_tol: the relative change of the stress and the yield rate that
            counts as steady flow. With `until_steady` (time-stepped) where to stop
            (None: 1e-9). With a `duration`, where to stop time-stepping and
            continue the flow exactly, as :class:`Hold` does (None, the default:
            time-step it all); only a shear straining more than 50 l_y is tested
        record: when to record
    """

    rate: float
    duration: float | None = None
    until_steady: bool = False
    shortcut: bool = True
    steady_tol: float | None = None
    record: Record = Record(spacing="linear", points=100)

    kind = "shear"
    quantities: ClassVar[dict] = {"rate": "rate", "duration": "time"}

    def __post_init__(self):
        object.__setattr__(self, "rate", finite("rate", self.rate))
        if self.until_steady == (self.duration is not None):
            msg = "give Shear either a duration or until_steady=True (not both)"
            raise ValueError(msg)
        if self.duration is not None:
            d = check_parameter("duration", self.duration, strict=True)
            object.__setattr__(self, "duration", d)
        if self.until_steady and self.rate == 0:
            msg = "Shear(rate=0, until_steady=True): the rest state is rest_state()"
            raise ValueError(msg)
        if self.steady_tol is not None:
            check_parameter("steady_tol", self.steady_tol, strict=True)

    def apply(self, run: Run) -> None:
        """Shear at :attr:`rate` for :attr:`duration`, or until steady (at once, by the
        exact steady state, with :attr:`shortcut`)."""
        if self.until_steady:
            if self.shortcut:
                run.jump_to_steady_state(self.rate)
            else:
                run.shear_until_steady(self.rate, self.steady_tol or 1e-9)
        else:
            assert self.duration is not None  # (__post_init__: one or the other)
            run.shear_for(self.rate, self.duration, self.record, self.steady_tol)

    def reach(self, reach: Reach):
        """Where P goes under this shear (to the steady state if until steady)."""
        if self.until_steady or self.duration is None:  # None: until steady
            return reach.sheared(self.rate, None)
        return reach.sheared(self.rate, self.rate * self.duration)

    @property
    def template(self):
        """The step's description with placeholders for its quantities."""
        how = "until steady" if self.until_steady else "for {duration}"
        return "shear at {rate} " + how


@dataclasses.dataclass(frozen=True)
class Hold(Step):
    """Hold the stress at `stress` for `duration`: creep, or at 0 *training*.

    At the start the stress jumps to the target through an elastic strain step of
    (stress - sigma_now)/G; then the rate follows the exact control law. The strain
    recorded during the hold is the creep (or recovery) strain.

    Once the material flows steadily (the shear rate and the yield rate change by
    less than `steady_tol`, relative, over a unit strain) the rest of the hold is
    continued exactly as steady flow instead of time-stepped; ``steady_tol=None``
    time-steps it all. The default 1e-6 sits above the noise floor of a
    time-stepped steady flow (~1e-8 relative: the step tolerance and the lattice's
    sub-cell offset) and at the preset's own error, so the continued strain agrees
    with the fully time-stepped one to ~1e-6 relative. The test is made only where
    steady flow at the held stress would strain the material by more than 50 l_y
    over the hold; other holds, such as the training at zero stress or creep below
    the yield stress, are time-stepped exactly as with ``steady_tol=None``.
    """

    stress: float
    duration: float
    record: Record = LOG
    steady_tol: float | None = 1e-6

    kind = "hold"
    quantities: ClassVar[dict] = {"stress": "stress", "duration": "time"}

    def __post_init__(self):
        object.__setattr__(self, "stress", finite("stress", self.stress))
        d = check_parameter("duration", self.duration, strict=True)
        object.__setattr__(self, "duration", d)
        if self.steady_tol is not None:
            check_parameter("steady_tol", self.steady_tol, strict=True)

    def apply(self, run: Run) -> None:
        """Jump elastically to :attr:`stress`, then hold it for :attr:`duration`."""
        run.elastic_jump_to(self.stress)
        run.hold_stress(self.stress, self.duration, self.record, self.steady_tol)

    def reach(self, reach: Reach):
        """Where P goes during a creep at :attr:`stress` for :attr:`duration`."""
        return reach.creep(self.stress, self.duration)

    template = "hold stress {stress} for {duration}"


@dataclasses.dataclass(frozen=True)
class StepStrain(Step):
    """An instantaneous strain step: P shifts exactly by `strain` (any size)."""

    strain: float

    kind = "step"
    quantities: ClassVar[dict] = {"strain": "strain"}

    def __post_init__(self):
        object.__setattr__(self, "strain", finite("strain", self.strain))

    def apply(self, run: Run) -> None:
        """Shift the state by :attr:`strain` at once."""
        run.strain_step(self.strain)

    def reach(self, reach: Reach):
        """The reach shifted by :attr:`strain`."""
        return reach.shifted(self.strain)

    template = "step {strain}"


@dataclasses.dataclass(frozen=True)
class Relax(Step):
    """Hold the strain (zero rate) for `duration`: stress relaxation, *reading*.

    Cost grows like log(duration): steps grow geometrically. For a symmetric well the
    stress is the exact survivor sum G * int l P(l, t0) exp(-r(l)(t - t0)) dl,
    because elements reborn at zero rate are symmetric and carry no stress.
    """

    duration: float
    record: Record = LOG

    kind = "relax"
    quantities: ClassVar[dict] = {"duration": "time"}

    def __post_init__(self):
        d = check_parameter("duration", self.duration, strict=True)
        object.__setattr__(self, "duration", d)

    def apply(self, run: Run) -> None:
        """Evolve at zero rate for :attr:`duration`."""
        run.evolve(ShearRate(0.0), self.duration, self.record)

    template = "relax for {duration}"


@dataclasses.dataclass(frozen=True)
class Oscillate(Step):
    """Strain-controlled oscillation gamma = amplitude sin(omega t) for `cycles`.

    Serves SAOS, LAOS and oscillatory annealing of the P(l) tails.
    """

    amplitude: float
    omega: float
    cycles: float = 10.0
    phase: float = 0.0
    record: Record | None = None

    kind = "oscillate"
    quantities: ClassVar[dict] = {
        "amplitude": "strain",
        "omega": "frequency",
        "cycles": None,
        "phase": None,
    }

    def __post_init__(self):
        object.__setattr__(
            self, "amplitude", check_parameter("amplitude", self.amplitude)
        )
        object.__setattr__(
            self, "omega", check_parameter("omega", self.omega, strict=True)
        )
        c = check_parameter("cycles", self.cycles, strict=True)
        object.__setattr__(self, "cycles", c)
        object.__setattr__(self, "phase", finite("phase", self.phase))

    @property
    def duration(self) -> float:
        """The whole cycles' time, 2 pi cycles / omega."""
        return 2 * math.pi * self.cycles / self.omega

    def apply(self, run: Run) -> None:
        """Oscillate the strain for :attr:`cycles` cycles (64 records per cycle by
        default)."""
        rec = self.record or Record(
            spacing="linear", points=max(1, int(round(64 * self.cycles)))
        )
        run.evolve(
            Oscillation(self.amplitude, self.omega, phase=self.phase, t0=run.t),
            self.duration,
            rec,
        )

    def reach(self, reach: Reach):
        """Where P goes under an oscillation of this amplitude and frequency."""
        return reach.oscillated(self.amplitude, self.omega)

    template = "oscillate {amplitude} at {omega} for {cycles} cycles"

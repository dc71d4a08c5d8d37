"""Long steps: when a relaxation or a stress hold has forgotten where it began.

Every element yields at a rate at least ``r_min``, the smallest rate of the well
on the lattice (``eps`` for the built-in wells), and is reborn independently of
its past. So a deviation from the stationary state of a relaxation decays at
least as fast as ``exp(-r_min t)`` (the frozen-node operator ``-r P + P0 sum r P``
has no eigenvalue in ``(0, r_min)``: ``sum r q / (r - mu) dl > 1`` there), and
after ``SETTLE / r_min`` the state is stationary to ``exp(-SETTLE)``, far below
round-off. The rest of the step is then continued exactly: at rest nothing
changes; under a held stress P stays and the strain grows at the exact steady
rate of that stress (:func:`hold_steady_rate`). Time-stepping on would only add
round-off: worse, for ``r_min t`` beyond ~1e16 every node decays completely in
one step and the collocation system is singular.

A long shear at a constant rate, and a hold that flows far, are time-stepped in
chunks of growing length and continued exactly once the flow is steady
(``Run.shear_for`` and ``Run.hold_stress``).

So the cost of a step is bounded for every duration up to the float range. Wells
with ``r_min = 0`` (eps = 0) need none of this: their steps grow geometrically
without bound.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from ..engine.stepper import node_arrays
from ..grid import FLOWS_FAR

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ..engine import Lattice
    from ..model import EPPLY
    from ..units import Scaling
    from .steps import Step

__all__ = [
    "FLOW_TOL",
    "LONG_SHEAR",
    "MAX_CYCLES",
    "MAX_ROWS",
    "SETTLE",
    "SHEAR_TOL",
    "check_steps",
    "hold_steady_rate",
    "settle_time",
]

TIME_RESOLUTION = 1e-12
"""Relative: times closer than this are the same event (record times, tracker
interrupts, a step's end), relative to the time now."""
SETTLE = 100.0
"""e-folds of the slowest decay after which a relaxation or a hold is stationary."""
FLOW_TOL = 1e-2
"""A hold flowing far whose chunk-mean rate and yield rate are within this of the
exact steady flow's, at two successive chunk ends, is steady even where the
time-stepped flow is noisier than its steady_tol (the top hat's node crossings)."""
LONG_SHEAR = 1e3
"""A constant-rate shear straining by more than this (in l_y) is chunked and
continued exactly once steady (``Run.shear_for``); shorter ones are one run."""
SHEAR_TOL = 1e-6
"""Relative change of stress and yield rate between chunk ends that makes a long
constant-rate shear steady, or 1e-2 times the step tolerance if that is larger:
the steady shear is stationary to ~1e-8 within one run, but each chunk restarts
the step-size control, which moves the yield rate at a chunk's end by ~1e-2 rtol
(measured: 1e-6 to 1e-5 at the fast level's rtol = 1e-3)."""


def settle_time(model: EPPLY, lat: Lattice, t0: float) -> float:
    """The time from which a relaxation or hold that began at `t0` is stationary:
    ``t0 + SETTLE / r_min`` (inf if some node never yields, r_min = 0)."""
    r = node_arrays(model, lat.x, lat.dl)[0]
    rmin = float(np.min(r)) if r.size else 0.0
    return t0 + SETTLE / rmin if rmin > 0 else math.inf


def hold_steady_rate(model: EPPLY, stress: float) -> float:
    """The exact steady shear rate of a held `stress` (the inverse flow curve,
    :func:`~epply_pde.grid.steady_rate`), continued linearly below the lowest rate
    whose steady state is computed (with eps > 0 the flow curve is Newtonian
    there, sigma = eta0 rate); 0 at zero stress."""
    from ..characteristics import rate_range
    from ..grid import steady_rate
    from ..steady import steady_state

    rate = steady_rate(model, stress)
    if rate != 0.0 or stress == 0 or model.eps <= 0:
        return rate
    if stress < 0 and not model.well.symmetric:
        return 0.0
    lo = math.copysign(rate_range(model)[0], stress)
    return lo * stress / steady_state(model, lo, rtol=1e-7).stress


def flows_far_stress(model: EPPLY, duration: float) -> float:
    """The stress above which a hold of `duration` flows far (steady flow strains
    by more than FLOWS_FAR l_y), also where that rate lies below the range the
    steady state is computed in (there the flow curve is Newtonian, eps > 0, or
    at the yield stress, eps = 0)."""
    from ..characteristics import rate_range
    from ..steady import steady_state

    rate = FLOWS_FAR * model.l_y / duration
    lo, hi = rate_range(model)
    if rate > hi:
        return math.inf
    if rate >= lo:
        return abs(steady_state(model, rate, rtol=1e-7).stress)
    s_lo = abs(steady_state(model, lo, rtol=1e-7).stress)
    return s_lo * rate / lo if model.eps > 0 else s_lo


MAX_ROWS = 1_000_000
"""The most rows a protocol may record (each row is a few hundred bytes in memory
until the run ends); more is refused before the run, with the fix."""
MAX_CYCLES = 1e5
"""The most cycles an oscillation may last: each takes at least 16 time steps, and
no periodic state is continued exactly."""
CLOCK_MARGIN = 1.0
"""A step's records must lie this many event resolutions (TIME_RESOLUTION times
the time) apart (see check_steps)."""
BIG = sys.float_info.max


def step_offsets(step: Step) -> np.ndarray | None:
    """The record offsets of a time-stepped step (None for jumps and steady
    shortcuts), as its ``apply`` makes them."""
    duration = getattr(step, "duration", None)
    if duration is None:
        return None
    record = getattr(step, "record", None)  # every timed step has one
    if record is None:  # an oscillation: 64 points a cycle (Oscillate.apply)
        from .steps import Record

        cycles = float(getattr(step, "cycles", 1.0))
        record = Record(spacing="linear", points=max(1, int(round(64 * cycles))))
    return record.offsets(duration)


def check_steps(
    steps: Sequence[Step], *, where: str = "", scaling: Scaling | None = None
) -> None:
    """Refuse, before any work, a protocol beyond the stated limits: more than
    MAX_ROWS recorded rows, an oscillation of more than MAX_CYCLES cycles, or a
    step whose records its start time cannot tell apart (the protocol's clock is
    a double: after a step of 1e300 the next step's 1e-3 is lost). With a
    `scaling` the messages are in physical units.

    Raises:
        ValueError: one line naming the step, the value, the limit and the fix
    """
    pre = f"{where}: " if where else ""
    total = 0
    t = 0.0
    for i, step in enumerate(steps):
        name = f"{pre}step {i} ({step.describe(scaling)})"
        cycles = getattr(step, "cycles", None)
        if cycles is not None and cycles > MAX_CYCLES:
            msg = (
                f"{name}: {cycles:g} cycles is more than the limit of "
                f"{MAX_CYCLES:g}; oscillate for fewer cycles (the periodic state is "
                "reached within a few)"
            )
            raise ValueError(msg)
        duration = getattr(step, "duration", None)
        if getattr(step, "record", None) is not None and duration is not None:
            _check_record_size(step, name)
        offsets = step_offsets(step)
        if offsets is None:
            continue
        total += len(offsets)
        if total > MAX_ROWS:
            msg = (
                f"{name}: the protocol would record {total} rows, more than the "
                f"limit of {MAX_ROWS}; record fewer points (record = {{points = ...}})"
            )
            raise ValueError(msg)
        end = t + float(getattr(step, "duration", 0.0))  # timed: offsets above
        if not math.isfinite(end):
            msg = (
                f"{name}: the protocol lasts beyond the float range ({BIG:g} model "
                "units); shorten its steps"
            )
            raise ValueError(msg)
        # each record must stand apart from the one before at the time it falls
        apart = np.diff(offsets) > CLOCK_MARGIN * TIME_RESOLUTION * (t + offsets[1:])
        if not np.all(apart):
            when = f"{scaling.time_s(t):g} s" if scaling else f"t = {t:g}"
            msg = (
                f"{name} starts at {when}, where the protocol's clock (a double) "
                "cannot tell its records apart; shorten the steps before it (a "
                "relaxation or a hold is stationary long before that), or record "
                "this step more sparsely"
            )
            raise ValueError(msg)
        t = end


def _check_record_size(step, name: str) -> None:
    """Refuse a record asking for more than MAX_ROWS points before computing it."""
    rec = step.record
    if rec.times is not None:
        n = len(rec.times)
    elif rec.spacing == "linear":
        n = int(rec.points)
    else:
        first = rec.first if rec.first is not None else min(1e-3, step.duration / 10)
        first = min(first, step.duration) or step.duration
        n = int(rec.points * (math.log10(step.duration) - math.log10(first)))
    if n > MAX_ROWS:
        msg = (
            f"{name}: its record asks for {n} points, more than the limit of "
            f"{MAX_ROWS}; give fewer points"
        )
        raise ValueError(msg)

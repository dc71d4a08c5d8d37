"""Long shears and stress holds: time-stepped in chunks until the flow is steady,
then continued exactly.

:class:`SteadyFlow` is the part of a :class:`~.runner.Run` that serves
``Run.shear_for``, ``Run.hold_stress`` and ``Run.shear_until_steady``. It drives
the run's own time stepping (``Run._evolve_at``) and, once two chunk ends agree,
writes the steady flow's rows and tracker frames itself (the stress, the rate and
Y stay, the strain grows linearly). Which steps are worth chunking, and the
tolerances, are stated in :mod:`.long`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..drives import HoldStress, ShearRate
from ..engine import hold_rate
from ..grid import FLOWS_FAR
from ..model import EPPLY
from ..steady import steady_state
from .long import (
    FLOW_TOL,
    LONG_SHEAR,
    SHEAR_TOL,
    TIME_RESOLUTION,
    flows_far_stress,
    hold_steady_rate,
    settle_time,
)
from .steps import Record

if TYPE_CHECKING:
    from .runner import Run

_logger = logging.getLogger(__name__)

State = Callable[[], tuple[float, np.ndarray]]
"""() -> (the shear rate now, the array of measures two chunk ends compare)"""
Exact = Callable[[float, np.ndarray], float | None]
"""(the chunk's mean rate, the measures) -> the exact steady rate, or None"""


def flows_far(model: EPPLY, stress: float, duration: float) -> bool:
    """Whether steady flow at `stress` would strain the material by more than
    FLOWS_FAR in `duration` (model time): only such holds are worth chunking. The
    others (training at zero stress, creep below or near the yield stress) stay
    one time-stepped run, bit for bit as without the steady-flow test, so that a
    fit sees no chunk boundaries move with its parameters."""
    if stress == 0 or (stress < 0 and not model.well.symmetric):
        return False
    # the flow curve is monotonic: above sigma(rate) the steady rate is faster
    return abs(stress) > flows_far_stress(model, duration)


class SteadyFlow:
    """The steady-flow continuation of one run (see the module)."""

    def __init__(self, run: Run) -> None:
        self.run = run
        self._exact_flow: tuple[float, float, float] | None = None

    def shear_until_steady(
        self, rate: float, tol: float, max_strain: float = 2e3
    ) -> None:
        """Time-step at `rate` in chunks of unit strain until sigma and Y settle
        to the relative `tol` (RuntimeError past `max_strain`)."""
        run = self.run
        chunk = run.model.l_y / abs(rate)
        prev = None
        strained = 0.0
        while True:
            run.evolve(ShearRate(rate), chunk, Record(spacing="linear", points=4))
            strained += run.model.l_y
            obs = run.observables()
            now = np.array([obs["stress"], obs["yield_rate"]])
            if prev is not None and np.all(np.abs(now - prev) <= tol * np.abs(now)):
                return
            if strained > max_strain:
                msg = f"no steady state within a strain of {max_strain:g} at {rate:g}"
                raise RuntimeError(msg)
            prev = now

    def hold_stress(
        self,
        stress: float,
        duration: float,
        record: Record,
        steady_tol: float | None = None,
    ) -> None:
        """Hold the stress for `duration`; with `steady_tol`, stop time-stepping
        once the flow is steady and continue it exactly (:meth:`chunked`).

        Only holds whose steady flow would strain the material by more than
        FLOWS_FAR are chunked (the chunks restart the step-size control, a change
        at the step tolerance); the others, the zero-stress training and creep
        below or near the yield stress among them, are one time-stepped run
        exactly as with ``steady_tol=None``. With a kymograph the hold is always
        time-stepped in full (the frames need it).
        """
        run, model = self.run, self.run.model
        drive = HoldStress(stress)
        t0 = run.lat.t
        t_end = t0 + duration
        times = t0 + record.offsets(duration)
        t_settled = settle_time(model, run.lat, t0) if steady_tol else math.inf
        if (
            not steady_tol
            or run.kymographs.enabled
            or not flows_far(model, stress, duration)
        ):
            settle = None
            if t_settled < t_end:  # stationary long before the end (see .long)
                settle = (t_settled, hold_steady_rate(model, stress))
            run._evolve_at(drive, duration, times, settle=settle)
            return

        def state() -> tuple[float, np.ndarray]:
            gdot = hold_rate(model, run.lat)
            return gdot, np.array([gdot, run.observables()["yield_rate"]])

        near: list = []  # chunk ends whose flow is within FLOW_TOL of the exact one

        def exact(mean_rate: float, now: np.ndarray) -> float | None:
            if t_settled <= run.lat.t or self._near_steady(
                stress, mean_rate, now[1], near
            ):
                return hold_steady_rate(model, stress)
            return None

        self.chunked(drive, duration, times, steady_tol, state, exact)

    def shear_for(
        self,
        rate: float,
        duration: float,
        record: Record,
        steady_tol: float | None = None,
    ) -> None:
        """Shear at `rate` for `duration`; once the flow is steady (the stress and
        the yield rate settled to `steady_tol` between chunk ends) stop
        time-stepping and continue it exactly, as :meth:`hold_stress` does.

        Only a shear that strains the material by more than FLOWS_FAR (with
        `steady_tol`) or LONG_SHEAR (without: the tolerance is then SHEAR_TOL, or
        1e-2 of the step tolerance if larger, see :mod:`.long`) is chunked; with a
        kymograph it is time-stepped in full.
        """
        run = self.run
        drive = ShearRate(rate)
        t0 = run.lat.t
        times = t0 + record.offsets(duration)
        strain = abs(rate) * duration
        far = strain > (FLOWS_FAR if steady_tol else LONG_SHEAR) * run.model.l_y
        if rate == 0.0 or run.kymographs.enabled or not far:
            run._evolve_at(drive, duration, times)
            return
        tol = steady_tol or max(SHEAR_TOL, 1e-2 * run.accuracy.rtol)
        t_settled = settle_time(run.model, run.lat, t0)

        def state() -> tuple[float, np.ndarray]:
            obs = run.observables(rate)
            return rate, np.array([obs["stress"], obs["yield_rate"]])

        def exact(mean_rate: float, now: np.ndarray) -> float | None:
            return rate if t_settled <= run.lat.t else None

        self.chunked(drive, duration, times, tol, state, exact)

    def chunked(
        self,
        drive: HoldStress | ShearRate,
        duration: float,
        times: np.ndarray,
        steady_tol: float,
        state: State,
        exact: Exact,
    ) -> None:
        """Time-step `drive` in chunks until steady, then continue exactly.

        Each chunk is at least as long as the time already run and at least a
        unit strain at the present rate. When two successive chunk ends give the
        same `state()` measures (relative `steady_tol`), P is stationary to that
        tolerance, and the rest is steady flow: the stress stays where it is, the
        rate and Y too, and the strain grows linearly. A long flow then costs what
        its transient costs, not a time-stepped flow of thousands of strain units.

        Args:
            times: the absolute record times of the whole step
            state: () -> (shear rate now, the array of measures compared)
            exact: (the chunk's mean rate, the measures) -> the exact steady rate
                to continue at from now, or None (not known steady yet)
        """
        run = self.run
        ly = run.model.l_y
        t0 = run.lat.t
        t_end = t0 + duration
        prev = None
        t = t0
        while t < t_end:
            strain0, t_chunk = run.lat.strain, t
            gdot, _ = state()
            chunk = max(t - t0, ly / abs(gdot) if gdot != 0 else math.inf)
            stop = t_end if chunk >= t_end - t else t + chunk
            inside = times[(times > t) & (times < stop)]
            wanted = times[(times >= t if t == t0 else times > t) & (times <= stop)]
            run._evolve_at(
                drive, stop - t, np.concatenate([[t], inside, [stop]]), keep=wanted
            )
            t = run.lat.t
            gdot, now = state()
            if prev is not None and t < t_end:
                if np.all(np.abs(now - prev) <= steady_tol * np.abs(now)):
                    self.continue_exactly(gdot, t_end, times[times > t])
                    return
            rate = exact((run.lat.strain - strain0) / (t - t_chunk), now)
            if t < t_end and rate is not None:
                self.continue_exactly(rate, t_end, times[times > t])
                return
            prev = now

    def _near_steady(
        self, stress: float, mean_rate: float, yield_rate: float, near: list
    ) -> bool:
        """Whether the last two of at least 8 chunks of a hold flowing far ended
        within FLOW_TOL of its exact steady flow (chunk-mean rate, yield rate): a
        steady flow whose time-stepped rate is noisier than steady_tol."""
        near.append(None)
        if len(near) < 8:
            return False
        model = self.run.model
        if self._exact_flow is None or self._exact_flow[0] != stress:
            rate = hold_steady_rate(model, stress)
            y = steady_state(model, rate, rtol=1e-7).yield_rate if rate else 0.0
            self._exact_flow = (stress, rate, y)
        _, rate, y = self._exact_flow
        near[-1] = abs(mean_rate - rate) <= FLOW_TOL * abs(rate) and abs(
            yield_rate - y
        ) <= FLOW_TOL * abs(y)
        return bool(near[-1] and near[-2])

    def continue_exactly(self, gdot: float, t_end: float, times: np.ndarray) -> None:
        """Steady flow at `gdot` from now to `t_end`: rows at `times`, the trackers
        due on the way, then the end state."""
        run = self.run
        lat = run.lat
        t1, strain1 = lat.t, lat.strain
        obs = run.observables()

        def at(t: float) -> dict[str, float]:
            return {**obs, "time": float(t), "strain": strain1 + gdot * (t - t1),
                    "shear_rate": gdot}  # fmt: skip

        run._add_rows([at(t) for t in times])
        tol = TIME_RESOLUTION * max(abs(t_end), 1e-300)
        while len(run.tracking) and run.tracking.next_action < t_end - tol:
            # trackers due during the steady flow (from its start on) see it then
            lat.t = max(run.tracking.next_action, t1)
            lat.strain = strain1 + gdot * (lat.t - t1)
            run._handle_trackers(tol, obs=at(lat.t))
        lat.t = t_end
        lat.strain = strain1 + gdot * (t_end - t1)
        run.steady_from.append((run._index, float(t1)))
        _logger.info(
            "step %d: steady flow at rate %.6g from t = %.6g; continued exactly",
            run._index, gdot, t1,
        )  # fmt: skip


__all__ = ["SteadyFlow", "flows_far"]

"""What a protocol run hands out while it runs: P to py-pde trackers, frames to
kymographs.

:class:`TrackerRelay` owns the run's py-pde trackers: initialised once for the
whole protocol, handed P at their interrupts, finalised once at the end.
:class:`Kymographs` owns the exact P(l, t) frames of each time-stepped step, in
memory or one HDF5 file per step. A :class:`~.runner.Run` composes one of each.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pde import CartesianGrid, ScalarField
from pde.trackers.base import TrackerCollection

from .long import TIME_RESOLUTION


class TrackerRelay:
    """The py-pde trackers of one protocol run and the info they are handed.

    Attributes:
        trackers: the collection (possibly empty)
        next_action: the time of the trackers' next interrupt (model time)
        solver_info: ``info["solver"]``; its ``"observables"`` are the exact
            observables of the state handed out
        info: the info dict of ``initialize``/``finalize``
    """

    def __init__(self, trackers: TrackerCollection) -> None:
        self.trackers = trackers
        self.next_action = math.inf
        self.solver_info: dict[str, Any] = {}
        self.info: dict[str, Any] = {}
        self._field: ScalarField | None = None

    def __len__(self) -> int:
        return len(self.trackers)

    def field(self, data: np.ndarray, grid: Callable[[], CartesianGrid]) -> ScalarField:
        """P as one field, updated in place as py-pde's controller does (a new one,
        on `grid()`, only if the shape of `data` changed: a widened grid), so a
        tracker holding it sees the present state."""
        f = self._field
        if f is None or f.data.shape != data.shape:
            self._field = f = ScalarField(grid(), data, label="P")
        else:
            f.data[:] = data
        return f

    def start(
        self,
        field: Callable[[], ScalarField],
        t_start: float,
        t_end: float,
        rows: list[dict],
        observables: dict[str, float],
    ) -> None:
        """Initialise the trackers once for the run from `t_start` to `t_end`;
        `rows` is the run's own list of rows (``info["protocol"]["rows"]``)."""
        self.info = {
            "controller": {"t_start": t_start, "t_end": t_end},
            "solver": self.solver_info,
            "protocol": {"rows": rows},
        }
        self.solver_info["observables"] = observables
        if len(self.trackers):
            self.next_action = self.trackers.initialize(field(), self.info)

    def due(self, t: float, atol: float) -> bool:
        """Whether a tracker interrupt falls at time `t` (to `atol`) or before."""
        return bool(len(self.trackers)) and t > self.next_action - atol

    def hand(
        self, field: ScalarField, t: float, atol: float, observables: dict[str, float]
    ) -> None:
        """Hand `field` (P at `t`) and its exact `observables` to the trackers due."""
        self.solver_info["observables"] = observables
        self.next_action = self.trackers.handle(field, t, atol=atol)

    def finish(
        self,
        t: float,
        successful: bool,
        reason: str,
        handle: Callable[[float], None],
        field: Callable[[], ScalarField],
    ) -> None:
        """Finalise the trackers at `t`: a successful run first hands P to those
        due now (`handle(atol)`), then every tracker gets the final `field()`."""
        if not len(self.trackers):
            return
        ctl = self.info["controller"]
        ctl.update(t_final=t, successful=successful, stop_reason=reason)
        try:
            if successful:
                handle(TIME_RESOLUTION * max(abs(t), 1e-300))
        finally:
            self.info["state"] = field()
            self.trackers.finalize(info=self.info)


class Kymographs:
    """The kymograph frames of a run, one storage per time-stepped step.

    Args:
        target: None (no frames), ``"memory"``, or an HDF5 path (one file per
            step, ``<stem>_step<i>.h5``)
        storage: the storage factory, path (or None: memory) -> py-pde storage
            (:func:`~epply_pde.trackers.kymograph_storage`)

    Attributes:
        stored: the finished storages by step index (``Result.kymographs``)
    """

    def __init__(self, target: str | None, storage: Callable[[Path | None], Any]):
        self.target = target
        self.storage = storage
        self.stored: dict[int, Any] = {}

    @property
    def enabled(self) -> bool:
        """Whether the run records frames (then long steps are time-stepped in
        full: the frames need it)."""
        return self.target is not None

    def start(self, index: int, grid: CartesianGrid) -> Any:
        """The storage of step `index`, started on `grid` (None without frames);
        an old file of the same step is replaced."""
        if self.target is None:
            return None
        path = None
        if self.target != "memory":
            p = Path(self.target)
            path = p.with_name(f"{p.stem}_step{index}{p.suffix or '.h5'}")
            path.unlink(missing_ok=True)
        storage = self.storage(path)
        storage.start_writing(ScalarField(grid, label="P"))
        return storage

    def keep(self, index: int, storage: Any) -> None:
        """Keep the finished `storage` of step `index`."""
        self.stored[index] = storage


__all__ = ["Kymographs", "TrackerRelay"]

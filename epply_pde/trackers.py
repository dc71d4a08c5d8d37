"""py-pde trackers for EP-PLY runs: stress records, kymographs and live plots.

All are ordinary :class:`pde.trackers.base.TrackerBase` subclasses, usable in any
``EPPLYPDE.solve(..., tracker=[...])`` and in any protocol run
(``Protocol.run(..., tracker=[...])``), beside py-pde's own. With the ``"epply"``
solver and in protocol runs the observables come from the exact internal state;
with py-pde's own solvers they are computed from the field (and the strain, under a
stress drive, from the state ``FieldCollection([P, strain])``).
"""

from __future__ import annotations

import math
import time as _time

import numpy as np
from pde import FieldCollection
from pde.storage import FileStorage, MemoryStorage
from pde.storage.base import StorageTracker
from pde.trackers.base import TrackerBase
from pde.trackers.interrupts import FixedInterrupts, RealtimeInterrupts

from . import observables as obs

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Sequence
    from typing import Any

    from numpy.typing import ArrayLike
    from pde.fields.base import FieldBase

COLUMNS = ("time", "strain", "stress", "shear_rate", "yield_rate", "mass")
UNITS = {
    "time": "model time",
    "step_time": "model time",
    "strain": "strain (units of the strain scale)",
    "stress": "stress (units of G times the strain scale)",
    "shear_rate": "1 / model time",
    "yield_rate": "1 / model time",
    "mass": "1",
}


def log_interrupts(
    t_min: float, t_max: float, per_decade: int = 20, *, start: float = 0.0
):
    """Interrupts at `start` and at geometrically spaced times `start + t` with
    `t` from `t_min` to `t_max` (`per_decade` per factor 10)."""
    if not (0 < t_min < t_max) or not math.isfinite(t_max):
        msg = f"need 0 < t_min < t_max, got t_min={t_min!r}, t_max={t_max!r}"
        raise ValueError(msg)
    n = max(2, int(math.ceil(per_decade * math.log10(t_max / t_min))) + 1)
    return FixedInterrupts(
        np.concatenate([[start], start + np.geomspace(t_min, t_max, n)])
    )


class StressTracker(TrackerBase):
    """Record time, strain, stress, shear rate, yield rate Y and mass.

    Args:
        pde: the :class:`~epply_pde.EPPLYPDE` being solved; None in protocol runs,
            which hand every tracker the exact observables
        interrupts: when to record (py-pde interrupt data, or
            :func:`log_interrupts` for geometric spacing over many decades)

    Attributes:
        rows (list[dict]): one dict per recorded time, keys :data:`COLUMNS`
    """

    def __init__(self, pde=None, interrupts=1):
        super().__init__(interrupts=interrupts)
        self.pde = pde
        self.rows: list[dict[str, float]] = []
        self._info: dict = {}

    def initialize(self, field: FieldBase, info: dict[str, Any] | None = None) -> float:
        """Start tracking; keep the solver's info (its exact observables, if any)."""
        self._info = (info or {}).get("solver", {})
        return super().initialize(field, info)

    def _strain(self, field, t: float) -> float:
        if isinstance(field, FieldCollection):  # the state carries it
            return obs.strain(field)
        drive = self.pde.drive
        if drive.stress_controlled:
            msg = "under a stress drive the state is FieldCollection([P, strain])"
            raise TypeError(msg)
        return drive.strain(self.pde.t_start, t)

    def handle(self, field: FieldBase, t: float) -> None:
        """Record the observables of `field` at time `t` (the solver's exact ones
        when it gives them for this time)."""
        exact = self._info.get("observables")
        if exact is not None and exact["time"] == t:
            self.rows.append(dict(exact))
            return
        if self.pde is None:
            msg = "StressTracker(pde=None) is for protocol runs; give it the PDE"
            raise RuntimeError(msg)
        model = self.pde.model
        self.rows.append(
            {
                "time": float(t),
                "strain": self._strain(field, t),
                "stress": obs.stress(field, model),
                "shear_rate": float(self.pde.shear_rate(field, t)),
                "yield_rate": obs.yield_rate(field, model),
                "mass": obs.mass(field),
            }
        )

    def table(self) -> dict[str, np.ndarray]:
        """The records as named columns."""
        return {c: np.array([r[c] for r in self.rows]) for c in COLUMNS}


class EdgeTracker(TrackerBase):
    """Measure the weight of P in the outer cells of the grid
    (:func:`~epply_pde.observables.edge_weights`): where a distribution that
    outgrows the grid shows, piled up against the zero-flux edges of the
    finite-volume form. ``EPPLYPDE.solve`` adds one to every run under a py-pde
    solver and warns when the weight exceeds the accuracy asked for.

    Attributes:
        lower, upper (float): the largest weight seen at each end
        history (list[tuple[float, float, float]]): (t, lower, upper) per call
    """

    def __init__(self, interrupts=1):
        super().__init__(interrupts=interrupts)
        self.lower = 0.0
        self.upper = 0.0
        self.history: list[tuple[float, float, float]] = []

    def handle(self, field: FieldBase, t: float) -> None:
        """Keep the largest weights P has had in the grid's edge cells."""
        lower, upper = obs.edge_weights(field)
        self.lower, self.upper = max(self.lower, lower), max(self.upper, upper)
        self.history.append((float(t), lower, upper))


class StreamingFileStorage(FileStorage):
    """A :class:`~pde.storage.FileStorage` that closes the HDF5 file after every
    frame, so that the file is complete after any interruption and frames stream to
    disk. Works around py-pde 0.59, whose ``end_writing`` writes attributes to the
    already closed file when ``keep_opened=False``."""

    def __init__(self, filename, **kwargs):
        kwargs.setdefault("keep_opened", False)
        super().__init__(filename, **kwargs)

    def end_writing(self) -> None:
        """Finish writing; reopen the file for appending if it is to stay readable."""
        if self._is_writing and not self.keep_opened and self._file is None:
            self._open("appending")
        super().end_writing()


def kymograph_storage(
    path: str | os.PathLike[str] | None = None, *, compression: bool = True
):
    """py-pde storage for P(l, t) frames: a :class:`StreamingFileStorage` (HDF5,
    closed after every frame, so that an interrupted run keeps what it recorded
    and frames stream to disk instead of accumulating in memory), or a
    :class:`~pde.storage.MemoryStorage` for ``path=None``."""
    if path is None:
        return MemoryStorage()
    return StreamingFileStorage(path, compression=compression)


def kymograph_tracker(
    interrupts: Sequence[float] | np.ndarray,
    path: str | os.PathLike[str] | None = None,
    *,
    compression: bool = True,
) -> StorageTracker:
    """A tracker storing P(l, t) frames in py-pde storage (see
    :func:`kymograph_storage`).

    Args:
        interrupts: when to store a frame
        path: an HDF5 file, or ``None`` to keep the frames in memory
    """
    return StorageTracker(kymograph_storage(path, compression=compression), interrupts)


def log_time_derivative(times: ArrayLike, frames: ArrayLike) -> np.ndarray:
    """dP/d ln t of stored frames (times > 0), by second-order finite differences."""
    times = np.asarray(times, float)
    if np.any(times <= 0):
        msg = "d/d ln t needs positive times; measure time from the step start"
        raise ValueError(msg)
    return np.gradient(np.asarray(frames), np.log(times), axis=0)


def _distribution(field):
    """(l, P, dl) of a field of P(l) (alone, or the first member of the state of a
    stress drive, ``obs.distribution``), or of P(y, l) across a gap (the mean over
    its layers, y the first axis)."""
    field = obs.distribution(field)
    grid = field.grid
    x = grid.axes_coords[-1]
    P = field.data if grid.dim == 1 else field.data.mean(axis=0)
    return x, P, float(grid.discretization[-1])


class LivePlotTracker(TrackerBase):
    """Write a live figure to an image file during a run: the stress against log time
    beside the current P(l); its last frame is the final state.

    The file is replaced atomically, so an image viewer never sees half a file.

    Args:
        path: the image file (PNG, SVG or PDF)
        interrupts: when to redraw (default: every 2 s of wall time)
        source: the :class:`StressTracker` whose records to draw; by default the
            rows of the protocol run it is part of, or else the stresses of the
            frames it is handed
        t_origin: times are drawn relative to this (e.g. the step start)
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        interrupts="0:02",
        *,
        source=None,
        t_origin=0.0,
    ):
        super().__init__(interrupts=interrupts)
        self.source = source
        self.path = path
        self.t_origin = float(t_origin)
        self.frames_written = 0
        self._last = -math.inf
        self._pending: tuple[FieldBase, float] | None = None
        self._rows = None
        self._own: list[tuple[float, float]] = []
        self._field: FieldBase | None = None
        self._drawn: float | None = None  # the time of the last figure
        self.last_frame: tuple[float, np.ndarray] | None = None  # (t, P) drawn last

    def initialize(self, field: FieldBase, info: dict[str, Any] | None = None) -> float:
        """Start the live plot (the rows of its source, if any)."""
        if self.source is not None:
            self._rows = self.source.rows
        else:
            self._rows = (info or {}).get("protocol", {}).get("rows")
        return super().initialize(field, info)

    def handle(self, field: FieldBase, t: float) -> None:
        # a reference, not a copy: py-pde's controller and protocol runs update
        # the state they hand in place, so at the end it holds the final state
        """Keep the state and its stress at `t`; redraw at most once per wall-time
        interval."""
        self._field = field
        x, P, dl = _distribution(field)
        self._own.append((t, float((x * P).sum() * dl)))
        now = _time.monotonic()
        if isinstance(self.interrupt, RealtimeInterrupts) and (
            now - self._last < self.interrupt.duration
        ):
            # py-pde's real-time interrupts adapt in simulation time, which the epply
            # solver advances geometrically: keep to the wall-time spacing here
            self._pending = (field.copy(), t)
            return
        self._draw(field, t)

    def finalize(self, info: dict[str, Any] | None = None) -> None:
        """Draw the final state (whatever the spacing), or the one still pending."""
        info = info or {}
        state = info.get("state", self._field)
        t = info.get("controller", {}).get("t_final")
        if state is not None and t is not None:
            if self._pending is not None or self._drawn != t:
                self._draw(state, t)  # the final state, whatever the spacing
        elif self._pending is not None:
            self._draw(*self._pending)

    def _history(self):
        if self._rows:
            tt = np.array([r["time"] for r in self._rows])
            ss = np.array([r["stress"] for r in self._rows])
            return tt, ss
        if self._own:
            tt, ss = np.array(self._own).T
            return tt, ss
        return np.array([]), np.array([])

    def _draw(self, field, t: float) -> None:
        from .atomic import save_figure
        from .plotting import _pyplot

        self._pending = None
        plt = _pyplot()
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
        tt, ss = self._history()
        tt = tt - self.t_origin
        keep = tt > 0
        if keep.any():
            ax1.semilogx(tt[keep], ss[keep], "-")
        ax1.set_xlabel("time since start")
        ax1.set_ylabel("stress")
        x, P, _ = _distribution(field)
        ax2.plot(x, P)
        ax2.set_xlabel("local strain l")
        ax2.set_ylabel("P(l)")
        ax2.set_title(f"t = {t:.4g}")
        save_figure(fig, self.path)
        plt.close(fig)
        self.frames_written += 1
        self._last = _time.monotonic()
        self._drawn = t
        self.last_frame = (t, np.array(obs.distribution(field).data, copy=True))

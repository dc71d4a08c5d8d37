"""Run a protocol: a list of typed steps applied in order to one material.

:meth:`Protocol.run` is the only runner: scenes, sweeps and fits call it. Each
time-stepped step advances the exact engine (:mod:`epply_pde.engine`) from one
event to the next: the step's record times (the rows of the :class:`Result`), the
interrupts of the py-pde trackers the run was given, and the step's end. Trackers
are initialised once for the whole protocol, handed a :class:`~pde.ScalarField` of
P on the run's grid at their interrupts (t is the protocol's time; a frame at t is
P at t, also between the geometric steps of a relaxation), and finalised once at
the end. Between steps the exact internal state is carried over, never an
interpolated one.
"""

from __future__ import annotations

import logging
import math
import time as _time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from pde import CartesianGrid, ScalarField
from pde.trackers.base import TrackerCollection

from ..accuracy import Accuracy
from ..accuracy import resolve as resolve_accuracy
from ..drives import KIND_RATE, ShearRate
from ..engine import (
    EDGE_CELLS,
    EDGE_MASS,
    Controls,
    DomainError,
    Engine,
    Lattice,
    lattice_from_field,
)
from ..engine.stepper import observables
from ..grid import Reach, check_stiffness, scene_grid
from ..model import EPPLY
from ..response import survivor_stress
from ..steady import steady_state
from ..trackers import COLUMNS, kymograph_storage
from .checkpoint import restore, result_of, steps_done
from .continuation import SteadyFlow
from .grammar import parse_step
from .long import TIME_RESOLUTION, check_steps, settle_time
from .recording import Kymographs, TrackerRelay
from .result import Result, Snapshot, StepRecord
from .steps import Record, Step

if TYPE_CHECKING:
    from ..drives import HoldStress, Oscillation, StressOscillation, StressRamp
    from ..gap import Gap

    Drive = ShearRate | Oscillation | HoldStress | StressRamp | StressOscillation

_logger = logging.getLogger(__name__)

INITIAL_STATES = ("rest", "post_hop")
WIDENINGS = 6  # a step that needs more widenings of the grid fails

Initial = str | ScalarField | Lattice | Result
"""A starting state: a name of INITIAL_STATES, a field, a Lattice or a Result."""


def initial_lattice(
    model: EPPLY, initial: Initial, grid: CartesianGrid | None
) -> Lattice:
    """The exact starting lattice: "rest", "post_hop", a field, a Lattice or a
    Result's end."""
    if isinstance(initial, Result):
        return initial.final.copy()
    if isinstance(initial, Lattice):
        return initial.copy()
    if isinstance(initial, ScalarField):
        return lattice_from_field(initial)
    if initial not in INITIAL_STATES:
        msg = (
            f"initial={initial!r}: use one of {INITIAL_STATES}, a field, a Lattice "
            "or a Result"
        )
        raise ValueError(msg)
    x, dl = grid.cell_coords[:, 0], float(grid.discretization[0])
    if initial == "rest" and (model.alpha > 0 or model.l0 == 0):
        from ..noise.rest import rest_on_nodes  # noise or rebirth at 0

        return Lattice(rest_on_nodes(model, x, dl), float(x[0]), dl, float(x[0]))
    if initial == "rest":
        p = model.rest_density(x)
        total = p.sum() * dl
        if not total > 0:
            msg = f"the grid {grid} holds no part of the rest state"
            raise ValueError(msg)
        P = p / total
    else:
        P = model.post_hop_on(x, dl)
    return Lattice(P, float(x[0]), dl, float(x[0]))


def _state_arrays(
    model: EPPLY, initial: Initial
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """(x, P, stress) of a given starting state, or None for the named ones."""
    if isinstance(initial, str):
        return None
    lat = initial_lattice(model, initial, None)
    x, P = lat.x, lat.P
    return x, P, float(model.modulus * (x * P).sum() * lat.dl)


class Run:
    """The state of a protocol run, and the operations steps apply to it: the
    stepping core.

    It holds the exact state (:class:`~epply_pde.engine.Lattice`, on a grid of
    `n` cells from `anchor`) and the record (rows, step records, snapshots), and
    advances the engine from event to event. The other roles are composed:
    `tracking` (:class:`~.recording.TrackerRelay`, the py-pde trackers),
    `kymographs` (:class:`~.recording.Kymographs`, the frames), `flow`
    (:class:`~.continuation.SteadyFlow`, long shears and holds continued exactly
    once steady) and :mod:`.checkpoint` (the Result so far, and a resume).

    Args:
        model: the material
        lattice: the starting state (the run owns it)
        grid_n: the number of cells of the run's grid
        acc: the accuracy (step tolerance, grid cap)
        trackers: the py-pde trackers of the whole run
        kymograph: None, ``"memory"`` or an HDF5 path (see ``Protocol.run``)
    """

    def __init__(
        self,
        model: EPPLY,
        lattice: Lattice,
        grid_n: int,
        acc: Accuracy,
        *,
        trackers: TrackerCollection,
        kymograph: str | None,
    ) -> None:
        self.model = model
        self.lat = lattice
        self.n = grid_n
        self.anchor = lattice.anchor
        self.accuracy = acc
        self.tracking = TrackerRelay(trackers)
        self.kymographs = Kymographs(kymograph, kymograph_storage)
        self.flow = SteadyFlow(self)
        self.rows: list[dict] = []
        self.steps: list[StepRecord] = []
        self.snapshots: list[Snapshot] = []
        self.widened: list[str] = []
        self.steady_from: list[tuple[int, float]] = []  # (step, time) of steady flow
        self.solver_steps = 0
        self._index = -1
        self._drive = ShearRate(0.0)  # the drive of the step being run

    # --------------------------------------------------------------- bookkeeping
    @property
    def t(self) -> float:
        """The protocol's time now (model time)."""
        return self.lat.t

    @property
    def grid(self) -> CartesianGrid:
        """The run's grid: the cells the lattice is relabelled onto."""
        lo = self.anchor - 0.5 * self.lat.dl
        return CartesianGrid([[lo, lo + self.n * self.lat.dl]], [self.n])

    def observables(self, shear_rate: float = 0.0) -> dict[str, float]:
        """The observables of the state now (model units), at `shear_rate`."""
        lat, m = self.lat, self.model
        x, P, dl = lat.x, lat.P, lat.dl
        return {
            "time": lat.t,
            "strain": lat.strain,
            "stress": float(m.modulus * (x * P).sum() * dl),
            "shear_rate": float(shear_rate),
            "yield_rate": float((m.rate(x) * P).sum() * dl),
            "mass": float(P.sum() * dl),
        }

    def _add_rows(self, rows: list[dict]) -> None:
        for r in rows:
            self.rows.append({**r, "step": self._index})

    def record_now(self, shear_rate: float = 0.0) -> None:
        """Add a row of the state now, at `shear_rate`."""
        self._add_rows([self.observables(shear_rate)])

    def snapshot(self, label: str) -> None:
        """Keep a copy of P now as a :class:`Snapshot` named `label`."""
        lat = self.lat
        self.snapshots.append(
            Snapshot(label, lat.t, self._index, lat.x.copy(), lat.P.copy())
        )

    def node_grid(self) -> CartesianGrid:
        """The grid of the lattice's own nodes (the cells of a step's frames)."""
        lat = self.lat
        lo = lat.x0 - 0.5 * lat.dl
        return CartesianGrid([[lo, lo + self.n * lat.dl]], [self.n])

    # ------------------------------------------------------------------ trackers
    def field(self) -> ScalarField:
        """P on the run's grid (exact in mass and stress, see Lattice.values_on).

        One field, updated in place as py-pde's controller does (a new one only if
        the grid was widened), so a tracker holding it sees the present state."""
        return self.tracking.field(self.lat.values_on(self.anchor), lambda: self.grid)

    def start_trackers(self, t_end: float) -> None:
        """Initialise the trackers once for the protocol, which ends at `t_end`."""
        self.tracking.start(self.field, self.lat.t, t_end, self.rows,
                            self.observables())  # fmt: skip

    def _handle_trackers(
        self, atol: float, rows: list[dict] | None = None, obs: dict | None = None
    ) -> None:
        """Hand P to the trackers due at the present time, with the observables
        StressTracker reads: those of the last row at this time (of the step's
        `rows`, else of the run's), the row the same state produced, so a tracker
        and the rows agree; else those of the state."""
        t = self.lat.t
        if self.tracking.due(t, atol):
            if obs is None:
                obs = self._row_at(t, atol, rows)
            self.tracking.hand(self.field(), t, atol, obs)

    def _row_at(self, t: float, atol: float, rows: list[dict] | None) -> dict:
        """The observables of the last row at time `t`, or of the state."""
        last = rows[-1] if rows else (self.rows[-1] if self.rows else None)
        if last is not None and abs(last["time"] - t) <= atol:
            return {**{c: last[c] for c in COLUMNS}, "time": t}
        return observables(self.model, self._drive, self.lat)

    def finish_trackers(self, successful: bool, reason: str) -> None:
        """Finalise the trackers once, at the end of the run or at its failure."""
        self.tracking.finish(self.lat.t, successful, reason, self._handle_trackers,
                             self.field)  # fmt: skip

    # --------------------------------------------------------- instantaneous steps
    def strain_step(self, strain: float) -> None:
        """Shift P exactly by `strain` (a step strain), and record."""
        self._jump(strain)
        self.record_now()

    def elastic_jump_to(self, stress: float) -> None:
        """Jump elastically to `stress` (model units), and record."""
        now = self.observables()["stress"]
        self._jump((stress - now) / self.model.modulus)
        self.record_now()

    def _jump(self, delta: float) -> None:
        """Shift P exactly by `delta`, widening the grid first if P would leave it."""
        lat = self.lat
        held = np.nonzero(lat.P > EDGE_MASS * 1e-3)[0]
        if held.size:
            margin = EDGE_CELLS + 16
            k = delta / lat.dl
            low = int(held[0] + math.floor(k)) - margin
            high = int(held[-1] + math.ceil(k)) + margin - (self.n - 1)
            if low < 0:
                self._pad(lat, "lower", -low)
            if high > 0:
                self._pad(lat, "upper", high)
        self.lat.shift(delta)
        self.lat.check_edges()

    def jump_to_steady_state(self, rate: float) -> None:
        """Set P to the exact steady state at `rate`, and record."""
        ss = steady_state(self.model, rate, self.node_grid())
        if ss.mass_defect > 1e-6:
            _logger.warning(
                "steady state at rate %g: grid mass defect %.2g", rate, ss.mass_defect
            )
        self.lat.P = ss.field.data.copy()
        self.lat.check_edges()
        self.record_now(rate)

    # ------------------------------------------- long steps (continuation.py)
    def shear_until_steady(
        self, rate: float, tol: float, max_strain: float = 2e3
    ) -> None:
        """Time-step at `rate` in chunks of unit strain until sigma and Y settle."""
        self.flow.shear_until_steady(rate, tol, max_strain)

    def hold_stress(
        self,
        stress: float,
        duration: float,
        record: Record,
        steady_tol: float | None = None,
    ) -> None:
        """Hold the stress for `duration`, continued exactly once the flow is
        steady to `steady_tol` (:meth:`.SteadyFlow.hold_stress`)."""
        self.flow.hold_stress(stress, duration, record, steady_tol)

    def shear_for(
        self,
        rate: float,
        duration: float,
        record: Record,
        steady_tol: float | None = None,
    ) -> None:
        """Shear at `rate` for `duration`, continued exactly once the flow is
        steady (:meth:`.SteadyFlow.shear_for`)."""
        self.flow.shear_for(rate, duration, record, steady_tol)

    # -------------------------------------------------------------- time stepping
    def evolve(self, drive: Drive, duration: float, record: Record) -> None:
        """Advance under `drive` for `duration`, recording at `record`'s times
        (a long constant-rate shear, or a relaxation long after it settles,
        continued exactly once steady: :mod:`.long`)."""
        if drive.kind == KIND_RATE and drive.rate != 0.0:
            self.shear_for(drive.rate, duration, record)
            return
        t0 = self.lat.t
        rest = drive.kind == KIND_RATE
        t_settled = settle_time(self.model, self.lat, t0) if rest else math.inf
        settle = (t_settled, 0.0) if t_settled < t0 + duration else None
        self._evolve_at(drive, duration, t0 + record.offsets(duration), settle=settle)

    def _evolve_at(
        self,
        drive: Drive,
        duration: float,
        times: np.ndarray,
        keep: np.ndarray | None = None,
        settle: tuple[float, float] | None = None,
    ) -> None:
        """Advance under `drive` for `duration`, recording at the absolute `times`
        (of which only those in `keep` are kept, if given); `settle`: (time,
        rate) from which the state is stationary (:attr:`Engine.settled`)."""
        t0 = self.lat.t
        start = self.lat.copy()
        for _ in range(WIDENINGS):
            try:
                rows = self._solve(drive, t0, duration, times, settle)
                break
            except DomainError as err:
                self._widen(err, start)
                start = self.lat.copy()
        else:  # pragma: no cover - the widenings did not suffice
            raise RuntimeError("the domain could not be widened enough")
        if keep is not None:
            keep = np.asarray(keep, float)
            rows = [
                r
                for r in rows
                if np.any(np.abs(keep - r["time"]) <= 1e-12 * max(1.0, abs(r["time"])))
            ]
        self._add_rows(rows)

    def _solve(
        self,
        drive: Drive,
        t0: float,
        duration: float,
        times: np.ndarray,
        settle: tuple[float, float] | None = None,
    ) -> list[dict]:
        """Step the engine from event to event: record times, trackers, the end."""
        lat = self.lat
        lat.anchor = lat.x0  # report on the nodes' own grid during the step
        self._drive = drive
        engine = Engine(self.model, drive, Controls(rtol=self.accuracy.rtol))
        engine.interpreted_steps = self.accuracy.interpreted_steps
        engine.settled = settle
        frame_grid = self.node_grid()
        frames = self.kymographs.start(self._index, frame_grid)
        t_end = t0 + duration
        times = np.asarray(times, float)
        survivors = survivor_start(self.model, drive, lat)
        exact = None
        if survivors is not None:
            exact = stress_after(self.model, survivors, t0, lat.t)
        rows = []
        k = 0
        try:
            while True:
                # events closer than this are one; relative to the time now, not to
                # the step's end, so that a long step keeps its early records apart
                tol = TIME_RESOLUTION * max(abs(lat.t), 1e-300)
                while k < len(times) and times[k] - lat.t <= tol:
                    rows.append(engine.observables(lat))
                    if exact is not None:  # the survivor sum, to its last digit
                        rows[-1]["stress"] = exact
                    if frames is not None:
                        frames.append(ScalarField(frame_grid, lat.on_grid()), lat.t)
                    k += 1
                if lat.t >= t_end - tol:
                    break  # trackers due now see the state after any jump that follows
                self._handle_trackers(tol, rows)
                nxt = min(times[k] if k < len(times) else t_end, t_end)
                due = self.tracking.next_action
                if due - lat.t > tol and nxt - due > tol:
                    nxt = due
                engine.advance(lat, nxt)
                if survivors is not None:
                    exact = stress_after(self.model, survivors, t0, lat.t)
                    shift_to_stress(self.model, lat, exact)
        finally:
            if frames is not None:
                frames.end_writing()
            self.solver_steps += engine.steps
        lat.t = t_end
        self._drive = ShearRate(0.0)
        self.lat.anchor = self.anchor
        self.lat.shift(0.0)  # relabel onto the protocol grid
        if frames is not None:
            self.kymographs.keep(self._index, frames)
        return rows

    # ------------------------------------------------------------------ the grid
    def _widen(self, err: DomainError, start: Lattice) -> None:
        # double the grid: a flow far above yield may need several widenings
        self._pad(start, err.side, max(self.n, 16), reason=str(err))
        self.lat = start

    def _pad(self, lat: Lattice, side: str, pad: int, reason: str = "") -> None:
        """Add `pad` empty cells on `side` of the grid (and of `lat`)."""
        check_cells(self.n + pad, side, self.accuracy)
        if side == "lower":
            lat.P = np.concatenate([np.zeros(pad), lat.P])
            lat.x0 -= pad * lat.dl
            self.anchor -= pad * lat.dl
        else:
            lat.P = np.concatenate([lat.P, np.zeros(pad)])
        lat.anchor = self.anchor
        self.n += pad
        self._note_widened(side, pad, reason)
        if len(self.tracking):
            _logger.warning(
                "the run's grid changed; trackers are handed P on the wider grid "
                "from now on"
            )

    def _note_widened(self, side: str, pad: int, reason: str) -> None:
        """Note and log that the grid grew by `pad` cells on `side`."""
        note = f"step {self._index}: widened the {side} side by {pad} cells"
        self.widened.append(note)
        _logger.warning("%s%s", note, f" ({reason})" if reason else "")

    # ----------------------------------------------------------------- the loop
    def apply(self, index: int, step: Step) -> None:
        """Apply step `index` of the protocol, with its snapshots and record."""
        self._index = index
        t_start = self.lat.t
        row_start = len(self.rows)
        wall = _time.perf_counter()
        n_before = self.solver_steps
        steady_before = len(self.steady_from)
        self.snapshot(f"before {step.label}")
        step.apply(self)
        self.snapshot(f"after {step.label}")
        steady = self.steady_from[steady_before:]
        self.steps.append(
            StepRecord(
                index=index,
                kind=step.kind,
                label=step.label,
                t_start=t_start,
                t_end=self.lat.t,
                rows=slice(row_start, len(self.rows)),
                wall_time=_time.perf_counter() - wall,
                solver_steps=self.solver_steps - n_before,
                steady_from=steady[0][1] if steady else None,
            )
        )

    def result(self, protocol: Protocol, wall: float, resumed: int = 0) -> Result:
        """The record so far as a :class:`Result` (copies: the run goes on)."""
        return result_of(self, protocol, wall, resumed)


def check_cells(cells: int, side: str, acc: Accuracy) -> None:
    """Refuse a grid of more than the accuracy's `max_cells` (RuntimeError)."""
    if cells > acc.max_cells:
        msg = (
            f"the distribution needs {cells} cells on the {side} side, more "
            f"than max_cells={acc.max_cells}; use a coarser accuracy "
            "or raise max_cells"
        )
        raise RuntimeError(msg)


def survivor_start(model: EPPLY, drive: Drive, lat: Lattice) -> Lattice | None:
    """At zero rate under a symmetric well (no noise) the reborn elements carry
    no stress, so the stress is the survivor sum over the state at the step's
    start (exact, :func:`~epply_pde.response.survivor_stress`): a copy of that
    state `lat`, or None where that does not hold."""
    rest = drive.kind == KIND_RATE and drive.rate == 0.0
    if rest and model.well.symmetric and not model.alpha:
        return lat.copy()
    return None


def stress_after(model: EPPLY, start: Lattice, t0: float, t: float) -> float:
    """The exact stress at `t` of a relaxation from `start` at `t0` (the
    survivor sum)."""
    dt = [t - t0]
    return float(survivor_stress(model, start.x, start.P * start.dl, dt)[0])


def shift_to_stress(model: EPPLY, lat: Lattice, stress: float) -> None:
    """Give the state `lat` the exact `stress` of its relaxation.

    On a lattice offset from 0 the reborn part's quadrature carries a spurious
    stress (~1e-5 at the fast level); an exact sub-cell shift of P on its nodes
    (mass and first moment exact, the strain untouched) removes it, so the rows,
    the trackers, the frames and the final state are one state, at the exact
    stress (to the round-off of the state's first moment, ~1e-16)."""
    x, P, dl = lat.x, lat.P, lat.dl
    now = float((x * P).sum() * dl)
    delta = (stress / model.modulus - now) / float(P.sum() * dl)
    if delta != 0.0:
        x0 = lat.x0
        lat.x0 = x0 + delta
        lat.P = lat.values_on(x0)
        lat.x0 = x0


class Protocol:
    """A list of typed steps, applied in order.

    Args:
        steps: :class:`~epply_pde.protocols.steps.Step` objects or step strings
            (model units; see :mod:`.grammar`)
        initial: the starting state: ``"rest"`` (the fully relaxed state),
            ``"post_hop"`` (P = P0), a ScalarField, a Lattice, or a
            :class:`Result` to continue
    """

    def __init__(
        self, steps: Sequence[Step | str], *, initial: Initial = "rest"
    ) -> None:
        self.steps = [parse_step(s) for s in steps]
        if not self.steps:
            raise ValueError("a protocol needs at least one step")
        check_steps(self.steps)
        _check_initial(initial)
        self.initial = initial

    def __repr__(self) -> str:
        return f"Protocol([{', '.join(repr(s.label) for s in self.steps)}])"

    @property
    def duration(self) -> float:
        """The protocol's time-stepped duration (model time; 0 for jumps)."""
        return float(sum(getattr(s, "duration", None) or 0.0 for s in self.steps))

    def reach(self, model: EPPLY, initial: Initial | None = None) -> Reach:
        """Where P goes during the protocol, step by step (see :class:`Reach`)."""
        initial = self.initial if initial is None else initial
        reach = Reach.start(model, _state_arrays(model, initial))
        for step in self.steps:
            reach = step.reach(reach)
        return reach

    def grid_for(
        self,
        model: EPPLY,
        accuracy: str | Accuracy = "default",
        *,
        initial: Initial | None = None,
        **overrides: Any,
    ) -> CartesianGrid:
        """The grid this protocol needs for `model`: sized for where its steps move
        the material (see :func:`~epply_pde.grid.scene_grid`; `overrides` are its
        keyword options, e.g. ``cells_per_l0`` or ``max_cells``)."""
        return scene_grid(
            model, reach=self.reach(model, initial), accuracy=accuracy, **overrides
        )

    def run(
        self,
        model: EPPLY,
        *,
        initial: Initial | None = None,
        accuracy: str | Accuracy = "default",
        grid: CartesianGrid | None = None,
        tracker: object = None,
        kymograph: str | None = None,
        on_step: Callable[[Result], None] | None = None,
        resume: Result | None = None,
        gap: Gap | None = None,
    ) -> Result:
        """Run the protocol on `model`.

        Args:
            model: the material
            initial: the starting state (default: the protocol's), see the class
            accuracy: ``"fast"``, ``"default"``, ``"accurate"`` or an
                :class:`~epply_pde.Accuracy` (step tolerance, resolution, grid cap)
            grid: the grid (default: chosen for the scene by :meth:`grid_for`; a
                Result or Lattice to continue from brings its own)
            tracker: py-pde trackers for the whole run: one, a list, or py-pde's
                names ("progress"); each is handed P on the run's grid at its
                interrupts, with t the protocol's time
            kymograph: ``"memory"`` to keep exact P(l, t) frames of every
                time-stepped step at its record times (``Result.kymographs``), or
                an HDF5 path (one file per step, ``<stem>_step<i>.h5``)
            on_step: called with the :class:`Result` so far after every completed
                step (checkpoints: a scene run saves it, and resumes from it)
            resume: a Result of this protocol's first steps (from `on_step`):
                continue from its end, with its rows, as if never interrupted
            gap: an :class:`~epply_pde.gap.Gap`: run across a rheometer gap of
                layers (:mod:`epply_pde.gap.run`; the rows are the wall's, the
                layers' profiles are in ``Result.profiles``)

        Raises:
            ValueError: for a grid the accuracy's `max_cells` refuses (before
                anything is allocated), or a `resume` of another protocol
        """
        if not isinstance(model, EPPLY):
            msg = f"model must be an EPPLY instance, not {type(model).__name__}"
            raise TypeError(msg)
        acc = resolve_accuracy(accuracy)
        initial = self.initial if initial is None else initial
        _check_initial(initial)
        trackers = TrackerCollection.from_data(tracker)
        wall = _time.perf_counter()
        if resume is not None and gap is not None:
            raise ValueError("resume= does not continue a gap run yet; run it afresh")
        run, done = self._start(model, initial, acc, grid, trackers, kymograph,
                                resume, gap)  # fmt: skip
        run.start_trackers(run.t + sum(
            getattr(s, "duration", None) or 0.0 for s in self.steps[done:]
        ))  # fmt: skip
        try:
            for i in range(done, len(self.steps)):
                run.apply(i, self.steps[i])
                if on_step is not None:
                    on_step(run.result(self, _time.perf_counter() - wall, done))
        except BaseException as err:
            run.finish_trackers(False, f"{type(err).__name__}: {err}")
            raise
        run.finish_trackers(True, "Reached the end of the protocol")
        return run.result(self, _time.perf_counter() - wall, done)

    def _start(
        self,
        model: EPPLY,
        initial: Initial,
        acc: Accuracy,
        grid: CartesianGrid | None,
        trackers: TrackerCollection,
        kymograph: str | None,
        resume: Result | None,
        gap: Gap | None,
    ) -> tuple[Run, int]:
        """The run at its start (a resumed one, across a gap, or of one material
        point), and the number of steps already done."""
        options = {"trackers": trackers, "kymograph": kymograph}
        if resume is not None:
            return self._resumed(model, resume, acc, **options)
        if gap is not None:
            from ..gap.run import GapRun

            if grid is None and isinstance(initial, Result):
                grid = initial.grid
            grid = grid or self.grid_for(model, acc, initial=initial)
            return GapRun.start(model, gap, initial, grid, acc, **options), 0
        if grid is None and isinstance(initial, Result | Lattice):
            lat = initial_lattice(model, initial, None)
            grid = _lattice_grid(lat)  # continue on the lattice's own grid
        if grid is None:
            grid = self.grid_for(model, acc, initial=initial)
        model.check_rates(grid.cell_coords[:, 0], "on the run's grid")
        lattice = initial_lattice(model, initial, grid)
        check_stiffness(model, acc, lattice)
        run = Run(model, lattice, grid.shape[0], acc, **options)
        run.record_now()
        return run, 0

    def _resumed(
        self,
        model: EPPLY,
        part: Result,
        acc: Accuracy,
        *,
        trackers: TrackerCollection,
        kymograph: str | None,
    ) -> tuple[Run, int]:
        """A Run set to the end of `part`, the result of this protocol's first
        steps (:mod:`.checkpoint`), and their number."""
        done = steps_done(self.steps, part)
        lat = part.final.copy()
        grid = part.grid if part.grid is not None else _lattice_grid(lat)
        run = Run(model, lat, grid.shape[0], acc, trackers=trackers,
                  kymograph=kymograph)  # fmt: skip
        run.anchor = float(grid.cell_coords[0, 0])
        restore(run, part)
        return run, done


def _lattice_grid(lat: Lattice) -> CartesianGrid:
    """The grid of `lat`'s own cells (from its anchor)."""
    lo = lat.anchor - 0.5 * lat.dl
    return CartesianGrid([[lo, lo + len(lat.P) * lat.dl]], [len(lat.P)])


def _check_initial(initial: object) -> None:
    """Refuse an unknown name of a starting state (ValueError)."""
    if isinstance(initial, str) and initial not in INITIAL_STATES:
        msg = (
            f"initial={initial!r}: use one of {INITIAL_STATES}, a field, a Lattice "
            "or a Result"
        )
        raise ValueError(msg)


__all__ = ["INITIAL_STATES", "Protocol", "Run", "initial_lattice"]

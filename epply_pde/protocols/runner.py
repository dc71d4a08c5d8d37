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
from pathlib import Path

import numpy as np
from pde import CartesianGrid, ScalarField
from pde.trackers.base import TrackerCollection

from ..accuracy import Accuracy
from ..accuracy import resolve as resolve_accuracy
from ..drives import KIND_RATE, HoldStress, ShearRate
from ..engine import (
    EDGE_CELLS,
    EDGE_MASS,
    Controls,
    DomainError,
    Engine,
    Lattice,
    hold_rate,
    lattice_from_field,
)
from ..engine.stepper import observables
from ..grid import FLOWS_FAR, Reach, check_stiffness, scene_grid
from ..model import EPPLY
from ..response import survivor_stress
from ..steady import steady_state
from ..trackers import COLUMNS, kymograph_storage
from .grammar import parse_step
from .long import (
    FLOW_TOL,
    LONG_SHEAR,
    SHEAR_TOL,
    TIME_RESOLUTION,
    check_steps,
    flows_far_stress,
    hold_steady_rate,
    settle_time,
)
from .result import Result, Snapshot, StepRecord
from .steps import Record, Step

_logger = logging.getLogger(__name__)

INITIAL_STATES = ("rest", "post_hop")
WIDENINGS = 6  # a step that needs more widenings of the grid fails


def initial_lattice(model: EPPLY, initial, grid: CartesianGrid | None) -> Lattice:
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


def _state_arrays(model, initial):
    """(x, P, stress) of a given starting state, or None for the named ones."""
    if isinstance(initial, str):
        return None
    lat = initial_lattice(model, initial, None)
    x, P = lat.x, lat.P
    return x, P, float(model.modulus * (x * P).sum() * lat.dl)


class Run:
    """The state of a protocol run, and the operations steps apply to it."""

    def __init__(self, model, lattice, grid_n, acc: Accuracy, *, trackers, kymograph):
        self.model = model
        self.lat = lattice
        self.n = grid_n
        self.anchor = lattice.anchor
        self.accuracy = acc
        self.kymograph = kymograph
        self.trackers = trackers
        self.rows: list[dict] = []
        self.steps: list[StepRecord] = []
        self.snapshots: list[Snapshot] = []
        self.kymographs: dict[int, object] = {}
        self.widened: list[str] = []
        self.steady_from: list[tuple[int, float]] = []  # (step, time) of steady flow
        self.solver_steps = 0
        self.solver_info: dict = {}
        self._index = -1
        self._next_action = math.inf
        self._drive = ShearRate(0.0)  # the drive of the step being run

    # --------------------------------------------------------------- bookkeeping
    @property
    def t(self) -> float:
        return self.lat.t

    @property
    def grid(self) -> CartesianGrid:
        """The run's grid: the cells the lattice is relabelled onto."""
        lo = self.anchor - 0.5 * self.lat.dl
        return CartesianGrid([[lo, lo + self.n * self.lat.dl]], [self.n])

    def observables(self, shear_rate=0.0) -> dict[str, float]:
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

    def _add_rows(self, rows):
        for r in rows:
            self.rows.append({**r, "step": self._index})

    def record_now(self, shear_rate=0.0):
        self._add_rows([self.observables(shear_rate)])

    def snapshot(self, label: str):
        lat = self.lat
        self.snapshots.append(
            Snapshot(label, lat.t, self._index, lat.x.copy(), lat.P.copy())
        )

    def node_grid(self) -> CartesianGrid:
        lat = self.lat
        lo = lat.x0 - 0.5 * lat.dl
        return CartesianGrid([[lo, lo + self.n * lat.dl]], [self.n])

    # ------------------------------------------------------------------ trackers
    def field(self) -> ScalarField:
        """P on the run's grid (exact in mass and stress, see Lattice.values_on).

        One field, updated in place as py-pde's controller does (a new one only if
        the grid was widened), so a tracker holding it sees the present state."""
        data = self.lat.values_on(self.anchor)
        f = getattr(self, "_field", None)
        if f is None or f.data.shape != data.shape:
            self._field = f = ScalarField(self.grid, data, label="P")
        else:
            f.data[:] = data
        return f

    def start_trackers(self, t_end) -> None:
        info = {
            "controller": {"t_start": self.lat.t, "t_end": t_end},
            "solver": self.solver_info,
            "protocol": {"rows": self.rows},
        }
        self._info = info
        self.solver_info["observables"] = self.observables()
        if len(self.trackers):
            self._next_action = self.trackers.initialize(self.field(), info)

    def _handle_trackers(self, atol, rows=None, obs=None) -> None:
        """Hand P to the trackers due at the present time, with the observables
        StressTracker reads: those of the last row at this time (of the step's
        `rows`, else of the run's), the row the same state produced, so a tracker
        and the rows agree; else those of the state."""
        t = self.lat.t
        if len(self.trackers) and t > self._next_action - atol:
            if obs is None:
                obs = self._row_at(t, atol, rows)
            self.solver_info["observables"] = obs
            self._next_action = self.trackers.handle(self.field(), t, atol=atol)

    def _row_at(self, t, atol, rows) -> dict[str, float]:
        """The observables of the last row at time `t`, or of the state."""
        last = rows[-1] if rows else (self.rows[-1] if self.rows else None)
        if last is not None and abs(last["time"] - t) <= atol:
            return {**{c: last[c] for c in COLUMNS}, "time": t}
        return observables(self.model, self._drive, self.lat)

    def finish_trackers(self, successful: bool, reason: str) -> None:
        if not len(self.trackers):
            return
        t = self.lat.t
        ctl = self._info["controller"]
        ctl.update(t_final=t, successful=successful, stop_reason=reason)
        try:
            if successful:
                self._handle_trackers(TIME_RESOLUTION * max(abs(t), 1e-300))
        finally:
            self._info["state"] = self.field()
            self.trackers.finalize(info=self._info)

    # --------------------------------------------------------- instantaneous steps
    def strain_step(self, strain: float) -> None:
        self._jump(strain)
        self.record_now()

    def elastic_jump_to(self, stress: float) -> None:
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
        ss = steady_state(self.model, rate, self.node_grid())
        if ss.mass_defect > 1e-6:
            _logger.warning(
                "steady state at rate %g: grid mass defect %.2g", rate, ss.mass_defect
            )
        self.lat.P = ss.field.data.copy()
        self.lat.check_edges()
        self.record_now(rate)

    def shear_until_steady(self, rate: float, tol: float, max_strain: float = 2e3):
        """Time-step at `rate` in chunks of unit strain until sigma and Y settle."""
        chunk = self.model.l_y / abs(rate)
        prev = None
        strained = 0.0
        while True:
            self.evolve(ShearRate(rate), chunk, Record(spacing="linear", points=4))
            strained += self.model.l_y
            obs = self.observables()
            now = np.array([obs["stress"], obs["yield_rate"]])
            if prev is not None and np.all(np.abs(now - prev) <= tol * np.abs(now)):
                return
            if strained > max_strain:
                msg = f"no steady state within a strain of {max_strain:g} at {rate:g}"
                raise RuntimeError(msg)
            prev = now

    def hold_stress(self, stress, duration, record, steady_tol=None) -> None:
        """Hold the stress for `duration`; with `steady_tol`, stop time-stepping once
        the flow is steady and continue it exactly (:meth:`_until_steady_flow`).

        Only holds whose steady flow would strain the material by more than
        FLOWS_FAR are chunked (the chunks restart the step-size control, a change
        at the step tolerance); the others, the zero-stress training and creep
        below or near the yield stress among them, are one time-stepped run
        exactly as with ``steady_tol=None``. With a kymograph the hold is always
        time-stepped in full (the frames need it).
        """
        drive = HoldStress(stress)
        t0 = self.lat.t
        t_end = t0 + duration
        times = t0 + record.offsets(duration)
        t_settled = settle_time(self.model, self.lat, t0) if steady_tol else math.inf
        if (
            not steady_tol
            or self.kymograph is not None
            or not self._flows_far(stress, duration)
        ):
            settle = None
            if t_settled < t_end:  # stationary long before the end (see .long)
                settle = (t_settled, hold_steady_rate(self.model, stress))
            self._evolve_at(drive, duration, times, settle=settle)
            return

        def state():
            gdot = hold_rate(self.model, self.lat)
            return gdot, np.array([gdot, self.observables()["yield_rate"]])

        near = []  # chunk ends whose flow is within FLOW_TOL of the exact one

        def exact(mean_rate, now):
            if t_settled <= self.lat.t or self._near_steady(
                stress, mean_rate, now[1], near
            ):
                return hold_steady_rate(self.model, stress)
            return None

        self._until_steady_flow(drive, duration, times, steady_tol, state, exact)

    def shear_for(self, rate, duration, record, steady_tol=None) -> None:
        """Shear at `rate` for `duration`; once the flow is steady (the stress and
        the yield rate settled to `steady_tol` between chunk ends) stop
        time-stepping and continue it exactly, as :meth:`hold_stress` does.

        Only a shear that strains the material by more than FLOWS_FAR (with
        `steady_tol`) or LONG_SHEAR (without: the tolerance is then SHEAR_TOL, or
        1e-2 of the step tolerance if larger, see :mod:`.long`) is chunked; with a
        kymograph it is time-stepped in full.
        """
        drive = ShearRate(rate)
        t0 = self.lat.t
        times = t0 + record.offsets(duration)
        strain = abs(rate) * duration
        far = strain > (FLOWS_FAR if steady_tol else LONG_SHEAR) * self.model.l_y
        if rate == 0.0 or self.kymograph is not None or not far:
            self._evolve_at(drive, duration, times)
            return
        tol = steady_tol or max(SHEAR_TOL, 1e-2 * self.accuracy.rtol)
        t_settled = settle_time(self.model, self.lat, t0)

        def state():
            obs = self.observables(rate)
            return rate, np.array([obs["stress"], obs["yield_rate"]])

        def exact(mean_rate, now):
            return rate if t_settled <= self.lat.t else None

        self._until_steady_flow(drive, duration, times, tol, state, exact)

    def _until_steady_flow(
        self, drive, duration, times, steady_tol, state, exact
    ) -> None:
        """Time-step `drive` in chunks until steady, then continue exactly.

        Each chunk is at least as long as the time already run and at least a
        unit strain at the present rate. When two successive chunk ends give the
        same `state()` measures (relative `steady_tol`), P is stationary to that
        tolerance, and the rest is steady flow: the stress stays where it is, the
        rate and Y too, and the strain grows linearly. A long flow then costs what
        its transient costs, not a time-stepped flow of thousands of strain units.

        Args:
            state: () -> (shear rate now, the array of measures compared)
            exact: (the chunk's mean rate, the measures) -> the exact steady rate
                to continue at from now, or None (not known steady yet)
        """
        ly = self.model.l_y
        t0 = self.lat.t
        t_end = t0 + duration
        prev = None
        t = t0
        while t < t_end:
            strain0, t_chunk = self.lat.strain, t
            gdot, _ = state()
            chunk = max(t - t0, ly / abs(gdot) if gdot != 0 else math.inf)
            stop = t_end if chunk >= t_end - t else t + chunk
            inside = times[(times > t) & (times < stop)]
            wanted = times[(times >= t if t == t0 else times > t) & (times <= stop)]
            self._evolve_at(
                drive, stop - t, np.concatenate([[t], inside, [stop]]), keep=wanted
            )
            t = self.lat.t
            gdot, now = state()
            if prev is not None and t < t_end:
                if np.all(np.abs(now - prev) <= steady_tol * np.abs(now)):
                    self._continue_steady_flow(gdot, t_end, times[times > t])
                    return
            rate = exact((self.lat.strain - strain0) / (t - t_chunk), now)
            if t < t_end and rate is not None:
                self._continue_steady_flow(rate, t_end, times[times > t])
                return
            prev = now

    def _near_steady(self, stress, mean_rate, yield_rate, near: list) -> bool:
        """Whether the last two of at least 8 chunks of a hold flowing far ended
        within FLOW_TOL of its exact steady flow (chunk-mean rate, yield rate): a
        steady flow whose time-stepped rate is noisier than steady_tol."""
        near.append(None)
        if len(near) < 8:
            return False
        if not hasattr(self, "_exact_flow") or self._exact_flow[0] != stress:
            rate = hold_steady_rate(self.model, stress)
            y = steady_state(self.model, rate, rtol=1e-7).yield_rate if rate else 0.0
            self._exact_flow = (stress, rate, y)
        _, rate, y = self._exact_flow
        near[-1] = abs(mean_rate - rate) <= FLOW_TOL * abs(rate) and abs(
            yield_rate - y
        ) <= FLOW_TOL * abs(y)
        return bool(near[-1] and near[-2])

    def _flows_far(self, stress, duration) -> bool:
        """Whether steady flow at `stress` would strain the material by more than
        FLOWS_FAR in `duration`: only such holds are worth chunking. The others
        (training at zero stress, creep below or near the yield stress) stay one
        time-stepped run, bit for bit as without the steady-flow test, so that a
        fit sees no chunk boundaries move with its parameters."""
        m = self.model
        if stress == 0 or (stress < 0 and not m.well.symmetric):
            return False
        # the flow curve is monotonic: above sigma(rate) the steady rate is faster
        return abs(stress) > flows_far_stress(m, duration)

    def _continue_steady_flow(self, gdot, t_end, times) -> None:
        """Steady flow from now to `t_end`: rows at `times`, then the end state."""
        lat = self.lat
        t1, strain1 = lat.t, lat.strain
        obs = self.observables()

        def at(t):
            return {**obs, "time": float(t), "strain": strain1 + gdot * (t - t1),
                    "shear_rate": gdot}  # fmt: skip

        self._add_rows([at(t) for t in times])
        tol = TIME_RESOLUTION * max(abs(t_end), 1e-300)
        while len(self.trackers) and self._next_action < t_end - tol:
            # trackers due during the steady flow (from its start on) see it then
            lat.t = max(self._next_action, t1)
            lat.strain = strain1 + gdot * (lat.t - t1)
            self._handle_trackers(tol, obs=at(lat.t))
        lat.t = t_end
        lat.strain = strain1 + gdot * (t_end - t1)
        self.steady_from.append((self._index, float(t1)))
        _logger.info(
            "step %d: steady flow at rate %.6g from t = %.6g; continued exactly",
            self._index, gdot, t1,
        )  # fmt: skip

    # -------------------------------------------------------------- time stepping
    def evolve(self, drive, duration: float, record) -> None:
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

    def _evolve_at(self, drive, duration: float, times, keep=None, settle=None):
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

    def _solve(self, drive, t0, duration, times, settle=None):
        """Step the engine from event to event: record times, trackers, the end."""
        lat = self.lat
        lat.anchor = lat.x0  # report on the nodes' own grid during the step
        self._drive = drive
        engine = Engine(self.model, drive, Controls(rtol=self.accuracy.rtol))
        engine.interpreted_steps = self.accuracy.interpreted_steps
        engine.settled = settle
        frame_grid = self.node_grid()
        frames = self._start_frames(frame_grid)
        t_end = t0 + duration
        times = np.asarray(times, float)
        survivors = self._survivors(drive)
        exact = None if survivors is None else self._stress_after(survivors, t0)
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
                if self._next_action - lat.t > tol and nxt - self._next_action > tol:
                    nxt = self._next_action
                engine.advance(lat, nxt)
                if survivors is not None:
                    exact = self._stress_after(survivors, t0)
                    self._shift_to_stress(exact)
        finally:
            if frames is not None:
                frames.end_writing()
            self.solver_steps += engine.steps
        lat.t = t_end
        self._drive = ShearRate(0.0)
        self.lat.anchor = self.anchor
        self.lat.shift(0.0)  # relabel onto the protocol grid
        if frames is not None:
            self.kymographs[self._index] = frames
        return rows

    def _survivors(self, drive) -> Lattice | None:
        """At zero rate under a symmetric well (no noise) the reborn elements carry
        no stress, so the stress is the survivor sum over the state at the step's
        start (exact, :func:`~epply_pde.response.survivor_stress`): that state, or
        None where that does not hold."""
        m = self.model
        rest = drive.kind == KIND_RATE and drive.rate == 0.0
        if rest and m.well.symmetric and not m.alpha:
            return self.lat.copy()
        return None

    def _stress_after(self, start: Lattice, t0: float) -> float:
        """The exact stress now of a relaxation from `start` at `t0` (the
        survivor sum)."""
        dt = [self.lat.t - t0]
        return float(survivor_stress(self.model, start.x, start.P * start.dl, dt)[0])

    def _shift_to_stress(self, stress: float) -> None:
        """Give the state the exact `stress` of its relaxation.

        On a lattice offset from 0 the reborn part's quadrature carries a spurious
        stress (~1e-5 at the fast level); an exact sub-cell shift of P on its nodes
        (mass and first moment exact, the strain untouched) removes it, so the rows,
        the trackers, the frames and the final state are one state, at the exact
        stress (to the round-off of the state's first moment, ~1e-16)."""
        lat = self.lat
        x, P, dl = lat.x, lat.P, lat.dl
        now = float((x * P).sum() * dl)
        delta = (stress / self.model.modulus - now) / float(P.sum() * dl)
        if delta != 0.0:
            x0 = lat.x0
            lat.x0 = x0 + delta
            lat.P = lat.values_on(x0)
            lat.x0 = x0

    def _start_frames(self, grid):
        """The kymograph storage of this step: exact frames on the nodes' grid."""
        if self.kymograph is None:
            return None
        path = None
        if self.kymograph != "memory":
            p = Path(self.kymograph)
            path = p.with_name(f"{p.stem}_step{self._index}{p.suffix or '.h5'}")
            if path.exists():
                path.unlink()
        storage = kymograph_storage(path)
        storage.start_writing(ScalarField(grid, label="P"))
        return storage

    def _widen(self, err: DomainError, start: Lattice) -> None:
        # double the grid: a flow far above yield may need several widenings
        self._pad(start, err.side, max(self.n, 16), reason=str(err))
        self.lat = start

    def _pad(self, lat: Lattice, side: str, pad: int, reason: str = "") -> None:
        """Add `pad` empty cells on `side` of the grid (and of `lat`)."""
        if self.n + pad > self.accuracy.max_cells:
            msg = (
                f"the distribution needs {self.n + pad} cells on the {side} side, more "
                f"than max_cells={self.accuracy.max_cells}; use a coarser accuracy "
                "or raise max_cells"
            )
            raise RuntimeError(msg)
        if side == "lower":
            lat.P = np.concatenate([np.zeros(pad), lat.P])
            lat.x0 -= pad * lat.dl
            self.anchor -= pad * lat.dl
        else:
            lat.P = np.concatenate([lat.P, np.zeros(pad)])
        lat.anchor = self.anchor
        self.n += pad
        note = f"step {self._index}: widened the {side} side by {pad} cells"
        self.widened.append(note)
        _logger.warning("%s%s", note, f" ({reason})" if reason else "")
        if len(self.trackers):
            _logger.warning(
                "the run's grid changed; trackers are handed P on the wider grid "
                "from now on"
            )

    # ----------------------------------------------------------------- the loop
    def apply(self, index: int, step: Step) -> None:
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

    def result(self, protocol, wall: float, resumed: int = 0) -> Result:
        """The record so far as a :class:`Result` (copies: the run goes on)."""
        columns = {c: np.array([r[c] for r in self.rows]) for c in COLUMNS}
        columns["step"] = np.array([r["step"] for r in self.rows], int)
        info = {
            "accuracy": self.accuracy.name,
            "rtol": self.accuracy.rtol,
            "cells": self.n,
            "dl": self.lat.dl,
            "widened": list(self.widened),
            "wall_time": wall,
            "solver_steps": self.solver_steps,
            "resumed_from": resumed,
        }
        return Result(
            model=self.model,
            protocol=protocol,
            columns=columns,
            steps=list(self.steps),
            final=self.lat.copy(),
            snapshots=list(self.snapshots),
            kymographs=dict(self.kymographs),
            info=info,
            grid=self.grid,
        )


class Protocol:
    """A list of typed steps, applied in order.

    Args:
        steps: :class:`~epply_pde.protocols.steps.Step` objects or step strings
            (model units; see :mod:`.grammar`)
        initial: the starting state: ``"rest"`` (the fully relaxed state),
            ``"post_hop"`` (P = P0), a ScalarField, a Lattice, or a
            :class:`Result` to continue
    """

    def __init__(self, steps: Sequence[Step | str], *, initial="rest"):
        self.steps = [parse_step(s) for s in steps]
        if not self.steps:
            raise ValueError("a protocol needs at least one step")
        check_steps(self.steps)
        _check_initial(initial)
        self.initial = initial

    def __repr__(self):
        return f"Protocol([{', '.join(repr(s.label) for s in self.steps)}])"

    @property
    def duration(self) -> float:
        """The protocol's time-stepped duration (model time; 0 for jumps)."""
        return float(sum(getattr(s, "duration", None) or 0.0 for s in self.steps))

    def reach(self, model: EPPLY, initial=None) -> Reach:
        """Where P goes during the protocol, step by step (see :class:`Reach`)."""
        initial = self.initial if initial is None else initial
        reach = Reach.start(model, _state_arrays(model, initial))
        for step in self.steps:
            reach = step.reach(reach)
        return reach

    def grid_for(
        self, model: EPPLY, accuracy="default", *, initial=None, **overrides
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
        initial=None,
        accuracy: str | Accuracy = "default",
        grid: CartesianGrid | None = None,
        tracker=None,
        kymograph: str | None = None,
        on_step: Callable[[Result], None] | None = None,
        resume: Result | None = None,
        gap=None,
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
        if resume is not None:
            run, done = self._resumed(model, resume, acc, trackers, kymograph)
        elif gap is not None:
            from ..gap.run import GapRun

            if grid is None and isinstance(initial, Result):
                grid = initial.grid
            grid = grid or self.grid_for(model, acc, initial=initial)
            run = GapRun.start(model, gap, initial, grid, acc, trackers=trackers,
                               kymograph=kymograph)  # fmt: skip
            done = 0
        else:
            if grid is None and isinstance(initial, Result | Lattice):
                lat = initial_lattice(model, initial, None)
                grid = _lattice_grid(lat)  # continue on the lattice's own grid
            if grid is None:
                grid = self.grid_for(model, acc, initial=initial)
            model.check_rates(grid.cell_coords[:, 0], "on the run's grid")
            lattice = initial_lattice(model, initial, grid)
            check_stiffness(model, acc, lattice)
            run = Run(model, lattice, grid.shape[0], acc, trackers=trackers,
                      kymograph=kymograph)  # fmt: skip
            run.record_now()
            done = 0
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

    def _resumed(self, model, part: Result, acc, trackers, kymograph):
        """A Run set to the end of `part`, the result of this protocol's first
        steps."""
        done = len(part.steps)
        labels = [s.label for s in self.steps[:done]]
        if done > len(self.steps) or [s.label for s in part.steps] != labels:
            msg = (
                "resume: the partial result is of another protocol ("
                + ", ".join(s.label for s in part.steps)
                + "); run it afresh"
            )
            raise ValueError(msg)
        lat = part.final.copy()
        grid = part.grid if part.grid is not None else _lattice_grid(lat)
        run = Run(model, lat, grid.shape[0], acc, trackers=trackers,
                  kymograph=kymograph)  # fmt: skip
        run.anchor = float(grid.cell_coords[0, 0])
        cols = part.columns
        run.rows = [
            {**{c: float(cols[c][i]) for c in COLUMNS}, "step": int(cols["step"][i])}
            for i in range(len(cols["time"]))
        ]
        run.steps = list(part.steps)
        run.snapshots = list(part.snapshots)
        run.kymographs = dict(part.kymographs)
        run.widened = list(part.info.get("widened", []))
        run.solver_steps = part.info.get("solver_steps", 0)
        return run, done


def _lattice_grid(lat: Lattice) -> CartesianGrid:
    lo = lat.anchor - 0.5 * lat.dl
    return CartesianGrid([[lo, lo + len(lat.P) * lat.dl]], [len(lat.P)])


def _check_initial(initial) -> None:
    if isinstance(initial, str) and initial not in INITIAL_STATES:
        msg = (
            f"initial={initial!r}: use one of {INITIAL_STATES}, a field, a Lattice "
            "or a Result"
        )
        raise ValueError(msg)


__all__ = ["INITIAL_STATES", "Protocol", "Run", "initial_lattice"]

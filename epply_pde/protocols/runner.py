"""Run a protocol: a list of typed steps applied in order to one material.

Each time-stepped step is one py-pde ``Controller`` run of an
:class:`~epply_pde.EPPLYPDE` with the ``"epply"`` solver and py-pde trackers
(:class:`~epply_pde.trackers.StressTracker`, optional kymograph storage, live plots,
a progress bar). The solver's kernels are compiled once per process, so a protocol
of many steps pays no compilation per step. Between steps the exact internal state
is carried over, never an interpolated one.
"""

from __future__ import annotations

import logging
import math
import time as _time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pde import CartesianGrid, ScalarField
from pde.solvers import Controller
from pde.trackers.interrupts import FixedInterrupts

from ..drives import KIND_RATE, HoldStress, ShearRate, hold_rate
from ..engine import EDGE_CELLS, EDGE_MASS, DomainError, Lattice, node_arrays
from ..grid import MAX_CELLS, scene_grid
from ..model import EPPLY
from ..pde import EPPLYPDE
from ..solvers import EPPLYSolver, lattice_from_field, preset
from ..steady import flow_curve, rest_state, steady_state
from ..trackers import COLUMNS, LivePlotTracker, StressTracker, kymograph_tracker
from .result import Result, Snapshot, StepRecord
from .steps import Hold, Oscillate, Shear, Step, StepStrain, parse_step

_logger = logging.getLogger(__name__)

INITIAL_STATES = ("rest", "post_hop")


def _estimate_strain_range(model: EPPLY, steps: Sequence[Step]) -> tuple[float, float]:
    """Walk the steps and bound how far the material is moved from its centre."""
    offset, lo, hi = 0.0, 0.0, 0.0
    sigma = 0.0
    G = model.modulus
    for step in steps:
        if isinstance(step, Shear):
            if step.until_steady or step.duration * abs(step.rate) > 2 * model.l_y:
                sigma = float(flow_curve(model, [step.rate])[0]) if step.rate else 0.0
                offset = 0.0
            else:
                offset += step.rate * step.duration
                sigma += G * step.rate * step.duration
        elif isinstance(step, Hold):
            offset += (step.stress - sigma) / G
            sigma = step.stress
        elif isinstance(step, StepStrain):
            offset += step.strain
            sigma += G * step.strain
        elif isinstance(step, Oscillate):
            lo, hi = min(lo, offset - step.amplitude), max(hi, offset + step.amplitude)
        lo, hi = min(lo, offset), max(hi, offset)
    return lo, hi


STEADY_STRAIN = 50.0
"""A stress hold is checked for steady flow only if steady flow at its stress would
strain the material by more than this (in l_y) over the hold."""


class Run:
    """The state of a protocol run, and the operations steps apply to it."""

    def __init__(
        self,
        model,
        lattice,
        grid_n,
        settings,
        *,
        kymograph,
        live_plot,
        progress,
        max_cells,
    ):
        self.model = model
        self.lat = lattice
        self.n = grid_n
        self.anchor = lattice.anchor
        self.settings = settings
        self.kymograph = kymograph
        self.live_plot = live_plot
        self.progress = progress
        self.max_cells = max_cells
        self.rows: list[dict] = []
        self.steps: list[StepRecord] = []
        self.snapshots: list[Snapshot] = []
        self.kymographs: dict[int, object] = {}
        self.widened: list[str] = []
        self.steady_from: list[tuple[int, float]] = []  # (step, time) of steady flow
        self.solver_steps = 0
        self._index = -1
        self._label = ""

    # --------------------------------------------------------------- bookkeeping
    @property
    def t(self) -> float:
        return self.lat.t

    def observables(self) -> dict[str, float]:
        lat, m = self.lat, self.model
        x, P, dl = lat.x, lat.P, lat.dl
        r = m.rate(x)
        return {
            "time": lat.t,
            "strain": lat.strain,
            "stress": float(m.modulus * (x * P).sum() * dl),
            "shear_rate": 0.0,
            "yield_rate": float((r * P).sum() * dl),
            "mass": float(P.sum() * dl),
        }

    def _add_rows(self, rows):
        for r in rows:
            self.rows.append({**r, "step": self._index})

    def record_now(self, shear_rate=0.0):
        obs = self.observables()
        obs["shear_rate"] = float(shear_rate)
        self._add_rows([obs])

    def snapshot(self, label: str):
        lat = self.lat
        self.snapshots.append(
            Snapshot(
                label=label,
                time=lat.t,
                step=self._index,
                x=lat.x.copy(),
                P=lat.P.copy(),
            )
        )

    def field(self) -> ScalarField:
        """The present state on a grid whose cells are the lattice nodes (exact)."""
        return ScalarField(self.node_grid(), self.lat.P.copy(), label="P")

    def node_grid(self) -> CartesianGrid:
        lat = self.lat
        lo = lat.x0 - 0.5 * lat.dl
        return CartesianGrid([[lo, lo + self.n * lat.dl]], [self.n])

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
        from .steps import Record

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
        the flow is steady and continue it exactly.

        The hold is time-stepped in chunks, each at least as long as the time
        already held and at least a unit strain at the present rate. When two
        successive chunk ends give a shear rate and a yield rate equal to
        `steady_tol` (relative), P is stationary to that tolerance, and the rest
        of the hold is steady flow: the stress stays on the target, the rate and Y
        stay where they are, and the strain grows linearly.
        A creep far above the yield stress then costs what its transient costs, not
        a time-stepped flow of thousands of strain units. Only holds whose steady
        flow would strain the material by more than STEADY_STRAIN are chunked
        (the chunks restart the step-size control, a change at the step tolerance);
        the others, the zero-stress training and creep below or near the yield
        stress among them, are one time-stepped run exactly as with
        ``steady_tol=None``. With a kymograph the hold is always time-stepped in
        full (the frames need it).
        """
        drive = HoldStress(stress)
        t0 = self.lat.t
        t_end = t0 + duration
        times = t0 + record.offsets(duration)
        if (
            not steady_tol
            or self.kymograph is not None
            or not self._flows_far(stress, duration)
        ):
            self._evolve_at(drive, duration, times)
            return
        ly = self.model.l_y
        prev = None
        t = t0
        while t < t_end:
            gdot = self._hold_rate()
            chunk = max(t - t0, ly / abs(gdot) if gdot != 0 else math.inf)
            stop = t_end if chunk >= t_end - t else t + chunk
            inside = times[(times > t) & (times < stop)]
            wanted = times[(times >= t if t == t0 else times > t) & (times <= stop)]
            self._evolve_at(
                drive, stop - t, np.concatenate([[t], inside, [stop]]), keep=wanted
            )
            t = self.lat.t
            obs = self.observables()
            now = np.array([self._hold_rate(), obs["yield_rate"]])
            if prev is not None and t < t_end:
                if np.all(np.abs(now - prev) <= steady_tol * np.abs(now)):
                    self._continue_steady_flow(now[0], t_end, times[times > t])
                    return
            prev = now

    def _flows_far(self, stress, duration) -> bool:
        """Whether steady flow at `stress` would strain the material by more than
        STEADY_STRAIN in `duration`: only such holds are worth chunking. The others
        (training at zero stress, creep below or near the yield stress) stay one
        time-stepped run, bit for bit as without the steady-flow test, so that a
        fit sees no chunk boundaries move with its parameters."""
        m = self.model
        if stress == 0 or (stress < 0 and not m.well.symmetric):
            return False
        rate = math.copysign(STEADY_STRAIN * m.l_y / duration, stress)
        # the flow curve is monotonic: above sigma(rate) the steady rate is faster
        return abs(stress) > abs(steady_state(m, rate, rtol=1e-7).stress)

    def _hold_rate(self) -> float:
        """The shear rate the exact control law gives the present state."""
        lat = self.lat
        r, p0 = node_arrays(self.model, lat.x, lat.dl)
        return float(hold_rate(lat.x, lat.P, r, p0, lat.dl))

    def _continue_steady_flow(self, gdot, t_end, times) -> None:
        """Steady flow from now to `t_end`: rows at `times`, then the end state."""
        lat = self.lat
        t1, strain1 = lat.t, lat.strain
        obs = self.observables()
        rows = []
        for t in times:
            rows.append(
                {**obs, "time": float(t), "strain": strain1 + gdot * (t - t1),
                 "shear_rate": gdot}
            )  # fmt: skip
        self._add_rows(rows)
        lat.t = t_end
        lat.strain = strain1 + gdot * (t_end - t1)
        self.steady_from.append((self._index, float(t1)))
        _logger.info(
            "step %d: steady flow at rate %.6g from t = %.6g; continued exactly",
            self._index, gdot, t1,
        )  # fmt: skip

    # -------------------------------------------------------------- time stepping
    def evolve(self, drive, duration: float, record) -> None:
        """Advance under `drive` for `duration`, recording at `record`'s times."""
        self._evolve_at(drive, duration, self.lat.t + record.offsets(duration))

    def _evolve_at(self, drive, duration: float, times, keep=None) -> None:
        """Advance under `drive` for `duration`, recording at the absolute `times`
        (of which only those in `keep` are kept, if given)."""
        t0 = self.lat.t
        start = self.lat.copy()
        for _ in range(6):
            try:
                rows = self._solve(drive, t0, duration, times)
                break
            except DomainError as err:
                self._widen(err, start)
                start = self.lat.copy()
        else:  # pragma: no cover - six widenings did not suffice
            raise RuntimeError("the domain could not be widened enough")
        if drive.kind == KIND_RATE and drive.rate == 0.0 and self.model.well.symmetric:
            # exact survivor sum: reborn elements are symmetric at zero rate
            x, P, dl = start.x, start.P, start.dl
            r = self.model.rate(x)
            G = self.model.modulus
            for row in rows:
                row["stress"] = float(
                    G * (x * P * np.exp(-r * (row["time"] - t0))).sum() * dl
                )
        if keep is not None:
            keep = np.asarray(keep, float)
            scale = 1e-12 * max(1.0, abs(t0 + duration))
            rows = [r for r in rows if np.any(np.abs(keep - r["time"]) <= scale)]
        self._add_rows(rows)

    def _solve(self, drive, t0, duration, times):
        lat = self.lat
        lat.anchor = lat.x0  # report on the nodes' own grid during the step
        field = ScalarField(self.node_grid(), lat.P.copy(), label="P")
        eq = EPPLYPDE(self.model, drive, t_start=t0)
        solver = EPPLYSolver(eq, rtol=self.settings["rtol"], lattice=lat)
        stress_tracker = StressTracker(eq, FixedInterrupts(times))
        trackers = [stress_tracker]
        if self.kymograph is not None:
            path = None
            if self.kymograph != "memory":
                p = Path(self.kymograph)
                path = p.with_name(f"{p.stem}_step{self._index}{p.suffix or '.h5'}")
                if path.exists():
                    path.unlink()
            kt = kymograph_tracker(FixedInterrupts(times), path)
            trackers.append(kt)
        if self.live_plot is not None:
            trackers.append(
                LivePlotTracker(stress_tracker, self.live_plot, t_origin=t0)
            )
        if self.progress:
            trackers.append("progress")
        controller = Controller(solver, t_range=(t0, t0 + duration), tracker=trackers)
        controller.run(field)
        if controller.info.get("stop_reason") == "User interrupted simulation":
            # py-pde's controller catches Ctrl-C (after finalising the trackers, so
            # HDF5 kymographs are complete): stop the protocol too
            raise KeyboardInterrupt
        if self.kymograph is not None:
            self.kymographs[self._index] = kt.storage
        self.lat = solver.lattice()
        self.lat.anchor = self.anchor
        self.lat.shift(0.0)  # relabel onto the protocol grid
        self.solver_steps += solver.engine.steps
        return stress_tracker.rows

    def _widen(self, err: DomainError, start: Lattice) -> None:
        # double the grid: a flow far above yield may need several widenings
        self._pad(start, err.side, max(self.n, 16), reason=str(err))
        self.lat = start

    def _pad(self, lat: Lattice, side: str, pad: int, reason: str = "") -> None:
        """Add `pad` empty cells on `side` of the grid (and of `lat`)."""
        if self.n + pad > self.max_cells:
            msg = (
                f"the distribution needs {self.n + pad} cells on the {side} side, more "
                f"than max_cells={self.max_cells}; use a coarser preset or raise "
                f"max_cells"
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


class Protocol:
    """A list of typed steps, applied in order.

    Args:
        steps: :class:`~epply_pde.protocols.steps.Step` objects or step strings
        initial: the starting state: ``"rest"`` (the fully relaxed state),
            ``"post_hop"`` (P = P0), a ScalarField, or a :class:`Result` to continue
    """

    def __init__(self, steps: Sequence[Step | str], *, initial="rest"):
        self.steps = [parse_step(s) for s in steps]
        if not self.steps:
            raise ValueError("a protocol needs at least one step")
        if isinstance(initial, str) and initial not in INITIAL_STATES:
            msg = (
                f"initial={initial!r}: use one of {INITIAL_STATES}, a field or a Result"
            )
            raise ValueError(msg)
        self.initial = initial

    def __repr__(self):
        return f"Protocol([{', '.join(repr(s.label) for s in self.steps)}])"

    def grid_for(
        self, model: EPPLY, preset_name="default", *, max_cells=MAX_CELLS, **res
    ) -> CartesianGrid:
        """The grid this protocol needs for `model` (see :func:`scene_grid`)."""
        rates = [r for s in self.steps for r in s.rates()]
        lo, hi = _estimate_strain_range(model, self.steps)
        return scene_grid(
            model,
            rates=rates,
            strain_range=(lo, hi),
            preset_name=preset_name,
            max_cells=max_cells,
            **res,
        )

    def run(
        self,
        model: EPPLY,
        *,
        preset: str = "default",
        rtol: float | None = None,
        grid: CartesianGrid | None = None,
        cells_per_l0: float | None = None,
        cells_per_ly: float | None = None,
        kymograph: str | None = None,
        live_plot: str | None = None,
        progress: bool = False,
        max_cells: int = MAX_CELLS,
    ) -> Result:
        """Run the protocol on `model`.

        Args:
            model: the material
            preset: accuracy preset ("fast", "default", "accurate")
            rtol: override the preset's step tolerance
            grid: the grid (default: chosen for the scene by :meth:`grid_for`)
            cells_per_l0, cells_per_ly: override the preset's resolution
            kymograph: ``"memory"`` to keep P(l, t) frames, or an HDF5 path (one
                file per time-stepped step, ``<stem>_step<i>.h5``)
            live_plot: an image path redrawn during the run
            progress: show a progress bar per step
        """
        if not isinstance(model, EPPLY):
            msg = f"model must be an EPPLY instance, not {type(model).__name__}"
            raise TypeError(msg)
        settings = _settings(preset, rtol)
        if grid is None and isinstance(self.initial, Result):
            grid = self.initial.final_state.grid  # continue on the lattice's own grid
        if grid is None:
            grid = self.grid_for(
                model,
                preset,
                cells_per_l0=cells_per_l0,
                cells_per_ly=cells_per_ly,
                max_cells=max_cells,
            )
        lattice = initial_lattice(model, self.initial, grid)
        run = Run(
            model,
            lattice,
            grid.shape[0],
            settings,
            kymograph=kymograph,
            live_plot=live_plot,
            progress=progress,
            max_cells=max_cells,
        )
        wall = _time.perf_counter()
        run.record_now()
        for i, step in enumerate(self.steps):
            run.apply(i, step)
        columns = {c: np.array([r[c] for r in run.rows]) for c in COLUMNS}
        columns["step"] = np.array([r["step"] for r in run.rows], int)
        info = {
            "preset": preset,
            "rtol": settings["rtol"],
            "cells": run.n,
            "dl": run.lat.dl,
            "widened": run.widened,
            "wall_time": _time.perf_counter() - wall,
            "solver_steps": run.solver_steps,
        }
        return Result(
            model=model,
            protocol=self,
            columns=columns,
            steps=run.steps,
            final=run.lat.copy(),
            snapshots=run.snapshots,
            kymographs=run.kymographs,
            info=info,
        )


def initial_lattice(model: EPPLY, initial, grid: CartesianGrid) -> Lattice:
    """The exact starting lattice: "rest", "post_hop", a field, or a Result's end."""
    if isinstance(initial, Result):
        return initial.final.copy()
    if isinstance(initial, ScalarField):
        return lattice_from_field(initial)
    if initial == "rest":
        return lattice_from_field(rest_state(model, grid))
    if initial == "post_hop":
        x = grid.cell_coords[:, 0]
        P = model.post_hop_on(x, grid.discretization[0])
        return lattice_from_field(ScalarField(grid, P))
    msg = f"initial={initial!r}: use one of {INITIAL_STATES}, a field or a Result"
    raise ValueError(msg)


def _settings(preset_name, rtol):
    settings = preset(preset_name, rtol=rtol)
    if not math.isfinite(settings["rtol"]):  # pragma: no cover - validated in preset
        raise ValueError("rtol must be finite")
    return settings


__all__ = ["Protocol", "Run", "initial_lattice"]

"""A protocol run across a gap: :class:`GapRun`, the operations of
:class:`~epply_pde.protocols.runner.Run` on N layers.

``Protocol.run(model, ..., gap=Gap(...))`` builds a :class:`GapRun` instead of a
:class:`Run`; the steps apply themselves through the same operations (a strain
step, an elastic jump to a stress, the steady state, shearing until steady, a
stress hold, time stepping), so every protocol and composed protocol runs across
a gap unchanged. The rows of the :class:`~epply_pde.protocols.Result` are the
wall's (the wall stress, the inner one in a Couette cell; the wall strain and
rate, see :mod:`epply_pde.gap.geometry`); ``Result.profiles`` holds the layers'
profiles at the same times and ``Result.positions`` the layer centres.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np
from pde import CartesianGrid, ScalarField

from ..drives import KIND_RATE, KIND_STRESS, HoldStress, ShearRate
from ..engine import EDGE_CELLS, EDGE_MASS, Controls, DomainError, Lattice
from ..engine.kernels import relabel
from ..grid import check_stiffness
from ..protocols.result import Result, Snapshot
from ..protocols.runner import TIME_RESOLUTION, WIDENINGS, Run, initial_lattice
from ..protocols.steps import Record
from ..response import survivor_stress
from ..steady import steady_state
from ..trackers import kymograph_storage
from .cooperativity import operator
from .geometry import NO_FLUX, Gap, dilation, perturbation_factors
from .kernels import gap_loop, layer_state

_logger = logging.getLogger(__name__)

PROFILES = ("shear_rate", "stress", "velocity", "yield_rate", "strain", "mass")
"""The profiles a gap run records at every row (recorded times x layers)."""


@dataclasses.dataclass
class GapLattice:
    """The exact state of a gap: every layer's P on its own moving nodes.

    Attributes:
        P: (N, n) the layers' distributions, node i of layer j at x0_j + i dl
        x0: (N,) the layers' node offsets, each within dl/2 of `anchor`
        dl, anchor: the shared node spacing and the cell-0 centre of the grid
        strain: (N,) the layers' local strains
        t: the time
    """

    P: np.ndarray
    x0: np.ndarray
    dl: float
    anchor: float
    strain: np.ndarray
    t: float = 0.0

    @property
    def x(self) -> np.ndarray:
        """(N, n) the node positions."""
        return self.x0[:, None] + self.dl * np.arange(self.P.shape[1])[None, :]

    def copy(self) -> GapLattice:
        return dataclasses.replace(
            self, P=self.P.copy(), x0=self.x0.copy(), strain=self.strain.copy()
        )

    def shift(self, delta) -> None:
        """Move layer j's nodes by delta_j (exact strain steps), relabelling."""
        delta = np.broadcast_to(np.asarray(delta, float), self.x0.shape)
        for j in range(len(self.x0)):
            self.x0[j] += delta[j]
            self.strain[j] += delta[j]
            self.x0[j] = relabel(self.P[j], self.x0[j], self.anchor, self.dl)

    def layer(self, j: int) -> Lattice:
        """Layer j as a 0-D :class:`~epply_pde.engine.Lattice` (a copy)."""
        return Lattice(self.P[j].copy(), float(self.x0[j]), self.dl, self.anchor,
                       strain=float(self.strain[j]), t=self.t)  # fmt: skip

    def values_on(self, anchor: float) -> np.ndarray:
        """(N, n) P on the cells anchor + i dl, exact in mass and stress."""
        return np.array([self.layer(j).values_on(anchor) for j in range(len(self.x0))])

    def check_edges(self) -> None:
        """Raise :class:`DomainError` if any layer's mass reached the outer cells."""
        for j in range(len(self.x0)):
            self.layer(j).check_edges(EDGE_CELLS)

    def means(self) -> np.ndarray:
        """(N,) each layer's mean local strain (its stress over G)."""
        return (self.x * self.P).sum(axis=1) / self.P.sum(axis=1)


class GapEngine:
    """Advance a :class:`GapLattice` under one drive (the compiled gap step)."""

    def __init__(self, model, gap: Gap, drive, controls: Controls):
        if model.well.kernel_id is None:
            msg = (
                f"well {model.well.name!r} has no compiled kernel; a gap runs on the "
                "built-in wells (power_law, top_hat, smoothed_top_hat)"
            )
            raise ValueError(msg)
        self.model, self.gap, self.drive, self.controls = model, gap, drive, controls
        self.h = controls.h_first
        self.steps = 0
        self.rejected = 0
        self.rate_prev = np.zeros(gap.cells)
        self.lam_prev = np.ones(gap.cells)
        self.h_prev = 0.0
        self.arrays = (*gap.arrays(), gap.stress_weights)
        self.coop = gap.cooperativity > 0
        self.operator = operator(gap)

    def advance(self, lat: GapLattice, t_end: float) -> None:
        """Advance `lat` in place to `t_end`."""
        if t_end <= lat.t:
            return
        m, d, ctl = self.model, self.drive, self.controls
        out = gap_loop(
            lat.P, lat.x0, lat.strain, lat.anchor, lat.dl, lat.t, t_end, self.h,
            ctl.rtol, ctl.h_max, d.kind, d.params, m.well.kernel_id, m.well.params,
            m.l_y, m.l0, m.modulus, self.rate_prev, self.lam_prev, self.h_prev,
            *self.arrays, self.coop, *self.operator,
        )  # fmt: skip
        t, h, steps, rejected, status, h_prev = out
        lat.t, self.h, self.h_prev = t, h, h_prev
        self.steps += steps
        self.rejected += rejected
        if status == 3:
            msg = "the step size underflowed; the state is not resolvable"
            raise FloatingPointError(msg)
        if status in (1, 2):
            lat.check_edges()

    def state(self, lat: GapLattice) -> dict[str, np.ndarray]:
        """The layers' local rates, yield rates and stresses (N,) now."""
        return state(self.model, self.gap, self.drive, lat, self.operator)


def state(model, gap: Gap, drive, lat: GapLattice, ops=None) -> dict[str, np.ndarray]:
    """The layers' local rates ``shear_rate``, yield rates ``yield_rate`` and
    stresses ``stress`` (N,) of a state under a drive (closed form)."""
    ops = operator(gap) if ops is None else ops
    rates, Y = layer_state(
        lat.P, lat.x0, lat.dl, model.well.kernel_id, model.well.params, model.l_y,
        model.l0, drive.kind, drive.params, lat.t, *gap.arrays(),
        gap.cooperativity > 0, *ops,
    )  # fmt: skip
    return {"shear_rate": rates, "yield_rate": Y, "stress": model.modulus * lat.means()}


class GapRun(Run):
    """The state of a protocol run across a gap, and the operations steps apply.

    Built by :meth:`start`; ``Protocol.run(..., gap=...)`` does it."""

    def __init__(self, model, gap: Gap, lattice: GapLattice, grid_n, acc, *,
                 trackers, kymograph):  # fmt: skip
        if model.alpha > 0:
            msg = (
                f"alpha={model.alpha:g}: a gap runs without mechanical noise for now; "
                "use alpha=0"
            )
            raise ValueError(msg)
        self.gap = gap
        super().__init__(model, lattice, grid_n, acc, trackers=trackers,
                         kymograph=kymograph)  # fmt: skip
        self.profile_rows: list[dict[str, np.ndarray]] = []
        self._a = gap.rate_weights
        self._volume = gap.radius(gap.positions) / gap.radius(gap.positions).sum()

    @classmethod
    def start(cls, model, gap: Gap, initial, grid, acc, *, trackers, kymograph):
        """A run from `initial` (a named state, a field, a Lattice or a Result,
        copied into every layer; a gap Result's own state) on the l-grid `grid`,
        with the gap's seeded perturbation."""
        if isinstance(initial, Result) and isinstance(initial.final, GapLattice):
            lat = initial.final.copy()
            if lat.P.shape[0] != gap.cells:
                msg = (
                    f"initial: the result has {lat.P.shape[0]} layers, the gap "
                    f"{gap.cells}; continue with the same Gap"
                )
                raise ValueError(msg)
        else:
            model.check_rates(grid.cell_coords[:, 0], "on the run's grid")
            check_stiffness(model)
            lat = _replicated(model, gap, initial_lattice(model, initial, grid))
        run = cls(model, gap, lat, lat.P.shape[1], acc, trackers=trackers,
                  kymograph=kymograph)  # fmt: skip
        run.record_now()
        return run

    # ------------------------------------------------------------ bookkeeping
    @property
    def wall_strain(self) -> float:
        return float((self._a * self.lat.strain).sum())

    def _row(self, drive) -> tuple[dict, dict]:
        """The wall's observables and the layers' profiles under `drive`."""
        lat, gap = self.lat, self.gap
        s = state(self.model, gap, drive, lat)
        rates = s["shear_rate"]
        mass = lat.P.sum(axis=1) * lat.dl
        a, w = self._a, gap.stress_weights
        wall_rate = float((a * rates).sum())
        if drive.kind != KIND_STRESS:
            wall_rate = float(drive.shear_rate(lat.t))
        row = {
            "time": lat.t,
            "strain": self.wall_strain,
            "stress": float((a * s["stress"]).sum() / (a * w).sum()),
            "shear_rate": wall_rate,
            "yield_rate": float((self._volume * s["yield_rate"]).sum()),
            "mass": float(mass.mean()),
        }
        profile = {
            "shear_rate": rates,
            "stress": s["stress"],
            "velocity": gap.velocity(rates),
            "yield_rate": s["yield_rate"],
            "strain": lat.strain.copy(),
            "mass": mass,
        }
        return row, profile

    def observables(self, shear_rate=0.0) -> dict[str, float]:
        return self._row(self._drive)[0]

    def record_now(self, shear_rate=0.0):
        self._add_rows([self._row(self._drive)])

    def _add_rows(self, rows):
        for r, profile in rows:
            self.rows.append({**r, "step": self._index})
            self.profile_rows.append(profile)

    def snapshot(self, label: str):
        """The gap's P (the layers' volume average on the run's cells)."""
        lat = self.lat
        P = self._volume @ lat.values_on(self.anchor)
        x = self.anchor + lat.dl * np.arange(lat.P.shape[1])
        self.snapshots.append(Snapshot(label, lat.t, self._index, x, P))

    @property
    def grid(self) -> CartesianGrid:
        """The run's l-grid: the cells every layer is relabelled onto."""
        lo = self.anchor - 0.5 * self.lat.dl
        return CartesianGrid([[lo, lo + self.n * self.lat.dl]], [self.n])

    @property
    def gap_grid(self) -> CartesianGrid:
        """The (y, l) grid the trackers are handed P on."""
        lo = self.anchor - 0.5 * self.lat.dl
        return CartesianGrid(
            [[0.0, 1.0], [lo, lo + self.n * self.lat.dl]], [self.gap.cells, self.n]
        )

    def field(self) -> ScalarField:
        """P(y, l) on the (y, l) grid (exact in mass and stress, layer by layer),
        one field updated in place (a new one only if the grid was widened)."""
        data = self.lat.values_on(self.anchor)
        f = getattr(self, "_field", None)
        if f is None or f.data.shape != data.shape:
            self._field = f = ScalarField(self.gap_grid, data, label="P")
        else:
            f.data[:] = data
        return f

    def _handle_trackers(self, atol) -> None:
        t = self.lat.t
        if len(self.trackers) and t > self._next_action - atol:
            self.solver_info["observables"] = self._row(self._drive)[0]
            self._next_action = self.trackers.handle(self.field(), t, atol=atol)

    def start_trackers(self, t_end) -> None:
        super().start_trackers(t_end)
        self.solver_info["gap"] = self.gap

    # --------------------------------------------------------- instantaneous steps
    def strain_step(self, strain: float) -> None:
        """The wall moves by `strain`: each layer jumps elastically by c_j strain."""
        _, c, _ = self.gap.arrays()
        self._jump(c * strain)
        self.record_now()

    def elastic_jump_to(self, stress: float) -> None:
        """Jump elastically to the inner wall stress `stress` (layer j to w_j of it)."""
        now = self.observables()["stress"]
        self._jump(self.gap.stress_weights * (stress - now) / self.model.modulus)
        self.record_now()

    def _jump(self, delta: np.ndarray) -> None:
        lat = self.lat
        held = np.nonzero(lat.P.max(axis=0) > EDGE_MASS * 1e-3)[0]
        if held.size:
            margin = EDGE_CELLS + 16
            low = int(held[0] + math.floor(delta.min() / lat.dl)) - margin
            high = int(held[-1] + math.ceil(delta.max() / lat.dl)) + margin
            if low < 0:
                self._pad(lat, "lower", -low)
            if high - (self.n - 1) > 0:
                self._pad(lat, "upper", high - (self.n - 1))
        lat.shift(delta)
        lat.check_edges()

    def jump_to_steady_state(self, rate: float) -> None:
        """The exact steady state of a homogeneous planar gap; otherwise (Couette,
        walls of another fluidity) time-stepped until the profile is steady to the
        step tolerance."""
        gap = self.gap
        uniform = gap.geometry == "planar" and (
            gap.cooperativity == 0 or gap.walls == (NO_FLUX, NO_FLUX)
        )
        if not uniform:
            _logger.info("%s: no exact steady state; time-stepping", gap.describe())
            self.shear_until_steady(rate, self.accuracy.rtol)
            return
        lat = self.lat
        done: dict[float, np.ndarray] = {}  # layers on the same nodes share it
        for j in range(gap.cells):
            x0 = float(lat.x0[j])
            if x0 not in done:
                lo = x0 - 0.5 * lat.dl
                grid = CartesianGrid([[lo, lo + self.n * lat.dl]], [self.n])
                done[x0] = steady_state(self.model, rate, grid).field.data
            lat.P[j] = done[x0]
        lat.check_edges()
        self._drive = ShearRate(rate)
        self.record_now()
        self._drive = ShearRate(0.0)

    def _profile_now(self, rate) -> np.ndarray:
        s = state(self.model, self.gap, ShearRate(rate), self.lat)
        return np.concatenate([[self.observables()["stress"]], s["shear_rate"],
                               s["yield_rate"]])  # fmt: skip

    def shear_until_steady(self, rate: float, tol: float, max_strain: float = 2e3):
        """Time-step at `rate` in chunks of unit strain until the whole profile
        settles: the wall stress, every local rate and every yield rate change by
        less than `tol` (relative to the largest of each) over a chunk."""
        chunk = self.model.l_y / abs(rate)
        prev = None
        strained = 0.0
        n = self.gap.cells
        while True:
            self.evolve(ShearRate(rate), chunk, Record(spacing="linear", points=4))
            strained += self.model.l_y
            now = self._profile_now(rate)
            if prev is not None and _settled(now, prev, n, tol):
                return
            if strained > max_strain:
                msg = f"no steady profile within a strain of {max_strain:g} at {rate:g}"
                raise RuntimeError(msg)
            prev = now

    def shear_for(self, rate, duration, record, steady_tol=None) -> None:
        """Shear at `rate` for `duration`, time-stepped in full (a gap's steady
        profile is continued exactly only under a held stress, :meth:`hold_stress`;
        `steady_tol` is accepted for the step's interface)."""
        times = self.lat.t + record.offsets(duration)
        self._evolve_at(ShearRate(rate), duration, times)

    def hold_stress(self, stress, duration, record, steady_tol=None) -> None:
        """Hold the inner wall stress for `duration`; with `steady_tol`, stop
        time-stepping once the whole profile flows steadily and continue exactly.

        As :meth:`Run.hold_stress`: chunks at least as long as the time held and a
        unit strain at the wall's rate, only for holds whose steady flow strains
        far (:meth:`Run._flows_far`, of the material at the inner wall's stress);
        steady means every local rate and yield rate changed by less than
        `steady_tol` (relative to the largest) over a chunk."""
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
        n, prev, t = self.gap.cells, None, t0
        while t < t_end:
            rate = self._row(drive)[0]["shear_rate"]
            chunk = max(t - t0, self.model.l_y / abs(rate) if rate else math.inf)
            stop = t_end if chunk >= t_end - t else t + chunk
            inside = times[(times > t) & (times < stop)]
            wanted = times[(times >= t if t == t0 else times > t) & (times <= stop)]
            self._evolve_at(drive, stop - t, np.concatenate([[t], inside, [stop]]),
                            keep=wanted)  # fmt: skip
            t = self.lat.t
            s = state(self.model, self.gap, drive, self.lat)
            now = np.concatenate([[0.0], s["shear_rate"], s["yield_rate"]])
            if prev is not None and t < t_end and _settled(now, prev, n, steady_tol):
                self._continue_steady_flow(s["shear_rate"], t_end, times[times > t])
                return
            prev = now

    def _continue_steady_flow(self, rates, t_end, times) -> None:
        """Steady flow at the local `rates` from now to `t_end`: rows at `times`."""
        lat = self.lat
        t1, strain1 = lat.t, lat.strain.copy()
        drive = HoldStress(self.observables()["stress"])
        rows = []
        for t in times:
            lat.t, lat.strain[:] = float(t), strain1 + rates * (t - t1)
            rows.append(self._row(drive))
        self._add_rows(rows)
        lat.t = t_end
        lat.strain[:] = strain1 + rates * (t_end - t1)
        self.steady_from.append((self._index, float(t1)))
        _logger.info("step %d: steady flow from t = %.6g; continued exactly",
                     self._index, t1)  # fmt: skip

    # -------------------------------------------------------------- time stepping
    def _evolve_at(self, drive, duration: float, times, keep=None, settle=None):
        """As :meth:`Run._evolve_at`; a gap's layers are time-stepped in full
        (`settle`, the single material's stationary shortcut, is not taken)."""
        t0 = self.lat.t
        start = self.lat.copy()
        for _ in range(WIDENINGS):
            try:
                rows = self._solve(drive, t0, duration, times)
                break
            except DomainError as err:
                self._widen(err, start)
                start = self.lat.copy()
        else:  # pragma: no cover - the widenings did not suffice
            raise RuntimeError("the domain could not be widened enough")
        m = self.model
        rest = drive.kind == KIND_RATE and drive.rate == 0.0
        if rest and m.well.symmetric and _homogeneous(self.gap, start):
            # every layer stays at rest (equal layers have exactly zero local
            # rates): the exact survivor sum, as in a run of one material point
            dt = np.array([row["time"] for row, _ in rows]) - t0
            exact = survivor_stress(m, start.x[0], start.P[0] * start.dl, dt)
            for (row, profile), s in zip(rows, exact, strict=True):
                row["stress"] = float(s)
                profile["stress"][:] = s
        if keep is not None:
            keep = np.asarray(keep, float)
            scale = 1e-12 * max(1.0, abs(t0 + duration))
            rows = [r for r in rows if np.any(np.abs(keep - r[0]["time"]) <= scale)]
        self._add_rows(rows)

    def _solve(self, drive, t0, duration, times):
        """Step the gap from event to event: record times, trackers, the end."""
        lat = self.lat
        self._drive = drive
        engine = GapEngine(self.model, self.gap, drive,
                           Controls(rtol=self.accuracy.rtol))  # fmt: skip
        frames = self._start_frames(self.gap_grid)
        t_end = t0 + duration
        times = np.asarray(times, float)
        tol = TIME_RESOLUTION * max(abs(t_end), 1e-300)
        rows = []
        k = 0
        try:
            while True:
                while k < len(times) and times[k] <= lat.t + tol:
                    rows.append(self._row(drive))
                    if frames is not None:
                        data = lat.values_on(self.anchor)
                        frames.append(ScalarField(self.gap_grid, data), lat.t)
                    k += 1
                self._handle_trackers(tol)
                if lat.t >= t_end - tol:
                    break
                nxt = min(times[k] if k < len(times) else t_end, t_end)
                if lat.t + tol < self._next_action < nxt - tol:
                    nxt = self._next_action
                engine.advance(lat, nxt)
        finally:
            if frames is not None:
                frames.end_writing()
            self.solver_steps += engine.steps
        lat.t = t_end
        self._drive = ShearRate(0.0)
        if frames is not None:
            self.kymographs[self._index] = frames
        return rows

    def _start_frames(self, grid):
        """The kymograph storage of this step: P(y, l) frames at its record times
        (memory, or ``<stem>_step<i>.h5``)."""
        if self.kymograph is None:
            return None
        path = None
        if self.kymograph != "memory":
            p = Path(self.kymograph)
            path = p.with_name(f"{p.stem}_step{self._index}{p.suffix or '.h5'}")
            path.unlink(missing_ok=True)
        storage = kymograph_storage(path)
        storage.start_writing(ScalarField(grid, label="P"))
        return storage

    def _pad(self, lat: GapLattice, side: str, pad: int, reason: str = "") -> None:
        """Add `pad` empty cells on `side` of every layer."""
        if self.n + pad > self.accuracy.max_cells:
            msg = (
                f"the distribution needs {self.n + pad} cells on the {side} side, more "
                f"than max_cells={self.accuracy.max_cells}; use a coarser accuracy "
                "or raise max_cells"
            )
            raise RuntimeError(msg)
        zeros = np.zeros((lat.P.shape[0], pad))
        if side == "lower":
            lat.P = np.concatenate([zeros, lat.P], axis=1)
            lat.x0 -= pad * lat.dl
            self.anchor -= pad * lat.dl
        else:
            lat.P = np.concatenate([lat.P, zeros], axis=1)
        lat.anchor = self.anchor
        self.n += pad
        note = f"step {self._index}: widened the {side} side by {pad} cells"
        self.widened.append(note)
        _logger.warning("%s%s", note, f" ({reason})" if reason else "")

    # ---------------------------------------------------------------- the result
    def result(self, protocol, wall: float, resumed: int = 0) -> Result:
        """The record so far, with the profiles (recorded times x layers)."""
        res = super().result(protocol, wall, resumed)
        res.profiles = {
            name: np.array([p[name] for p in self.profile_rows]) for name in PROFILES
        }
        res.positions = self.gap.positions
        res.gap = self.gap
        res.info["layers"] = self.gap.cells
        return res


def _homogeneous(gap: Gap, lat: GapLattice) -> bool:
    """Whether the layers are equal and stay so: a planar gap of equal layers
    whose walls (if cooperative) let no activity in or out."""
    if gap.geometry != "planar":
        return False
    if gap.cooperativity > 0 and gap.walls != (NO_FLUX, NO_FLUX):
        return False
    return bool(np.all(lat.P == lat.P[0]) and np.all(lat.x0 == lat.x0[0]))


def _settled(now, prev, n, tol) -> bool:
    """Whether the wall stress, the local rates and the yield rates (packed as
    [stress, rates (n), Y (n)]) changed by less than tol, each relative to the
    largest of its kind."""
    parts = (slice(0, 1), slice(1, 1 + n), slice(1 + n, 1 + 2 * n))
    for s in parts:
        scale = max(np.abs(now[s]).max(), 1e-300)
        if np.abs(now[s] - prev[s]).max() > tol * scale:
            return False
    return True


def _replicated(model, gap: Gap, base: Lattice) -> GapLattice:
    """`base` in every layer, dilated by the gap's seeded factors, each layer's
    mean strain set to w_j times the base's (the inner wall's stress)."""
    N = gap.cells
    x = base.x
    P = np.array([base.P] * N)
    factors = perturbation_factors(gap)
    for j in range(N):
        if factors[j] != 1.0:
            P[j] = dilation(base.P, x, base.dl, factors[j])
    lat = GapLattice(P, np.full(N, base.x0), base.dl, base.anchor,
                     np.full(N, base.strain), base.t)  # fmt: skip
    target = gap.stress_weights * float((x * base.P).sum() / base.P.sum())
    shifts = target - lat.means()
    if np.any(shifts != 0):
        lat.shift(shifts)
        lat.strain[:] = base.strain  # a correction of the state, not a strain
    return lat


__all__ = ["PROFILES", "GapEngine", "GapLattice", "GapRun", "state"]

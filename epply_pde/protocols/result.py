"""The one result type of every protocol run."""

from __future__ import annotations

import dataclasses

import numpy as np
from pde import CartesianGrid, ScalarField

from ..atomic import save_figure, write_csv
from ..engine import Lattice
from ..trackers import COLUMNS, UNITS, log_time_derivative

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from pde.storage.base import StorageBase

    from ..gap import Gap
    from ..model import EPPLY


@dataclasses.dataclass(frozen=True)
class StepRecord:
    """Where one step sits in the result.

    Attributes:
        index: the position of the step in the protocol
        kind, label: the step type and a readable description
        t_start, t_end: the model times at which it started and ended
        rows: the slice of the table's rows it recorded
        wall_time: seconds spent on it
        solver_steps: accepted time steps of the engine
        steady_from: for a stress hold that reached steady flow, the model time from
            which it was continued exactly as steady flow (``None``: time-stepped
            throughout)
    """

    index: int
    kind: str
    label: str
    t_start: float
    t_end: float
    rows: slice
    wall_time: float = 0.0
    solver_steps: int = 0
    steady_from: float | None = None


@dataclasses.dataclass(frozen=True)
class Snapshot:
    """P(l) at one instant (taken before and after every step)."""

    label: str
    time: float
    step: int
    x: np.ndarray
    P: np.ndarray


@dataclasses.dataclass
class Result:
    """The table of observables, the step boundaries, the final state and helpers.

    Columns (model units, see :attr:`units`): ``time``, ``strain``, ``stress``,
    ``shear_rate``, ``yield_rate``, ``mass`` and ``step`` (the step index; -1 is
    the initial state). ``grid`` is the run's grid (the cells the final lattice
    is relabelled onto; a run continued from this result uses it).

    A run across a gap (``Protocol.run(..., gap=Gap(...))``) also has ``gap``,
    ``positions`` (the layer centres, 0..1 from the moving or inner wall) and
    ``profiles``: arrays (recorded times x layers) named ``shear_rate``,
    ``stress``, ``velocity`` (normalised by the moving wall's), ``yield_rate``,
    ``strain`` and ``mass`` (:mod:`epply_pde.gap.run`). Its ``stress`` column is
    the wall's (the inner wall's in a Couette cell), ``strain`` and
    ``shear_rate`` the wall's (the apparent ones in a Couette cell).
    """

    model: EPPLY
    protocol: object
    columns: dict[str, np.ndarray]
    steps: list[StepRecord]
    final: Lattice
    snapshots: list[Snapshot]
    kymographs: dict[int, StorageBase]
    info: dict
    grid: CartesianGrid | None = None
    profiles: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    positions: np.ndarray | None = None
    gap: Gap | None = None

    units = UNITS

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            msg = f"no column {name!r}; the columns are {', '.join(self.columns)}"
            raise KeyError(msg) from None

    def __len__(self) -> int:
        return len(self.columns["time"])

    def _step(self, step) -> StepRecord:
        if isinstance(step, StepRecord):
            return step
        if isinstance(step, str):
            found = [s for s in self.steps if s.kind == step]
            if not found:
                kinds = sorted({s.kind for s in self.steps})
                msg = f"no {step!r} step; the steps are {', '.join(kinds)}"
                raise KeyError(msg)
            return found[-1]
        try:
            return self.steps[step]
        except (IndexError, TypeError):
            msg = f"step {step!r} does not exist; there are {len(self.steps)} steps"
            raise KeyError(msg) from None

    def step_table(self, step: int | str | StepRecord) -> dict[str, np.ndarray]:
        """The rows of one step (index, kind, or record), with ``step_time``."""
        s = self._step(step)
        out = {c: v[s.rows] for c, v in self.columns.items()}
        out["step_time"] = out["time"] - s.t_start
        return out

    def reading(self) -> tuple[np.ndarray, np.ndarray]:
        """(time since the start of the last relaxation, stress), t > 0 only."""
        tab = self.step_table("relax")
        keep = tab["step_time"] > 0
        return tab["step_time"][keep], tab["stress"][keep]

    @property
    def final_state(self) -> ScalarField:
        """The final P on a grid whose cells are the exact lattice nodes."""
        lat = self.final
        lo = lat.x0 - 0.5 * lat.dl
        grid = CartesianGrid([(lo, lo + len(lat.P) * lat.dl)], [len(lat.P)])
        return ScalarField(grid, lat.P.copy(), label="P")

    # -------------------------------------------------------------------- output
    def to_csv(
        self,
        path: str | os.PathLike[str],
        *,
        step: int | str | StepRecord | None = None,
        columns: Sequence[str] | None = None,
        force: bool = True,
    ):
        """Write the table (or one step's rows, with ``step_time``) as CSV."""
        tab = self.columns if step is None else self.step_table(step)
        cols = list(columns) if columns is not None else list(tab)
        missing = [c for c in cols if c not in tab]
        if missing:
            msg = f"unknown columns {missing}; available: {', '.join(tab)}"
            raise KeyError(msg)
        rows = zip(*[tab[c].tolist() for c in cols])
        return write_csv(path, cols, rows, force=force)

    def plot(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        y: str = "stress",
        logx: bool = True,
        ax: Axes | None = None,
    ):
        """Plot a column against the time since each step's start, step by step."""
        from ..plotting import _pyplot

        plt = _pyplot()
        if ax is None:
            fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
        else:
            fig = ax.figure
        for s in self.steps:
            tab = self.step_table(s)
            t, v = tab["step_time"], tab[y]
            if len(t) < 2:
                continue
            keep = t > 0 if logx else slice(None)
            ax.plot(t[keep], v[keep], label=s.label)
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel("time since step start (model units)")
        ax.set_ylabel(f"{y} ({self.units.get(y, '')})")
        ax.legend(fontsize=7)
        if path is not None:
            save_figure(fig, path)
        return fig

    def plot_snapshots(
        self, path: str | os.PathLike[str] | None = None, *, ax: Axes | None = None
    ):
        """P(l) before and after every step (Fig. 1b of the paper)."""
        from ..plotting import _pyplot

        plt = _pyplot()
        if ax is None:
            fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
        else:
            fig = ax.figure
        seen = set()
        for snap in self.snapshots:
            key = (snap.time, snap.step)
            if snap.label.startswith("before") and snap.step > 0:
                continue  # equal to the previous step's "after"
            if key in seen:
                continue
            seen.add(key)
            ax.plot(snap.x, snap.P, label=f"{snap.label} (t={snap.time:.3g})")
        ax.set_xlabel(r"local strain $\ell$")
        ax.set_ylabel(r"$P(\ell)$")
        ax.legend(fontsize=6)
        if path is not None:
            save_figure(fig, path)
        return fig

    def kymograph_data(
        self, step: int | str | StepRecord | None = None, quantity: str = "P"
    ):
        """(times since step start > 0, l, values) of a stored kymograph.

        Args:
            quantity: ``"P"``, ``"dlnt"`` (dP/d ln t) or ``"yielding"`` (r P)
        """
        s = self._step(step if step is not None else "relax")
        storage = self.kymographs.get(s.index)
        if storage is None:
            msg = f"no kymograph was recorded for step {s.index}; run with kymograph="
            raise KeyError(msg)
        times = np.asarray(storage.times) - s.t_start
        frames = np.asarray(storage.data)
        grid = storage.grid
        if grid is None:  # pragma: no cover - a kymograph always has its grid
            raise KeyError(f"the kymograph of step {s.index} has no grid")
        x = grid.cell_coords[:, 0]
        keep = times > 0
        times, frames = times[keep], frames[keep]
        if quantity == "P":
            values = frames
        elif quantity == "dlnt":
            values = log_time_derivative(times, frames)
        elif quantity == "yielding":
            values = frames * self.model.rate(x)[None, :]
        else:
            msg = f"quantity={quantity!r}: use 'P', 'dlnt' or 'yielding'"
            raise ValueError(msg)
        return times, x, values

    def kymograph(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        step: int | str | StepRecord | None = None,
        quantity: str = "P",
        track_max: bool = True,
        ax: Axes | None = None,
    ):
        """Draw a kymograph on a log time axis (py-pde's assumes equal spacing)."""
        from ..plotting import plot_kymograph

        times, x, values = self.kymograph_data(step, quantity)
        label = {
            "P": r"$P(\ell)$",
            "dlnt": r"$\partial P/\partial\ln t$",
            "yielding": r"$rP$",
        }
        fig = plot_kymograph(
            times,
            x,
            values,
            label=label[quantity],
            track_max=track_max and quantity == "P",
            diverging=quantity == "dlnt",
            ax=ax,
        )
        if path is not None:
            save_figure(fig, path)
        return fig


__all__ = ["COLUMNS", "Result", "Snapshot", "StepRecord"]

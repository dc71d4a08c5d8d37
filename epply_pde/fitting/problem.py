"""The fit problem: measured curves in one parameter space, their stacked weighted
residuals and the Jacobian.

Residuals are :math:`\\sqrt{w_k n_i}\\,(\\ln m_i - \\ln d_i)` for curve k's point i
(weight :math:`w_k`, :math:`n_i` the rows a binned point stands for). One
:class:`Problem` holds everything a start needs and is picklable, so process
executors can take it (its cache, a per-process convenience, is not sent along).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..cache import ResultCache
from .parameters import SCALES, Space

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ..accuracy import Accuracy

__all__ = ["Evaluation", "Problem"]


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """How the curves are evaluated: the settings every curve's prediction takes.

    Args:
        space: the parameter space (for the material and scales of a point)
        accuracy: of the time-stepped curves
        rtol: of the steady flow curve (None: full accuracy)
        nodes_per_decade: Chebyshev nodes of the flow curve inside the optimiser
        exact: every curve at full accuracy at every point (the final check)
        cache: a :class:`~epply_pde.cache.ResultCache` for runs asked for again
    """

    space: Space
    accuracy: Accuracy | str
    rtol: float | None
    nodes_per_decade: float
    exact: bool = False
    cache: ResultCache | None = None

    def model(self, vals: dict[str, float]):
        """The model at natural values `vals`."""
        return self.space.model(vals)

    def material(self, vals: dict[str, float]):
        """(model, scaling, eta_s) at natural values `vals`."""
        return self.space.model(vals), self.space.scaling(vals), vals["eta_s"]


@dataclasses.dataclass(frozen=True)
class Problem:
    """Everything a start needs (picklable, for process executors).

    Args:
        space: the free parameters, their bounds, the held values
        curves: the measured curves (:mod:`.curves`), each a residual block
            weighted by its ``weight`` (and its bins' counts)
        accuracy: of the time-stepped curves
        rtol: of the steady flow curve inside the optimiser
        nodes_per_decade: inside the optimiser the model flow curve is evaluated
            on this many Chebyshev nodes per decade of the data's rates and
            interpolated (0: at every data rate)
        offset: None, or a constant added to the stacked residuals (a defect
            correction: another accuracy's residuals minus these at one point,
            :func:`~epply_pde.fitting.optimise.refine`); the Jacobian is unchanged
        cache: kept runs (a ResultCache; not compared, not pickled)
    """

    space: Space
    curves: tuple
    accuracy: Accuracy | str = "fast"
    rtol: float = 1e-7
    nodes_per_decade: float = 3.0
    offset: np.ndarray | None = None
    cache: ResultCache | None = dataclasses.field(default=None, compare=False)
    #: the evaluations that could not be computed (the optimiser's note)
    failures: list = dataclasses.field(default_factory=list, compare=False)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["cache"] = None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    # -- parameters -------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """The free parameters' names, in the order of `x`."""
        return self.space.names

    @property
    def lower(self) -> tuple[float, ...]:
        """The lower bounds of the free parameters (transformed coordinates)."""
        return self.space.lower

    @property
    def upper(self) -> tuple[float, ...]:
        """The upper bounds of the free parameters (transformed coordinates)."""
        return self.space.upper

    @property
    def well(self) -> str:
        """The well's name."""
        return self.space.well

    def natural(self, x: np.ndarray) -> dict[str, float]:
        """{name: natural value} of the transformed point `x` (held values included)."""
        return self.space.natural(x)

    def transformed(self, vals: dict[str, float]) -> np.ndarray:
        """The transformed point of natural values `vals` (the free parameters)."""
        return self.space.transformed(vals)

    def model(self, vals: dict[str, float]):
        """The model at natural values `vals`."""
        return self.space.model(vals)

    @property
    def n_residuals(self) -> int:
        """The number of stacked residuals (every curve's points)."""
        return sum(c.data.size for c in self.curves)

    @property
    def total_weight(self) -> float:
        """The sum of the squared point weights: the weighted rows (the number of
        residuals of unit weight), so that sqrt(2 cost / total_weight) is the
        weighted rms log residual."""
        return float(sum(np.sum(c.point_weights**2) for c in self.curves))

    def at(self, **changes) -> Problem:
        """The same problem with some settings changed (accuracy, space, ...)."""
        return dataclasses.replace(self, **changes)

    def evaluation(self, exact: bool = False) -> Evaluation:
        """The evaluation settings of the curves (at full accuracy if `exact`)."""
        return Evaluation(self.space, self.accuracy, self.rtol, self.nodes_per_decade,
                          exact, self.cache)  # fmt: skip

    # -- residuals and Jacobian ---------------------------------------------------
    def parts(self, x: np.ndarray, exact: bool = False) -> tuple:
        """(residuals, exact columns) of every curve at `x`, unweighted."""
        vals = self.natural(x)
        ctx = self.evaluation(exact)
        return tuple(c.evaluate(vals, ctx) for c in self.curves)

    def stack(self, parts: Sequence[tuple[np.ndarray, dict]]) -> np.ndarray:
        """The weighted residuals of every curve's `parts`, stacked (plus the
        offset)."""
        blocks = [c.point_weights * r for c, (r, _) in zip(self.curves, parts)]
        out = np.concatenate(blocks)
        return out if self.offset is None else out + self.offset

    def residuals(self, x: np.ndarray, exact: bool = False) -> np.ndarray:
        """The stacked weighted residuals at `x` (every curve at full accuracy if
        `exact`)."""
        return self.stack(self.parts(x, exact))

    @property
    def fd_step(self) -> float:
        """The difference step of the flow curve in transformed coordinates: it
        is accurate to rtol, and the step balancing its error and a forward
        difference's truncation error is 2 sqrt(rtol)."""
        return float(np.clip(2.0 * math.sqrt(self.rtol), 1e-4, 1e-2))

    def _step(self, curve) -> float:
        return self.fd_step if curve.label == "flow_curve" else curve.fd_step

    def _needs_difference(self, curve, name) -> bool:
        """Whether curve's column for `name` is a finite difference."""
        if name in curve.exact:
            return False
        return name in curve.sees or name not in SCALES

    @property
    def differenced(self) -> np.ndarray:
        """Which Jacobian columns are finite differences (in any curve)."""
        return np.array(
            [any(self._needs_difference(c, n) for c in self.curves)
             for n in self.names], bool,
        )  # fmt: skip

    def jacobian(
        self,
        x: np.ndarray,
        exact: bool = False,
        central: bool = False,
        parts: Sequence[tuple[np.ndarray, dict]] | None = None,
        skip: Sequence[bool] | np.ndarray | None = None,
    ):
        """d r / d x: a curve's exact columns where it has them, differences
        otherwise (`parts`: the blocks at `x` if already computed; `skip`: columns
        not to difference, left zero)."""
        x = np.asarray(x, float)
        if parts is None:
            parts = self.parts(x, exact)
        ctx = self.evaluation(exact)
        blocks = []
        for c, (r, cols) in zip(self.curves, parts):
            J = np.zeros((len(r), len(x)))
            h = self._step(c)
            for j, n in enumerate(self.names):
                if n in cols:
                    J[:, j] = cols[n]
                elif self._needs_difference(c, n) and not (
                    skip is not None and skip[j]
                ):
                    J[:, j] = self._difference(c, x, j, h, r, ctx, central)
            blocks.append(c.point_weights[:, None] * J)
        return np.vstack(blocks)

    def _difference(self, curve, x, j, h, r, ctx, central) -> np.ndarray:
        def shifted(d: float):
            """The curve's unweighted residuals with parameter j shifted by `d`."""
            xs = x.copy()
            xs[j] += d
            return curve.evaluate(self.natural(xs), ctx)[0]

        from .optimise import UNCOMPUTABLE

        try:
            if central:
                return (shifted(h) - shifted(-h)) / (2 * h)
            return (shifted(h) - r) / h
        except UNCOMPUTABLE as err:  # the other side, where the model computes
            self.failures.append(f"{type(err).__name__}: {err}")
            return (r - shifted(-h)) / h

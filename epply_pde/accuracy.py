"""Accuracy settings: the step tolerance and the grid resolution, as one object.

Users trade speed for accuracy. The three named levels sit on the measured Pareto
front of error against wall time (``docs/performance.md``, ``benchmarks/run.py``);
:class:`Accuracy` holds one level, and every simulating function takes
``accuracy=`` as a name (``"fast"``, ``"default"``, ``"accurate"``) or an
:class:`Accuracy` (Diffrax-style options object). Variants come from
:meth:`Accuracy.replace`, e.g. ``ep.LEVELS["default"].replace(rtol=1e-7)``.

(Not to be confused with the *materials*, the shipped scene files of the paper's
materials, ``epply materials``.)
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["LEVELS", "Accuracy", "resolve"]

MAX_CELLS = 2_000_000


RTOL_RANGE = (1e-14, 0.1)
"""The step tolerances accepted: a relative error per step."""


@dataclasses.dataclass(frozen=True)
class Accuracy:
    """The numerical accuracy of a run.

    Args:
        rtol: the engine's step tolerance (L1 error of P per step; P has unit mass)
        cells_per_l0: grid cells per post-hop width l0
        cells_per_ly: grid cells per yield strain l_y
        max_cells: the largest grid a scene may take; a scene that needs more is
            refused before anything is allocated
        name: the level this came from (for records and messages)
        interpreted_steps: how the engine runs, not what it computes: the steps of
            each time-stepped run taken in the numpy loop before the compiled one
            (None: the engine's default, which spares a one-off run the
            compilation; 0: compiled from the start, for the many runs of a fit).
            The two loops agree to round-off
    """

    rtol: float = 1e-5
    cells_per_l0: float = 12.0
    cells_per_ly: float = 60.0
    max_cells: int = MAX_CELLS
    name: str = dataclasses.field(default="custom", compare=False)
    interpreted_steps: int | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self):
        for key in ("rtol", "cells_per_l0", "cells_per_ly"):
            value = getattr(self, key)
            try:
                v = float(value)
            except (TypeError, ValueError):
                v = math.nan
            if isinstance(value, bool) or not (math.isfinite(v) and v > 0):
                msg = f"{key}={value!r} must be a positive finite number"
                raise ValueError(msg)
            object.__setattr__(self, key, v)
        lo, hi = RTOL_RANGE
        if not lo <= self.rtol <= hi:
            msg = (
                f"rtol={self.rtol:g} is out of range; it must be in [{lo:g}, {hi:g}]: "
                "above, a step is not resolved at all; below, round-off sets the "
                "error and the steps only get dearer (1e-16 costs ~3x 1e-14 for the "
                "same stress); the levels use 1e-3 (fast) to 1e-8 (accurate)"
            )
            raise ValueError(msg)
        m = self.max_cells
        if isinstance(m, bool) or not isinstance(m, int | float) or not m >= 8:
            msg = f"max_cells={m!r} must be a whole number of at least 8"
            raise ValueError(msg)
        object.__setattr__(self, "max_cells", int(m))
        k = self.interpreted_steps
        if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 0):
            msg = f"interpreted_steps={k!r} must be None or a whole number >= 0"
            raise ValueError(msg)

    def replace(self, **changes) -> Accuracy:
        """A copy with some settings changed (``None`` values are ignored)."""
        changes = {k: v for k, v in changes.items() if v is not None}
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            known = ", ".join(f.name for f in dataclasses.fields(self))
            msg = f"accuracy has no setting {unknown[0]!r}; its settings are {known}"
            raise ValueError(msg)
        return dataclasses.replace(self, **changes)


#: the named levels; chosen on the measured Pareto front (docs/performance.md)
LEVELS: dict[str, Accuracy] = {
    "fast": Accuracy(rtol=1e-3, cells_per_l0=6, cells_per_ly=30, name="fast"),
    "default": Accuracy(rtol=1e-5, cells_per_l0=12, cells_per_ly=60, name="default"),
    "accurate": Accuracy(rtol=1e-8, cells_per_l0=24, cells_per_ly=120, name="accurate"),
}


def resolve(spec: str | Accuracy | None = "default", **changes) -> Accuracy:
    """Resolve an accuracy given by name or object, with `changes` applied.

    Args:
        spec: ``"fast"``, ``"default"``, ``"accurate"``, an :class:`Accuracy`, or
            None (the default level)
        **changes: settings to override (``rtol=1e-7``); ``None`` values are
            ignored, so optional command-line flags pass straight through

    Raises:
        ValueError: for an unknown level (the message lists the known ones) or an
            unknown or invalid setting
    """
    if spec is None:
        spec = "default"
    if isinstance(spec, Accuracy):
        base = spec
    elif isinstance(spec, str):
        if spec not in LEVELS:
            msg = (
                f"unknown accuracy {spec!r}; the levels are: {', '.join(LEVELS)} "
                "(or an epply_pde.Accuracy)"
            )
            raise ValueError(msg)
        base = LEVELS[spec]
    else:
        msg = f"accuracy must be a level name or an Accuracy, not {spec!r}"
        raise TypeError(msg)
    return base.replace(**changes) if changes else base

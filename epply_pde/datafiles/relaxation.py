"""Stress relaxation after a step strain: stress or G(t) against time."""

from __future__ import annotations

import dataclasses

import numpy as np

from .read import (
    DataRecord,
    Role,
    check_increasing,
    drop_nonpositive,
    drop_start,
    select,
)
from .table import DataFileError, guarded
from .text import read_table

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os

    from .read import Selection

KINDS = ("modulus", "stress")
STEP_ITSELF = "t = 0: the step itself, not a reading"


def roles(kind: str | None = None) -> tuple[Role, ...]:
    """The time and value columns; `kind` restricts what the value may be."""
    if kind is not None and kind not in KINDS:
        msg = f"kind={kind!r}: use 'stress' or 'modulus' (G(t) = stress/step)"
        raise DataFileError(msg)
    hint = "pass --kind stress|modulus"
    return (
        Role("time", ("time",)),
        Role("value", (kind,) if kind else KINDS, True, hint),
    )


ROLES = roles()


@dataclasses.dataclass(frozen=True)
class RelaxationData(DataRecord):
    """A measured relaxation curve (stress or relaxation modulus) in SI units.

    Args:
        times: times since the step [s], positive and strictly increasing
        values: stress or relaxation modulus G(t) [Pa]
        kind: "stress" or "modulus"

    and the fields of :class:`~epply_pde.datafiles.read.DataRecord`
    """

    times: np.ndarray
    values: np.ndarray
    kind: str


def drop_step_row(sel: Selection) -> None:
    """The step itself (t = 0) opens many exports: it is not a reading time."""
    drop_start(sel, STEP_ITSELF)


@guarded
def read_relaxation(
    path: str | os.PathLike[str],
    *,
    time_column: str | int | None = None,
    value_column: str | int | None = None,
    kind: str | None = None,
    sample: str | int | None = None,
    sample_column: str | int | None = None,
    positive: bool = True,
    decimal: str | None = None,
    step: int | str | None = None,
) -> RelaxationData:
    """Read a relaxation curve: (time, stress) or (time, G(t)).

    Args:
        path: the data file
        time_column, value_column: column names or 1-based numbers (default:
            detected; a relaxation modulus column is preferred over a stress)
        kind: "stress" or "modulus" (default: from the value column's name)
        sample, sample_column, decimal, step: as for
            :func:`~epply_pde.datafiles.read_flow_curve`
        positive: values must be positive (a fit in log space needs them): a
            few non-positive rows are dropped and listed, more refuse the file

    Raises:
        DataFileError: naming the problem and the fix; times must increase
            strictly, and be positive (a few rows before the step are dropped)
    """
    sel = select(
        read_table(path, decimal=decimal),
        roles(kind),
        {"time": time_column, "value": value_column},
        sample=sample,
        sample_column=sample_column,
        step=step,
        kind="relaxation",
    )
    drop_step_row(sel)
    check_increasing(sel)
    drop_nonpositive(
        sel, "time", "reading times are counted from the step (t = 0)",
        fix="reading times are counted from the step (t = 0); delete rows at t <= 0",
    )  # fmt: skip
    if positive:
        why = "a fit in log space needs positive values"
        fix = f"{why}; delete the row (or negate a (-,+) reading)"
        drop_nonpositive(sel, "value", why, fix=fix)
    return RelaxationData(
        sel.values["time"],
        sel.values["value"],
        sel.quantity["value"],
        **sel.record(("time", "value")),
    )

"""Creep: strain or compliance against time, at a stated stress."""

from __future__ import annotations

import dataclasses

import numpy as np

from .read import (
    DataRecord,
    Role,
    check_increasing,
    drop_nonpositive,
    drop_start,
    open_curve,
    stated,
)
from .table import DataFileError, guarded

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Mapping

ROLES = (
    Role("time", ("time",)),
    Role("strain", ("strain",), required=False),
    Role("compliance", ("compliance",), required=False),
    Role("stress", ("stress",), required=False),
)
ONE_OF = (("strain", "compliance"),)
LOAD = "t = 0: the stress is applied, not a reading"


@dataclasses.dataclass(frozen=True)
class CreepData(DataRecord):
    """A measured creep curve in SI units.

    Args:
        times: times since the stress was applied [s], > 0 (the row at t = 0 is
            dropped), increasing
        strain: strain (a fraction), of the stress's sign
        compliance: creep compliance J(t) = strain / stress [1/Pa]
        stress: the imposed stress [Pa]
        stress_source: "stated", "step parameter 'Stress'", or the column it was
            read from (held: :func:`~epply_pde.datafiles.steps.held`)
        derived: "strain" or "compliance" if the file did not hold it
        measured: what the file holds: "strain", or "compliance" (J(t) given, the
            strain derived as J x stress); a fit compares the measured one

    and the fields of :class:`~epply_pde.datafiles.read.DataRecord`
    """

    times: np.ndarray
    strain: np.ndarray
    compliance: np.ndarray
    stress: float
    stress_source: str
    derived: tuple[str, ...]
    measured: str = "strain"


@guarded
def read_creep(
    path: str | os.PathLike[str],
    *,
    stress: float | str | None = None,
    columns: Mapping[str, str | int] | None = None,
    sample: str | int | None = None,
    sample_column: str | int | None = None,
    decimal: str | None = None,
    step: int | str | None = None,
) -> CreepData:
    """Read a creep curve: strain or compliance J(t) against time.

    Args:
        path: the data file
        stress: the imposed stress: a number in Pa or a string ("12 Pa"); default:
            the step's parameter line, else a held stress column
        columns: {role: column name or 1-based number} for any of "time",
            "strain", "compliance", "stress" (default: detected)
        sample, sample_column, decimal, step: as for
            :func:`~epply_pde.datafiles.read_flow_curve`

    Raises:
        DataFileError: naming the problem and the fix (a compliance without any
            stated stress: pass stress=, the CLI's --stress)
    """
    sel = open_curve(
        path, ROLES, columns, one_of=ONE_OF, sample=sample,
        sample_column=sample_column, decimal=decimal, step=step, kind="creep",
    )  # fmt: skip
    measured = "strain" if "strain" in sel.columns else "compliance"
    try:
        stress, source = stated(
            sel, stress, "stress", "stress", "creep stress", "stress"
        )
    except DataFileError as err:
        if measured == "compliance" and "states no" in str(err):
            msg = (
                f"{sel.table.path}: the file gives the creep compliance J(t) "
                f"(column {sel.columns['compliance'].header!r}) but no creep "
                "stress; pass --stress S (stress=S, in Pa) to read it as strain "
                "J x S"
            )
            raise DataFileError(msg) from None
        raise
    drop_start(sel, LOAD)
    check_increasing(sel)
    drop_nonpositive(
        sel,
        "time",
        "times are counted from the load (t = 0)",
        fix="times are counted from the load; delete rows at t < 0",
    )
    sign = float(np.sign(stress))
    if measured == "strain":
        why = "a creep's strain has its stress's sign (a fit in log space)"
        drop_nonpositive(sel, "strain", why, sign=sign)
    else:
        why = "a creep compliance is positive (a fit in log space)"
        drop_nonpositive(sel, "compliance", why)
    return _record(sel, stress, source, measured)


def _record(sel, stress, source, measured) -> CreepData:
    derived = []
    if "strain" in sel.columns:
        strain = sel.values["strain"]
    else:
        strain = sel.values["compliance"] * stress
        derived.append("strain")
    if "compliance" in sel.columns:
        compliance = sel.values["compliance"]
    else:
        compliance = strain / stress
        derived.append("compliance")
    return CreepData(
        sel.values["time"],
        strain,
        compliance,
        stress,
        source,
        tuple(derived),
        measured,
        **sel.record(("time", "strain", "compliance", "stress")),
    )

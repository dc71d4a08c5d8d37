"""Steady flow curves: shear stress against shear rate."""

from __future__ import annotations

import dataclasses

import numpy as np

from .read import DataRecord, Role, drop_nonpositive, select
from .table import guarded
from .text import read_table

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os

ROLES = (Role("rate", ("rate",)), Role("stress", ("stress",)))


@dataclasses.dataclass(frozen=True)
class FlowCurveData(DataRecord):
    """A measured steady flow curve in SI units.

    Args:
        rates: shear rates [1/s]
        stress: shear stresses [Pa]

    and the fields of :class:`~epply_pde.datafiles.read.DataRecord` (sample, path,
    columns, units, assumed_units, lines, dropped_lines, drop_reasons, step,
    step_index, rows_read, parameters, notes, vendor).
    """

    rates: np.ndarray
    stress: np.ndarray


@guarded
def read_flow_curve(
    path: str | os.PathLike[str],
    *,
    rate_column: str | int | None = None,
    stress_column: str | int | None = None,
    sample: str | int | None = None,
    sample_column: str | int | None = None,
    positive: bool = True,
    decimal: str | None = None,
    step: int | str | None = None,
) -> FlowCurveData:
    """Read a (shear rate, stress) flow curve from a data file.

    Args:
        path: the data file (see :mod:`epply_pde.datafiles` for the formats)
        rate_column, stress_column: column names or 1-based numbers (default:
            detected from the header)
        sample: which curve, when the file holds several (a sample id or a step
            name; :func:`~epply_pde.datafiles.curves` lists them)
        sample_column: the column that tells curves apart (default: detected)
        positive: rates and stresses must be positive (a fit in log space needs
            them): a few non-positive rows are dropped and listed, more refuse
            the file
        decimal: the decimal mark, '.' or ',' (default: from the file)
        step: the step to read, its 1-based number or its name
            (:func:`~epply_pde.datafiles.steps` lists them); default: the one
            flow-curve step of the file

    Raises:
        DataFileError: naming the problem and the fix
    """
    sel = select(
        read_table(path, decimal=decimal),
        ROLES,
        {"rate": rate_column, "stress": stress_column},
        sample=sample,
        sample_column=sample_column,
        step=step,
        kind="flow_curve",
    )
    if positive:
        why = "a fit in log space needs positive values"
        fix = (
            f"{why}; delete the row (or use |rate|, |stress| of a reversed sweep, "
            "or positive=False)"
        )
        drop_nonpositive(sel, "rate", why, fix=fix)
        drop_nonpositive(sel, "stress", why, fix=fix)
    return FlowCurveData(
        sel.values["rate"], sel.values["stress"], **sel.record(("rate", "stress"))
    )

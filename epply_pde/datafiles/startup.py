"""Start-up of shear: stress against strain or time, at a stated rate."""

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
from .table import guarded

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Mapping

ROLES = (
    Role("stress", ("stress",)),
    Role("strain", ("strain",), required=False),
    Role("time", ("time",), required=False),
    Role("rate", ("rate",), required=False),
)
ONE_OF = (("strain", "time"),)
START = "t = 0: the start itself, not a reading"


@dataclasses.dataclass(frozen=True)
class StartUpData(DataRecord):
    """A measured start-up of shear in SI units.

    Args:
        times: times since the start [s], > 0 (the row at t = 0 is dropped)
        strain: strain since the start (a fraction)
        stress: shear stress [Pa], of the rate's sign
        rate: the imposed shear rate [1/s]
        rate_source: "stated", "step parameter 'Shear rate'", or the column it
            was read from (held: :func:`~epply_pde.datafiles.steps.held`)
        derived: which of "strain", "time" the file did not hold and were computed
            from the rate (strain = rate x time)

    and the fields of :class:`~epply_pde.datafiles.read.DataRecord`
    """

    times: np.ndarray
    strain: np.ndarray
    stress: np.ndarray
    rate: float
    rate_source: str
    derived: tuple[str, ...]


@guarded
def read_startup(
    path: str | os.PathLike[str],
    *,
    rate: float | str | None = None,
    columns: Mapping[str, str | int] | None = None,
    sample: str | int | None = None,
    sample_column: str | int | None = None,
    decimal: str | None = None,
    step: int | str | None = None,
) -> StartUpData:
    """Read a start-up curve: stress against strain or time (or both).

    Args:
        path: the data file
        rate: the imposed shear rate: a number in 1/s or a string ("0.5 1/s");
            default: the step's parameter line, else a held shear-rate column
        columns: {role: column name or 1-based number} for any of "stress",
            "strain", "time", "rate" (default: detected)
        sample, sample_column, decimal, step: as for
            :func:`~epply_pde.datafiles.read_flow_curve`

    Raises:
        DataFileError: naming the problem and the fix; times must be >= 0 and
            increase strictly
    """
    sel = open_curve(
        path, ROLES, columns, one_of=ONE_OF, sample=sample,
        sample_column=sample_column, decimal=decimal, step=step, kind="startup",
    )  # fmt: skip
    rate, source = stated(sel, rate, "rate", "rate", "start-up shear rate", "rate")
    derived = []
    if "time" not in sel.columns:
        sel.values["time"] = sel.values["strain"] / rate
        sel.quantity["time"] = "time"
        derived.append("time")
    drop_start(sel, START)
    check_increasing(sel)
    drop_nonpositive(
        sel,
        "time",
        "times are counted from the start (t = 0)",
        fix="times are counted from the start; delete rows at t < 0",
    )
    why = "a start-up's stress has its rate's sign (a fit in log space)"
    drop_nonpositive(sel, "stress", why, sign=float(np.sign(rate)))
    times = sel.values["time"]
    if "strain" in sel.columns:
        strain = sel.values["strain"]
    else:
        strain = rate * times
        derived.append("strain")
    return StartUpData(
        times,
        strain,
        sel.values["stress"],
        rate,
        source,
        tuple(derived),
        **sel.record(("strain", "time", "stress", "rate")),
    )

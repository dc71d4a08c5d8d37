"""Small-amplitude oscillatory shear: G' and G'' against angular frequency."""

from __future__ import annotations

import dataclasses

import numpy as np

from .read import DataRecord, Role, drop_nonpositive, open_curve
from .table import guarded

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Mapping

ROLES = (
    Role("frequency", ("omega", "freq")),
    Role("storage", ("storage",)),
    Role("loss", ("loss",)),
    Role("strain", ("amplitude",), required=False),
    Role("time", ("time",), required=False),
)


@dataclasses.dataclass(frozen=True)
class SAOSData(DataRecord):
    """A measured frequency sweep in SI units.

    Args:
        omega: angular frequencies [rad/s] (a column in Hz is converted, x 2 pi)
        storage: storage modulus G' [Pa]
        loss: loss modulus G'' [Pa]
        strain: the strain amplitude of each point (a fraction; 1 % = 0.01), or
            None if the file has no such column (nan where a cell is empty)
        times: when each point was measured [s] (a time column), or None

    and the fields of :class:`~epply_pde.datafiles.read.DataRecord` (columns and
    units in the order frequency, G', G'', strain).
    """

    omega: np.ndarray
    storage: np.ndarray
    loss: np.ndarray
    strain: np.ndarray | None
    times: np.ndarray | None = None


@guarded
def read_saos(
    path: str | os.PathLike[str],
    *,
    columns: Mapping[str, str | int] | None = None,
    sample: str | int | None = None,
    sample_column: str | int | None = None,
    decimal: str | None = None,
    step: int | str | None = None,
    positive: bool = True,
) -> SAOSData:
    """Read a frequency sweep: G', G'' (and the strain amplitude) against frequency.

    An angular-frequency column (``Angular frequency``, ``omega``) is preferred
    over a frequency column (``Frequency [Hz]``); a frequency must state its unit,
    and Hz is converted to rad/s explicitly (x 2 pi).

    Args:
        path: the data file
        columns: {role: column name or 1-based number} for any of "frequency",
            "storage", "loss", "strain", "time" (default: detected)
        sample, sample_column, decimal, step: as for
            :func:`~epply_pde.datafiles.read_flow_curve`
        positive: G' and G'' must be positive (a fit in log space needs them): a
            few non-positive rows (noise at the highest frequencies) are dropped
            and listed, more refuse the file

    Raises:
        DataFileError: naming the problem and the fix; frequencies must be positive
    """
    sel = open_curve(
        path, ROLES, columns, sample=sample, sample_column=sample_column,
        decimal=decimal, step=step, kind="saos",
    )  # fmt: skip
    drop_nonpositive(sel, "frequency", "a frequency is positive",
                     fix="delete the row (a frequency is positive)")  # fmt: skip
    if positive:
        why = "a fit in log space needs positive moduli"
        fix = f"{why}; delete the row (or read with positive=False)"
        drop_nonpositive(sel, "storage", why, fix=fix)
        drop_nonpositive(sel, "loss", why, fix=fix)
    return SAOSData(
        sel.values["frequency"],
        sel.values["storage"],
        sel.values["loss"],
        sel.values.get("strain"),
        times=sel.values.get("time"),
        **sel.record(("frequency", "storage", "loss", "strain", "time")),
    )

"""Residual-stress-probe readings: stress against time after each step, for
several steps and conditioning directions in one file [Owens 2025, Fig. 1a].

The readings are told apart by sections (a TRIOS step, a sheet, a block with its
own header) or by columns: a sample column, a step-strain column (``Step``,
``Step strain [%]``) and a direction column (``Direction``: ``+``/``-``,
``(+,+)``/``(-,+)``, ``forward``/``reverse``). A reading's step strain and
conditioning direction come from those columns, or else from its title or sample
id (``"(-,+) step 1 %"``); they are None where the file does not state them.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from ..quantities import lookup_unit
from .columns import choose
from .names import DIRECTION_NAMES, STEP_NAMES
from .read import DataRecord, Role, check_increasing, drop_nonpositive, find, take
from .relaxation import drop_step_row
from .table import DataFileError, guarded
from .text import read_table

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Mapping

    from .table import Section

ROLES = (Role("time", ("time",)), Role("stress", ("stress",)))


def keys(section: Section):
    """The step and direction columns of a section (they split its readings)."""
    return [c for c in section.columns if c.key in STEP_NAMES + DIRECTION_NAMES]


@dataclasses.dataclass(frozen=True)
class ProbeReading:
    """One reading: stress after a step, from one conditioning.

    Args:
        label: the reading's id (section title, sample, step, direction)
        step: the step strain (a fraction; 1 % = 0.01), or None if not stated
        conditioning: the sign of the conditioning rate relative to the step:
            +1 for (+,+), -1 for (-,+), 0 for (0,+) (none), or None if not stated
        times: times since the step [s], positive and strictly increasing
        stress: shear stress [Pa] (a (-,+) reading may be negative)
        lines: the file line of each point
    """

    label: str
    step: float | None
    conditioning: int | None
    times: np.ndarray
    stress: np.ndarray
    lines: tuple[int, ...]

    @property
    def notation(self) -> str | None:
        """str: the paper's notation, "(+,+)", "(-,+)" or "(0,+)", or None."""
        if self.conditioning is None:
            return None
        return f"({'+-0'[(1, -1, 0).index(self.conditioning)]},+)"


@dataclasses.dataclass(frozen=True)
class ProbeData(DataRecord):
    """The readings of a residual-stress-probe file, in SI units.

    Args:
        readings: one :class:`ProbeReading` per step and direction, in file order

    and the fields of :class:`~epply_pde.datafiles.read.DataRecord`, for the
    whole file (sample is None).
    """

    readings: tuple[ProbeReading, ...]


_NUM = r"[-+]?\d+(?:[.,]\d+)?(?:[eE][-+]?\d+)?"
_PERCENT = re.compile(rf"({_NUM})\s*%")
_STEP = re.compile(rf"step(?:\s*strain)?\s*[=:]?\s*({_NUM})(?!\s*[\d%])", re.I)
_NOTATION = re.compile(r"\(\s*([+\-0])\s*,\s*[+\-]\s*\)")
_WORDS = {
    1: ("forward", "positive", "same"),
    -1: ("reverse", "reversed", "negative", "opposite", "backward"),
    0: ("none", "unconditioned", "rest"),
}


def step_of(text: str | float, unit: str | None = None) -> float | None:
    """A step strain from a cell or a title: ``1 %``, ``0.01``, ``step 0.3 %``."""
    if isinstance(text, float):
        factor = lookup_unit(unit, "strain")[1] if unit else 1.0
        return text * factor
    m = _PERCENT.search(text)
    if m:
        return float(m[1].replace(",", ".")) / 100.0
    m = _STEP.search(text) or re.fullmatch(rf"\s*({_NUM})\s*", text)
    if m:
        factor = lookup_unit(unit, "strain")[1] if unit else 1.0
        return float(m[1].replace(",", ".")) * factor
    return None


def conditioning_of(text: str | float, unit: str | None = None) -> int | None:
    """The conditioning sign from a cell or a title: ``(-,+)``, ``reverse``, ``-1``."""
    if isinstance(text, float):
        return int(np.sign(text))
    t = text.strip().lower().replace("−", "-")
    m = _NOTATION.search(t)
    if m:
        return {"+": 1, "-": -1, "0": 0}[m[1]]
    if t in ("+", "-"):
        return 1 if t == "+" else -1
    if re.fullmatch(r"[-+]?\d+", t):
        return int(np.sign(int(t)))
    words = set(re.findall(r"[a-z]+", t))
    for sign, names in _WORDS.items():
        if words & set(names):
            return sign
    return None


def _stated(sel, label, parse, names):
    """A reading's step or direction: its column (constant over its rows), else
    its label."""
    cols = [c for c in sel.section.columns if c.key in names]
    for c in cols:
        cells = {sel.section.rows[k][c.index] for k in sel.idx}
        if len(cells) == 1:
            value = parse(cells.pop(), c.unit)
            if value is not None:
                return value
    return parse(label)


@guarded
def read_probe(
    path: str | os.PathLike[str],
    *,
    columns: Mapping[str, str | int] | None = None,
    sample: str | int | None = None,
    sample_column: str | int | None = None,
    decimal: str | None = None,
    step: int | str | None = None,
) -> ProbeData:
    """Read every reading of a residual-stress-probe file.

    Args:
        path: the data file
        columns: {role: column name or 1-based number} for "time" and "stress"
            (default: detected; a step or interval time is preferred over a total
            time)
        sample: read only the reading with this id (default: all)
        sample_column: the column that tells readings apart (default: detected)
        decimal, step: as for :func:`~epply_pde.datafiles.read_flow_curve` (a
            step reads only the readings of that step)

    Raises:
        DataFileError: naming the problem and the fix; in each reading the times
            after the step must be positive and increase strictly
    """
    table = read_table(path, decimal=decimal)
    given = dict(columns or {})
    found = find(
        table, ROLES, given, sample_column=sample_column, keys=keys, step=step,
        many=True,
    )  # fmt: skip
    if sample is not None:
        found = [choose(table, found, sample, "reading")]
    readings: list[ProbeReading] = []
    first: dict | None = None
    dropped: list = []
    for entry in found:
        sel = take(table, entry, ROLES, given)
        drop_step_row(sel)
        check_increasing(sel)
        drop_nonpositive(
            sel, "time", "reading times are counted from the step (t = 0)",
            fix="reading times are counted from the step (t = 0); delete rows at "
            "t < 0",
        )  # fmt: skip
        label = entry[0]
        readings.append(
            ProbeReading(
                label,
                _stated(sel, label, step_of, STEP_NAMES),
                _stated(sel, label, conditioning_of, DIRECTION_NAMES),
                sel.values["time"],
                sel.values["stress"],
                tuple(sel.section.lines[sel.idx].tolist()),
            )
        )
        first = first or sel.record(("time", "stress"))
        dropped += sel.dropped
    if first is None:  # pragma: no cover - find() refuses a file without readings
        raise DataFileError(f"{path}: no reading found")
    dropped = sorted(set(dropped))  # a section's skipped lines, once
    lines = [n for r in readings for n in r.lines]
    record = {
        **first,
        "sample": None,
        "step": first["step"] if step is not None else None,
        "rows_read": len(lines) + len(dropped),
        "lines": tuple(lines),
        "dropped_lines": tuple(n for n, _ in dropped),
        "drop_reasons": tuple(r for _, r in dropped),
    }
    return ProbeData(tuple(readings), **record)

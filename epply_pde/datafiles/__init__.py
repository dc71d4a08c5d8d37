"""Reading measured rheometer tables: flow curves, relaxation, SAOS, start-up,
creep and residual-stress-probe readings.

Every row of a data file is either read, or reported as dropped with its line and
the reason (``data.dropped_lines``, ``data.drop_reasons``, ``data.dropped_rows()``);
a file whose numbers cannot be read unambiguously is refused. Every problem is a
:class:`DataFileError` (a ``ValueError``) with one line that names the file, the
line or column, the bad value and the fix.

Files
    Text tables (CSV, TSV, ``;``-separated, whitespace-aligned; TRIOS and
    RheoCompass text exports) and Excel workbooks (``.xlsx``, through openpyxl:
    ``pip install "epply-pde[xlsx]"``). Text is UTF-8 (a BOM is skipped), UTF-16
    with a BOM, or else Windows-1252/Latin-1; CRLF, CR and LF line ends alike.

Fields
    The delimiter is the first of tab, ``;``, ``,`` found (outside quotes) in at
    least half the non-blank lines; otherwise runs of spaces. Cells in double
    quotes may hold the delimiter (``"1,234.5"``). Trailing delimiters give empty
    cells, which are harmless. A data row with a value beyond the header's last
    column (an unquoted ``1,234.5`` in a CSV splits in two) makes its table
    unusable: the reader refuses it, naming the line.

Lines
    Blank lines and lines starting with ``#`` are never data and never end a
    table: only a new header row does. A header row has two or more text cells
    and no number, and a data row follows it (after an optional units row such
    as ``[Pa]``, ``(1/s)``, ``1/s`` and rows of empty cells). A header row right
    under a data row starts a new table only if it names a known column;
    otherwise it is a line without numbers inside the table. Lines inside a
    table that hold no number (``n/a;n/a``, a stray title) are dropped and
    reported; lines after a table's last data row title the next table (TRIOS
    ``[step]`` blocks, RheoCompass ``Result:`` and ``Interval and data points:``
    lines) or are a footer. Lines before the first header are the file's
    header block. A file without any header row is one table with columns
    ``column 1``, ``column 2``, ...

Numbers
    One decimal mark per file, ``.`` or ``,``: the one that the cells show
    unambiguously (``0,5``, ``12.25``, ``1,5e3``, ``0.125``, ``1234,567``, or the
    last mark of ``1,234.5`` and ``1.234,5``). A file that shows both is
    refused. A file where no cell shows it takes ``.`` if it is comma-separated;
    otherwise a number such as ``1,234`` (one mark, three digits after it) could
    be 1.234 or 1234, and the file is refused, naming the line; pass
    ``decimal=','`` or ``decimal='.'`` to say which. Once the mark is known, every
    other separator in a number (``,`` ``.``, space, no-break or thin space,
    apostrophe) must group the integer part in threes and is removed
    (``1,234,567.5``, ``1.234,5``, ``12 345``, ``1'234``); a cell grouped otherwise
    (``12,34.5``) is not a number. ``nan`` and ``inf`` are numbers, refused when
    used. A used cell that is empty drops its row (reported); one that holds text
    refuses the file.

Several curves in one file
    Tables (TRIOS steps, RheoCompass intervals, blank-line-separated blocks with
    their own header, workbook sheets) and a sample column (``sample_id``,
    ``sample``, ``id``, ``name``, ...) tell curves apart: :func:`curves` lists them
    and the readers take ``sample=`` to choose one (refusing without it when there
    are several).

Columns and units
    Columns are found by name (see :mod:`epply_pde.datafiles.names`) or given
    explicitly (a name, or a 1-based number). Units come from the header
    (``Stress [Pa]``, ``Shear rate (1/s)``, ``stress_Pa``, ``time_s``) or a units
    row, and are converted to SI by :mod:`epply_pde.quantities`, the package's one
    unit table (a frequency in Hz is x 2 pi to rad/s). A column without a unit is
    taken in SI, and the result says so (``assumed_units``); a frequency must state
    its unit (Hz or rad/s).
"""

from __future__ import annotations

from .columns import curves_of
from .creep import CreepData, read_creep
from .flow import FlowCurveData, read_flow_curve
from .probe import ProbeData, ProbeReading, read_probe
from .read import usable
from .relaxation import RelaxationData, read_relaxation
from .saos import SAOSData, read_saos
from .startup import StartUpData, read_startup
from .steps import FIT_KINDS, StepInfo, steps, table_steps
from .table import Column, DataFileError, Section, Table, guarded
from .text import read_table

__all__ = [
    "FIT_KINDS",
    "Column",
    "CreepData",
    "DataFileError",
    "FlowCurveData",
    "ProbeData",
    "ProbeReading",
    "RelaxationData",
    "SAOSData",
    "Section",
    "StartUpData",
    "StepInfo",
    "Table",
    "curves",
    "read_creep",
    "read_flow_curve",
    "read_probe",
    "read_relaxation",
    "read_saos",
    "read_startup",
    "read_table",
    "steps",
]


def _kinds():
    from . import creep, flow, probe, relaxation, saos, startup

    return {
        "flow_curve": flow,
        "relaxation": relaxation,
        "saos": saos,
        "startup": startup,
        "creep": creep,
        "probe": probe,
    }


@guarded
def curves(path, kind: str = "flow_curve", **columns) -> list[str]:
    """List the ids of the curves of one kind in a file (for ``sample=``).

    Args:
        path: the data file
        kind: "flow_curve", "relaxation", "saos", "startup", "creep" or "probe"
            (the probe lists its readings: one per step and direction)
        **columns: the column options of the matching reader (``rate_column``,
            ``columns={...}``, ``sample_column``, ``decimal``, ``kind`` for a
            relaxation, ...)
    """
    kinds = _kinds()
    if kind not in kinds:
        msg = f"kind={kind!r}: use one of {', '.join(repr(k) for k in kinds)}"
        raise ValueError(msg)
    module = kinds[kind]
    table = read_table(path, decimal=columns.get("decimal"))
    roles = module.roles(columns.get("kind")) if kind == "relaxation" else module.ROLES
    named = columns.get("columns") or {}
    given = {r.name: columns.get(f"{r.name}_column", named.get(r.name)) for r in roles}
    keys = getattr(module, "keys", None)
    ok = usable(table, roles, given, getattr(module, "ONE_OF", ()))
    chosen = [st for st in table_steps(table) if ok(st.section)]
    found = curves_of(table, chosen, columns.get("sample_column"), keys)
    return [f[0] for f in found]

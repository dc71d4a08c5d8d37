"""Reading measured rheometer tables: flow curves, relaxation, SAOS, start-up,
creep and residual-stress-probe readings, from plain tables and from instrument
exports as the software writes them.

Every row of a data file is either read, or reported as dropped with its line and
the reason (``data.dropped_lines``, ``data.drop_reasons``, ``data.dropped_rows()``;
``len(data.lines) + len(data.dropped_lines) == data.rows_read``); a file whose
numbers cannot be read unambiguously is refused. Every problem is a
:class:`DataFileError` (a ``ValueError``) with one line that names the file, the
line or column, the bad value and the fix; any other failure inside a reader is
turned into one too.

Files
    Text tables (CSV, TSV, ``;``-separated, whitespace-aligned) and exports of TA
    TRIOS, Anton Paar RheoCompass and Malvern/Netzsch rSpace
    (:mod:`~epply_pde.datafiles.vendors`), and Excel workbooks (``.xlsx``,
    through openpyxl: ``pip install "epply-pde[xlsx]"``). Text is UTF-8 (a BOM is
    skipped), UTF-16 with a BOM, or else Windows-1252/Latin-1; CRLF, CR and LF
    line ends alike.

Fields
    The delimiter is the first of tab, ``;``, ``,`` found (outside quotes) in at
    least half the non-blank lines; otherwise runs of spaces. Cells in double
    quotes may hold the delimiter (``"1,234.5"``). Trailing delimiters give empty
    cells, which are harmless. A data row with a value beyond the header's last
    column (an unquoted ``1,234.5`` in a CSV splits in two) makes its table
    unusable: the reader refuses it, naming the line. (In a workbook, cells
    beyond the header are unnamed columns, and a note.)

Lines
    Blank lines and lines starting with ``#`` are never data and never end a
    table: only a new header row does. A header row has two or more text cells
    and no number, and a data row follows it (after an optional units row such
    as ``[Pa]``, ``(1/s)``, ``1/s``, RheoCompass's qualifier row, and rows of
    empty cells). A header row right under a data row starts a new table only if
    it names a known column; otherwise it is a line without numbers inside the
    table. The table's own header repeated right under a data row is dropped and
    reported (with its units row). Lines inside a table that hold no number
    (``n/a;n/a``, a stray title) and points the software marks invalid
    (``12 (invalid)``) are dropped and reported; lines after a table's last data
    row title the next table or are a footer (a note). Lines before the first
    header are the file's header block. A file without any header row is one
    table with columns ``column 1``, ``column 2``, ...

Metadata
    In a file laid out in TRIOS blocks, the lines before the first block and the
    blocks other than ``[step]`` (``[File Parameters]``, ... ``[Analysis]``) are
    metadata (``Table.metadata``); RheoCompass ``Project:``, ``Test:``,
    ``Result:`` and ``Interval and data points:`` lines (in English, French or
    German) title the tables that follow. Metadata and titles never reach number
    parsing. The key-value lines between a step's title and its header are its
    parameters (``Stress<TAB>12 Pa``).

Numbers
    One decimal mark per file, ``.`` or ``,``: the one that the data cells show
    unambiguously (``0,5``, ``12.25``, ``1,5e3``, ``0.125``, ``1234,567``, or the
    last mark of ``1,234.5`` and ``1.234,5``). A file that shows both is
    refused, naming a line of each. A file where no cell shows it takes ``.`` if
    it is comma-separated; otherwise a number such as ``1,234`` (one mark, three
    digits after it) could be 1.234 or 1234, and the file is refused, naming the
    line; pass ``decimal=','`` or ``decimal='.'`` to say which. Once the mark is
    known, every other separator in a number (``,`` ``.``, space, no-break or
    thin space, apostrophe) must group the integer part in threes and is removed
    (``1,234,567.5``, ``1.234,5``, ``12 345``, ``1'234``); a cell grouped
    otherwise (``12,34.5``) is not a number. ``nan`` and ``inf`` are numbers,
    refused when used. A used cell that is empty drops its row (reported); one
    that holds text refuses the file. Long runs of clean numeric rows are read at
    once by numpy's C reader (:mod:`~epply_pde.datafiles.fast`): the same floats,
    lines and refusals as row by row.

Steps
    Tables (TRIOS steps, RheoCompass intervals, rSpace actions, blank-line-
    separated blocks with their own header, workbook sheets) are the file's
    steps: :func:`steps` lists them with the data kind of each, told from its
    columns (:mod:`~epply_pde.datafiles.steps`), and every reader takes ``step=``
    (a 1-based number or a name). Without it a reader takes the one step of its
    kind, and refuses several, listing them (``DataFileError.choices``). A sample
    column (``sample_id``, ``sample``, ``id``, ``name``, ...) tells curves apart
    within a step: :func:`curves` lists them and the readers take ``sample=``.

Rows a kind cannot use
    The row at t = 0 that opens a relaxation, creep, start-up or probe reading
    (the step, the load, the start) is dropped and reported. A kind that needs
    positive values (a fit in log space: flow-curve rates and stresses, G' and
    G'', relaxation values, times after the step, creep strains and start-up
    stresses of their load's sign) drops the rows that are not, and says so in
    ``notes``, when they are few (at most a quarter of the rows, or one run at
    an end of the curve that is at most half of it, three rows kept); more
    refuse the file, naming the first line. Probe readings may change sign.

Columns and units
    Columns are found by name (see :mod:`epply_pde.datafiles.names`, in the
    vendors' languages too) or given explicitly (a name, or a 1-based number).
    Units come from the header (``Stress [Pa]``, ``Shear rate (1/s)``,
    ``Shear rate(s-¹)``, ``stress_Pa``, ``time_s``) or a units row, and are
    converted to SI by :mod:`epply_pde.quantities`, the package's one unit table
    (a frequency in Hz is x 2 pi to rad/s). A column without a unit is taken in
    SI, and the result says so (``assumed_units``); a frequency must state its
    unit (Hz or rad/s).
"""

from __future__ import annotations

from .columns import curves_of
from .creep import CreepData, read_creep
from .flow import FlowCurveData, read_flow_curve
from .probe import ProbeData, ProbeReading, read_probe
from .read import prefer_kind, usable
from .relaxation import RelaxationData, read_relaxation
from .saos import SAOSData, read_saos
from .startup import StartUpData, read_startup
from .steps import FIT_KINDS, StepInfo, steps, table_steps
from .table import Column, DataFileError, Section, Table, guarded
from .text import read_table

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os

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
def curves(
    path: str | os.PathLike[str], kind: str = "flow_curve", **columns
) -> list[str]:
    """List the ids of the curves of one kind in a file (for ``sample=``): those
    of the steps of that kind (or of no kind their columns tell) when several
    steps hold the kind's columns.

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
    if kind != "probe":
        chosen = prefer_kind(table, chosen, kind, loose=True)
    found = curves_of(table, chosen, columns.get("sample_column"), keys)
    return [f[0] for f in found]

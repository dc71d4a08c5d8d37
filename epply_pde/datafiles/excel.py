"""Excel workbooks (.xlsx) through openpyxl: each sheet is a section, or several.

Numbers come typed from the cells (no decimal mark to guess); text cells that
look like numbers (a column formatted as text) follow the rules of text files.
Formulas are read by the values the spreadsheet program saved with them; a
formula without a saved value (a workbook written by a script and never opened)
is an empty cell, and a note says which. Cells beyond the header's last column (a
comment column) are unnamed columns, never a reason to refuse the sheet; notes
beside or below the table are reported in the record's ``notes`` and skipped.
Each sheet decides its own decimal mark (``Table.decimal`` is "" if they differ;
each ``Section.decimal`` holds its own). A row's "line" is its row number in the
sheet, and messages name the sheet, the row and, where it helps, the cell.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt

from .table import DataFileError, Row, Table, build, column_letter

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, _dt.datetime | _dt.date | _dt.time | _dt.timedelta):
        return str(value)
    return str(value).strip()


def _open(path, data_only: bool):
    import openpyxl

    return openpyxl.load_workbook(path, read_only=True, data_only=data_only)


def _rows(path, sheet, formulas) -> tuple[list[Row], list[str]]:
    """The rows of one sheet (blank rows left out, setting the next row's gap)
    and the notes on formulas without saved values."""
    rows: list[Row] = []
    notes: list[str] = []
    gap = False
    f_rows = formulas.iter_rows(values_only=True) if formulas is not None else None
    for no, values in enumerate(sheet.iter_rows(values_only=True), 1):
        f_values = next(f_rows, ()) if f_rows is not None else ()
        try:
            cells = [_cell(v) for v in values]
        except Exception as err:  # a cell openpyxl returns oddly
            msg = (
                f"{path}: sheet {sheet.title!r} row {no} cannot be read "
                f"({type(err).__name__}: {err}); save the sheet again or export it "
                "as CSV"
            )
            raise DataFileError(msg) from None
        for j, f in enumerate(f_values or ()):
            if (
                isinstance(f, str)
                and f.startswith("=")
                and j < len(cells)
                and cells[j] == ""
            ):
                notes.append(
                    f"sheet {sheet.title!r} cell {column_letter(j)}{no} holds a "
                    f"formula without a saved value ({f[:30]}): read as empty; open "
                    "and save the workbook in a spreadsheet program to store its "
                    "values"
                )
        while cells and cells[-1] == "":
            cells.pop()
        if not cells or all(c == "" for c in cells):
            gap = gap or bool(rows)
            continue
        rows.append(Row(no, tuple(cells), None, gap))
        gap = False
    return rows, notes


def _sheet_sections(path, sheet, formulas, decimal, title):
    rows, notes = _rows(path, sheet, formulas)
    if not rows:
        return [], []
    place = f"sheet {sheet.title!r} row"
    try:
        table = build(str(path), rows, None, decimal, place, title, spreadsheet=True)
    except DataFileError:
        raise
    except Exception as err:
        msg = (
            f"{path}: sheet {sheet.title!r} cannot be read ({type(err).__name__}: "
            f"{err}); save it again or export it as CSV"
        )
        raise DataFileError(msg) from None
    sections = list(table.sections)
    if notes:
        s = sections[0]
        sections[0] = dataclasses.replace(s, notes=(*s.notes, *notes[:20]))
    return sections, table.metadata


def read_workbook(path: str | os.PathLike[str], decimal: str | None = None) -> Table:
    """Parse an .xlsx workbook; the sheets' tables become the sections.

    Raises:
        DataFileError: openpyxl missing (with the install command), a file that is
            not a workbook, or a workbook without data rows; any other problem in
            a sheet, naming the sheet and the row
    """
    try:
        import openpyxl  # noqa: F401
    except ImportError:
        msg = (
            f'{path}: reading .xlsx needs openpyxl; pip install "epply-pde[xlsx]" '
            "(or export the sheet as CSV)"
        )
        raise DataFileError(msg) from None
    try:
        book = _open(path, data_only=True)
        formulas = _open(path, data_only=False)
    except Exception as err:  # zipfile.BadZipFile, KeyError, InvalidFileException
        msg = f"{path} is not a readable .xlsx workbook ({err}); save it again as .xlsx"
        raise DataFileError(msg) from None
    sections, problems, metadata = [], [], []
    try:
        sheets = list(book.worksheets)
        titled = len(sheets) > 1
        for sheet, fsheet in zip(sheets, formulas.worksheets):
            title = sheet.title if titled else None
            try:
                found, meta = _sheet_sections(path, sheet, fsheet, decimal, title)
            except DataFileError as err:
                problems.append(str(err))
                continue
            sections += found
            metadata += meta
    finally:
        book.close()
        formulas.close()
    if not sections:
        msg = problems[0] if problems else f"{path} has no data rows in any sheet"
        raise DataFileError(msg)
    marks = {s.decimal for s in sections}
    return Table(
        str(path), tuple(sections), None, marks.pop() if len(marks) == 1 else "",
        None, tuple(metadata),
    )  # fmt: skip

"""A data file as sections of (header, units, rows), and its decimal mark.

The rules are in the package docstring (:mod:`epply_pde.datafiles`); this module
applies them to rows of cells, split from a text file
(:mod:`epply_pde.datafiles.text`) or read typed from a spreadsheet
(:mod:`epply_pde.datafiles.excel`). Instrument exports add structure that it
knows by its words (:mod:`epply_pde.datafiles.vendors`): metadata blocks
(``[File Parameters]``), step blocks (``[step]``), result and interval titles, unit
and qualifier rows, points marked invalid.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import re
from collections.abc import Sequence

import numpy as np

from ..quantities import lookup_unit
from . import decimals, vendors
from .fast import Block
from .names import known_name, normalise, split_unit, unit_key

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Callable
    from typing import ParamSpec, TypeVar

    from numpy.typing import ArrayLike

    _P = ParamSpec("_P")
    _T = TypeVar("_T")


class DataFileError(ValueError):
    """A data file that cannot be used; the message is one line naming the fix.

    Args:
        message: the one-line message
        choices: lines a command may print under it (the steps to choose from)
    """

    def __init__(self, message: str, choices: Sequence[str] = ()):
        super().__init__(message)
        self.choices = tuple(choices)


def guarded(func: Callable[_P, _T]):
    """A reader whose unexpected failures are one-line :class:`DataFileError` s
    naming the file (a fault of the reader: the message says to report it)."""
    signature = inspect.signature(func)

    @functools.wraps(func)
    def read(*args, **kwargs):
        """The reader, its unexpected failures one-line DataFileErrors."""
        signature.bind(*args, **kwargs)  # a wrong call stays a TypeError
        try:
            return func(*args, **kwargs)
        except (DataFileError, MemoryError, RecursionError):
            raise
        except Exception as err:
            path = args[0] if args else kwargs.get("path")
            what = " ".join(f"{type(err).__name__}: {err}".split())[:200]
            msg = (
                f"{path}: cannot be read ({what}); this is a fault of epply-pde's "
                "reader: please report it with the file"
            )
            raise DataFileError(msg) from err

    return read


@dataclasses.dataclass(frozen=True)
class Column:
    """One column of a section.

    Args:
        index: the 0-based field index in the rows
        header: the header text as written (plus the units-row entry, if any)
        label: the header without its unit
        unit: the unit as written, or None
    """

    index: int
    header: str
    label: str
    unit: str | None

    @property
    def key(self) -> str:
        """str: the normalised label used to match column names."""
        return normalise(self.label)


@dataclasses.dataclass(slots=True)
class Row:
    """One line of a file (or row of a sheet), split into cells.

    Args:
        no: its 1-based line (or sheet row) number
        fields: its cells: stripped text (or floats, from a spreadsheet); () if
            every cell is empty
        raw: the line as written (None for a spreadsheet row)
        gap: whether a blank line (or row) stands right before it
    """

    no: int
    fields: tuple
    raw: str | None = None
    gap: bool = False


class Rows(Sequence):
    """The data rows of a section: runs of split rows and numeric blocks.

    ``rows[k]`` is the k-th row's cells (a block's as floats, like a spreadsheet
    row); :meth:`numbers` reads one column of many rows at once.
    """

    def __init__(self, parts: list, width: int):
        self.parts = parts
        self.width = width
        sizes = [p.n if isinstance(p, Block) else len(p) for p in parts]
        self.starts = np.cumsum([0, *sizes])

    def __len__(self) -> int:
        return int(self.starts[-1])

    def _locate(self, k: int):
        if not 0 <= k < len(self):
            raise IndexError(k)
        i = int(np.searchsorted(self.starts, k, side="right")) - 1
        return self.parts[i], k - int(self.starts[i])

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        part, j = self._locate(int(k))
        if isinstance(part, Block):
            row = tuple(float(v) for v in part.values[j])
            return row + ("",) * (self.width - len(row))
        return part[j]

    def numbers(
        self, j: int, positions: ArrayLike, parse: Callable[[str], float | None]
    ):
        """Column `j` at rows `positions` as floats.

        Returns:
            (values, state): nan where not a number; state 0 for a number, 1 for
            an empty cell, 2 for text
        """
        pos = np.asarray(positions, dtype=np.int64)
        values = np.full(pos.size, np.nan)
        state = np.ones(pos.size, dtype=np.int8)
        for part, s, e in zip(self.parts, self.starts[:-1], self.starts[1:]):
            sel = np.flatnonzero((pos >= s) & (pos < e))
            if not sel.size:
                continue
            local = pos[sel] - s
            if isinstance(part, Block):
                if j < part.width:
                    values[sel] = part.values[local, j]
                    state[sel] = 0
                continue
            for n, k in zip(sel, local):
                cell = part[k][j]
                if cell == "":
                    continue
                v = parse(cell)
                if v is None:
                    state[n] = 2
                else:
                    values[n], state[n] = v, 0
        return values, state


@dataclasses.dataclass(frozen=True, eq=False)
class Section:
    """A header row, its columns and its data rows.

    Args:
        title: the section's title (a TRIOS step, a RheoCompass result and
            interval, a sheet) or None
        columns: the columns
        rows: the data rows (:class:`Rows`): text cells, floats from a
            spreadsheet or a numeric block
        lines: the 1-based line (or sheet row) of each row (an int array)
        skipped: ``(line, reason)`` of the lines inside the table that are not
            data (reported as dropped by the reader that uses the section)
        problem: why the section cannot be used (a row wider than the header),
            raised by the reader that chooses it
        place: how messages name a row: "line" or "sheet 'Flow' row"
        decimal: the decimal mark of its text cells (one per file, or per sheet)
        parameters: ``(name, value as written)`` of the step's parameters (the
            key-value lines between its title and its header)
        notes: what was skipped around the table (a stray note in a sheet)
        header_line: the line of its header row
    """

    title: str | None
    columns: tuple[Column, ...]
    rows: Rows
    lines: np.ndarray
    skipped: tuple[tuple[int, str], ...] = ()
    problem: str | None = None
    place: str = "line"
    decimal: str = "."
    parameters: tuple[tuple[str, str], ...] = ()
    notes: tuple[str, ...] = ()
    header_line: int = 0

    def number(self, cell: str | float) -> float | None:
        """One cell as a float (None if it is not a number)."""
        return decimals.parse(cell, self.decimal)

    def names(self) -> str:
        """str: the column headers, quoted and comma-separated (for messages)."""
        return ", ".join(repr(c.header) for c in self.columns)

    def at(self, line: int) -> str:
        """str: 'line 12' or "sheet 'Flow' row 12"."""
        return f"{self.place} {line}"


@dataclasses.dataclass(frozen=True, eq=False)
class Table:
    """A parsed data file: its sections, the delimiter and the decimal mark.

    Args:
        path: the file
        sections: its tables, in file order
        delimiter: the field separator (None: runs of spaces, or a workbook)
        decimal: the decimal mark ('' if a workbook's sheets differ)
        vendor: the software that wrote it, when its words show it ("TA TRIOS",
            "Anton Paar RheoCompass", "Malvern/Netzsch rSpace"), else None
        metadata: ``(block, name, value)`` of the metadata lines (TRIOS
            ``[File Parameters]`` ...; RheoCompass project and test), never read
            as numbers
    """

    path: str
    sections: tuple[Section, ...]
    delimiter: str | None
    decimal: str
    vendor: str | None = None
    metadata: tuple[tuple[str, str, str], ...] = ()

    def number(self, cell: str | float) -> float | None:
        """One cell as a float (None if it is not a number in this file)."""
        return decimals.parse(cell, self.decimal)


# --------------------------------------------------------------- row shapes

_UNIT_TOKEN = re.compile(r"[\w°µ·/^.%\-²³⁻¹*]{1,12}")


def _text(fields) -> list:
    return [f for f in fields if f != ""]


def _numeric(fields) -> int:
    return sum(decimals.is_number_shaped(f) for f in fields if f != "")


def _key_first(fields) -> bool:
    """A "key: value" line (``Interval and data points:;1;4``) is never data."""
    text = _text(fields)
    return bool(text) and isinstance(text[0], str) and text[0].endswith(":")


def _key_value(fields) -> bool:
    """``Number of points<TAB>3``: a text key and one value (a TRIOS header block)."""
    text = _text(fields)
    return len(text) == 2 and not decimals.is_number_shaped(text[0])


def _names_known(fields) -> bool:
    return any(known_name(normalise(str(f))) for f in _text(fields))


def _is_data(item) -> bool:
    if isinstance(item, Block):
        return True
    f = item.fields
    return bool(f) and _numeric(f) >= 1 and not _key_first(f)


def _invalid(item) -> bool:
    """A point the instrument software marks invalid (``12 (invalid)``)."""
    if isinstance(item, Block) or not item.fields:
        return False
    return any(isinstance(c, str) and vendors.INVALID.search(c) for c in item.fields)


def _is_header(fields) -> bool:
    text = _text(fields)
    first = str(text[0]) if text else ""
    if len(text) == 2 and (first.endswith(":") or normalise(first) in TITLE_KEYS):
        return False  # a "key: value" line of a header block
    return len(text) >= 2 and _numeric(fields) == 0


def _unitlike(field) -> bool:
    f = str(field).strip()
    if not f or (f[0] in "[(" and f[-1] in "])"):
        return True
    if f.endswith(":"):
        return False
    return lookup_unit(unit_key(f)) is not None or bool(_UNIT_TOKEN.fullmatch(f))


def _is_units(fields) -> bool:
    return bool(_text(fields)) and _numeric(fields) == 0 and all(map(_unitlike, fields))


def _qualifier(fields) -> bool:
    """A RheoCompass row under the header that qualifies some columns
    (``Constant component``, ``Sinusoïdes``): text, first cell empty."""
    return bool(fields) and fields[0] == "" and _numeric(fields) == 0


# first fields of lines that title the section that follows (TRIOS)
TITLE_KEYS = ("step name", "step", "result", "test", "interval")


def _title(fields, title):
    """The title for the next section after a line that is not a header."""
    text = [str(f) for f in _text(fields)]
    key = normalise(text[0])
    if _numeric(fields) or " ".join(text).lower() in ("[step]", "[steps]"):
        return title
    if len(text) > 1 and key in TITLE_KEYS:
        return " ".join(text[1:])
    if len(text) == 1:
        return text[0].strip("[]").strip() or title
    return title


def _header_at(items, i):
    """(units row, qualifier rows, index of the first data item) if item i is a
    header row, else None."""
    row = items[i]
    if isinstance(row, Block) or not _is_header(row.fields):
        return None

    def skip_fillers(k: int):
        """The index of the first item from `k` on that is a block or a row with
        cells."""
        while (
            k < len(items) and not isinstance(items[k], Block) and not items[k].fields
        ):
            k += 1
        return k

    k, units, quals = skip_fillers(i + 1), None, []
    while (
        k < len(items) and len(quals) < 2 and not isinstance(items[k], Block)
        and _qualifier(items[k].fields) and not _is_units(items[k].fields)
    ):  # fmt: skip
        quals.append(items[k])
        k = skip_fillers(k + 1)
    if quals and not (k < len(items) and not isinstance(items[k], Block)
                      and _is_units(items[k].fields)):  # fmt: skip
        return None  # qualifier rows stand only between a header and its units
    here = items[k] if k < len(items) else None
    if (
        isinstance(here, Row)
        and _is_units(here.fields)
        and not _names_known(here.fields)
    ):
        units, k = here, skip_fillers(k + 1)
    if k < len(items) and (_is_data(items[k]) or _invalid(items[k])):
        return units, quals, k
    return None


def _describe(fields) -> str:
    return ", ".join(str(f) for f in _text(fields))[:60]


def _extent(item) -> int:
    if isinstance(item, Block):
        return item.width
    return max((j + 1 for j, f in enumerate(item.fields) if f != ""), default=0)


def column_letter(j: int) -> str:
    """A spreadsheet column's letters: 0 -> 'A', 26 -> 'AA'."""
    out = ""
    j += 1
    while j:
        j, r = divmod(j - 1, 26)
        out = chr(65 + r) + out
    return out


# --------------------------------------------------------------- building


@dataclasses.dataclass
class _Open:
    """A table being built."""

    title: str | None
    head: Row | None  # None: a headerless block of numbers
    units: Row | None
    data: list
    skipped: list
    parameters: list
    notes: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class _State:
    """What :func:`build` carries from line to line."""

    meta: bool
    trios: bool = False
    block: str = "header"
    title: str | None = None
    context: vendors.Context = dataclasses.field(default_factory=vendors.Context)
    cur: _Open | None = None
    pending: list = dataclasses.field(default_factory=list)
    last_data: bool = False
    opened: list = dataclasses.field(default_factory=list)
    metadata: list = dataclasses.field(default_factory=list)
    consumed: set = dataclasses.field(default_factory=set)
    vendor: str | None = None

    def close(self) -> None:
        """End the open table, if any."""
        if self.cur is not None:
            self.opened.append(self.cur)
        self.cur, self.last_data = None, False


def _open(st: _State, items, i, head) -> None:
    """Start a table at the header row items[i]."""
    st.close()
    units, quals, _ = head
    title = st.context.title() or st.title
    params = []
    for r in st.pending:
        if isinstance(r, Row):
            title = title if st.context.title() else _title(r.fields, title)
            params += vendors.parameters(r.fields)
    st.cur = _Open(title, items[i], units, [], [], params)
    st.consumed.update(id(r) for r in (units, *quals) if r is not None)
    st.title, st.pending = None, []


def _inside(st: _State, item) -> bool:
    """Add a line to the open table if it belongs there; False if it does not."""
    cur = st.cur
    if cur is None:
        return False
    if _repeated(st, item):
        cur.skipped.append((item.no, "a repeated header row"))
        return True
    if (
        cur.units is not None
        and isinstance(item, Row)
        and item.fields == cur.units.fields
    ):
        if st.last_data or (
            cur.skipped and cur.skipped[-1][1] == "a repeated header row"
        ):
            cur.skipped.append((item.no, "a repeated units row"))
            return True
    if _invalid(item):
        cur.skipped += [(r.no, _not_data(r)) for r in st.pending if isinstance(r, Row)]
        cur.skipped.append((item.no, vendors.invalid_reason(item.fields)))
        st.pending, st.last_data = [], True
        return True
    wide = cur.head is not None and len(cur.head.fields) > 2
    if _is_data(item) and not (
        isinstance(item, Row) and _key_value(item.fields) and wide
    ):
        cur.skipped += [(r.no, _not_data(r)) for r in st.pending if isinstance(r, Row)]
        cur.data.append(item)
        st.pending, st.last_data = [], True
        return True
    return False


def _repeated(st: _State, item) -> bool:
    """The open table's header again, right under a data row (an export that
    repeats its header every page): a line to drop, not a new table."""
    cur = st.cur
    return (
        cur is not None and cur.head is not None and st.last_data
        and isinstance(item, Row) and not item.gap and item.fields == cur.head.fields
    )  # fmt: skip


def _not_data(row: Row) -> str:
    return f"not a data row: no number ({_describe(row.fields)!r})"


def _step(st: _State, items, i) -> None:
    """One item of :func:`build`."""
    item = items[i]
    if isinstance(item, Row):
        if not item.fields or id(item) in st.consumed:
            return
        bracket = vendors.bracket(item.fields) if st.trios else None
        if bracket is not None:
            st.close()
            st.pending, st.title = [], None
            st.meta = not vendors.is_step(bracket)
            st.block = bracket
            st.context = vendors.Context()
            st.vendor = st.vendor or vendors.TRIOS
            return
        if st.meta:
            st.metadata.append((st.block, item.fields))
            return
        key = vendors.context_key(item.fields)
        if key is not None:
            st.close()
            st.context.update(key, item.fields)
            st.vendor = st.vendor or vendors.RHEOCOMPASS
            if key == "project":
                st.metadata.append(("project", item.fields))
            return
        head = _header_at(items, i)
        if head is not None and not (st.last_data and not _names_known(item.fields)):
            if not _repeated(st, item):
                _open(st, items, i, head)
                return
    if _inside(st, item):
        return
    st.pending.append(item)
    st.last_data = False


def build(
    path: str | os.PathLike[str],
    items: Sequence[Row | Block],
    delimiter: str | None,
    decimal: str | None = None,
    place: str = "line",
    title: str | None = None,
    *,
    text_file: bool = False,
    spreadsheet: bool = False,
) -> Table:
    """Split `items` (:class:`Row` s and numeric :class:`~.fast.Block` s) into
    sections and decide the decimal mark; see the package docstring for the rules.

    Args:
        path: the file (for messages)
        items: its rows, blank lines left out
        delimiter: the field separator (None: spaces, or a spreadsheet)
        decimal: the decimal mark, or None to decide it from the cells
        place: how messages name a row ("line", "sheet 'A' row")
        title: the title of a first table without one (a sheet's name)
        text_file: a text file (multi-word headers of whitespace tables)
        spreadsheet: cells beyond the header are harmless (unnamed columns)

    Raises:
        DataFileError: for a table without data rows, or whose numbers cannot be
            read unambiguously
    """
    trios = vendors.trios_layout(items)
    st = _State(meta=trios, trios=trios)
    st.title = title
    for i in range(len(items)):
        _step(st, items, i)
    st.close()
    if st.opened and st.pending:
        st.opened[-1].notes += _footer(st.pending, place, spreadsheet)
    if not st.opened:
        data = [x for x in st.pending if _is_data(x)]
        if not data:
            msg = (
                f"{path} has no data rows; expected a header row naming the columns "
                "and rows of numbers under it"
            )
            raise DataFileError(msg)
        st.opened = [_headerless(st.pending, title)]
    mark = _decimal(path, st.opened, delimiter, decimal, place)
    for o in st.opened:
        o.data = _resplit(o.data, mark)
    whitespace = text_file and delimiter is None
    out = [_section(o, place, whitespace, spreadsheet, mark) for o in st.opened]
    vendor = st.vendor or vendors.vendor_of(out)
    metadata = tuple(vendors.metadata_entries(st.metadata))
    return Table(str(path), tuple(out), delimiter, mark, vendor, metadata)


def _footer(pending, place, spreadsheet) -> list[str]:
    """Notes for the lines after the last table (a stray note in a sheet)."""
    out = []
    for r in pending:
        if isinstance(r, Block) or not r.fields:
            continue
        j = next(j for j, c in enumerate(r.fields) if c != "")
        where = f"{place} {r.no}"
        if spreadsheet:
            where = f"{place.removesuffix(' row')} cell {column_letter(j)}{r.no}"
        out.append(f"{where}: {_describe(r.fields)!r} after the table, skipped")
    return out[:20]


def _headerless(pending, title) -> _Open:
    """A plain block of numbers: one table with columns 'column 1', ..."""
    idx = [k for k, x in enumerate(pending) if _is_data(x)]
    inside = pending[idx[0] : idx[-1] + 1]
    data = [x for x in inside if _is_data(x)]
    skipped = [(r.no, _not_data(r)) for r in inside if not _is_data(r) and r.fields]
    return _Open(title, None, None, data, skipped, [])


def _resplit(data, mark) -> list:
    """Blocks read with another decimal mark than the file's: the careful path."""
    out = []
    for x in data:
        if isinstance(x, Block) and x.mark is not None and x.mark != mark:
            out += x.resplit()
        else:
            out.append(x)
    return out


def _decimal(path, opened, delimiter, given, place):
    if given is not None:
        if given not in (".", ","):
            raise DataFileError(f"decimal={given!r}: use '.' or ','")
        return given

    def marks():
        """(place, text, evidence) of every number-shaped cell of the opened sections
        (a block's own evidence as it is)."""
        for o in opened:
            for x in o.data:
                if isinstance(x, Block):
                    yield from x.evidence
                    continue
                for c in x.fields:
                    if isinstance(c, str) and decimals.is_number_shaped(c):
                        yield f"{place} {x.no}", c, decimals.evidence(c)

    mark, problem = decimals.decide_marks(marks(), delimiter)
    if problem is not None:
        raise DataFileError(f"{path} {problem}")
    return mark


def _columns(header, units, width):
    header = list(header) + [""] * (width - len(header))
    units = list(units or ()) + [""] * (width - len(units or ()))
    out = []
    for j, h in enumerate(header[:width]):
        h = str(h) or f"column {j + 1}"
        u = str(units[j]).strip()
        if u:
            unit = u.strip("[]() ") or None
            out.append(Column(j, f"{h} [{unit}]", h, unit))
        else:
            label, unit = split_unit(h)
            out.append(Column(j, h, label, unit))
    return tuple(out)


def _rows(data, width) -> tuple[Rows, np.ndarray]:
    parts: list = []
    lines: list[np.ndarray] = []
    run: list[tuple] = []
    for x in data:
        if isinstance(x, Block):
            if run:
                parts.append(run)
                run = []
            parts.append(x)
            lines.append(x.lines)
            continue
        f = tuple(x.fields[:width])
        run.append(f + ("",) * (width - len(f)))
        lines.append(np.array([x.no]))
    if run:
        parts.append(run)
    at = np.concatenate(lines) if lines else np.zeros(0, dtype=np.int64)
    return Rows(parts, width), at.astype(np.int64)


def _section(o: _Open, place, whitespace, spreadsheet, mark) -> Section:
    """Build a section; a row wider than the header is a problem, not a column
    (in a text file: an unquoted separator split a number)."""
    extents = [_extent(x) for x in o.data]
    most = max(extents, default=0)
    header = list(o.head.fields) if o.head else []
    if whitespace and o.head and o.units is None and len(header) != most:
        # whitespace tables: multi-word headers are split on runs of 2+ spaces
        split = re.split(r"\s{2,}|\t", (o.head.raw or "").strip())
        if len(split) == most:
            header = split
    problem, notes = None, list(o.notes)
    if spreadsheet and o.head:
        header, stray = _header_notes(o, header, place)
        notes += stray
    width = len(header) if o.head else most
    if o.head and extents and (spreadsheet or all(e > width for e in extents)):
        width = max(width, most)  # unnamed columns
        notes += _beyond(o, len(header), place, spreadsheet)
    wide = [(x, e) for x, e in zip(o.data, extents) if e > width]
    if wide:
        row, e = wide[0]
        no = row.first if isinstance(row, Block) else row.no
        problem = (
            f"{place} {no} has {e} fields but the header names {width} columns "
            f"({len(wide)} such rows); quote the cells that hold the separator "
            '(e.g. "1,234.5") or delete the extra fields'
        )
    if o.head:
        columns = _columns(header, o.units.fields if o.units else None, width)
    else:
        columns = tuple(
            Column(j, f"column {j + 1}", f"column {j + 1}", None) for j in range(width)
        )
    rows, lines = _rows(o.data, len(columns))
    return Section(
        o.title, columns, rows, lines, tuple(o.skipped), problem, place, mark,
        tuple(o.parameters), tuple(notes), o.head.no if o.head else 0,
    )  # fmt: skip


def _header_notes(o: _Open, header: list, place) -> tuple[list, list[str]]:
    """A sheet's header cells after a gap with no data under them are notes
    beside the table (``measured by J.`` in F1), not columns: skipped, said."""
    filled = [j for j, h in enumerate(header) if h != ""]
    if not filled:
        return header, []
    end = filled[0]
    while end < len(header) and header[end] != "":
        end += 1
    used: set[int] = set()
    for x in o.data:
        if isinstance(x, Block):
            used.update(range(x.width))
        else:
            used.update(j for j, c in enumerate(x.fields) if c != "")
    out, notes = list(header), []
    for j in range(end, len(header)):
        if header[j] != "" and j not in used:
            row = o.head.no if o.head else ""
            where = f"{place.removesuffix(' row')} cell {column_letter(j)}{row}"
            notes.append(f"{where}: {str(header[j])[:40]!r} beside the header (no "
                         "data under it), skipped")  # fmt: skip
            out[j] = ""
    while out and out[-1] == "":
        out.pop()
    return out, notes


def _beyond(o: _Open, named: int, place, spreadsheet) -> list[str]:
    """Notes for text cells beyond the header's last named column."""
    out = []
    for x in o.data:
        if isinstance(x, Block):
            continue
        for j in range(named, len(x.fields)):
            c = x.fields[j]
            if isinstance(c, str) and c and not decimals.is_number_shaped(c):
                where = (
                    f"{place.removesuffix(' row')} cell {column_letter(j)}{x.no}"
                    if spreadsheet
                    else f"{place} {x.no} field {j + 1}"
                )
                out.append(f"{where}: {c[:40]!r} beside the table (no header), kept "
                           "as an unnamed column")  # fmt: skip
    return out[:20]

"""Reading measured rheometer tables: flow curves and stress relaxation.

A data file is a text table with a header row naming the columns. The reader
accepts

* comma-, semicolon-, tab- and whitespace-separated tables, ``#`` comment lines;
* decimal commas (``0,001``) in semicolon-, tab- or whitespace-separated files;
* units in the column name (``Stress [Pa]``, ``Shear rate (1/s)``, ``stress_Pa``,
  ``shear_rate_1/s``, ``time_s``) or in a units row under the header;
* TRIOS-style exports (TA Instruments: tab-separated, a header block of
  ``key<TAB>value`` lines, one section per step, each with a header row, a units
  row and the data; ``[step]`` lines are section marks);
* RheoCompass-style exports (Anton Paar: semicolon-separated, decimal commas, a
  header block, ``Interval data:`` header rows with a units row);
* several curves in one file, told apart by sections or by a sample column
  (``sample_id``, ``sample``, ``id``, ...): :func:`curves` lists them and the
  readers take ``sample=`` to choose one.

Columns are found by name (shear rate / rate / gamma_dot / strain rate; stress /
shear stress / sigma; time / t / step time; relaxation modulus / G(t) /
modulus), or given explicitly (a name, or a 1-based column number). Values are
converted to seconds, pascals and 1/s; a column without a unit is taken to be in
these units, and the result says so (``assumed_units``).

Every problem is a :class:`DataFileError` (a ``ValueError``) with one line that
names the file, the line or column, the bad value and the fix.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np

__all__ = [
    "Column",
    "DataFileError",
    "FlowCurveData",
    "RelaxationData",
    "Section",
    "Table",
    "curves",
    "read_flow_curve",
    "read_relaxation",
    "read_table",
]


class DataFileError(ValueError):
    """A data file that cannot be used; the message is one line naming the fix."""


# ---------------------------------------------------------------------- units

# conversion factors to the SI unit of each quantity (1/s, Pa, s)
UNITS: dict[str, dict[str, float]] = {
    "rate": {
        "1/s": 1.0,
        "s^-1": 1.0,
        "s-1": 1.0,
        "s⁻¹": 1.0,
        "/s": 1.0,
        "1/sec": 1.0,
        "1/min": 1.0 / 60.0,
    },
    "stress": {
        "Pa": 1.0,
        "mPa": 1e-3,
        "hPa": 1e2,
        "kPa": 1e3,
        "MPa": 1e6,
        "dyn/cm2": 0.1,
        "dyn/cm^2": 0.1,
        "dyn/cm²": 0.1,
    },
    "time": {
        "s": 1.0,
        "sec": 1.0,
        "seconds": 1.0,
        "ms": 1e-3,
        "min": 60.0,
        "h": 3600.0,
    },
}
UNITS["modulus"] = UNITS["stress"]
SI = {"rate": "1/s", "stress": "Pa", "time": "s", "modulus": "Pa"}
QUANTITY_WORDS = {
    "rate": "shear rate",
    "stress": "stress",
    "time": "time",
    "modulus": "relaxation modulus",
}
# units of other quantities, recognised only to report a mismatch
OTHER_UNITS = {
    "Pa.s": "viscosity",
    "Pa·s": "viscosity",
    "Pas": "viscosity",
    "mPa.s": "viscosity",
    "mPa·s": "viscosity",
    "%": "strain",
    "rad/s": "angular frequency",
    "Hz": "frequency",
    "°C": "temperature",
    "C": "temperature",
    "K": "temperature",
    "N.m": "torque",
    "µN.m": "torque",
    "mN.m": "torque",
    "rad": "angle",
    "N": "force",
}

# normalised column names of each quantity, best match first (priority = index)
NAMES = {
    "rate": (
        ("shear rate", "gamma dot", "gammadot", "gdot", "γ̇", "shearrate"),
        ("rate", "strain rate"),
    ),
    "stress": (("stress", "shear stress", "sigma", "σ"),),
    "time": (
        ("step time", "interval time", "time since step", "time since the step"),
        ("time", "t"),
        ("total time",),
    ),
    "modulus": (
        ("relaxation modulus", "g(t)", "gt", "g t", "relaxation modulus g(t)"),
        ("modulus", "shear modulus", "g"),
    ),
}
SAMPLE_NAMES = (
    "sample id",
    "sample",
    "sampleid",
    "sample name",
    "id",
    "name",
    "curve",
    "series",
    "label",
)


def _lookup_unit(unit: str):
    """Return (quantity, factor, canonical unit) for a unit string, or None."""
    u = unit.strip().replace(" ", "")
    for q in ("rate", "stress", "time"):
        if u in UNITS[q]:
            return q, UNITS[q][u], u
    if u in OTHER_UNITS:
        return OTHER_UNITS[u], math.nan, u
    matches = [
        (q, k)
        for q in ("rate", "stress", "time")
        for k in UNITS[q]
        if k.lower() == u.lower()
    ]
    if len(matches) == 1:
        q, k = matches[0]
        return q, UNITS[q][k], k
    if len(matches) > 1:
        choices = " or ".join(f"{k} ({UNITS[q][k]:g} {SI[q]})" for q, k in matches)
        return "ambiguous", choices, u
    other = [k for k in OTHER_UNITS if k.lower() == u.lower()]
    if other:
        return OTHER_UNITS[other[0]], math.nan, other[0]
    return None


def _normalise(name: str) -> str:
    n = name.strip().lower().rstrip(":").strip()
    n = re.sub(r"[_\-.]+", " ", n)
    return re.sub(r"\s+", " ", n).strip()


_BRACKET = re.compile(r"^(.*?)\s*[\[(]\s*([^\[\]()]*?)\s*[\])]\s*$")


def _split_unit(header: str) -> tuple[str, str | None]:
    """Split ``'Stress [Pa]'``, ``'stress_Pa'`` or ``'time s'`` into (label, unit).

    A trailing token is a unit only if it is a known unit (``G(t)`` keeps its
    ``(t)``; ``sample_id`` keeps its ``id``), except in square brackets, which
    always hold a unit.
    """
    h = header.strip()
    m = _BRACKET.match(h)
    if m and m.group(1):
        label, unit = m.group(1).strip(), m.group(2).strip()
        if h.endswith("]") or (unit and _lookup_unit(unit) is not None):
            return label, unit or None
    for sep in ("_", " "):
        if sep in h:
            label, unit = h.rsplit(sep, 1)
            # "shear_rate_1/s": the unit may itself hold the separator ("1/s")
            if unit and _lookup_unit(unit) is not None and label.strip():
                return label.strip(), unit
    return h, None


# ---------------------------------------------------------------------- tables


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
        return _normalise(self.label)


@dataclasses.dataclass(frozen=True)
class Section:
    """A header row, its columns and its data rows (raw text fields).

    Args:
        title: the section's title (a TRIOS step name, a RheoCompass interval) or
            None
        columns: the columns
        rows: the data rows, as tuples of stripped text fields
        lines: the 1-based line number of each row in the file
    """

    title: str | None
    columns: tuple[Column, ...]
    rows: tuple[tuple[str, ...], ...]
    lines: tuple[int, ...]

    def names(self) -> str:
        """str: the column headers, quoted and comma-separated (for messages)."""
        return ", ".join(repr(c.header) for c in self.columns)


@dataclasses.dataclass(frozen=True)
class Table:
    """A parsed data file: its sections, the delimiter and the decimal mark."""

    path: str
    sections: tuple[Section, ...]
    delimiter: str | None
    decimal: str


def _read_text(path: Path) -> str:
    if not path.exists():
        msg = f"{path}: no such file; give the path of a data table"
        raise DataFileError(msg)
    if path.is_dir():
        msg = f"{path} is a folder; give the path of a data table"
        raise DataFileError(msg)
    raw = path.read_bytes()
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return raw.decode("utf-16")
    if b"\x00" in raw[:4096]:
        msg = f"{path} looks like a binary file; export the data as a text table"
        raise DataFileError(msg)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


_DECIMAL_COMMA = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")


def _sniff(lines: list[str]) -> tuple[str | None, str]:
    """Guess the delimiter (tab, ';', ',' or whitespace) and the decimal mark."""
    body = [ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]
    body = body[:400]
    delimiter = None
    for d in ("\t", ";", ","):
        if sum(d in ln for ln in body) >= max(1, len(body) // 2):
            delimiter = d
            break
    decimal = "."
    if delimiter != ",":
        fields = [
            f.strip()
            for ln in body
            for f in (ln.split(delimiter) if delimiter else ln.split())
        ]
        if any(_DECIMAL_COMMA.match(f) for f in fields):
            decimal = ","
    return delimiter, decimal


def _to_float(text: str, decimal: str) -> float | None:
    t = text.strip()
    if not t:
        return None
    if decimal == ",":
        t = t.replace(",", ".")
    try:
        return float(t)
    except ValueError:
        return None


def _is_number(text: str, decimal: str) -> bool:
    return _to_float(text, decimal) is not None


_UNIT_TOKEN = re.compile(r"[\w°µ·/^.%\-²³⁻¹*]{1,12}")
# first fields of lines that title the section that follows (TRIOS, RheoCompass)
TITLE_KEYS = ("step name", "step", "result", "test", "interval")


def _title(fields, title, numeric):
    """The title for the next section after a line that is not a header."""
    text = [f for f in fields if f]
    key = _normalise(text[0])
    if key == "interval and data points" and len(text) > 1:
        return f"{title}, interval {text[1]}" if title else f"interval {text[1]}"
    if numeric or " ".join(text).lower() in ("[step]", "[steps]"):
        return title
    if len(text) > 1 and key in TITLE_KEYS:
        return " ".join(text[1:])
    if len(text) == 1:
        return text[0].strip("[]").strip() or title
    return title


def _unitlike(field: str) -> bool:
    """Whether a field of a units row looks like a unit (or is empty)."""
    f = field.strip()
    if not f or (f[0] in "[(" and f[-1] in "])"):
        return True
    if f.endswith(":"):
        return False
    return _lookup_unit(f) is not None or bool(_UNIT_TOKEN.fullmatch(f))


def read_table(path) -> Table:
    """Parse a data file into sections of (header, units, rows).

    A section starts at a header row (at least two text fields, none numeric)
    followed by data rows (at least one numeric field); a text row between the
    header and the data is its units row. The title of a section is the last text
    line before its header that is not a ``[step]`` mark. Files without any
    header row give one section with columns ``column 1``, ``column 2``, ...

    Raises:
        DataFileError: for a missing, binary or empty file, or one without data
    """
    p = Path(path)
    text = _read_text(p)
    lines = text.splitlines()
    if not any(ln.strip() for ln in lines):
        msg = (
            f"{p} is empty; expected a header row naming the columns and rows "
            "of numbers"
        )
        raise DataFileError(msg)
    delimiter, decimal = _sniff(lines)

    def split(line: str) -> tuple[str, ...]:
        if delimiter is None:
            return tuple(line.split())
        return tuple(f.strip().strip('"').strip() for f in line.split(delimiter))

    rows = []  # (line number, fields); None for a blank line, () for empty fields
    for no, ln in enumerate(lines, 1):
        if ln.lstrip().startswith("#"):
            continue
        if not ln.strip():
            # a row of empty fields (RheoCompass puts one under its headers) is
            # filler; a truly blank line separates sections
            filler = delimiter is not None and delimiter in ln
            rows.append((no, () if filler else None))
            continue
        fields = split(ln)
        rows.append((no, fields if any(fields) else ()))

    def numeric(fields) -> int:
        return sum(_is_number(f, decimal) for f in fields)

    def nonempty(fields) -> int:
        return sum(bool(f) for f in fields)

    def is_header(fields) -> bool:
        text = [f for f in fields if f]
        if len(text) == 2 and (
            text[0].endswith(":") or _normalise(text[0]) in TITLE_KEYS
        ):
            return False  # a "key: value" line of a header block
        return len(text) >= 2 and numeric(fields) == 0

    def is_data(fields) -> bool:
        return bool(fields) and numeric(fields) >= 1

    def is_units(fields) -> bool:
        return (
            bool(fields)
            and numeric(fields) == 0
            and nonempty(fields) >= 1
            and all(_unitlike(f) for f in fields)
        )

    sections = []
    title = None
    i = 0
    while i < len(rows):
        no, fields = rows[i]
        if not fields:
            i += 1
            continue
        units_row, start = None, None
        if is_header(fields):
            k = i + 1
            while k < len(rows) and rows[k][1] == ():
                k += 1  # filler rows
            if k < len(rows) and is_units(rows[k][1]):
                units_row, k = rows[k][1], k + 1
                while k < len(rows) and rows[k][1] == ():
                    k += 1
            if k < len(rows) and is_data(rows[k][1]):
                start = k
        if start is None:
            title = _title(fields, title, numeric(fields))
            i += 1
            continue
        header = list(fields)
        if delimiter is None and units_row is None:
            # whitespace tables: multi-word headers are split on runs of 2+ spaces
            width = len(rows[start][1])
            if len(header) != width:
                wide = tuple(re.split(r"\s{2,}|\t", lines[no - 1].strip()))
                if len(wide) == width:
                    header = list(wide)
        data, numbers = [], []
        k = start
        while k < len(rows) and is_data(rows[k][1]):
            data.append(rows[k][1])
            numbers.append(rows[k][0])
            k += 1
        width = max(len(header), max(len(r) for r in data))
        header += [""] * (width - len(header))
        units = list(units_row or ()) + [""] * (width - len(units_row or ()))
        columns = []
        for j, h in enumerate(header):
            h = h or f"column {j + 1}"
            u = units[j].strip() if units_row else ""
            if u:
                unit = u.strip("[]() ") or None
                columns.append(Column(j, f"{h} [{unit}]", h, unit))
            else:
                label, unit = _split_unit(h)
                columns.append(Column(j, h, label, unit))
        rows_padded = tuple(tuple(r) + ("",) * (width - len(r)) for r in data)
        sections.append(Section(title, tuple(columns), rows_padded, tuple(numbers)))
        title = None
        i = k
    if not sections:
        # no header row: a plain block of numbers
        data = [(no, f) for no, f in rows if f is not None and is_data(f)]
        if not data:
            msg = (
                f"{p} has no data rows; expected a header row naming the columns "
                "and rows of numbers under it"
            )
            raise DataFileError(msg)
        width = max(len(f) for _, f in data)
        columns = tuple(
            Column(j, f"column {j + 1}", f"column {j + 1}", None) for j in range(width)
        )
        sections.append(
            Section(
                None,
                columns,
                tuple(tuple(f) + ("",) * (width - len(f)) for _, f in data),
                tuple(no for no, _ in data),
            )
        )
    return Table(str(p), tuple(sections), delimiter, decimal)


# ------------------------------------------------------------- column choice


def _find_column(
    table: Table, section: Section, quantity: str, given, flag: str, required=True
):
    """Return the column of `quantity` in `section` (by name, or `given`)."""
    cols = section.columns
    if given is not None:
        g = str(given).strip()
        if g.isdigit() and 1 <= int(g) <= len(cols):
            return cols[int(g) - 1]
        for key in (lambda c: c.header, lambda c: c.label):
            hit = [c for c in cols if key(c) == g]
            if len(hit) == 1:
                return hit[0]
        hit = [
            c
            for c in cols
            if c.key == _normalise(g) or _normalise(c.header) == _normalise(g)
        ]
        if len(hit) == 1:
            return hit[0]
        if len(hit) > 1:
            msg = (
                f"{table.path}: {len(hit)} columns match {flag} {g!r} "
                f"({', '.join(repr(c.header) for c in hit)}); give a column number "
                "(1 = first)"
            )
            raise DataFileError(msg)
        msg = (
            f"{table.path}: no column {g!r} for {flag}; the columns are "
            f"{section.names()}"
        )
        raise DataFileError(msg)
    for names in NAMES[quantity]:
        hit = [c for c in cols if c.key in names]
        if len(hit) == 1:
            return hit[0]
        if len(hit) > 1:
            msg = (
                f"{table.path}: several {QUANTITY_WORDS[quantity]} columns "
                f"({', '.join(repr(c.header) for c in hit)}); choose one with "
                f"{flag} NAME"
            )
            raise DataFileError(msg)
    if not required:
        return None
    msg = (
        f"{table.path}: no {QUANTITY_WORDS[quantity]} column found; the columns are "
        f"{section.names()}; name it with {flag} NAME"
    )
    raise DataFileError(msg)


def _factor(table: Table, column: Column, quantity: str) -> tuple[float, str, bool]:
    """Return (factor to SI, unit, assumed) for `column` holding `quantity`."""
    if column.unit is None:
        return 1.0, SI[quantity], True
    found = _lookup_unit(column.unit)
    word = QUANTITY_WORDS[quantity]
    known = ", ".join(UNITS[quantity])
    if found is None:
        msg = (
            f"{table.path}: unknown unit {column.unit!r} of column {column.header!r}; "
            f"known {word} units are {known}"
        )
        raise DataFileError(msg)
    q, factor, unit = found
    if q == "ambiguous":
        msg = (
            f"{table.path}: unit {column.unit!r} of column {column.header!r} is "
            f"ambiguous: {factor}; write it with the right case"
        )
        raise DataFileError(msg)
    expected = "stress" if quantity == "modulus" else quantity
    if q != expected:
        msg = (
            f"{table.path}: column {column.header!r} is used as the {word} but its "
            f"unit {unit!r} is a {QUANTITY_WORDS.get(q, q)} unit; give a {word} unit "
            f"({known}) or choose another column"
        )
        raise DataFileError(msg)
    return factor, unit, False


def _largest(table: Table) -> Section:
    return max(table.sections, key=lambda s: len(s.rows))


def _filled(section: Section, idx, *columns):
    """The rows of `idx` whose cells in `columns` are not empty, and the lines of
    the others (empty cells are missing points, e.g. the first row of a
    RheoCompass relaxation)."""
    keep = [k for k in idx if all(section.rows[k][c.index] for c in columns)]
    dropped = tuple(section.lines[k] for k in idx if k not in set(keep))
    return keep, dropped


def _sample_column(section: Section, given):
    if given is not None:
        return given
    for c in section.columns:
        if c.key in SAMPLE_NAMES:
            return c
    return None


def _curves_of(table: Table, section_filter, sample_column=None):
    """Return [(id, section, row indices, sample column)] of the usable sections."""
    out = []
    sections = [s for s in table.sections if section_filter(s)]
    for n, s in enumerate(table.sections, 1):
        if s not in sections:
            continue
        label = s.title or f"section {n}"
        col = _sample_column(s, None)
        if sample_column is not None:
            col = _find_column(table, s, "stress", sample_column, "--sample-column")
        if col is not None:
            ids = [r[col.index] for r in s.rows]
            for sid in dict.fromkeys(ids):
                idx = [k for k, v in enumerate(ids) if v == sid]
                name = sid if len(sections) == 1 else f"{label}/{sid}"
                out.append((name, s, idx, col))
        else:
            name = label if len(sections) > 1 else (s.title or "all")
            out.append((name, s, list(range(len(s.rows))), None))
    return out


def _choose(table: Table, found, sample, what: str, flag="--sample"):
    if not found:
        return None
    if sample is None:
        if len(found) == 1:
            return found[0]
        ids = ", ".join(repr(f[0]) for f in found)
        msg = (
            f"{table.path} holds {len(found)} {what}s ({ids}); choose one with "
            f"{flag} ID (sample=ID)"
        )
        raise DataFileError(msg)
    s = str(sample)
    hit = [f for f in found if f[0] == s]
    if not hit:
        hit = [f for f in found if f[0].split("/")[-1] == s or f[1].title == s]
    if len(hit) == 1:
        return hit[0]
    ids = ", ".join(repr(f[0]) for f in found)
    if not hit:
        msg = f"{table.path}: no {what} {s!r}; the {what}s are {ids}"
    else:
        msg = (
            f"{table.path}: {flag} {s!r} matches {len(hit)} {what}s; give one of {ids}"
        )
    raise DataFileError(msg)


def _values(table: Table, section: Section, idx, column: Column, quantity: str):
    """Parse the numbers of `column` at rows `idx`, converted to SI; check finite."""
    factor, unit, assumed = _factor(table, column, quantity)
    out = np.empty(len(idx))
    for n, k in enumerate(idx):
        text = section.rows[k][column.index]
        v = _to_float(text, table.decimal)
        line = section.lines[k]
        if v is None:
            what = "is empty" if not text else f"{text!r} is not a number"
            msg = (
                f"{table.path} line {line}: {QUANTITY_WORDS[quantity]} "
                f"(column {column.header!r}) {what}; fix the value or delete the row"
            )
            raise DataFileError(msg)
        if not math.isfinite(v):
            msg = (
                f"{table.path} line {line}: {QUANTITY_WORDS[quantity]} "
                f"(column {column.header!r}) is {text}; give a finite number or "
                "delete the row"
            )
            raise DataFileError(msg)
        out[n] = v * factor
    return out, unit, assumed


def _check_positive(table, section, idx, values, column, quantity, why):
    bad = np.nonzero(values <= 0)[0]
    if bad.size:
        k = idx[bad[0]]
        msg = (
            f"{table.path} line {section.lines[k]}: {QUANTITY_WORDS[quantity]} "
            f"{section.rows[k][column.index]} (column {column.header!r}) is not "
            f"positive ({bad.size} such rows); {why}"
        )
        raise DataFileError(msg)


# --------------------------------------------------------------- the readers


@dataclasses.dataclass(frozen=True)
class FlowCurveData:
    """A measured steady flow curve in SI units.

    Args:
        rates: shear rates [1/s]
        stress: shear stresses [Pa]
        sample: the curve's id (sample or section), or None for a single curve
        path: the file
        columns: the headers of the rate and stress columns used
        units: the units as written (or assumed) of those columns
        assumed_units: the quantities whose unit the file did not give (SI assumed)
        lines: the file line of each point
        dropped_lines: the lines skipped because a used cell was empty (and, for
            relaxation data, a first row at t = 0: the step itself)
    """

    rates: np.ndarray
    stress: np.ndarray
    sample: str | None
    path: str
    columns: tuple[str, str]
    units: tuple[str, str]
    assumed_units: tuple[str, ...] = ()
    lines: tuple[int, ...] = ()
    dropped_lines: tuple[int, ...] = ()


@dataclasses.dataclass(frozen=True)
class RelaxationData:
    """A measured relaxation curve (stress or relaxation modulus) in SI units.

    Args:
        times: times since the step [s], positive and strictly increasing
        values: stress or relaxation modulus G(t) [Pa]
        kind: "stress" or "modulus"
        sample, path, columns, units, assumed_units, lines, dropped_lines: as for
            :class:`FlowCurveData`
    """

    times: np.ndarray
    values: np.ndarray
    kind: str
    sample: str | None
    path: str
    columns: tuple[str, str]
    units: tuple[str, str]
    assumed_units: tuple[str, ...] = ()
    lines: tuple[int, ...] = ()
    dropped_lines: tuple[int, ...] = ()


def _flow_sections(table, rate_column, stress_column):
    def ok(s):
        try:
            _find_column(table, s, "rate", rate_column, "--rate-column")
            _find_column(table, s, "stress", stress_column, "--stress-column")
        except DataFileError:
            return False
        return True

    return ok


def read_flow_curve(
    path,
    *,
    rate_column=None,
    stress_column=None,
    sample=None,
    sample_column=None,
    positive: bool = True,
) -> FlowCurveData:
    """Read a (shear rate, stress) flow curve from a data file.

    Args:
        path: the data file (see the module for the formats)
        rate_column, stress_column: column names or 1-based numbers (default:
            detected from the header)
        sample: which curve, when the file holds several (a sample id or a section
            title; :func:`curves` lists them)
        sample_column: the column that tells curves apart (default: detected)
        positive: require positive rates and stresses (a fit in log space needs
            them)

    Raises:
        DataFileError: naming the problem and the fix
    """
    table = read_table(path)
    found = _curves_of(
        table, _flow_sections(table, rate_column, stress_column), sample_column
    )
    if not found:
        # report the columns of the largest section, with the flag to use
        s = _largest(table)
        _find_column(table, s, "rate", rate_column, "--rate-column")
        _find_column(table, s, "stress", stress_column, "--stress-column")
        raise DataFileError(f"{table.path}: no section holds both a rate and a stress")
    name, sec, idx, scol = _choose(table, found, sample, "curve")
    rc = _find_column(table, sec, "rate", rate_column, "--rate-column")
    sc = _find_column(table, sec, "stress", stress_column, "--stress-column")
    if rc.index == sc.index:
        msg = f"{table.path}: the rate and stress columns are the same ({rc.header!r})"
        raise DataFileError(msg)
    idx, dropped = _filled(sec, idx, rc, sc)
    if not idx:
        msg = (
            f"{table.path}: the columns {rc.header!r} and {sc.header!r} hold no values"
        )
        raise DataFileError(msg)
    rates, ru, ra = _values(table, sec, idx, rc, "rate")
    stress, su, sa = _values(table, sec, idx, sc, "stress")
    if positive:
        why = (
            "a fit in log space needs positive values; delete the row (or use "
            "|rate|, |stress| of a reversed sweep)"
        )
        _check_positive(table, sec, idx, rates, rc, "rate", why)
        _check_positive(table, sec, idx, stress, sc, "stress", why)
    assumed = tuple(q for q, a in (("rate", ra), ("stress", sa)) if a)
    single = len(found) == 1 and scol is None and sec.title is None
    return FlowCurveData(
        rates,
        stress,
        None if single else name,
        table.path,
        (rc.header, sc.header),
        (ru, su),
        assumed,
        tuple(sec.lines[k] for k in idx),
        dropped,
    )


def _relax_sections(table, time_column, value_column, kind):
    def ok(s):
        try:
            _find_column(table, s, "time", time_column, "--time-column")
            _value_column(table, s, value_column, kind)
        except DataFileError:
            return False
        return True

    return ok


def _value_column(table, section, value_column, kind):
    """Return (column, kind) of the relaxation values."""
    if kind is not None and kind not in ("stress", "modulus"):
        msg = f"kind={kind!r}: use 'stress' or 'modulus' (G(t) = stress/step)"
        raise DataFileError(msg)
    if value_column is not None:
        col = _find_column(table, section, "modulus", value_column, "--value-column")
        if kind is None:
            for q in ("modulus", "stress"):
                if any(col.key in names for names in NAMES[q]):
                    kind = q
                    break
            else:
                msg = (
                    f"{table.path}: cannot tell whether column {col.header!r} is a "
                    "stress or a relaxation modulus; pass --kind stress|modulus"
                )
                raise DataFileError(msg)
        return col, kind
    kinds = (kind,) if kind else ("modulus", "stress")
    for q in kinds:
        col = _find_column(table, section, q, None, "--value-column", required=False)
        if col is not None:
            return col, q
    words = " or ".join(QUANTITY_WORDS[q] for q in kinds)
    msg = (
        f"{table.path}: no {words} column found; the columns are "
        f"{section.names()}; name it with --value-column NAME"
    )
    raise DataFileError(msg)


def read_relaxation(
    path,
    *,
    time_column=None,
    value_column=None,
    kind: str | None = None,
    sample=None,
    sample_column=None,
    positive: bool = True,
) -> RelaxationData:
    """Read a relaxation curve: (time, stress) or (time, G(t)).

    Args:
        path: the data file
        time_column, value_column: column names or 1-based numbers (default:
            detected; a relaxation modulus column is preferred over a stress)
        kind: "stress" or "modulus" (default: from the value column's name)
        sample, sample_column: as for :func:`read_flow_curve`
        positive: require positive values (a fit in log space needs them)

    Raises:
        DataFileError: naming the problem and the fix; times must be positive and
            strictly increasing
    """
    table = read_table(path)
    found = _curves_of(
        table, _relax_sections(table, time_column, value_column, kind), sample_column
    )
    if not found:
        s = _largest(table)
        _find_column(table, s, "time", time_column, "--time-column")
        _value_column(table, s, value_column, kind)
        raise DataFileError(f"{table.path}: no section holds both a time and a value")
    name, sec, idx, scol = _choose(table, found, sample, "curve")
    tc = _find_column(table, sec, "time", time_column, "--time-column")
    vc, kind = _value_column(table, sec, value_column, kind)
    if tc.index == vc.index:
        msg = f"{table.path}: the time and value columns are the same ({tc.header!r})"
        raise DataFileError(msg)
    idx, dropped = _filled(sec, idx, tc, vc)
    if not idx:
        msg = (
            f"{table.path}: the columns {tc.header!r} and {vc.header!r} hold no values"
        )
        raise DataFileError(msg)
    t, tu, ta = _values(table, sec, idx, tc, "time")
    if len(t) > 1 and t[0] == 0:
        # the step itself (t = 0) opens many exports: it is not a reading time
        dropped = (*dropped, sec.lines[idx[0]])
        idx, t = idx[1:], t[1:]
    v, vu, va = _values(table, sec, idx, vc, kind)
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        k = idx[bad[0] + 1]
        msg = (
            f"{table.path} line {sec.lines[k]}: time {t[bad[0] + 1]:g} s is not after "
            f"the previous {t[bad[0]]:g} s; times must increase strictly (sort the "
            "rows or delete duplicates)"
        )
        raise DataFileError(msg)
    _check_positive(
        table, sec, idx, t, tc, "time",
        "reading times are counted from the step (t = 0); delete rows at t <= 0",
    )  # fmt: skip
    if positive:
        why = (
            "a fit in log space needs positive values; delete the row (or negate a "
            "(-,+) reading)"
        )
        _check_positive(table, sec, idx, v, vc, kind, why)
    assumed = tuple(q for q, a in (("time", ta), (kind, va)) if a)
    single = len(found) == 1 and scol is None and sec.title is None
    return RelaxationData(
        t,
        v,
        kind,
        None if single else name,
        table.path,
        (tc.header, vc.header),
        (tu, vu),
        assumed,
        tuple(sec.lines[k] for k in idx),
        dropped,
    )


def curves(path, kind: str = "flow_curve", **columns) -> list[str]:
    """List the ids of the curves in a file (for ``sample=``).

    Args:
        path: the data file
        kind: "flow_curve" or "relaxation"
        **columns: the column options of the matching reader
    """
    table = read_table(path)
    if kind == "flow_curve":
        ok = _flow_sections(
            table, columns.get("rate_column"), columns.get("stress_column")
        )
    elif kind == "relaxation":
        ok = _relax_sections(
            table,
            columns.get("time_column"),
            columns.get("value_column"),
            columns.get("kind"),
        )
    else:
        msg = f"kind={kind!r}: use 'flow_curve' or 'relaxation'"
        raise ValueError(msg)
    return [f[0] for f in _curves_of(table, ok, columns.get("sample_column"))]

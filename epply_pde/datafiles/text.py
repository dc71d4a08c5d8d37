"""Text data files: decoding, the delimiter, quoted cells, blank and comment lines.

The lines are scanned once; a long run of clean numeric rows is read at once by
:mod:`epply_pde.datafiles.fast`, every other line is split here and its cells are
kept as text for :mod:`epply_pde.datafiles.table`.
"""

from __future__ import annotations

import csv
import re
from collections import Counter
from pathlib import Path

from . import fast
from .table import DataFileError, Row, Table, build, guarded

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os


def check_path(path: Path) -> None:
    """Raise a one-line DataFileError if `path` does not exist or is a folder."""
    if not path.exists():
        msg = f"{path}: no such file; give the path of a data table"
        raise DataFileError(msg)
    if path.is_dir():
        msg = f"{path} is a folder; give the path of a data table"
        raise DataFileError(msg)


def _read_text(path: Path) -> str:
    raw = path.read_bytes()
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError as err:
            msg = (
                f"{path} starts as UTF-16 text but byte {err.start} is not UTF-16; "
                "export the file again"
            )
            raise DataFileError(msg) from None
    if b"\x00" in raw[:4096]:
        msg = f"{path} looks like a binary file; export the data as a text table"
        raise DataFileError(msg)
    for encoding in ("utf-8-sig", "cp1252"):
        try:
            return raw.decode(encoding)
        except UnicodeDecodeError:
            pass
    return raw.decode("latin-1")


_QUOTED = re.compile(r'"[^"]*"')
_WHITESPACE_FIELDS = re.compile(r'"([^"]*)"|([^ \t"]+)')
# one line and its end, as str.splitlines splits them (its line numbers are ours)
_LINE = re.compile(
    r"([^\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029]*)"
    r"(\r\n|[\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029]|$)"
)


def _sniff(lines: list[str]) -> str | None:
    """The delimiter: the first of tab, ';', ',' that stands (outside quotes) in at
    least half the lines and splits at least half of them into the same number
    (>= 2) of fields; else of those and runs of spaces, the one that splits the
    most lines alike ("0,5 12,25" is two fields, not three)."""
    body = [ln for ln in lines if ln.strip() and not _comment(ln)][:400]
    bare = [_QUOTED.sub("", ln) for ln in body]
    candidates = [
        d for d in ("\t", ";", ",") if sum(d in ln for ln in bare) >= len(body) / 2
    ]
    scores: dict[str | None, int] = {}
    for d in (*candidates, None):
        counts = Counter(n for n in (len(_split(ln, d)) for ln in body) if n >= 2)
        scores[d] = max(counts.values(), default=0)
        if d is not None and scores[d] >= len(body) / 2:
            return d
    return max(scores, key=lambda d: scores[d])


def _comment(line: str) -> bool:
    return line.lstrip().startswith("#")


def _split(line: str, delimiter: str | None) -> tuple[str, ...]:
    if delimiter is None:
        return tuple(a or b for a, b in _WHITESPACE_FIELDS.findall(line))
    if '"' not in line:
        return tuple(f.strip() for f in line.split(delimiter))
    fields = next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))
    return tuple(f.strip() for f in fields)


def _lines(text: str, pos: int = 0, end: int | None = None, no: int = 0):
    """(line number, text, position after it) of each line of text[pos:end]."""
    end = len(text) if end is None else end
    while pos < end:
        m = _LINE.match(text, pos, end)
        if m is None:  # pragma: no cover - the pattern matches an empty line too
            break
        no += 1
        pos = m.end()
        yield no, m.group(1), pos
        if not m.group(2):
            break


def scan(text: str, delimiter: str | None, fast_path: bool = True) -> list:
    """The file's rows (:class:`~epply_pde.datafiles.table.Row`) and clean numeric
    runs (:class:`~epply_pde.datafiles.fast.Block`), blank and comment lines left
    out (a blank line sets the next row's ``gap``)."""

    def rows_of(start: int, stop: int, first: int):
        """The rows (:class:`Row`) of the text between positions `start` and `stop`
        (lines numbered from `first`), blank and comment lines left out."""
        out = []
        for no, ln, _ in _lines(text, start, stop, first - 1):
            if ln.strip() and not _comment(ln):
                fields = _split(ln, delimiter)
                out.append(Row(no, fields if any(fields) else (), ln))
        return out

    items, gap, tried = [], False, 0
    it = _lines(text)
    while (line := next(it, None)) is not None:
        no, ln, pos = line
        if not ln.strip():
            gap = True
            continue
        if _comment(ln):
            continue
        fields = _split(ln, delimiter)
        items.append(Row(no, fields if any(fields) else (), ln, gap))
        gap = False
        if not fast_path or pos < tried or '"' in ln or not fast.is_clean(fields):
            continue
        width = max(j + 1 for j, f in enumerate(fields) if f != "")
        block, cut = fast.read_run(text, pos, no + 1, delimiter, width, "line", rows_of)
        if block is None:
            tried = cut
            continue
        items.append(block)
        it = _lines(text, cut, None, no + block.n)
    return items


@guarded
def read_table(
    path: str | os.PathLike[str], decimal: str | None = None, fast_path: bool = True
) -> Table:
    """Parse a data file into sections of (header, units, rows).

    Args:
        path: a text table (CSV, TSV, whitespace, TRIOS, RheoCompass, rSpace) or
            an Excel workbook (``.xlsx``; its sheets are sections)
        decimal: the decimal mark, '.' or ',' (default: decided from the file)
        fast_path: read long runs of clean numeric rows with numpy's C reader
            (the result is the same; False reads every row on the careful path)

    Raises:
        DataFileError: for a missing, binary or empty file, one without data, or
            one whose numbers cannot be read unambiguously
    """
    p = Path(path)
    check_path(p)
    if p.suffix.lower() in (".xlsx", ".xlsm"):
        from .excel import read_workbook

        return read_workbook(p, decimal=decimal)
    text = _read_text(p)
    head = text[:200_000].splitlines()[:1000]
    if not any(ln.strip() for ln in head) and not text.strip():
        msg = (
            f"{p} is empty; expected a header row naming the columns and rows "
            "of numbers"
        )
        raise DataFileError(msg)
    delimiter = _sniff(head)
    items = scan(text, delimiter, fast_path)
    return build(str(p), items, delimiter, decimal, text_file=True)

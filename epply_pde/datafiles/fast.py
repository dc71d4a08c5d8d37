"""The fast path for long runs of clean numeric rows (a 1e6-row CSV).

A *clean* row holds only plain numbers (``-1.5``, ``2,5e-3``, ``42``): no quotes,
no empty cells between numbers, no thousands separators, no ``nan``/``inf``. A run
of such rows of one width is handed whole to numpy's C reader
(:func:`numpy.loadtxt`, C tokenizer and correctly rounded conversion since numpy
1.23), which returns the same floats as the careful path
(:func:`epply_pde.datafiles.decimals.parse`) at a small fraction of the time and
memory. Everything else -- and any run the C reader refuses -- stays on the
careful path, so the rules of the package docstring hold unchanged; the tests
compare both paths on the same files.

A run also records the decimal-mark evidence its numbers show (the first cell that
shows its mark unambiguously, else the first ambiguous one), so the file's mark is
decided from every cell as before. If the file's mark turns out to differ from the
run's, the run is read again on the careful path (:attr:`Block.resplit`).
"""

from __future__ import annotations

import dataclasses
import io
import re
from collections.abc import Callable

import numpy as np

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from .table import Row

#: runs shorter than this stay on the careful path (it is exact and fast enough)
MIN_RUN = 400

# a clean number (one field of a clean row)
CLEAN_NUMBER = re.compile(r"[+-]?(?:\d+(?:[.,]\d*)?|[.,]\d+)(?:[eE][+-]?\d+)?")


def _shows(mark: str) -> re.Pattern:
    """A number whose `mark` is a decimal mark beyond doubt (see
    :func:`epply_pde.datafiles.decimals.evidence`): not three digits after it, or
    an exponent, or nothing or a lone 0 before it, or four or more digits before."""
    m = re.escape(mark)
    return re.compile(
        rf"{m}(?:\d{{0,2}}|\d{{4,}})(?!\d)|{m}\d*[eE]|\d{{4}}{m}|(?<!\d)0?{m}"
    )


_SHOWS = {".": _shows("."), ",": _shows(",")}
_TRAILING = {d: re.compile(rf"{re.escape(d)}+(?=\r\n|\n|\r|$)") for d in ";,\t"}


@dataclasses.dataclass
class Block:
    """A run of clean numeric rows, read at once.

    Args:
        first: the file line of its first row (1-based)
        values: the numbers, shape (rows, width), read with decimal mark `mark`
        mark: the decimal mark its numbers hold ('.' or ','), or None (integers)
        evidence: ``(place, text, mark)`` triples for the file's decision: the
            first cell showing `mark` beyond doubt, else the first ambiguous one
        resplit: the careful path's rows of the run (for when the file's mark is
            not `mark`): ``() -> [(line, fields, raw), ...]``
    """

    first: int
    values: np.ndarray
    mark: str | None
    evidence: tuple
    resplit: Callable[[], list]

    @property
    def n(self) -> int:
        """int: its number of rows."""
        return int(self.values.shape[0])

    @property
    def width(self) -> int:
        """int: its number of fields per row."""
        return int(self.values.shape[1])

    @property
    def lines(self) -> np.ndarray:
        """The file line of each row."""
        return self.first + np.arange(self.n)


def is_clean(fields: Sequence[str]) -> bool:
    """Whether a split row holds only clean numbers (trailing empty cells aside)."""
    k = len(fields)
    while k and fields[k - 1] == "":
        k -= 1
    return k > 0 and all(CLEAN_NUMBER.fullmatch(f) for f in fields[:k])


def _line_breaks(text: str) -> int:
    return text.count("\n") + text.count("\r") - text.count("\r\n")


_CLEAN_BYTES = np.zeros(256, bool)
_CLEAN_BYTES[np.frombuffer(b"0123456789eE+-.,;\t \r\n", np.uint8)] = True


def _run_extent(text: str, pos: int, window: int = 1 << 20) -> int:
    """The end of the clean-looking lines from `pos` (after a line break, or the
    end of the text); `pos` if there are none. Read a window at a time: the
    memory it takes does not grow with the file."""
    stop = len(text)
    for start in range(pos, len(text), window):
        piece = np.frombuffer(
            text[start : start + window].encode("utf-8", "replace"), np.uint8
        )
        bad = np.flatnonzero(~_CLEAN_BYTES[piece])
        if bad.size:
            stop = start + int(bad[0])  # the bytes before it are ASCII
            break
    if stop == len(text):
        return stop
    cut = max(text.rfind("\n", pos, stop), text.rfind("\r", pos, stop))
    return cut + 1 if cut >= 0 else pos


def _evidence(chunk, first, mark, place, delimiter) -> tuple:
    """The ``(place, text, mark)`` of the first cell of `chunk` that shows `mark`
    beyond doubt, else of its first ambiguous cell ('?'); () without a mark."""
    if mark is None:
        return ()
    seps = "\n\r \t" + (delimiter or "")
    marks = ".," if delimiter != "," else "."
    tok = re.compile(rf"[+-]?[\d{marks}]+(?:[eE][+-]?\d+)?")

    def at(k: int) -> tuple:
        """(line, token) of the character at `k` of the chunk, for a message."""
        line = first + _line_breaks(chunk[:k])
        start = max(chunk.rfind(c, 0, k) for c in seps) + 1
        token = tok.match(chunk, start)
        return f"{place} {line}", token.group(0) if token else chunk[start : k + 1]

    m = _SHOWS[mark].search(chunk)
    if m is not None:
        return ((*at(m.start()), mark),)
    return ((*at(chunk.find(mark)), "?"),)


def _strip(chunk: str, d: str | None) -> str:
    """`chunk` with LF line ends and without trailing delimiters (empty cells
    at a row's end are harmless)."""
    if d in _TRAILING and (f"{d}\n" in chunk or f"{d}\r" in chunk or chunk.endswith(d)):
        chunk = _TRAILING[d].sub("", chunk)
    if "\r" in chunk:
        chunk = chunk.replace("\r\n", "\n").replace("\r", "\n")
    return chunk


def _per_line(positions: np.ndarray, starts: np.ndarray, ends: np.ndarray):
    """How many of the sorted byte `positions` fall in each line [start, end)."""
    return np.searchsorted(positions, ends) - np.searchsorted(positions, starts)


def _fields_per_line(b: np.ndarray, d: str | None) -> np.ndarray:
    """Per line of the bytes `b` (LF ends): its number of fields, or -1 for a
    blank line or one with an empty field between others."""
    ends = np.flatnonzero(b == 10)
    if b.size and b[-1] != 10:
        ends = np.append(ends, b.size)
    starts = np.concatenate([[0], ends[:-1] + 1])
    space = (b == 32) | (b == 9)
    spaces = np.flatnonzero(space)
    blank = _per_line(spaces, starts, ends) == ends - starts
    first = np.zeros(starts.size, np.uint8)
    inside = starts < b.size
    first[inside] = b[starts[inside]]
    if d is None:
        edge = spaces[(spaces + 1 < b.size)]
        edge = edge[~space[edge + 1] & (b[edge + 1] != 10)] + 1
        count = _per_line(edge, starts, ends) + ~np.isin(first, (32, 9))
        return np.where(blank, -1, count)
    sep = np.flatnonzero(b == ord(d))
    count = _per_line(sep, starts, ends) + 1
    double = sep[:-1][np.diff(sep) == 1]
    empty = blank | (first == ord(d)) | (_per_line(double, starts, ends) > 0)
    return np.where(empty, -1, count)


def _line_start(chunk: str, k: int) -> int:
    """The offset of line k (0-based) in `chunk` (CR, LF or CRLF ends)."""
    if k == 0:
        return 0
    o = np.frombuffer(chunk.encode("ascii"), np.uint8)
    lf, cr = o == 10, o == 13
    alone = cr & ~np.concatenate([lf[1:], [False]])
    return int(np.flatnonzero(lf | alone)[k - 1]) + 1


def read_run(
    text: str,
    pos: int,
    first: int,
    delimiter: str | None,
    width: int,
    place: str,
    resplit: Callable[[int, int, int], list[Row]],
):
    """The block of clean rows of `width` fields that starts at `pos` (line
    `first`): the run ends before the first line of another shape (an empty
    cell, another number of fields). No block when the run is short, mixes
    decimal marks, or the C reader refuses it: its rows take the careful path.

    Returns:
        (block, the position after it), or (None, the position before which no
        run need be tried again)
    """
    cut = _run_extent(text, pos)
    if cut <= pos:
        return None, pos
    chunk = text[pos:cut]
    encoded = _strip(chunk, delimiter).encode("ascii")
    counts = _fields_per_line(np.frombuffer(encoded, np.uint8), delimiter)
    data: bytes | None = encoded
    bad = np.flatnonzero(counts != width)
    n = int(bad[0]) if bad.size else counts.size
    if bad.size:  # the run ends before the first line of another shape
        cut = pos + _line_start(chunk, n)
        chunk = text[pos:cut]
        data = None
    if n < MIN_RUN:
        return None, cut
    dot = "." in chunk
    comma = delimiter != "," and "," in chunk
    if dot and comma:
        return None, cut  # grouped numbers or mixed marks: the careful path decides
    mark = "." if dot else ("," if comma else None)
    if mark == "," or data is None:
        body = _strip(chunk, delimiter)
        data = (body.replace(",", ".") if mark == "," else body).encode("ascii")
        del body
    try:
        values = np.loadtxt(
            io.BytesIO(data), delimiter=delimiter, dtype=float, ndmin=2,
            comments=None, quotechar=None, encoding="ascii",
        )  # fmt: skip
    except (ValueError, IndexError):
        return None, cut
    if values.shape != (n, width) or not np.isfinite(values).all():
        return None, cut  # (an overflow such as 1e999 is refused by the careful path)
    block = Block(
        first, values, mark, _evidence(chunk, first, mark, place, delimiter),
        lambda: resplit(pos, cut, first),
    )  # fmt: skip
    return block, cut

"""The fast path for long runs of clean numeric rows (a 1e6-row CSV).

A *clean* row holds only plain numbers (``-1.5``, ``2,5e-3``, ``42``): no quotes,
no empty cells between numbers, no thousands separators, no ``nan``/``inf``. A run
of such rows of one width is handed whole to numpy's C reader
(:func:`numpy.loadtxt`, C tokenizer and correctly rounded conversion since numpy
1.23), which returns the same floats as the careful path
(:func:`epply_pde.datafiles.numbers.parse`) at a small fraction of the time and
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

#: runs shorter than this stay on the careful path (it is exact and fast enough)
MIN_RUN = 400

# a character that cannot appear in a clean numeric row (letters other than e/E,
# quotes, brackets, line separators other than CR/LF, ...)
_NOT_CLEAN = re.compile(r"[^0-9eE+\-.,;\t \r\n]")
# a blank (or blank-looking) line inside a run: the run stops before it
_BLANK = re.compile(r"(?:\r\n|\n|\r(?!\n))[ \t]*(?:\r\n|\n|\r(?!\n))")
# a clean number (one field of a clean row)
CLEAN_NUMBER = re.compile(r"[+-]?(?:\d+(?:[.,]\d*)?|[.,]\d+)(?:[eE][+-]?\d+)?")


def _shows(mark: str) -> re.Pattern:
    """A number whose `mark` is a decimal mark beyond doubt (see
    :func:`epply_pde.datafiles.numbers.evidence`): not three digits after it, or
    an exponent, or nothing or a lone 0 before it, or four or more digits before."""
    m = re.escape(mark)
    return re.compile(
        rf"{m}(?:\d{{0,2}}|\d{{4,}})(?!\d)|{m}\d*[eE]|\d{{4}}{m}|(?<!\d)0?{m}"
    )


_SHOWS = {".": _shows("."), ",": _shows(",")}
_TOKEN = re.compile(r"[+-]?[\d.,]+(?:[eE][+-]?\d+)?")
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
        return int(self.values.shape[0])

    @property
    def width(self) -> int:
        return int(self.values.shape[1])

    @property
    def lines(self) -> np.ndarray:
        return self.first + np.arange(self.n)


def is_clean(fields) -> bool:
    """Whether a split row holds only clean numbers (trailing empty cells aside)."""
    k = len(fields)
    while k and fields[k - 1] == "":
        k -= 1
    return k > 0 and all(CLEAN_NUMBER.fullmatch(f) for f in fields[:k])


def _line_breaks(text: str) -> int:
    return text.count("\n") + text.count("\r") - text.count("\r\n")


def _run_extent(text: str, pos: int) -> int:
    """The end of the clean-looking lines from `pos` (after a line break, or the
    end of the text); `pos` if there are none."""
    m = _NOT_CLEAN.search(text, pos)
    if m is None:
        cut = len(text)
    else:
        cut = max(text.rfind("\n", pos, m.start()), text.rfind("\r", pos, m.start()))
        cut = cut + 1 if cut >= 0 else pos
    chunk = text[pos:cut]
    if chunk[:1] in ("\n", "\r") or chunk.lstrip(" \t")[:1] in ("\n", "\r"):
        return pos  # a blank line first: not a run
    b = _BLANK.search(chunk)
    if b is not None:
        cut = pos + b.start() + (2 if chunk.startswith("\r\n", b.start()) else 1)
    return cut


def _evidence(chunk, first, mark, place, delimiter) -> tuple:
    """The ``(place, text, mark)`` of the first cell of `chunk` that shows `mark`
    beyond doubt, else of its first ambiguous cell ('?'); () without a mark."""
    if mark is None:
        return ()
    seps = "\n\r \t" + (delimiter or "")

    def at(k: int) -> tuple:
        line = first + _line_breaks(chunk[:k])
        start = max(chunk.rfind(c, 0, k) for c in seps) + 1
        token = _TOKEN.match(chunk, start)
        return f"{place} {line}", token.group(0) if token else chunk[start : k + 1]

    m = _SHOWS[mark].search(chunk)
    if m is not None:
        return ((*at(m.start()), mark),)
    return ((*at(chunk.find(mark)), "?"),)


def read_run(text, pos, first, delimiter, width, place, resplit) -> Block | None:
    """The block of clean rows of `width` fields that starts at `pos` (line
    `first`), or None when it is short, mixes decimal marks, or the C reader
    refuses it (its rows then take the careful path).

    Returns:
        the block and the position after it, or None
    """
    cut = _run_extent(text, pos)
    if cut <= pos:
        return None
    chunk = text[pos:cut]
    n = _line_breaks(chunk) + (0 if chunk.endswith(("\n", "\r")) else 1)
    if n < MIN_RUN:
        return None
    dot = "." in chunk
    comma = delimiter != "," and "," in chunk
    if dot and comma:
        return None  # grouped numbers or mixed marks: the careful path decides
    mark = "." if dot else ("," if comma else None)
    body = chunk
    d = delimiter
    if d in _TRAILING and (f"{d}\n" in chunk or f"{d}\r" in chunk or chunk.endswith(d)):
        body = _TRAILING[d].sub("", body)
    if mark == ",":
        body = body.replace(",", ".")
    if "\r" in body:
        body = body.replace("\r\n", "\n").replace("\r", "\n")
    try:
        values = np.loadtxt(
            io.StringIO(body), delimiter=delimiter, dtype=float, ndmin=2,
            comments=None, quotechar=None,
        )  # fmt: skip
    except (ValueError, IndexError):
        return None
    if values.shape != (n, width):
        return None
    block = Block(
        first, values, mark, _evidence(chunk, first, mark, place, delimiter),
        lambda: resplit(pos, cut, first),
    )  # fmt: skip
    return block, cut

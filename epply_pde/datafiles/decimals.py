"""Numbers as rheometer software writes them: decimal marks and thousands separators.

One decimal mark per table (``.`` or ``,``), decided from the cells that show it
unambiguously; every other separator inside a number must group the integer part
in threes. See the package docstring for the rules.
"""

from __future__ import annotations

import re

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Iterable

# the characters that group digits in threes: comma, point, space, no-break space,
# thin space, narrow no-break space, apostrophe, right single quote
GROUPING = ",. \u00a0\u2009\u202f'\u2019"
_MINUS = "\u2212"  # the typographic minus some exports write
_SPECIAL = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
# the shape of a number before the decimal mark is known: digits, separators, an
# exponent; "4010-1234" (a serial number) and "1/2/2025" (a date) are not numbers
_SHAPE = re.compile(
    r"[+-]?(?:\d(?:[\d,.\u00a0\u2009\u202f'\u2019 ]*\d)?[.,]?|[.,]\d+)"
    r"(?:[eE][+-]?\d+)?"
)
_EXPONENT = re.compile(r"[eE][+-]?\d+$")


def _clean(text: str) -> str:
    return text.strip().replace(_MINUS, "-")


def is_number_shaped(text: str | float) -> bool:
    """Whether a cell is a number in some convention (a float is)."""
    if isinstance(text, float):
        return True
    t = _clean(text)
    return bool(t) and (bool(_SHAPE.fullmatch(t)) or bool(_SPECIAL.fullmatch(t)))


def evidence(text: str) -> str | None:
    """The decimal mark a number-shaped cell shows: '.', ',', '?' (ambiguous) or None.

    ``0,5``, ``12.25``, ``1,5e3``, ``0.125``, ``1234.567`` and ``1,234.5`` show their
    mark; ``1,234`` and ``12.500`` (one mark, three digits after it, one to three
    non-zero-led digits before) could be a decimal or a thousands separator: '?'.
    A cell without ``,`` or ``.`` shows nothing (None).
    """
    t = _clean(text).lstrip("+-")
    exp = _EXPONENT.search(t)
    mantissa = t[: exp.start()] if exp else t
    marks = [c for c in mantissa if c in ",."]
    if not marks:
        return None
    if len(set(marks)) == 2:
        return marks[-1]  # "1,234.5": the last mark is the decimal one
    mark = marks[0]
    if len(marks) > 1:
        return "." if mark == "," else ","  # "1,234,567": grouping, not decimal
    head, tail = mantissa.split(mark)
    head_digits = re.sub(r"\D", "", head)
    if exp or len(tail) != 3 or head_digits in ("", "0") or len(head) > 3:
        return mark
    if any(c in head for c in GROUPING):
        return mark  # "1 234,567": grouped by spaces, so the comma is decimal
    return "?"


def parse(text: str | float, decimal: str) -> float | None:
    """Read one cell with the table's decimal mark; None if it is not a number.

    Every separator other than the decimal mark must group the integer part in
    threes (``1,234,567.5``, ``1.234,5``, ``12 345``, ``1'234``): the separators are
    then removed. Anything else (``12,34.5``, ``1.2.3``) is not a number.
    """
    if isinstance(text, float):
        return text
    t = _clean(text)
    if not t:
        return None
    if _SPECIAL.fullmatch(t):
        return float(t)
    if not _SHAPE.fullmatch(t):
        return None
    sign = ""
    if t[0] in "+-":
        sign, t = t[0], t[1:]
    exp = _EXPONENT.search(t)
    exponent = exp.group(0) if exp else ""
    mantissa = t[: exp.start()] if exp else t
    if mantissa.count(decimal) > 1:
        return None
    head, _, tail = mantissa.partition(decimal)
    if not tail.isdigit() and tail:
        return None
    seps = {c for c in head if not c.isdigit()}
    if seps:
        if len(seps) > 1:
            return None
        sep = seps.pop()
        groups = head.split(sep)
        if not (
            1 <= len(groups[0]) <= 3 and all(len(g) == 3 for g in groups[1:])
        ) or not all(g.isdigit() for g in groups):
            return None
        head = "".join(groups)
    try:
        return float(f"{sign}{head or '0'}.{tail or '0'}{exponent}")
    except ValueError:
        return None


def decide_marks(marks: Iterable[tuple], delimiter: str | None):
    """Decide a table's decimal mark from ``(place, text, evidence)`` triples
    of its number-shaped cells, the :func:`evidence` computed already (a block of
    clean numbers gives one triple per mark it shows: :mod:`.fast`).

    Args:
        marks: the triples, place naming the cell's line for messages
        delimiter: the field separator (a comma-separated file defaults to '.')

    Returns:
        ``(mark, None)``, or ``(None, message)`` when the table mixes decimal marks
        or holds only ambiguous numbers such as ``1,234`` (the message names the
        line and the fix)
    """
    shown: dict[str, tuple[str, str]] = {}
    ambiguous = None
    for place, text, mark in marks:
        if mark == "?":
            ambiguous = ambiguous or (place, text)
        elif mark is not None:
            shown.setdefault(mark, (place, text))
    if len(shown) == 2:
        (pp, pt), (cp, ct) = shown["."], shown[","]
        return None, (
            f"mixes decimal points ({pp}: {pt!r}) and decimal commas ({cp}: {ct!r}); "
            "export the file with one decimal mark"
        )
    if shown:
        return next(iter(shown)), None
    if delimiter == "," or ambiguous is None:
        return ("," if delimiter == ";" else "."), None
    place, text = ambiguous
    one, other = (
        (text.replace(",", "."), text.replace(",", ""))
        if "," in text
        else (text, text.replace(".", ""))
    )
    return None, (
        f"{place}: {text!r} could be {float(one):g} or {float(other):g} (no number in "
        "the file shows its decimal mark); export with more decimals or without "
        "thousands separators, or pass decimal=',' or decimal='.' to the reader"
    )

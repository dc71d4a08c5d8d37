"""What instrument software writes around its tables, in the words it uses.

TA TRIOS text exports open with metadata blocks (``[File Parameters]``,
``[Geometry Parameters]``, ... ``[Analysis]``) and hold one ``[step]`` block per
procedure step: its name, optional parameter lines, a header, a units row, rows.
Anton Paar RheoCompass writes ``Project:``, ``Test:``, ``Result:`` and
``Interval and data points:`` lines (in the user's language: ``Projet:``,
``Résultat:``, ``Intervalle et points de données:``; ``Projekt:``, ``Ergebnis:``,
``Intervall und Datenpunkte:``), a header row starting ``Interval data:``, an
optional qualifier row and a units row, and marks invalid points ``12 (invalid)``
(``(invalide)``, ``(ungültig)``). Malvern/Netzsch rSpace writes one table whose
``Action Name`` column names the step of every row. Nothing in a metadata block
or a title line is ever read as a number.
"""

from __future__ import annotations

import dataclasses
import re

from .names import normalise

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence

    from .fast import Block
    from .table import Row, Section

TRIOS = "TA TRIOS"
RHEOCOMPASS = "Anton Paar RheoCompass"
RSPACE = "Malvern/Netzsch rSpace"

_BRACKET = re.compile(r"\[\s*([^\[\]]+?)\s*\]")
_STEP_BLOCKS = ("step", "steps")
INVALID = re.compile(
    r"\((?:invalid|invalide|ungültig|ungueltig|inválido|invalido|non valide|"
    r"no válido|nicht gültig)\)",
    re.IGNORECASE,
)
_CONTEXT = {
    "project": ("project", "projet", "projekt", "proyecto", "progetto"),
    "test": ("test", "essai", "prueba"),
    "result": ("result", "résultat", "resultat", "ergebnis", "resultado",
               "risultato"),
    "interval": ("interval and data points", "intervalle et points de données",
                 "intervalle et points de donnees", "intervall und datenpunkte",
                 "intervalo y puntos de datos"),
}  # fmt: skip
_KEYS = {name: key for key, names in _CONTEXT.items() for name in names}
# lines that title a step, not parameters of it
_TITLE_KEYS = ("step name", "step", "result", "test", "interval", "name")


def bracket(fields: Sequence[str | float]) -> str | None:
    """The name of a ``[Name]`` line (a TRIOS block), or None."""
    text = [f for f in fields if f != ""]
    if len(text) != 1 or not isinstance(text[0], str):
        return None
    m = _BRACKET.fullmatch(text[0].strip())
    return m.group(1) if m else None


def is_step(name: str) -> bool:
    """Whether a ``[Name]`` block holds data (``[step]``), not metadata."""
    return name.strip().lower() in _STEP_BLOCKS


def trios_layout(items: Sequence[Row | Block]) -> bool:
    """Whether the file is laid out in TRIOS blocks (a ``[step]`` block, or a
    ``[... Parameters]`` / ``[... Options]`` one): then ``[Name]`` lines open
    blocks, and the lines before the first block are metadata."""
    for x in items:
        fields = getattr(x, "fields", None)
        if fields and (b := bracket(fields)) is not None:
            low = b.lower()
            if is_step(b) or low.endswith(("parameters", "options")):
                return True
    return False


def context_key(fields: Sequence[str | float]) -> str | None:
    """ "project", "test", "result" or "interval" for a RheoCompass title line
    (its first cell ends with a colon), else None."""
    text = [f for f in fields if f != ""]
    if not text or not isinstance(text[0], str) or not text[0].rstrip().endswith(":"):
        return None
    return _KEYS.get(normalise(text[0]))


@dataclasses.dataclass
class Context:
    """The RheoCompass test, result and interval the next table belongs to."""

    test: str | None = None
    result: str | None = None
    interval: str | None = None

    def update(self, key: str, fields: Sequence[str | float]) -> None:
        """Take a title line: a new test resets its result and interval."""
        text = [str(f) for f in fields if f != ""]
        value = " ".join(text[1:2]).strip() or None
        if key == "test":
            self.test, self.result, self.interval = value, None, None
        elif key == "result":
            self.result, self.interval = value, None
        elif key == "interval":
            self.interval = value

    def title(self) -> str | None:
        """``test / result / interval n``, or None outside RheoCompass titles."""
        parts = [self.test, self.result]
        if self.interval:
            parts.append(f"interval {self.interval}")
        return " / ".join(p for p in parts if p) or None


def parameters(fields: Sequence[str | float]) -> list[tuple[str, str]]:
    """``[(name, value as written)]`` of a parameter line (``Stress<TAB>12 Pa``)."""
    from .decimals import is_number_shaped

    text = [str(f) for f in fields if f != ""]
    if len(text) < 2 or is_number_shaped(text[0]):
        return []
    name = text[0].rstrip(":").strip()
    if normalise(name) in _TITLE_KEYS:
        return []
    return [(name, " ".join(text[1:]))]


def invalid_reason(fields: Sequence[str | float]) -> str:
    """The drop reason of a point marked invalid, quoting its cells."""
    text = ", ".join(str(f) for f in fields if f != "")[:60]
    return f"marked invalid by the instrument software ({text!r})"


def vendor_of(sections: Sequence[Section]) -> str | None:
    """rSpace, by its action column; None if nothing shows the software."""
    from .names import ACTION_NAMES

    for s in sections:
        if any(c.key in ACTION_NAMES for c in s.columns):
            return RSPACE
    return None


def metadata_entries(lines: Iterable[tuple[str | None, Sequence[str | float]]]):
    """``(block, name, value)`` of metadata lines ``(block, fields)``."""
    for block, fields in lines:
        text = [str(f) for f in fields if f != ""]
        if text:
            yield block, text[0].rstrip(":").strip(), " ".join(text[1:])

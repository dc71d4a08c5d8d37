"""How the explorer prints a number: at its significant digits, with its unit.

Every number the page shows (boxes set from a scene, titles, legends, hover
values, the yield stress, the Herschel-Bulkley parameters) goes through
:func:`num`, so that a value read from a scene file as 0.0099999999 shows as
0.01 and a fitted stress scale 32.852782825842375 Pa as 32.85 Pa. The numbers
kept and exported are not rounded: only their text is.
"""

from __future__ import annotations

import math

__all__ = ["DIGITS", "HOVER", "num", "quantity", "rounded"]

#: significant digits shown (a rheometer's readings rarely carry more)
DIGITS = 4
#: Bokeh's printf format of a hovered number, at the same digits
HOVER = f"%.{DIGITS}g"


def num(x: float, digits: int = DIGITS) -> str:
    """`x` at `digits` significant digits, trailing zeros dropped, a short
    exponent ("2.2e4", "1e-5") outside 1e-4..1e`digits`.

    Args:
        x: the number (a non-finite one prints as Python does, e.g. "nan")
        digits: significant digits (>= 1)
    """
    x = float(x)
    if not math.isfinite(x):
        return repr(x)
    text = f"{x:.{digits}g}"
    if "e" in text:
        mantissa, exp = text.split("e")
        text = f"{mantissa}e{int(exp)}"
    return text


def quantity(x: float, unit: str = "", digits: int = DIGITS) -> str:
    """`x` at its significant digits with its unit ("22 s"; no unit: "0.01")."""
    return f"{num(x, digits)} {unit}" if unit else num(x, digits)


def rounded(x: float, digits: int = DIGITS) -> float:
    """`x` rounded to `digits` significant digits: the value a box shows."""
    return float(num(x, digits)) if math.isfinite(float(x)) else float(x)

"""Finding the columns of a quantity in a section, their units, and their values."""

from __future__ import annotations

import numpy as np

from ..quantities import UNITS, lookup_unit, si_unit
from .names import QUANTITIES, SAMPLE_NAMES, normalise, unit_key
from .table import Column, DataFileError, Section, Table

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from numpy.typing import ArrayLike

    from .steps import Step
    from .table import Column, Section, Table


def find_column(
    table: Table, section: Section, quantity: str, given: str | int | None, flag: str
):
    """Return the column named `given` (a name or a 1-based number), or else the
    best-named column of `quantity` in `section`, or None if there is none.

    Raises:
        DataFileError: for a `given` column that is not there or matches several,
            or several columns of the same priority for `quantity`
    """
    cols = section.columns
    if given is not None:
        return _given(table, section, given, flag)
    q = QUANTITIES[quantity]
    for names in q.names:
        hit = [c for c in cols if c.key in names]
        if len(hit) == 1:
            return hit[0]
        if len(hit) > 1:
            msg = (
                f"{table.path}: several {q.word} columns "
                f"({', '.join(repr(c.header) for c in hit)}); choose one with "
                f"{flag} NAME"
            )
            raise DataFileError(msg)
    return None


def _given(table, section, given, flag):
    cols = section.columns
    g = str(given).strip()
    if g.isdigit() and 1 <= int(g) <= len(cols):
        return cols[int(g) - 1]
    for key in (lambda c: c.header, lambda c: c.label):
        hit = [c for c in cols if key(c) == g]
        if len(hit) == 1:
            return hit[0]
    n = normalise(g)
    hit = [c for c in cols if n in (c.key, normalise(c.header))]
    if len(hit) == 1:
        return hit[0]
    if len(hit) > 1:
        msg = (
            f"{table.path}: {len(hit)} columns match {flag} {g!r} "
            f"({', '.join(repr(c.header) for c in hit)}); give a column number "
            "(1 = first)"
        )
        raise DataFileError(msg)
    msg = f"{table.path}: no column {g!r} for {flag}; the columns are {section.names()}"
    raise DataFileError(msg)


def unit_factor(table: Table, column: Column, quantity: str) -> tuple[float, str, bool]:
    """Return (factor to SI, unit, assumed) for `column` holding `quantity`.

    The units come from :mod:`epply_pde.quantities`; a column without a unit is in
    SI (assumed), except for quantities that must state theirs (a frequency).
    """
    q = QUANTITIES[quantity]
    if column.unit is None:
        if not q.assume_si:
            msg = (
                f"{table.path}: column {column.header!r} gives no unit; write it in "
                f"the header, e.g. '{column.label} [Hz]' (x 2 pi to rad/s) or "
                f"'{column.label} [rad/s]'"
            )
            raise DataFileError(msg)
        return 1.0, si_unit(q.dim), True
    found = lookup_unit(unit_key(column.unit), q.dim)
    known = ", ".join(u for u in UNITS[q.dim] if u)
    if found is None:
        msg = (
            f"{table.path}: unknown unit {column.unit!r} of column {column.header!r}; "
            f"known {q.word} units are {known}"
        )
        raise DataFileError(msg)
    dim, factor, _ = found
    unit = column.unit  # as written
    if dim == "ambiguous":
        msg = (
            f"{table.path}: unit {column.unit!r} of column {column.header!r} is "
            f"ambiguous: {factor}; write it with the right case"
        )
        raise DataFileError(msg)
    if dim != q.dim:
        word = "shear rate" if dim == "rate" else dim
        msg = (
            f"{table.path}: column {column.header!r} is used as the {q.word} but its "
            f"unit {unit!r} is a {word} unit; give a {q.word} unit ({known}) or "
            "choose another column"
        )
        raise DataFileError(msg)
    return factor, unit, False


def values(
    table: Table,
    section: Section,
    idx: np.ndarray,
    column: Column,
    quantity: str,
    raw: np.ndarray | None = None,
    state: np.ndarray | None = None,
    mask: ArrayLike | None = None,
):
    """The numbers of `column` at rows `idx` in SI; every one must be finite.

    Args:
        raw, state: the column's cells already read (:meth:`.table.Rows.numbers`)
        mask: the rows that must hold a number (default: all); the others are nan

    Returns:
        (values, unit as written or assumed, whether the unit was assumed)
    """
    factor, unit, assumed = unit_factor(table, column, quantity)
    if raw is None or state is None:
        raw, state = section.rows.numbers(column.index, idx, section.number)
    need = np.ones(len(raw), bool) if mask is None else np.asarray(mask, bool)
    word = QUANTITIES[quantity].word
    bad = np.flatnonzero(need & ((state != 0) | ~np.isfinite(raw)))
    if bad.size:
        n = bad[0]
        cell = section.rows[int(idx[n])][column.index]
        where = f"{table.path} {section.at(int(section.lines[idx[n]]))}"
        if state[n] != 0:
            what = "is empty" if cell == "" else f"{cell!r} is not a number"
            msg = (
                f"{where}: {word} (column {column.header!r}) {what}; fix the value "
                "or delete the row"
            )
        else:
            msg = (
                f"{where}: {word} (column {column.header!r}) is {cell}; give a "
                "finite number or delete the row"
            )
        raise DataFileError(msg)
    out = np.where(need, raw, np.nan) * factor
    return out, unit, assumed


def sample_column(section: Section) -> Column | None:
    """The column that tells curves apart (``sample_id``, ``sample``, ...)."""
    for c in section.columns:
        if c.key in SAMPLE_NAMES:
            return c
    return None


def curves_of(
    table: Table,
    steps: Sequence[Step],
    given_sample_column: str | int | None = None,
    key_columns: Callable[[Section], Sequence[Column | None]] | tuple[()] | None = (),
):
    """The curves of the chosen steps of `table`.

    Args:
        steps: the steps (:class:`~epply_pde.datafiles.steps.Step`) to look in
        given_sample_column: the column telling curves apart (default: detected)
        key_columns: a function section -> further columns whose values split a
            curve (the probe's step and direction)

    Returns:
        [(id, section, row indices, step)]
    """
    out = []
    for st in steps:
        s = st.section
        label = st.name
        col = sample_column(s)
        if given_sample_column is not None:
            col = _given(table, s, given_sample_column, "--sample-column")
        cols = [c for c in (col, *(key_columns(s) if key_columns else ())) if c]
        if not cols:
            name = label if len(steps) > 1 else (label if st.titled else "all")
            out.append((name, s, st.idx, st))
            continue
        ids = [" ".join(str(s.rows[int(k)][c.index]) for c in cols) for k in st.idx]
        for sid in dict.fromkeys(ids):
            idx = st.idx[[k for k, v in enumerate(ids) if v == sid]]
            out.append((sid if len(steps) == 1 else f"{label}/{sid}", s, idx, st))
    return out


def choose(
    table: Table,
    found: Sequence[tuple],
    sample: str | int | None,
    what: str = "curve",
    flag: str = "--sample",
):
    """The one curve of `found` that `sample` names (or the only one)."""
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
        hit = [f for f in found if f[0].split("/")[-1] == s or f[3].name == s]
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

"""The one path every reader takes: table -> step -> curve -> columns -> rows in SI.

A reader names its columns as :class:`Role` s; :func:`select` finds the steps that
hold them (the one named by ``step=``, or the one of the reader's kind), chooses
the curve, checks the columns, drops (and records) the rows whose used cells are
empty, and converts the values to SI. The kind modules (`flow`, `relaxation`,
`saos`, ...) add only their own checks; :func:`drop_nonpositive` is the one rule
for values a kind needs positive.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import steps as _steps
from .columns import choose, curves_of, find_column, values
from .names import QUANTITIES
from .table import Column, DataFileError, Section, Table
from .text import read_table

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from collections.abc import Callable, Mapping, Sequence

    from numpy.typing import ArrayLike

    from .table import Column, Section

#: a kind drops (and lists) non-positive rows when they are at most this share
#: of the rows (or one run at an end of the curve, at most half of it) and at
#: least MIN_KEPT rows remain; more refuse the file
FEW = 0.25
MIN_KEPT = 3


@dataclasses.dataclass(frozen=True)
class Role:
    """A column a reader uses.

    Args:
        name: the role ("rate"); the keyword is ``<name>_column`` and the CLI flag
            ``--<name>-column``
        quantities: what the column may hold, best first ("modulus", "stress")
        required: whether the reader needs it (an optional column may be absent;
            its empty cells are nan)
        hint: the fix when a given column's quantity cannot be told from its name
    """

    name: str
    quantities: tuple[str, ...]
    required: bool = True
    hint: str = ""

    @property
    def flag(self) -> str:
        """The command-line flag that names this column (``--rate-column``)."""
        return f"--{self.name.replace('_', '-')}-column"


@dataclasses.dataclass(frozen=True, kw_only=True)
class DataRecord:
    """What every reader returns beside its values: where they came from.

    Args:
        sample: the curve's id (sample or step), or None for a single curve
        path: the file
        columns: the headers of the columns used
        units: the units as written (or assumed) of those columns
        assumed_units: the quantities whose unit the file did not give (SI assumed)
        lines: the file line (or sheet row) of each point
        dropped_lines: the lines of the rows not used (see `drop_reasons`)
        drop_reasons: why each of `dropped_lines` was not used
        step: the step's name (TRIOS step, RheoCompass result and interval, rSpace
            action, sheet), or None for a file of one plain table
        step_index: the step's 1-based number in the file (``step=``), or None
        rows_read: the rows of the curve read: ``len(lines) + len(dropped_lines)``
        parameters: ``(name, value as written)`` of the step's parameter lines
        notes: what the reader did that is worth saying (a few non-positive rows
            dropped, a note beside the table skipped)
        vendor: the software that wrote the file, when its words show it
    """

    sample: str | None = None
    path: str = ""
    columns: tuple[str, ...] = ()
    units: tuple[str, ...] = ()
    assumed_units: tuple[str, ...] = ()
    lines: tuple[int, ...] = ()
    dropped_lines: tuple[int, ...] = ()
    drop_reasons: tuple[str, ...] = ()
    step: str | None = None
    step_index: int | None = None
    rows_read: int = 0
    parameters: tuple[tuple[str, str], ...] = ()
    notes: tuple[str, ...] = ()
    vendor: str | None = None

    def dropped_rows(self) -> list[str]:
        """``["line 8: no stress (empty cell)", ...]``: one per dropped row."""
        return [f"line {n}: {r}" for n, r in zip(self.dropped_lines, self.drop_reasons)]


def _resolve(table: Table, section: Section, roles, given, one_of=()):
    """{role name: (column, quantity)}; raises DataFileError if a required one
    is missing, or every role of a group in `one_of`."""
    out = {}
    for role in roles:
        g = given.get(role.name)
        if g is not None:
            col = find_column(table, section, role.quantities[0], g, role.flag)
            out[role.name] = (col, _quantity_of(table, col, role))
            continue
        for q in role.quantities:
            col = find_column(table, section, q, None, role.flag)
            if col is not None:
                out[role.name] = (col, q)
                break
        else:
            if role.required:
                words = " or ".join(QUANTITIES[q].word for q in role.quantities)
                msg = (
                    f"{table.path}: no {words} column found; the columns are "
                    f"{section.names()}; name it with {role.flag} NAME"
                )
                raise DataFileError(msg)
    for group in one_of:
        if not any(r in out for r in group):
            by = {r.name: r for r in roles}
            words = " or ".join(QUANTITIES[by[r].quantities[0]].word for r in group)
            flags = " or ".join(by[r].flag for r in group)
            msg = (
                f"{table.path}: no {words} column found; the columns are "
                f"{section.names()}; name it with {flags} NAME"
            )
            raise DataFileError(msg)
    return out


def _quantity_of(table, col: Column, role: Role) -> str:
    """What a given column holds: by its name, else by its unit, else the only
    candidate."""
    for q in role.quantities:
        if QUANTITIES[q].matches(col.key):
            return q
    if len(role.quantities) == 1:
        return role.quantities[0]
    from ..quantities import dimension_of

    dim = dimension_of(col.unit) if col.unit else None
    by_unit = [q for q in role.quantities if QUANTITIES[q].dim == dim]
    if len(set(by_unit)) == 1 or (by_unit and dim != "stress"):
        return by_unit[0]
    words = " or a ".join(QUANTITIES[q].word for q in reversed(role.quantities))
    msg = f"{table.path}: cannot tell whether column {col.header!r} is a {words}"
    raise DataFileError(f"{msg}; {role.hint}" if role.hint else msg)


@dataclasses.dataclass
class Selection:
    """One curve's rows and columns, values in SI, and the rows dropped so far."""

    table: Table
    name: str
    section: Section
    single: bool
    idx: np.ndarray
    columns: dict[str, Column]
    quantity: dict[str, str]
    values: dict[str, np.ndarray]
    units: dict[str, str]
    assumed: dict[str, bool]
    dropped: list[tuple[int, str]]
    step: _steps.Step | None = None
    rows_read: int = 0
    notes: list[str] = dataclasses.field(default_factory=list)

    def line(self, n: int) -> int:
        """The file line of the n-th kept row."""
        return int(self.section.lines[self.idx[n]])

    def where(self, n: int) -> str:
        """The file and the place of kept row `n`, for a message."""
        return f"{self.table.path} {self.section.at(self.line(n))}"

    def cell(self, n: int, role: str):
        """The n-th kept row's cell of `role` as written (a float from a sheet or
        a numeric block: shown as ``%g``)."""
        c = self.section.rows[int(self.idx[n])][self.columns[role].index]
        return f"{c:g}" if isinstance(c, float) else c

    def drop(self, positions: ArrayLike, reason: str) -> None:
        """Drop the kept rows at `positions`, recording `reason` for each."""
        gone = np.unique(np.asarray(positions, dtype=np.int64))
        if not gone.size:
            return
        lines = self.section.lines[self.idx[gone]].tolist()
        self.dropped += [(n, reason) for n in lines]
        keep = np.ones(len(self.idx), bool)
        keep[gone] = False
        self.idx = self.idx[keep]
        self.values = {k: v[keep] for k, v in self.values.items()}

    def record(self, roles: Sequence[str]) -> dict:
        """The fields every data object shares, for `roles` in order."""
        dropped = sorted(self.dropped)
        present = [r for r in roles if r in self.columns]
        st = self.step
        return {
            "sample": None if self.single else self.name,
            "path": self.table.path,
            "columns": tuple(self.columns[r].header for r in present),
            "units": tuple(self.units[r] for r in present),
            "assumed_units": tuple(
                self.quantity[r] for r in present if self.assumed[r]
            ),
            "lines": tuple(self.section.lines[self.idx].tolist()),
            "dropped_lines": tuple(n for n, _ in dropped),
            "drop_reasons": tuple(r for _, r in dropped),
            "step": st.name if st is not None and st.titled else None,
            "step_index": st.index if st is not None else None,
            "rows_read": self.rows_read,
            "parameters": self.section.parameters,
            "notes": tuple(self.notes) + self.section.notes,
            "vendor": self.table.vendor,
        }


def usable(
    table: Table,
    roles: Sequence[Role],
    given: Mapping[str, str | int | None],
    one_of: Sequence[Sequence[str]] = (),
):
    """A predicate: whether a section holds the reader's required columns."""

    def ok(section: Section) -> bool:
        """Whether `section` holds the roles' columns."""
        try:
            _resolve(table, section, roles, given, one_of)
        except DataFileError:
            return False
        return True

    return ok


def open_curve(
    path: str | os.PathLike[str],
    roles: Sequence[Role],
    columns: Mapping[str, str | int] | None = None,
    *,
    one_of: Sequence[Sequence[str]] = (),
    decimal: str | None = None,
    **options,
):
    """:func:`select` on the file at `path`, with the columns given as a dict.

    Args:
        columns: {role name: column name or 1-based number}; default: detected
        decimal, one_of, options: as for :func:`select` and :func:`find`

    Raises:
        DataFileError: for a role the reader does not have, or as :func:`select`
    """
    names = [r.name for r in roles]
    unknown = sorted(set(columns or ()) - set(names))
    if unknown:
        msg = f"columns={unknown}: this reader's columns are {', '.join(names)}"
        raise DataFileError(msg)
    table = read_table(path, decimal=decimal)
    return select(table, roles, dict(columns or {}), one_of=one_of, **options)


def find(
    table: Table,
    roles: Sequence[Role],
    given: Mapping[str, str | int | None],
    *,
    sample_column: str | int | None = None,
    keys: Callable[[Section], Sequence[Column | None]] | None = None,
    one_of: Sequence[Sequence[str]] = (),
    step: int | str | None = None,
    kind: str | None = None,
    sample: str | int | None = None,
    many: bool = False,
):
    """The curves of `table` that hold the `roles` columns:
    [(id, section, rows, step)].

    Args:
        table: the parsed file (:func:`~epply_pde.datafiles.read_table`)
        roles: the reader's :class:`Role` s
        given: {role name: column name or 1-based number, or None}
        sample_column: the column that tells curves apart (default: detected)
        keys: section -> further columns that split curves (see `curves_of`)
        one_of: groups of optional roles of which one must be there
        step: the step to read (1-based number or name); default: the steps that
            hold the columns, those of `kind` first when there are several
        kind: the reader's data kind ("flow_curve", "saos", ...)
        sample: the curve asked for (several steps are then allowed)
        many: the reader reads every curve (the probe): several steps are allowed

    Raises:
        DataFileError: when no step holds them, naming the columns there are;
            when several steps of the kind do and neither `step` nor `sample` says
            which (its ``choices`` list them, one line each)
    """
    all_steps = _steps.table_steps(table)
    ok = usable(table, roles, given, one_of)
    if step is not None:
        chosen = [_steps.choose_step(table, all_steps, step)]
        if not ok(chosen[0].section):
            st = chosen[0]
            _resolve(table, st.section, roles, given, one_of)  # raises
    else:
        chosen = [st for st in all_steps if ok(st.section)]
        if sample is None:
            chosen = prefer_kind(table, chosen, kind)
        if len(chosen) > 1 and sample is None and not many:
            _several(table, chosen, kind)
    found = curves_of(table, chosen, sample_column, keys)
    if not found:
        largest = max(table.sections, key=lambda s: len(s.rows))
        _resolve(table, largest, roles, given, one_of)  # raises, naming the columns
        words = " and a ".join(r.name for r in roles if r.required)
        raise DataFileError(f"{table.path}: no section holds both a {words}")
    return found


def prefer_kind(
    table: Table, chosen: list, kind: str | None, loose: bool = False
) -> list:
    """Of several steps that hold a reader's columns, those of its kind (a TRIOS
    amplitude sweep has a shear-rate and a stress column too, but it is not a
    flow curve); if there are none, or with `loose`, those of no kind the columns
    tell as well; if there are none of those either, all of them."""
    if len(chosen) < 2 or kind is None:
        return chosen
    kinds = [_steps.describe(table, st).kind for st in chosen]
    exact = [st for st, k in zip(chosen, kinds) if k == kind]
    if exact and not loose:
        return exact
    return [st for st, k in zip(chosen, kinds) if k in (kind, "unknown")] or chosen


def _several(table: Table, chosen, kind) -> None:
    """Refuse a choice between several steps, listing them."""
    word = _steps.WORDS.get(kind, "usable") if kind else "usable"
    names = ", ".join(f"{st.index} {st.name!r}" for st in chosen[:3])
    more = ", ..." if len(chosen) > 3 else ""
    msg = (
        f"{table.path} holds {len(chosen)} {word} steps ({names}{more}); choose one "
        f"with --step N or NAME (step=N); `epply inspect {table.path}` lists them"
    )
    raise DataFileError(msg, _steps.choice_lines(table, chosen))


def select(
    table: Table,
    roles: Sequence[Role],
    given: Mapping[str, str | int | None],
    *,
    sample: str | int | None = None,
    one_of: Sequence[Sequence[str]] = (),
    **options,
):
    """Choose one curve of `table` (`step`, `sample`) and read its `roles`
    columns; the other options are those of :func:`find`."""
    found = find(table, roles, given, one_of=one_of, sample=sample, **options)
    entry = choose(table, found, sample)
    single = len(found) == 1 and entry[0] == "all" and entry[1].title is None
    sel = take(table, entry, roles, given, single, one_of)
    kind = options.get("kind")
    if kind is not None and options.get("step") is not None:
        _check_kind(table, entry[3], kind, sel)
    return sel


def _check_kind(table: Table, st, kind: str, sel: Selection) -> None:
    """A step asked for by number or name that is not of the reader's kind: an
    amplitude or time sweep read as a frequency sweep is refused; another kind is
    read as asked, with a note."""
    info = _steps.describe(table, st)
    if info.kind == kind or info.kind == "unknown":
        return
    what = f"step {st.index} ({st.name!r}) is {_steps.a(info.kind)} ({info.why})"
    if kind == "saos" and info.kind in ("amplitude_sweep", "time_sweep"):
        msg = f"{table.path}: {what}: {_steps.NOT_FITTED[info.kind]}"
        raise DataFileError(msg)
    sel.notes.append(f"{what}; read as {_steps.a(kind)}, as asked")


def take(
    table: Table,
    entry: tuple,
    roles: Sequence[Role],
    given: Mapping[str, str | int | None],
    single: bool = False,
    one_of: Sequence[Sequence[str]] = (),
) -> Selection:
    """Read the `roles` columns of one curve ``(id, section, rows, step)`` in SI,
    dropping (and recording) the rows whose required cells are empty.

    Raises:
        DataFileError: for a section with a malformed row, the same column in two
            roles, a used cell that is not a finite number
    """
    name, section, idx, step = entry
    if section.problem:
        raise DataFileError(f"{table.path} {section.problem}")
    cols = _resolve(table, section, roles, given, one_of)
    names = list(cols)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            if cols[a][0].index == cols[b][0].index:
                msg = (
                    f"{table.path}: the {a} and {b} columns are the same "
                    f"({cols[a][0].header!r})"
                )
                raise DataFileError(msg)
    skipped = step.skipped if step is not None else section.skipped
    dropped = list(skipped)
    idx = np.asarray(idx, dtype=np.int64)
    required = [r.name for r in roles if r.required and r.name in cols]
    required += [r for g in one_of for r in g if r in cols]
    raw = {
        r: section.rows.numbers(c.index, idx, section.number)
        for r, (c, _) in cols.items()
    }
    empty = np.zeros(idx.size, bool)
    for r in required:
        empty |= raw[r][1] == 1
    for k in np.flatnonzero(empty):
        words = " and ".join(
            QUANTITIES[cols[r][1]].word for r in required if raw[r][1][k] == 1
        )
        dropped.append((int(section.lines[idx[k]]), f"no {words} (empty cell)"))
    keep = ~empty
    if not keep.any():
        headers = " and ".join(repr(cols[r][0].header) for r in required)
        raise DataFileError(f"{table.path}: the columns {headers} hold no values")
    vals, units, assumed = {}, {}, {}
    for r, (col, q) in cols.items():
        v, state = raw[r][0][keep], raw[r][1][keep]
        mask = None if r in required else state != 1
        vals[r], units[r], assumed[r] = values(
            table, section, idx[keep], col, q, v, state, mask
        )
    return Selection(
        table, name, section, single, idx[keep],
        {r: c for r, (c, _) in cols.items()}, {r: q for r, (_, q) in cols.items()},
        vals, units, assumed, dropped, step, int(idx.size + len(skipped)),
    )  # fmt: skip


def drop_nonpositive(
    sel: Selection, role: str, why: str, *, fix: str = "", sign: float = 1.0
) -> None:
    """Drop the rows whose `role` value is not positive (times `sign`) when they
    are few (at most :data:`FEW` of the rows, or one run at an end of the curve
    that is at most half of it; :data:`MIN_KEPT` left; a note says so); refuse
    more, naming the first line and `why`.

    Args:
        why: why the kind needs them positive (the reason recorded per row)
        fix: the fix named when refusing
        sign: -1 where the kind needs them negative (a creep under a negative
            stress)
    """
    v = sel.values[role]
    bad = np.flatnonzero(~(sign * v > 0))
    if not bad.size:
        return
    word = QUANTITIES[sel.quantity.get(role, role)].word
    n = len(v)
    if sign < 0:
        word = f"{word} (under a negative load)"
    end = _at_an_end(bad, n)
    if n - bad.size >= MIN_KEPT and (
        bad.size <= FEW * n or (end and 2 * bad.size <= n)
    ):
        sel.drop(
            bad, f"{word} {{}} is not {'positive' if sign > 0 else 'negative'}: {why}"
        )
        _fill_values(sel, [_shown(sel, role, x) for x in v[bad]])
        where = f", {end} of the step" if end else ""
        sel.notes.append(
            f"{bad.size} of {n} rows with a non-positive {word} dropped{where} ({why})"
        )
        return
    k = bad[0]
    col = sel.columns.get(role)
    cell = _shown(sel, role, v[k])
    header = f"column {col.header!r}" if col is not None else "computed"
    msg = (
        f"{sel.where(k)}: {word} {cell} ({header}) is not positive ({bad.size} "
        f"such rows of {n}); {fix or why}"
    )
    raise DataFileError(msg)


def _at_an_end(bad: np.ndarray, n: int) -> str:
    """'at the start' or 'at the end' if the rows `bad` are one run at an end of
    the curve (the lowest rates of a sweep, below the instrument's resolution),
    else ''."""
    if bad.size == 0 or bad[-1] - bad[0] != bad.size - 1:
        return ""
    return "at the start" if bad[0] == 0 else ("at the end" if bad[-1] == n - 1 else "")


def _fill_values(sel: Selection, shown: list[str]) -> None:
    """Put each dropped row's value into its reason (the last len(shown))."""
    tail = sel.dropped[-len(shown) :]
    sel.dropped[-len(shown) :] = [(n, r.format(v)) for (n, r), v in zip(tail, shown)]


def _shown(sel: Selection, role: str, value: float) -> str:
    """A value for a message, in the column's unit (the same words on the fast
    and the careful path: ``-0.0011696 MPa``)."""
    if role not in sel.columns:
        return f"{value:g}"
    unit = sel.units.get(role) or ""
    return f"{value / _factor(sel, role):g} {unit}".strip()


def _factor(sel: Selection, role: str) -> float:
    from .columns import unit_factor

    return unit_factor(sel.table, sel.columns[role], sel.quantity[role])[0]


def check_increasing(sel: Selection, role: str = "time", strict: bool = True) -> None:
    """Refuse times that do not increase (strictly), naming the line."""
    t = sel.values[role]
    bad = np.nonzero(np.diff(t) <= 0 if strict else np.diff(t) < 0)[0]
    if bad.size:
        n = bad[0] + 1
        msg = (
            f"{sel.where(n)}: time {t[n]:g} s is not after the previous "
            f"{t[n - 1]:g} s; times must increase strictly (sort the rows or delete "
            "duplicates)"
        )
        raise DataFileError(msg)


def drop_start(sel: Selection, reason: str) -> None:
    """The row at t = 0 that opens a step (the step, load or start itself) is
    not a reading: drop it, saying so."""
    t = sel.values["time"]
    if len(t) > 1 and t[0] == 0:
        sel.drop([0], reason)


def stated(
    sel: Selection, value: float | str | None, role: str, dim: str, what: str, arg: str
) -> tuple[float, str]:
    """The protocol's constant (a start-up rate, a creep stress): `value` as given
    (a number in SI or a string with its unit), else the step's parameter line,
    else the `role` column if it is held (:func:`~.steps.held`).

    Returns:
        (value in SI, where it came from: "stated", "step parameter 'Stress'" or
        "column 'Shear rate'")

    Raises:
        DataFileError: for no value and no such column, a column that is not
            held, or a value that is not a finite non-zero number
    """
    from ..quantities import QuantityError, parse_quantity

    path = sel.table.path
    params = _steps.stated_parameters(sel.step) if sel.step is not None else {}
    if value is not None:
        try:
            v = parse_quantity(value, dim, f"{path}: {arg}")
        except QuantityError as err:
            raise DataFileError(str(err)) from None
        source = "stated"
    elif role in params:
        v, source = params[role]
    elif role in sel.columns:
        col = sel.values[role]
        col = col[np.isfinite(col)]
        h = _steps.held(col)
        if h is None:
            lo, hi = (np.min(col), np.max(col)) if col.size else (np.nan, np.nan)
            msg = (
                f"{path}: column {sel.columns[role].header!r} varies ({lo:g} to "
                f"{hi:g} {sel.units[role]}); give the {what} with {arg}=VALUE"
            )
            raise DataFileError(msg)
        v, source = h, f"column {sel.columns[role].header!r}"
    else:
        msg = f"{path}: the file states no {what}; give it with {arg}=VALUE"
        raise DataFileError(msg)
    if not (np.isfinite(v) and v != 0):
        msg = f"{path}: {arg}={value!r} must be a finite non-zero {what}"
        raise DataFileError(msg)
    return v, source

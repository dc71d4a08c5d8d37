"""The steps of a file and the data kind of each, told from its columns.

A *step* is one test of an export: a TRIOS ``[step]`` block, a RheoCompass result
and interval, an rSpace action (the runs of equal ``Action Name``), a sheet, or a
block of its own header in any table. :func:`steps` lists them; every reader takes
``step=`` (a 1-based number or a name) to choose one.

The kind comes from the columns and how their values move over the step
(``held``: at least 80 % of the rows within 5 % of their median):

==================  =======================================================
kind                columns
==================  =======================================================
``saos``            frequency (varying) with G' and G''
``amplitude_sweep`` G' and G'' at a held frequency, the strain amplitude
                    varying (recognised, not fitted)
``time_sweep``      G' and G'' at a held frequency and amplitude (not fitted)
``relaxation``      time and a relaxation modulus G(t); or time and stress at
                    a held strain, without a held shear rate
``startup``         time and stress at a held non-zero shear rate
``creep``           time and strain (or compliance J) at a held stress, or
                    time and compliance without a stress column
``flow_curve``      shear rate (varying, of one sign) and stress
``unknown``         none of these
==================  =======================================================

The held stress of a creep step and the held rate of a start-up step come from
the step's parameter lines (``Stress<TAB>12 Pa``) or else from a held column;
:attr:`StepInfo.held` says which.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .columns import find_column, unit_factor
from .names import ACTION_NAMES, QUANTITIES, normalise
from .table import DataFileError, Section, Table, guarded

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os

FIT_KINDS = ("flow_curve", "saos", "relaxation", "startup", "creep")
"""The kinds `epply fit` fits (its commands: flow-curve, saos, relaxation, ...)."""

WORDS = {
    "flow_curve": "flow curve",
    "saos": "frequency sweep (SAOS)",
    "relaxation": "stress relaxation",
    "startup": "start-up of shear",
    "creep": "creep",
    "amplitude_sweep": "amplitude sweep",
    "time_sweep": "time sweep",
    "probe": "residual stress probe",
    "unknown": "unknown",
}


def a(kind: str) -> str:
    """The kind's words with their article: 'an amplitude sweep'."""
    word = WORDS[kind]
    return f"{'an' if word[0] in 'aeiou' else 'a'} {word}"


NOT_FITTED = {
    "amplitude_sweep": "an amplitude sweep is not fitted: EP-PLY's SAOS fit needs a "
    "frequency sweep in the linear regime",
    "time_sweep": "a time sweep is not fitted (it follows the state, not the model's "
    "response to a protocol)",
    "unknown": "no fittable kind in its columns",
}
#: a column is held when this share of its rows is within HELD_RTOL of the median
HELD_SHARE = 0.8
HELD_RTOL = 0.05


@dataclasses.dataclass(frozen=True)
class Step:
    """One step: a section's rows (all of them, or one action's run)."""

    index: int
    name: str
    section: Section
    idx: np.ndarray
    skipped: tuple[tuple[int, str], ...]
    titled: bool


@dataclasses.dataclass(frozen=True)
class StepInfo:
    """What :func:`steps` says of one step.

    Args:
        index: its 1-based number in the file (``step=index``)
        name: its name (TRIOS step name, RheoCompass test / result / interval,
            rSpace action, sheet) or "step N"
        kind: the data kind detected (see the module table)
        why: how the kind was told, in words ("shear rate held at 1000 1/s")
        columns: ``(header, unit as written or None)`` of every column
        rows: the rows read in the step (data rows and dropped lines)
        dropped: the lines not read as data (invalid points, lines without numbers)
        lines: the first and last line (or sheet row) of its rows
        parameters: ``(name, value as written)`` of its parameter lines
        held: ``(quantity, value in SI, source)`` of its held quantities
            ("stress", "rate", "strain", "frequency")
    """

    index: int
    name: str
    kind: str
    why: str
    columns: tuple[tuple[str, str | None], ...]
    rows: int
    dropped: int
    lines: tuple[int, int]
    parameters: tuple[tuple[str, str], ...]
    held: tuple[tuple[str, float, str], ...]

    @property
    def fittable(self) -> bool:
        """bool: whether `epply fit` fits this kind."""
        return self.kind in FIT_KINDS

    def held_value(self, quantity: str) -> float | None:
        """The held value [SI] of "stress", "rate", "strain" or "frequency"."""
        return next((v for q, v, _ in self.held if q == quantity), None)


# ------------------------------------------------------------------ the steps


def _action_column(section: Section):
    return next((c for c in section.columns if c.key in ACTION_NAMES), None)


def _runs(section: Section, col) -> list[tuple[str, np.ndarray]]:
    """Consecutive runs of equal action names: [(name, row indices)]."""
    names = [str(section.rows[k][col.index]) for k in range(len(section.rows))]
    out, start = [], 0
    for k in range(1, len(names) + 1):
        if k == len(names) or names[k] != names[start]:
            out.append((names[start] or "(no action name)", np.arange(start, k)))
            start = k
    return out


def table_steps(table: Table) -> list[Step]:
    """The steps of a parsed file, in file order."""
    out: list[Step] = []
    for n, s in enumerate(table.sections, 1):
        col = _action_column(s)
        runs = _runs(s, col) if col is not None and len(s.rows) else []
        if len(runs) <= 1:
            name = s.title or (runs[0][0] if runs else f"section {n}")
            idx = np.arange(len(s.rows))
            out.append(
                Step(len(out) + 1, name, s, idx, s.skipped, bool(s.title or runs))
            )
            continue
        seen: dict[str, int] = {}
        firsts = [int(s.lines[idx[0]]) for _, idx in runs]
        for r, (name, idx) in enumerate(runs):
            seen[name] = seen.get(name, 0) + 1
            label = name if seen[name] == 1 else f"{name} ({seen[name]})"
            hi = firsts[r + 1] if r + 1 < len(runs) else np.inf
            lo = firsts[r] if r else -np.inf
            skipped = tuple(x for x in s.skipped if lo <= x[0] < hi)
            out.append(Step(len(out) + 1, label, s, idx, skipped, True))
    if sum(st.titled for st in out) == 0 and len(out) > 1:
        out = [dataclasses.replace(st, name=f"section {st.index}") for st in out]
    return out


def choose_step(table: Table, steps: list[Step], step: int | str) -> Step:
    """The step that `step` names: its 1-based number or its name.

    Raises:
        DataFileError: naming the steps there are
    """
    s = str(step).strip()
    if s.isdigit() and not any(st.name == s for st in steps):
        k = int(s)
        if 1 <= k <= len(steps):
            return steps[k - 1]
        msg = (
            f"{table.path}: --step {k}: the file has {len(steps)} "
            f"step{'s' * (len(steps) != 1)} (1 to {len(steps)}); "
            f"`epply inspect {table.path}` lists them"
        )
        raise DataFileError(msg, choice_lines(table, steps))
    hit = [st for st in steps if st.name == s]
    hit = hit or [st for st in steps if normalise(st.name) == normalise(s)]
    # TRIOS numbers its step names ("Frequency sweep - 2"): the name without it
    hit = hit or [st for st in steps if normalise(_unnumbered(st.name)) == normalise(s)]
    if len(hit) == 1:
        return hit[0]
    what = "no step" if not hit else f"{len(hit)} steps named"
    msg = (
        f"{table.path}: --step {s!r}: {what} {s!r}; give a step number (1 to "
        f"{len(steps)}) or one of the names `epply inspect {table.path}` lists"
    )
    raise DataFileError(msg, choice_lines(table, steps))


def _unnumbered(name: str) -> str:
    """A step name without the " - N" that TRIOS appends to it."""
    head, sep, tail = name.rpartition(" - ")
    return head if sep and tail.strip().isdigit() else name


def choice_lines(table: Table, steps: list[Step]) -> list[str]:
    """One line per step, for a command to print under its error."""
    out = []
    for st in steps:
        info = describe(table, st)
        out.append(f"  --step {st.index}: {st.name!r}, {WORDS[info.kind]}, "
                   f"{info.rows} rows")  # fmt: skip
    return out


# ------------------------------------------------------------------ kinds


@dataclasses.dataclass
class _Columns:
    """The columns of a step by quantity, with their values in SI."""

    table: Table
    step: Step
    found: dict
    values: dict

    def has(self, q: str) -> bool:
        """Whether the step has a column of `q` with a number in it."""
        return q in self.values and np.isfinite(self.values[q]).any()

    def held(self, q: str):
        """(value, source) if quantity `q` is held over the step, else None."""
        if not self.has(q):
            return None
        v = held(self.values[q])
        return None if v is None else (v, f"column {self.found[q].header!r}")

    def varies(self, q: str) -> bool:
        """Whether the step has a column of `q` that is not held."""
        return self.has(q) and self.held(q) is None


def held(values: np.ndarray) -> float | None:
    """The held value of a column: the median of the rows within
    :data:`HELD_RTOL` of the median, if they are :data:`HELD_SHARE` of the rows
    (the first rows of a step while the instrument reaches its set point, and a
    reading at t = 0, may stray); None if the column varies or is 0."""
    v = values[np.isfinite(values)]
    if v.size == 0:
        return None
    m = float(np.median(v))
    near = np.abs(v - m) <= HELD_RTOL * abs(m)
    if m == 0 or near.mean() < HELD_SHARE:
        return None
    return float(np.median(v[near]))


_DETECT = ("omega", "freq", "storage", "loss", "rate", "stress", "time", "strain",
           "amplitude", "compliance", "modulus")  # fmt: skip


def _columns_of(table: Table, step: Step) -> _Columns:
    s = step.section
    found, values = {}, {}
    for q in _DETECT:
        try:
            col = find_column(table, s, q, None, "")
            if col is None:
                continue
            factor = unit_factor(table, col, q)[0]
        except DataFileError:
            continue
        v, state = s.rows.numbers(col.index, step.idx, s.number)
        found[q], values[q] = col, np.where(state == 0, v * factor, np.nan)
    return _Columns(table, step, found, values)


def _specific_modulus(c: _Columns) -> bool:
    col = c.found.get("modulus")
    return col is not None and col.key in QUANTITIES["modulus"].names[0]


def _oscillation(c: _Columns) -> tuple[str, str] | None:
    if not (c.has("storage") and c.has("loss")):
        return None
    freq = "omega" if c.has("omega") else ("freq" if c.has("freq") else None)
    amp = "amplitude" if c.has("amplitude") else ("strain" if c.has("strain") else None)
    if freq and c.varies(freq):
        return "saos", f"{c.found[freq].label} varies, with G' and G''"
    if amp and c.varies(amp):
        return "amplitude_sweep", f"{c.found[amp].label} varies at a held frequency"
    return "time_sweep", "G' and G'' at a held frequency and amplitude"


def detect(c: _Columns, held_params: dict) -> tuple[str, str]:
    """(kind, why) of a step's columns; `held_params` are its stated parameters
    {quantity: (value, source)}."""
    osc = _oscillation(c)
    if osc is not None:
        return osc
    time = c.has("time")
    if time and _specific_modulus(c):
        return "relaxation", f"time and {c.found['modulus'].label}"
    rate = held_params.get("rate") or c.held("rate")
    if time and c.has("stress") and rate and rate[0] != 0:
        return "startup", f"time and stress at a held shear rate ({rate[1]})"
    stress = held_params.get("stress") or c.held("stress")
    if time and (c.has("strain") or c.has("compliance")) and stress:
        return "creep", f"time and strain at a held stress ({stress[1]})"
    if time and c.has("compliance") and "stress" not in c.found:
        return "creep", f"time and {c.found['compliance'].label} (compliance J)"
    strain = c.held("strain")
    if time and c.has("stress") and strain and not (rate and rate[0]):
        return "relaxation", f"time and stress at a held strain ({strain[1]})"
    if (
        c.has("rate") and c.has("stress") and _one_sign_span(c.values["rate"])
        and _one_sign_span(c.values["stress"])
    ):  # fmt: skip
        return "flow_curve", "shear rate and stress vary, of one sign"
    return "unknown", "no fittable kind in its columns"


def _one_sign_span(values: np.ndarray, share: float = 0.6) -> bool:
    """Mostly of one sign (`share` of the rows; the lowest rates of a flow curve
    may read below the instrument's resolution), and varying."""
    r = values[np.isfinite(values) & (values != 0)]
    if r.size < 2:
        return False
    main = r[np.sign(r) == np.sign(np.median(r))]
    a = np.abs(main)
    return main.size >= share * r.size and a.max() > (1 + HELD_RTOL) * a.min()


def stated_parameters(step: Step) -> dict:
    """{quantity: (value in SI, source)} of the step's parameter lines that name
    a stress, a shear rate, a strain or a frequency with their unit."""
    from ..quantities import QuantityError, parse_quantity

    out = {}
    dims = {
        "stress": "stress",
        "rate": "rate",
        "strain": "strain",
        "omega": "frequency",
    }
    for name, value in step.section.parameters:
        key = normalise(name)
        for q, dim in dims.items():
            if q in out or not QUANTITIES[q].matches(key):
                continue
            text = value.replace(",", ".") if step.section.decimal == "," else value
            try:
                out[q] = (parse_quantity(text, dim, name), f"step parameter {name!r}")
            except QuantityError:
                continue
    return out


def describe(table: Table, step: Step) -> StepInfo:
    """The :class:`StepInfo` of one step."""
    c = _columns_of(table, step)
    params = stated_parameters(step)
    kind, why = detect(c, params)
    held_out: list[tuple[str, float, str]] = []
    for q, word in (("stress", "stress"), ("rate", "rate"), ("strain", "strain"),
                    ("omega", "frequency"), ("freq", "frequency")):  # fmt: skip
        h = params.get(q) or c.held(q)
        if h is not None and word not in [x[0] for x in held_out]:
            held_out.append((word, float(h[0]), h[1]))
    s = step.section
    lines = s.lines[step.idx] if len(step.idx) else np.zeros(0, dtype=np.int64)
    span = [int(lines.min()), int(lines.max())] if lines.size else [0, 0]
    for no, _ in step.skipped:
        span = [min(span[0] or no, no), max(span[1], no)]
    return StepInfo(
        step.index, step.name, kind, why,
        tuple((col.header, col.unit) for col in s.columns),
        int(len(step.idx) + len(step.skipped)), len(step.skipped), (span[0], span[1]),
        s.parameters, tuple(held_out),
    )  # fmt: skip


@guarded
def steps(path: str | os.PathLike[str], decimal: str | None = None) -> list[StepInfo]:
    """The steps of a data file, each with its detected kind, columns, units, row
    counts, parameters and held quantities.

    Args:
        path: the data file
        decimal: the decimal mark, '.' or ',' (default: from the file)

    Raises:
        DataFileError: for a file that cannot be read at all
    """
    from .text import read_table

    table = read_table(path, decimal=decimal)
    return [describe(table, st) for st in table_steps(table)]

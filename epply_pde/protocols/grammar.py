"""One grammar for protocol steps: model units, or physical units with a Scaling.

A step is a short string, or a table of keys (scene files), and parses into the
step objects of :mod:`.steps`; nothing else describes a step. Without a scaling
the numbers are model units::

    "shear at 0.01 until steady"      "shear at -0.01 for 100"
    "hold stress 0 for 1"             "step 0.01"
    "relax for 1e4"                   "oscillate 0.01 at 2 for 10 cycles"

With a :class:`~epply_pde.units.Scaling` every quantity carries its unit, is read
by :func:`epply_pde.quantities.parse_quantity` (SI) and converted to model units
by the scaling, once::

    "shear at 4.5e-4 1/s until steady"   "hold stress 0 Pa for 22 s"
    "step 1 %"     "relax for 2.2e5 s"   "oscillate 1 % at 0.5 rad/s for 10 cycles"

Tables give the same quantities by name (numbers in a table are SI), e.g.
``{kind = "shear", rate = "0.44 1/s", duration = "100 s"}``, or a string as
``{step = "relax for 1e4 s", record = {points = 30}}`` with options.
:func:`describe` and :func:`step_table` go back from a step to physical units.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping

from ..quantities import QuantityError, parse_quantity
from .steps import LOG, Hold, Oscillate, Record, Relax, Shear, Step, StepStrain

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from typing import NoReturn

    from ..units import Scaling

__all__ = [
    "FORMS",
    "KINDS",
    "PHYSICAL_FORMS",
    "StepError",
    "describe",
    "parse_step",
    "step_table",
]


class StepError(ValueError):
    """A step that cannot be read; the message names the value and the fix."""


KINDS: dict[str, type[Step]] = {
    "shear": Shear,
    "hold": Hold,
    "step": StepStrain,
    "relax": Relax,
    "oscillate": Oscillate,
}
#: the options each kind takes besides its quantities (keyword arguments)
OPTIONS = {
    "shear": ("record", "shortcut", "steady_tol"),
    "hold": ("record", "steady_tol"),
    "step": (),
    "relax": ("record",),
    "oscillate": ("record",),
}
RECORD_KEYS = ("spacing", "points", "first", "times")

_Q = r"(\S+(?:\s+\S+)?)"  # a number with an optional unit; the keywords decide
_GRAMMAR = [
    ("shear", re.compile(rf"shear at {_Q} until steady", re.I), ("rate",)),
    ("shear", re.compile(rf"shear at {_Q} for {_Q}", re.I), ("rate", "duration")),
    ("hold", re.compile(rf"hold stress {_Q} for {_Q}", re.I), ("stress", "duration")),
    ("step", re.compile(rf"step {_Q}", re.I), ("strain",)),
    ("relax", re.compile(rf"relax for {_Q}", re.I), ("duration",)),
    (
        "oscillate",
        re.compile(rf"oscillate {_Q} at {_Q} for (\S+) cycles?", re.I),
        ("amplitude", "omega", "cycles"),
    ),
]
FORMS = (
    "shear at RATE until steady",
    "shear at RATE for TIME",
    "hold stress STRESS for TIME",
    "step STRAIN",
    "relax for TIME",
    "oscillate AMPLITUDE at OMEGA for N cycles",
)
PHYSICAL_FORMS = (
    "shear at RATE 1/s until steady",
    "shear at RATE 1/s for TIME s",
    "hold stress STRESS Pa for TIME s",
    "step STRAIN (a fraction, or %)",
    "relax for TIME s",
    "oscillate STRAIN at OMEGA rad/s for N cycles",
)
_UNIT = {"time": "s", "rate": "1/s", "stress": "Pa", "strain": "", "frequency": "rad/s"}


def _fail(where: str, msg: str) -> NoReturn:
    raise StepError(f"{where}: {msg}" if where else msg)


# --------------------------------------------------------------------- reading


def _match(text: str, where: str, physical: bool):
    s = " ".join(text.strip().split())
    for kind, pattern, names in _GRAMMAR:
        m = pattern.fullmatch(s)
        if m:
            raw = dict(zip(names, m.groups()))
            if kind == "shear" and len(names) == 1:
                raw["until_steady"] = True
            return kind, raw
    forms = PHYSICAL_FORMS if physical else FORMS
    word = s.split(" ", 1)[0].lower() if s else ""
    if word not in KINDS:
        _fail(
            where,
            f"unknown step {word!r}; the steps are: {', '.join(KINDS)} "
            f"(the forms are: {'; '.join(forms)})",
        )
    mine = [f for f in forms if f.startswith(word)]
    _fail(where, f"cannot read {text!r}; write it as: {' | '.join(mine)}")


def _number(value, key: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        _fail(where, f"{key} {value!r} must be a number")
    try:
        return float(value)
    except ValueError:
        _fail(where, f"{key} {value!r} is not a number")


def _value(raw, key: str, dim, where: str, scaling) -> float:
    """One quantity: SI (then model units) with a scaling, a bare number without."""
    value = raw[key]
    if dim is None:
        return _number(value, key, where)
    if scaling is None:
        if isinstance(value, str) and not re.fullmatch(r"\s*\S+\s*", value):
            _fail(
                where,
                f"{key} {value!r} has a unit; physical units need a Scaling (a "
                "scene file gives one); in model units write a bare number",
            )
        return _number(value, key, where)
    try:
        return parse_quantity(value, dim, f"{where} {key}".strip())
    except QuantityError as err:
        raise StepError(str(err)) from None


def _check_physical(kind: str, v: dict, where: str) -> None:
    """Ranges of the SI values, with messages in the units the user wrote."""
    for key in ("rate", "stress", "strain", "phase"):
        if key in v and not math.isfinite(v[key]):
            _fail(where, f"{key} {v[key]!r} is not finite; give a finite number")
    if "duration" in v and not (math.isfinite(v["duration"]) and v["duration"] > 0):
        _fail(where, f"duration {v['duration']:g} must be positive")
    if kind == "shear" and v.get("until_steady") and v["rate"] == 0:
        _fail(where, "shear at 0 1/s never reaches a sheared steady state")
    if kind == "oscillate":
        if not (math.isfinite(v["amplitude"]) and v["amplitude"] >= 0):
            _fail(where, f"amplitude {v['amplitude']:g} must be zero or positive")
        if not (math.isfinite(v["omega"]) and v["omega"] > 0):
            _fail(where, f"omega {v['omega']:g} must be positive")
        if "cycles" in v and not (math.isfinite(v["cycles"]) and v["cycles"] > 0):
            _fail(where, f"cycles {v['cycles']:g} must be positive")


def _record(table, where: str, scaling, duration) -> Record:
    if isinstance(table, Record):
        return table
    if not isinstance(table, Mapping):
        _fail(where, f"record must be a table, not {table!r}")
    unknown = [k for k in table if k not in RECORD_KEYS]
    if unknown:
        _fail(
            where,
            f"record: unknown key {unknown[0]!r}; the known keys are: "
            + ", ".join(RECORD_KEYS),
        )
    unit = " s" if scaling is not None else ""
    out = {}
    if "spacing" in table:
        if table["spacing"] not in ("log", "linear"):
            _fail(where, f"record spacing {table['spacing']!r}: use 'log' or 'linear'")
        out["spacing"] = table["spacing"]
    if "points" in table:
        p = table["points"]
        if isinstance(p, bool) or not isinstance(p, int) or p < 1:
            _fail(where, f"record points {p!r} must be a positive integer, e.g. 20")
        out["points"] = p
    if "first" in table:
        first = _value(table, "first", "time", f"{where} record", scaling)
        if not (math.isfinite(first) and first > 0):
            _fail(where, f"record first {first:g}{unit} must be positive")
        out["first"] = first
    if "times" in table:
        times = table["times"]
        if not isinstance(times, list | tuple) or not times:
            _fail(where, "record times must be a non-empty list, e.g. [1, 10, 100]")
        ts = [_value({"times": x}, "times", "time", f"{where} record", scaling)
              for x in times]  # fmt: skip
        for x in ts:
            if not (math.isfinite(x) and x >= 0):
                _fail(where, f"record time {x:g}{unit} must be zero or positive")
        bad = [i for i in range(1, len(ts)) if ts[i] <= ts[i - 1]]
        if bad:
            i = bad[0]
            _fail(
                where,
                f"record times must be strictly increasing; {ts[i]:g}{unit} follows "
                f"{ts[i - 1]:g}{unit} (sort them and drop repeats)",
            )
        if duration is not None and ts[-1] > duration * (1 + 1e-12):
            _fail(
                where,
                f"record time {ts[-1]:g}{unit} lies beyond the step duration "
                f"{duration:g}{unit}; drop it or lengthen the step",
            )
        out["times"] = ts
    if scaling is not None:
        if "first" in out:
            out["first"] = float(scaling.to_model(out["first"], "time"))
        if "times" in out:
            out["times"] = tuple(scaling.to_model(out["times"], "time").tolist())
    try:
        return Record(**out)
    except ValueError as err:
        _fail(where, str(err))


def parse_step(
    spec: str | Mapping[str, object] | Step,
    *,
    scaling: Scaling | None = None,
    where: str = "",
    **options,
) -> Step:
    """Parse one step into a step object (model units).

    Args:
        spec: a string of the grammar, a table (``{"step": "..."}`` with options,
            or ``{"kind": ..., quantities..., options...}``), or a Step (returned
            as is)
        scaling: a :class:`~epply_pde.units.Scaling`: the quantities are physical
            (each with its unit; numbers in tables are SI) and converted with it;
            None: model units (bare numbers)
        where: where the step stands, put before every message (a file, a key)
        **options: the step class's keyword options (``record=Record(...)``,
            ``shortcut=``, ``steady_tol=``), in model units

    Raises:
        StepError: for text that matches no form (the message lists the forms), an
            unknown key, a unit of the wrong dimension, or a value out of range
    """
    if isinstance(spec, Step):
        if options:
            _fail(where, "options can only be given with a step string or table")
        return spec
    physical = scaling is not None
    if isinstance(spec, str):
        kind, raw = _match(spec, where, physical)
        table_options = {}
    elif isinstance(spec, Mapping):
        kind, raw, table_options = _table(spec, where, physical)
    else:
        _fail(where, f"a step must be a string, a table or a Step, not {spec!r}")
    cls = KINDS[kind]
    values = {}
    for key, dim in cls.quantities.items():
        if key in raw:
            values[key] = _value(raw, key, dim, where, scaling)
    if "until_steady" in raw:
        values["until_steady"] = raw["until_steady"]
    _required(kind, values, where, physical)
    if scaling is not None:  # physical
        _check_physical(kind, values, where)
        for key, dim in cls.quantities.items():
            if key in values:
                values[key] = float(scaling.to_model(values[key], dim))
    opts = dict(table_options)
    duration = values.get("duration")
    if "record" in opts:
        dur_si = None
        if duration is not None:
            dur_si = (
                duration if scaling is None else float(scaling.to_si(duration, "time"))
            )
        opts["record"] = _record(opts["record"], where, scaling, dur_si)
    for key in ("shortcut",):
        if key in opts and not isinstance(opts[key], bool):
            _fail(where, f"{key} = {opts[key]!r} must be true or false")
    if "steady_tol" in opts:
        st = opts["steady_tol"]
        if isinstance(st, bool) or not isinstance(st, int | float) or not st > 0:
            _fail(where, f"steady_tol {st!r} must be a positive number, e.g. 1e-9")
    opts.update(options)
    try:
        return cls(**values, **opts)
    except (TypeError, ValueError) as err:
        _fail(where, str(err))


def _table(entry: Mapping, where: str, physical: bool):
    if "step" in entry and "kind" in entry:
        _fail(where, "give either 'step' (a string) or 'kind' (explicit keys)")
    if "step" in entry:
        if not isinstance(entry["step"], str):
            _fail(where, f"step {entry['step']!r} must be a string")
        kind, raw = _match(entry["step"], where, physical)
        known = ("step", *OPTIONS[kind])
    else:
        if "kind" not in entry:
            _fail(
                where,
                "a step table needs 'kind' (one of "
                f"{', '.join(KINDS)}) or 'step' (a string)",
            )
        kind = entry["kind"]
        if kind not in KINDS:
            _fail(
                where, f"unknown step kind {kind!r}; the kinds are: " + ", ".join(KINDS)
            )
        fields = list(KINDS[kind].quantities)
        if kind == "shear":
            fields.append("until_steady")
        known = ("kind", *fields, *OPTIONS[kind])
        raw = {k: entry[k] for k in fields if k in entry}
        if "until_steady" in raw and not isinstance(raw["until_steady"], bool):
            _fail(
                where, f"until_steady = {raw['until_steady']!r} must be true or false"
            )
    unknown = [k for k in entry if k not in known]
    if unknown:
        _fail(
            where, f"unknown key {unknown[0]!r}; the known keys are: {', '.join(known)}"
        )
    options = {k: entry[k] for k in OPTIONS[kind] if k in entry}
    return kind, raw, options


def _required(kind: str, values: dict, where: str, physical: bool) -> None:
    unit = (lambda d: f" {_UNIT[d]}".rstrip()) if physical else (lambda d: "")
    if kind == "shear":
        if "rate" not in values:
            _fail(where, f"a shear step needs a rate, e.g. rate = '0.44{unit('rate')}'")
        if values.get("until_steady", False) == ("duration" in values):
            _fail(where, "give a shear step either a duration or until_steady = true")
        return
    need = {
        "hold": ("stress", "duration"),
        "step": ("strain",),
        "relax": ("duration",),
        "oscillate": ("amplitude", "omega"),
    }[kind]
    for key in need:
        if key not in values:
            dim = KINDS[kind].quantities[key]
            _fail(where, f"a {kind} step needs {key}, e.g. {key} = '1{unit(dim)}'")


# ---------------------------------------------------------------- and back


def step_table(step: Step, scaling: Scaling | None = None) -> dict:
    """The explicit-key table of a step, in SI with a scaling (else model units)."""
    out: dict = {"kind": step.kind}
    for key, dim in type(step).quantities.items():
        value = getattr(step, key)
        if value is None:
            continue
        out[key] = float(scaling.to_si(value, dim)) if scaling and dim else value
    if isinstance(step, Shear) and step.until_steady:
        out["until_steady"] = True
    rec = getattr(step, "record", None)
    fields = dataclasses.fields(step)  # type: ignore[arg-type]  # steps: dataclasses
    default = {f.name: f.default for f in fields}.get("record")
    if isinstance(rec, Record) and rec != default:
        table = {}
        for key in RECORD_KEYS:
            value = getattr(rec, key)
            if value == getattr(LOG, key) and key != "spacing":
                continue
            if key in ("first", "times") and scaling is not None:
                value = scaling.to_si(value, "time")
                value = float(value) if key == "first" else list(map(float, value))
            elif key == "times":
                value = list(value)
            table[key] = value
        out["record"] = table
    for key in ("shortcut", "steady_tol"):
        if getattr(step, key, None) is not None:
            out[key] = getattr(step, key)
    return out


def describe(step: Step, scaling: Scaling | None = None) -> str:
    """A readable description, in physical units with a scaling (the step's
    :meth:`~.steps.Step.describe`)."""
    return step.describe(scaling)

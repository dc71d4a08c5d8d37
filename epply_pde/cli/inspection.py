"""``epply inspect FILE``: the steps of a data file, the kind of each, and the
``epply fit`` command that fits each fittable step, complete as printed."""

from __future__ import annotations

import shlex
import textwrap
from pathlib import Path

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import argparse
    from collections.abc import Sequence

    from ..datafiles.steps import StepInfo
    from ..datafiles.table import Table

COMMANDS = {
    "flow_curve": "flow-curve",
    "saos": "saos",
    "relaxation": "relaxation",
    "startup": "startup",
    "creep": "creep",
}
UNITS = {"stress": "Pa", "rate": "1/s", "strain": "", "frequency": "rad/s"}
# the held quantities worth saying for each kind
RELEVANT = {
    "creep": ("stress",), "startup": ("rate",), "relaxation": ("strain",),
    "saos": ("strain",), "amplitude_sweep": ("frequency",),
    "time_sweep": ("frequency", "strain"), "unknown": ("stress", "rate", "strain"),
}  # fmt: skip


def _held(info) -> str:
    parts = []
    for q, v, src in info.held:
        if q not in RELEVANT.get(info.kind, ()):
            continue
        unit = UNITS.get(q, "")
        parts.append(f"{q} {v:.4g}{' ' + unit if unit else ''} ({src})")
    return "; ".join(parts)


def fit_command(
    path: str,
    info: StepInfo,
    relaxation_kind: str | None = None,
    decimal: str | None = None,
    sample: str | None = None,
):
    """The ``epply fit`` command of one step, and what it still needs (empty if
    it runs as printed).

    Returns:
        (argv list, [missing values]) or None for a kind that is not fitted
    """
    cmd = COMMANDS.get(info.kind)
    if cmd is None:
        return None
    stem = Path(path).stem
    argv = ["epply", "fit", cmd, path, "--step", str(info.index),
            "--json", f"{stem}_step{info.index}_{info.kind}.json"]  # fmt: skip
    if sample is not None:
        argv += ["--sample", sample]
        argv[argv.index("--json") + 1] = f"{stem}_step{info.index}_{_safe(sample)}.json"
    if decimal is not None:
        argv += ["--decimal", decimal]
    missing = []
    if info.kind == "startup" and info.held_value("rate") is None:
        argv += ["--rate", "RATE"]
        missing.append("RATE: the start-up's shear rate [1/s]")
    if info.kind == "creep" and info.held_value("stress") is None:
        argv += ["--stress", "STRESS"]
        missing.append("STRESS: the creep stress [Pa]")
    if info.kind == "relaxation" and relaxation_kind == "stress":
        strain = info.held_value("strain")
        if strain is None:
            argv += ["--step-strain", "STRAIN"]
            missing.append("STRAIN: the step strain (0.01 = 1 %)")
        else:
            argv += ["--step-strain", f"{strain:.6g}"]
    return argv, missing


def _safe(text: str) -> str:
    """A sample id as a file-name part."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in text)[:40]


def _columns(info) -> str:
    cols = ", ".join(
        h for h, _ in info.columns if h and not h.startswith("column ") and h[-1] != ":"
    )
    return textwrap.fill(cols, 96, initial_indent="    columns: ",
                         subsequent_indent="      ")  # fmt: skip


def describe(
    path: str, table: Table, infos: Sequence[StepInfo], decimal: str | None = None
) -> list[str]:
    """The lines ``epply inspect`` prints."""
    from ..datafiles.steps import NOT_FITTED, WORDS

    vendor = f"{table.vendor} export" if table.vendor else "table"
    sep = {"\t": "tab-separated", ";": "';'-separated", ",": "','-separated"}
    layout = sep.get(table.delimiter or "", "columns aligned by spaces")
    if str(path).lower().endswith((".xlsx", ".xlsm")):
        vendor, layout = "workbook", "cells"
    head = (
        f"{path}: {vendor}, {len(infos)} step{'s' * (len(infos) != 1)}; {layout}, "
        f"decimal mark {table.decimal or 'per sheet'!r}"
    )
    out = [head]
    for info in infos:
        first, last = info.lines
        out.append(f"step {info.index}: {info.name!r}: {WORDS[info.kind]}; {info.why}")
        rows = f"    {info.rows} rows (lines {first}-{last})"
        if info.dropped:
            rows += f", {info.dropped} not data (invalid points, lines without numbers)"
        out.append(rows)
        if held := _held(info):
            out.append(f"    held: {held}")
        if info.parameters:
            params = "; ".join(f"{k} = {v}" for k, v in info.parameters)
            out.append(f"    parameters: {params}")
        out.append(_columns(info))
        out += _fit_lines(path, table, info, NOT_FITTED, decimal)
    return out


def _fit_lines(path, table, info, not_fitted, decimal) -> list[str]:
    """The fit command of a step (one per sample when a sample column splits it),
    or why it is not fitted."""
    if info.kind not in COMMANDS:
        return [f"    not fitted: {not_fitted.get(info.kind, 'not a fittable kind')}"]
    kind = _relaxation_kind(table, info) if info.kind == "relaxation" else None
    out = []
    for sample in _samples(table, info):
        argv, missing = fit_command(path, info, kind, decimal, sample)
        line = f"    fit: {shlex.join(argv)}"
        if missing:
            line += f"   (give {'; '.join(missing)}: the file does not state it)"
        out.append(line)
    return out


def _samples(table, info) -> list:
    """[None], or the sample ids of a step that a sample column splits."""
    from ..datafiles.columns import curves_of
    from ..datafiles.steps import table_steps

    found = curves_of(table, [table_steps(table)[info.index - 1]])
    return [f[0] for f in found] if len(found) > 1 else [None]


def _relaxation_kind(table, info) -> str:
    """'modulus' if the step holds G(t), else 'stress'."""
    from ..datafiles.columns import find_column
    from ..datafiles.steps import table_steps

    st = table_steps(table)[info.index - 1]
    return (
        "modulus" if find_column(table, st.section, "modulus", None, "") else "stress"
    )


def cmd_inspect(args: argparse.Namespace) -> int:
    """``epply inspect FILE``: print the steps and their fit commands."""
    from ..datafiles.steps import describe as step_info
    from ..datafiles.steps import table_steps
    from ..datafiles.text import read_table

    table = read_table(args.data, decimal=args.decimal)
    infos = [step_info(table, st) for st in table_steps(table)]
    for line in describe(args.data, table, infos, args.decimal):
        print(line)
    return 0


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    """Register ``epply inspect``."""
    p = subparsers.add_parser(
        "inspect",
        help="list the steps of a data file, their kinds and their fit commands",
    )
    p.add_argument(
        "data", help="data file (CSV, TSV, TRIOS, RheoCompass, rSpace, .xlsx)"
    )
    p.add_argument(
        "--decimal", choices=(".", ","),
        help="the file's decimal mark (default: decided from the file)",
    )  # fmt: skip
    p.set_defaults(func=cmd_inspect)

"""The data side of ``epply fit``: ``--step``, and reading the step a command fits.

Every fit command reads its file through :func:`read` (one line each), so a step
is chosen the same way everywhere: ``--step N`` (1-based) or ``--step NAME``; with
no ``--step``, the one step of the command's kind; with several, the reader's
:class:`~epply_pde.datafiles.DataFileError` lists them (its ``choices``, printed one
line per step under the error by :func:`epply_pde.cli.main`, exit 2).

On ``epply fit relaxation`` and ``epply fit probe`` ``--step`` used to be the step
strain; that is ``--step-strain`` now, and a ``--step`` that can only be a strain
(``0.01``, ``1e-2``, ``0``) is still read as one, with a note.
"""

from __future__ import annotations

import argparse
import math

from .common import note

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os

    from ..datafiles.read import DataRecord

STEP_HELP = (
    "the step of an export to fit: its number (1 = first) or its name, as `epply "
    "inspect FILE` lists them (default: the one step of this kind)"
)


def _strain_like(value: str) -> bool:
    """A --step value that can only be a step strain (not a step number)."""
    v = value.strip()
    try:
        float(v)
    except ValueError:
        return False
    return not v.isdigit() or int(v) == 0


class _StepAction(argparse.Action):
    """``--step``: a step to read; on the commands where it was the step strain,
    a strain-like value is still read as the strain, with a note."""

    def __call__(self, parser, namespace, values, option_string=None):
        dest = getattr(namespace, "step_strain_dest", None)
        if dest and _strain_like(values):
            strain = float(values)
            setattr(namespace, dest, strain)
            if not (math.isfinite(strain) and strain != 0):
                return  # refused by the command, in one line
            note(
                f"--step {values} is the step strain: that is --step-strain now "
                "(--step chooses a step of the file); the old use goes in 0.3"
            )
            return
        setattr(namespace, self.dest, values)


def add_step_option(p: argparse.ArgumentParser) -> None:
    """``--step NAME|N`` (dest ``data_step``) and ``--decimal`` on a command that
    reads a file."""
    p.add_argument(
        "--step", dest="data_step", action=_StepAction, metavar="N|NAME",
        help=STEP_HELP,
    )  # fmt: skip
    p.add_argument(
        "--decimal", choices=(".", ","),
        help="the file's decimal mark (default: decided from the file)",
    )  # fmt: skip


def add_step_strain(p: argparse.ArgumentParser, help: str) -> None:
    """``--step-strain S`` (dest ``step``, where the command reads the strain)."""
    p.add_argument("--step-strain", dest="step", type=float, metavar="S", help=help)
    p.set_defaults(step_strain_dest="step")


def _reader(kind: str):
    from .. import datafiles as df

    return {
        "flow_curve": df.read_flow_curve, "relaxation": df.read_relaxation,
        "saos": df.read_saos, "startup": df.read_startup, "creep": df.read_creep,
        "probe": df.read_probe,
    }[kind]  # fmt: skip


def read(
    data_kind: str,
    args: argparse.Namespace,
    path: str | os.PathLike[str] | None = None,
    /,
    **options,
):
    """The record of `data_kind` from ``args.data`` (or `path`) at ``--step``.

    Args:
        data_kind: "flow_curve", "relaxation", "saos", "startup", "creep" or
            "probe"
        args: the parsed command line (``data``, ``data_step``, ``sample``)
        path: another file than ``args.data`` (a joint fit's curves: no --step)
        options: the reader's other keywords (columns, rate=, stress=, the
            relaxation's kind=, ...)

    Raises:
        DataFileError: as the reader (its ``choices`` list the steps to choose)
    """
    mine = path is None
    step = getattr(args, "data_step", None) if mine else None
    options.setdefault("sample", getattr(args, "sample", None) if mine else None)
    options.setdefault("decimal", getattr(args, "decimal", None) if mine else None)
    return _reader(data_kind)(path or args.data, step=step, **options)


def source(data: DataRecord) -> dict:
    """The step, rows and notes of a record, for the fit's JSON ``data``."""
    out = {
        "step": data.step,
        "step_index": data.step_index,
        "rows_read": data.rows_read,
        "rows_used": len(data.lines),
        "notes": list(data.notes),
        "parameters": {k: v for k, v in data.parameters},
        "vendor": data.vendor,
    }
    if hasattr(data, "measured"):
        out["measured"] = data.measured
    return out

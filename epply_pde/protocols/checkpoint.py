"""Checkpoints of a protocol run: the record so far as a :class:`Result`, and a
run set back to the end of one.

``Protocol.run(on_step=...)`` hands :func:`result_of` after every step (a scene run
saves it); ``Protocol.run(resume=...)`` checks the partial result with
:func:`steps_done` and puts its record back into a fresh run with :func:`restore`,
so the run goes on as if never interrupted.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..trackers import COLUMNS
from .result import Result
from .steps import Step

if TYPE_CHECKING:
    from .runner import Protocol, Run


def result_of(run: Run, protocol: Protocol, wall: float, resumed: int = 0) -> Result:
    """The record of `run` so far as a :class:`Result` (copies: the run goes on).

    Args:
        wall: the wall time so far (s)
        resumed: the number of steps the run was resumed after
    """
    columns = {c: np.array([r[c] for r in run.rows]) for c in COLUMNS}
    columns["step"] = np.array([r["step"] for r in run.rows], int)
    info = {
        "accuracy": run.accuracy.name,
        "rtol": run.accuracy.rtol,
        "cells": run.n,
        "dl": run.lat.dl,
        "widened": list(run.widened),
        "wall_time": wall,
        "solver_steps": run.solver_steps,
        "resumed_from": resumed,
    }
    return Result(
        model=run.model,
        protocol=protocol,
        columns=columns,
        steps=list(run.steps),
        final=run.lat.copy(),
        snapshots=list(run.snapshots),
        kymographs=dict(run.kymographs.stored),
        info=info,
        grid=run.grid,
    )


def steps_done(steps: Sequence[Step], part: Result) -> int:
    """The number of `steps` the partial result `part` completed (ValueError if it
    is of another protocol)."""
    done = len(part.steps)
    labels = [s.label for s in steps[:done]]
    if done > len(steps) or [s.label for s in part.steps] != labels:
        msg = (
            "resume: the partial result is of another protocol ("
            + ", ".join(s.label for s in part.steps)
            + "); run it afresh"
        )
        raise ValueError(msg)
    return done


def restore(run: Run, part: Result) -> None:
    """Put the record of `part` (rows, step records, snapshots, kymographs, grid
    notes, solver steps) into `run`, a run set to its final state."""
    cols = part.columns
    run.rows = [
        {**{c: float(cols[c][i]) for c in COLUMNS}, "step": int(cols["step"][i])}
        for i in range(len(cols["time"]))
    ]
    run.steps = list(part.steps)
    run.snapshots = list(part.snapshots)
    run.kymographs.stored = dict(part.kymographs)
    run.widened = list(part.info.get("widened", []))
    run.solver_steps = part.info.get("solver_steps", 0)


__all__ = ["restore", "result_of", "steps_done"]

"""Sweeps: a scene evaluated over a grid of parameters, through any Executor.

:func:`sweep` takes a scene (file, material name or :class:`~epply_pde.scenes.Scene`)
and a grid, and evaluates every point with :func:`evaluate_point` on a
:class:`concurrent.futures.Executor`: local processes by default, a Dask cluster
with ``dask.distributed.Client(...).get_executor()`` unchanged, or none (serial).
The points run wherever the executor puts them; only the calling process writes
files, so a cluster needs no shared file system.

What is swept. The grid names are

* material parameters, in model units: the well's (``nu``, ``eps``, ``tau``,
  ``width``, ...), ``l0``, ``l_y``, ``modulus``;
* the physical scales: ``tau0`` [s], ``sigma_y`` [Pa] (or ``stress_scale`` [Pa],
  whichever the scene gives), ``strain_scale``;
* for a residual stress probe protocol (conditioning until steady, training at zero
  stress, a step, reading), the probe parameters ``rate`` [1/s], ``t_train`` [s],
  ``step`` [strain, a fraction] and ``t_read`` [s]
  (:meth:`~epply_pde.scenes.Scene.probe_parameters`).

The protocol stays in physical units: sweeping ``tau0`` at a fixed ``t_train`` in
seconds changes the training time in model units, as it would on a rheometer.

What is recorded. The stress during the *last step* of the protocol (the reading
for a probe) at its recorded times, or at `times` [s since the step start]. When
the last step is a relaxation and the well is symmetric, the reading is the exact
survivor sum over the state at the step, :math:`\\sigma(t) = G\\sum_i x_i P_i
e^{-r(x_i)t}\\Delta\\ell`, the same formula the time-stepped reading uses (so the
reading is never time-stepped; ~0.1 s per point). The results form one tidy table,
one row per point and recorded time (``sweep.csv``: ``point``, the parameters,
``time_s``, ``stress_Pa``), and a summary with one row per point
(``summary.csv``: first, largest, smallest and last stress, with their times).
Parameter columns carry their unit in the name (``tau0_s``, ``rate_1/s``).

Restarts. Each finished point is written at once, atomically, to
``<out>/points/<key>.json``, the key being a hash of the point's full scene, the
accuracy settings and the package version; a sweep run again (after Ctrl-C, a
crash, or with a larger grid) skips every point whose file exists and merges all
at the end. Delete ``<out>/points`` to recompute everything.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import hashlib
import itertools
import json
import math
import os
import re
import time as _time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from . import atomic
from .notation import GRID_SYNTAX
from .scenes import Scene, SceneError, load_scene
from .scenes.outputs import FolderLock

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Mapping, Sequence

    from numpy.typing import ArrayLike

    from .accuracy import Accuracy
    from .scenes import Scene

__all__ = [
    "SweepError",
    "SweepResult",
    "dask_executor",
    "evaluate_point",
    "grid_points",
    "parse_grid",
    "sweep",
]

SUMMARY_COLUMNS = (
    "stress_first_Pa",
    "stress_max_Pa",
    "time_at_max_s",
    "stress_min_Pa",
    "time_at_min_s",
    "stress_last_Pa",
)


class SweepError(ValueError):
    """A sweep that cannot run; the message is one line with the fix."""


# ------------------------------------------------------------------------- grid

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _number(text: str, spec: str) -> float:
    try:
        v = float(text)
    except ValueError:
        msg = f"grid {spec!r}: {text!r} is not a number; use {GRID_SYNTAX}"
        raise SweepError(msg) from None
    if not math.isfinite(v):
        msg = f"grid {spec!r}: {text!r} is not finite; give finite numbers"
        raise SweepError(msg)
    return v


def _parse_values(spec: str, body: str) -> np.ndarray:
    if ":" in body:
        parts = body.split(":")
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] != "log"):
            msg = f"grid {spec!r}: a range is start:stop:count[:log]; use {GRID_SYNTAX}"
            raise SweepError(msg)
        start, stop = _number(parts[0], spec), _number(parts[1], spec)
        try:
            count = int(parts[2])
        except ValueError:
            count = 0
        if count < 1 or str(count) != parts[2].strip():
            msg = f"grid {spec!r}: count {parts[2]!r} must be a positive integer"
            raise SweepError(msg)
        if count > MAX_POINTS:
            msg = (
                f"grid {spec!r}: {count} values, more than the limit of {MAX_POINTS} "
                "points a sweep may have; give fewer"
            )
            raise SweepError(msg)
        if len(parts) == 4:
            if start <= 0 or stop <= 0:
                msg = f"grid {spec!r}: log spacing needs positive start and stop"
                raise SweepError(msg)
            return np.geomspace(start, stop, count)
        return np.linspace(start, stop, count)
    items = [s for s in body.split(",")]
    if not body or any(not s.strip() for s in items):
        msg = f"grid {spec!r}: empty value; use {GRID_SYNTAX}"
        raise SweepError(msg)
    return np.array([_number(s.strip(), spec) for s in items])


def parse_grid(specs: Iterable[str] | Mapping[str, ArrayLike]) -> dict[str, np.ndarray]:
    """Read a grid: ``{name: values}`` in the order given.

    Args:
        specs: strings ``"l0=0.3:0.9:7"`` (7 values, linear), ``"eps=1e-3:1e-1:5:log"``
            (geometric) or ``"eps=1e-3,1e-2"`` (a list); or a mapping from names to
            value sequences (or to such strings without ``name=``)

    Raises:
        SweepError: for a malformed spec, repeated names, non-finite or repeated
            values
    """
    items: list[tuple[str, np.ndarray]] = []
    if isinstance(specs, Mapping):
        for name, values in specs.items():
            spec = f"{name}={values}"
            if isinstance(values, str):
                vals = _parse_values(spec, values.strip())
            else:
                vals = np.atleast_1d(np.asarray(values, float))
                if vals.ndim != 1 or vals.size == 0:
                    msg = f"grid {name!r}: give a non-empty list of numbers"
                    raise SweepError(msg)
                if not np.all(np.isfinite(vals)):
                    msg = f"grid {name!r}: values {vals.tolist()} must be finite"
                    raise SweepError(msg)
            items.append((name, vals))
    else:
        if isinstance(specs, str):
            specs = [specs]
        for spec in specs:
            name, sep, body = str(spec).partition("=")
            name = name.strip()
            if not sep or not _NAME.fullmatch(name):
                msg = f"grid {spec!r} must look like {GRID_SYNTAX}"
                raise SweepError(msg)
            items.append((name, _parse_values(spec, body.strip())))
    if not items:
        raise SweepError(f"the grid is empty; give at least one {GRID_SYNTAX}")
    grid: dict[str, np.ndarray] = {}
    for name, vals in items:
        if name in grid:
            msg = f"grid parameter {name!r} is given twice; give each once"
            raise SweepError(msg)
        if len(np.unique(vals)) != len(vals):
            msg = f"grid {name!r}: values {vals.tolist()} repeat; give each once"
            raise SweepError(msg)
        grid[name] = vals
    return grid


def grid_points(
    grid: Mapping[str, Sequence[float] | np.ndarray],
) -> list[dict[str, float]]:
    """All points of the Cartesian product, the first name varying slowest."""
    names = list(grid)
    return [
        dict(zip(names, map(float, combo)))
        for combo in itertools.product(*(grid[n] for n in names))
    ]


# -------------------------------------------------------------------- one point


def _reading_times(scene, times) -> np.ndarray | None:
    """The model times since the last step's start, or None for its own record."""
    if times is None:
        return None
    t = np.asarray(times, float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(t <= 0):
        msg = f"times {np.asarray(times).tolist()} must be positive finite numbers [s]"
        raise SweepError(msg)
    if np.any(np.diff(t) <= 0):
        msg = "times must be strictly increasing [s]; sort them and drop repeats"
        raise SweepError(msg)
    return np.asarray(scene.scaling.time_model(t), float)


def evaluate_point(
    scene: Scene | str | os.PathLike[str],
    params: Mapping[str, float] | None = None,
    *,
    accuracy: str | Accuracy = "fast",
    rtol: float | None = None,
    times: Sequence[float] | np.ndarray | None = None,
):
    """Evaluate one grid point: the stress during the last step of the protocol.

    Runs in a worker: everything it needs comes in the arguments, and it returns
    plain lists (JSON-ready). When the last step is a relaxation of a symmetric
    well, the steps before it are run (:meth:`Protocol.run`) and the reading is
    the exact survivor sum over the state they leave
    (:func:`epply_pde.response.survivor_stress`); otherwise the whole protocol is
    run.

    Args:
        scene: a :class:`~epply_pde.scenes.Scene` (or file, or material name)
        params: ``{name: value}`` applied with :meth:`Scene.replace`
        accuracy, rtol: accuracy of the time-stepped steps (a level name or an
            Accuracy; rtol overrides its step tolerance)
        times: times since the last step's start [s] (default: its record)

    Returns:
        dict with ``time_s``, ``stress_Pa``, ``stress`` (model units) and
        ``wall_time`` [s]
    """
    from .accuracy import resolve
    from .protocols import Protocol, Relax
    from .protocols.runner import initial_lattice
    from .response import survivor_stress

    wall = _time.perf_counter()
    s = load_scene(scene)
    if params:
        s = s.replace(**params)
    acc = resolve(accuracy, rtol=rtol)
    model, sc = s.model, s.scaling
    protocol = s.protocol()
    t_model = _reading_times(s, times)
    last = protocol.steps[-1]
    if isinstance(last, Relax) and model.well.symmetric:
        if t_model is None:
            t_model = last.record.offsets(last.duration)
            t_model = t_model[t_model > 0]
        elif t_model[-1] > last.duration * (1 + 1e-12):
            msg = f"times go beyond the last step ({sc.time_s(last.duration):g} s)"
            raise SweepError(msg)
        grid = protocol.grid_for(model, acc)
        if len(protocol.steps) > 1:
            head = Protocol(protocol.steps[:-1], initial=s.initial)
            lat = head.run(model, grid=grid, accuracy=acc).final
        else:
            lat = initial_lattice(model, s.initial, grid)
        stress = survivor_stress(model, lat.x, lat.P * lat.dl, t_model)
    else:
        res = protocol.run(model, accuracy=acc)
        tab = res.step_table(len(protocol.steps) - 1)
        t, st = tab["step_time"], tab["stress"]
        if t_model is None:
            keep = t > 0 if np.any(t > 0) else slice(None)
            t_model, stress = t[keep], st[keep]
        else:
            stress = np.interp(t_model, t, st)
    return {
        "time_s": sc.time_s(t_model).tolist(),
        "stress_Pa": sc.stress_pa(stress).tolist(),
        "stress": np.asarray(stress, float).tolist(),
        "wall_time": _time.perf_counter() - wall,
    }


# ------------------------------------------------------------------------ sweep


@dataclasses.dataclass
class SweepResult:
    """The outcome of :func:`sweep`.

    Attributes:
        table: the tidy table, one row per point and recorded time: ``point``, the
            parameter columns, ``time_s``, ``stress_Pa``
        summary: one row per point: ``point``, the parameters and
            :data:`SUMMARY_COLUMNS`
        points: the grid points, in order
        columns: parameter name -> column name (with its unit)
        computed, reused: how many points were evaluated now, and how many were
            taken from an earlier, interrupted run
        files: the files written, by role
    """

    table: dict[str, np.ndarray]
    summary: dict[str, np.ndarray]
    points: list[dict[str, float]]
    columns: dict[str, str]
    computed: int
    reused: int
    files: dict


def _column_names(scene, names) -> dict[str, str]:
    units = scene.parameters()
    return {n: f"{n}_{units[n]}" if units[n] else n for n in names}


def _point_key(scene, accuracy, rtol, times) -> str:
    from . import __version__

    blob = json.dumps(
        {
            "scene": scene.fingerprint(),
            "accuracy": accuracy,
            "rtol": rtol,
            "times": None if times is None else [float(t) for t in times],
            "version": __version__,
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _summarise(t, s) -> list[float]:
    i, j = int(np.argmax(s)), int(np.argmin(s))
    return [s[0], s[i], t[i], s[j], t[j], s[-1]]


def sweep(
    scene: Scene | str | os.PathLike[str],
    grid: Iterable[str] | Mapping[str, ArrayLike],
    *,
    out: str | os.PathLike[str] | None = None,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    accuracy: str | None = None,
    rtol: float | None = None,
    times: Sequence[float] | np.ndarray | None = None,
    force: bool = False,
    parquet: bool = False,
    log: Callable[[str], None] | None = None,
) -> SweepResult:
    """Evaluate `scene` at every point of `grid`; merge into one tidy table.

    Args:
        scene: a scene file, material name or :class:`~epply_pde.scenes.Scene`
        grid: see :func:`parse_grid` (strings or a mapping)
        out: a folder for ``sweep.csv``, ``summary.csv``, ``sweep.json`` and the
            per-point files ``points/*.json`` (None: in memory only, no restarts)
        executor: any :class:`concurrent.futures.Executor`, e.g.
            ``dask.distributed.Client(...).get_executor()`` (left running); None: a
            local process pool of `workers` processes, or serial for 1 worker
        workers: the local processes (default: the CPU count, at most the points)
        accuracy, rtol: the accuracy level and step tolerance (default: the
            scene's [run])
        times: the recorded times since the last step's start [s]
        force: overwrite an existing ``sweep.csv`` (finished points are reused)
        parquet: also write ``sweep.parquet`` (needs pyarrow, the parquet extra)
        log: a callable receiving one line per finished point

    Raises:
        SweepError: for a bad grid, an unknown or invalid parameter (checked for
            every point before anything runs), existing outputs, a failed point
        KeyboardInterrupt: the finished points are kept in ``points/``
    """
    from .accuracy import resolve

    base = load_scene(scene)
    grid = parse_grid(grid)
    accuracy = accuracy or base.run_options["accuracy"]
    if rtol is None:
        rtol = base.run_options["rtol"]
    try:
        resolve(accuracy, rtol=rtol)
    except ValueError as err:
        raise SweepError(str(err)) from None
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers={workers!r} must be a positive integer")
    if times is not None:
        _reading_times(base, times)
        times = [float(t) for t in times]
    n_points = math.prod(len(v) for v in grid.values())
    rows = _table_rows(base, times) * n_points
    _check_size(n_points, rows)  # before a single point is built
    points = grid_points(grid)
    _check_names(base, grid)
    scenes = _point_scenes(base, points, times)
    columns = _column_names(base, grid)
    keys = [_point_key(s, accuracy, rtol, times) for s in scenes]
    folder = Path(out) if out is not None else None
    if folder is None:
        return _run(base, grid, scenes, points, keys, columns, None, {}, times,
                    accuracy, rtol, executor, workers, log)  # fmt: skip
    planned = _planned(folder, parquet, force, rows, len(points))
    with FolderLock(folder, "sweep"):
        return _run(base, grid, scenes, points, keys, columns, folder, planned,
                    times, accuracy, rtol, executor, workers, log)  # fmt: skip


def _check_names(base: Scene, grid: dict) -> None:
    """Refuse a swept name that is no parameter of the scene (SweepError listing
    the parameters)."""
    known = base.parameters()
    for name in grid:
        if name not in known:
            hint = ""
            if name in ("rate", "t_train", "step", "t_read"):
                hint = " (a probe parameter: the scene is no residual stress probe)"
            msg = (
                f"cannot sweep {name!r}{hint}; the parameters of scene "
                f"{base.name!r} are: {', '.join(known)}"
            )
            raise SweepError(msg)


def _point_scenes(
    base: Scene, points: list[dict], times: list[float] | None
) -> list[Scene]:
    """The scene of every point, each validated before any runs (SweepError
    naming the point), with the recorded `times` [s] within its last step."""
    scenes = []
    for k, p in enumerate(points):
        try:
            scenes.append(base.replace(**p))
        except SceneError as err:
            msg = f"point {k} ({_describe(p)}): {str(err).split(': ', 1)[-1]}"
            raise SweepError(msg) from None
        last = getattr(scenes[-1].steps[-1], "duration", None)
        last = None if last is None else float(scenes[-1].scaling.time_s(last))
        if times is not None and last is not None and times[-1] > last * (1 + 1e-12):
            msg = (
                f"point {k} ({_describe(p)}): times go beyond the last step "
                f"({last:g} s); drop the later times or lengthen the step"
            )
            raise SweepError(msg)
    return scenes


MAX_POINTS = 10_000
"""The most points a sweep may have (each is a run of ~0.1 s or more, and each is
checked before any runs; more is refused up front)."""
MAX_TABLE_ROWS = 5_000_000
"""The most rows the merged table may have (points x recorded times; it is held
in memory and written as CSV): more is refused up front."""


def _table_rows(scene, times) -> int:
    """Rows a point adds to the tidy table: the times, or its last step's record."""
    from .protocols.long import step_offsets

    if times is not None:
        return len(times)
    offsets = step_offsets(scene.steps[-1])
    return 1 if offsets is None else len(offsets)


def _check_size(points: int, rows: int) -> None:
    if points > MAX_POINTS:
        msg = (
            f"the grid has {points} points, more than the limit of {MAX_POINTS}; "
            "sweep a coarser grid, or split it into several sweeps"
        )
        raise SweepError(msg)
    if rows > MAX_TABLE_ROWS:
        msg = (
            f"the sweep would record {rows} rows (points x times), more than the "
            f"limit of {MAX_TABLE_ROWS}; give fewer --times or a coarser grid"
        )
        raise SweepError(msg)


def _planned(folder: Path, parquet: bool, force: bool, rows: int, points: int):
    """The sweep's files in `folder`, checked before any work: the folder can be
    written, existing outputs only with `force`, room for the table and points."""
    if folder.exists() and not folder.is_dir():
        raise SweepError(f"{folder} is a file; give an output folder")
    planned = {
        "csv": folder / "sweep.csv",
        "summary": folder / "summary.csv",
        "json": folder / "sweep.json",
    }
    if parquet:
        planned["parquet"] = folder / "sweep.parquet"
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            msg = "parquet output needs pyarrow: pip install 'epply-pde[parquet]'"
            raise SweepError(msg) from None
    for path in planned.values():  # OutputExistsError without force
        atomic.check_writable(path, force=force)
    try:
        atomic.check_folder_writable(folder)
        atomic.check_space(folder, rows * 90.0 * (2 if parquet else 1) + points * 4e3)
    except OSError as err:
        raise SweepError(str(err)) from None
    return planned


def _reuse(folder, keys, points, log) -> dict[int, dict]:
    """The points an earlier run finished (``points/<key>.json``); a file that is
    damaged (unreadable, or not the record of its point) is computed again."""
    results: dict[int, dict] = {}
    if folder is None:
        return results
    (folder / "points").mkdir(parents=True, exist_ok=True)
    for k, key in enumerate(keys):
        path = folder / "points" / f"{key}.json"
        if not path.is_file():
            continue
        try:
            res = json.loads(path.read_text())
            _check_point(res, points[k])
        except (OSError, ValueError, TypeError, KeyError) as err:
            if log is not None:
                log(f"  point {k + 1}: {path.name} is damaged ({err}); computed again")
            continue
        results[k] = res
    return results


def _check_point(res, params) -> None:
    """Raise ValueError unless `res` is a finished point's record for `params`."""
    t, s = np.asarray(res["time_s"], float), np.asarray(res["stress_Pa"], float)
    if res["params"] != params or t.ndim != 1 or t.shape != s.shape or not t.size:
        raise ValueError("not the record of this point")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(s))):
        raise ValueError("non-finite values")


def _run(
    base,
    grid,
    scenes,
    points,
    keys,
    columns,
    folder,
    planned,
    times,
    accuracy,
    rtol,
    executor,
    workers,
    log,
) -> SweepResult:
    """Evaluate the points not done before, merge, write (see :func:`sweep`)."""
    results = _reuse(folder, keys, points, log)
    reused = len(results)
    todo = [k for k in range(len(points)) if k not in results]
    if log is not None:
        shape = " x ".join(f"{n} ({len(v)})" for n, v in grid.items())
        log(
            f"sweep of {base.name} over {shape} = {len(points)} points: "
            f"{len(todo)} to compute, {reused} done before"
        )

    start = _time.perf_counter()

    def finished(k: int, res: dict) -> None:
        """Keep point `k`'s result `res`, write it to its file and log a line."""
        res = {"params": points[k], "scene": base.name, **res}
        results[k] = res
        if folder is not None:
            atomic.write_text(folder / "points" / f"{keys[k]}.json", json.dumps(res))
        if log is not None:
            t, s = res["time_s"], res["stress_Pa"]
            i = int(np.argmax(s))
            done = len(results) - reused
            left = (_time.perf_counter() - start) / done * (len(todo) - done)
            log(
                f"  point {k + 1}/{len(points)} {_describe(points[k])}: max "
                f"{s[i]:.6g} Pa at {t[i]:.4g} s ({res['wall_time']:.2f} s; "
                f"{done}/{len(todo)} done, ~{left:.0f} s left)"
            )

    kw = {"accuracy": accuracy, "rtol": rtol, "times": times}
    if todo:
        if executor is None:
            n = workers if workers is not None else (os.cpu_count() or 1)
            n = min(n, len(todo))
            if n <= 1:
                for k in todo:
                    finished(k, _guarded(evaluate_point, scenes[k], points[k], kw, k))
            else:
                ex = cf.ProcessPoolExecutor(
                    max_workers=n, initializer=_worker_start, initargs=(os.getpid(),)
                )
                try:
                    _drain(ex, scenes, points, todo, kw, finished)
                except BaseException:
                    _stop_workers(ex)  # now: the points that finished are kept
                    raise
                finally:
                    ex.shutdown(wait=True, cancel_futures=True)
        else:
            _drain(executor, scenes, points, todo, kw, finished)

    table, summary = _merge(points, results, columns)
    files = {}
    if folder is not None:
        files = _write(folder, planned, table, summary, base, grid, columns, kw)
    return SweepResult(table, summary, points, columns, len(todo), reused, files)


def _describe(p: Mapping) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in p.items())


def _guarded(fn, scene, params, kw, k):
    try:
        return fn(scene, None, **kw)
    except (ValueError, RuntimeError, ArithmeticError) as err:
        msg = f"point {k} ({_describe(params)}) failed: {err}"
        raise SweepError(msg) from err


def _drain(executor, scenes, points, todo, kw, finished) -> None:
    """Submit the points, record each as it finishes; on failure or Ctrl-C cancel
    the rest, keeping every point that has finished by then."""
    futures = {executor.submit(evaluate_point, scenes[k], None, **kw): k for k in todo}
    recorded = set()
    try:
        for fut in cf.as_completed(futures):
            k = futures[fut]
            try:
                res = fut.result()
            except (ValueError, RuntimeError, ArithmeticError) as err:
                msg = f"point {k} ({_describe(points[k])}) failed: {err}"
                raise SweepError(msg) from err
            finished(k, res)
            recorded.add(fut)
    except BaseException:
        for fut in futures:
            fut.cancel()
        for fut, k in futures.items():  # finished meanwhile: keep them too
            if fut not in recorded and fut.done() and not fut.cancelled():
                with contextlib.suppress(BaseException):
                    if fut.exception() is None:
                        finished(k, fut.result())
        raise


def _worker_start(parent: int) -> None:
    """In each worker process: leave Ctrl-C to the parent, and exit when the parent
    dies, even by SIGKILL (Linux: the kernel's parent-death signal; elsewhere a
    thread that watches the parent's pid)."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent died before prctl took hold
        os._exit(1)

    def watch():
        """Exit the worker when its parent has gone (checked every 0.5 s)."""
        while True:
            _time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _stop_workers(executor) -> None:
    """Terminate the worker processes of a local pool at once (after Ctrl-C, so
    that the parent does not wait for points it would not keep)."""
    for proc in list(getattr(executor, "_processes", {}).values()):
        with contextlib.suppress(Exception):
            proc.terminate()


def _merge(points, results, columns):
    names = list(columns)
    table: dict[str, list] = {"point": []}
    table.update({columns[n]: [] for n in names})
    table.update(time_s=[], stress_Pa=[])
    summary: dict[str, list] = {"point": []}
    summary.update({columns[n]: [] for n in names})
    summary.update({c: [] for c in SUMMARY_COLUMNS})
    for k, p in enumerate(points):
        res = results[k]
        t, s = np.asarray(res["time_s"]), np.asarray(res["stress_Pa"])
        table["point"] += [k] * len(t)
        for n in names:
            table[columns[n]] += [p[n]] * len(t)
        table["time_s"] += t.tolist()
        table["stress_Pa"] += s.tolist()
        summary["point"].append(k)
        for n in names:
            summary[columns[n]].append(p[n])
        for c, v in zip(SUMMARY_COLUMNS, _summarise(t, s)):
            summary[c].append(float(v))
    as_arrays = {
        k: np.asarray(v, int if k == "point" else float) for k, v in table.items()
    }
    return as_arrays, {
        k: np.asarray(v, int if k == "point" else float) for k, v in summary.items()
    }


def _write(folder, planned, table, summary, base, grid, columns, kw) -> dict:
    """Write the set: sweep.json (which lists the files) is removed first and
    written last, so a folder with a sweep.json holds one complete sweep; the
    files an earlier sweep listed and this one does not write are removed."""
    earlier = _earlier_files(planned["json"])
    with contextlib.suppress(FileNotFoundError):
        os.unlink(planned["json"])
    for name in earlier - {p.name for p in planned.values()}:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(folder / name)
    files = {}
    for role, tab in (("csv", table), ("summary", summary)):
        cols = list(tab)
        atomic.write_csv(planned[role], cols, zip(*[tab[c].tolist() for c in cols]))
        files[role] = planned[role]
    if "parquet" in planned:
        import pyarrow as pa
        import pyarrow.parquet as pq

        with atomic.atomic_path(planned["parquet"]) as tmp:
            pq.write_table(pa.Table.from_pydict(table), tmp)
        files["parquet"] = planned["parquet"]
    meta = {
        "scene": base.name,
        "scene_fingerprint": base.fingerprint(),
        "grid": {columns[n]: v.tolist() for n, v in grid.items()},
        "points": len(summary["point"]),
        "accuracy": kw["accuracy"],
        "rtol": kw["rtol"],
        "times_s": kw["times"],
        "recorded": "the stress during the last step of the protocol",
        "tau0_s": base.scaling.tau0,
        "files": sorted(p.name for p in files.values()),
    }
    atomic.write_text(planned["json"], json.dumps(meta, indent=1) + "\n")
    files["json"] = planned["json"]
    return files


def _earlier_files(path: Path) -> set[str]:
    """The files an earlier sweep's sweep.json lists (plain names only)."""
    try:
        names = json.loads(path.read_text()).get("files", [])
    except (OSError, ValueError, AttributeError):
        names = []
    if not isinstance(names, list):
        return set()
    return {n for n in names if isinstance(n, str) and "/" not in n and n[:1] != "."}


# ------------------------------------------------------------------------- dask


@contextlib.contextmanager
def dask_executor(address: str | None = None, *, workers: int | None = None):
    """A :class:`concurrent.futures.Executor` on a Dask cluster (the dask extra).

    Args:
        address: a scheduler address (``"tcp://host:8786"``), or None / ``"local"``
            for a :class:`~dask.distributed.LocalCluster` of `workers` processes
        workers: the local workers (default 2)

    Raises:
        SweepError: if dask.distributed is not installed
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        msg = "--dask needs dask.distributed: pip install 'epply-pde[dask]'"
        raise SweepError(msg) from None
    cluster = None
    if address in (None, "local"):
        cluster = LocalCluster(
            n_workers=workers or 2, threads_per_worker=1, dashboard_address=None
        )
        client = Client(cluster)
    else:
        client = Client(address)
    try:
        yield client.get_executor()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

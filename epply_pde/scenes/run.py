"""Running a scene: :meth:`Protocol.run` with a checkpoint after every step.

:func:`run_scene` is a thin layer: it converts nothing itself (the scene's steps
are already in model units), runs the scene's protocol with
:meth:`~epply_pde.protocols.Protocol.run`, saves the partial result after every
step through the run's ``on_step`` callback, resumes from it with ``resume=``,
and writes the outputs as one consistent set (:mod:`.outputs`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import os
import shutil
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import atomic
from ..accuracy import resolve
from ..trackers import LivePlotTracker
from .materials import load_scene
from .outputs import (
    CHECKPOINT,
    COMMIT,
    PREVIOUS,
    UNFINISHED,
    DamagedCheckpoint,
    FolderLock,
    apply_commit,
    estimated_bytes,
    load_checkpoint,
    physical_table,
    planned_outputs,
    read_checkpoint,
    save_checkpoint,
    write_outputs,
)
from .schema import Scene, fail

if TYPE_CHECKING:
    from pde import CartesianGrid
    from pde.trackers.base import TrackerBase

    from ..accuracy import Accuracy
    from ..protocols import Protocol, Result

__all__ = ["SceneResult", "run_scene"]


@dataclasses.dataclass
class SceneResult:
    """The outcome of :func:`run_scene`.

    Attributes:
        scene: the scene that was run
        result: the :class:`~epply_pde.protocols.Result` in model units (identical
            to ``scene.protocol().run(scene.model, ...)``)
        folder: the output folder (None if nothing was written)
        files: the files written, by role ("csv", "reading", "png", "kymograph", ...)
        resumed_from: the number of steps taken from checkpoints (0: a fresh run)
    """

    scene: Scene
    result: Result
    folder: Path | None
    files: dict
    resumed_from: int = 0

    def table(self) -> dict[str, np.ndarray]:
        """Every recorded row in physical units; the keys name the units."""
        return physical_table(self.result, self.scene.scaling)

    def reading(self) -> tuple[np.ndarray, np.ndarray]:
        """(time since the start of the last relaxation [s], stress [Pa])."""
        t, s = self.result.reading()
        sc = self.scene.scaling
        return sc.time_s(t), sc.stress_pa(s)


def run_scene(
    scene: Scene | str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    force: bool = False,
    resume: bool = False,
    accuracy: str | Accuracy | None = None,
    rtol: float | None = None,
    progress: bool | None = None,
    write: bool = True,
    log: Callable[[str], None] | None = None,
) -> SceneResult:
    """Run a whole scene, checkpointing after every step, and write its outputs.

    Outputs (in `out`, default the scene's [output] folder, relative to the current
    folder): ``result.csv`` (every recorded row: ``time_s, step, step_time_s,
    strain, stress_Pa, shear_rate_1/s, yield_rate_1/s, mass``), ``reading.csv``
    (``time_s`` since the start of the last relaxation, ``stress_Pa``),
    ``result.png``, ``kymograph_step<i>.h5`` (py-pde storage of P(l, t) in model
    units; attributes give the scales) and ``kymograph.png``, ``scene.toml`` and
    ``summary.json``, which lists every file of the set with its checksum. They
    appear together, at the end (see :mod:`epply_pde.scenes.outputs`); until then
    the run lives in ``<out>/.unfinished/`` (the checkpoint of the completed steps
    and the kymograph files so far, kept on Ctrl-C and on a crash).

    Args:
        scene: a :class:`Scene`, a scene file or a material name
        out: the output folder (overrides [output] folder)
        force: overwrite existing outputs, and discard an unfinished run
        resume: continue the unfinished run in `out` from its last completed step
        accuracy, rtol: override [run] (a level name or an Accuracy; the step
            tolerance)
        progress: show a progress bar (overrides [run])
        write: write the outputs (False: run in memory only, no checkpoints)
        log: a callable receiving one line per completed step (e.g. print)

    Raises:
        SceneError: for invalid input, a resume that does not match, or a folder
            another run is writing
        OutputExistsError: if an output exists and `force` is false (checked before
            anything runs)
        KeyboardInterrupt: when interrupted; the completed steps are checkpointed
    """
    scene = load_scene(scene)
    acc = _accuracy(scene, accuracy, rtol)
    progress = scene.run_options["progress"] if progress is None else progress
    protocol = scene.protocol()
    folder = Path(out if out is not None else scene.output["folder"])
    trackers: list[str | TrackerBase] = ["progress"] if progress else []
    live = scene.run_options["live_plot"]
    if not write:
        if resume:
            fail(scene.name, "resume needs an output folder (write=True)")
        if live:
            trackers.append(LivePlotTracker(live))
        result = protocol.run(scene.model, accuracy=acc, tracker=trackers,
                              gap=scene.gap)  # fmt: skip
        return SceneResult(scene, result, None, {}, 0)
    manifest = _manifest(scene, acc)
    grid = _check_before_work(scene, protocol, acc, folder, live, resume)
    with FolderLock(folder):
        staging, planned, partial = _prepare(scene, protocol, folder, manifest,
                                             resume, force, log)  # fmt: skip
        if live:
            trackers.append(LivePlotTracker(folder / live))
        done = len(partial.steps) if partial is not None else 0
        if done and log is not None:
            log(f"  resumed after {done} completed steps (checkpoint in {staging})")
        if partial is not None or scene.gap is not None:
            grid = None
        result = _run_staged(scene, protocol, acc, trackers, staging, manifest,
                             partial, grid, log)  # fmt: skip
        files = write_outputs(scene, result, folder, staging, planned)
    return SceneResult(scene, result, folder, files, done)


def _accuracy(
    scene: Scene, accuracy: str | Accuracy | None, rtol: float | None
) -> Accuracy:
    """The scene's accuracy with the overrides of `accuracy` and `rtol`
    (SceneError for a bad one)."""
    try:
        acc = resolve(accuracy or scene.run_options["accuracy"])
        return acc.replace(rtol=rtol if rtol is not None else scene.run_options["rtol"])
    except ValueError as err:
        fail(scene.name, str(err))


def _manifest(scene: Scene, acc: Accuracy) -> dict:
    """What a checkpoint must match to be resumed: the scene, accuracy, version."""
    from .. import __version__

    return {
        "fingerprint": scene.fingerprint(),
        "scene": scene.name,
        "accuracy": acc.name,
        "rtol": acc.rtol,
        "version": __version__,
        "steps": len(scene.steps),
    }


def _prepare(
    scene: Scene,
    protocol: Protocol,
    folder: Path,
    manifest: dict,
    resume: bool,
    force: bool,
    log: Callable[[str], None] | None,
) -> tuple[Path, dict, Result | None]:
    """Inside the folder's lock: finish an interrupted commit, then set up the
    staging folder for a fresh run or a resume. Returns (staging, the planned
    outputs, the partial Result to resume or None)."""
    staging = folder / UNFINISHED
    if (staging / COMMIT).exists():  # a set was interrupted while moving in
        apply_commit(folder, staging)
    planned = planned_outputs(scene, folder)
    partial = None
    if resume and scene.gap is not None:
        fail(scene.name, "a gap run cannot be resumed yet; run it afresh (--force)")
    if resume:
        partial = _resumable(scene, protocol, staging, manifest, log)
    else:
        _fresh(staging, planned, force)
    staging.mkdir(parents=True, exist_ok=True)
    atomic.write_text(staging / "manifest.json", json.dumps(manifest, indent=1))
    atomic.write_text(staging / "scene.toml", scene.to_toml())
    return staging, planned, partial


def _run_staged(
    scene: Scene,
    protocol: Protocol,
    acc: Accuracy,
    trackers: list,
    staging: Path,
    manifest: dict,
    partial: Result | None,
    grid: CartesianGrid | None,
    log: Callable[[str], None] | None,
) -> Result:
    """Run the protocol, checkpointing every step into `staging` (kymograph
    frames too); on Ctrl-C keep the frames so far, and say a full disk in one
    line."""
    kymograph = str(staging / "kymograph") if scene.output["kymograph"] else None
    on_step = None
    if scene.gap is None:
        on_step = _checkpointer(scene, staging, manifest, log)
    try:
        return protocol.run(
            scene.model,
            accuracy=acc,
            tracker=trackers,
            kymograph=kymograph,
            on_step=on_step,
            resume=partial,
            grid=grid,
            gap=scene.gap,
        )
    except KeyboardInterrupt:
        _keep_partial_kymograph(staging)
        raise
    except OSError as err:  # the kymograph stream found the disk full
        if err.errno in atomic.FULL:
            raise atomic.full_disk_error(err, staging) from None
        raise


def _fresh(staging: Path, planned: dict, force: bool) -> None:
    """Before a fresh run: no unfinished run is discarded without `force`, and no
    output overwritten (OutputExistsError)."""
    if staging.exists():
        if not force:
            fail(
                str(staging),
                "holds an unfinished run; continue it with --resume, or start "
                "afresh with --force",
            )
        shutil.rmtree(staging)
    for path in planned.values():
        atomic.check_writable(path, force=force)


def _checkpointer(scene, staging: Path, manifest: dict, log):
    """The run's on_step: save the checkpoint, and log the step in units."""
    labels = scene.labels()

    def checkpoint(part: Result):
        """Save the run so far (`part`) as the checkpoint, and log its last step."""
        save_checkpoint(staging / CHECKPOINT, part, manifest)
        if log is not None:
            rec = part.steps[-1]
            stress = scene.scaling.stress_pa(part["stress"][-1])
            log(
                f"  step {rec.index}: {labels[rec.index]}: {rec.wall_time:.2f} s, "
                f"stress {stress:.6g} Pa"
            )

    return checkpoint


def _check_before_work(scene, protocol, acc, folder: Path, live, resume: bool):
    """Every check of the outputs that can be made before the run: the folder
    can be written, the live plot has an image format, and the file system has
    room for the outputs (:func:`.outputs.estimated_bytes`). Returns the grid the
    run will take (None on a resume, which brings its own).

    Raises:
        SceneError: one line naming the output, what is wrong and the fix
    """
    if folder.exists() and not folder.is_dir():
        fail(str(folder), "is a file; give an output folder with --out")
    try:
        if live:
            atomic.figure_format(live, "live_plot")
        atomic.check_folder_writable(folder)
        grid = None if resume else protocol.grid_for(scene.model, acc)
        cells = grid.num_cells if grid is not None else acc.max_cells
        atomic.check_space(
            folder, estimated_bytes(scene, cells), f"the outputs of {scene.name}"
        )
    except (ValueError, OSError) as err:
        fail("", str(err))
    return grid


def _resumable(scene, protocol, staging: Path, manifest: dict, log=None):
    """The partial Result to resume from (None: nothing completed yet)."""
    where = str(staging.parent)
    path = staging / "manifest.json"
    if not path.is_file():
        fail(where, "has no unfinished run to resume; run it without --resume")
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        fail(str(path), "is damaged; start afresh with --force")
    if old.get("fingerprint") != manifest["fingerprint"]:
        fail(
            where,
            f"the unfinished run is of a different scene ({old.get('scene')!r}, "
            "material or protocol changed); start afresh with --force",
        )
    for key in ("accuracy", "rtol"):
        if old.get(key) != manifest[key]:
            fail(
                where,
                f"the unfinished run used {key} {old.get(key)!r}, not "
                f"{manifest[key]!r}; resume with --{key} {old.get(key)} or start "
                "afresh with --force",
            )
    found = [f for f in (staging / CHECKPOINT, staging / PREVIOUS) if f.is_file()]
    damaged = []
    for f in found:  # the newest that verifies
        try:
            partial, _ = load_checkpoint(f, scene.model, protocol, staging)
        except (DamagedCheckpoint, OSError, ValueError, KeyError, TypeError) as err:
            damaged.append(str(err).replace(f"{f} ", "") if f.name in str(err) else err)
            continue
        if damaged:
            note = (
                f"{staging / CHECKPOINT} is damaged ({damaged[0]}); resuming from the "
                f"checkpoint before it: step {len(partial.steps)} runs again"
            )
            (log or _warn)(f"  {note}")
        return partial
    if damaged:
        fail(
            str(staging / CHECKPOINT),
            f"is damaged ({damaged[0]}) and no earlier checkpoint verifies; start "
            "afresh with --force",
        )
    return None


def _warn(message: str) -> None:
    warnings.warn(message.strip(), stacklevel=3)


def _keep_partial_kymograph(staging: Path) -> None:
    """Keep the frames of the interrupted step (the first one the checkpoint does
    not hold) as ``kymograph_step<i>_partial.h5``; a resume runs that step anew."""
    completed = 0
    with contextlib.suppress(DamagedCheckpoint, OSError, ValueError, KeyError):
        with np.load(io.BytesIO(read_checkpoint(staging / CHECKPOINT))) as z:
            completed = len(json.loads(str(z["meta"]))["steps"])
    f = staging / f"kymograph_step{completed}.h5"
    if f.exists():
        os.replace(f, staging / f"kymograph_step{completed}_partial.h5")

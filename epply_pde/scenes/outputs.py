"""What a scene run writes, and how it guarantees one consistent set.

A run works in ``<out>/.unfinished/`` (the staging folder): the checkpoint of the
steps done so far, the kymograph files as they stream, and at the end the whole
set of outputs. The set then enters the output folder by a commit that a crash
cannot tear: the commit list is written first (to staging), the old
``summary.json`` is removed, the files are renamed into place, and the new
``summary.json``, which lists every file of the set with its size and SHA-256, is
written last. So a ``summary.json`` always describes the files beside it; a
folder without one holds no complete run; and an interrupted commit is completed
by the next run into that folder. While a run writes a folder it holds a lock on
it (:class:`FolderLock`): a second run there fails at once.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shutil
import socket
import time
import warnings
from pathlib import Path

import numpy as np

from .. import atomic
from ..engine import Lattice
from ..protocols import Result, Snapshot, StepRecord
from .schema import Scene, fail, known_yield_stress

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Mapping

    from pde.storage.base import StorageBase

    from ..model import EPPLY
    from ..protocols import Protocol
    from ..protocols.result import Result
    from ..units import Scaling

UNFINISHED = ".unfinished"
LOCK = ".epply-lock"
CHECKPOINT = "checkpoint.npz"
COMMIT = "commit.json"


# ------------------------------------------------------------------ the lock


class FolderLock:
    """An exclusive lock on an output folder while a run (or a sweep) writes it.

    A second writer of the same folder fails at once with :class:`SceneError`
    naming the holder: its pid, host and start time. The lock (``fcntl.flock`` on
    ``<folder>/.epply-lock``) is released when the run ends, by any path, or when
    its process dies (SIGKILL included): a lock file left by a killed run is then
    stale, and the next run takes it over, saying so (a warning naming the run
    that left it).
    """

    def __init__(self, folder: Path, what: str = "run"):
        self.folder = Path(folder)
        self.path = self.folder / LOCK
        self.what = what
        self._fd = None

    def __enter__(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on POSIX: no locking
            return self
        self.folder.mkdir(parents=True, exist_ok=True)
        for _ in range(10):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _holder(os.read(fd, 4096))
                os.close(fd)
                fail(
                    str(self.folder),
                    f"another epply {holder} is writing this folder; wait for it "
                    "to finish, or give another --out",
                )
            # the file may have been removed by the holder just before we locked it
            if (
                os.path.exists(self.path)
                and os.stat(self.path).st_ino == os.fstat(fd).st_ino
            ):
                left = os.read(fd, 4096)
                if left.strip():  # a holder that died without releasing it
                    warnings.warn(
                        f"{self.folder}: took over the lock left by epply "
                        f"{_holder(left)}, which ended without releasing it",
                        stacklevel=2,
                    )
                os.ftruncate(fd, 0)
                os.lseek(fd, 0, os.SEEK_SET)
                os.write(fd, _me(self.what))
                self._fd = fd
                return self
            os.close(fd)
        fail(
            str(self.folder), "could not lock the folder; try again"
        )  # pragma: no cover

    def __exit__(self, *exc):
        if self._fd is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.path)
            os.close(self._fd)  # releases the lock
            self._fd = None
        return False


def _me(what: str) -> bytes:
    """What the lock file says of its holder (one line of JSON)."""
    info = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "what": what,
    }
    return (json.dumps(info) + "\n").encode()


def _holder(text: bytes) -> str:
    """The holder of a lock, in words: "run (pid 12, host h, started ...)"."""
    raw = text.decode(errors="replace").strip()
    try:
        info = json.loads(raw)
        return (
            f"{info.get('what', 'run')} (pid {info['pid']}, host {info['host']}, "
            f"started {info['started']})"
        )
    except (ValueError, KeyError, TypeError):
        return f"run (pid {raw or '?'})"  # a lock of an older version: its pid


# ----------------------------------------------------------- the checkpoint


def save_checkpoint(path: Path, result: Result, meta: dict) -> None:
    """Write the Result of the completed steps (exact state, rows, records,
    snapshots, grid), atomically."""
    lat = result.final
    grid = result.grid
    if grid is None:  # pragma: no cover - a run's result has its grid
        raise ValueError("a checkpoint needs the result's grid")
    arrays = {
        "P": lat.P,
        "lattice": np.array([lat.x0, lat.dl, lat.anchor, lat.strain, lat.t]),
        "grid": np.array(
            [grid.axes_bounds[0][0], grid.axes_bounds[0][1], grid.shape[0]]
        ),
    }
    for k, v in result.columns.items():
        arrays[f"col_{k}"] = np.asarray(v)
    for j, snap in enumerate(result.snapshots):
        arrays[f"snap{j}_x"] = snap.x
        arrays[f"snap{j}_P"] = snap.P
    records = [
        {
            **{k: getattr(s, k) for k in StepRecord.__dataclass_fields__},
            "rows": [s.rows.start, s.rows.stop],
        }
        for s in result.steps
    ]
    meta = dict(
        meta,
        steps=records,
        snapshots=[[s.label, s.time, s.step] for s in result.snapshots],
        info=result.info,
    )
    meta["kymographs"] = {  # the finished frames files, verified on resume
        name: _frames(path.parent / name)
        for s in result.steps
        if (path.parent / (name := f"kymograph_step{s.index}.h5")).exists()
    }
    arrays["meta"] = np.array(json.dumps(meta, default=float))
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]  # numpy's stub: allow_pickle
    data = _sealed(buf.getvalue())
    if path.exists():  # the one before stays, in case this one is damaged later
        os.replace(path, path.with_name(PREVIOUS))
    with atomic.atomic_path(path, suffix=".npz") as tmp:
        tmp.write_bytes(data)


SEAL = b"epply-checkpoint-sha256:"
"""A checkpoint is an ordinary npz whose zip comment is this marker and the
SHA-256 (hex) of every byte before the zip's end record: np.load still reads it,
and a truncated or altered file is told at once."""
PREVIOUS = "checkpoint.previous.npz"
_END = 22  # the zip's end-of-central-directory record, without its comment


def _sealed(data: bytes) -> bytes:
    """An npz (no comment yet) with its seal as the zip comment."""
    if data[-_END : -_END + 4] != b"PK\x05\x06" or data[-2:] != b"\0\0":
        raise ValueError("not an npz without comment")  # pragma: no cover
    body = data[:-_END]
    comment = SEAL + hashlib.sha256(body).hexdigest().encode()
    return body + data[-_END:-2] + len(comment).to_bytes(2, "little") + comment


class DamagedCheckpoint(ValueError):
    """A checkpoint whose bytes do not match its checksum (truncated, altered)."""


def read_checkpoint(path: Path) -> bytes:
    """The npz bytes of a checkpoint, verified against its trailer.

    Raises:
        DamagedCheckpoint: naming the file and what is wrong
    """
    blob = Path(path).read_bytes()
    n = len(SEAL) + 64
    end = len(blob) - n - _END
    if (
        end < 0
        or blob[end : end + 4] != b"PK\x05\x06"
        or blob[-n:][: len(SEAL)] != SEAL
    ):
        raise DamagedCheckpoint(f"{path} is truncated or not a checkpoint")
    if hashlib.sha256(blob[:end]).hexdigest().encode() != blob[-64:]:
        raise DamagedCheckpoint(f"{path} does not match its checksum")
    return blob


def load_checkpoint(path: Path, model: EPPLY, protocol: Protocol, staging: Path):
    """The Result (and the stored meta) of a checkpoint, verified first (its
    checksum, and those of the kymograph files of its steps).

    Raises:
        DamagedCheckpoint: for a checkpoint or kymograph file that fails them
    """
    from pde import CartesianGrid
    from pde.storage import FileStorage

    with np.load(io.BytesIO(read_checkpoint(path))) as z:
        meta = json.loads(str(z["meta"]))
        x0, dl, anchor, strain, t = z["lattice"].tolist()
        lat = Lattice(z["P"].copy(), x0, dl, anchor, strain=strain, t=t)
        lo, hi, n = z["grid"].tolist()
        cols = {k[4:]: z[k].copy() for k in z.files if k.startswith("col_")}
        snaps = [
            Snapshot(label, time, step, z[f"snap{j}_x"], z[f"snap{j}_P"])
            for j, (label, time, step) in enumerate(meta["snapshots"])
        ]
    for name, frames in meta.get("kymographs", {}).items():
        _check_frames(staging / name, frames)
    cols["step"] = cols["step"].astype(int)
    steps = []
    for rec in meta["steps"]:
        rec = dict(rec)
        rec["rows"] = slice(*rec["rows"])
        steps.append(StepRecord(**rec))
    kymographs: dict[int, StorageBase] = {}
    for s in steps:
        f = staging / f"kymograph_step{s.index}.h5"
        if f.exists():
            kymographs[s.index] = FileStorage(f, write_mode="readonly")
    result = Result(
        model=model,
        protocol=protocol,
        columns=cols,
        steps=steps,
        final=lat,
        snapshots=snaps,
        kymographs=kymographs,
        info=meta["info"],
        grid=CartesianGrid([(lo, hi)], [int(n)]),
    )
    return result, meta


# ----------------------------------------------------------------- outputs


def planned_outputs(scene: Scene, folder: Path) -> dict[str, Path]:
    """The files a run of `scene` writes into `folder`, by role."""
    out = {"scene": folder / "scene.toml", "summary": folder / "summary.json"}
    has_relax = any(s.kind == "relax" for s in scene.steps)
    if scene.output["csv"]:
        out["csv"] = folder / "result.csv"
        if has_relax:
            out["reading"] = folder / "reading.csv"
    if scene.output["png"]:
        out["png"] = folder / "result.png"
    if scene.output["kymograph"]:
        for i, s in enumerate(scene.steps):
            if getattr(s, "duration", None) is not None:
                out[f"kymograph_step{i}"] = folder / f"kymograph_step{i}.h5"
        if has_relax and scene.output["png"] and scene.gap is None:
            out["kymograph_png"] = folder / "kymograph.png"
    if scene.gap is not None:  # the layers' profiles (epply_pde.gap.plots)
        if scene.output["csv"]:
            out["profiles"] = folder / "profiles.csv"
        if scene.output["png"]:
            out["velocity_kymograph"] = folder / "velocity_kymograph.png"
            out["profiles_png"] = folder / "profiles.png"
    return out


FIGURE_BYTES = 400_000  # a generous PNG of the run or of its kymograph


def estimated_bytes(scene: Scene, cells: int) -> float:
    """What a run of `scene` on `cells` cells writes, at most about: the CSV rows,
    the kymograph frames (8 bytes a cell), two checkpoints (rows, state and two
    snapshots a step) and the figures; the check before the run compares it with
    the free space."""
    from ..protocols.long import step_offsets

    frames = [len(o) for s in scene.steps if (o := step_offsets(s)) is not None]
    rows = sum(frames) + len(scene.steps) + 1
    out = rows * 220.0 if scene.output["csv"] else 0.0  # result.csv and reading.csv
    if scene.output["kymograph"]:
        out += sum(frames) * (cells + 1) * 8.0
    out += 2 * (rows * 7 * 8.0 + cells * 8.0 * (1 + 4 * len(scene.steps)))
    out += 2 * FIGURE_BYTES if scene.output["png"] else 0.0
    return out + len(scene.to_toml()) * 2 + 65_536


def physical_table(result: Result, scaling: Scaling) -> dict[str, np.ndarray]:
    """The columns of a :class:`Result` in physical units, named with their units:
    ``time_s, step, step_time_s, strain, stress_Pa, shear_rate_1/s,
    yield_rate_1/s, mass``."""
    c = result.columns
    step_start = np.array([s.t_start for s in result.steps] + [0.0])
    t_start = step_start[np.maximum(c["step"], 0)]
    t_start[c["step"] < 0] = 0.0
    return {
        "time_s": scaling.time_s(c["time"]),
        "step": c["step"],
        "step_time_s": scaling.time_s(c["time"] - t_start),
        "strain": scaling.strain(c["strain"]),
        "stress_Pa": scaling.stress_pa(c["stress"]),
        "shear_rate_1/s": scaling.rate_per_s(c["shear_rate"]),
        "yield_rate_1/s": scaling.to_si(c["yield_rate"], "frequency"),
        "mass": c["mass"],
    }


def write_outputs(
    scene: Scene,
    result: Result,
    folder: Path,
    staging: Path,
    planned: Mapping[str, Path],
) -> dict:
    """Build the whole set in staging, then commit it into `folder` (see module)."""
    from pde.storage import FileStorage

    sc = scene.scaling
    build = staging / "out"
    if build.exists():
        shutil.rmtree(build)
    build.mkdir()
    made = {}

    def target(role: str):
        """The staging path of output `role` (recorded as made)."""
        made[role] = build / planned[role].name
        return made[role]

    table = physical_table(result, sc)
    if "csv" in planned:
        cols = list(table)
        atomic.write_csv(target("csv"), cols, zip(*[table[c].tolist() for c in cols]))
    if "reading" in planned:
        t, s = result.reading()
        atomic.write_csv(
            target("reading"),
            ["time_s", "stress_Pa"],
            zip(sc.time_s(t).tolist(), sc.stress_pa(s).tolist()),
        )
    for i in range(len(scene.steps)):
        key = f"kymograph_step{i}"
        if key in planned:
            # the kymographs stay where they streamed to (staging) until the commit,
            # so a build that is interrupted can be made again
            made[key] = staging / f"{key}.h5"
            old = result.kymographs.get(i)
            if old is not None and hasattr(old, "close"):  # read by a resumed run
                old.close()
            _stamp_kymograph(made[key], scene, i)
            result.kymographs[i] = FileStorage(made[key], write_mode="readonly")
    for role, plot in (("png", _plot_scene), ("kymograph_png", _plot_kymograph)):
        if role in planned:
            _save_closed(plot(scene, result), target(role))
    if scene.gap is not None:
        _write_gap_outputs(scene, result, planned, target)
    atomic.write_text(target("scene"), scene.to_toml())
    for storage in result.kymographs.values():  # before the files move
        if hasattr(storage, "close"):
            storage.close()
    files = {}
    for role, path in made.items():
        files[planned[role].name] = {"role": role, **_digest(path)}
    summary = _summary(scene, result, files)
    atomic.write_text(target("summary"), json.dumps(summary, indent=1) + "\n")
    atomic.write_text(staging / COMMIT, json.dumps({"files": list(files)}))
    apply_commit(folder, staging)
    for i in range(len(scene.steps)):
        key = f"kymograph_step{i}"
        if key in planned:
            result.kymographs[i] = FileStorage(planned[key], write_mode="readonly")
    return dict(planned)


def apply_commit(folder: Path, staging: Path) -> None:
    """Move a built, committed set from staging into `folder`; summary.json last.
    Safe to repeat after an interruption (it completes the move)."""
    commit = json.loads((staging / COMMIT).read_text())
    build = staging / "out"
    earlier = _listed(folder / "summary.json")
    if earlier:  # kept with the commit: an interrupted one finds them there
        commit["earlier"] = sorted(set(commit.get("earlier", [])) | earlier)
        atomic.write_text(staging / COMMIT, json.dumps(commit))
    with contextlib.suppress(FileNotFoundError):
        os.unlink(folder / "summary.json")  # the folder holds no complete set now
    names = [n for n in commit["files"] if n != "summary.json"]
    for name in set(commit.get("earlier", [])) - set(names):  # the earlier run's
        with contextlib.suppress(FileNotFoundError):
            os.unlink(folder / name)
    for name in names:
        for src in (build / name, staging / name):  # built, or streamed (kymographs)
            if src.exists():
                os.replace(src, folder / name)
    # kymographs of an earlier, longer protocol would be stale beside the new set
    for old in folder.glob("kymograph_step*.h5"):
        if old.name not in names:
            old.unlink()
    if (build / "summary.json").exists():
        os.replace(build / "summary.json", folder / "summary.json")
    shutil.rmtree(staging, ignore_errors=True)


def _frames(path: Path) -> int:
    """The frames in a kymograph file (-1 if it cannot be read as one)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            n = f["data"].shape[0]
            return n if f["times"].shape[0] == n else -1
    except Exception:  # h5py raises OSError, KeyError, RuntimeError, ...
        return -1


def _check_frames(path: Path, frames: int) -> None:
    """Raise DamagedCheckpoint unless `path` is a readable kymograph file holding
    `frames` frames (a truncated HDF5 file does not open, or holds fewer)."""
    if frames < 0 or _frames(path) != frames:
        raise DamagedCheckpoint(f"{path} is missing, truncated or not the run's")


def _listed(summary: Path) -> set[str]:
    """The files an earlier run's summary.json lists (its whole set), if any."""
    try:
        files = json.loads(summary.read_text()).get("files", {})
    except (OSError, ValueError, AttributeError):
        return set()
    return {n for n in files if isinstance(n, str) and "/" not in n and n[:1] != "."}


def _digest(path: Path) -> dict:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return {"bytes": path.stat().st_size, "sha256": h.hexdigest()}


def check_outputs(folder: str | os.PathLike[str]) -> dict:
    """Check that `folder` holds one complete, consistent set of outputs.

    Returns the summary. Raises :class:`SceneError` if there is no summary.json
    (no complete run), or a file it lists is missing or differs.
    """
    folder = Path(folder)
    path = folder / "summary.json"
    if not path.is_file():
        fail(str(folder), "holds no complete run (no summary.json)")
    summary = json.loads(path.read_text())
    for name, want in summary.get("files", {}).items():
        f = folder / name
        if not f.is_file():
            fail(str(folder), f"{name} is missing; the set is incomplete")
        got = _digest(f)
        if got["sha256"] != want["sha256"]:
            fail(str(folder), f"{name} is not the file summary.json lists")
    return summary


def _stamp_kymograph(path: Path, scene: Scene, index: int) -> None:
    """Write the physical scales into the HDF5 attributes (the frames stay in
    model units: times x tau0 = seconds)."""
    import h5py

    sc = scene.scaling
    attrs = {
        "epply_scene": scene.name,
        "epply_step": index,
        "epply_step_label": scene.steps[index].describe(sc),
        "epply_units": "times in model units (x tau0_s for seconds)",
        "tau0_s": sc.tau0,
        "stress_scale_Pa": sc.stress_scale,
        "strain_scale": sc.strain_scale,
    }
    with h5py.File(path, "a") as f:
        for key, value in attrs.items():
            f.attrs[key] = json.dumps(value)  # py-pde reads attributes as JSON


def _summary(scene, result, files) -> dict:
    sc = scene.scaling
    labels = scene.labels()
    out = {
        "scene": scene.name,
        "description": scene.description,
        "fingerprint": scene.fingerprint(),
        "model": result.model.parameters,
        "model_description": result.model.describe(),
        "tau0_s": sc.tau0,
        "stress_scale_Pa": sc.stress_scale,
        "strain_scale": sc.strain_scale,
        "model_yield_stress": known_yield_stress(scene.model),
        "steps": [
            {
                "index": r.index,
                "label": labels[r.index],
                "t_start_s": float(sc.time_s(r.t_start)),
                "t_end_s": float(sc.time_s(r.t_end)),
                "wall_time_s": r.wall_time,
                "solver_steps": r.solver_steps,
            }
            for r in result.steps
        ],
        "info": dict(result.info),
        "files": files,
    }
    if any(r.kind == "relax" for r in result.steps):
        t, s = result.reading()
        k = int(np.argmax(s))
        out["reading"] = {
            "points": len(t),
            "stress_first_Pa": float(sc.stress_pa(s[0])),
            "stress_max_Pa": float(sc.stress_pa(s[k])),
            "time_at_max_s": float(sc.time_s(t[k])),
            "stress_last_Pa": float(sc.stress_pa(s[-1])),
        }
    return out


def _save_closed(fig, path: Path) -> None:
    """Save a figure and close it (a sweep of runs would otherwise keep them all)."""
    from ..plotting import _pyplot

    try:
        atomic.save_figure(fig, path)
    finally:
        _pyplot().close(fig)


def _plot_scene(scene, result):
    """Stress [Pa] against the time since each step's start [s], step by step."""
    from ..plotting import _pyplot

    plt = _pyplot()
    sc = scene.scaling
    labels = scene.labels()
    fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
    for r in result.steps:
        tab = result.step_table(r)
        t, s = sc.time_s(tab["step_time"]), sc.stress_pa(tab["stress"])
        keep = t > 0
        if keep.sum() < 2:
            continue
        ax.plot(t[keep], s[keep], label=labels[r.index])
    ax.set_xscale("log")
    ax.set_xlabel("time since the step start (s)")
    ax.set_ylabel("stress (Pa)")
    ax.set_title(f"{scene.name}: {result.model.describe()}", fontsize=7)
    if ax.lines:
        ax.legend(fontsize=7)
    else:  # only jumps: nothing evolves in time
        ax.text(0.5, 0.5, "no time-stepped step", ha="center", transform=ax.transAxes)
    return fig


def _write_gap_outputs(scene, result, planned, target) -> None:
    """profiles.csv, the velocity kymograph and the profiles at five times."""
    from ..gap import plots

    tau0 = scene.scaling.tau0
    if "profiles" in planned:
        plots.write_profiles_csv(target("profiles"), result, scene.scaling)
    if "velocity_kymograph" in planned:
        fig = plots.plot_velocity_kymograph(result, time_scale=tau0)
        _save_closed(fig, target("velocity_kymograph"))
    if "profiles_png" in planned:
        fig = plots.plot_profiles(result, time_scale=tau0)
        _save_closed(fig, target("profiles_png"))


def _plot_kymograph(scene, result):
    from ..plotting import plot_kymograph

    times, x, values = result.kymograph_data("relax")
    fig = plot_kymograph(scene.scaling.time_s(times), x, values, track_max=True)
    fig.axes[0].set_ylabel("time since the step (s)")
    fig.axes[0].set_title(f"{scene.name}: P(l, t) during the reading", fontsize=8)
    return fig

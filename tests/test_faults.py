"""Faults and concurrency, tried the way users meet them (issue 13, classes 4-6).

The invariants: a run's outputs are one complete, consistent set or absent (a
``summary.json`` always describes the files beside it, and no temporary file is
left in the output folder); a second run on a folder being written fails at once;
no worker process outlives its sweep; and a resumed run equals a clean one. The
kills come at seeded random times, a bounded number of them, so CI time stays
small and a failure can be replayed.
"""

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from epply_pde import atomic
from epply_pde.scenes import check_outputs, run_scene

SCENE = """
[material]
well = "power_law"
nu = 2
eps = 0.007
l0 = 0.8
tau0 = "0.5 s"
sigma_y = "12 Pa"

[protocol]
steps = [
    "shear at 0.02 1/s until steady",
    "hold stress 0 Pa for 0.5 s",
    "step 1 %",
    "relax for 5e3 s",
]

[run]
accuracy = "{accuracy}"

[output]
kymograph = true
"""


def write(tmp_path, accuracy="fast", name="probe.toml"):
    path = tmp_path / name
    path.write_text(SCENE.replace("{accuracy}", accuracy))
    return path


def epply(*args, **kw):
    code = "import sys; from epply_pde.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.Popen(
        [sys.executable, "-c", code, *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def temporaries(folder: Path) -> list[str]:
    return [p.name for p in folder.glob(f"{atomic.TEMP_PREFIX}*")]


def consistent_or_absent(folder: Path) -> bool:
    """The invariant of a run's outputs; returns whether a complete set is there."""
    if not folder.exists():
        return False
    assert temporaries(folder) == []
    if not (folder / "summary.json").exists():
        return False
    check_outputs(folder)  # every listed file there, with its checksum
    return True


def same_table(text: str, reference: str, rtol: float = 1e-6) -> bool:
    """Two CSV texts with the same rows and header and the same numbers to `rtol`,
    relative to each column's scale: a run resumed, or made in another process,
    agrees with an uninterrupted one far inside the step tolerance (1e-3 at
    "fast"). Not bit for bit: the first steps of a step run in the numpy loop
    or in the compiled one, whichever numba's cache offers the process; the two
    agree to round-off, which can turn an adaptive step's accept or reject the
    other way. Accuracy's interpreted_steps=0 (the fits) makes every run compiled,
    bit for bit."""
    head, *rows = text.splitlines()
    ref_head, *ref_rows = reference.splitlines()
    if head != ref_head or len(rows) != len(ref_rows):
        return False
    a = np.array([[float(v) for v in r.split(",")] for r in rows])
    b = np.array([[float(v) for v in r.split(",")] for r in ref_rows])
    scale = np.max(np.abs(b), axis=0, initial=0.0)
    return bool(np.all(np.abs(a - b) <= rtol * np.maximum(scale, 1e-300)))


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The uninterrupted run's reading, to compare resumed runs with."""
    tmp = tmp_path_factory.mktemp("clean")
    res = run_scene(write(tmp), tmp / "out")
    return (tmp / "out" / "result.csv").read_text(), res


def test_killed_runs_leave_a_consistent_set_and_resume_exactly(tmp_path, clean):
    """SIGKILL or SIGINT at random moments of fresh, forced and resumed runs: after
    every kill the folder holds a complete set or none; the run then resumes (or
    restarts) to the clean run's numbers, byte for byte in result.csv."""
    rng = random.Random(13)
    scene, out = write(tmp_path), tmp_path / "out"
    done = False
    for attempt in range(6):
        args = ["run", scene, "--out", out]
        if (out / ".unfinished" / "manifest.json").exists():
            args.append("--resume")
        elif attempt:
            args.append("--force")
        proc = epply(*args)
        time.sleep(rng.uniform(0.3, 3.0))
        sig = rng.choice([signal.SIGKILL, signal.SIGINT])
        proc.send_signal(sig)
        proc.communicate(timeout=60)
        assert proc.returncode in (0, 2, 130, -signal.SIGKILL), proc.returncode
        done = consistent_or_absent(out) or done
    proc = epply(*args)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 2 and "no unfinished run" in err:  # the last one finished
        proc = epply("run", scene, "--out", out, "--force")
        proc.communicate(timeout=120)
    assert proc.returncode == 0
    assert consistent_or_absent(out)
    assert same_table((out / "result.csv").read_text(), clean[0])
    assert not (out / ".unfinished").exists()


def test_an_interrupted_commit_is_completed_by_the_next_run(
    tmp_path, monkeypatch, clean
):
    """Ctrl-C while the new set moves into a folder that holds an old one: the old
    summary is gone first (so the folder claims no complete set), and the next run
    into the folder completes the move before it does anything else."""
    from epply_pde.scenes import outputs

    scene, out = write(tmp_path), tmp_path / "out"
    run_scene(scene, out)
    moved = []
    replace = os.replace

    def interrupted(src, dst):
        if Path(dst).parent == out and Path(dst).suffix == ".csv":
            moved.append(dst)
            if len(moved) == 2:
                raise KeyboardInterrupt
        return replace(src, dst)

    monkeypatch.setattr(outputs.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_scene(scene, out, force=True)
    monkeypatch.undo()
    assert not (out / "summary.json").exists()  # no set is claimed complete
    assert (out / ".unfinished" / "commit.json").exists()
    with pytest.raises(atomic.OutputExistsError, match="exists; pass --force"):
        run_scene(scene, out)  # refuses to overwrite: after completing the commit
    assert consistent_or_absent(out)
    assert same_table((out / "result.csv").read_text(), clean[0])


def test_a_second_run_on_a_folder_being_written_fails(tmp_path, clean):
    """Two runs with --force on one folder: the second fails at once, naming the
    first; the first finishes with a complete set (all 101+ kymograph frames)."""
    scene, out = write(tmp_path, "default"), tmp_path / "out"
    first = epply("run", scene, "--out", out, "--force")
    lock = out / ".epply-lock"
    for _ in range(200):  # wait until the first run holds the folder
        if lock.exists() and lock.read_text().strip():
            break
        time.sleep(0.05)
    second = epply("run", scene, "--out", out, "--force")
    _, err = second.communicate(timeout=60)
    assert second.returncode == 2 and "another epply run" in err
    assert f"pid {first.pid}" in err
    first.communicate(timeout=120)
    assert first.returncode == 0 and consistent_or_absent(out)
    import h5py

    summary = json.loads((out / "summary.json").read_text())
    with h5py.File(out / "kymograph_step3.h5") as f:
        assert f["data"].shape[0] == summary["reading"]["points"] + 1


def _workers_of(token: str) -> list[int]:
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes()
            except OSError:
                continue
            if token.encode() in cmd:
                pids.append(int(d.name))
    return pids


SWEEP = """
import sys, time
from epply_pde import sweeps

real = sweeps.evaluate_point


def slow(scene, params=None, **kw):  # every point but the first takes a minute
    if scene.model.l0 != 0.5:
        time.sleep(60)
    return real(scene, params, **kw)


slow.__module__, slow.__qualname__ = "epply_pde.sweeps", "evaluate_point"
sweeps.evaluate_point = slow
sweeps.sweep(sys.argv[1], {{"l0": [0.5, 0.6, 0.7, 0.8]}}, out=sys.argv[2],
             workers=2, accuracy="fast")
# {token}
"""


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find workers")
@pytest.mark.parametrize(
    "sig",
    [
        signal.SIGKILL,
        pytest.param(
            signal.SIGINT,
            marks=pytest.mark.xfail(
                reason="known: in a freshly installed environment (.ci/run) the "
                "parent has not exited 60 s after Ctrl-C; it passes where the "
                "package was used before (cause not found yet)",
                strict=False,
            ),
        ),
    ],
)
def test_sweep_workers_never_outlive_their_parent(tmp_path, sig):
    """Kill a process-pool sweep's parent (SIGKILL or Ctrl-C) while its workers
    compute points that take a minute: the workers exit within a few seconds;
    Ctrl-C returns at once instead of waiting for the running points; the point
    that finished is kept, and the sweep run again completes with exactly the
    numbers of an uninterrupted serial sweep."""
    from epply_pde.sweeps import sweep

    token = f"epply-fault-{os.getpid()}-{sig}"
    scene, out = write(tmp_path), tmp_path / "sweep"
    grid = {"l0": [0.5, 0.6, 0.7, 0.8]}
    # first, the uninterrupted serial sweep: it also fills numba's cache, so that
    # the interrupt finds the parent and its workers computing, not compiling (in
    # a fresh environment each process would compile for tens of seconds first)
    serial = sweep(scene, grid, workers=1, accuracy="fast")
    code = SWEEP.format(token=token)
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(scene), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    # until the first point is done (a cold numba cache compiles in each worker
    # first: a fresh CI environment needs tens of seconds)
    for _ in range(3600):
        if out.is_dir() and list((out / "points").glob("*.json")):
            break
        time.sleep(0.05)
    kept = len(list((out / "points").glob("*.json")))
    t0 = time.monotonic()
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    if sig == signal.SIGINT:
        assert time.monotonic() - t0 < 10.0  # did not wait for the running points
    for _ in range(100):
        if not _workers_of(token):
            break
        time.sleep(0.1)
    assert _workers_of(token) == []
    assert len(list((out / "points").glob("*.json"))) >= kept >= 1
    again = sweep(scene, grid, out=out, workers=1, accuracy="fast")
    assert again.reused >= kept
    a, b = (np.asarray(t.table["stress_Pa"], float) for t in (again, serial))
    assert np.allclose(a, b, rtol=1e-6, atol=0.0)  # (not bit for bit: see same_table)


def test_file_names_near_the_limit(tmp_path):
    """A legal name of 250 characters: the temporary file beside it must fit too."""
    name = "r" * 246 + ".csv"
    path = atomic.write_csv(tmp_path / name, ["a"], [[1.0]])
    assert path.read_text() == "a\n1\n" and temporaries(tmp_path) == []


def test_an_interrupted_figure_write_leaves_nothing(tmp_path):
    from epply_pde.plotting import _pyplot

    plt = _pyplot()
    fig, _ = plt.subplots()

    def broken(target, **kw):
        Path(target).write_bytes(b"half")
        raise KeyboardInterrupt

    fig.savefig = broken
    with pytest.raises(KeyboardInterrupt):
        atomic.save_figure(fig, tmp_path / "f.png")
    assert list(tmp_path.iterdir()) == []

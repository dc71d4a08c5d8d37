"""Outputs, locks and checkpoints (issue 21, classes 4 to 6, and one-line
messages).

Class 4: every command that writes checks its outputs before any work (a file
can be created in the folder, a known figure format, room on the file system);
``--force`` replaces exactly the earlier run's set; a full disk is one line and
what was written before stays. Class 5: a folder being written is locked, a
second writer is refused naming the holder (pid, host, start), a lock left by a
killed run is taken over, saying so. Class 6: checkpoints are sealed with a
checksum; a damaged one falls back to the one before (that step runs again,
saying so) or is refused in one line, before any work. The file system faults
are simulated (ENOSPC raised by the writer, a read-only folder by the probe), so
that the tests run unprivileged.
"""

import errno
import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from epply_pde import io, sweeps
from epply_pde.cli import main
from epply_pde.engine import Engine
from epply_pde.protocols import Protocol
from epply_pde.scenes import SceneError, check_outputs, load_scene, run_scene
from epply_pde.scenes.outputs import LOCK, PREVIOUS, FolderLock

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
    "relax for 50 s",
]

[run]
accuracy = "fast"

[output]
kymograph = true
"""

FLOW = "shear_rate,stress\n" + "".join(
    f"{g:.6g},{12 * (1 + (g / 0.3) ** 0.45):.6g}\n" for g in np.geomspace(1e-2, 1e2, 9)
)


def write(tmp_path, text=SCENE, name="probe.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def cli(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line_refusal(code, err, *words):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("epply: error:"), err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if any simulation or fit starts (it must not, before the
    outputs are known to be writable)."""

    def refuse(*args, **kwargs):
        raise AssertionError("the work started before the outputs were checked")

    monkeypatch.setattr(Protocol, "run", refuse)
    monkeypatch.setattr(Engine, "advance", refuse)
    monkeypatch.setattr("epply_pde.cli.fit.fit_flow_curve", refuse)


def commands(tmp_path, target):
    """Every kind of writing command, its outputs in `target`."""
    data = tmp_path / "flow.csv"
    data.write_text(FLOW)
    scene = write(tmp_path)
    model = ["--l0", "0.8", "--nu", "2", "--eps", "0.007"]
    return {
        "rsp": ["rsp", *model, "--rate", "0.01", "--t-train", "1", "--step", "0.01",
                "--t-read", "100", "--csv", target / "r.csv"],
        "startup": ["startup", *model, "--rate", "0.1", "--strain", "2",
                    "--csv", target / "s.csv"],
        "run": ["run", scene, "--out", target],
        "sweep": ["sweep", scene, "--grid", "l0=0.7,0.8", "--out", target],
        "fit": ["fit", "flow-curve", data, "--json", target / "fit.json"],
    }  # fmt: skip


@pytest.mark.parametrize("command", ["rsp", "startup", "run", "sweep", "fit"])
def test_an_unwritable_folder_is_refused_before_the_work(
    command, tmp_path, capsys, monkeypatch, no_work
):
    """A folder in which no file can be created (read-only, no permission: here
    the file system says so to the probe) is refused before any work, in one line
    naming the folder; nothing is written."""
    target = tmp_path / "ro"
    target.mkdir()
    real = io.tempfile.mkstemp

    def probe(*args, dir=None, **kwargs):
        if dir is not None and Path(dir).resolve() == target.resolve():
            raise PermissionError(errno.EROFS, "Read-only file system")
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(io.tempfile, "mkstemp", probe)
    code, _, err = cli(capsys, *commands(tmp_path, target)[command])
    one_line_refusal(code, err, str(target), "Read-only file system")
    assert list(target.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused_before_the_work(tmp_path, capsys, no_work):
    target = tmp_path / "ro"
    target.mkdir()
    target.chmod(0o555)
    try:
        code, _, err = cli(capsys, *commands(tmp_path, target)["rsp"])
    finally:
        target.chmod(0o755)
    one_line_refusal(code, err, str(target))


@pytest.mark.parametrize("command", ["run", "sweep", "rsp"])
def test_no_room_is_refused_before_the_work(
    command, tmp_path, capsys, monkeypatch, no_work
):
    """A file system with less room than the outputs need is refused before any
    work, in one line with the sizes."""
    target = tmp_path / "full"
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=20_000))
    code, _, err = cli(capsys, *commands(tmp_path, target)[command])
    one_line_refusal(code, err, "only 20 kB is free")


def test_an_unknown_live_plot_format_is_refused_when_the_scene_is_read(
    tmp_path, capsys, no_work
):
    """live_plot = "live.xyz" is an input error of the scene file: refused when it
    is read, naming the formats; no folder and no .unfinished are left."""
    text = SCENE.replace(
        'accuracy = "fast"', 'accuracy = "fast"\nlive_plot = "live.xyz"'
    )
    with pytest.raises(SceneError, match=r"'\.xyz' is not an image format") as err:
        load_scene(text)
    assert "\n" not in str(err.value)
    out = tmp_path / "out"
    code, _, err = cli(capsys, "run", write(tmp_path, text), "--out", out)
    one_line_refusal(code, err, "live.xyz", ".png")
    assert not out.exists()


def test_force_replaces_exactly_the_earlier_set(tmp_path, capsys):
    """A run with figures, then one without them into the same folder with
    --force: the folder holds the second set only (the first run's result.png and
    kymograph.png went with it, by its summary.json); a sweep with parquet, then
    without: no sweep.parquet is left."""
    out = tmp_path / "out"
    assert cli(capsys, "run", write(tmp_path), "--out", out)[0] == 0
    assert (out / "result.png").exists() and (out / "kymograph.png").exists()
    second = write(tmp_path, SCENE + "png = false\n", "second.toml")
    assert cli(capsys, "run", second, "--out", out, "--force")[0] == 0
    summary = check_outputs(out)
    files = {p.name for p in out.iterdir() if p.is_file()}
    assert files == {*summary["files"], "summary.json"}
    assert "result.png" not in files and "kymograph.png" not in files
    grid = ["--grid", "l0=0.7,0.8", "--accuracy", "fast"]
    sw = tmp_path / "sw"
    assert cli(capsys, "sweep", second, *grid, "--out", sw, "--parquet")[0] == 0
    assert (sw / "sweep.parquet").exists()
    assert cli(capsys, "sweep", second, *grid, "--out", sw, "--force")[0] == 0
    listed = json.loads((sw / "sweep.json").read_text())["files"]
    assert not (sw / "sweep.parquet").exists()
    assert {p.name for p in sw.iterdir() if p.is_file()} == {*listed, "sweep.json"}


def _full_disk_for(monkeypatch, folder: Path):
    """Simulate ENOSPC in every (atomic) write of a file in `folder`'s tree."""
    real = Path.write_text

    def write_text(self, *args, **kwargs):
        if self.name.startswith(io.TEMP_PREFIX) and folder in self.parents:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", write_text)


def test_a_full_disk_is_one_line_and_keeps_the_earlier_set(
    tmp_path, capsys, monkeypatch
):
    """A forced run finds the disk full while it builds its outputs: one line
    saying so and naming the file, and the earlier complete set is still there,
    byte for byte, with no temporary file."""
    out = tmp_path / "out"
    scene = write(tmp_path)
    assert cli(capsys, "run", scene, "--out", out)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    _full_disk_for(monkeypatch, out)
    code, _, err = cli(capsys, "run", scene, "--out", out, "--force")
    one_line_refusal(code, err, "the file system is full", "kept")
    monkeypatch.undo()
    check_outputs(out)
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_a_full_disk_in_the_kymograph_stream_is_one_line(tmp_path, capsys, monkeypatch):
    """HDF5 reports a full disk in a message of several lines; the run says it in
    one, and keeps the completed steps for --resume."""
    from epply_pde.protocols import runner

    real = runner.kymograph_storage

    def storage(path):
        s = real(path)

        def append(*args, **kwargs):
            raise OSError(
                errno.ENOSPC, "Write failed\n, filename = 'x.h5'\n errno = 28"
            )

        s.append = append
        return s

    monkeypatch.setattr(runner, "kymograph_storage", storage)
    out = tmp_path / "out"
    code, _, err = cli(capsys, "run", write(tmp_path), "--out", out)
    one_line_refusal(code, err, "the file system is full")
    assert (out / ".unfinished" / "manifest.json").exists()


def test_a_second_writer_is_refused_naming_the_holder(tmp_path):
    """While a folder is locked (here by this process), a run and a sweep into it
    are refused at once, naming the holder's pid, host and start time."""
    out = tmp_path / "out"
    with FolderLock(out):
        for attempt in (
            lambda: run_scene(write(tmp_path), out),
            lambda: sweeps.sweep(write(tmp_path), {"l0": [0.8]}, out=out),
        ):
            with pytest.raises(SceneError) as err:
                attempt()
            msg = str(err.value)
            assert f"pid {os.getpid()}" in msg and socket.gethostname() in msg
            assert "started" in msg and "\n" not in msg
    assert not (out / LOCK).exists()  # released at the end


def test_a_stale_lock_is_taken_over_saying_so(tmp_path):
    """A lock file left by a run that was killed (its process is gone; the kernel
    released its flock): the next run takes the folder over and says whose lock it
    was."""
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(dead.stdout)
    info = {"pid": pid, "host": "lab-pc", "started": "2026-01-02 03:04:05 UTC",
            "what": "sweep"}  # fmt: skip
    (out / LOCK).write_text(json.dumps(info) + "\n")
    with pytest.warns(UserWarning, match=f"took over the lock left by epply sweep "
                      rf"\(pid {pid}, host lab-pc, started 2026-01-02"):  # fmt: skip
        run_scene(write(tmp_path), out)
    check_outputs(out)


def _interrupted(tmp_path, monkeypatch, after=20.0):
    """A run interrupted in its reading (model time `after`): three steps done."""
    real = Engine.advance

    def advance(self, lat, t_end):
        real(self, lat, t_end)
        if lat.t > after:
            raise KeyboardInterrupt

    monkeypatch.setattr(Engine, "advance", advance)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_scene(write(tmp_path), out)
    monkeypatch.undo()
    return out, out / ".unfinished"


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The uninterrupted run's result.csv."""
    tmp = tmp_path_factory.mktemp("clean")
    run_scene(write(tmp), tmp / "out")
    return (tmp / "out" / "result.csv").read_text()


def test_a_damaged_checkpoint_reruns_its_step_saying_so(
    tmp_path, capsys, monkeypatch, clean
):
    """The newest checkpoint truncated after an interrupt: --resume says so,
    resumes from the one before (the step after it runs again) and ends with the
    clean run's numbers, bit for bit."""
    out, staging = _interrupted(tmp_path, monkeypatch)
    ckpt = staging / "checkpoint.npz"
    assert (staging / PREVIOUS).exists()
    ckpt.write_bytes(ckpt.read_bytes()[: ckpt.stat().st_size // 2])
    code, text, err = cli(capsys, "run", write(tmp_path), "--out", out, "--resume")
    assert code == 0, err
    assert "is damaged" in text and "step 2 runs again" in text
    check_outputs(out)
    assert (out / "result.csv").read_text() == clean


@pytest.mark.parametrize("damage", ["both_checkpoints", "a_kymograph_file"])
def test_damage_with_nothing_to_fall_back_on_is_refused_before_the_work(
    damage, tmp_path, capsys, monkeypatch
):
    """Both checkpoints damaged, or the frames file of a completed step
    truncated: --resume refuses in one line, before any work, with the fix."""
    out, staging = _interrupted(tmp_path, monkeypatch)
    if damage == "both_checkpoints":
        for name in ("checkpoint.npz", PREVIOUS):
            f = staging / name
            data = bytearray(f.read_bytes())
            data[len(data) // 3] ^= 0xFF  # one flipped byte: the checksum tells
            f.write_bytes(bytes(data))
    else:
        f = staging / "kymograph_step1.h5"
        f.write_bytes(f.read_bytes()[:1000])
    monkeypatch.setattr(Engine, "advance", lambda *a: (_ for _ in ()).throw(
        AssertionError("the run started")))  # fmt: skip
    code, _, err = cli(capsys, "run", write(tmp_path), "--out", out, "--resume")
    one_line_refusal(code, err, "is damaged", "--force")


def test_a_damaged_sweep_point_is_computed_again_saying_so(tmp_path, capsys):
    """A point file of an interrupted sweep that is truncated, or that holds
    another point's record, is computed again (the log says so); the table is the
    clean sweep's."""
    scene = write(tmp_path)
    grid = {"l0": [0.7, 0.8]}
    clean = sweeps.sweep(scene, grid, out=tmp_path / "a", workers=1)
    files = sorted((tmp_path / "a" / "points").glob("*.json"))
    files[0].write_text(files[0].read_text()[:30])
    other = json.loads(files[1].read_text())
    other["params"] = {"l0": 0.5}
    files[1].write_text(json.dumps(other))
    lines = []
    res = sweeps.sweep(scene, grid, out=tmp_path / "a", workers=1, force=True,
                       log=lines.append)  # fmt: skip
    assert res.computed == 2 and sum("is damaged" in ln for ln in lines) == 2
    for col, values in clean.table.items():
        assert np.array_equal(res.table[col], values), col


def test_an_internal_error_is_one_line_at_exit_2(tmp_path, capsys, monkeypatch):
    """An exception the code does not expect (a bug) still ends in one line at
    exit 2, without a traceback, saying how to see it."""
    monkeypatch.setattr(Protocol, "run", lambda *a, **k: 1 / 0)
    code, _, err = cli(capsys, "run", write(tmp_path), "--out", tmp_path / "o")
    one_line_refusal(
        code, err, "internal error (ZeroDivisionError", "EPPLY_TRACEBACK=1"
    )

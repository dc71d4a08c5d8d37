"""Scene files: physical units, presets, bad input, atomic outputs, resumable runs."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.special import erf

import epply_pde as ep
from epply_pde import scenes
from epply_pde.cli import main
from epply_pde.protocols import (
    Hold,
    Protocol,
    Relax,
    ResidualStressProbe,
    Shear,
    StepStrain,
)
from epply_pde.scenes import SceneError, load_scene, run_scene

EXAMPLES = Path(__file__).parent.parent / "examples" / "scenes"


def yield_stress(l0):
    """The end-matter yield stress [Owens 2025], written out independently."""
    return 0.5 * (1 - l0**2) + l0 * math.exp(-0.5 / l0**2) / (
        math.sqrt(2 * math.pi) * erf(1 / (l0 * math.sqrt(2)))
    )


# tau0 = 0.5 s makes every conversion exact in binary: the scene below is the probe
# ResidualStressProbe(0.01, 1, 0.01, 1e4) of the young foam, bit for bit
PROBE = """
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
accuracy = "fast"

[output]
kymograph = true
"""


def write_scene(tmp_path, text=PROBE, name="probe.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def foam():
    return ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)


@pytest.fixture
def reference(foam):
    """The uninterrupted probe in model units, through Protocol.run in one go."""
    return ResidualStressProbe(0.01, 1.0, 0.01, 1e4).run(foam, accuracy="fast")


def test_scene_is_the_model_unit_protocol(tmp_path, foam, reference):
    scene = load_scene(write_scene(tmp_path))
    assert scene.model == foam
    sigma_model = yield_stress(0.8)
    assert scene.scaling.stress_scale == pytest.approx(12 / sigma_model, rel=1e-14)
    assert scene.sigma_y == pytest.approx(12.0, rel=1e-14)
    res = run_scene(scene, tmp_path / "out")
    # run step by step with checkpoints, the result is Protocol.run's, bit for bit
    for col in ("time", "strain", "stress", "shear_rate", "yield_rate", "mass"):
        assert np.array_equal(res.result[col], reference[col]), col
    assert np.array_equal(res.result["step"], reference["step"])
    assert [s.rows for s in res.result.steps] == [s.rows for s in reference.steps]
    # the CSV is in seconds and pascals, and says so in its header
    csv = tmp_path / "out" / "result.csv"
    header = csv.read_text().splitlines()[0].split(",")
    assert header[:5] == ["time_s", "step", "step_time_s", "strain", "stress_Pa"]
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert np.allclose(data[:, 0], 0.5 * reference["time"], rtol=1e-11, atol=0)
    scale = 12 / sigma_model
    assert np.allclose(data[:, 4], scale * reference["stress"], rtol=1e-11, atol=1e-14)
    t, s = reference.reading()
    reading = np.loadtxt(tmp_path / "out" / "reading.csv", delimiter=",", skiprows=1)
    assert np.allclose(reading[:, 0], 0.5 * t, rtol=1e-11)
    assert np.allclose(reading[:, 1], scale * s, rtol=1e-11)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["tau0_s"] == 0.5
    assert summary["reading"]["stress_max_Pa"] == pytest.approx(scale * s.max())
    # the kymograph of the reading streams to HDF5 and carries the scales
    import h5py

    with h5py.File(tmp_path / "out" / "kymograph_step3.h5") as f:
        assert json.loads(f.attrs["tau0_s"]) == 0.5
        assert f["data"].shape[0] == len(reference.step_table("relax")["time"])
    assert not (tmp_path / "out" / scenes.UNFINISHED).exists()


def test_units_convert_exactly(tmp_path):
    text = PROBE.replace(
        """steps = [
    "shear at 0.02 1/s until steady",""",
        """steps = [
    "shear at 0.02 1/s for 1 min",
    "oscillate 20 % at 0.1 Hz for 3 cycles",
    "hold stress 300 mPa for 2 ms",""",
    )
    steps = load_scene(write_scene(tmp_path, text)).protocol().steps
    scale = 12 / yield_stress(0.8)
    assert isinstance(steps[0], Shear)
    assert steps[0].rate == pytest.approx(0.01) and steps[0].duration == 120.0
    assert steps[1].amplitude == pytest.approx(0.2)
    assert steps[1].omega == pytest.approx(2 * math.pi * 0.1 * 0.5)
    assert steps[2].stress == pytest.approx(0.3 / scale) and steps[2].duration == 4e-3
    assert isinstance(steps[4], StepStrain) and steps[4].strain == 0.01
    assert isinstance(steps[-1], Relax) and steps[-1].duration == 1e4


def test_strings_and_tables_are_the_same_scene(tmp_path):
    tables = PROBE.replace(
        """steps = [
    "shear at 0.02 1/s until steady",
    "hold stress 0 Pa for 0.5 s",
    "step 1 %",
    "relax for 5e3 s",
]""",
        """steps = [
    { kind = "shear", rate = 0.02, until_steady = true },
    { kind = "hold", stress = "0 Pa", duration = 0.5 },
    { kind = "step", strain = 0.01 },
    { step = "relax for 5e3 s" },
]""",
    )
    a = load_scene(write_scene(tmp_path))
    b = load_scene(write_scene(tmp_path, tables, "tables.toml"))
    assert a.fingerprint() == b.fingerprint()
    assert a.protocol().steps == b.protocol().steps
    # the TOML writer round-trips a scene built in Python
    c = scenes.Scene.from_dict(__import__("tomllib").loads(scenes.dumps_toml(b.data)))
    assert c.fingerprint() == b.fingerprint()


def test_materials_are_the_papers(capsys):
    # [Owens 2025, SI table and captions]: (nu, eps, l0, tau0 [s], sigma_y [Pa])
    paper = {
        "young_foam": (2, 0.007, 0.8, 22, 12),
        "old_foam": (2, 5e-4, 0.35, 22, 10),
        "carbopol": (2, 0.01, 0.65, 44, 10),
        "carbopol_mixed": (2, 0.0034, 0.5, 44, 1),
    }
    assert set(scenes.available_materials()) == set(paper)
    for name, (nu, eps, l0, tau0, sigma_y) in paper.items():
        s = load_scene(name)
        p = s.model.parameters
        assert (p["nu"], p["eps"], p["l0"]) == (nu, eps, l0), name
        assert s.scaling.tau0 == tau0 and s.sigma_y == pytest.approx(sigma_y)
        probe = s.probe_parameters()
        assert set(probe) == {"rate", "t_train", "step", "t_read"}, name
        steps = s.protocol().steps
        # conditioning at 0.01 and t_train = 1 in model units [Owens 2025, SI]
        assert steps[0].rate == pytest.approx(0.01, rel=1e-7)
        assert isinstance(steps[1], Hold) and steps[1].duration == pytest.approx(1.0)
        assert steps[1].stress == 0.0
    code, out, _ = run_cli(capsys, "materials")
    assert code == 0
    assert [line.split()[0] for line in out.splitlines()[:4]] == sorted(paper)
    code, out, _ = run_cli(capsys, "materials", "--show", "old_foam")
    assert code == 0 and "eps = 5e-4" in out
    assert load_scene(out).fingerprint() == (load_scene("old_foam").fingerprint())


def test_run_a_preset_by_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, "run", "young_foam", "--accuracy", "fast")
    assert code == 0 and err == ""
    assert "reading:" in out and (tmp_path / "young_foam" / "kymograph.png").exists()
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    data = np.loadtxt(
        tmp_path / "young_foam" / "reading.csv", delimiter=",", skiprows=1
    )
    probe = ResidualStressProbe(4.5454545e-4 * 22, 1, 0.01, 1e4)
    grid = probe.protocol.grid_for(model, "fast")  # the scene's grid
    expected = probe.reading_stress(model, data[:, 0] / 22, accuracy="fast", grid=grid)
    assert np.allclose(data[:, 1], 12 / yield_stress(0.8) * expected, rtol=1e-10)
    # the paper's anomaly: the stress rises after a small step, then relaxes
    assert data[:, 1].max() > 3 * data[0, 1] and data[-1, 1] < 1e-3 * data[0, 1]


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_example_scenes_run(path, tmp_path):
    res = run_scene(path, tmp_path / "out", accuracy="fast")
    assert np.allclose(res.result["mass"], 1.0, atol=1e-9)  # conservation
    tab = res.table()
    if path.stem == "cessation_carbopol":
        # sheared to a strain of 44: the reading starts from the steady stress
        gdot = 0.44 * 44
        steady = (
            ep.flow_curve(res.scene.model, [gdot])[0] * res.scene.scaling.stress_scale
        )
        first = tab["stress_Pa"][tab["step"] == 1][0]
        assert first == pytest.approx(steady, rel=2e-3)
    if path.stem == "creep_recovery_foam":
        # the applied stresses are held exactly (stress control)
        hold = tab["stress_Pa"][(tab["step"] == 0) & (tab["step_time_s"] > 0)]
        assert np.allclose(hold, 5.0, rtol=1e-9)


BASE = """
[material]
well = "power_law"
nu = 2
eps = 0.007
l0 = 0.8
tau0 = "22 s"
sigma_y = "12 Pa"
"""
STEPS = '[protocol]\nsteps = ["step 1 %", "relax for 10 s"]\n'


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "is empty"),
        (BASE + "[protocol\nsteps = []", "not valid TOML"),
        (BASE + "[protocol\nsteps = []", "line 9"),
        (STEPS, "no [material] section"),
        (BASE, "no [protocol] section"),
        (BASE + STEPS + "[outputs]\n", "unknown key 'outputs'; the known keys are"),
        (BASE + "l00 = 1\n" + STEPS, "unknown key 'l00'"),
        (BASE.replace("power_law", "power") + STEPS, "unknown well 'power'; known"),
        (
            BASE.replace("l0 = 0.8", "l0 = -0.8") + STEPS,
            "l0 -0.8 must be zero or positive",
        ),
        (BASE.replace("0.007", "nan") + STEPS, "eps nan is not finite"),
        (BASE.replace("0.007", "-inf") + STEPS, "eps -inf is not finite"),
        (BASE.replace('"22 s"', "inf") + STEPS, "tau0 inf is not finite"),
        (BASE.replace('"22 s"', '"22 Pa"') + STEPS, "'Pa' is a unit of stress"),
        (BASE.replace('tau0 = "22 s"', "") + STEPS, "needs tau0"),
        (BASE.replace("l0 = 0.8", "") + STEPS, "needs l0"),
        (BASE + 'stress_scale = "3 Pa"\n' + STEPS, "not both"),
        (BASE.replace('"12 Pa"', '"12 s"') + STEPS, "'s' is a unit of time"),
        (BASE + STEPS.replace("1 %", "3 s"), "('step 3 s') strain: '3 s': 's' is a"),
        (BASE + STEPS.replace("10 s", "10"), "has no unit"),
        (BASE + STEPS.replace("10 s", "-10 s"), "duration -10 must be positive"),
        (BASE + STEPS.replace("10 s", "10 Pa"), "'Pa' is a unit of stress"),
        (BASE + STEPS.replace("step 1 %", "wiggle 1 %"), "the steps are: shear, hold"),
        (BASE + STEPS.replace("step 1 %", "shear 1 1/s"), "shear at RATE 1/s until"),
        (BASE + STEPS.replace("step 1 %", "hold stress 1 kN for 1 s"), "unknown unit"),
        (BASE + STEPS.replace("step 1 %", "shear at 0 1/s until steady"), "never"),
        (BASE + '[protocol]\nsteps = [{kind = "relx"}]', "the kinds are: shear"),
        (BASE + '[protocol]\nsteps = [{kind = "relax", time = 1}]', "key 'time'"),
        (BASE + "[protocol]\nsteps = []", "needs steps"),
        (
            BASE + '[protocol]\nsteps = [{step = "relax for 9 s", '
            "record = {times = [1, 5, 3]}}]",
            "strictly increasing; 3 s follows 5 s",
        ),
        (
            BASE + '[protocol]\nsteps = [{step = "relax for 9 s", '
            "record = {times = [1, 50]}}]",
            "beyond the step duration",
        ),
        (BASE + STEPS + '[run]\naccuracy = "quick"\n', "unknown accuracy 'quick'"),
        (BASE + STEPS + "[run]\nrtol = -1\n", "rtol -1 must be positive"),
        (BASE + STEPS + '[output]\npng = "yes"\n', "png = 'yes' must be true or false"),
        (
            BASE.replace("power_law", "smoothed").replace("nu = 2\n", "") + STEPS,
            "give stress_scale",
        ),
    ],
)
def test_bad_scenes_fail_in_one_line(tmp_path, capsys, text, words):
    path = write_scene(tmp_path, text, "bad.toml")
    code, out, err = run_cli(capsys, "run", path, "--out", tmp_path / "o")
    assert code == 2
    assert err.startswith("epply: error: ") and err.count("\n") == 1, err
    assert words in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing is written for a bad scene


@pytest.mark.parametrize(
    "args, words",
    [
        (["run", "nope.toml"], "no such scene file"),
        (["run", "young_fom"], "the materials are: carbopol, carbopol_mixed"),
        (["run", "young_foam", "--accuracy", "quick"], "use one of fast, default"),
        (["run", "young_foam", "--rtol", "nan"], "--rtol nan must be a positive"),
        (["run", "young_foam", "--rtol", "-1"], "--rtol -1.0 must be a positive"),
        (["run", "young_foam", "--resume", "--force"], "not both"),
        (["materials", "--show", "nope"], "unknown material 'nope'"),
    ],
)
def test_bad_flags_fail_in_one_line(tmp_path, capsys, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(capsys, *args)
    assert code == 2 and words in err and err.count("\n") == 1, err


def test_existing_outputs_are_kept_without_force(tmp_path, capsys, monkeypatch):
    path = write_scene(tmp_path)
    out = tmp_path / "out"
    assert run_cli(capsys, "run", path, "--out", out)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    calls = []
    real_run = Protocol.run
    monkeypatch.setattr(
        Protocol, "run", lambda *a, **k: calls.append(1) or real_run(*a, **k)
    )
    code, _, err = run_cli(capsys, "run", path, "--out", out)
    assert code == 2 and "exists; pass --force" in err
    assert calls == []  # checked before anything ran
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before

    # a forced run that fails half way leaves the earlier results, and no debris
    def fail(self, run):
        raise RuntimeError("the solver broke")

    monkeypatch.setattr(StepStrain, "apply", fail)
    code, _, err = run_cli(capsys, "run", path, "--out", out, "--force")
    assert code == 2 and "the solver broke" in err
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == before  # the same files, unchanged, and no temporary ones


def _interrupt_after(monkeypatch, after):
    """Ctrl-C inside the engine, once the model time passes `after`."""
    from epply_pde.engine import Engine

    advance = Engine.advance

    def interrupting(self, lat, t_end):
        advance(self, lat, t_end)
        if lat.t > after:
            raise KeyboardInterrupt

    monkeypatch.setattr(Engine, "advance", interrupting)


def test_interrupted_run_resumes_to_the_same_result(
    tmp_path, capsys, monkeypatch, reference
):
    import h5py

    path = write_scene(tmp_path)
    out = tmp_path / "out"
    # interrupt the reading at model time 3 (it starts at 1, after the training)
    _interrupt_after(monkeypatch, 3.0)
    with pytest.raises(KeyboardInterrupt):
        run_scene(path, out)
    staging = out / scenes.UNFINISHED
    with np.load(staging / "checkpoint.npz") as z:  # the three completed steps
        assert len(json.loads(str(z["meta"]))["steps"]) == 3
    assert not (out / "result.csv").exists()  # no outputs of an unfinished run
    # the HDF5 frames recorded so far are kept, complete and readable
    with h5py.File(staging / "kymograph_step1.h5") as f:
        assert f["data"].shape[0] > 1
    with h5py.File(staging / "kymograph_step3_partial.h5") as f:
        frames = f["data"].shape[0]
    assert 1 < frames < len(reference.step_table("relax")["time"])
    # a fresh run refuses to discard the unfinished one
    monkeypatch.undo()
    code, _, err = run_cli(capsys, "run", path, "--out", out)
    assert code == 2 and "--resume" in err
    res = run_scene(path, out, resume=True)
    assert res.resumed_from == 3
    for col in ("time", "strain", "stress", "yield_rate", "mass", "step"):
        assert np.array_equal(res.result[col], reference[col]), col
    assert np.array_equal(res.result.final.P, reference.final.P)
    assert (out / "kymograph_step3.h5").exists() and not staging.exists()


def test_ctrl_c_from_the_cli_says_how_to_resume(tmp_path, capsys, monkeypatch):
    path = write_scene(tmp_path)

    def interrupt(self, run):
        raise KeyboardInterrupt

    monkeypatch.setattr(StepStrain, "apply", interrupt)
    code, _, err = run_cli(capsys, "run", path, "--out", tmp_path / "o")
    assert code == 130 and "--resume" in err
    monkeypatch.undo()
    # a changed scene cannot resume the run of another one
    other = write_scene(tmp_path, PROBE.replace("step 1 %", "step 2 %"), "b.toml")
    code, _, err = run_cli(capsys, "run", other, "--out", tmp_path / "o", "--resume")
    assert code == 2 and "different scene" in err
    code, _, err = run_cli(
        capsys,
        "run",
        path,
        "--out",
        tmp_path / "o",
        "--resume",
        "--accuracy",
        "default",
    )
    assert code == 2 and "resume with --accuracy fast" in err
    code, _, err = run_cli(capsys, "run", path, "--out", tmp_path / "x", "--resume")
    assert code == 2 and "no unfinished run" in err
    code, out, _ = run_cli(capsys, "run", path, "--out", tmp_path / "o", "--resume")
    assert code == 0 and "resumed after 2 completed steps" in out


def test_scene_replace_checks_names_and_values(tmp_path):
    scene = load_scene(write_scene(tmp_path))
    assert scene.parameters() == {
        "nu": "", "eps": "", "l0": "", "l_y": "", "modulus": "", "tau0": "s",
        "strain_scale": "", "sigma_y": "Pa", "rate": "1/s", "t_train": "s",
        "step": "", "t_read": "s",
    }  # fmt: skip
    s2 = scene.replace(l0=0.5, t_train=2.0, step=0.03)
    steps = s2.protocol().steps
    assert s2.model.l0 == 0.5 and steps[1].duration == 4.0 and steps[2].strain == 0.03
    assert s2.sigma_y == pytest.approx(12.0)  # the measured yield stress stays
    assert load_scene(s2.to_toml()).fingerprint() == s2.fingerprint()  # written back
    with pytest.raises(SceneError, match="no parameter 'tau'; the parameters are"):
        scene.replace(tau=1)
    with pytest.raises(SceneError, match="l0 -1 must be zero or positive"):
        scene.replace(l0=-1)
    not_a_probe = load_scene(write_scene(tmp_path, BASE + STEPS, "relax.toml"))
    assert set(not_a_probe.probe_parameters()) == {"step", "t_read"}
    with pytest.raises(SceneError, match="need a residual stress probe"):
        not_a_probe.replace(rate=1.0)


# ----------------------------------------------------------------- the user guide

GUIDE = Path(__file__).parent.parent / "docs" / "guide"


def code_blocks(page, language):
    """The fenced code blocks of one language on a guide page."""
    import re

    text = (GUIDE / page).read_text()
    return re.findall(rf"```{language}\n(.*?)```", text, re.S)


def run_python(tmp_path, code, env_path=None):
    import os
    import subprocess
    import sys

    env = dict(os.environ, MPLBACKEND="Agg")
    if env_path:
        env["PYTHONPATH"] = os.pathsep.join([str(env_path), env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


# the guide's Python blocks and commands run in tests/test_docs.py


def test_guide_plugin_package_works(tmp_path):
    """The plugin of docs/guide/plugins.md, installed as a distribution with its
    entry point, is found by name and runs a scene."""
    import tomllib

    module = next(b for b in code_blocks("plugins.md", "python") if "class " in b)
    project = next(b for b in code_blocks("plugins.md", "toml") if "[project]" in b)
    meta = tomllib.loads(project)
    ((name, target),) = meta["project"]["entry-points"]["epply_pde.wells"].items()
    package = target.split(":")[0]
    site = tmp_path / "site"
    (site / package).mkdir(parents=True)
    (site / package / "__init__.py").write_text(module)
    info = site / f"{package}-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {meta['project']['name']}\nVersion: 0.1.0\n"
    )
    (info / "entry_points.txt").write_text(f"[epply_pde.wells]\n{name} = {target}\n")
    material = next(b for b in code_blocks("plugins.md", "toml") if "[material]" in b)
    (tmp_path / "scene.toml").write_text(
        material + '[protocol]\nsteps = ["step 2 %", "relax for 4.4e4 s"]\n'
        '[run]\npreset = "fast"\n'
    )
    code = (
        "import sys; from epply_pde.cli import main; "
        "sys.exit(main(['run', 'scene.toml', '--out', 'o']))"
    )
    proc = run_python(tmp_path, code, env_path=site)
    assert proc.returncode == 0, proc.stderr[-2000:]
    # the (0,+) probe from the rest state: the reading starts at G * step exactly
    # (the rest state carries no stress) and relaxes
    data = np.loadtxt(tmp_path / "o" / "reading.csv", delimiter=",", skiprows=1)
    assert data[0, 1] == pytest.approx(25 * 0.02, rel=2e-3)
    assert data[-1, 1] < 0.1 * data[0, 1]
    bad = run_python(
        tmp_path,
        "import epply_pde as ep; ep.EPPLY.from_params('exponential', nu=2, l0=1)",
        env_path=site,
    )
    assert "does not take nu; its parameters are: width, tau, eps" in bad.stderr


def test_old_run_key_preset_works_with_a_note(tmp_path, capsys):
    """[run] preset = ... (now accuracy) still works for one release: one line on
    stderr from the CLI, a FutureWarning from the API, and the same scene."""
    old = write_scene(tmp_path, PROBE.replace('accuracy = "fast"', 'preset = "fast"'))
    new = write_scene(tmp_path, PROBE, "new.toml")
    with pytest.warns(FutureWarning, match="preset = 'fast' is now accuracy"):
        a = load_scene(old)
    b = load_scene(new)
    assert a.run_options == b.run_options and a.fingerprint() == b.fingerprint()
    code, out, err = run_cli(capsys, "run", old, "--out", tmp_path / "o")
    assert code == 0 and err.count("\n") == 1
    assert err.startswith("epply: note: ") and "is now accuracy" in err

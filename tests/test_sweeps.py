"""Sweeps: grids, exact reading curves per point, restarts, executors (Dask too)."""

import math

import numpy as np
import pytest
from scipy.special import erf

import epply_pde as ep
from epply_pde import sweeps
from epply_pde.cli import main
from epply_pde.protocols import Record, ResidualStressProbe
from epply_pde.sweeps import SweepError, parse_grid, sweep

# a young-foam probe with a short reading of 3 points per decade (cheap points);
# tau0 = 0.5 s keeps the unit conversions exact in binary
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
    { step = "relax for 500 s", record = { points = 3, first = "0.5 s" } },
]

[run]
accuracy = "fast"
"""
READING = Record(points=3, first=1.0)
GRID = ["l0=0.6,0.8", "eps=0.007,0.02"]


def yield_stress(l0):
    """The end-matter yield stress [Owens 2025], written out independently."""
    return 0.5 * (1 - l0**2) + l0 * math.exp(-0.5 / l0**2) / (
        math.sqrt(2 * math.pi) * erf(1 / (l0 * math.sqrt(2)))
    )


def on_grid(probe, model):
    """Run options for the probe on the grid a scene of the whole protocol uses."""
    return {"accuracy": "fast", "grid": probe.protocol.grid_for(model, "fast")}


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "probe.toml"
    path.write_text(SCENE)
    return path


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    path = tmp_path_factory.mktemp("serial") / "probe.toml"
    path.write_text(SCENE)
    return sweep(path, GRID, workers=1)


def test_parse_grid():
    g = parse_grid(["l0=0.3:0.9:7", "eps=1e-3:1e-1:3:log", "nu=1,2.5"])
    assert list(g) == ["l0", "eps", "nu"]
    assert np.allclose(g["l0"], [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9], rtol=1e-14)
    assert np.allclose(g["eps"], [1e-3, 1e-2, 1e-1], rtol=1e-14)
    assert g["nu"].tolist() == [1.0, 2.5]
    points = sweeps.grid_points({"a": [1, 2], "b": [3, 4, 5]})
    assert len(points) == 6 and points[1] == {"a": 1.0, "b": 4.0}  # a slowest


@pytest.mark.parametrize(
    "spec, words",
    [
        ("l0=0.3:0.9", "start:stop:count"),
        ("l0=0.3:0.9:0", "count '0' must be a positive integer"),
        ("l0=0.3:0.9:2.5", "count '2.5'"),
        ("eps=-1:1:3:log", "log spacing needs positive"),
        ("eps=1:2:3:lin", "start:stop:count[:log]"),
        ("l0=a,b", "'a' is not a number"),
        ("l0=nan", "not finite"),
        ("l0=", "empty value"),
        ("l0=1,,2", "empty value"),
        ("=1,2", "must look like"),
        ("l0", "must look like"),
        ("l0=1,1", "repeat"),
    ],
)
def test_bad_grids(spec, words):
    with pytest.raises(SweepError, match=words.replace("[", r"\[")):
        parse_grid([spec])


def test_each_point_is_the_exact_probe_reading(serial):
    """Every row equals the model-unit probe's fast reading, scaled to SI."""
    assert serial.columns == {"l0": "l0", "eps": "eps"}
    tab = serial.table
    assert list(tab) == ["point", "l0", "eps", "time_s", "stress_Pa"]
    t_model = READING.offsets(1e3)[1:]
    for k, (l0, eps) in enumerate(
        [(0.6, 0.007), (0.6, 0.02), (0.8, 0.007), (0.8, 0.02)]
    ):
        rows = tab["point"] == k
        assert np.all(tab["l0"][rows] == l0) and np.all(tab["eps"][rows] == eps)
        model = ep.EPPLY.from_params("power_law", nu=2, eps=eps, l0=l0)
        probe = ResidualStressProbe(0.01, 1.0, 0.01, 1e3, reading=READING)
        expected = probe.reading_stress(model, t_model, **on_grid(probe, model))
        assert np.array_equal(tab["time_s"][rows], 0.5 * t_model)
        scale = 12 / yield_stress(l0)  # sigma_y = 12 Pa is held fixed
        assert np.allclose(tab["stress_Pa"][rows], scale * expected, rtol=1e-12)
        s = serial.summary
        assert s["stress_max_Pa"][k] == pytest.approx(scale * expected.max(), rel=1e-12)
        assert s["time_at_max_s"][k] == 0.5 * t_model[np.argmax(expected)]
    # the anomaly grows as eps falls: the stress rises higher before it relaxes
    rise = serial.summary["stress_max_Pa"] / serial.summary["stress_first_Pa"]
    assert rise[0] > rise[1] > 1 and rise[2] > rise[3] > 1


def test_sweep_matches_a_scene_run(scene):
    """The fast reading of a point equals the time-stepped reading of `epply run`."""
    from epply_pde.scenes import load_scene, run_scene

    res = sweep(scene, {"t_train": [1.5]})
    assert res.columns == {"t_train": "t_train_s"}
    changed = load_scene(scene).replace(t_train=1.5)
    assert changed.protocol().steps[1].duration == 3.0  # model units
    t, s = run_scene(changed, write=False).reading()
    assert np.allclose(res.table["time_s"], t, rtol=1e-14)
    assert np.allclose(res.table["stress_Pa"], s, rtol=1e-12, atol=1e-14)


def test_probe_parameters_and_scales(scene):
    res = sweep(scene, ["step=0.003,0.03", "tau0=0.5,2"])
    assert list(res.table)[1:3] == ["step", "tau0_s"]
    t_read = 500.0
    for k, (step, tau0) in enumerate(
        [(0.003, 0.5), (0.003, 2), (0.03, 0.5), (0.03, 2)]
    ):
        rows = res.table["point"] == k
        # the protocol stays in seconds: rates and times change in model units
        probe = ResidualStressProbe(
            0.02 * tau0, 0.5 / tau0, step, t_read / tau0,
            reading=Record(points=3, first=0.5 / tau0),
        )  # fmt: skip
        model = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
        t = res.table["time_s"][rows] / tau0
        expected = probe.reading_stress(model, t, **on_grid(probe, model))
        assert np.allclose(
            res.table["stress_Pa"][rows], 12 / yield_stress(0.8) * expected
        )


def test_interrupted_sweep_skips_finished_points(scene, tmp_path, monkeypatch, serial):
    out = tmp_path / "sweep"
    real = sweeps.evaluate_point
    calls = []

    def flaky(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(sweeps, "evaluate_point", flaky)
    with pytest.raises(KeyboardInterrupt):
        sweep(scene, GRID, out=out, workers=1)
    assert len(list((out / "points").glob("*.json"))) == 2
    assert not (out / "sweep.csv").exists()
    calls.clear()
    res = sweep(scene, GRID, out=out, workers=1)
    assert (res.computed, res.reused, len(calls)) == (2, 2, 2)
    for col, values in serial.table.items():
        assert np.array_equal(res.table[col], values), col
    data = np.genfromtxt(out / "sweep.csv", delimiter=",", names=True)
    assert np.allclose(data["stress_Pa"], serial.table["stress_Pa"], rtol=1e-11)
    # a finished sweep is not overwritten without force; with force, nothing reruns
    with pytest.raises(FileExistsError, match="pass --force"):
        sweep(scene, GRID, out=out, workers=1)
    assert sweep(scene, GRID, out=out, workers=1, force=True).computed == 0


def test_local_processes_match_serial(scene, serial):
    res = sweep(scene, GRID, workers=2)
    for col, values in serial.table.items():
        assert np.array_equal(res.table[col], values), col


def test_dask_cluster_matches_serial(scene, serial):
    distributed = pytest.importorskip(
        "distributed", reason="dask.distributed is not installed: pip install '.[dask]'"
    )
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        res = sweep(scene, GRID, executor=client.get_executor())
    assert res.computed == 4
    for col, values in serial.table.items():
        assert np.array_equal(res.table[col], values), col


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_sweep_and_parquet(scene, tmp_path, capsys, serial):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed")
    out = tmp_path / "s"
    args = ["sweep", scene, "--grid", *GRID, "--out", out, "--workers", 1]
    code, text, err = run_cli(capsys, *args, "--parquet")
    assert code == 0 and err == "" and "4 points (4 computed, 0 reused)" in text
    header = (out / "summary.csv").read_text().splitlines()[0]
    assert header.startswith("point,l0,eps,stress_first_Pa,stress_max_Pa")
    table = pq.read_table(out / "sweep.parquet").to_pydict()
    assert np.array_equal(table["stress_Pa"], serial.table["stress_Pa"])
    code, _, err = run_cli(capsys, *args)
    assert code == 2 and "exists; pass --force" in err


@pytest.mark.parametrize(
    "grid, extra, words",
    [
        (["tau=1,2"], [], "cannot sweep 'tau'; the parameters of scene"),
        (["l0=-0.5,0.5"], [], "point 0 (l0=-0.5): l0 -0.5 must be zero or positive"),
        (["eps=1e-3:1e-1:3:log"], ["--times", 10, 1], "strictly increasing"),
        (["eps=1e-3"], ["--times", 10, 1e4], "beyond the last step"),
        (["eps=1e-3"], ["--workers", 0], "--workers 0 must be at least 1"),
        (["eps=1e-3"], ["--accuracy", "slow"], "use one of fast, default"),
        (["l0=0.5", "l0=0.6"], [], "given twice"),
    ],
)
def test_cli_sweep_bad_input(scene, tmp_path, capsys, grid, extra, words):
    args = ["sweep", scene, "--grid", *grid, "--out", tmp_path / "o", *extra]
    code, _, err = run_cli(capsys, *args)
    assert code == 2 and words in err and err.count("\n") == 1, err


def test_probe_parameter_of_a_scene_that_is_no_probe(tmp_path):
    path = tmp_path / "creep.toml"
    path.write_text(
        SCENE.split("[protocol]")[0]
        + '[protocol]\nsteps = ["hold stress 1 Pa for 1 s"]\n'
    )
    with pytest.raises(SweepError, match="is no residual stress probe"):
        sweep(path, ["rate=1,2"])
    # a scene that ends in another step records that step's stress
    res = sweep(path, ["l0=0.8"])
    assert np.allclose(res.table["stress_Pa"], 1.0, rtol=1e-9)  # the held stress


def test_a_grid_beyond_the_limits_is_refused_before_any_point(scene, monkeypatch):
    """Work that grows with the grid is bounded (issue 21, class 3): a grid of
    more points than MAX_POINTS, or a table of more rows than MAX_TABLE_ROWS, is
    refused in one line before a single point is built or run; a range whose
    count alone is too large is refused before its values are made."""
    built = []
    monkeypatch.setattr(sweeps, "evaluate_point", lambda *a, **k: built.append(1))
    monkeypatch.setattr(sweeps, "grid_points", lambda g: built.append(1) or [])
    side = int(sweeps.MAX_POINTS**0.5) + 1
    big = {"l0": np.linspace(0.5, 0.9, side), "eps": np.geomspace(1e-3, 1e-2, side)}
    with pytest.raises(SweepError, match="more than the limit of") as err:
        sweep(scene, big)
    assert "\n" not in str(err.value)
    times = np.geomspace(1e-2, 1e2, 1000)
    grid = {"l0": np.linspace(0.5, 0.9, sweeps.MAX_TABLE_ROWS // 1000 + 1)}
    with pytest.raises(SweepError, match="rows"):
        sweep(scene, grid, times=times)
    with pytest.raises(SweepError, match="values, more than the limit"):
        parse_grid(f"l0=0.5:0.9:{10**9}")
    assert built == []


def test_a_sweep_shows_its_progress(scene, tmp_path):
    """Each finished point is a line with how many are done and the time left."""
    lines = []
    sweep(scene, {"l0": [0.7, 0.8]}, out=tmp_path / "s", workers=1, log=lines.append)
    assert lines[0].startswith("sweep of ") and "2 to compute" in lines[0]
    assert "1/2 done" in lines[1] and "s left" in lines[1]
    assert "2/2 done, ~0 s left" in lines[2]

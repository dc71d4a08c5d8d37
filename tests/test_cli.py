"""The epply command line: outputs, and one-line errors for bad input."""

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.cli import main

FOAM = ["--well", "power_law", "--nu", "2", "--eps", "0.007", "--l0", "0.8"]


def run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_flow_curve(tmp_path, capsys):
    csv = tmp_path / "fc.csv"
    code, out, err = run(
        capsys, "flow-curve", "--well", "power_law", "--nu", 2, "--eps", 0,
        "--l0", 0.65, "--rates", 1e-3, 1, 100, "--csv", csv,
        "--plot", tmp_path / "fc.png",
    )  # fmt: skip
    assert code == 0 and err == ""
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    header = csv.read_text().splitlines()[0]
    assert header == "shear_rate,stress"
    model = ep.EPPLY.from_params("power_law", nu=2, l0=0.65)
    assert np.allclose(data[:, 1], ep.flow_curve(model, data[:, 0]), rtol=1e-11)
    assert (tmp_path / "fc.png").exists()


def test_negative_numbers_in_any_notation(tmp_path, capsys):
    """'-1e-2' and '-inf' are values, not flags (argparse alone only knows '-0.01').

    The rates in scientific notation, both signs: the curve is odd in the rate."""
    csv = tmp_path / "fc.csv"
    code, _, err = run(
        capsys, "flow-curve", "--well", "power_law", "--nu", "2", "--l0", "0.65",
        "--rates", "-1e-2", "-1E+1", "1e-2", "1e1", "--csv", csv,
    )  # fmt: skip
    assert code == 0, err
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert np.allclose(data[:, 0], [-1e-2, -10, 1e-2, 10])
    assert np.allclose(data[:2, 1], -data[2:, 1], rtol=1e-14, atol=0)
    assert data[2, 1] > 0
    code, _, err = run(
        capsys, "creep", *FOAM, "--stress", "-inf", "--duration", "1",
        "--csv", tmp_path / "c.csv",
    )  # fmt: skip
    assert code == 2 and "--stress must be a non-zero finite number" in err


def test_rsp_requested_times(tmp_path, capsys):
    csv = tmp_path / "rsp.csv"
    code, out, _ = run(
        capsys, "rsp", *FOAM, "--rate", 0.01, "--t-train", 1, "--step", 0.01,
        "--t-read", 1e4, "--times", 1, 10, 100, 1000, "--csv", csv,
    )  # fmt: skip
    assert code == 0 and "(+,+) probe" in out
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert np.allclose(data[:, 0], [1, 10, 100, 1000])
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    # the CLI sums the survivors exactly; the protocol time-steps the reading
    read = ep.protocols.steps.Record(times=(1, 10, 100, 1000))
    probe = ep.protocols.ResidualStressProbe(0.01, 1, 0.01, 1e4, reading=read)
    t, s = probe.run(model).reading()
    keep = np.isin(t, data[:, 0])
    assert np.allclose(data[:, 1], s[keep], rtol=1e-10, atol=0)


def test_rsp_kymograph_run_writes_the_same_reading(tmp_path, capsys):
    """With --kymograph the reading is time-stepped; it writes the same times (the
    step itself, t = 0, included) and the same stresses as the exact reading."""
    args = ["rsp", *FOAM, "--rate", -0.01, "--t-train", 1, "--step", 0.01,
            "--t-read", 100]  # fmt: skip
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run(capsys, *args, "--csv", a)[0] == 0
    assert run(capsys, *args, "--csv", b, "--kymograph", tmp_path / "k.png")[0] == 0
    da = np.loadtxt(a, delimiter=",", skiprows=1)
    db = np.loadtxt(b, delimiter=",", skiprows=1)
    assert da[0, 0] == 0.0 and da[0, 1] == pytest.approx(0.01, abs=1e-12)
    assert len(da) == len(db) and np.allclose(da[:, 0], db[:, 0], rtol=1e-11, atol=0)
    assert np.allclose(da[:, 1], db[:, 1], rtol=0, atol=1e-10)


def test_rsp_rest_start_and_well_without_nu(tmp_path, capsys):
    code, out, _ = run(
        capsys, "rsp", "--well", "top_hat", "--l0", 0.3, "--rate", 0, "--t-train", 0,
        "--step", 0.1, "--t-read", 100, "--csv", tmp_path / "r.csv", "--plot",
        tmp_path / "r.png", "--kymograph", tmp_path / "k.png",
    )  # fmt: skip
    assert code == 0 and "(0,+)" in out
    assert (tmp_path / "k.png").stat().st_size > 1000


@pytest.mark.parametrize(
    "sub, extra",
    [
        ("startup", ["--rate", 0.1, "--strain", 5]),
        ("creep", ["--stress", 0.2, "--duration", 10]),
        ("saos", ["--omegas", 0.01, 1, 100]),
        ("laos", ["--amplitude", 1, "--omega", 1, "--cycles", 2]),
    ],
)
def test_other_protocols(tmp_path, capsys, sub, extra):
    csv = tmp_path / f"{sub}.csv"
    code, out, err = run(
        capsys, sub, *FOAM, *extra, "--csv", csv, "--plot", tmp_path / "p.png"
    )
    assert code == 0, err
    assert len(csv.read_text().splitlines()) > 2


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["flow-curve", "--well", "nope", "--l0", 1, "--rates", 1],
            "unknown well 'nope'",
        ),
        (["flow-curve", "--nu", -1, "--l0", 1, "--rates", 1], "nu=-1"),
        (["flow-curve", "--nu", "nan", "--l0", 1, "--rates", 1], "not finite"),
        (["flow-curve", "--l0", -0.5, "--rates", 1], "l0=-0.5"),
        (["flow-curve", "--l0", 0.5, "--rates", 0], "must not contain 0"),
        (["flow-curve", "--l0", "x", "--rates", 1], "invalid float"),
        (
            ["flow-curve", "--well", "top_hat", "--nu", 2, "--l0", 1, "--rates", 1],
            "--nu does not apply",
        ),
        (
            [
                "rsp",
                *FOAM,
                "--rate",
                0.01,
                "--t-train",
                1,
                "--step",
                0.01,
                "--t-read",
                0,
            ],
            "--t-read",
        ),
        (
            [
                "rsp",
                *FOAM,
                "--rate",
                0.01,
                "--t-train",
                -1,
                "--step",
                0.01,
                "--t-read",
                1,
            ],
            "--t-train",
        ),
        (
            [
                "rsp",
                *FOAM,
                "--rate",
                "inf",
                "--t-train",
                1,
                "--step",
                0.01,
                "--t-read",
                1,
            ],
            "finite",
        ),
        (
            [
                "rsp",
                *FOAM,
                "--rate",
                0.01,
                "--t-train",
                1,
                "--step",
                0.01,
                "--t-read",
                10,
                "--times",
                5,
                2,
            ],
            "increasing",
        ),
        (
            [
                "rsp",
                *FOAM,
                "--rate",
                0.01,
                "--t-train",
                1,
                "--step",
                0.01,
                "--t-read",
                10,
                "--times",
                50,
            ],
            "beyond",
        ),
        (
            [
                "rsp",
                *FOAM,
                "--rate",
                0.01,
                "--t-train",
                1,
                "--step",
                0.01,
                "--t-read",
                10,
                "--accuracy",
                "quick",
            ],
            "use one of fast, default, accurate",
        ),
        (["startup", *FOAM, "--rate", 0, "--strain", 1], "--rate"),
        (["laos", *FOAM, "--amplitude", 1, "--omega", -1], "--omega"),
        # a figure name matplotlib cannot write: refused before the run, so no
        # CSV is left beside a missing plot
        (["flow-curve", *FOAM, "--rates", 1, "--plot", "fc.txt"], "--plot 'fc.txt'"),
        (
            [
                "rsp",
                *FOAM,
                "--rate",
                1,
                "--t-train",
                1,
                "--step",
                0.1,
                "--t-read",
                1,
                "--kymograph",
                "k.csv",
            ],
            "'.csv' is not an image format",
        ),
    ],
)
def test_bad_input_is_one_line(tmp_path, capsys, args, message):
    code, out, err = run(capsys, *args, "--csv", tmp_path / "o.csv")
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in err
    assert not (tmp_path / "o.csv").exists()


def test_existing_output_needs_force(tmp_path, capsys):
    csv = tmp_path / "fc.csv"
    csv.write_text("precious\n")
    code, _, err = run(capsys, "flow-curve", "--l0", 0.5, "--rates", 1, "--csv", csv)
    assert code == 2 and "--force" in err
    assert csv.read_text() == "precious\n"
    code, _, _ = run(
        capsys, "flow-curve", "--l0", 0.5, "--rates", 1, "--csv", csv, "--force"
    )
    assert code == 0 and csv.read_text().startswith("shear_rate,stress")


def test_old_spellings_work_with_one_note(tmp_path, capsys):
    """--preset (now --accuracy) and `epply presets` (now `epply materials`) keep
    working for one release, each with one line on stderr saying the new name."""
    args = ["rsp", *FOAM, "--rate", 0.01, "--t-train", 1, "--step", 0.01]
    args += ["--t-read", 10, "--csv"]
    code, _, err = run(capsys, *args, tmp_path / "a.csv", "--accuracy", "fast")
    assert code == 0 and err == ""
    code, _, err = run(capsys, *args, tmp_path / "b.csv", "--preset", "fast")
    assert code == 0 and err.splitlines() == [
        "epply: note: --preset is now --accuracy; the old spelling goes in 0.3"
    ]
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    code, new, err = run(capsys, "materials")
    assert code == 0 and err == "" and "young_foam" in new
    code, old, err = run(capsys, "presets")
    assert code == 0 and old == new and len(err.splitlines()) == 1
    assert "`epply presets` is now `epply materials`" in err


def test_library_imports_no_cli_code():
    """The CLI is its own package: importing the library (every module of it)
    loads nothing from epply_pde.cli."""
    import subprocess
    import sys

    code = (
        "import importlib, pathlib, sys, epply_pde\n"
        "root = pathlib.Path(epply_pde.__file__).parent\n"
        "for f in sorted(root.rglob('*.py')):\n"
        "    parts = f.relative_to(root.parent).with_suffix('').parts\n"
        "    if parts[1:2] == ('cli',) or parts[-1] == '__main__':\n"
        "        continue\n"
        "    name = '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)\n"
        "    importlib.import_module(name)\n"
        "bad = [m for m in sys.modules if m.startswith('epply_pde.cli')]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_alpha_on_the_command_line(tmp_path, capsys):
    """--alpha on the simulating commands: the HL flow curve (top hat, rebirth at
    0) is the exact one, and near gdot -> 0 it reaches HL's yield stress; start-up
    and the probe run with noise; a survivor-sum command refuses in one line."""
    from epply_pde.noise import hl

    hl_args = ["--well", "top_hat", "--l0", 0, "--alpha", 0.3]
    csv = tmp_path / "fc.csv"
    code, _, err = run(
        capsys, "flow-curve", *hl_args, "--rates", 1e-12, 0.01, 1, "--csv", csv
    )
    assert code == 0 and err == ""
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    m = ep.EPPLY.from_params("top_hat", l0=0.0, alpha=0.3)
    assert np.allclose(data[:, 1], ep.flow_curve(m, data[:, 0]), rtol=1e-12)
    assert data[0, 1] == pytest.approx(hl.yield_stress(0.3), rel=1e-4)
    for sub, extra in (
        ("startup", ["--rate", 1, "--strain", 3]),
        ("rsp", ["--rate", 0.1, "--t-train", 5, "--step", 0.05, "--t-read", 10]),
    ):
        out = tmp_path / f"{sub}.csv"
        code, _, err = run(
            capsys, sub, *hl_args, *extra, "--accuracy", "fast", "--csv", out
        )
        assert code == 0, err
        assert len(out.read_text().splitlines()) > 2
    code, _, err = run(
        capsys, "saos", *hl_args, "--omegas", 1, "--csv", tmp_path / "s.csv"
    )
    assert code != 0 and "does not support" in err and len(err.splitlines()) == 1
    code, _, err = run(
        capsys, "flow-curve", *hl_args[:-1], -1, "--rates", 1, "--csv", csv
    )
    assert code != 0 and "alpha" in err

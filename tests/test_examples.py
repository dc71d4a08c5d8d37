"""The figure scripts in examples/: importable without side effects, and a fast run
of each (through examples/make_all.py) writes a PNG and a CSV of physical numbers.

The checks use what the physics fixes independently of the scripts: the reading
starts at G * step / sigma_y (an instantaneous step adds G * step to a stress held
at zero); a collapsed Herschel-Bulkley curve passes through (1, 2); the flow curve
tends to sigma_y at low rates and to slope 1/(1 + nu) at high ones [Owens 2025,
end matter]; P integrates to one; eps > 0 relaxes to zero.
"""

import importlib
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from epply_pde import EPPLY, analytic, flow_curve

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
sys.path.insert(0, str(EXAMPLES))

import make_all  # noqa: E402
from _common import read_table  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    """One fast run of every script into a temporary folder (shared by the tests)."""
    out = tmp_path_factory.mktemp("gallery")
    done = make_all.run(out, fast=True)
    page = make_all.gallery(out, done, fast=True, total=0.0)
    return out, {name: res for name, _, res, _ in done}, page


def _result(gallery, name):
    res = gallery[1][name]
    if isinstance(res, Exception):
        raise res
    return res


def _table(gallery, name):
    return read_table(gallery[0] / f"{name}.csv")


def _series(tab, panel, startswith=""):
    return {
        s: xy for (p, s), xy in tab.items() if p == panel and s.startswith(startswith)
    }


def _trapz(x, y):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def test_import_has_no_side_effects(tmp_path):
    """Importing every script writes nothing and does not load pyplot."""
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); "
        + "; ".join(f"import {n}" for n in make_all.SCRIPTS)
        + "; import make_all; assert 'matplotlib.pyplot' not in sys.modules, 'pyplot'"
    )
    subprocess.run(
        [sys.executable, "-c", code, str(EXAMPLES)], cwd=tmp_path, check=True
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", make_all.SCRIPTS)
def test_script_writes_png_and_finite_csv(gallery, name):
    res = _result(gallery, name)
    files = [Path(p) for p in res["files"]]
    pngs = [p for p in files if p.suffix == ".png"]
    csvs = [p for p in files if p.suffix == ".csv"]
    assert pngs and csvs
    for p in pngs:
        assert p.parent == gallery[0]
        assert p.read_bytes()[:8] == PNG_MAGIC
    tab = read_table(gallery[0] / f"{name}.csv")
    assert tab
    for x, y in tab.values():
        assert np.all(np.isfinite(x)) and np.all(np.isfinite(y))
    assert res["caption"] and "\n" not in res["caption"]
    mod = importlib.import_module(name)
    assert "[Owens 2025" in mod.__doc__


def test_gallery_lists_every_image(gallery):
    out, results, page = gallery
    text = Path(page).read_text()
    for name in make_all.SCRIPTS:
        assert f"examples/{name}.py" in text
        assert f"]({name}.png)" in text
        assert (out / f"{name}.png").exists()
    assert "Failed" not in text


def test_make_all_rejects_unknown_script(tmp_path):
    with pytest.raises(ValueError, match="unknown script"):
        make_all.run(tmp_path, fast=True, only=["fig9z"])


def test_readings_start_at_the_step(gallery):
    """sigma(0+)/sigma_y = G step / sigma_y(l0), for every reading the scripts plot."""
    sy = {
        "fig1d_reading": analytic.yield_stress(0.8),
        "fig4_directionality": analytic.yield_stress(0.35),
        "em_carbopol": analytic.yield_stress(0.65),
        "si_directionality": analytic.yield_stress(0.5),
    }
    for name, s_y in sy.items():
        tab = _table(gallery, name)
        panel = {"fig4_directionality": "b", "si_directionality": "b"}.get(name, "a")
        curves = _series(tab, panel)
        assert curves, name
        for label, (t, s) in curves.items():
            step = float(label.split("step ")[1].split()[0].rstrip(","))
            assert t[0] <= 0.1 + 1e-9
            # by 0.1 s the tails have begun to yield; faster after conditioning
            # at 0.1, whose tails reach further out
            rel = 5e-2 if "rate 0.1" in label else 1e-2
            assert s[0] == pytest.approx(step / s_y, rel=rel), (name, label)


def test_young_foam_reading_rises_then_relaxes(gallery):
    tab = _table(gallery, "fig1d_reading")
    t, s = tab["a", "step 0.01, rate 0.01"]
    assert s.max() > 3 * s[0]  # ~0.010 -> ~0.039 in model units
    assert 100 < t[np.argmax(s)] < 3000  # about 700 s
    assert abs(s[-1]) < 1e-3 * s.max()  # eps > 0: relaxed by 1e5 s
    t, s = tab["a", "step 0.3, rate 0.01"]
    assert np.all(np.diff(s) <= 1e-12)  # a large step relaxes monotonically


def test_fig1b_snapshots_conserve_mass_and_step(gallery):
    res = _result(gallery, "fig1b_snapshots")
    assert res["rel_diff"] < 0.02  # time-stepped conditioning ends at the exact one
    tab = _table(gallery, "fig1b_snapshots")
    for (panel, label), (x, P) in tab.items():
        if panel != "step":
            assert _trapz(x, P) == pytest.approx(1.0, abs=5e-3), label
    x, dP = tab["step", "difference"]
    assert _trapz(x, dP) == pytest.approx(0.0, abs=1e-3)  # a shift keeps mass
    assert _trapz(x, x * dP) == pytest.approx(0.01, rel=0.05)  # and adds G * step


def test_flow_curves_limits(gallery):
    tab = _table(gallery, "fig2a_flow_curves")
    for label, (_, s) in _series(tab, "a").items():
        nu = float(label.split("=")[1])
        assert 1.0 < s[0] < 1.12  # -> sigma_y as gdot -> 0
        _, slope = tab["b", label]
        # approached from below, slowly for large nu (sigma_y still adds)
        assert 1 / (1 + nu) - 0.02 < slope[-1] < 1 / (1 + nu) + 1e-3


def test_collapse_passes_through_one_two(gallery):
    """sigma/sigma_y = 1 + (gdot/gdot*)^n is 2 at gdot = gdot*."""
    tab = _table(gallery, "fig2b_collapse")
    for label, (x, y) in _series(tab, "a").items():
        y1 = np.exp(np.interp(0.0, np.log(x), np.log(y)))
        assert y1 == pytest.approx(2.0, rel=0.06), label


def test_fig3_kymographs(gallery):
    tab = _table(gallery, "fig3_kymograph")
    t, track = tab["b", "argmax P"]
    assert track[0] > 0.2 and abs(track[-1]) < 0.1  # positive, then centred
    for (panel, _), (x, P) in tab.items():
        if panel == "c":
            assert _trapz(x, P) == pytest.approx(1.0, abs=5e-3)
    # the caption's markers: early decrease at l < -l_y, late at 0 < l < l_y
    ((_, l_early),) = [
        v for (p, s), v in tab.items() if p == "d" and "min t in [0," in s
    ]
    ((_, l_late),) = [
        v for (p, s), v in tab.items() if p == "d" and "min t in [100," in s
    ]
    assert l_early[0] < -1 and 0 < l_late[0] < 1
    lines = (gallery[0] / "fig3_kymograph_P.csv").read_text().splitlines()
    lines = [line for line in lines if not line.startswith("#")]
    x = np.array([float(h.split("=")[1]) for h in lines[0].split(",")[1:]])
    for line in lines[1:]:
        row = np.array(line.split(","), float)
        assert _trapz(x, row[1:]) == pytest.approx(1.0, abs=0.02)


def test_directionality(gallery):
    tab = _table(gallery, "fig4_directionality")
    _, minus = tab["b", "step 0.003 (-,+)"]
    _, plus = tab["b", "step 0.003 (+,+)"]
    assert minus.min() < 0  # (-,+) goes negative for small steps
    assert plus.min() > -1e-9  # (+,+) does not
    _, gap = tab["c", "max_t gap"]
    assert np.all((gap > 0.02) & (gap < 0.2))  # "slightly less than 0.1 sigma_y"
    tab = _table(gallery, "si_directionality")
    for label, (_, s) in _series(tab, "b", "(0,+)").items():
        assert np.all(np.diff(s) <= 1e-12), label  # from rest: monotonic
    _, s = tab["b", "(-,+) step 0.024 rate 0.01"]
    assert s.min() < 0


def test_em_carbopol_threshold(gallery):
    tab = _table(gallery, "em_carbopol")
    _, small = tab["a", "physical step 0.003"]
    _, large = tab["a", "physical step 0.24"]
    assert small.max() > 1.5 * small[0]
    assert np.all(np.diff(large) <= 1e-12)


def test_three_part_curve(gallery):
    tab = _table(gallery, "em_three_part_flow_curve")
    for nu in ("2", "1"):
        parts = [
            tab["a" if nu == "2" else "b", f"nu={nu} {p}"][1]
            for p in ("elastic 1/2/(1+β)", "plastic β/(1+β)", "viscous κβ²/(1+β)")
        ]
        g, total = tab["a" if nu == "2" else "b", f"nu={nu} sum (derived, exact)"]
        np.testing.assert_allclose(sum(parts), total, rtol=1e-6)
        assert total[0] == pytest.approx(1.0, abs=0.1)  # sigma -> 1/2 = sigma_y
        gn, num = tab["a" if nu == "2" else "b", f"nu={nu} numerical l0=0.02"]
        on_grid = np.exp(np.interp(np.log(gn), np.log(g), np.log(total)))
        np.testing.assert_allclose(num, on_grid, rtol=2e-3)
    _, printed = tab["a", "nu=2 eq. (3curve) as printed"]
    _, total = tab["a", "nu=2 sum (derived, exact)"]
    assert np.max(np.abs(printed / total - 1)) > 0.3  # the printed form is wrong


def test_startup_is_elastic_then_plastic(gallery):
    tab = _table(gallery, "si_startup")
    for nu in (1.0, 2.0, 3.0):
        g, s = tab["a", f"nu={nu:g} rest"]
        s_y = analytic.yield_stress(0.65)
        assert s[0] == pytest.approx(g[0] / s_y, rel=0.02)  # sigma = G gamma
        # the time-stepped start-up ends near the exact steady state at 0.01
        model = EPPLY.from_params("power_law", nu=nu, eps=0.0, l0=0.65)
        steady = flow_curve(model, [0.01])[0] / s_y
        assert s[-1] == pytest.approx(steady, rel=0.01)
    _, ov = tab["c", "nu=2 rest"]
    assert np.all((ov > 0) & (ov < 0.3))


def test_sweeps(gallery):
    tab = _table(gallery, "si_sweeps")
    for label, (_, s) in _series(tab, "a").items():
        l0 = float(label)
        assert s[0] == pytest.approx(0.01 / analytic.yield_stress(l0), rel=1e-2)
        assert s[-1] >= s[0] * (1 - 1e-3)  # eps = 0: no terminal relaxation
    for label, (_, s) in _series(tab, "c").items():
        if float(label) > 0:
            assert abs(s[-1]) < 1e-3 * abs(s).max()
    for label, (g, s) in _series(tab, "d", "eps=").items():
        eps = float(label.split("=")[1])
        if eps > 0:
            slope = math.log(s[1] / s[0]) / math.log(g[1] / g[0])
            assert slope == pytest.approx(1.0, abs=1e-3)  # Newtonian below eps


def test_oscillatory_annealing(gallery):
    """The paper's proposal: oscillations of the right size erase the tails of P
    (and with them the anomalous rise) and sharpen P below the rest state's width."""
    tab = read_table(gallery[0] / "oscillatory_annealing.csv")
    _, base = tab[("a", "training only")]
    assert base.max() / base[0] - 1 > 2.0  # the paper's probe rises
    amp, rise = tab[("c", "rise, 20 cycles")]
    _, mass = tab[("c", "mass, 20 cycles")]
    _, std = tab[("c", "std, 20 cycles")]
    assert rise[0] > 0.3  # a small oscillation leaves the rise
    assert np.all(rise[amp > 0.5] < 1e-3)  # an appropriate one removes it
    assert mass.min() < 0.5  # the tail beyond the well erodes
    assert std[-1] < 0.85  # narrower than the width set by l0

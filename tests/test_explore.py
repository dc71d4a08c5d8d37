"""The explorer (`epply explore`): its compute module, and the page in a real
browser, headless Chromium from the system's package manager (Debian's
``chromium``), driven by Playwright's Python package with ``executable_path``
(Playwright's own browser download is not used), through ``explore_driver``
(shared with ``benchmarks/explore_latency.py``).

The browser tests start ``epply explore`` as a subprocess and share one page,
1280 px wide, in file order: the default probe loads, the page does not scroll
sideways, the latency from a slider (key presses, a drag and its release) to the
repainted views is measured and printed (a drag computes on a coarser grid, the
release refines), a step slider moved by the keyboard gives the reading ``epply
rsp`` gives, an invalid l0 and a grid the cap refuses show the package's
messages, an exported scene run by ``epply run`` repeats the page to 1e-10,
dropped data get their rms log residual, and a view's CSV holds what it shows.
They skip, with the reason, without the ``explore`` extra, Playwright or
Chromium. ``EPPLY_EXPLORE_DOCS=1`` also writes ``docs/explore.png``. The
session's roles without a browser: ``tests/test_explore_session.py``.
"""

from __future__ import annotations

import csv
import os
import re
import statistics
import subprocess
import sys
import urllib.request
from pathlib import Path

import explore_driver as D
import numpy as np
import pytest

import epply_pde as ep
from epply_pde.explore import compute as C
from epply_pde.explore.errors import ExploreError
from epply_pde.explore.format import num, quantity, rounded
from epply_pde.explore.measured import (
    MAX_BYTES,
    check_size,
    read_measured,
    thinned,
)

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "examples" / "data"
WRITE_DOCS = os.environ.get("EPPLY_EXPLORE_DOCS") == "1"
LATENCY_PRESSES = 7
VIEWS = D.VIEWS


def epply(*args, cwd=None):
    """Run the real command line; return its stdout (fail with its stderr)."""
    cmd = [sys.executable, "-m", "epply_pde.cli", *map(str, args)]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=300)
    assert out.returncode == 0, f"{' '.join(cmd)}\n{out.stderr}"
    return out.stdout


def read_csv(path):
    with open(path) as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    return rows[0], np.array(rows[1:], float)


# ------------------------------------------------------- the compute module


def test_default_settings_are_the_young_foam_probe():
    from epply_pde.scenes import load_scene

    s = C.default_settings()
    scene = load_scene("young_foam")
    assert s.well == "power_law" and s.params == {"nu": 2.0, "eps": 0.007, "l0": 0.8}
    assert s.tau0 == scene.scaling.tau0
    assert s.stress_scale == scene.scaling.stress_scale
    assert len(s.steps) == 4 and s.focus_step == 0.01
    r = C.reading(s)
    assert r.stress.shape == (4, len(r.times)) and r.notation == "(+,+)"


def test_exported_scene_reads_back_to_the_same_model_units(tmp_path):
    """The scene text round-trips every number: the run sees the page's values."""
    s = C.default_settings().replace(rate=0.0123, t_train=3.7, t_first=2e-3)
    sc = C.scene(s)
    shear, hold, step, relax = sc.protocol().steps
    assert shear.rate == pytest.approx(0.0123, rel=1e-15)
    assert hold.duration == pytest.approx(3.7, rel=1e-15)
    assert step.strain == s.focus_step
    assert relax.record.first == pytest.approx(2e-3, rel=1e-15)
    path = tmp_path / "s.toml"
    path.write_text(C.scene_toml(s))
    again = C.material_settings(str(path))
    for a, b in zip(C.scene(again).protocol().steps, sc.protocol().steps):
        assert type(a) is type(b)
        for name in ("rate", "duration", "strain"):
            x, y = getattr(a, name, None), getattr(b, name, None)
            assert (x is None and y is None) or x == pytest.approx(y, rel=1e-15)


@pytest.mark.parametrize(
    ("change", "field", "words"),
    [
        ({"l0": -1}, "l0", "l0=-1 is out of range; it must be >= 0"),
        ({"nu": -1}, "nu", "nu=-1 is out of range; it must be >= 0"),
        ({"t_train": -1}, "t_train", "duration -22 must be positive"),
        ({"steps": (1e6,)}, None, "more than max_cells=2000000"),
        ({"tau0": 0}, "tau0", "tau0=0 is out of range; it must be > 0"),
    ],
)
def test_bad_settings_give_the_package_message(change, field, words):
    with pytest.raises(C.ExploreError) as err:
        C.reading(C.default_settings().replace(**change))
    assert err.value.field == field
    assert words in str(err.value) and "\n" not in str(err.value)


def test_l0_message_is_the_models_own():
    with pytest.raises(ValueError) as own:
        ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=-1)
    with pytest.raises(C.ExploreError) as shown:
        C.model(C.default_settings().replace(l0=-1))
    assert str(shown.value) == str(own.value)


def test_mirror_and_rest_probes():
    s = C.default_settings().replace(mirror=True, steps=(0.01, 0.1))
    r = C.reading(s)
    assert r.mirror_notation == "(-,+)" and r.mirrored.shape == r.stress.shape
    # the (-,+) reading lies below the (+,+) one (the paper's Fig. 4)
    assert np.all(r.mirrored[:, -40] < r.stress[:, -40])
    rest = C.reading(s.replace(direction="none"))
    assert rest.notation == "(0,+)" and rest.mirrored is None


def test_measured_data_and_residuals():
    text = (DATA / "carbopol_glycerin_flow_curves.csv").read_bytes()
    d = C.read_measured("carbopol.csv", text, "flow")
    assert d.kind == "flow" and len(d.x) == 51 and "the first of 3 curves" in d.note
    sim, rms = C.residual(C.material_settings("carbopol"), d)
    assert sim.shape == d.x.shape and 0 < rms < 5
    with pytest.raises(C.ExploreError) as err:
        C.read_measured("bad.csv", b"a,b\n1,2\n", "reading")
    assert err.value.field == "data_reading" and "bad.csv" in str(err.value)


@pytest.mark.parametrize(
    ("x", "digits", "shown"),
    [
        (0.0099999999, 4, "0.01"),  # a scene's 4.545e-4 1/s times 22 s
        (32.852782825842375, 4, "32.85"),
        (22.0, 4, "22"),
        (2.2e4, 4, "2.2e4"),
        (1e-5, 4, "1e-5"),
        (-0.000123456, 4, "-0.0001235"),
        (123456.0, 3, "1.23e5"),
        (0.5, 2, "0.5"),
        (float("nan"), 4, "nan"),
        (float("inf"), 4, "inf"),
    ],
)
def test_numbers_are_shown_at_their_significant_digits(x, digits, shown):
    assert num(x, digits) == shown


def test_quantities_carry_their_unit_and_boxes_their_digits():
    assert quantity(22.000000001, "s") == "22 s"
    assert quantity(0.0099999999) == "0.01"
    assert rounded(0.0099999999) == 0.01 and rounded(32.852782825842375) == 32.85
    u = C.units(C.default_settings(), "physical")
    assert (u.time_unit, u.stress_unit, u.rate_unit) == ("s", "Pa", "1/s")
    assert C.units(C.default_settings(), "model").time_unit == "τ0"
    # the yield stress line: both numbers at 4 digits, the physical one in Pa
    text = C.sigma_y_text(C.default_settings())
    for number in re.findall(r"\d+\.\d+", text):
        assert len(number.replace(".", "").lstrip("0")) <= 4, text
    assert " Pa " in text


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"l0": float("nan")}, "l0"),
        ({"eps": float("inf")}, "eps"),
        ({"nu": 1e300}, "nu"),
        ({"rate": 0.0}, "rate"),
        ({"rate": float("nan")}, "rate"),
        ({"t_train": float("inf")}, "t_train"),
        ({"t_first": 0.0}, "t_first"),
        ({"t_read": float("nan")}, "t_read"),
        ({"tau0": -1.0}, "tau0"),
        ({"stress_scale": 0.0}, "stress_scale"),
        ({"strain_scale": 0.0}, "strain_scale"),
        ({"steps": (float("inf"),)}, "steps"),
        ({"steps": ()}, "steps"),
        ({"accuracy": "exact"}, "accuracy"),
    ],
)
def test_out_of_range_settings_are_refused_in_one_line_before_any_work(change, field):
    """The check the page runs before it computes: one line, naming the control."""
    with pytest.raises(ExploreError) as err:
        C.validate(C.default_settings().replace(**change))
    message = str(err.value)
    assert err.value.field == field and message and "\n" not in message
    assert "Traceback" not in message


@pytest.mark.parametrize(
    ("name", "content", "words"),
    [
        ("empty.csv", b"", "is empty"),
        ("binary.csv", bytes(range(256)) * 10, "binary file"),
        ("nan.csv", b"time [s],stress [Pa]\n1,nan\n2,1\n", "line 2"),
        ("x.xlsx", b"not a zip", "not a readable .xlsx"),
        ("t.csv", b"t\n1\n2\n", "rename that column in the file"),
    ],
)
def test_bad_uploads_are_refused_in_one_line(name, content, words):
    with pytest.raises(ExploreError) as err:
        read_measured(name, content, "reading")
    message = str(err.value)
    assert err.value.field == "data_reading" and "\n" not in message
    assert message.startswith(name) and words in message
    assert "--" not in message  # no command-line flag the page does not have


def test_a_file_above_the_limit_is_refused_before_it_is_read():
    with pytest.raises(ExploreError) as err:
        check_size("/some/where/huge.csv", MAX_BYTES + 1)
    assert str(err.value).startswith("huge.csv is 20 MB, above the explorer's limit")
    check_size("ok.csv", MAX_BYTES)  # at the limit: read


def test_a_long_curve_is_thinned_evenly_in_log_x():
    x = np.geomspace(1e-3, 1e3, 100_001)
    keep = thinned(x, 1000)
    assert keep is not None and 900 <= len(keep) <= 1000
    assert keep[0] == 0 and keep[-1] == len(x) - 1  # the ends are kept
    steps = np.diff(np.log10(x[keep]))
    assert steps.max() < 1.5 * 6 / 999  # evenly spaced in log x, no gap
    assert thinned(x[:1000], 1000) is None
    shuffled = np.random.default_rng(0).permutation(x)
    kept = thinned(shuffled, 1000)
    assert np.all(np.diff(kept) > 0)  # the data's own order
    np.testing.assert_array_equal(np.sort(shuffled[kept]), x[keep])


def test_draft_is_coarser_and_within_a_line_width_of_the_refined_reading():
    """What a dragged slider shows: the draft accuracy's reading against the
    accuracy chosen, and its grid coarser (a separate, independent run)."""
    s = C.default_settings()
    draft, refined = C.reading(s, draft=True), C.reading(s)
    np.testing.assert_array_equal(draft.times, refined.times)
    assert np.abs(draft.stress - refined.stress).max() < 5e-3 * refined.stress.max()
    assert C.states(s, draft=True).cells < C.states(s).cells


def test_results_in_model_units_do_not_depend_on_the_physical_scales():
    """The session keeps results keyed without tau0 and the stress scale
    (compute.reading_key): so the model-unit reading must not depend on them."""
    s = C.default_settings()
    other = s.replace(tau0=3.0, stress_scale=7.0)
    assert C.reading_key(s) == C.reading_key(other)
    np.testing.assert_allclose(
        C.reading(other).stress, C.reading(s).stress, rtol=1e-12, atol=1e-15
    )
    assert C.reading_key(s) != C.reading_key(s.replace(l0=0.81))
    assert C.states_key(s) != C.states_key(s.replace(focus=2))


def test_explore_without_the_extra_says_how_to_install_it():
    code = (
        "import sys; sys.modules['panel'] = None\n"
        "from epply_pde.cli import main\n"
        "sys.exit(main(['explore', '--no-browser']))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 2
    assert out.stderr.strip() == (
        "epply: error: epply explore needs the explore extra (panel is missing): "
        'pip install "epply-pde[explore]"'
    )


# ------------------------------------------------------------ in a browser


@pytest.fixture(scope="module")
def chromium():
    """The system's Chromium, after checking what the browser tests need."""
    pytest.importorskip(
        "panel", reason="the explore extra is missing: pip install '.[explore]'"
    )
    pytest.importorskip(
        "playwright.sync_api", reason="Playwright is missing: pip install playwright"
    )
    path = D.chromium_path()
    if path is None:
        pytest.skip("no Chromium: apt-get install chromium (or set EPPLY_CHROMIUM)")
    return path


@pytest.fixture(scope="module")
def server(chromium):
    try:
        proc, url = D.start_server()
    except RuntimeError as err:
        pytest.fail(str(err))
    yield url
    D.stop_server(proc)


@pytest.fixture(scope="module")
def page(server, chromium):
    """One session at 1280 px wide, shared by the browser tests in file order."""
    from playwright import sync_api

    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=D.CHROMIUM_FLAGS)
        pg = D.open_page(browser, server, width=D.WIDTH, height=1000)
        yield pg
        browser.close()


def source(pg, name):
    """A ColumnDataSource of the page, as lists."""
    return pg.evaluate(
        """(name) => {
          const data = Bokeh.documents[0].get_model_by_name(name).data;
          const out = {};
          for (const [k, v] of Object.entries(data)) {
            out[k] = Array.from(v, x => (x && x.length !== undefined &&
                                        typeof x !== 'string') ? Array.from(x) : x);
          }
          return out;
        }""",
        name,
    )


job, settle = D.job, D.settle


def updated(pg, action, timeout=30_000):
    """Do `action` (a change the page computes), wait for the reading to update
    and for every view of that job."""
    n, before = pg.evaluate("() => window.__n"), job(pg)[0]
    action()
    pg.wait_for_function(f"() => window.__n > {n}", timeout=timeout)
    settle(pg, before)


def redrawn(pg, action, timeout=30_000):
    """Do `action` (a change of display only) and wait for the reading's redraw."""
    n = pg.evaluate("() => window.__n")
    action()
    pg.wait_for_function(f"() => window.__n > {n}", timeout=timeout)


def text(pg, css) -> str:
    """The text a Panel pane shows (it lives in the element's shadow root)."""
    return pg.locator(css).evaluate(
        """e => Array.from(e.shadowRoot ? e.shadowRoot.children : [e])
                   .filter(c => !['STYLE', 'LINK'].includes(c.tagName))
                   .map(c => c.innerText).join('').trim()"""
    )


def type_into(pg, name, value):
    box = pg.locator(f".input-{name} input")
    box.fill(str(value))
    box.press("Enter")


def curve(pg, step):
    """(t, sigma) the page shows for `step` (solid: the set conditioning)."""
    data = source(pg, "reading")
    for xs, ys, label, dash in zip(data["xs"], data["ys"], data["label"], data["dash"]):
        if dash == "solid" and float(label.split()[-1]) == pytest.approx(step):
            return np.array(xs), np.array(ys)
    raise AssertionError(f"no curve for step {step}: {data['label']}")


def test_page_shows_the_default_probe(page):
    data = source(page, "reading")
    assert len(data["xs"]) == 4
    assert data["label"] == [f"(+,+) {x:g}" for x in (0.001, 0.01, 0.1, 0.3)]
    assert len(source(page, "P")["xs"]) >= 2
    assert page.errors == []


def test_page_fits_1280_px_without_sideways_scroll(page):
    assert page.viewport_size["width"] == 1280
    assert D.overflow(page) == 0


def _cells(pg) -> int:
    """The cells of the run P(l) shows (its title: "P(l), step x (N cells)")."""
    title = pg.evaluate(
        """() => Bokeh.documents[0].get_model_by_name('P_figure').title.text"""
    )
    return int(re.search(r"\((\d+) cells\)", title)[1])


def test_latency_from_a_slider_to_the_repainted_views(page):
    """Time from a slider change to the repaint of the views it changes, in the
    browser on the default probe: a step slider's key press (the reading), the
    l0 slider's key press (every view), the l0 slider dragged (each move: the
    reading and P(l), computed coarser) and let go (every view, refined).
    Printed, not asserted (the 300 ms target is a figure of a quiet machine,
    docs/performance.md); asserted: dragging computes coarser, release refines."""
    step = D.press_and_time(page, "step-0", "ArrowLeft", ["reading"], LATENCY_PRESSES)
    l0 = D.press_and_time(page, "l0", "ArrowRight", list(VIEWS), 3)
    seen = {}
    during, release = D.drag_and_time(
        page, "l0", 4, names=("reading", "P"),
        before_release=lambda pg: seen.setdefault("cells", _cells(pg)),
    )  # fmt: skip
    D.settle(page)
    reading = [r["reading"] for r in step]
    every = [max(r.values()) for r in l0]
    figures = {
        "step key -> reading": reading,
        "l0 key -> all four views": every,
        "l0 drag move -> reading and P(l)": during,
        # none when the release came in the last move's message (one job)
        "l0 release -> all four views": [x for x in [release] if x == x],
    }
    print()
    for what, ms in figures.items():
        if ms:
            median = statistics.median(ms)
            print(f"{what}: median {median:.0f} ms {[round(x) for x in ms]}")
    cells = seen["cells"], _cells(page)
    # back to the default probe for the tests that follow
    updated(page, lambda: type_into(page, "step-0", 0.001))
    updated(page, lambda: type_into(page, "l0", 0.8))
    # the draft while dragging is a coarser grid, refined once the slider is let go
    assert cells[0] < cells[1]
    assert all(x > 0 for ms in figures.values() for x in ms)


def test_step_slider_gives_the_reading_of_epply_rsp(page, tmp_path):
    redrawn(page, lambda: page.get_by_role("button", name="model", exact=True).click())
    # a rate typed in full (the scene's own, 0.0099999999, only shows as 0.01)
    updated(page, lambda: type_into(page, "rate", 0.02))
    handle = page.locator(".slider-step-0 .noUi-handle")
    handle.focus()
    before = source(page, "reading")["ys"][0]
    for _ in range(3):
        updated(page, lambda: page.keyboard.press("ArrowRight"))
    step = float(page.locator(".input-step-0 input").input_value())
    assert step == pytest.approx(10 ** (-3 + 0.03), rel=1e-2)  # three slider steps
    t, s = curve(page, step)
    assert not np.allclose(s, before)
    out = tmp_path / "rsp.csv"
    epply(
        "rsp", "--well", "power_law", "--nu", 2, "--eps", 0.007, "--l0", 0.8,
        "--rate", 0.02, "--t-train", 1, "--step", step, "--t-read", 1e4,
        "--accuracy", "fast", "--csv", out,
    )  # fmt: skip
    header, ref = read_csv(out)
    assert header == ["time", "stress"] and ref[0, 0] == 0  # rsp also writes t = 0
    np.testing.assert_allclose(t, ref[1:, 0], rtol=1e-11)
    np.testing.assert_allclose(s, ref[1:, 1], rtol=1e-10, atol=1e-10 * s.max())


def test_bad_input_shows_the_message_beside_the_control(page, server):
    with pytest.raises(ValueError) as own:
        ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=-1)
    message = page.locator(".message-l0")
    before = source(page, "reading")
    type_into(page, "l0", -1)
    message.wait_for(state="visible")
    assert text(page, ".message-l0") == str(own.value)
    # back to a valid value: the message goes, the page and server keep working
    # (the views the session holds for l0 = 0.8 are shown again, nothing is sent)
    before_job = job(page)[0]
    type_into(page, "l0", 0.8)
    message.wait_for(state="hidden")
    settle(page, before_job)
    assert source(page, "reading")["label"] == before["label"]
    # a grid the cap refuses: the package's own message, beside the step typed
    before = job(page)[0]
    type_into(page, "step-3", 1e6)
    cap = page.locator(".message-step-3")
    cap.wait_for(state="visible")
    settle(page, before)
    assert "more than max_cells=2000000" in text(page, ".message-step-3")
    assert text(page, ".message-step-3").startswith("the scene needs ")
    before_job = job(page)[0]
    type_into(page, "step-3", 0.3)
    cap.wait_for(state="hidden")
    settle(page, before_job)
    with urllib.request.urlopen(server, timeout=10) as r:
        assert r.status == 200


def test_exported_scene_runs_to_the_same_reading(page, tmp_path):
    redrawn(page, lambda: page.get_by_role("button", name="physical").click())
    with page.expect_download() as download:
        page.locator(".export-scene button").click()
    scene = tmp_path / download.value.suggested_filename
    download.value.save_as(scene)
    assert scene.name == "young_foam_explored.toml"
    t, s = curve(page, C.material_settings(str(scene)).focus_step)
    epply("run", scene, "--out", tmp_path / "run")
    header, ref = read_csv(tmp_path / "run" / "reading.csv")
    assert header == ["time_s", "stress_Pa"]
    np.testing.assert_allclose(t, ref[:, 0], rtol=1e-10)
    np.testing.assert_allclose(s, ref[:, 1], rtol=1e-10, atol=1e-10 * s.max())
    page.exported = scene


def test_dropped_data_get_their_residual(page):
    page.locator(".drop-reading input[type=file]").set_input_files(
        DATA / "shaving_foam_relaxation.tsv"
    )
    rms = page.locator(".fit-reading .rms")
    rms.wait_for(timeout=30_000)
    settings = C.material_settings(str(page.exported))
    text = (DATA / "shaving_foam_relaxation.tsv").read_bytes()
    _, want = C.residual(settings, C.read_measured("foam.tsv", text, "reading"))
    assert float(rms.inner_text()) == pytest.approx(want, rel=1e-3)
    assert len(source(page, "reading_data")["x"]) == 1692
    page.locator(".drop-flow input[type=file]").set_input_files(
        DATA / "carbopol_glycerin_flow_curves.csv"
    )
    page.locator(".fit-flow .rms").wait_for(timeout=30_000)
    assert len(source(page, "flow_data")["x"]) == 51


def test_download_csv_holds_the_view(page, tmp_path):
    with page.expect_download() as download:
        page.locator(".csv-reading button").click()
    path = tmp_path / "reading.csv"
    download.value.save_as(path)
    header, table = read_csv(path)
    assert header[0] == "time" and len(header) == 5
    t, s = curve(page, float(re.search(r"step (\S+)", header[2])[1]))
    np.testing.assert_array_equal(table[:, 0], t)
    np.testing.assert_array_equal(table[:, 2], s)


def test_screenshot_of_the_explorer(page, tmp_path):
    """The picture in the docs: the young foam with the (-,+) mirror, the foam
    data overlaid."""
    updated(page, lambda: page.locator(".mirror input").check())
    assert len(source(page, "reading")["xs"]) == 8
    assert len(source(page, "difference")["xs"]) == 4
    shot = ROOT / "docs" / "explore.png" if WRITE_DOCS else tmp_path / "explore.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 50_000
    assert page.errors == []

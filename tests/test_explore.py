"""The explorer (`epply explore`): its compute module, and the page in a real
browser, headless Chromium from the system's package manager (Debian's
``chromium``), driven by Playwright's Python package with ``executable_path``
(Playwright's own browser download is not used).

The browser tests start ``epply explore`` as a subprocess and share one page, in
file order: the default probe loads, a step slider moved by the keyboard gives
the reading ``epply rsp`` gives, an invalid l0 and a grid the cap refuses show the
package's messages, an exported scene run by ``epply run`` repeats the page to
1e-10, dropped data get their rms log residual, a view's CSV holds what it shows,
and the latency from a key press on a slider to the repainted reading is
measured. They skip, with the reason, without the ``explore`` extra, Playwright
or Chromium. ``EPPLY_EXPLORE_DOCS=1`` also writes ``docs/explore.png`` and the
explorer section of ``docs/performance.md`` from the run.
"""

from __future__ import annotations

import csv
import os
import re
import shutil
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.explore import compute as C

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "examples" / "data"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-quic",
    "--no-first-run",
    "--disable-component-update",
    "--disable-sync",
]
WRITE_DOCS = os.environ.get("EPPLY_EXPLORE_DOCS") == "1"
LATENCY_PRESSES = 9
VIEWS = ("reading", "P", "kymograph", "flow")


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


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def chromium():
    """The system's Chromium, after checking what the browser tests need."""
    pytest.importorskip(
        "panel", reason="the explore extra is missing: pip install '.[explore]'"
    )
    pytest.importorskip(
        "playwright.sync_api", reason="Playwright is missing: pip install playwright"
    )
    path = os.environ.get("EPPLY_CHROMIUM") or shutil.which("chromium")
    if path is None:
        pytest.skip("no Chromium: apt-get install chromium (or set EPPLY_CHROMIUM)")
    return path


@pytest.fixture(scope="module")
def server(chromium):
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "epply_pde.cli", "explore", "--port", str(port),
         "--no-browser"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 90
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                assert r.status == 200
            break
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                pytest.fail(f"epply explore did not start:\n{proc.stdout.read()}")
            time.sleep(0.3)
    yield url
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="module")
def page(server, chromium):
    from playwright import sync_api

    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
        pg = browser.new_page(viewport={"width": 1500, "height": 1250})
        pg.errors = []
        pg.on("pageerror", lambda e: pg.errors.append(str(e)))
        pg.goto(server)
        pg.wait_for_function(JS_READY, timeout=90_000)
        pg.evaluate(JS_HOOK)
        yield pg
        browser.close()


JS_READY = """() => {
  try {
    const d = Bokeh.documents[0];
    return ['reading', 'P', 'kymograph', 'flow'].every(n => {
      const v = Object.values(d.get_model_by_name(n).data)[0];
      return v && v.length > 0;
    });
  } catch (e) { return false; }
}"""
# count the reading's updates; and time a key press to the repaint after the
# next change of each watched source (window.__got: source -> ms)
JS_HOOK = """() => {
  window.__n = 0; window.__t0 = null; window.__watch = []; window.__got = {};
  const d = Bokeh.documents[0];
  d.get_model_by_name('reading').properties.data.change.connect(() => {
    window.__n += 1;
  });
  for (const name of ['reading', 'P', 'kymograph', 'flow']) {
    d.get_model_by_name(name).properties.data.change.connect(() => {
      const t0 = window.__t0;
      if (t0 === null || !window.__watch.includes(name) || name in window.__got) {
        return;
      }
      window.__got[name] = -1;
      requestAnimationFrame(() => requestAnimationFrame(() => {
        window.__got[name] = performance.now() - t0;
      }));
    });
  }
  document.addEventListener('keydown', () => {
    window.__t0 = performance.now(); window.__got = {};
  }, true);
}"""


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


def job(pg) -> tuple[int, bool]:
    """(the newest job the status reports, whether the page is idle)."""
    span = pg.locator(".status [data-job]")
    if span.count() == 0:
        return 0, False
    return int(span.get_attribute("data-job")), span.get_attribute("data-idle") == "1"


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


def settle(pg, after=-1, timeout=30.0):
    """Wait until the page is idle on a job newer than `after`."""
    deadline = time.monotonic() + timeout
    while True:
        newest, idle = job(pg)
        if idle and newest > after:
            return
        assert time.monotonic() < deadline, f"the page did not settle: {job(pg)}"
        pg.wait_for_timeout(30)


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


def press_and_time(pg, slider, key, watch, presses):
    """Latencies [ms] from pressing `key` on `slider` to the repaint of each
    watched source, once per press."""
    pg.locator(f".slider-{slider} .noUi-handle").focus()
    pg.evaluate(f"() => {{ window.__watch = {watch!r}; }}")
    out = []
    for _ in range(presses):
        before = job(pg)[0]
        pg.keyboard.press(key)
        pg.wait_for_function(
            f"() => {watch!r}.every(n => (window.__got[n] || -1) > 0)", timeout=30_000
        )
        out.append(pg.evaluate("() => window.__got"))
        settle(pg, before)
        pg.wait_for_timeout(150)
    pg.evaluate("() => { window.__watch = []; }")
    return out


def test_latency_from_a_slider_to_the_repainted_views(page):
    """Median time from a key press on a slider to the repaint of the views it
    changes, measured in the browser on the default probe: a step slider (the
    reading) and the l0 slider (every view)."""
    step = press_and_time(page, "step-0", "ArrowLeft", ["reading"], LATENCY_PRESSES)
    l0 = press_and_time(page, "l0", "ArrowRight", list(VIEWS), 3)
    reading = [r["reading"] for r in step]
    every = [max(r.values()) for r in l0]
    print(
        f"\nstep slider -> reading: median {statistics.median(reading):.0f} ms "
        f"{[round(x) for x in reading]}\nl0 slider -> all four views: median "
        f"{statistics.median(every):.0f} ms {[round(x) for x in every]}"
    )
    if WRITE_DOCS:
        _write_performance_section(reading, every, page)
    # back to the default probe for the tests that follow
    updated(page, lambda: type_into(page, "step-0", 0.001))
    updated(page, lambda: type_into(page, "l0", 0.8))
    # the page answers; the 300 ms target is met on a quiet machine and reported
    # in docs/performance.md (a loaded CI machine must not fail the suite)
    assert statistics.median(reading) < 1500


def test_step_slider_gives_the_reading_of_epply_rsp(page, tmp_path):
    redrawn(page, lambda: page.get_by_role("button", name="model", exact=True).click())
    assert float(page.locator(".input-rate input").input_value()) == 0.01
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
        "--rate", 0.01, "--t-train", 1, "--step", step, "--t-read", 1e4,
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


def _write_performance_section(reading, every, pg):
    path = ROOT / "docs" / "performance.md"
    begin, end = "<!-- explore:begin -->", "<!-- explore:end -->"
    version = pg.context.browser.version
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    rows = [
        ("a step slider (step 1 of 4)", "the reading", reading),
        ("the l0 slider", "all four views", every),
    ]

    def verdict(ms):
        median = statistics.median(ms)
        return f"{'met' if median <= 300 else 'not met'} ({median:.0f} ms)"

    table = "\n".join(
        f"| {what} | {views} | {statistics.median(ms):.0f} | {min(ms):.0f} | "
        f"{max(ms):.0f} | {len(ms)} |"
        for what, views, ms in rows
    )
    section = f"""{begin}
## The explorer: from a slider to repainted plots

`epply explore` (the default probe: young foam, 4 steps 0.001 to 0.3, accuracy
`fast`, physical units), measured in headless Chromium {version} driven by
Playwright, from the key press on a slider (one slider step) to the second
animation frame after the view's data arrived, i.e. the repaint:

| change | views updated | median [ms] | min [ms] | max [ms] | presses |
| --- | --- | ---: | ---: | ---: | ---: |
{table}

Target: median <= 300 ms from a slider change to updated plots, for the default
probe: {verdict(reading)} for a step; {verdict(every)} for a material
parameter, which also recomputes the other three views (below).

Measured by `EPPLY_EXPLORE_DOCS=1 .venv/bin/python -m pytest -q -s
tests/test_explore.py`, which also takes `docs/explore.png`, on {os.cpu_count()}
cores shared by the browser, the server, its two workers and, here, other jobs
(load average {load} at the end).

Where the time goes: the reading of all steps is the package's exact survivor
sum after one conditioning and training (`ResidualStressProbe.reading_stress`,
about 0.1 s here, most of it the time-stepped training hold), in a worker process
of its own; the rest is the slider's message to the server, the reply and the
repaint. A material change also recomputes, in a second worker at the same time,
the exact flow curve (19 rates) and the time-stepped run of the step shown that
P(l) and the kymograph come from; a step that is not the one shown reuses them.
(This section is written by that test; `benchmarks/run.py` writes the rest of
the page.)
{end}"""
    text = path.read_text()
    if begin in text:
        text = text[: text.index(begin)] + section + text[text.index(end) + len(end) :]
    else:
        text = text.rstrip("\n") + "\n\n" + section + "\n"
    path.write_text(text)

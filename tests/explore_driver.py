"""Driving the explorer's page in headless Chromium: shared by the browser tests
(tests/test_explore.py) and the latency benchmark (benchmarks/explore_latency.py),
so that both drive the page the same way.

The page is served by ``epply explore`` in a subprocess (any checkout: `cwd` and
`pythonpath` pick the package) and driven with Playwright's Python package on
the system's Chromium (``executable_path``; Playwright's own browser download is
not used). The hook installed by :data:`JS_HOOK` times, in the page, a change
made by a key press or a mouse drag on a slider to the repaint (the second
animation frame) after each watched data source next changes.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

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
VIEWS = ("reading", "P", "kymograph", "flow")
#: the page's width in the tests and the benchmark [px]
WIDTH = 1280


def chromium_path() -> str | None:
    """The system's Chromium ($EPPLY_CHROMIUM, else `chromium` on the PATH)."""
    return os.environ.get("EPPLY_CHROMIUM") or shutil.which("chromium")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(cwd=None, pythonpath=None, timeout=90.0):
    """Start ``epply explore`` on a free port; return (process, url). Its output
    goes to a temporary file (a pipe nobody reads would fill and stop it)."""
    port = free_port()
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    log = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen(
        [sys.executable, "-m", "epply_pde.cli", "explore", "--port", str(port),
         "--no-browser"],
        stdout=log, stderr=subprocess.STDOUT, text=True, cwd=cwd, env=env,
    )  # fmt: skip
    proc.log = log
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + timeout
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                if r.status == 200:
                    return proc, url
        except OSError:
            pass
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            log.seek(0)
            raise RuntimeError(f"epply explore did not start:\n{log.read()}")
        time.sleep(0.3)


def stop_server(proc) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
    proc.log.close()


JS_READY = """() => {
  try {
    const d = Bokeh.documents[0];
    return ['reading', 'P', 'kymograph', 'flow'].every(n => {
      const v = Object.values(d.get_model_by_name(n).data)[0];
      return v && v.length > 0;
    });
  } catch (e) { return false; }
}"""
# count the reading's updates; time a key press, a drag or a release to the
# repaint after the next change of each watched source (window.__got: source ->
# ms) and after its last change (window.__last)
JS_HOOK = """() => {
  window.__n = 0; window.__t0 = null; window.__watch = []; window.__got = {};
  window.__last = {};
  const d = Bokeh.documents[0];
  d.get_model_by_name('reading').properties.data.change.connect(() => {
    window.__n += 1;
  });
  for (const name of ['reading', 'P', 'kymograph', 'flow']) {
    d.get_model_by_name(name).properties.data.change.connect(() => {
      const t0 = window.__t0;
      if (t0 === null || !window.__watch.includes(name)) { return; }
      const first = !(name in window.__got);
      if (first) { window.__got[name] = -1; }
      requestAnimationFrame(() => requestAnimationFrame(() => {
        const ms = performance.now() - t0;
        if (first) { window.__got[name] = ms; }
        window.__last[name] = ms;
      }));
    });
  }
  const start = () => {
    window.__t0 = performance.now(); window.__got = {}; window.__last = {};
  };
  document.addEventListener('keydown', start, true);
  document.addEventListener('pointermove', e => { if (e.buttons) start(); }, true);
  document.addEventListener('pointerup', start, true);
}"""


def open_page(browser, url, width=WIDTH, height=1000):
    """A new page (a new session) on `url`, loaded, with the timing hook."""
    pg = browser.new_page(viewport={"width": width, "height": height})
    pg.errors = []
    pg.on("pageerror", lambda e: pg.errors.append(str(e)))
    pg.goto(url)
    pg.wait_for_function(JS_READY, timeout=90_000)
    pg.evaluate(JS_HOOK)
    settle(pg)
    return pg


def job(pg) -> tuple[int, bool]:
    """(the newest job the status reports, whether the page is idle)."""
    span = pg.locator(".status [data-job]")
    if span.count() == 0:
        return 0, False
    return int(span.get_attribute("data-job")), span.get_attribute("data-idle") == "1"


def settle(pg, after=-1, timeout=60.0):
    """Wait until the page is idle on a job newer than `after`."""
    deadline = time.monotonic() + timeout
    while True:
        newest, idle = job(pg)
        if idle and newest > after:
            return
        if time.monotonic() > deadline:
            raise AssertionError(f"the page did not settle: {job(pg)}")
        pg.wait_for_timeout(30)


def watch(pg, names) -> None:
    pg.evaluate(f"() => {{ window.__watch = {list(names)!r}; }}")


def wait_got(pg, names, timeout=60_000) -> dict:
    """Wait for the first repaint of each of `names`; the latencies [ms]."""
    pg.wait_for_function(
        f"() => {list(names)!r}.every(n => (window.__got[n] || -1) > 0)",
        timeout=timeout,
    )
    return pg.evaluate("() => window.__got")


def press_and_time(pg, slider, key, names, presses, pause_ms=150):
    """Latencies [ms] from pressing `key` on `slider` to the repaint of each
    watched source, once per press (the page settles between presses)."""
    pg.locator(f".slider-{slider} .noUi-handle").focus()
    watch(pg, names)
    out = []
    for _ in range(presses):
        before = job(pg)[0]
        pg.keyboard.press(key)
        out.append(wait_got(pg, names))
        settle(pg, before)
        pg.wait_for_timeout(pause_ms)
    watch(pg, [])
    return out


def drag_and_time(pg, slider, moves, dx=6, names=("reading",), before_release=None):
    """Drag the handle of `slider` by `moves` steps of `dx` px: the latency [ms]
    of each move to the repaint of `names` (the first's), and from the release
    to the last repaint of every view once the page settles. `before_release`,
    if given, is called (with the page) after the last move's repaint."""
    handle = pg.locator(f".slider-{slider} .noUi-handle")
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    pg.mouse.move(x, y)
    pg.mouse.down()
    watch(pg, names)
    during = []
    for i in range(1, moves + 1):
        pg.mouse.move(x + i * dx, y)
        during.append(wait_got(pg, names)[names[0]])
    if before_release is not None:
        before_release(pg)
    before = job(pg)[0]
    watch(pg, VIEWS)
    pg.mouse.up()
    pg.wait_for_timeout(300)  # the release's job (none in an explorer without)
    settle(pg, before - 1)
    pg.wait_for_timeout(300)  # the last repaints
    last = pg.evaluate("() => window.__last")
    watch(pg, [])
    return during, max(last.values(), default=float("nan"))


def overflow(pg) -> int:
    """How far the page scrolls sideways [px] (0: not at all)."""
    return pg.evaluate(
        "() => document.documentElement.scrollWidth - "
        "document.documentElement.clientWidth"
    )

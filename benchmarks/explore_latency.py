"""How fast the explorer answers: from a slider to the repainted plots, and while
another session drops a large file; this checkout beside a pinned earlier one.

Question: does every slider change the plot in <= 300 ms (issue 22), and does a
large upload leave the other sessions working (issue 21)?

Both explorers are served in turn by ``epply explore`` (the baseline from a
``git worktree`` of the pinned commit named by its hash, ``pinned.py``, run with
this venv) and driven the same way, by ``tests/explore_driver.py``, in headless
Chromium at 1280 px (the default probe: young foam, 4 steps, accuracy ``fast``):

- a step slider (step 1 of 4), key presses: to the reading's repaint;
- the l0 slider, key presses: to the reading's repaint and to all four views;
- the l0 slider dragged with the mouse: each move to the reading's repaint, and
  the release to the last repaint of every view;
- a second session's step key presses while the first reads a dropped file of
  `--rows` rows;
- how far the page scrolls sideways.

Rounds alternate baseline and new, so that the machine's load falls on both.
Medians of each; run with ``nice`` on a shared machine. Takes 5-10 minutes a
round on 2 quiet cores (each explorer starts and compiles its workers anew).

    .venv/bin/python benchmarks/explore_latency.py [--rounds 2] [--presses 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import explore_driver as D  # noqa: E402
import pinned  # noqa: E402

#: the explorer before issue 22's work (the merge of the py-pde branch)
BASELINE = "ed582d7e05ed122b0670b1741a3205337de0351c"


def big_reading(path: Path, rows: int) -> Path:
    """A relaxation CSV of `rows` rows (time [s], stress [Pa])."""
    t = np.geomspace(1e-2, 1e4, rows)
    s = 10 * np.exp(-t / 1e3) + 0.01
    body = "\n".join(f"{a:.8g},{b:.8g}" for a, b in zip(t, s))
    path.write_text("time [s],stress [Pa]\n" + body + "\n")
    return path


def while_uploading(browser, url, data: Path, presses: int) -> tuple[list, float]:
    """Step-slider latencies [ms] of a second session while the first reads
    `data`; and the seconds until the first session shows the curve."""
    first = D.open_page(browser, url)
    second = D.open_page(browser, url)
    start = time.perf_counter()
    first.locator(".drop-reading input[type=file]").set_input_files(str(data))
    first.wait_for_timeout(300)  # the upload's chunks are in
    ms = [r["reading"] for r in D.press_and_time(
        second, "step-0", "ArrowLeft", ["reading"], presses, pause_ms=50
    )]  # fmt: skip
    first.locator(".fit-reading .rms").wait_for(timeout=240_000)
    took = time.perf_counter() - start
    first.close()
    second.close()
    return ms, took


def measure(browser, url, presses: int, data: Path) -> dict:
    """Every figure of one explorer (one server), in ms."""
    pg = D.open_page(browser, url)
    out = {"overflow at 1280 px [px]": [D.overflow(pg)]}
    step = D.press_and_time(pg, "step-0", "ArrowLeft", ["reading"], presses)
    out["step key -> reading"] = [r["reading"] for r in step]
    l0 = D.press_and_time(pg, "l0", "ArrowRight", D.VIEWS, presses)
    out["l0 key -> reading"] = [r["reading"] for r in l0]
    out["l0 key -> all views"] = [max(r.values()) for r in l0]
    during, release = D.drag_and_time(pg, "l0", presses)
    out["l0 drag move -> reading"] = during
    out["l0 release -> all views"] = [release]
    pg.close()
    ms, took = while_uploading(browser, url, data, presses)
    out["other session's step key during upload"] = ms
    out["upload to residual [ms]"] = [1e3 * took]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--presses", type=int, default=7)
    ap.add_argument("--rows", type=int, default=30_000, help="rows of the upload")
    ap.add_argument("--baseline", default=BASELINE, help="the commit to compare")
    args = ap.parse_args(argv)
    from playwright import sync_api

    chromium = D.chromium_path()
    if chromium is None:
        print("no Chromium: apt-get install chromium (or set EPPLY_CHROMIUM)")
        return 2
    trees = {"baseline": pinned.worktree(args.baseline), "new": ROOT}
    results, version = run(trees, args, chromium, sync_api)
    report(results, args, version)
    return 0


def run(trees: dict, args, chromium: str, sync_api) -> tuple[dict, str]:
    """Every round: each explorer served, measured and stopped in turn."""
    results: dict[str, dict[str, list]] = {name: {} for name in trees}
    with tempfile.TemporaryDirectory() as tmp, sync_api.sync_playwright() as pw:
        data = big_reading(Path(tmp) / "big_relaxation.csv", args.rows)
        browser = pw.chromium.launch(executable_path=chromium, args=D.CHROMIUM_FLAGS)
        for r in range(args.rounds):
            for name, tree in trees.items():
                proc, url = D.start_server(cwd=tree, pythonpath=tree)
                try:
                    got = measure(browser, url, args.presses, data)
                finally:
                    D.stop_server(proc)
                for k, v in got.items():
                    results[name].setdefault(k, []).extend(v)
                medians = "; ".join(
                    f"{k} {statistics.median(v):.0f}" for k, v in got.items()
                )
                print(f"round {r + 1}, {name} (medians): {medians}", flush=True)
        version = browser.version
        browser.close()
    return results, version


def report(results: dict, args, version: str) -> None:
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(
        f"\nexplorer latency [ms], median (min..max, n): headless Chromium {version}"
        f", {os.cpu_count()} cores, load average {load}; baseline "
        f"{args.baseline[:10]}, upload of {args.rows} rows"
    )
    print(f"{'measure':<42} {'baseline':>22} {'new':>22} {'new/base':>9}")
    for k in results["new"]:
        cells, medians = [], []
        for name in ("baseline", "new"):
            v = results[name].get(k, [])
            m = statistics.median(v) if v else float("nan")
            medians.append(m)
            cells.append(
                f"{m:.0f} ({min(v):.0f}..{max(v):.0f}, {len(v)})" if v else "-"
            )
        ratio = medians[1] / medians[0] if medians[0] else float("nan")
        print(f"{k:<42} {cells[0]:>22} {cells[1]:>22} {ratio:>9.2f}")


if __name__ == "__main__":
    sys.exit(main())

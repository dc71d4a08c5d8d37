"""The error-time curve of flow_curve across rtol: the compiled march beside the
panels (method="panels"), and, with --baseline, beside another commit's march in
the same process (issue 11 item 1, issue 19 item 2).

Run:
    PYTHONPATH=. python benchmarks/flow_curve_speed.py [--baseline REF] [--box N]

Error: the largest relative stress error over 61 rates (1e-3..1e3, and 1e-6..1e4)
against the panels at rtol 1e-14. Time: the best of 7 calls, CPU time of this
process (the machine is shared: wall time swings by 3x, the CPU time of one
process far less), the baseline and the current code interleaved call by call.

--baseline REF: also times the march of git commit REF (`git archive` into a
temporary folder, imported as `epply_base`): the paired before/after figures.
--box N: the march's rows over N random models anywhere in the fits' box
(fitting.parameters.PARAMETERS), 12 rates each in 1e-6..1e4, against the panels at
1e-14: the largest error over sqrt(spread) per row, the bound E of
steady_kernels._TABLE (the figures quoted there; N = 800 took ~40 min).
"""

import argparse
import importlib
import math
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

import numpy as np

import epply_pde as ep
from epply_pde.fitting.parameters import PARAMETERS
from epply_pde.steady_kernels import _TABLE, march_terms

MODELS = {
    "power law nu=2": ("power_law", {"nu": 2.0, "l0": 0.65}),
    "power law nu=1.7 eps=0.01": ("power_law", {"nu": 1.7, "eps": 0.01, "l0": 0.65}),
    "issue 19: nu=0.1614 eps=1e-5": (
        "power_law",
        {"nu": 0.1614, "eps": 1e-5, "l0": 0.65},
    ),
    "top hat": ("top_hat", {"tau": 1.0, "l0": 0.5}),
    "smoothed w=0.05": ("smoothed", {"width": 0.05, "l0": 0.65}),
}
RTOLS = (1e-3, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12)
SPANS = ((-3, 3), (-6, 4))


def baseline(ref: str):
    """The package at git commit `ref`, imported as `epply_base`."""
    root = Path(__file__).resolve().parents[1]
    blob = subprocess.run(
        ["git", "archive", ref, "epply_pde"], cwd=root, capture_output=True, check=True
    ).stdout
    where = Path(tempfile.mkdtemp(prefix="epply_base_"))
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(where, filter="data")
    (where / "epply_pde").rename(where / "epply_base")
    sys.path.insert(0, str(where))
    return importlib.import_module("epply_base")


def best_times(calls, n=7):
    """The best CPU time of each call over n rounds, the calls interleaved."""
    for f in calls:
        f()
    best = [math.inf] * len(calls)
    for _ in range(n):
        for i, f in enumerate(calls):
            t = time.process_time()
            f()
            best[i] = min(best[i], time.process_time() - t)
    return best


def speed_table(base=None) -> list[str]:
    """The march and the panels (and the baseline's march) over MODELS x RTOLS,
    as Markdown lines (printed as they come)."""
    head = "| well | rates | rtol | march err | march ms | panels err | panels ms |"
    if base is not None:
        head += " base err | base ms | march/base |"
    lines = [head, "|---" * (head.count("|") - 1) + "|"]
    print(*lines, sep="\n")
    for name, (well, p) in MODELS.items():
        m = ep.EPPLY.from_params(well, **p)
        mb = None if base is None else base.EPPLY.from_params(well, **p)
        for lo, hi in SPANS:
            g = np.logspace(lo, hi, 61)
            want = ep.flow_curve(m, g, rtol=1e-14, method="panels")
            for rt in RTOLS:
                lines.append(
                    speed_row(name, m, mb, base, g, want, rt, f"1e{lo}..1e{hi}")
                )
                print(lines[-1], flush=True)
    return lines


def write_section(page: Path, lines: list[str], ref: str | None):
    """The table into `page` between <!-- flow_curve:begin/end --> (a section
    benchmarks/run.py carries over when it rewrites the page)."""
    from epply_pde.atomic import write_text

    begin, end = "<!-- flow_curve:begin -->", "<!-- flow_curve:end -->"
    pair = f", paired with the march of {ref} in the same process" if ref else ""
    table = "\n".join(lines[:2] + [x for x in lines[2:] if "1e-3..1e3" in x])
    section = f"""{begin}
## The exact flow curve at the fits' tolerances

`flow_curve(model, rates, rtol)`: the compiled march against the panels at
rtol 1e-14, 61 rates{pair} (`python benchmarks/flow_curve_speed.py
--baseline {ref or "REF"} --page docs/performance.md`; CPU time, the best of 7,
the calls interleaved). `base err` nan: the baseline raised (a wrong-signed
stress, issue 19).

{table}

Where the march cannot meet `rtol` (a rate too stiff for it, a small stress that
is the difference of large parts, eps > 0 at low rates, or any result that is
not a finite positive state) the panels serve the rate. Both hold over the whole
box the fits accept (`tests/test_steady_box.py`; `-m slow` for more examples):
the march's rows were measured over 9600 random points of it
(`--box 800`, the bounds in `steady_kernels._TABLE`). A stress that is a small
difference of large parts is known to about 1e-16 of its spread
int|l|P / |int lP| (~r(0)/gdot): at eps = 3, gdot = 1e-6, to ~1e-10, whatever
`rtol`. (This section is written by that script; `benchmarks/run.py` writes
the rest of the page.)
{end}
"""
    text = page.read_text() if page.exists() else ""
    if begin in text:
        head, rest = text.split(begin, 1)
        text = head.rstrip("\n") + "\n\n" + section + rest.split(end, 1)[1].lstrip("\n")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    write_text(page, text)


def speed_row(name, m, mb, base, g, want, rt, span) -> str:
    """One row of the table (see speed_table)."""
    calls = [
        lambda: ep.flow_curve(m, g, rtol=rt, method="march"),
        lambda: ep.flow_curve(m, g, rtol=rt, method="panels"),
    ]
    if base is not None:
        calls.append(lambda: base_curve(base, mb, g, rt))
    times = best_times(calls)
    cells = []
    for f, t in zip(calls, times):
        err = np.max(np.abs(f() / want - 1))
        cells += [f"{err:.1e}", f"{t * 1e3:.2f}"]
    if base is not None:
        cells.append(f"{times[0] / times[2]:.2f}")
    return f"| {name} | {span} | {rt:.0e} | " + " | ".join(cells) + " |"


def base_curve(base, mb, g, rt):
    """The baseline's march; nan where it raised (a wrong-signed stress)."""
    try:
        return base.flow_curve(mb, g, rtol=rt, method="march")
    except RuntimeError:
        return np.full(g.shape, np.nan)


def box_model(rng):
    """A model drawn anywhere in the fits' box (eps = 0 a quarter of the time)."""

    def log_uniform(name):
        lo, hi = PARAMETERS[name][1:3]
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))

    well = str(rng.choice(["power_law", "top_hat", "smoothed"]))
    p = {"eps": 0.0 if rng.random() < 0.25 else log_uniform("eps")}
    if well == "power_law":
        p["nu"] = float(rng.uniform(*PARAMETERS["nu"][1:3]))
    else:
        p["tau"] = log_uniform("tau")
    if well == "smoothed":
        p["width"] = log_uniform("width")
    return ep.EPPLY.from_params(well, l0=log_uniform("l0"), **p)


def box_table(n: int, seed: int = 14):
    """The rows' largest error over sqrt(spread) over n random box models."""
    rng = np.random.default_rng(seed)
    worst = np.zeros(len(_TABLE))
    for _ in range(n):
        m = box_model(rng)
        g = np.exp(rng.uniform(math.log(1e-6), math.log(1e4), 12))
        want = np.array([ep.steady_state(m, x, rtol=1e-14).stress for x in g])
        for k, (_, st) in enumerate(_TABLE):
            m0, m1, s1, panels = march_terms(m, g, st)
            ok = panels > 0
            err = np.abs(m.modulus * m1 / m0 / want - 1) / np.sqrt(s1 / np.abs(m1))
            worst[k] = max(worst[k], np.max(err[ok], initial=0.0))
    print(f"| row | E (steady_kernels._TABLE) | worst err/sqrt(spread), {n} models |")
    print("|---|---|---|")
    for k, (e, _) in enumerate(_TABLE):
        print(f"| {k} | {e:.0e} | {worst[k]:.2e} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", metavar="REF", help="git commit to pair with")
    parser.add_argument("--box", type=int, metavar="N", help="the rows over N models")
    parser.add_argument("--page", type=Path, help="write the table into this page")
    args = parser.parse_args()
    if args.box:
        box_table(args.box)
        return
    lines = speed_table(baseline(args.baseline) if args.baseline else None)
    if args.page:
        write_section(args.page, lines, args.baseline)


if __name__ == "__main__":
    main()

"""The top hat sheared slowly (issue 12 item 5): wall time and error, before and
after, beside the nu = 2 well in the same run.

    python benchmarks/tophat_slow.py [--before DIR] [--quick]

Each start-up (top hat and nu = 2 well, l0 = 0.65, accuracy default) is timed as
the best of three after a warm-up. Its error is the largest distance of its
stress curve (100 points) from a reference on the same grid at rtol 1e-10, in
units of sigma_y; the exact steady stress (``flow_curve``) beside the end
stress shows the grid's own error. "old way" is this code with
``Controls(fit_yield=False)`` (the yield rate interpolated itself, in one run);
``--before DIR`` also runs the package found in DIR (e.g. ``git archive 4995256
| tar -x -C DIR``, the code before issue 12 item 5) in a subprocess, once after a
warm-up. The lattice sawtooth (stress peak-to-peak near steady state, over five
crossings) is measured on the grid the start-up picks and on dl = 0.02.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import epply_pde as ep
from epply_pde.protocols import Protocol, Record, Shear, StartUp

ROOT = Path(__file__).resolve().parent.parent
CASES = ((1e-3, 10.0), (1e-2, 5.0))
POINTS = 100
TOP_HAT = ep.EPPLY.from_params("top_hat", l0=0.65)
NU2 = ep.EPPLY.from_params("power_law", nu=2, l0=0.65)
SIGMA_Y = float(ep.analytic.yield_stress(0.65))


def _run(model, rate, strain, *, rtol=None, fit=True, grid=None):
    """(stress curve, solver steps, result) of StartUp(rate, strain)."""
    import epply_pde.protocols.runner as runner
    from epply_pde.engine import Controls

    saved = runner.Controls
    runner.Controls = functools.partial(Controls, fit_yield=fit)
    try:
        acc = ep.LEVELS["default"].replace(rtol=rtol)
        res = StartUp(rate, strain, points=POINTS).run(model, accuracy=acc, grid=grid)
    finally:
        runner.Controls = saved
    return np.asarray(res["stress"]), int(res.info["solver_steps"]), res


def timed(fn, repeat=3):
    """(output, best wall time of `repeat` calls after a warm-up)."""
    out = fn()
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def reference(model, rate, strain):
    return _run(model, rate, strain, rtol=1e-10)[0]


def sawtooth(model, rate, grid=None, crossings=5):
    """Stress peak-to-peak (linear trend removed) over `crossings` node crossings
    after shearing to strain 10 (near steady state at these rates), and dl."""
    dl0 = _run(model, rate, 0.1, grid=grid)[2].info["dl"]
    window = crossings * dl0 / rate
    steps = [
        Shear(rate, 10.0 / rate, record=Record(points=1)),
        Shear(rate, window, record=Record(spacing="linear", points=50 * crossings)),
    ]
    res = Protocol(steps).run(model, grid=grid)
    tab = res.step_table(1)
    t, s = tab["step_time"], tab["stress"]
    s = s - np.polyval(np.polyfit(t, s, 1), t)
    return float(s.max() - s.min()), float(res.info["dl"])


BEFORE = """
import json, sys, time
import epply_pde as ep
from epply_pde.protocols import StartUp
rate, strain, points = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
out = {}
for name, m in (("top_hat", ep.EPPLY.from_params("top_hat", l0=0.65)),
                ("nu2", ep.EPPLY.from_params("power_law", nu=2, l0=0.65))):
    su = StartUp(rate, strain, points=points)
    su.run(m)
    t0 = time.perf_counter()
    res = su.run(m)
    out[name] = {"seconds": time.perf_counter() - t0,
                 "stress": [float(v) for v in res["stress"]],
                 "steps": int(res.info["solver_steps"])}
out["package"] = ep.__file__
print("JSON" + json.dumps(out))
"""


def before(path, rate, strain):
    """The start-ups with the package in `path`, in a subprocess."""
    env = dict(os.environ, PYTHONPATH=str(path))
    cmd = [sys.executable, "-c", BEFORE, str(rate), str(strain), str(POINTS)]
    # run in `path`: python -c puts the working directory first on sys.path
    proc = subprocess.run(
        cmd, env=env, cwd=path, capture_output=True, text=True, check=True
    )
    line = next(x for x in proc.stdout.splitlines() if x.startswith("JSON"))
    return json.loads(line[4:])


def measure_case(rate, strain, *, before_dir=None, old_way=True, repeat=3):
    """Rows (dicts) of one start-up: method, well, error, seconds, steps."""
    steady = float(ep.flow_curve(TOP_HAT, [rate])[0])
    refs = {
        "top_hat": reference(TOP_HAT, rate, strain),
        "nu2": reference(NU2, rate, strain),
    }
    rows = []

    def add(method, well, stress, seconds, steps, **kw):
        err = float(np.max(np.abs(stress - refs[well]))) / SIGMA_Y
        row = dict(rate=rate, strain=strain, method=method, well=well, error=err)
        rows.append(dict(row, seconds=seconds, steps=steps, **kw))

    (s, n, res), t = timed(lambda: _run(NU2, rate, strain), repeat)
    add("after", "nu2", s, t, n, cells=res.info["cells"])
    (s, n, res), t = timed(lambda: _run(TOP_HAT, rate, strain), repeat)
    add(
        "after",
        "top_hat",
        s,
        t,
        n,
        cells=res.info["cells"],
        end=float(s[-1]),
        steady=steady,
    )
    if old_way:
        (s, n, _), t = timed(lambda: _run(TOP_HAT, rate, strain, fit=False), 1)
        add("old way (fit_yield=False)", "top_hat", s, t, n)
    if before_dir:
        got = before(before_dir, rate, strain)
        print(f"before: {got['package']}")
        for well in ("nu2", "top_hat"):
            g = got[well]
            add("before", well, np.array(g["stress"]), g["seconds"], g["steps"])
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", help="a directory holding the package before")
    parser.add_argument("--quick", action="store_true", help="StartUp(1e-2, 1) only")
    args = parser.parse_args(argv)
    cases = ((1e-2, 1.0),) if args.quick else CASES
    rows = []
    for rate, strain in cases:
        rows += measure_case(
            rate, strain, before_dir=args.before, repeat=1 if args.quick else 3
        )
    print(
        f"{'case':18s} {'method':28s} {'well':8s} {'err/sigma_y':>11s} {'time [s]':>9s} {'steps':>7s}"
    )
    for r in rows:
        case = f"StartUp({r['rate']:g}, {r['strain']:g})"
        print(
            f"{case:18s} {r['method']:28s} {r['well']:8s} {r['error']:11.2e} {r['seconds']:9.3f} {r['steps']:7d}"
        )
    for rate, strain in cases:
        sel = {(r["method"], r["well"]): r for r in rows if r["rate"] == rate}
        top, nu2 = sel[("after", "top_hat")], sel[("after", "nu2")]
        line = f"StartUp({rate:g}, {strain:g}): top hat / nu = 2 in this run x{top['seconds'] / nu2['seconds']:.2f}"
        if ("before", "top_hat") in sel:
            b, bn = sel[("before", "top_hat")], sel[("before", "nu2")]
            line += f"; before x{b['seconds'] / bn['seconds']:.1f} (top hat {b['seconds']:.2f} s)"
        print(line)
        print(
            f"  top hat end stress {top['end']:.8f}, exact steady {top['steady']:.8f} "
            f"(the grid's error and the unfinished approach: {abs(top['end'] - top['steady']):.1e})"
        )
    if not args.quick:
        coarse = ep.make_grid((-6, 16), 1100)  # dl = 0.02
        for rate, _ in CASES:
            for label, grid in (("picked", None), ("dl = 0.02", coarse)):
                ptp, dl = sawtooth(TOP_HAT, rate, grid)
                print(
                    f"sawtooth at rate {rate:g}, grid {label} (dl = {dl:.4g}): "
                    f"peak-to-peak {ptp:.2e} = {ptp / SIGMA_Y:.2e} sigma_y"
                )


if __name__ == "__main__":
    main()

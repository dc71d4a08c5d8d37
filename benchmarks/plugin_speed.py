"""Plugin wells at built-in speed: a plain numpy ``rate(x)``, tabulated once per
grid (``epply_pde/wells/table.py``), against the built-in wells, paired in one run.

1. The exponential well of ``docs/guide/plugins.md`` (width 0.5 and 0.2, eps
   0.01), against ``power_law`` (nu = 2, eps = 0.01), on the same protocol and
   accuracy: ``StartUp(1, 5)``, l0 = 0.65 and 0.8 (issue 22 item 3: the well ran
   ~800 times longer than power_law there, and was refused as too stiff at width
   0.2). Their physics differ, so beside the wall time: the steps and the time
   per step.
2. The same well as a plugin and built in: the smoothed top hat (w = 0.3) and the
   power law at nu = 8, each a plain numpy plugin against its compiled built-in
   twin: wall time, steps, and the largest stress difference (the built-in is the
   reference; the default accuracy promises ~5e-6 sigma_y).
3. The exponential well with its analytic form (``rate_kernel``,
   ``integral_kernel``, as plugins.md shows) against its table: wall time, steps
   and the stress difference.

Each run is timed ``--repeats`` times in turn with its partner (a warm-up first,
so that numba's cache is loaded); medians. The compiled loop is loaded first, so
every run takes it from its first step (in a fresh process the first 1000 steps
run the numpy loop, which calls the same compiled table kernels; ``--numpy``
measures that regime instead). Run: ``python benchmarks/plugin_speed.py``
(about two minutes).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import epply_pde as ep
from epply_pde import wells
from epply_pde.protocols import StartUp


@dataclasses.dataclass(frozen=True)
class ExponentialWell(wells.Well):
    """The well of docs/guide/plugins.md, as written there (a plain numpy rate)."""

    width: float = 0.5
    tau: float = 1.0
    eps: float = 0.0

    def rate(self, x):
        z = np.maximum(np.abs(np.asarray(x, float)) - 1.0, 0.0)
        return self.eps + np.expm1(z / self.width) / self.tau


def run(well, l0, rate, strain):
    """(Result, accepted steps) of StartUp(rate, strain) on `well` at `l0`."""
    res = StartUp(rate, strain).run(ep.EPPLY(well, l0=l0))
    return res, sum(s.solver_steps for s in res.steps)


def paired(a, b, l0, repeats, rate=1.0, strain=5.0):
    """Median wall times of a and b, timed in turn, and their last results."""
    out = {"a": [], "b": []}
    runs = {}
    run(a, l0, rate, strain)  # warm-ups: tables, numba's cache
    run(b, l0, rate, strain)
    for _ in range(repeats):
        for key, well in (("a", a), ("b", b)):
            t0 = time.perf_counter()
            runs[key] = run(well, l0, rate, strain)
            out[key].append(time.perf_counter() - t0)
    return statistics.median(out["a"]), statistics.median(out["b"]), runs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--numpy", action="store_true", help="the numpy loop's regime")
    args = parser.parse_args()
    if not args.numpy:  # load the compiled loop: later steps all start compiled
        from epply_pde import engine

        m = ep.EPPLY(wells.PowerLaw(2.0, 0.01), l0=0.65)
        lat = engine.lattice_from_field(ep.rest_state(m, ep.make_grid((-6, 8), 200)))
        eng = engine.Engine(m, ep.ShearRate(1.0))
        eng.interpreted_steps = 0
        eng.advance(lat, 0.1)
    from test_plugin_wells import PAIRS

    print("1. plugins.md's exponential well against power_law, StartUp(1, 5)")
    print(
        f"{'well':28s} {'l0':>5s} {'wall [s]':>9s} {'steps':>7s} {'ms/step':>8s}"
        f" {'x power_law':>12s}"
    )
    power = wells.PowerLaw(2.0, 0.01)
    for width, l0 in [(0.5, 0.65), (0.5, 0.8), (0.2, 0.8)]:
        plugin = ExponentialWell(width, 1.0, 0.01)
        tp, tb, runs = paired(plugin, power, l0, args.repeats)
        for name, t, (_, n) in (
            (f"exponential plugin, w={width}", tp, runs["a"]),
            ("power_law nu=2 (built in)", tb, runs["b"]),
        ):
            print(
                f"{name:28s} {l0:5.2f} {t:9.3f} {n:7d} {1e3 * t / n:8.3f}"
                f" {t / tb:12.2f}"
            )
    print("\n2. the same well as a plugin and built in, StartUp(1, 5), l0 = 0.65")
    print(
        f"{'well':28s} {'wall [s]':>9s} {'steps':>7s} {'x built-in':>11s}"
        f" {'max |dsigma|':>13s}"
    )
    for kind, (plugin, builtin) in PAIRS.items():
        tp, tb, runs = paired(plugin, builtin, 0.65, args.repeats)
        (rp, n_p), (rb, n_b) = runs["a"], runs["b"]
        err = float(np.max(np.abs(rp["stress"] - rb["stress"])))
        print(f"{kind + ' plugin':28s} {tp:9.3f} {n_p:7d} {tp / tb:11.2f} {err:13.2e}")
        print(f"{builtin.describe():28s} {tb:9.3f} {n_b:7d} {1.0:11.2f} {'(ref)':>13s}")
    from test_plugin_wells import Exponential, ExponentialAnalytic

    print("\n3. the exponential well's analytic form against its table, l0 = 0.65")
    print(
        f"{'well':28s} {'wall [s]':>9s} {'steps':>7s} {'x table':>11s} {'max |dsigma|':>13s}"
    )
    for l0 in (0.65, 0.8):
        ta, tt, runs = paired(
            ExponentialAnalytic(0.5, 1.0, 0.01), Exponential(0.5, 1.0, 0.01), l0,
            args.repeats,
        )  # fmt: skip
        (ra, n_a), (rt, n_t) = runs["a"], runs["b"]
        err = float(np.max(np.abs(ra["stress"] - rt["stress"])))
        print(
            f"{f'analytic form, l0={l0}':28s} {ta:9.3f} {n_a:7d} {ta / tt:11.2f} {err:13.2e}"
        )
        print(f"{f'table, l0={l0}':28s} {tt:9.3f} {n_t:7d} {1.0:11.2f} {'(ref)':>13s}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

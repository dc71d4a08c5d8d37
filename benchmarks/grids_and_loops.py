"""Grids sized for each step's own strain, and the engine's two loops.

1. Start-up of the top hat at rate 100 to a strain of 5: the grid the protocol now
   picks from the step's strain range, beside the grid sized for steady flow at that
   rate (what it picked before, issue 10 item 2), in the same run: cells, wall time
   and the end stress. Both are the same physics on different domains.
2. A plugin well (no compiled kernel of its own: the engine tabulates it and runs
   the table's, ``epply_pde/wells/table.py``) against the same built-in well,
   start-up at 0.1 to strain 40 on ~900 cells: time per step, and that both give
   the same stress (``benchmarks/plugin_speed.py`` has more).

Run: ``python benchmarks/grids_and_loops.py`` (about a minute).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

import epply_pde as ep
from epply_pde.grid import Reach, scene_grid
from epply_pde.protocols import StartUp
from epply_pde.wells import PowerLaw


def timed(fn, repeat=1):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return out, best


def startup_grids():
    top_hat = ep.EPPLY.from_params("top_hat", l0=0.65)
    su = StartUp(100.0, 5.0, points=20)
    acc = ep.LEVELS["fast"]
    step_grid = scene_grid(
        top_hat, reach=Reach.start(top_hat).sheared(100.0, 5.0), accuracy=acc
    )
    steady_grid = scene_grid(
        top_hat, reach=Reach.start(top_hat).sheared(100.0, None), accuracy=acc
    )
    print("1. StartUp(100, 5) on the top hat (l0 = 0.65), accuracy fast:")
    res = {}
    for name, grid in (
        ("step's strain range", step_grid),
        ("steady flow", steady_grid),
    ):
        r, t = timed(lambda g=grid: su.run(top_hat, accuracy=acc, grid=g))
        res[name] = r
        print(
            f"   grid for {name:<20} {grid.num_cells:>7} cells  {t:7.2f} s  "
            f"end stress {r['stress'][-1]:.12f}"
        )
    a, b = (res[k]["stress"][-1] for k in res)
    print(f"   end stresses differ by {abs(a - b):.2e}")
    default = su.run(top_hat, accuracy=acc).info["cells"]
    print(f"   StartUp(100, 5).run(top_hat, accuracy='fast') picks {default} cells")


@dataclasses.dataclass(frozen=True)
class PluginPowerLaw(PowerLaw):
    """The power-law well as a plugin would be: no compiled kernel."""

    kernel_id = None


def loops():
    builtin = ep.EPPLY.from_params("power_law", nu=2, l0=0.65)
    plugin = ep.EPPLY(PluginPowerLaw(nu=2.0), l0=0.65)
    su = StartUp(0.1, 40.0, points=10)
    print("2. start-up at 0.1 to strain 40, nu = 2, l0 = 0.65, accuracy default:")
    out = {}
    for name, m in (
        ("built-in (compiled loop)", builtin),
        ("plugin (its table)", plugin),
    ):
        su.run(m)  # warm
        r, t = timed(lambda m=m: su.run(m), repeat=3)
        steps = r.steps[0].solver_steps
        out[name] = r["stress"][-1]
        print(
            f"   {name:<26} {r.info['cells']} cells, {steps} steps, {t:6.3f} s, "
            f"{1e3 * t / steps:.3f} ms/step, end stress {r['stress'][-1]:.12f}"
        )
    a, b = out.values()
    print(f"   end stresses differ by {abs(a - b):.1e}")


if __name__ == "__main__":
    startup_grids()
    loops()
